#pragma once

#include <pcl_grasp_envelope/common/camera_intrinsics.h>
#include <pcl_grasp_envelope/common/depth_sensor_noise.h>
#include <pcl_grasp_envelope/common/occupancy_source.h>
#include <pcl_grasp_envelope/common/primitive_shape.h>

#include <Eigen/Geometry>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace pcl
{

/** \brief One registered depth image: what a DepthViewOccupancySource knows of a frame. */
struct DepthView
{
  /** \brief width × height depths, row-major, metres; NaN or ≤ 0: no return. */
  std::vector<float> depth;
  CameraIntrinsics intrinsics; ///< pinhole model of the image (its size included)
  Eigen::Isometry3f camera_to_map = Eigen::Isometry3f::Identity (); ///< optical frame to map
  /** \brief Optional per-pixel segment ids (same size as \a depth; 0: background); empty when
   * the frame has no labels. */
  std::vector<std::uint32_t> labels;
};

/** \brief A surface that DepthViewOccupancySource labels measured points by: an object's fused
 * surface points (map frame) and its id. */
struct LabelledSurface
{
  std::uint32_t id = 0;                ///< the object's id (not 0)
  std::vector<Eigen::Vector3f> points; ///< its surface, map frame, metres
};

/** \brief Settings of a DepthViewOccupancySource (docs/architecture.md, "Unknown space" and
 * "Collision rules"). */
struct DepthViewOccupancyParameters
{
  /** \brief σ(z) of the sensor: the unit of "clearly in front" and "clearly through". */
  DepthSensorNoise noise;
  /** \brief Space is free where a ray passes it and measures its surface more than this many
   * σ farther. */
  float free_space_sigmas = 2.f;
  /** \brief A measured point counts a miss for every other view whose rays around it (within
   * see_through_radius pixels) all measure more than this many σ behind it. */
  float see_through_sigmas = 3.f;
  int see_through_radius = 1; ///< pixels, see see_through_sigmas
  /** \brief Log-odds of a hit (a view that measures the point again within see_through_sigmas,
   * its own view included) and of a miss (OctoMap's defaults, probabilities 0.7 and 0.4). A
   * point is an obstacle while the sum is above 0; otherwise it is discounted (listed by
   * getDiscountedPoints()). */
  float log_odds_hit = 0.85f;
  float log_odds_miss = -0.41f; ///< see log_odds_hit
  /** \brief Drop mixed pixels: a pixel with a neighbour (8-neighbourhood) nearer and another
   * farther than itself by more than max(3 σ, 1 % of its depth) lies between two surfaces at a
   * depth edge, on neither (the flying pixels of structured-light and time-of-flight sensors);
   * it is treated as a pixel without return. */
  bool drop_mixed_pixels = true;
  float min_depth = 0.1f; ///< metres; nearer pixels are ignored
  float max_depth = 4.0f; ///< metres; farther pixels are ignored
  /** \brief Without per-pixel labels, a point within this of an object's surface (metres)
   * belongs to the object whose surface is nearest. */
  float segment_reach = 0.03f;
  /** \brief Largest target bound (metres): points and unknown space this near the target's
   * surface may count as the target (see DepthViewOccupancySource). */
  float max_target_bound = 0.03f;
};

/** \brief Occupancy from registered depth images, with a sensor model: the scene as the views
 * measured it, without the averaging of a TSDF (docs/architecture.md, "Unknown space").
 *
 * - **Obstacles** are the measured points. Each point is checked against the other views: a
 *   view whose rays around it measure it again (within see_through_sigmas · σ plus the target
 *   bound δ below, the views' own disagreement) counts a hit, one whose rays around it all pass
 *   behind it by more than that counts a miss (OctoMap's clamped log-odds model, without the
 *   clamp: hits and misses are counts of views). A point whose log-odds falls to 0 or below is
 *   discounted — it no longer occupies its cell, and getDiscountedPoints() says which and why;
 *   a point nothing contradicts stays an obstacle.
 * - **Free space** is what some ray passed, with its surface measured more than
 *   free_space_sigmas · σ beyond: certified per fine cell (a ray through its inscribed sphere,
 *   measured beyond its far corner), so a coarse cell is free only when all of it is. No return
 *   certifies nothing (the surface may be too close, dark or shiny), nor does space outside
 *   every image. Everything else is unknown.
 * - **Labels**: per-pixel labels (DepthView::labels, the target's id given by setTarget()), or
 *   without them the object whose surface (setSurfaces()) lies nearest, within segment_reach;
 *   the rest is background.
 * - **The target's uncertain surface**: the frames' poses and the sensor disagree about where
 *   the target's surface is. Points and unknown fine cells within the *target bound* δ of the
 *   target's surface, nearer it than any other object and off the support plane, count as the
 *   target: they block the palm and stop a closing finger (q_min), but never certify contact —
 *   only the target's surface points do (getTargetSurfacePoints()). δ is measured in prepare():
 *   the largest, over the views, 90th percentile of the distances of a view's target points to
 *   the target's surface, at least free_space_sigmas · σ at the target's depth, at most
 *   max_target_bound.
 *
 * Queries answer from what prepare() computed for a region and resolution (thread-safe);
 * other regions or resolutions are computed on the fly (correct, slower).
 */
class DepthViewOccupancySource : public OccupancySource
{
public:
  using Ptr = std::shared_ptr<DepthViewOccupancySource>;            ///< shared pointer
  using ConstPtr = std::shared_ptr<const DepthViewOccupancySource>; ///< shared pointer to const
  using Parameters = DepthViewOccupancyParameters;                  ///< settings

  DepthViewOccupancySource ();
  ~DepthViewOccupancySource () override;
  DepthViewOccupancySource (const DepthViewOccupancySource&) = delete;
  DepthViewOccupancySource& operator= (const DepthViewOccupancySource&) = delete;

  /** \brief Replaces the settings; false (logged, in getLastError()) when a value is not
   * finite, a margin is negative or the depth range is empty. Forgets prepare(). */
  bool setParameters (const Parameters& parameters);
  /** \brief The settings. */
  const Parameters& getParameters () const { return parameters_; }

  /** \brief Adds a view (its mixed pixels dropped, see Parameters::drop_mixed_pixels); false
   * (logged, in getLastError()) when the intrinsics are invalid, the depth or label image has the
   * wrong size, or the pose is not rigid. Forgets prepare(). */
  bool addView (const DepthView& view);
  /** \brief The views added. */
  const std::vector<DepthView>& getViews () const { return views_; }

  /** \brief The target: per-pixel label \a id, and (optional) its fused surface points (map
   * frame), which certify contact and anchor the target bound. Forgets prepare(). */
  void setTarget (std::uint32_t id, const std::vector<Eigen::Vector3f>& surface);
  /** \brief The objects' surfaces, for views without labels and for "nearer another object";
   * the target's is the one with the setTarget() id. Forgets prepare(). */
  void setSurfaces (const std::vector<LabelledSurface>& surfaces);
  /** \brief The plane the target stands on (n·x + d = 0, n pointing up, map frame) and the
   * height above it below which nothing joins the target. Forgets prepare(). */
  void setSupportPlane (const Eigen::Vector4f& plane, float clearance);
  /** \brief The target's fitted solid (cylinder: z of \a pose its axis, \a height along it;
   * sphere: \a radius), the model of all of it, seen or not: distances to the target are to
   * its surface points or to this solid, whichever is nearer, and unknown fine cells inside it
   * that the views saw only behind the target's surface are the target's hidden side. Forgets
   * prepare(). */
  void setTargetSolid (PrimitiveShape shape, const Eigen::Isometry3f& pose, float radius, float height);

  /** \brief Computes the evidence, labels, target bound and cells of \a region at
   * \a resolution, with fine cells \a subdivision times smaller (the queries' fast path).
   * \return false (logged, in getLastError()) for an empty or non-finite region, a resolution
   * ≤ 0, a subdivision outside [1, 8], or no view. */
  bool prepare (const Eigen::AlignedBox3f& region, float resolution, int subdivision);

  /** \brief What prepare() found. */
  struct Statistics
  {
    std::size_t mixed_pixels = 0;      ///< pixels of all views dropped as mixed (addView())
    std::size_t points = 0;            ///< measured points in the region
    std::size_t discounted = 0;        ///< of those, seen through by other views (not obstacles)
    std::size_t target_points = 0;     ///< labelled target
    std::size_t target_uncertain = 0;  ///< other points within the target bound, counted as target
    std::size_t unknown_as_target = 0; ///< unknown fine cells within the target bound, counted as target
    float target_bound = 0.f;          ///< δ, metres
    std::size_t coarse_cells = 0;      ///< non-free cells of the region
    std::size_t fine_cells = 0;        ///< non-free fine cells listed for them
  };
  /** \brief Counters of the last prepare(). */
  const Statistics& getStatistics () const { return statistics_; }

  /** \brief A measured point that other views contradict. */
  struct DiscountedPoint
  {
    Eigen::Vector3f point; ///< map frame
    std::uint32_t view;    ///< the view that measured it
    std::uint16_t hits;    ///< views that measured it (its own included)
    std::uint16_t misses;  ///< views whose rays passed clearly behind it
  };
  /** \brief The points of the prepared region that no longer occupy their cells, and why. */
  void getDiscountedPoints (std::vector<DiscountedPoint>& points) const;

  /** \brief Why the last setter or prepare() failed; empty after a success. */
  const std::string& getLastError () const { return last_error_; }

  bool getCells (const Eigen::AlignedBox3f& region, float resolution, bool include_unknown,
                 std::vector<OccupancyCell>& cells) const override;
  CellLabel labelAt (const Eigen::Vector3f& point_map, float resolution) const override;
  Eigen::AlignedBox3f bounds () const override { return bounds_; }
  /** \brief The setTarget() surface inside \a region; without one, the measured points labelled
   * target (not those of the uncertain surface). */
  void getTargetSurfacePoints (const Eigen::AlignedBox3f& region,
                               std::vector<Eigen::Vector3f>& points) const override;
  /** \brief A cell is in the target's shadow when some view measured a surface in front of it
   * and, in every such view, that surface is a target point. */
  void getTargetShadow (const std::vector<Eigen::Vector3i>& cells, float resolution,
                        std::vector<std::uint8_t>& in_shadow) const override;
  bool getSubCells (const std::vector<OccupancyCell>& coarse, float resolution, int subdivision,
                    bool include_unknown, std::vector<OccupancyCell>& fine,
                    std::vector<std::uint32_t>& begin) const override;

  struct Classification; ///< what prepare() computes (defined in the source)

private:
  bool fail (const char* where, const std::string& message);
  void forget ();
  const Classification* classificationFor (const Eigen::AlignedBox3f& region, float resolution,
                                           std::unique_ptr<Classification>& fresh) const;

  Parameters parameters_;
  std::vector<DepthView> views_;
  std::uint32_t target_id_ = 0;
  std::vector<Eigen::Vector3f> target_surface_;
  std::vector<LabelledSurface> surfaces_;
  bool has_solid_ = false;
  PrimitiveShape solid_shape_ = PrimitiveShape::CYLINDER;
  Eigen::Isometry3f solid_pose_ = Eigen::Isometry3f::Identity ();
  float solid_radius_ = 0.f, solid_height_ = 0.f;
  bool has_support_ = false;
  Eigen::Vector4f support_ = Eigen::Vector4f::Zero ();
  float support_clearance_ = 0.f;
  Eigen::AlignedBox3f bounds_;
  std::unique_ptr<Classification> prepared_;
  int prepared_subdivision_ = 1;
  Statistics statistics_;
  std::size_t mixed_pixels_ = 0;
  std::string last_error_;
};

} // namespace pcl
