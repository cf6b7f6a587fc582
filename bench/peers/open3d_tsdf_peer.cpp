#include "open3d_tsdf_peer.h"

#include <Eigen/Core>

#include <open3d/camera/PinholeCameraIntrinsic.h>
#include <open3d/geometry/Image.h>
#include <open3d/geometry/RGBDImage.h>
#include <open3d/geometry/TriangleMesh.h>
#include <open3d/pipelines/integration/ScalableTSDFVolume.h>
#include <open3d/pipelines/integration/UniformTSDFVolume.h>
#include <open3d/utility/Parallel.h>

namespace
{

namespace o3i = open3d::pipelines::integration;

class Peer : public pcl_ge_bench::Open3DTSDFPeer
{
public:
  explicit Peer (std::unique_ptr<o3i::TSDFVolume> volume) : volume_ (std::move (volume)) {}

  void setFrame (const std::uint16_t* depth, int width, int height, double depth_scale,
                 double max_depth) override
  {
    open3d::geometry::Image d, c;
    d.Prepare (width, height, 1, 2);
    std::copy (reinterpret_cast<const std::uint8_t*> (depth),
               reinterpret_cast<const std::uint8_t*> (depth) + 2 * static_cast<std::size_t> (width) * height,
               d.data_.begin ());
    // NoColor volumes ignore the color, but an RGBD image needs one of the same size.
    c.Prepare (width, height, 3, 1);
    image_ = open3d::geometry::RGBDImage::CreateFromColorAndDepth (c, d, depth_scale, max_depth, false);
    width_ = width;
    height_ = height;
  }

  void integrate (double fx, double fy, double cx, double cy, const float camera_to_map[16]) override
  {
    const open3d::camera::PinholeCameraIntrinsic k (width_, height_, fx, fy, cx, cy);
    const Eigen::Matrix4d pose = Eigen::Map<const Eigen::Matrix4f> (camera_to_map).cast<double> ();
    // Open3D's extrinsic is map-to-camera.
    volume_->Integrate (*image_, k, pose.inverse ());
  }

  void reset () override { volume_->Reset (); }

  std::size_t meshVertices () override { return volume_->ExtractTriangleMesh ()->vertices_.size (); }

private:
  std::unique_ptr<o3i::TSDFVolume> volume_;
  std::shared_ptr<open3d::geometry::RGBDImage> image_;
  int width_ = 0, height_ = 0;
};

} // namespace

int
pcl_ge_bench::Open3DTSDFPeer::threads () const
{
  return open3d::utility::EstimateMaxThreads ();
}

std::unique_ptr<pcl_ge_bench::Open3DTSDFPeer>
pcl_ge_bench::Open3DTSDFPeer::scalable (double voxel, double truncation)
{
  return std::make_unique<Peer> (
    std::make_unique<o3i::ScalableTSDFVolume> (voxel, truncation, o3i::TSDFVolumeColorType::NoColor));
}

std::unique_ptr<pcl_ge_bench::Open3DTSDFPeer>
pcl_ge_bench::Open3DTSDFPeer::uniform (double voxel, double truncation, int resolution,
                                       const double origin[3])
{
  return std::make_unique<Peer> (std::make_unique<o3i::UniformTSDFVolume> (
    voxel * resolution, resolution, truncation, o3i::TSDFVolumeColorType::NoColor,
    Eigen::Vector3d (origin[0], origin[1], origin[2])));
}
