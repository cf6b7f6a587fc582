#include <pcl_grasp_envelope/tsdf/instance_label_renderer.h>
#include <pcl_grasp_envelope/tsdf/multi_tsdf_map.h>
#include <pcl_grasp_envelope/tsdf/surface_raycaster.h>

pcl::InstanceLabelRenderer::InstanceLabelRenderer (grasp_envelope::embree::DevicePtr device) :
  device_ (std::move (device))
{
}

pcl::InstanceLabelRenderer::~InstanceLabelRenderer () = default;

void
pcl::InstanceLabelRenderer::render (const MultiTSDFMap& map, const CameraIntrinsics& intrinsics,
                                    const Eigen::Isometry3f& camera_to_map,
                                    std::vector<std::uint32_t>& labels, std::vector<float>* depth_out)
{
  if (!raycaster_ || structure_ != map.structureVersion ())
  {
    raycaster_ = std::make_unique<SurfaceRaycaster> (device_);
    raycaster_->addVolume (map.getBackgroundVolume (), 0);
    for (const std::uint32_t id : map.getInstanceIds ())
      raycaster_->addVolume (map.getInstance (id)->volume, id);
    structure_ = map.structureVersion ();
  }
  raycaster_->update (); // re-meshes only the blocks changed since the last render
  std::vector<float> depth;
  raycaster_->renderDepth (intrinsics, camera_to_map, depth, nullptr, &labels);
  if (depth_out)
    *depth_out = std::move (depth);
}
