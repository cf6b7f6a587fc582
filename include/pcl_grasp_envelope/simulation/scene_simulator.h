#pragma once

#include <pcl_grasp_envelope/common/camera_intrinsics.h>
#include <pcl_grasp_envelope/simulation/depth_noise_model.h>
#include <pcl_grasp_envelope/simulation/simulated_camera_path.h>
#include <pcl_grasp_envelope/simulation/simulated_scene.h>
#include <pcl_grasp_envelope/simulation/simulated_scene_writer.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Geometry>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace pcl
{

/** \brief How the camera moves. */
enum class SimulatedCameraMode
{
  ROBOT,   ///< three predefined observation poses around the target, like a robot's (Sec. IV-B)
  HANDHELD ///< a smooth hand-held arc in front of the scene with jitter, n frames
};

/** \brief Simulated warehouse scenes rendered like an Asus Xtion: shelf or table scenes with the
 * paper's objects placed at random from a seed (resting on the support, not interpenetrating),
 * seen from robot observation poses or a hand-held trajectory, ray cast with Embree
 * (pcl::RaycastScene) to organized PointXYZRGBL clouds with a DepthNoiseModel. Deterministic:
 * the same settings and seed give the same clouds.
 *
 * The façade over the parts, which can be used alone: SimulatedSceneLayout (the furniture),
 * SimulatedObjectPlacement with the SimulatedObjectModel of each kind (the objects),
 * SimulatedCameraPath (the camera poses), SimulatedSceneRenderer (ray casting and sensor
 * noise) and SimulatedSceneWriter (files and ground truth).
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
  using Ptr = std::shared_ptr<SceneSimulator>;            ///< shared pointer to a simulator
  using ConstPtr = std::shared_ptr<const SceneSimulator>; ///< shared pointer to a const simulator

  /** \brief Most objects a scene can hold (the support area is limited). */
  static constexpr int kMaxObjects = 12;

  /** \brief A simulator with the default settings (shelf, seed 1, five objects, bottle target,
   * robot cameras, PrimeSense intrinsics, noise on). */
  SceneSimulator () = default;

  /** \brief Shelf or table (default shelf). */
  void setSceneKind (SimulatedSceneKind kind) { kind_ = kind; }
  /** \brief The scene kind (see setSceneKind()). */
  SimulatedSceneKind getSceneKind () const { return kind_; }
  /** \brief Seed of the layout, cameras' jitter and noise (default 1). */
  void setSeed (std::uint64_t seed) { seed_ = seed; }
  /** \brief The seed (see setSeed()). */
  std::uint64_t getSeed () const { return seed_; }
  /** \brief Number of objects including the target, 1 … kMaxObjects (default 5). */
  void setNumObjects (int n) { num_objects_ = n; }
  /** \brief The number of objects (see setNumObjects()). */
  int getNumObjects () const { return num_objects_; }
  /** \brief Kind of the target object (default: bottle). */
  void setTargetKind (SimulatedObjectKind kind) { target_kind_ = kind; }
  /** \brief The target's kind (see setTargetKind()). */
  SimulatedObjectKind getTargetKind () const { return target_kind_; }
  /** \brief Robot observation poses or a hand-held arc (default robot). */
  void setCameraMode (SimulatedCameraMode mode) { camera_mode_ = mode; }
  /** \brief The camera mode (see setCameraMode()). */
  SimulatedCameraMode getCameraMode () const { return camera_mode_; }
  /** \brief Frames of the hand-held trajectory (default 30; the robot mode always has 3). */
  void setNumFrames (int n) { num_frames_ = n; }
  /** \brief The number of hand-held frames (see setNumFrames()). */
  int getNumFrames () const { return num_frames_; }
  /** \brief Camera intrinsics (default CameraIntrinsics::primeSenseDefault(), 640 × 480). */
  void setIntrinsics (const CameraIntrinsics& k) { intrinsics_ = k; }
  /** \brief The camera intrinsics (see setIntrinsics()). */
  const CameraIntrinsics& getIntrinsics () const { return intrinsics_; }
  /** \brief Sensor noise on or off (default on); off still applies the range limits. */
  void setNoise (bool on) { noise_ = on; }
  /** \brief Whether the sensor noise is on (see setNoise()). */
  bool getNoise () const { return noise_; }
  /** \brief The sensor model (default: DepthNoiseModel's defaults, an Xtion's). */
  void setNoiseModel (const DepthNoiseModel& m) { noise_model_ = m; }
  /** \brief The sensor model (see setNoiseModel()). */
  const DepthNoiseModel& getNoiseModel () const { return noise_model_; }

  /** \brief Generates the layout and the camera poses and renders every frame.
   * \param[out] scene the scene with its ground truth and frames (replaced)
   * \return false, logged and in getLastError(), on bad settings or when the objects do not
   * fit on the support. */
  bool compute (SimulatedScene& scene);

  /** \brief Only the layout (objects, background, target, intrinsics), no frames.
   * \param[out] scene the scene without frames (replaced)
   * \return false, logged and in getLastError(), as compute(). */
  bool generateLayout (SimulatedScene& scene);

  /** \brief The camera-to-map poses of the current camera mode for a layout. */
  std::vector<Eigen::Isometry3f> cameraPoses (const SimulatedScene& scene) const;

  /** \brief Renders one frame of \a scene from \a camera_to_map; \a frame_index picks the
   * noise stream (seed, frame index), so frames are reproducible one by one.
   * \param[in] scene the layout to render (its intrinsics, noise and seed)
   * \param[in] camera_to_map the camera pose, camera optical frame → map frame (rigid)
   * \param[in] frame_index picks the noise stream
   * \param[out] cloud organized cloud, camera optical frame (see SimulatedFrame::cloud)
   * \return false, logged and in getLastError(), on invalid intrinsics or a pose that is not
   * rigid. */
  bool renderFrame (const SimulatedScene& scene, const Eigen::Isometry3f& camera_to_map,
                    std::size_t frame_index, pcl::PointCloud<pcl::PointXYZRGBL>& cloud);

  /** \brief Why the last compute(), generateLayout() or renderFrame() failed; empty after a
   * success. */
  const std::string& getLastError () const { return last_error_; }

private:
  bool layout (const char* where, SimulatedScene& scene);
  bool validate (const char* where);
  bool fail (const char* where, const std::string& message);
  bool keepError (const std::string& message);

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

} // namespace pcl
