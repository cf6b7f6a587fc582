// Private to the library: 8-voxel (one block row) kernels of the projective update and of
// free-space tracking, vectorized with AVX2 when the CPU has it (runtime dispatch: the library
// is built for baseline x86-64). Each gives bit for bit the result of the scalar loops in
// sparse_tsdf_volume_integration.cpp and sparse_tsdf_volume_free_space.cpp (same operations in
// the same order, no fused multiply-add).
#pragma once

#include <pcl_grasp_envelope/tsdf/sparse_tsdf_volume.h>

#include <cstdint>

namespace pcl
{
namespace grasp_envelope
{
namespace detail
{

/** \brief What the projective update of one frame needs per voxel row. */
struct RowUpdateSettings
{
  const float* depth = nullptr; ///< range-filtered depths (NaN: none), row-major
  int width = 0, height = 0;    ///< image size, pixels
  float fx = 0.f, fy = 0.f, cx = 0.f, cy = 0.f;
  float voxel_size = 0.f, trunc = 0.f, max_weight = 0.f;
  float sdf_unit = 0.f;     ///< metres per distance code (TSDFBlock::sdf_unit)
  float inv_sdf_unit = 0.f; ///< distance codes per metre
  bool depth_weighting = false;
  bool dropoff = false;
  float dropoff_end = 0.f;   ///< distance behind the surface where the drop-off ends
  float behind_weight = 0.f; ///< floor weight beyond dropoff_end (when dropoff_end < trunc)

  /** \brief The image part: \a depth (width × height, row-major), the pinhole intrinsics of
   * \a k and the voxel size; the update part stays at its defaults. */
  static RowUpdateSettings forImage (const float* depth, int width, int height, const CameraIntrinsics& k,
                                     float voxel_size)
  {
    RowUpdateSettings s;
    s.depth = depth;
    s.width = width;
    s.height = height;
    s.fx = k.fx;
    s.fy = k.fy;
    s.cx = k.cx;
    s.cy = k.cy;
    s.voxel_size = voxel_size;
    return s;
  }
};

/** \brief Row kernels; null when the CPU lacks AVX2 (the callers' scalar loops run then). */
struct RowKernels
{
  /** \brief Projective update of the 8 voxels (ix = 0..7) of block row \a row_index
   * (jy + 8·kz) whose first voxel centre is at \a row (camera frame), stepping \a ax per voxel:
   * distance codes \a sdf, weight codes \a weight (8 of each, TSDFBlock's) and free bits. No
   * colour, no carve-only pixels.
   * \return true when a voxel or a free bit changed */
  bool (*update_row) (const RowUpdateSettings& s, const float row[3], const float ax[3], std::int16_t* sdf,
                      std::uint8_t* weight, TSDFBlock::VoxelMask& free, int row_index)
    = nullptr;
  /** \brief Free-space test of 8 voxels as collectFreeBlocks() does it: bit ix set when the
   * voxel centre lies deeper than \a min_depth, projects into the image, and the depth there
   * exceeds its z by more than a voxel. */
  std::uint8_t (*free_row) (const RowUpdateSettings& s, const float row[3], const float ax[3],
                            float min_depth)
    = nullptr;
};

/** \brief The kernels for this CPU (chosen once); none while the environment variable
 * PCL_GE_TSDF_SCALAR is set to anything but "" or "0" (read at every call: the scalar loops
 * then run, for comparisons). */
const RowKernels& rowKernels ();

} // namespace detail
} // namespace grasp_envelope
} // namespace pcl
