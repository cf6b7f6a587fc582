#pragma once

#include <pcl_grasp_envelope/common/camera_intrinsics.h>
#include <pcl_grasp_envelope/common/occupancy_source.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

namespace pcl
{

/** \brief What never-observed cells do to a line of sight (docs/architecture.md, "Next best
 * view"). */
enum class UnknownVisibility
{
  /** \brief Unknown cells inside the source's bounds block the view of cells behind them, as
   * they may hold surface: a view is credited only with the cells it is sure to see (the
   * default). */
  OCCLUDES,
  /** \brief Unknown cells are transparent: a view is credited with every cell that no
   * occupied cell hides (optimistic: what it would see if the unknown space were empty). */
  TRANSPARENT
};

/** \brief One viewpoint the planner evaluated. */
struct NextBestViewCandidate
{
  /** \brief Camera-to-map pose, camera optical frame (z towards the target centre, x right,
   * y down: the convention of SensorFrame::camera_to_map). */
  Eigen::Isometry3f camera_to_map = Eigen::Isometry3f::Identity ();
  /** \brief Distance from the camera to the target centre, metres. */
  float radius = 0.f;
  /** \brief Elevation of the camera above the plane through the target centre normal to the
   * up direction, radians (0 when no up direction is set). */
  float elevation = 0.f;
  /** \brief Smallest angle at the target centre between this viewpoint and a current camera
   * position, radians (π when no current camera is set). */
  float separation = 0.f;
  /** \brief Blocking cells this view observes. */
  std::size_t observed = 0;
  /** \brief observed divided by the number of distinct blocking cells, in [0, 1]. */
  float observed_share = 0.f;
};

/** \brief Lines of sight from the admissible candidates to the blocking cells, by what became
 * of them. Complete when no candidate observes a blocking cell; otherwise partial, as the
 * evaluation of a candidate that cannot be ranked stops early. */
struct NextBestViewSightCounts
{
  std::size_t seen = 0;              ///< reached the cell
  std::size_t occluded_occupied = 0; ///< stopped by an occupied cell
  std::size_t occluded_unknown = 0;  ///< stopped by an unknown cell (UnknownVisibility::OCCLUDES)
  std::size_t out_of_view = 0;       ///< the cell lies outside the field of view
  std::size_t out_of_range = 0;      ///< the cell's depth lies outside the sensor range
};

/** \brief What NextBestViewPlanner::compute() found. */
struct NextBestViewResult
{
  /** \brief True when some candidate observes at least one blocking cell; best is then that
   * view, else best is meaningless and reason says why. */
  bool found = false;
  /** \brief The best view: most blocking cells observed; ties go to the view farthest from
   * the current cameras, then to the nearer radius. */
  NextBestViewCandidate best;
  /** \brief Indices (into the blocking cells as set) of the cells the best view observes;
   * a duplicate of a cell is listed with it. */
  std::vector<std::size_t> best_observed_cells;
  /** \brief The top-k admissible candidates, best first (at most getTopK(); ranked even when
   * none observes anything), with exact counts. */
  std::vector<NextBestViewCandidate> ranked;
  /** \brief The current camera positions, each looking at the target centre, evaluated like
   * the candidates (in the order set; their separation is 0). */
  std::vector<NextBestViewCandidate> current_views;
  std::size_t num_blocking_cells = 0; ///< distinct blocking cells (map grid cells)
  std::size_t num_candidates = 0;     ///< viewpoints sampled (radii × directions)
  std::size_t num_admissible = 0;     ///< of those, in free space and far enough from current views
  std::size_t rejected_occupied = 0;  ///< rejected: the camera is in an occupied cell
  std::size_t rejected_unknown = 0;   ///< rejected: the camera is in unknown space inside the source's bounds
  std::size_t rejected_separation = 0; ///< rejected: closer to a current view than the minimum separation
  /** \brief What became of the lines of sight (see NextBestViewSightCounts). When found is
   * false and occluded_unknown is not zero, unknown space hides the cells: with
   * UnknownVisibility::TRANSPARENT some view may see them. */
  NextBestViewSightCounts sights;
  /** \brief Why found is false, in words for a user (empty when found). */
  std::string reason;
};

/** \brief Proposes the next camera position when unknown (never-observed) cells block the best
 * grasp postures: the viewpoint, on spheres about the target within the sensor's range, that
 * observes most of those cells (docs/architecture.md, "Next best view").
 *
 * Candidates lie on getNumRadii() spheres about the target centre, evenly spread over the
 * range, in getNumDirections() Fibonacci directions (restricted to elevations of at least
 * getMinElevation() when an up direction is set), each camera looking at the target centre. A
 * blocking cell counts as observed from a candidate when its centre is inside the field of view,
 * its depth inside the sensor range, and the straight line from the camera to it crosses no
 * occupied cell of the source (nor, with UnknownVisibility::OCCLUDES, an unknown cell inside
 * the source's bounds): an Amanatides–Woo traversal of the map grid. Space outside the source's
 * bounds() is taken as empty: nothing was ever seen there, and a camera may go there. A
 * candidate inside an occupied cell, or inside unknown space within the bounds, is rejected.
 *
 * \code
 * pcl::NextBestViewPlanner planner;
 * planner.setOccupancySource (occupancy);        // e.g. SceneModel::getOccupancySource()
 * planner.setResolution (0.01f);
 * planner.setBlockingCells (blocking_centres);   // map frame, metres
 * planner.setTargetCenter (target.center ());
 * planner.setUpVector (Eigen::Vector3f::UnitZ ());
 * planner.setCurrentCameraPositions (positions);
 * pcl::NextBestViewResult nbv;
 * if (planner.compute (nbv) && nbv.found)
 *   move_camera_to (nbv.best.camera_to_map);
 * \endcode
 *
 * One object per thread; the source is only queried (const).
 */
class NextBestViewPlanner
{
public:
  using Ptr = std::shared_ptr<NextBestViewPlanner>;            ///< shared pointer
  using ConstPtr = std::shared_ptr<const NextBestViewPlanner>; ///< shared pointer to const

