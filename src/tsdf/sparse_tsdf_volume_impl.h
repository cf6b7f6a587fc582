// Private to the library: the storage behind SparseTSDFVolume and the helpers its source files
// share (kept out of the public headers so users do not need tsl::robin_map).
#pragma once

#include <pcl_grasp_envelope/common/camera_intrinsics.h>
#include <pcl_grasp_envelope/common/cell_key.h>
#include <pcl_grasp_envelope/tsdf/sparse_tsdf_volume.h>

#include <tsl/robin_map.h>
#include <tsl/robin_set.h>

#include <algorithm>
#include <array>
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

/** \brief Metres per distance code of a volume with truncation \a trunc (TSDFBlock::sdf_unit). */
inline float
distanceUnit (float trunc)
{
  return trunc / static_cast<float> (TSDFBlock::kDistanceCodeMax);
}

/** \brief Distance codes per metre (the inverse of distanceUnit(), as encodeDistance() takes it). */
inline float
inverseDistanceUnit (float trunc)
{
  return static_cast<float> (TSDFBlock::kDistanceCodeMax) / trunc;
}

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

/** \brief Direct-mapped memory of recently seen keys, in front of a KeySet: neighbouring pixels
 * and rays mostly reach the same blocks, and a hit here skips the hash-set insertion (a miss
 * only costs an insertion that finds the key present). */
class RecentKeys
{
public:
  RecentKeys () { slots_.fill (~std::uint64_t (0)); }
  /** \brief True when \a key is remembered; otherwise remembers it (forgetting the key in its
   * slot) and returns false. */
  bool seen (std::uint64_t key)
  {
    std::uint64_t& slot = slots_[(key * 0x9E3779B97F4A7C15ull) >> (64 - kBits)];
    if (slot == key)
      return true;
    slot = key;
    return false;
  }

private:
  static constexpr int kBits = 12;
  std::array<std::uint64_t, std::size_t (1) << kBits> slots_;
};

/** \brief Heap bytes of one block without colour (the block and its allocation overhead). */
constexpr std::size_t kBlockBytes = sizeof (TSDFBlock) + 16;
/** \brief Heap bytes of one block's colour (TSDFBlock::rgb, allocated on first colour). */
constexpr std::size_t kColorBytes = 3 * TSDFBlock::kVoxels + 16;

/** \brief True when every bit of \a mask is set. */
inline bool
allSet (const TSDFBlock::VoxelMask& mask)
{
  for (std::uint64_t w : mask)
    if (w != ~std::uint64_t (0))
      return false;
  return true;
}

/** \brief Free voxels of unallocated blocks: blocks seen free whole as bare keys (most of them,
 * 16 bytes a bucket), the others with their 512-bit mask (80 bytes a bucket). */
