// Open3D's tensor TSDF (t::geometry::VoxelBlockGrid, CPU device) behind Open3DTSDFPeer.
#include <cstring>
#include <open3d/core/Device.h>
#include <open3d/core/Dtype.h>
#include <open3d/core/Tensor.h>
#include <open3d/t/geometry/Image.h>
#include <open3d/t/geometry/TriangleMesh.h>
#include <open3d/t/geometry/VoxelBlockGrid.h>
#include <open3d/utility/Parallel.h>
#include <vector>

#include "open3d_tsdf_peer.h"

namespace
{

namespace core = open3d::core;
namespace tg = open3d::t::geometry;

class VoxelBlockGridPeer : public pcl_ge_bench::Open3DTSDFPeer
{
public:
  VoxelBlockGridPeer (double voxel, double truncation, int block_resolution, int block_count) :
    voxel_ (static_cast<float> (voxel)), trunc_voxels_ (static_cast<float> (truncation / voxel)),
    block_resolution_ (block_resolution), block_count_ (block_count)
  {
    reset ();
  }

  void setFrame (const std::uint16_t* depth, int width, int height, double depth_scale,
                 double max_depth) override
  {
    core::Tensor t ({height, width, 1}, core::UInt16, device_);
    std::memcpy (t.GetDataPtr (), depth, sizeof (std::uint16_t) * static_cast<std::size_t> (width) * height);
    depth_ = tg::Image (t);
    depth_scale_ = static_cast<float> (depth_scale);
    max_depth_ = static_cast<float> (max_depth);
  }

  void integrate (double fx, double fy, double cx, double cy, const float camera_to_map[16]) override
  {
    const core::Tensor k (std::vector<double>{fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0}, {3, 3},
                          core::Float64);
    // Open3D's extrinsic is map-to-camera (row-major here; camera_to_map is column-major).
    double m[16];
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c)
        m[4 * r + c] = camera_to_map[4 * c + r];
    core::Tensor pose (std::vector<double> (m, m + 16), {4, 4}, core::Float64);
    const core::Tensor extrinsic = pose.Inverse ().Contiguous ();
    // The frustum's blocks and their update: both are Open3D's integration of one frame.
    const core::Tensor blocks
      = grid_->GetUniqueBlockCoordinates (depth_, k, extrinsic, depth_scale_, max_depth_, trunc_voxels_);
    grid_->Integrate (blocks, depth_, k, extrinsic, depth_scale_, max_depth_, trunc_voxels_);
  }

  void reset () override
  {
    // float distance and weight (Open3D 0.16 takes a 16-bit weight only with color); the hash
    // map grows when full.
    grid_.reset (new tg::VoxelBlockGrid ({"tsdf", "weight"}, {core::Float32, core::Float32}, {{1}, {1}},
                                         voxel_, block_resolution_, block_count_, device_));
  }

  std::size_t meshVertices () override
  {
    return static_cast<std::size_t> (grid_->ExtractTriangleMesh (0.f).GetVertexPositions ().GetLength ());
  }

  long long numBlocks () override { return grid_->GetHashMap ().Size (); }
  long long blockCapacity () override { return grid_->GetHashMap ().GetCapacity (); }

  int threads () const override { return open3d::utility::EstimateMaxThreads (); }

private:
  core::Device device_{"CPU:0"};
  float voxel_, trunc_voxels_;
  int block_resolution_, block_count_;
  std::unique_ptr<tg::VoxelBlockGrid> grid_;
  tg::Image depth_;
  float depth_scale_ = 1000.f, max_depth_ = 4.f;
};

} // namespace

std::unique_ptr<pcl_ge_bench::Open3DTSDFPeer>
pcl_ge_bench::Open3DTSDFPeer::voxelBlockGrid (double voxel, double truncation, int block_resolution,
                                              int block_count)
{
  return std::make_unique<VoxelBlockGridPeer> (voxel, truncation, block_resolution, block_count);
}
