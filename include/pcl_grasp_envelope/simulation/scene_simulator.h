#pragma once

#include <pcl_grasp_envelope/common/camera_intrinsics.h>
#include <pcl_grasp_envelope/common/primitive_shape.h>
#include <pcl_grasp_envelope/io/frame_sequence.h>
#include <pcl_grasp_envelope/simulation/depth_noise_model.h>
#include <pcl_grasp_envelope/simulation/indexed_triangle_mesh.h>

#include <pcl/PolygonMesh.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace pcl
{

/** \brief Kind of simulated scene. */
enum class SimulatedSceneKind
{
  SHELF, ///< a shelf unit (boards, side walls, back panel); objects on one board, moderate clutter
  TABLE  ///< a table with legs; objects spaced apart
};

/** \brief The paper's kinds of objects (Sec. IV-B), approximated from primitives. */
enum class SimulatedObjectKind
{
  BOTTLE,     ///< cylinder with shoulder and neck (cylindrical primitive)
  MUG,        ///< thin-walled hollow cylinder with a handle (cylindrical primitive)
  BOX,        ///< cardboard box (cylindrical primitive, bounding)
  BALL,       ///< sphere (spherical primitive)
  PLUSH_TOY,  ///< teddy: compound of ellipsoids (spherical primitive, bounding)
  BRICK_STACK ///< stack of toy bricks (cylindrical primitive, bounding)
};

/** \brief "bottle", "mug", "box", "ball", "plush_toy", "brick_stack". */
std::string simulatedObjectKindName (SimulatedObjectKind kind);
/** \brief Inverse of simulatedObjectKindName(); false when \a name is not a kind. */
bool objectKindFromString (const std::string& name, SimulatedObjectKind& kind);

/** \brief How the camera moves. */
enum class SimulatedCameraMode
{
  ROBOT,   ///< three predefined observation poses around the target, like a robot's (Sec. IV-B)
  HANDHELD ///< a smooth hand-held arc in front of the scene with jitter, n frames
};

/** \brief The grasp-envelope primitive an object should get: a cylinder (axis, radius, height)
 * or a sphere (radius), map frame, metres. For the bottle and mug the cylinder is the body
 * (the mug without its handle); for box and brick stack the bounding cylinder about the
 * vertical axis; for ball the sphere; for the plush toy the bounding sphere. */
struct SimulatedPrimitive
{
  PrimitiveShape type = PrimitiveShape::CYLINDER;
  Eigen::Vector3f center = Eigen::Vector3f::Zero (); ///< centre of the cylinder (mid height) or sphere
  Eigen::Vector3f axis = Eigen::Vector3f::UnitZ ();  ///< cylinder axis (unit; up for spheres)
  float radius = 0.f;
  float height = 0.f; ///< cylinder height (0 for spheres)
};

/** \brief One object of a simulated scene, with its ground truth. */
struct SimulatedObject
{
  std::uint32_t id = 0; ///< instance id (≥ 1; 0 is background) = cloud label
  SimulatedObjectKind kind = SimulatedObjectKind::BOX;
  /** \brief Object frame in the map: origin at the primitive centre, z up (the object's axis), yaw random. */
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity ();
  SimulatedPrimitive primitive;
  /** \brief Full size of the object's bounding box in the object frame, metres. */
  Eigen::Vector3f size = Eigen::Vector3f::Zero ();
  /** \brief Largest horizontal distance of the mesh from the object axis (footprint radius, incl. handle). */
  float footprint_radius = 0.f;
  std::array<std::uint8_t, 3> color{{200, 200, 200}};
  /** \brief Exact triangle mesh, map frame (for exact collision checks). */
  IndexedTriangleMesh mesh;
};

/** \brief One rendered frame. */
struct SimulatedFrame
{
  /** \brief Organized cloud in the camera optical frame, metres; label = instance id (0 background),
   * color = the object's color; NaN where the sensor gives no measurement. */
  pcl::PointCloud<pcl::PointXYZRGBL>::Ptr cloud;
  Eigen::Isometry3f camera_to_map = Eigen::Isometry3f::Identity ();
  double timestamp = 0.0; ///< seconds (frames at 30 Hz)
};

/** \brief A generated scene: the layout with its ground truth and the rendered frames. Map frame:
 * z up, the floor at z = 0, the scene's open side facing −y (cameras stand at y < 0). */
struct SimulatedScene
{
  using Ptr = std::shared_ptr<SimulatedScene>;
  using ConstPtr = std::shared_ptr<const SimulatedScene>;

  SimulatedSceneKind kind = SimulatedSceneKind::SHELF;
  std::uint64_t seed = 1;
  std::vector<SimulatedObject> objects; ///< objects[i].id == i + 1
  /** \brief A part of the background: floor, shelf or table (map frame, label 0). */
  struct Surface
  {
    std::string name;
    IndexedTriangleMesh mesh;
    std::array<std::uint8_t, 3> color{{150, 150, 150}};
  };
  /** \brief Background parts (label 0). */
  std::vector<Surface> background;
  /** \brief Height of the support surface the objects rest on, metres. */
  float support_height = 0.f;
  /** \brief The support area (x, y ranges) objects were placed in, metres. */
  Eigen::Vector2f support_min = Eigen::Vector2f::Zero (), support_max = Eigen::Vector2f::Zero ();
  /** \brief The designated target (an instance id): graspable by a ~10 cm two-finger gripper from the open
   * side. */
  std::uint32_t target_id = 0;
  CameraIntrinsics intrinsics;
  bool noise = true;
  DepthNoiseModel noise_model;
  std::vector<SimulatedFrame> frames;

  /** \brief The object with instance id \a id, or null. */
  const SimulatedObject* object (std::uint32_t id) const
  {
    return id >= 1 && id <= objects.size () ? &objects[id - 1] : nullptr;
  }

  /** \brief All meshes (background first, then the objects) as one pcl::PolygonMesh with colors. */
  pcl::PolygonMesh toPolygonMesh () const;

  /** \brief The ground truth as JSON text (format "pcl_grasp_envelope/simulated_scene/1"). */
  std::string groundTruthJSON (const std::vector<std::string>& frame_files = {}) const;
};

/** \brief Simulated warehouse scenes rendered like an Asus Xtion: shelf or table scenes with the
 * paper's objects placed at random from a seed (resting on the support, not interpenetrating),
 * seen from robot observation poses or a hand-held trajectory, ray cast with Embree
 * (pcl::RaycastScene) to organized PointXYZRGBL clouds with a DepthNoiseModel. Deterministic:
 * the same settings and seed give the same clouds.
 *
 * \code
 * pcl::SceneSimulator sim;
 * sim.setSeed (7);
 * pcl::SimulatedScene scene;
 * if (sim.compute (scene))
 *   pcl::writeSimulatedScene (scene, "out/sim");
 * \endcode
 */
class SceneSimulator
{
public:
  using Ptr = std::shared_ptr<SceneSimulator>;
  using ConstPtr = std::shared_ptr<const SceneSimulator>;

  /** \brief Most objects a scene can hold (the support area is limited). */
  static constexpr int kMaxObjects = 12;

  SceneSimulator () = default;

  void setSceneKind (SimulatedSceneKind kind) { kind_ = kind; }
  SimulatedSceneKind getSceneKind () const { return kind_; }
  /** \brief Seed of the layout, cameras' jitter and noise (default 1). */
  void setSeed (std::uint64_t seed) { seed_ = seed; }
  std::uint64_t getSeed () const { return seed_; }
  /** \brief Number of objects including the target, 1 … kMaxObjects (default 5). */
  void setNumObjects (int n) { num_objects_ = n; }
  int getNumObjects () const { return num_objects_; }
  /** \brief Kind of the target object (default: bottle). */
  void setTargetKind (SimulatedObjectKind kind) { target_kind_ = kind; }
  SimulatedObjectKind getTargetKind () const { return target_kind_; }
  void setCameraMode (SimulatedCameraMode mode) { camera_mode_ = mode; }
  SimulatedCameraMode getCameraMode () const { return camera_mode_; }
  /** \brief Frames of the hand-held trajectory (default 30; the robot mode always has 3). */
  void setNumFrames (int n) { num_frames_ = n; }
  int getNumFrames () const { return num_frames_; }
  /** \brief Camera intrinsics (default CameraIntrinsics::primeSenseDefault(), 640 × 480). */
  void setIntrinsics (const CameraIntrinsics& k) { intrinsics_ = k; }
  const CameraIntrinsics& getIntrinsics () const { return intrinsics_; }
  /** \brief Sensor noise on or off (default on); off still applies the range limits. */
  void setNoise (bool on) { noise_ = on; }
  bool getNoise () const { return noise_; }
  void setNoiseModel (const DepthNoiseModel& m) { noise_model_ = m; }
  const DepthNoiseModel& getNoiseModel () const { return noise_model_; }

  /** \brief Generates the layout and the camera poses and renders every frame.
   * \return false (PCL_ERROR naming the reason, also in getLastError()) on bad settings or when
   * the objects do not fit on the support. */
  bool compute (SimulatedScene& scene);

  /** \brief Only the layout (objects, background, target, intrinsics), no frames. */
  bool generateLayout (SimulatedScene& scene);

  /** \brief The camera-to-map poses of the current camera mode for a layout. */
  std::vector<Eigen::Isometry3f> cameraPoses (const SimulatedScene& scene) const;

  /** \brief Renders one frame of \a scene from \a camera_to_map; \a frame_index picks the
   * noise stream (seed, frame index), so frames are reproducible one by one. */
  bool renderFrame (const SimulatedScene& scene, const Eigen::Isometry3f& camera_to_map,
                    std::size_t frame_index, pcl::PointCloud<pcl::PointXYZRGBL>& cloud);

  const std::string& getLastError () const { return last_error_; }

private:
  bool fail (const std::string& reason);
  bool validate ();

  SimulatedSceneKind kind_ = SimulatedSceneKind::SHELF;
  std::uint64_t seed_ = 1;
  int num_objects_ = 5;
  SimulatedObjectKind target_kind_ = SimulatedObjectKind::BOTTLE;
  SimulatedCameraMode camera_mode_ = SimulatedCameraMode::ROBOT;
  int num_frames_ = 30;
  CameraIntrinsics intrinsics_ = CameraIntrinsics::primeSenseDefault ();
  bool noise_ = true;
  DepthNoiseModel noise_model_;
  std::string last_error_;
};

/** \brief The rendered frames of \a scene as pcl::SensorFrame (the form FrameSequence gives), so a
 * pipeline treats the simulator like a recorded sequence without files. Clouds are shared,
 * not copied; source_path is "simulator:frame-N"; poses and the scene's intrinsics are given. */
std::vector<SensorFrame> toFrames (const SimulatedScene& scene);

/** \brief A look-at camera pose: optical frame (z forward, x right, y down) at \a eye looking at
 * \a target with the map's +z as up. */
Eigen::Isometry3f lookAtCameraPose (const Eigen::Vector3f& eye, const Eigen::Vector3f& target);

/** \brief Writes a simulated scene into \a directory (created if needed): `frame-NNNNNN.pcd` per
 * frame (binary compressed, PointXYZRGBL), `poses.txt` (TUM, camera-to-map), `scene_mesh.ply`
 * (all meshes, colored), `object-<id>.ply` per object, `ground_truth.json`; with
 * \a depth_png also `depth/frame-NNNNNN.depth.png` (millimetres) + `.pose.txt` (the 7-Scenes
 * layout). \return false with a reason in \a why on a write error. */
bool writeSimulatedScene (const SimulatedScene& scene, const std::string& directory,
                          std::string* why = nullptr, bool depth_png = false);

} // namespace pcl