  /** \brief The scene: occupied cells occlude, unknown cells may (setUnknownVisibility()). */
  void setOccupancySource (const OccupancySource::ConstPtr& source) { source_ = source; }
  /** \brief The scene, as set. */
  const OccupancySource::ConstPtr& getOccupancySource () const { return source_; }

  /** \brief Cell size of the map-aligned grid the visibility is traced in, metres (the
   * collision map's resolution; default 0.01). */
  void setResolution (float resolution) { resolution_ = resolution; }
  /** \brief Cell size of the traced grid, metres. */
  float getResolution () const { return resolution_; }

  /** \brief The unknown cells that block the best candidate postures, by any point inside
   * each (their centres, say), map frame, metres. Points in the same grid cell count once. */
  void setBlockingCells (const std::vector<Eigen::Vector3f>& points) { blocking_ = points; }
  /** \brief The blocking cells as cells of the map-aligned grid of size \a resolution
   * (metres), e.g. from OccupancySource::getCells(): sets their centres (any label counts).
   * \param[in] cells grid cells (indices)
   * \param[in] resolution their grid's cell size, metres (normally getResolution()) */
  void setBlockingCells (const std::vector<OccupancyCell>& cells, float resolution)
  {
    blocking_.clear ();
    for (const auto& c : cells)
      blocking_.push_back ((c.index.cast<float> () + Eigen::Vector3f::Constant (0.5f)) * resolution);
  }
  /** \brief The blocking cells, as set. */
  const std::vector<Eigen::Vector3f>& getBlockingCells () const { return blocking_; }

  /** \brief The point every candidate camera looks at, the centre of its spheres (the target
   * object's centre), map frame, metres. */
  void setTargetCenter (const Eigen::Vector3f& center) { target_ = center; }
  /** \brief The target centre, as set. */
  const Eigen::Vector3f& getTargetCenter () const { return target_; }

  /** \brief Depth range of the sensor, metres (default [0.5, 1.5]: where a PrimeSense-class
   * sensor such as the Kinect v1 or the Asus Xtion measures with centimetre accuracy; they
   * report depth from about 0.5 m to 3.5 m, but the error grows with the square of the
   * depth). A cell counts only when its depth along the optical axis lies in the range. */
  void setSensorRange (float min_depth, float max_depth)
  {
    min_depth_ = min_depth;
    max_depth_ = max_depth;
  }
  /** \brief Nearest depth the sensor measures, metres. */
  float getMinDepth () const { return min_depth_; }
  /** \brief Farthest depth counted, metres. */
  float getMaxDepth () const { return max_depth_; }

  /** \brief Field of view from pinhole intrinsics: a cell counts when its centre projects
   * inside the image (default CameraIntrinsics::primeSenseDefault(), about 63° × 49°). Clears a
   * cone set by setFieldOfViewHalfAngle(). */
  void setIntrinsics (const CameraIntrinsics& intrinsics)
  {
    intrinsics_ = intrinsics;
    cone_half_angle_ = 0.f;
  }
  /** \brief The intrinsics (used while no cone is set). */
  const CameraIntrinsics& getIntrinsics () const { return intrinsics_; }

  /** \brief Field of view as a cone about the optical axis, half-angle in radians in (0, π/2);
   * 0 (the default) uses the intrinsics instead. */
  void setFieldOfViewHalfAngle (float half_angle) { cone_half_angle_ = half_angle; }
  /** \brief The cone's half-angle, radians (0: the intrinsics decide). */
  float getFieldOfViewHalfAngle () const { return cone_half_angle_; }

  /** \brief Up direction of the map frame (any length; zero, the default, when unknown). When
   * set, candidates lie at elevations of at least getMinElevation() and the cameras keep
   * their image's y axis pointing down along it. */
  void setUpVector (const Eigen::Vector3f& up) { up_ = up; }
  /** \brief The up direction, as set. */
  const Eigen::Vector3f& getUpVector () const { return up_; }

  /** \brief Lowest elevation of a candidate above the plane through the target centre normal
   * to the up direction, radians in [−π/2, π/2) (default 0: no view from below the target's
   * centre, so none from below its support). Ignored without an up direction. */
  void setMinElevation (float radians) { min_elevation_ = radians; }
  /** \brief Lowest candidate elevation, radians. */
  float getMinElevation () const { return min_elevation_; }

