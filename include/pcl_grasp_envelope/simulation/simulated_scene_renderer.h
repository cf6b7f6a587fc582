#pragma once

#include <pcl_grasp_envelope/common/camera_intrinsics.h>
#include <pcl_grasp_envelope/simulation/depth_noise_model.h>
#include <pcl_grasp_envelope/simulation/simulated_scene.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Geometry>

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace pcl
{

class RaycastScene;

/** \brief Renders the frames of a simulated scene like an Asus Xtion: the meshes are ray cast
 * with Embree (pcl::RaycastScene) for depth, instance label and color per pixel, and the
 * scene's DepthNoiseModel turns the clean depth into a sensor's.
 *
 * The noise of frame i is drawn from a generator seeded by (scene seed, i), so each frame is
 * reproducible by itself. With the scene's noise off only the model's range limits apply.
 *
 * \code
 * pcl::SimulatedSceneRenderer renderer;
 * renderer.setInputScene (scene);
 * pcl::PointCloud<pcl::PointXYZRGBL> cloud;
 * renderer.render (camera_to_map, 0, cloud);
 * \endcode
 */
class SimulatedSceneRenderer
{
public:
  using Ptr = std::shared_ptr<SimulatedSceneRenderer>;            ///< shared pointer to a renderer
  using ConstPtr = std::shared_ptr<const SimulatedSceneRenderer>; ///< shared pointer to a const renderer

  /** \brief A renderer without a scene. */
  SimulatedSceneRenderer ();
  ~SimulatedSceneRenderer ();

  SimulatedSceneRenderer (const SimulatedSceneRenderer&) = delete;
  SimulatedSceneRenderer& operator= (const SimulatedSceneRenderer&) = delete;

  /** \brief Builds the ray-casting scene of \a scene's meshes (background label 0, objects their
   * id) and takes its intrinsics, noise setting, noise model and seed; its frames are ignored. */
  void setInputScene (const SimulatedScene& scene);

  /** \brief Renders the frame seen from \a camera_to_map (camera optical frame → map frame).
   *
   * \param[in] camera_to_map the camera pose (must be rigid)
   * \param[in] frame_index picks the noise stream (seed, frame index)
   * \param[out] cloud organized cloud of the intrinsics' size, camera optical frame, metres;
   * label = instance id, color = the surface's color, NaN where the sensor gives nothing
   * \return false, logged and in getLastError(), when no scene is set, the intrinsics are
   * invalid or the pose is not rigid
   */
  bool render (const Eigen::Isometry3f& camera_to_map, std::size_t frame_index,
               pcl::PointCloud<pcl::PointXYZRGBL>& cloud);

  /** \brief The model the frames are rendered with: the scene's noise model, or, with its
   * noise off, one that keeps only the range limits. */
  DepthNoiseModel getEffectiveNoiseModel () const;

  /** \brief Why the last render() failed; empty after a success. */
  const std::string& getLastError () const { return last_error_; }

private:
  std::unique_ptr<RaycastScene> raycast_;
  std::vector<std::array<std::uint8_t, 3>> colors_; // by geometry id
  CameraIntrinsics intrinsics_;
  bool noise_ = true;
  DepthNoiseModel noise_model_;
  std::uint64_t seed_ = 1;
  std::string last_error_;
};

} // namespace pcl
