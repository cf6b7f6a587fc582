#pragma once

#include <pcl_grasp_envelope/common/camera_intrinsics.h>
#include <pcl_grasp_envelope/raycast/embree_device.h>

#include <Eigen/Geometry>

#include <cstdint>
#include <memory>
#include <vector>

namespace pcl
{

class MultiTSDFMap;
class SurfaceRaycaster;

/** \brief Renders the instance labels a camera sees in a MultiTSDFMap: Embree ray casting
 * (SurfaceRaycaster) of the marching-cubes surfaces of all its maps, the background included
 * (label 0) so that it occludes the instances behind it. This is the label image that
 * per-frame segment association (associateSegments()) compares segments with.
 *
 * The meshes are kept between calls: rebuilt when the map's set of volumes changes
 * (MultiTSDFMap::structureVersion()), else updated incrementally (only blocks changed since
 * the last render are re-meshed). A renderer is not thread-safe; use one per thread.
 */
class InstanceLabelRenderer
{
public:
  using Ptr = std::shared_ptr<InstanceLabelRenderer>;            ///< shared pointer
  using ConstPtr = std::shared_ptr<const InstanceLabelRenderer>; ///< shared pointer to const

  /** \brief A renderer on the Embree \a device (the process default when null). */
  explicit InstanceLabelRenderer (grasp_envelope::embree::DevicePtr device = nullptr);
  ~InstanceLabelRenderer ();
  InstanceLabelRenderer (const InstanceLabelRenderer&) = delete;
  InstanceLabelRenderer& operator= (const InstanceLabelRenderer&) = delete;

  /** \brief Renders \a map from a camera.
   * \param[in] map the map; its volumes are shared with the renderer until the next render
   * of another set of maps
   * \param[in] intrinsics the camera (valid; its size is the size of the images)
   * \param[in] camera_to_map the camera pose, map frame
   * \param[out] labels per pixel, row-major: the instance id seen, 0 for the background or
   * nothing
   * \param[out] depth if not null: the rendered depth along the optical axis per pixel
   * (metres, NaN where nothing is hit) */
  void render (const MultiTSDFMap& map, const CameraIntrinsics& intrinsics,
               const Eigen::Isometry3f& camera_to_map, std::vector<std::uint32_t>& labels,
               std::vector<float>* depth = nullptr);

private:
  grasp_envelope::embree::DevicePtr device_;
  std::unique_ptr<SurfaceRaycaster> raycaster_;
  std::uint64_t structure_ = ~std::uint64_t (0); // MultiTSDFMap::structureVersion() of raycaster_
};

} // namespace pcl
