#pragma once

#include <pcl_grasp_envelope/envelope/grasp_envelope.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_primitive.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_set.h>
#include <pcl_grasp_envelope/envelope/gripper_model.h>
#include <pcl_grasp_envelope/visualization/gripper_glyph.h>

#include <pcl/PCLPointCloud2.h>
#include <pcl/PolygonMesh.h>

#include <Eigen/Geometry>

#include <memory>
#include <string>
#include <vector>

namespace pcl
{
namespace visualization
{
class PCLVisualizer;
class KeyboardEvent;
} // namespace visualization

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
 *
 * Keys in the interactive window: '.' / ',' next / previous envelope, ']' / '[' next /
 * previous sample of the envelope, plus PCLVisualizer's own keys ('h' lists them).
 *
 * Rendering needs an X server (use xvfb-run on headless machines); isDisplayAvailable()
 * tells beforehand, and renderToFile() / spin() fail with a PCL_ERROR instead of crashing
 * when there is none. Everything else (the geometry getters) works without one.
 */
class GraspEnvelopeVisualizer
{
public:
  using Ptr = std::shared_ptr<GraspEnvelopeVisualizer>;
  using ConstPtr = std::shared_ptr<const GraspEnvelopeVisualizer>;
  using Index = GraspEnvelopePrimitive::Index;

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

  /** \brief The envelopes, best first (their primitive replaces setPrimitive()'s). Members with
   * non-rigid poses are rejected: false with a PCL_ERROR naming the envelope and the member,
   * and nothing is changed. Resets the current envelope to the first and the sample to its
   * centre member. */
  bool setEnvelopes (const std::vector<GraspEnvelope>& envelopes);

  /** \brief Everything of an extraction result: primitive, gripper, map resolution (when
   * known, i.e. > 0) and envelopes (see setEnvelopes()). */
  bool setEnvelopeSet (const GraspEnvelopeSet& set);

  /** \brief Reads an envelope JSON file (format pcl_grasp_envelope/1, validated by
   * GraspEnvelopeSet::load) and calls setEnvelopeSet(); false with the reason in \a why
   * (and nothing changed) when the file is missing, corrupt or inconsistent. */
  bool loadEnvelopeFile (const std::string& path, std::string* why = nullptr);

  /** \brief Draw at most \a n member glyphs per envelope (evenly spread over the members; the
   * chosen sample is always drawn). Default 24. */
  void setMaxGlyphs (std::size_t n) { max_glyphs_ = n; }

  /** \brief Size of renderToFile()'s image and of the window, pixels. Default 1280 × 960. */
  void setImageSize (int width, int height);

  // -------------------------------------------------------------- selection
  /** \brief Makes the envelope at position \a position (0 = best) current and chooses its
   * centre member; false with a PCL_ERROR when there is no such envelope. */
  bool setCurrentEnvelope (std::size_t position);

  /** \brief Makes the envelope whose rank is \a rank current (see setCurrentEnvelope()); false
   * with a PCL_ERROR when there is none. */
  bool setCurrentEnvelopeByRank (int rank);

  /** \brief Position of the current envelope (0 when there are none). */
  std::size_t getCurrentEnvelope () const { return current_envelope_; }

  /** \brief Chooses the member with grid index \a index of the current envelope; false with a
   * PCL_ERROR (and no change) when the current envelope has no such member. */
  bool setSample (const Index& index);

  /** \brief Position of the chosen sample in the current envelope's member list. */
  std::size_t getSamplePosition () const { return current_sample_; }

  /** \brief Steps the current envelope by \a step (wrapping around); chooses its centre member. */
  void stepEnvelope (int step);

  /** \brief Steps the chosen sample within the current envelope by \a step (wrapping around). */
  void stepSample (int step);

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

  /** \brief One-line description of the current envelope and sample (shown as the caption). */
  std::string getCaption () const;

  // ---------------------------------------------------------------- rendering
  /** \brief True when an X server can be reached (DISPLAY set and a connection opens);
   * otherwise false with the reason in \a why. */
  static bool isDisplayAvailable (std::string* why = nullptr);

  /** \brief Renders the current state off-screen at setImageSize() and writes a PNG to
   * \a png_path. False with a PCL_ERROR when there is no display or the file cannot be written. */
  bool renderToFile (const std::string& png_path);

  /** \brief Opens the interactive window and runs until it is closed. False with a PCL_ERROR when
   * there is no display. */
  bool spin ();

private:
  struct Impl;

  bool ensureViewer (bool offscreen);

  void drawStatic ();

  void drawSelection ();

  void placeCamera ();

  void onKey (const pcl::visualization::KeyboardEvent& event);

  std::vector<std::size_t> drawnMemberPositions () const;

  std::size_t centreMember (const GraspEnvelope& envelope) const;

  pcl::PolygonMesh::ConstPtr mesh_;
  pcl::PCLPointCloud2::ConstPtr cloud_;
  GraspEnvelopePrimitive primitive_;
  bool has_primitive_ = false;
  GripperModel gripper_;
  float map_resolution_ = 0.01f;
  std::vector<GraspEnvelope> envelopes_;
  std::size_t current_envelope_ = 0;
  std::size_t current_sample_ = 0;
  std::size_t max_glyphs_ = 24;
  int width_ = 1280;
  int height_ = 960;
  std::unique_ptr<Impl> impl_;
};

} // namespace pcl