  /** \brief Positions of the cameras that already observed the scene, map frame, metres: ties
   * in the number of observed cells go to the candidate farthest from them, and they are
   * evaluated too (NextBestViewResult::current_views). */
  void setCurrentCameraPositions (const std::vector<Eigen::Vector3f>& positions) { current_ = positions; }
  /** \brief The current camera positions, as set. */
  const std::vector<Eigen::Vector3f>& getCurrentCameraPositions () const { return current_; }

  /** \brief Candidates whose angle to a current camera position, at the target centre, is
   * below this are rejected, radians (default 0: none). */
  void setMinViewSeparation (float radians) { min_separation_ = radians; }
  /** \brief Minimum angle to the current views, radians. */
  float getMinViewSeparation () const { return min_separation_; }

  /** \brief Number of sphere radii, evenly spread: radius i of n is min + (i + ½)·(max − min)/n
   * (default 3: 0.67, 1.0 and 1.33 m for the default range). */
  void setNumRadii (int n) { num_radii_ = n; }
  /** \brief Number of sphere radii. */
  int getNumRadii () const { return num_radii_; }

  /** \brief Number of view directions per sphere, a Fibonacci set over the admissible
   * elevations (default 200: about 10° apart on the upper hemisphere). */
  void setNumDirections (int n) { num_directions_ = n; }
  /** \brief Number of view directions per sphere. */
  int getNumDirections () const { return num_directions_; }

  /** \brief Radius about a candidate camera that must hold no occupied cell (nor unknown
   * space inside the bounds), metres (default 0: only the camera's own cell). */
  void setCameraClearance (float radius) { clearance_ = radius; }
  /** \brief Clearance radius about the camera, metres. */
  float getCameraClearance () const { return clearance_; }

  /** \brief What unknown cells do to a line of sight (default UnknownVisibility::OCCLUDES). */
  void setUnknownVisibility (UnknownVisibility visibility) { unknown_visibility_ = visibility; }
  /** \brief The unknown-visibility rule. */
  UnknownVisibility getUnknownVisibility () const { return unknown_visibility_; }

  /** \brief Number of ranked candidates to return (default 5, at least 1). */
  void setTopK (int k) { top_k_ = k; }
  /** \brief Number of ranked candidates returned. */
  int getTopK () const { return top_k_; }

  /** \brief Largest number of cells of the visibility grid fetched from the source (default
   * 64 M: a 4 m cube at 1 cm); a larger region is an error. */
  void setMaxGridCells (std::size_t n) { max_grid_cells_ = n; }
  /** \brief Largest visibility grid, cells. */
  std::size_t getMaxGridCells () const { return max_grid_cells_; }

  /** \brief Samples the candidates, traces their lines of sight to the blocking cells and
   * ranks them.
   * \param[out] result the best view, the ranking and the counts; a result with found = false
   * (no candidate observes a blocking cell, or none is admissible) is a success, its reason
   * says why
   * \return false with getLastError() on bad input: no source, no blocking cells, a value
   * that is not finite, resolution ≤ 0, a range not 0 < min < max, invalid intrinsics or
   * cone, too few radii, directions or top-k, or a source query that fails. */
  bool compute (NextBestViewResult& result);

  /** \brief Why the last compute() failed (empty after a success). */
  const std::string& getLastError () const { return last_error_; }

  /** \brief The camera-to-map pose of a camera at \a position looking at \a target (optical
   * frame: z forward, x right, y down), with y along −\a up projected normal to the view
   * (image rows go down); any roll when \a up is zero or along the view.
   * \param[in] position camera centre, map frame, metres
   * \param[in] target point on the optical axis, map frame, metres (≠ position)
   * \param[in] up up direction of the map frame (any length, zero: unknown) */
  static Eigen::Isometry3f lookingAt (const Eigen::Vector3f& position, const Eigen::Vector3f& target,
                                      const Eigen::Vector3f& up);

private:
  bool fail (const std::string& message);

  OccupancySource::ConstPtr source_;
  float resolution_ = 0.01f;
  std::vector<Eigen::Vector3f> blocking_;
  Eigen::Vector3f target_ = Eigen::Vector3f::Zero ();
  float min_depth_ = 0.5f;
  float max_depth_ = 1.5f;
  CameraIntrinsics intrinsics_ = CameraIntrinsics::primeSenseDefault ();
  float cone_half_angle_ = 0.f;
  Eigen::Vector3f up_ = Eigen::Vector3f::Zero ();
  float min_elevation_ = 0.f;
  std::vector<Eigen::Vector3f> current_;
  float min_separation_ = 0.f;
  int num_radii_ = 3;
  int num_directions_ = 200;
  float clearance_ = 0.f;
  UnknownVisibility unknown_visibility_ = UnknownVisibility::OCCLUDES;
  int top_k_ = 5;
  std::size_t max_grid_cells_ = std::size_t (64) << 20;
  std::string last_error_;
};

} // namespace pcl