class FreeMap
{
public:
  /** \brief Free mask of block \a key (all set for a wholly free block), or null. */
  const TSDFBlock::VoxelMask* find (std::uint64_t key) const
  {
    if (full_.count (key))
      return &allFree ();
    auto it = partial_.find (key);
    return it == partial_.end () ? nullptr : &it->second;
  }
  /** \brief True when block \a key has an entry. */
  bool contains (std::uint64_t key) const { return full_.count (key) || partial_.count (key); }
  /** \brief True when every voxel of block \a key is free. */
  bool isFull (std::uint64_t key) const { return full_.count (key) != 0; }
  /** \brief ORs \a mask into block \a key's entry (created when absent). */
  void merge (std::uint64_t key, const TSDFBlock::VoxelMask& mask)
  {
    if (full_.count (key))
      return;
    auto it = partial_.find (key);
    TSDFBlock::VoxelMask merged = mask;
    if (it != partial_.end ())
      for (std::size_t w = 0; w < merged.size (); ++w)
        merged[w] |= it->second[w];
    if (allSet (merged))
    {
      if (it != partial_.end ())
        partial_.erase (it);
      full_.insert (key);
    }
    else if (it != partial_.end ())
      it.value () = merged;
    else
      partial_.emplace (key, merged);
  }
  /** \brief Drops block \a key's entry. */
  void erase (std::uint64_t key)
  {
    full_.erase (key);
    partial_.erase (key);
  }
  std::size_t size () const { return full_.size () + partial_.size (); } ///< entries
  bool empty () const { return full_.empty () && partial_.empty (); }    ///< no entries
  void clear ()                                                          ///< drops all entries
  {
    full_.clear ();
    partial_.clear ();
  }
  /** \brief Heap bytes of the two tables. */
  std::size_t heapBytes () const
  {
    return full_.bucket_count () * kFullBucketBytes + partial_.bucket_count () * kPartialBucketBytes;
  }
  /** \brief Heap bytes after adding \a add entries, counted as partial ones (an upper bound). */
  std::size_t heapBytesAfterAdding (std::size_t add) const
  {
    std::size_t b = std::max<std::size_t> (partial_.bucket_count (), 16);
    while (static_cast<float> (partial_.size () + add) > partial_.max_load_factor () * static_cast<float> (b))
      b *= 2;
    return full_.bucket_count () * kFullBucketBytes + b * kPartialBucketBytes;
  }
  /** \brief Calls \a f (key, mask) for every entry (unspecified order). */
  template <typename F> void forEach (F&& f) const
  {
    for (std::uint64_t key : full_)
      f (key, allFree ());
    for (const auto& kv : partial_)
      f (kv.first, kv.second);
  }

private:
  static constexpr std::size_t kFullBucketBytes = 16;
  static constexpr std::size_t kPartialBucketBytes
    = sizeof (std::uint64_t) + sizeof (TSDFBlock::VoxelMask) + 8;
  static const TSDFBlock::VoxelMask& allFree ()
  {
    static const TSDFBlock::VoxelMask all = []
    {
      TSDFBlock::VoxelMask m;
      m.fill (~std::uint64_t (0));
      return m;
    }();
    return all;
  }
  KeySet full_;
  tsl::robin_map<std::uint64_t, TSDFBlock::VoxelMask, CellKeyHash> partial_;
};

/** \brief The free voxels one frame certifies in one block (free-space tracking). */
struct FreeBlockUpdate
{
  std::uint64_t key = 0;       ///< the block
  TSDFBlock::VoxelMask mask{}; ///< its voxels seen free (bits as TSDFBlock::free)
};

/** \brief Free-space tracking (sparse_tsdf_volume_free_space.cpp): the voxels, per block and
 * sorted by block key, that the frame certifies free in blocks outside \a band (whose voxels
 * the projective update handles): a voxel is free when the ray through its centre measured a
 * depth more than one voxel beyond it. Whole blocks in front of every ray through their image
 * footprint are certified at once; others voxel by voxel.
 * \param[in] depth width × height depths (metres, NaN: none), already range-filtered
 * \param[in] trunc truncation distance, metres
 * \param[in] voxel_size voxel edge, metres
 * \param[in] min_depth nearest depth of the volume, metres
 * \param[in] known_free the volume's free map (blocks already entirely free are skipped)
 * \param[in] band sorted keys of the frame's truncation band */
std::vector<FreeBlockUpdate> collectFreeBlocks (const float* depth, int width, int height,
                                                const CameraIntrinsics& k,
                                                const Eigen::Isometry3f& camera_to_map, float trunc,
                                                float voxel_size, float min_depth, const FreeMap& known_free,
                                                const std::vector<std::uint64_t>& band, int num_threads);

} // namespace detail
} // namespace grasp_envelope

struct SparseTSDFVolume::Impl
{
  grasp_envelope::detail::BlockMap blocks;
  // Free voxels of blocks that are not allocated (free-space tracking); an allocated block keeps
  // its own (TSDFBlock::free) and has no entry here.
  grasp_envelope::detail::FreeMap free_blocks;

  /** \brief Heap bytes of the blocks (with their colour), without the hash maps. */
  std::size_t blockBytes () const
  {
    std::size_t n = blocks.size () * grasp_envelope::detail::kBlockBytes;
    for (const auto& kv : blocks)
      n += kv.second->rgb.empty () ? 0 : grasp_envelope::detail::kColorBytes;
    return n;
  }
  const TSDFBlock* find (const Eigen::Vector3i& b) const
  {
    auto it = blocks.find (grasp_envelope::packCellKey (b));
    return it == blocks.end () ? nullptr : it->second.get ();
  }
  /** \brief Free mask of the unallocated block \a b, or null. */
  const TSDFBlock::VoxelMask* freeMask (const Eigen::Vector3i& b) const
  {
    return free_blocks.empty () ? nullptr : free_blocks.find (grasp_envelope::packCellKey (b));
  }
};

} // namespace pcl
