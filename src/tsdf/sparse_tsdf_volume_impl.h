// Private to the library: the storage behind SparseTSDFVolume and the helpers its source files
// share (kept out of the public headers so users do not need tsl::robin_map).
#pragma once

#include <pcl_grasp_envelope/common/camera_intrinsics.h>
#include <pcl_grasp_envelope/common/cell_key.h>
#include <pcl_grasp_envelope/tsdf/sparse_tsdf_volume.h>

#include <tsl/robin_map.h>
#include <tsl/robin_set.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

namespace pcl
{
namespace grasp_envelope
{
namespace detail
{

/** \brief Block of a global voxel index (floor division by 8; arithmetic shift floors). */
inline Eigen::Vector3i
blockOfVoxel (const Eigen::Vector3i& g)
{
  return {g.x () >> 3, g.y () >> 3, g.z () >> 3};
}

/** \brief True when block \a b has a hash-map key (packCellKey() does not wrap). */
inline bool
blockInRange (const Eigen::Vector3i& b)
{
  return cellKeyInRange (b);
}

using BlockMap = tsl::robin_map<std::uint64_t, std::unique_ptr<TSDFBlock>, CellKeyHash>;
using KeySet = tsl::robin_set<std::uint64_t, CellKeyHash>;

/** \brief Visits the cells of the unit grid (block units) crossed by the segment a → b, in
 * order (Amanatides & Woo). */
template <typename Visit>
void
traverseBlocks (const Eigen::Vector3f& a, const Eigen::Vector3f& b, Visit&& visit)
{
  Eigen::Vector3i cell (static_cast<int> (std::floor (a.x ())), static_cast<int> (std::floor (a.y ())),
                        static_cast<int> (std::floor (a.z ())));
  const Eigen::Vector3i last (static_cast<int> (std::floor (b.x ())), static_cast<int> (std::floor (b.y ())),
                              static_cast<int> (std::floor (b.z ())));
  const Eigen::Vector3f d = b - a;
  int step[3];
  float t_max[3], t_delta[3];
  for (int k = 0; k < 3; ++k)
  {
    if (d[k] > 0.f)
    {
      step[k] = 1;
      t_delta[k] = 1.f / d[k];
      t_max[k] = (static_cast<float> (cell[k]) + 1.f - a[k]) * t_delta[k];
    }
    else if (d[k] < 0.f)
    {
      step[k] = -1;
      t_delta[k] = -1.f / d[k];
      t_max[k] = (a[k] - static_cast<float> (cell[k])) * t_delta[k];
    }
    else
    {
      step[k] = 0;
      t_delta[k] = std::numeric_limits<float>::infinity ();
      t_max[k] = std::numeric_limits<float>::infinity ();
    }
  }
  // The number of steps is bounded by the Manhattan distance of the end cells (guards
  // against rounding loops).
  const int max_steps = (last - cell).cwiseAbs ().sum ();
  visit (cell);
  for (int s = 0; s < max_steps; ++s)
  {
    const int k = (t_max[0] < t_max[1]) ? (t_max[0] < t_max[2] ? 0 : 2) : (t_max[1] < t_max[2] ? 1 : 2);
    if (t_max[k] > 1.f)
      break;
    cell[k] += step[k];
    t_max[k] += t_delta[k];
    visit (cell);
  }
}

/** \brief Free-space tracking (sparse_tsdf_volume_free_space.cpp): the keys, sorted, of the
 * blocks not yet allocated, known free or in \a band that the frame certifies free (every
 * ray through the block's image footprint measured beyond it).
 * \param[in] depth width × height depths (metres, NaN: none), already range-filtered
 * \param[in] trunc truncation distance, metres
 * \param[in] block_size block edge, metres
 * \param[in] min_depth nearest depth of the volume, metres */
std::vector<std::uint64_t> collectFreeBlocks (const float* depth, int width, int height,
                                              const CameraIntrinsics& k,
                                              const Eigen::Isometry3f& camera_to_map, float trunc,
                                              float block_size, float min_depth, const BlockMap& blocks,
                                              const KeySet& known_free,
                                              const std::vector<std::uint64_t>& band, int num_threads);

} // namespace detail
} // namespace grasp_envelope

struct SparseTSDFVolume::Impl
{
  grasp_envelope::detail::BlockMap blocks;
  grasp_envelope::detail::KeySet free_blocks; // blocks certified empty by free-space tracking

  const TSDFBlock* find (const Eigen::Vector3i& b) const
  {
    auto it = blocks.find (grasp_envelope::packCellKey (b));
    return it == blocks.end () ? nullptr : it->second.get ();
  }
  bool isFree (const Eigen::Vector3i& b) const
  {
    return !free_blocks.empty () && free_blocks.count (grasp_envelope::packCellKey (b)) != 0;
  }
};

} // namespace pcl
