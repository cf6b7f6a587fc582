#pragma once

#include <pcl_grasp_envelope/envelope/grasp_envelope.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_primitive.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_set.h>
#include <pcl_grasp_envelope/envelope/gripper_model.h>
#include <pcl_grasp_envelope/visualization/envelope_selection.h>
#include <pcl_grasp_envelope/visualization/gripper_glyph.h>
#include <pcl_grasp_envelope/visualization/viewer_geometry.h>

#include <pcl/PCLPointCloud2.h>
#include <pcl/PolygonMesh.h>

#include <Eigen/Geometry>

#include <memory>
#include <string>
#include <vector>

namespace pcl
{
namespace grasp_envelope
{
namespace detail
{
class VtkEnvelopeView;
class X11Display;
} // namespace detail
} // namespace grasp_envelope

/** \brief Shows grasp envelopes (paper Sec. III) in a PCLVisualizer, interactively or
 * rendered off-screen to a PNG.
 *
 * What is drawn, all in the map frame:
 * - the scene mesh, colored by instance (its "label" field, else its own colors);
 * - optionally a point cloud (its labels or colors);
 * - the target primitive: its axis, and the inner and outer shell (cylinder: rings at the
 *   lowest and highest height for d_min and d_max; sphere: the r_min and r_max shells over the
 *   inclination range);
 * - the member postures of the current envelope as gripper glyphs (palm box and both finger
 *   boxes at the middle of the posture's [q_min, q_max]): outlines for the members, solid
 *   for the chosen sample;
 * - the footprint of the chosen sample: the cells of a primitive-aligned grid at the map
 *   resolution covered by its palm (red) and its finger sweep (blue, lighter where the
 *   fingers reach the cell only at wide openings), from the exact solids voxelized;
 * - a caption with the rank, Q, q bounds and the chosen sample.
 * Instances are colored with pcl::instanceColor(), the library's one palette.
 *
 * Keys in the interactive window: '.' / ',' next / previous envelope, ']' / '[' next /
 * previous sample of the envelope, plus PCLVisualizer's own keys ('h' lists them).
 *
 * The parts: EnvelopeSelection (which envelope and sample, the keys) and
 * grasp_envelope::viewer_geometry (what is drawn, as plain data) need no display and no VTK;
 * only rendering does. Rendering needs an X server (use xvfb-run on headless machines);
 * isDisplayAvailable() tells beforehand, and renderToFile() / spin() fail with a PCL_ERROR
 * instead of crashing when there is none. Everything else (the geometry getters) works
 * without one.
 */
class GraspEnvelopeVisualizer
{
public:
  using Ptr = std::shared_ptr<GraspEnvelopeVisualizer>;            ///< shared pointer to a viewer
  using ConstPtr = std::shared_ptr<const GraspEnvelopeVisualizer>; ///< shared pointer to a const viewer
  using Index = GraspEnvelopePrimitive::Index;                     ///< grid index (i, j, k) of a sample

  /** \brief A viewer showing nothing, 1280 × 960 pixels, at most 24 member glyphs. */
  GraspEnvelopeVisualizer ();
  ~GraspEnvelopeVisualizer ();

  GraspEnvelopeVisualizer (const GraspEnvelopeVisualizer&) = delete;
  GraspEnvelopeVisualizer& operator= (const GraspEnvelopeVisualizer&) = delete;

  // ------------------------------------------------------------------ inputs
  /** \brief The scene mesh (map frame); nullptr shows none. */
  void setSceneMesh (const pcl::PolygonMesh::ConstPtr& mesh);

  /** \brief An extra point cloud to show (map frame), e.g. an input frame; nullptr shows none. */
  void setCloud (const pcl::PCLPointCloud2::ConstPtr& cloud);

  /** \brief The target primitive (its pose: primitive frame → map frame). */
  void setPrimitive (const GraspEnvelopePrimitive& primitive);

  /** \brief The gripper whose solids the glyphs and the footprint are drawn from. */
  void setGripper (const GripperModel& gripper);

  /** \brief Edge of the footprint's cells, metres (the collision map's resolution). */
  void setMapResolution (float resolution) { map_resolution_ = resolution; }

  /** \brief The envelopes, best first (their primitive replaces setPrimitive()'s). Resets the
   * current envelope to the first and the sample to its centre member.
   * \param[in] envelopes the envelopes, best first; member poses gripper frame → map frame
   * \return false, logged and in getLastError() (naming the envelope and the member), when a
   * member's pose is not rigid; nothing is changed then */
  bool setEnvelopes (const std::vector<GraspEnvelope>& envelopes);

  /** \brief Everything of an extraction result: primitive, gripper, map resolution (when
   * known, i.e. > 0) and envelopes (see setEnvelopes()). */
  bool setEnvelopeSet (const GraspEnvelopeSet& set);

  /** \brief Reads an envelope JSON file (format pcl_grasp_envelope/1, validated by
   * GraspEnvelopeSet::load) and calls setEnvelopeSet().
   * \param[in] path the envelope JSON file
   * \return false, logged and in getLastError(), when the file is missing, corrupt or
   * inconsistent; nothing is changed then */
  bool loadEnvelopeFile (const std::string& path);

