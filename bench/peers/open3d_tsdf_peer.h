// Open3D's TSDF volumes as benchmark peers, behind an interface free of Open3D and PCL types
// (their Eigen/fmt headers clash when both are included in one translation unit).
#pragma once

#include <cstdint>
#include <memory>

namespace pcl_ge_bench
{

/** \brief One Open3D 0.16 TSDF volume (the legacy pipelines::integration volumes or the tensor
 * t::geometry::VoxelBlockGrid on the CPU device), no color. */
class Open3DTSDFPeer
{
public:
  /** \brief ScalableTSDFVolume (16³ volume units, depth sampling stride 4: Open3D's defaults). */
  static std::unique_ptr<Open3DTSDFPeer> scalable (double voxel, double truncation);

  /** \brief UniformTSDFVolume: a cube of \a resolution³ voxels with its lowest corner at \a origin. */
  static std::unique_ptr<Open3DTSDFPeer> uniform (double voxel, double truncation, int resolution,
                                                  const double origin[3]);

  /** \brief t::geometry::VoxelBlockGrid on CPU:0 (float distance and weight) with
   * \a block_resolution³ voxel blocks and room for \a block_count blocks before its hash map
   * grows; each integrate() is GetUniqueBlockCoordinates() + Integrate(). */
  static std::unique_ptr<Open3DTSDFPeer> voxelBlockGrid (double voxel, double truncation,
                                                         int block_resolution, int block_count);

  /** \brief Threads Open3D's parallel loops use in this process (utility::EstimateMaxThreads(),
   * fixed by OMP_NUM_THREADS at process start). */
  virtual int threads () const;

  /** \brief Allocated blocks of a VoxelBlockGrid (its hash map), or -1. */
  virtual long long numBlocks () { return -1; }
  /** \brief Block capacity of a VoxelBlockGrid's hash map (it grows when full), or -1. */
  virtual long long blockCapacity () { return -1; }

  virtual ~Open3DTSDFPeer () = default;

  /** \brief Prepares a 16-bit depth image (row-major, \a depth_scale units per metre) as an
   * Open3D RGBD image, depths beyond \a max_depth dropped (not timed by the benchmark). */
  virtual void setFrame (const std::uint16_t* depth, int width, int height, double depth_scale,
                         double max_depth)
    = 0;

  /** \brief Integrates the prepared frame. \a camera_to_map: 4 × 4 column-major (Eigen layout). */
  virtual void integrate (double fx, double fy, double cx, double cy, const float camera_to_map[16]) = 0;

  virtual void reset () = 0;

  /** \brief Vertices of the extracted triangle mesh. */
  virtual std::size_t meshVertices () = 0;
};

} // namespace pcl_ge_bench
