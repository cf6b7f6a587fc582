// Private to the library: the storage behind SparseTSDFVolume (kept out of the public headers so
// users do not need tsl::robin_map).
#pragma once

#include <pcl_grasp_envelope/common/camera_intrinsics.h>
#include <pcl_grasp_envelope/common/pose_utils.h>
#include <pcl_grasp_envelope/tsdf/sparse_tsdf_volume.h>

#include <tsl/robin_map.h>
#include <tsl/robin_set.h>

#include <cstdint>
#include <memory>
#include <string>

namespace pcl
{
namespace grasp_envelope
{
namespace detail
{

/** \brief The checks every projective integration makes before touching a map: valid
 * intrinsics for a \a width × \a height image and a rigid sensor pose. False with the
 * reason in \a why. */
inline bool
checkProjection (const CameraIntrinsics& k, int width, int height, const Eigen::Isometry3f& camera_to_map,
                 std::string& why)
{
  std::string reason;
  if (!k.isValid (&reason))
  {
    why = "invalid intrinsics: " + reason;
    return false;
  }
  if (!k.matchesSize (width, height))
  {
    why = "intrinsics are for " + std::to_string (k.width) + " × " + std::to_string (k.height)
          + " but the input is " + std::to_string (width) + " × " + std::to_string (height);
    return false;
  }
  if (!isRigidTransform (camera_to_map, 1e-3f, &reason))
  {
    why = "the sensor pose is not rigid: " + reason;
    return false;
  }
  return true;
}

/** \brief 21 bits per coordinate (±2^20 blocks: ±42 km at 5 mm voxels). */
inline std::uint64_t
packBlockKey (int x, int y, int z)
{
  constexpr std::uint64_t mask = (std::uint64_t (1) << 21) - 1;
  constexpr int offset = 1 << 20;
  return ((std::uint64_t (x + offset) & mask) << 42) | ((std::uint64_t (y + offset) & mask) << 21)
         | (std::uint64_t (z + offset) & mask);
}

inline std::uint64_t
packBlockKey (const Eigen::Vector3i& b)
{
  return packBlockKey (b.x (), b.y (), b.z ());
}

inline Eigen::Vector3i
unpackBlockKey (std::uint64_t key)
{
  constexpr std::uint64_t mask = (std::uint64_t (1) << 21) - 1;
  constexpr int offset = 1 << 20;
  return {static_cast<int> ((key >> 42) & mask) - offset, static_cast<int> ((key >> 21) & mask) - offset,
          static_cast<int> (key & mask) - offset};
}

/** \brief Largest block coordinate magnitude that packs without wrapping. */
constexpr int kMaxBlockCoordinate = (1 << 20) - 1;

/** \brief Block of a global voxel index (floor division by 8; arithmetic shift floors). */
inline Eigen::Vector3i
blockOfVoxel (const Eigen::Vector3i& g)
{
  return {g.x () >> 3, g.y () >> 3, g.z () >> 3};
}

struct KeyHash
{
  std::size_t operator() (std::uint64_t k) const
  {
    // splitmix64 finalizer: packed keys are very regular, robin hood hashing wants spread.
    k ^= k >> 30;
    k *= 0xbf58476d1ce4e5b9ull;
    k ^= k >> 27;
    k *= 0x94d049bb133111ebull;
    k ^= k >> 31;
    return static_cast<std::size_t> (k);
  }
};

using BlockMap = tsl::robin_map<std::uint64_t, std::unique_ptr<TSDFBlock>, KeyHash>;
using KeySet = tsl::robin_set<std::uint64_t, KeyHash>;

} // namespace detail
} // namespace grasp_envelope

struct SparseTSDFVolume::Impl
{
  grasp_envelope::detail::BlockMap blocks;
  grasp_envelope::detail::KeySet free_blocks; // blocks certified empty by free-space tracking

  const TSDFBlock* find (const Eigen::Vector3i& b) const
  {
    auto it = blocks.find (grasp_envelope::detail::packBlockKey (b));
    return it == blocks.end () ? nullptr : it->second.get ();
  }
  bool isFree (const Eigen::Vector3i& b) const
  {
    return !free_blocks.empty () && free_blocks.count (grasp_envelope::detail::packBlockKey (b)) != 0;
  }
};

} // namespace pcl
