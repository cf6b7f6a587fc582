#pragma once

#include <pcl_grasp_envelope/common/cancellation.h>
#include <pcl_grasp_envelope/common/depth_sensor_noise.h>
#include <pcl_grasp_envelope/envelope/collision_map.h>
#include <pcl_grasp_envelope/envelope/depth_view_occupancy_source.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_diagnosis.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_primitive.h>
#include <pcl_grasp_envelope/envelope/grasp_sample_state.h>
#include <pcl_grasp_envelope/envelope/gripper_model.h>
#include <pcl_grasp_envelope/io/frame_source.h>
#include <pcl_grasp_envelope/pipeline/next_best_view.h>
#include <pcl_grasp_envelope/pipeline/scene_model.h>
#include <pcl_grasp_envelope/pipeline/view_alignment.h>
#include <pcl_grasp_envelope/segmentation/target_primitive_fitting.h>
#include <pcl_grasp_envelope/tsdf/tsdf_tracker.h>

#include <pcl/PolygonMesh.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Geometry>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace pcl
{

/** \brief How the pipeline picks the object to grasp. */
enum class TargetSelection
{
  SCENE_CENTRE, ///< the object nearest the cameras' viewing axes (what the cameras look at)
  LABEL,        ///< the instance with a given id (labelled sources)
  NEAR_POINT    ///< the object whose surface is nearest a given point (map frame)
};

/** \brief What the collision pass of the pipeline reads the scene from. */
enum class OccupancyModel
{
  /** The fused frames' depth images with the sensor model (DepthViewOccupancySource): measured
   * points are obstacles unless other views see through them, free space is what rays passed,
   * and the target's uncertain surface counts as the target. The default. */
  DEPTH_VIEWS,
  /** The fused maps' cells (TSDF voxels, evidence voxels and per-voxel free space). */
  FUSED_MAP
};

/** \brief Settings of a GraspEnvelopePipeline run. */
struct GraspEnvelopePipelineParameters
{
  /** \brief Cell size of the collision map and of the background TSDF, metres. */
  float resolution = 0.01f;
  /** \brief Voxel size of the per-object TSDFs of labelled sources, metres. */
  float object_voxel_size = 0.005f;
  /** \brief Depth beyond which measurements are ignored, metres. */
  float max_depth = 3.0f;
  /** \brief The gripper (default: the paper's Velvet Fingers). */
  GripperModel gripper = GripperModel::velvetFingers ();
  /** \brief Sample grid sized to the target and the gripper (fitSampleGrid()) instead of the
   * paper's fixed 0.1–0.3 m distances and ±0.1 m heights (default false: the paper's grid).
   * Needed for grippers with short fingers and for small objects. */
  bool fit_sample_grid = false;
  /** \brief Envelopes to extract (top-N, disjoint). */
  std::size_t max_envelopes = 5;
  /** \brief How the target is chosen among the objects found. */
  TargetSelection target_selection = TargetSelection::SCENE_CENTRE;
  std::uint32_t target_label = 0;                          ///< for TargetSelection::LABEL
  Eigen::Vector3f target_point = Eigen::Vector3f::Zero (); ///< for TargetSelection::NEAR_POINT, map frame
  /** \brief NEAR_POINT takes the object with the surface point nearest target_point and fails
   * when that point is farther than this, metres, unless target_point lies inside the object's
   * bounding box (default 0.05: a point picked on an object's surface, with the sensor's noise
   * and the map's resolution, lies within a few centimetres of it; farther points name no
   * object). */
  float target_search_radius = 0.05f;
  /** \brief Up direction of the map frame for sources with poses; sources without poses get
   * it from the largest plane (the support), oriented towards the camera. */
  Eigen::Vector3f up = Eigen::Vector3f::UnitZ ();
  /** \brief Fuse labelled sources into a semantic MultiTSDFMap (default); false treats every
   * source as unlabelled (one TSDF, objects by support-plane removal and clustering). */
  bool use_instance_labels = true;
  /** \brief Whether never-observed space is occupied for the palm and for the fingers
   * (GraspEnvelopeEstimation::setUnknownPolicy). Default true for both (conservative): the
   * maps certify free space per voxel, only where some frame's ray passed in front of its
   * measured depth, so a posture is valid only in space the sensor saw empty and cannot
   * reach into what hides behind the objects. False for both is the optimistic rule
   * (pcl_ge_pipeline --unknown-free). */
  bool palm_unknown_occupied = true;
  bool fingers_unknown_occupied = true; ///< as palm_unknown_occupied, for the fingers
  /** \brief How deep inside a finger a target point must lie to certify contact, metres
   * (GraspEnvelopeEstimation::setContactInset; default its kDefaultContactInset, 3 mm).
   * Raise it when the poses or the depth are less certain than that: a posture then counts as
   * touching only if its fingers overlap the measured surface by at least this much, so a
   * surface displaced by less still meets them. Must be finite, ≥ 0 and below half the
   * gripper's smallest finger dimension. */
  float contact_inset = 0.003f;
  /** \brief Empty-scene frames (the same cameras with nothing on the support) for sources
   * without instance labels: points they measured are background, never objects. Null (the
   * default) for none; opened and read to the end by compute(). */
  FrameSource::Ptr background_source;
  /** \brief Where collision maps are cached (empty: precompute every run, keep nothing). */
  std::string cache_directory;
  /** \brief When fewer envelopes than asked are found and unknown cells block otherwise valid
   * samples, propose the next camera view with NextBestViewPlanner (step "next view";
   * default true). */
  bool propose_next_view = true;
  /** \brief Sensor depth range for the proposed view, metres (default 0.5–1.5, a
   * PrimeSense-class camera at grasping distance). */
  float next_view_min_range = 0.5f;
  float next_view_max_range = 1.5f; ///< see next_view_min_range
  /** \brief Align the cameras' views to each other before fusing them (ViewAlignment; step
   * "align views"; default false): the frames are grouped by camera (SensorFrame::camera; each
   * frame is its own view when the source has no camera numbers), the first frame of each
   * camera is registered to the cameras before it, the first camera stays fixed, and every
   * frame and empty-scene frame of a camera gets its correction. A refused alignment fails
   * the run. For fixed rigs whose calibrations disagree by centimetres. */
  bool align_views = false;
  /** \brief Settings of the view alignment (see align_views). */
  ViewAlignmentParameters view_alignment;
  /** \brief Track the camera against the map (TSDFTracker: the background and all object maps
   * of a semantic map together) when the source has no poses (default true; false: a static
   * camera, every frame at the identity). Frames tracking loses are not fused. */
  bool track_camera = true;
  /** \brief Track also when the source has poses: from each frame's pose as the guess when
   * refine_poses is set (kinematic poses off by millimetres), else from the first frame's pose
   * (which places the map) on, ignoring the others. */
  bool track_with_poses = false;
  bool refine_poses = false; ///< track from the source's poses as guesses (implies tracking)
  /** \brief Settings of the tracker (its depth range is the pipeline's max_depth). */
  TSDFTrackerParameters tracker;
  /** \brief Where the collision pass reads the scene from (default: the depth views). */
  OccupancyModel occupancy_model = OccupancyModel::DEPTH_VIEWS;
  /** \brief The sensor's depth noise, for the depth views' evidence and free space (default:
   * structured light, the Xtion / Kinect v1). */
  DepthSensorNoise sensor_noise;
  /** \brief At most this many fused frames are kept as depth views (an even spread of the
   * sequence when there are more; default 30). */
  std::size_t max_depth_views = 30;
};

/** \brief Wall time of one stage, milliseconds. */
struct PipelineStageTime
{
  std::string name; ///< the stage, e.g. "fuse" (GraspEnvelopePipeline::compute lists them)
  double ms = 0.0;  ///< wall time, milliseconds
};

/** \brief What a pipeline run produced. */
struct GraspEnvelopePipelineResult
{
  std::size_t num_frames = 0; ///< frames read from the source (fused or not)
  bool labelled = false;      ///< fused into a MultiTSDFMap (per-object maps)
  bool has_poses = true;      ///< false: static camera, map frame = first camera frame
  /** \brief Up direction of the map frame (unit): the parameters' one for sources with poses,
   * else the support plane's normal. */
  Eigen::Vector3f up = Eigen::Vector3f::UnitZ ();
  std::vector<PipelineObject> objects;  ///< the objects found (SceneModel::findObjects)
  std::uint32_t target_id = 0;          ///< id of the chosen object
  TargetPrimitive target;               ///< the primitive fitted to it
  GraspEnvelopePrimitive primitive;     ///< the sample grid S posed on the target (map frame)
  std::vector<GraspEnvelope> envelopes; ///< best first
  std::size_t valid_samples = 0;        ///< valid samples of the collision pass
  /** \brief The collision pass's state of every sample of `primitive` (linear-index order). */
  std::vector<GraspSampleState> sample_states;
  std::string reason; ///< why there are fewer envelopes than asked (empty otherwise)
  /** \brief Per-rule counts of the collision pass and where blocking unknown cells lie. */
  GraspEnvelopeDiagnosis diagnosis;
  /** \brief Frames kept as depth views for the occupancy (OccupancyModel::DEPTH_VIEWS; 0 with
   * the fused map's occupancy). */
  std::size_t depth_views = 0;
  /** \brief What the depth views' occupancy found: points, discounted points, the target bound. */
  DepthViewOccupancySource::Statistics depth_view_statistics;
  /** \brief True when a next view was planned (see GraspEnvelopePipelineParameters::propose_next_view);
   * next_view then holds the planner's answer (next_view.found: some view sees blocking cells). */
  bool next_view_planned = false;
  NextBestViewResult next_view; ///< the proposed next camera view, when next_view_planned
  /** \brief Whether unknown cells hid lines of sight in the plan that produced next_view
   * (first tried; when no view is found that way, unknown space is looked through). */
  bool next_view_unknown_occludes = true;
  /** \brief True when the views were aligned (GraspEnvelopePipelineParameters::align_views with
   * at least two views); view_alignment then holds one residual per view. */
  bool views_aligned = false;
  ViewAlignmentResult view_alignment; ///< the corrections and residuals, when views_aligned
  std::vector<int> view_cameras;      ///< camera number of each view of view_alignment (−1: none)
  std::string collision_map_origin;   ///< "cache <path>", "precomputed, cached in <path>" or "precomputed"
  double occupancy_ms = 0.0;          ///< of the estimation: fetching the scene cells in reach
  double collision_ms = 0.0;          ///< of the estimation: collision pass
  std::size_t cells_in_reach = 0;     ///< occupied / unknown scene cells in the primitive's reach
  std::size_t target_cells = 0;       ///< of those, target cells
  double box_search_ms = 0.0;         ///< of the estimation: box search
  /** \brief The fused scene surface, map frame, with a per-vertex "label" (object id, 0 for
   * the background) and "rgb" (the object's color). */
  pcl::PolygonMesh::Ptr mesh;
  std::vector<PipelineStageTime> stages; ///< wall time of each stage, in order
  /** \brief Camera-to-map poses of the fused frames (for framing views). */
  std::vector<Eigen::Isometry3f> camera_poses;
  /** \brief Timestamps of the fused frames (SensorFrame::timestamp), one per camera_poses entry. */
  std::vector<double> camera_timestamps;
  bool tracked = false; ///< true when the camera was tracked against the map (see track_camera)
  /** \brief Frames tracking lost (not fused): their tracking results (frame = position in the
   * source, from 0). */
  std::vector<TSDFTrackingResult> lost_frames;

  /** \brief The object with id \a id, or null.
   * \param[in] id an object id (PipelineObject::id) */
  const PipelineObject* object (std::uint32_t id) const;
  /** \brief Sum of the stage times, milliseconds. */
  double totalMs () const;
};

/** \brief The end-to-end job (paper Sec. III on fused maps), in named steps:
 *
 * 1. open the source (stage "open source");
 * 2. with align_views, read all frames and align the cameras' views (stage "align views");
 *    then fuse the frames into a SceneModel: a LabelledSceneModel (semantic MultiTSDFMap) when the
 *    source has instance labels, an UnlabelledSceneModel (one SparseTSDFVolume) otherwise
 *    (stages "read frames", "fuse"; "background" when empty-scene frames are given);
 * 3. mesh the fused surface (stage "mesh");
 * 4. find the objects: map instances, or clusters above the support plane (stage "objects");
 * 5. choose the target (TargetSelection; stage "target");
 * 6. fit its primitive with TargetPrimitiveFitting (stage "fit primitive");
 * 7. obtain the collision map through a CollisionMapCache (stage "collision map");
 * 8. extract the top-N envelopes with GraspEnvelopeEstimation (stage "envelopes");
 * 9. when fewer envelopes than asked are found and unknown cells block otherwise valid
 *    samples, propose the next camera view (NextBestViewPlanner; stage "next view").
 *
 * \code
 * pcl::SimulatorFrameSource source;
 * pcl::GraspEnvelopePipeline pipeline;
 * pcl::GraspEnvelopePipelineResult result;
 * if (!pipeline.compute (source, result)) std::cerr << pipeline.getLastError () << "\n";
 * \endcode
 */
class GraspEnvelopePipeline
{
public:
  using Ptr = std::shared_ptr<GraspEnvelopePipeline>;            ///< shared pointer
  using ConstPtr = std::shared_ptr<const GraspEnvelopePipeline>; ///< shared pointer to const
  using Parameters = GraspEnvelopePipelineParameters;            ///< the settings of a run
  /** \brief Called after each fused frame with (frames done, frames expected; 0 when unknown). */
  using ProgressCallback = std::function<void (std::size_t done, std::size_t total)>;

  /** \brief The steps of compute(), in order; getFailedStep() names the one that failed. */
  enum class Step : std::uint8_t
  {
    NONE,                 ///< nothing failed
    CHECK_PARAMETERS,     ///< the parameters are invalid
    OPEN_SOURCE,          ///< the source cannot be opened
    ALIGN_VIEWS,          ///< the views cannot be aligned to each other (align_views)
    FUSE,                 ///< a frame cannot be read, or no frame could be fused
    MESH,                 ///< meshing the fused surface
    FIND_OBJECTS,         ///< the map cannot be segmented or has no objects
    CHOOSE_TARGET,        ///< the requested target is not among the objects
    FIT_PRIMITIVE,        ///< no primitive fits the target
    OBTAIN_COLLISION_MAP, ///< the collision map cannot be built
    EXTRACT_ENVELOPES     ///< the estimation rejected its input
  };

  /** \brief A pipeline with the default parameters. */
  GraspEnvelopePipeline () = default;

  /** \brief The settings of the next compute(). */
  void setParameters (const Parameters& parameters) { parameters_ = parameters; }
  /** \brief The settings of the next compute(). */
  const Parameters& getParameters () const { return parameters_; }

  /** \brief Called while frames are fused (e.g. for a progress bar); empty for none. */
  void setProgressCallback (const ProgressCallback& callback) { progress_ = callback; }

  /** \brief Asked after every frame read and before the collision-map and envelope steps;
   * when it returns true, compute() stops and returns false with an error beginning with
   * "cancelled" (grasp_envelope::kCancelledMessage) and getFailedStep() the step it was in. */
  void setCancelCallback (const grasp_envelope::CancelCallback& callback) { cancel_ = callback; }

  /** \brief Runs every step on \a source (opened here).
   * \param[in,out] source the frames (opened and read to the end)
   * \param[out] result everything the run produced; on failure, what the steps before the
   * failed one produced
   * \return false with getLastError() naming the problem and getFailedStep() the step: the
   * parameters are invalid, the source cannot be opened or a frame cannot be read, no frame
   * could be fused, there are no objects, the requested target is not found, the primitive
   * cannot be fitted, or the collision map cannot be built. No envelope (no valid sample) is
   * not an error: true with result.envelopes empty and result.reason. */
  bool compute (FrameSource& source, GraspEnvelopePipelineResult& result);

  /** \brief Why the last compute() failed (empty after a success). */
  const std::string& getLastError () const { return last_error_; }

  /** \brief The step the last compute() failed in (Step::NONE after a success). */
  Step getFailedStep () const { return failed_step_; }

private:
  struct Run;

  bool checkParameters ();
  bool openSource (Run& run);
  bool fuse (Run& run);
  bool alignViews (Run& run, std::vector<SensorFrame>& frames);
  bool addBackground (Run& run);
  bool mesh (Run& run);
  bool findObjects (Run& run);
  bool chooseTarget (Run& run);
  bool fitPrimitive (Run& run);
  bool obtainCollisionMap (Run& run);
  bool sceneOccupancy (Run& run, OccupancySource::ConstPtr& occupancy,
                       OccupancySource::ConstPtr& map_occupancy);
  bool extractEnvelopes (Run& run);
  void proposeNextView (const OccupancySource::ConstPtr& occupancy,
                        GraspEnvelopePipelineResult& result) const;
  bool fail (Step step, const std::string& message);

  Parameters parameters_;
  ProgressCallback progress_;
  grasp_envelope::CancelCallback cancel_;
  std::string last_error_;
  Step failed_step_ = Step::NONE;
};

/** \brief Index of the object of \a objects nearest the cameras' viewing axes: the smallest
 * mean distance from its centroid to the optical axes of \a camera_poses (camera z, map
 * frame), counting only cameras it is in front of; objects behind every camera rank last.
 * \param[in] objects the candidates (their centroids are used)
 * \param[in] camera_poses camera-to-map poses
 * \return the index, or −1 when \a objects is empty. */
int objectNearestViewingAxes (const std::vector<PipelineObject>& objects,
                              const std::vector<Eigen::Isometry3f>& camera_poses);

} // namespace pcl
