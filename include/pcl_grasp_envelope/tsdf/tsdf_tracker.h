#pragma once

#include <pcl_grasp_envelope/common/camera_intrinsics.h>
#include <pcl_grasp_envelope/tsdf/multi_tsdf_map.h>
#include <pcl_grasp_envelope/tsdf/projective_frame.h>
#include <pcl_grasp_envelope/tsdf/sparse_tsdf_volume.h>

#include <Eigen/Geometry>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace pcl
{

class SurfaceRaycaster;

/** \brief How TSDFTracker aligns a frame with the model. */
enum class TSDFTrackingMethod
{
  /** \brief Point-to-plane ICP against the depth and normals SurfaceRaycaster renders from the
   * model at the predicted pose, with projective data association (KinectFusion). */
  POINT_TO_PLANE,
  /** \brief Direct SDF alignment: minimises the squared trilinear signed distance of the
   * model at the frame's transformed points, with its analytic gradient (SDF tracking). */
  SDF
};

/** \brief Robust weight of a residual r with scale c: HUBER w = min(1, c / |r|); TUKEY
 * w = (1 − (r / c)²)² for |r| < c, else 0. */
enum class TSDFTrackingLoss
{
  HUBER, ///< Huber
  TUKEY  ///< Tukey's biweight
};

/** \brief Outcome of TSDFTracker::track() for one frame. */
enum class TSDFTrackingStatus
{
  TRACKED,             ///< aligned with the model; integrate it at the pose
  FIRST_FRAME,         ///< the model was empty: the frame starts it at the predicted pose
  LOST_INVALID_FRAME,  ///< the frame is malformed or of another size than the first
  LOST_TOO_FEW_POINTS, ///< too few valid depth pixels, or too few matched the model
  LOST_RESIDUAL,       ///< the residual after alignment exceeds the threshold
  LOST_INLIERS,        ///< too small a share of the frame's points agree with the model
  LOST_MOTION          ///< the pose found lies too far from the prediction (a jump)
};

/** \brief Name of a status, e.g. "lost: residual". */
const char* trackingStatusName (TSDFTrackingStatus status);

/** \brief What TSDFTracker::track() found for one frame. */
struct TSDFTrackingResult
{
  std::size_t frame = 0; ///< number of the frame: track() calls since construction or reset(), from 0
  TSDFTrackingStatus status = TSDFTrackingStatus::LOST_INVALID_FRAME; ///< the outcome
  /** \brief The estimated camera-to-map pose (map frame, metres); for a lost frame the
   * prediction it started from. */
  Eigen::Isometry3f camera_to_map = Eigen::Isometry3f::Identity ();
  /** \brief The prediction (constant velocity or the given guess) the alignment started from. */
  Eigen::Isometry3f predicted = Eigen::Isometry3f::Identity ();
  float inlier_share = 0.f;       ///< share of the frame's valid points within the inlier distance
  float residual = 0.f;           ///< RMS residual of the matched points, metres
  int iterations = 0;             ///< Gauss–Newton iterations over all pyramid levels
  std::size_t valid_points = 0;   ///< valid depth pixels of the frame in range (finest level)
  std::size_t matched_points = 0; ///< points with a model correspondence at the final pose
  std::string reason;             ///< why the frame was lost; empty when tracked

  /** \brief True when the frame may be integrated at camera_to_map (TRACKED, FIRST_FRAME). */
  bool isTracked () const
  {
    return status == TSDFTrackingStatus::TRACKED || status == TSDFTrackingStatus::FIRST_FRAME;
  }
};

/** \brief Settings of TSDFTracker (defaults measured on 7-Scenes and simulator sequences). */
struct TSDFTrackerParameters
{
  /** \brief The formulation (default: direct SDF alignment, see docs/architecture.md). */
  TSDFTrackingMethod method = TSDFTrackingMethod::SDF;
  /** \brief Levels of the depth pyramid (each halves the resolution), ≥ 1. */
  int pyramid_levels = 3;
  /** \brief Pixel stride of every level's points (and of the point-to-plane model image):
   * 1 uses every pixel, 2 every second in u and v. */
  int pixel_step = 2;
  /** \brief Gauss–Newton iterations per level, finest first (missing levels: the last entry). */
  std::vector<int> iterations = {4, 6, 10};
  TSDFTrackingLoss loss = TSDFTrackingLoss::HUBER; ///< robust weight
  float loss_scale = 0.01f;                        ///< robust weight scale c, metres
  /** \brief Weight a point at depth z by min(1, (1 m / z)²) (structured-light depth noise grows
   * with z²), as SparseTSDFVolumeParameters::depth_weighting does for integration. */
  bool depth_weighting = true;
  /** \brief Point-to-plane: a frame point and its projected model point farther apart are not
   * matched, metres (at the finest level; doubled per coarser level). */
  float max_correspondence_distance = 0.05f;
  /** \brief A matched point with |residual| below this is an inlier, metres. */
  float inlier_distance = 0.02f;
  /** \brief Fewest valid depth pixels, as a share of the image. */
  float min_valid_share = 0.05f;
  /** \brief Fewest inliers, as a share of the valid depth pixels. */
  float min_inlier_share = 0.25f;
  /** \brief Largest RMS residual of the matched points, metres. */
  float max_residual = 0.02f;
  /** \brief Largest translation between the prediction and the result, metres (grown by one
   * step per consecutive lost frame, up to three). */
  float max_translation_jump = 0.15f;
  /** \brief Largest rotation between the prediction and the result, radians (grown like the
   * translation). */
  float max_rotation_jump = 0.35f;
  float min_depth = 0.1f; ///< nearer pixels are ignored, metres
  float max_depth = 4.0f; ///< farther pixels are ignored, metres
  /** \brief Predict from the last two tracked poses (constant velocity) rather than the last. */
  bool constant_velocity = true;
  /** \brief Threads (OpenMP); 0: OpenMP's default. */
  int num_threads = 0;
};

/** \brief Camera tracking against a TSDF model: the camera-to-map pose of a new depth frame,
 * coarse to fine over a depth pyramid with robust (Huber or Tukey) Gauss–Newton steps, by
 * point-to-plane ICP against the rendered model or by direct SDF alignment
 * (TSDFTrackingMethod).
 *
 * Usage: setInputVolume() (one SparseTSDFVolume) or setInputMap() (a MultiTSDFMap: the
 * background and every object instance together), optionally setInitialPose(), then per frame
 * track(); integrate the frame at the result's pose only when it is tracked. The tracker reads
 * the model (shared, const) and never changes it; it picks up what was integrated between
 * calls. Without a guess the prediction is the last tracked pose moved by the last motion
 * (constant velocity); with one (e.g. a robot's forward kinematics) the guess.
 *
 * A frame is lost, not tracked, when it is malformed or of another size than the first frame,
 * has fewer valid depth pixels than TSDFTrackerParameters::min_valid_share, or when after the
 * alignment its residual, its inlier share or its distance from the prediction exceed the
 * thresholds; the result names the frame and the reason, which is also logged (PCL_ERROR) and
 * kept in getLastError(). After a loss the prediction restarts from the last tracked pose
 * without velocity, so tracking recovers when the camera returns near it.
 */
class TSDFTracker
{
public:
  using Ptr = std::shared_ptr<TSDFTracker>;            ///< shared pointer
  using ConstPtr = std::shared_ptr<const TSDFTracker>; ///< shared pointer to const
  using Parameters = TSDFTrackerParameters;            ///< settings

  /** \brief Throws pcl::BadArgumentException for invalid parameters (see setParameters()). */
  explicit TSDFTracker (const Parameters& parameters = Parameters ());
  ~TSDFTracker ();
  TSDFTracker (const TSDFTracker&) = delete;
  TSDFTracker& operator= (const TSDFTracker&) = delete;

  /** \brief Replaces the settings; throws pcl::BadArgumentException when the pyramid has no
   * level, an iteration count or threshold is not positive, or the depth range is empty. */
  void setParameters (const Parameters& parameters);
  /** \brief The settings. */
  const Parameters& getParameters () const { return parameters_; }
  /** \brief Selects the formulation (TSDFTrackerParameters::method). */
  void setMethod (TSDFTrackingMethod method) { parameters_.method = method; }

  /** \brief Tracks against one volume (forgets a map or volume given before). */
  void setInputVolume (const SparseTSDFVolume::ConstPtr& volume);
  /** \brief Tracks against a semantic map: its background and all its instances (instances
   * created later are picked up by the next track()). */
  void setInputMap (const MultiTSDFMap::ConstPtr& map);

  /** \brief Pose predicted for the first frame (default identity); also restarts tracking
   * from it (as reset()). */
  void setInitialPose (const Eigen::Isometry3f& camera_to_map);

  /** \brief Forgets the frames tracked so far (the frame count restarts at 0, the prediction
   * at the initial pose). */
  void reset ();

  /** \brief Tracks \a frame from the constant-velocity prediction (see the class).
   * \param[in] frame depth and intrinsics (its camera_to_map is ignored)
   * \param[out] result pose, status and figures of the frame
   * \return true when the frame is tracked (result.isTracked()); false when it is lost, with
   * the reason logged and in getLastError() and result.reason, or when there is no model. */
  bool track (const ProjectiveFrame& frame, TSDFTrackingResult& result);

  /** \brief Tracks \a frame starting from \a guess (camera-to-map), e.g. kinematic poses to
   * refine; the motion limits apply around the guess.
   * \param[in] frame depth and intrinsics (its camera_to_map is ignored)
   * \param[in] guess the predicted camera-to-map pose (rigid)
   * \param[out] result pose, status and figures of the frame
   * \return as track(const ProjectiveFrame&, TSDFTrackingResult&) */
  bool track (const ProjectiveFrame& frame, const Eigen::Isometry3f& guess, TSDFTrackingResult& result);

  /** \brief The last tracked pose (the initial pose before any). */
  const Eigen::Isometry3f& getLastTrackedPose () const { return last_pose_; }
  /** \brief Frames lost in a row since the last tracked one. */
  std::size_t getConsecutiveLost () const { return consecutive_lost_; }
  /** \brief Why the last track() lost its frame; empty after a tracked frame. */
  const std::string& getLastError () const { return last_error_; }

private:
  struct Level;
  bool run (const ProjectiveFrame& frame, const Eigen::Isometry3f& guess, bool given,
            TSDFTrackingResult& result);
  bool lose (TSDFTrackingResult& result, TSDFTrackingStatus status, const std::string& reason);
  void syncModel ();
  bool modelEmpty () const;
  // One Gauss–Newton step at one level; false when too few points matched.
  bool step (const Level& level, float max_distance, Eigen::Isometry3f& pose, std::size_t& matched) const;
  void evaluate (const Level& level, float max_distance, const Eigen::Isometry3f& pose, std::size_t& matched,
                 std::size_t& inliers, double& sum_squares) const;
  bool correspondence (const Eigen::Vector3f& x, float max_distance, float& r, Eigen::Vector3f& n) const;

  Parameters parameters_;
  SparseTSDFVolume::ConstPtr volume_;
  MultiTSDFMap::ConstPtr map_;
  std::vector<SparseTSDFVolume::ConstPtr> volumes_; // what the SDF method queries, finest first
  std::uint64_t synced_structure_ = ~std::uint64_t (0);
  std::unique_ptr<SurfaceRaycaster> raycaster_;

  // Model image of the point-to-plane method, rendered at the prediction.
  CameraIntrinsics model_intrinsics_;
  Eigen::Isometry3f model_map_to_camera_ = Eigen::Isometry3f::Identity ();
  std::vector<Eigen::Vector3f> model_points_, model_normals_; // map frame, NaN: no surface

  Eigen::Isometry3f initial_pose_ = Eigen::Isometry3f::Identity ();
  Eigen::Isometry3f last_pose_ = Eigen::Isometry3f::Identity ();
  Eigen::Isometry3f previous_pose_ = Eigen::Isometry3f::Identity ();
  std::size_t tracked_ = 0; // tracked frames since the last loss (velocity needs two)
  std::size_t frames_ = 0;
  std::size_t consecutive_lost_ = 0;
  int width_ = 0, height_ = 0; // size of the first frame
  std::string last_error_;
};

} // namespace pcl