  /** \brief Draw at most \a n member glyphs per envelope (evenly spread over the members; the
   * chosen sample is always drawn). Default 24. */
  void setMaxGlyphs (std::size_t n) { max_glyphs_ = n; }

  /** \brief Size of renderToFile()'s image and of the window, pixels (at least 16). Default
   * 1280 × 960. */
  void setImageSize (int width, int height);

  // -------------------------------------------------------------- selection
  /** \brief Makes the envelope at position \a position (0 = best) current and chooses its
   * centre member.
   * \param[in] position index into the envelopes given (0 = best)
   * \return false, logged and in getLastError(), when there is no such envelope */
  bool setCurrentEnvelope (std::size_t position);

  /** \brief Makes the envelope whose rank is \a rank current (see setCurrentEnvelope()).
   * \param[in] rank the envelope's GraspEnvelope::rank (0 for the best)
   * \return false, logged and in getLastError(), when there is none */
  bool setCurrentEnvelopeByRank (int rank);

  /** \brief Position of the current envelope (0 when there are none). */
  std::size_t getCurrentEnvelope () const { return selection_.getCurrentEnvelope (); }

  /** \brief Chooses the member with grid index \a index of the current envelope.
   * \param[in] index the member's grid index (i, j, k)
   * \return false, logged and in getLastError(), when the current envelope has no such member
   * (nothing changes) */
  bool setSample (const Index& index);

  /** \brief Position of the chosen sample in the current envelope's member list. */
  std::size_t getSamplePosition () const { return selection_.getSamplePosition (); }

  /** \brief Steps the current envelope by \a step (wrapping around); chooses its centre member. */
  void stepEnvelope (int step) { selection_.stepEnvelope (step); }

  /** \brief Steps the chosen sample within the current envelope by \a step (wrapping around). */
  void stepSample (int step) { selection_.stepSample (step); }

  /** \brief The selection (current envelope and sample). */
  const EnvelopeSelection& getSelection () const { return selection_; }

  // ------------------------------------------------- geometry (no display needed)
  /** \brief Glyphs drawn for the current envelope (at most setMaxGlyphs() members plus the
   * chosen one), map frame. */
  std::vector<GripperGlyph> getMemberGlyphs () const;

  /** \brief Glyph of the chosen sample, or false when there is no envelope member. */
  bool getSampleGlyph (GripperGlyph& glyph) const;

  /** \brief Footprint cells of the chosen sample (exact gripper solids voxelized at the map
   * resolution in the primitive frame, cell centres in the map frame); empty when there is no
   * sample. */
  std::vector<FootprintCell> getSampleFootprint () const;

  /** \brief The region the camera frames: the primitive's outer shell and the drawn glyphs
   * (map frame); empty when nothing is set. */
  Eigen::AlignedBox3f getFramingBounds () const;

  /** \brief Where the camera is placed for the current envelope (viewer_geometry::frameCamera()
   * of getFramingBounds()). */
  grasp_envelope::viewer_geometry::CameraView getCameraView () const;

  /** \brief One-line description of the current envelope and sample (shown as the caption). */
  std::string getCaption () const;

  /** \brief The layers drawn whatever the selection: "mesh", "cloud", "primitive" (empty
   * geometry for what is not set). */
  std::vector<grasp_envelope::viewer_geometry::Layer> getSceneLayers () const;

  /** \brief The layers of the current selection: "members", "sample", "footprint" (empty
   * geometry when there is no sample). */
  std::vector<grasp_envelope::viewer_geometry::Layer> getSelectionLayers () const;

  // ---------------------------------------------------------------- rendering
  /** \brief True when an X server can be reached (DISPLAY set and a connection opens);
   * otherwise false with the reason in \a error. A check: nothing is logged. */
  static bool isDisplayAvailable (std::string* error = nullptr);

  /** \brief Renders the current state off-screen at setImageSize() and writes a PNG to
   * \a png_path.
   * \param[in] png_path the PNG file to create or overwrite (its directory must exist)
   * \return false, logged and in getLastError(), when there is no display or the
   * file cannot be written */
  bool renderToFile (const std::string& png_path);

  /** \brief Opens the interactive window and runs until it is closed. \return false, logged and
   * in getLastError(), when there is no display */
  bool spin ();

  /** \brief Why the last fallible call failed; empty after a success. */
  const std::string& getLastError () const { return last_error_; }

private:
  bool openView (const char* where, bool offscreen);
  void drawScene ();
  void drawSelection ();
  void onKey (const std::string& key_sym);
  bool fail (const char* where, const std::string& message);
  bool keepError (const std::string& message);

  pcl::PolygonMesh::ConstPtr mesh_;
  pcl::PCLPointCloud2::ConstPtr cloud_;
  GraspEnvelopePrimitive primitive_;
  bool has_primitive_ = false;
  GripperModel gripper_;
  float map_resolution_ = 0.01f;
  EnvelopeSelection selection_;
  std::size_t max_glyphs_ = 24;
  int width_ = 1280;
  int height_ = 960;
  bool scene_drawn_ = false;
  std::string last_error_;
  std::shared_ptr<grasp_envelope::detail::X11Display> display_;
  std::unique_ptr<grasp_envelope::detail::VtkEnvelopeView> view_;
};

} // namespace pcl
