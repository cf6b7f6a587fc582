// SparseTSDFVolume integration: the truncation band of a frame, the memory budget, allocation
// and the projective update of the voxels.
#include <pcl_grasp_envelope/tsdf/sparse_tsdf_volume.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <new>
#include <omp.h>

#include "sparse_tsdf_volume_impl.h"
#include "tsdf_row_kernels.h"

namespace
{

constexpr int kSide = pcl::TSDFBlock::kSide;
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN ();

using pcl::grasp_envelope::detail::blockInRange;
using pcl::grasp_envelope::detail::KeySet;

// A new block at `key`: every voxel at +trunc (not yet observed), no colour yet (allocated
// when the block first fuses a coloured frame), and the free space certified before the block
// held a surface (the free-map entry itself stays for the caller to drop).
std::unique_ptr<pcl::TSDFBlock>
newBlock (std::uint64_t key, float trunc, const pcl::grasp_envelope::detail::FreeMap& free_blocks)
{
  std::unique_ptr<pcl::TSDFBlock> block (new pcl::TSDFBlock);
  block->index = pcl::grasp_envelope::unpackCellKey (key);
  block->sdf_unit = pcl::grasp_envelope::detail::distanceUnit (trunc);
  block->sdf.fill (static_cast<std::int16_t> (pcl::TSDFBlock::kDistanceCodeMax));
  block->weight.fill (0);
  if (const pcl::TSDFBlock::VoxelMask* free = free_blocks.find (key))
    block->free = *free;
  return block;
}

// Blocks of the truncation band: for every valid pixel, the segment of its ray between
// depths d − trunc and d + trunc (the voxels projective integration will update).
std::vector<std::uint64_t>
collectBandBlocks (const float* depth, int width, int height, const pcl::CameraIntrinsics& k,
                   const Eigen::Isometry3f& camera_to_map, float trunc, float block_size, int num_threads)
{
  const Eigen::Matrix3f r = camera_to_map.linear () / block_size;
  const Eigen::Vector3f t = camera_to_map.translation () / block_size;
  std::vector<KeySet> sets (num_threads);
#pragma omp parallel num_threads(num_threads)
  {
    KeySet& set = sets[omp_get_thread_num ()];
    set.reserve (4096);
    std::uint64_t last_key = ~std::uint64_t (0);
    pcl::grasp_envelope::detail::RecentKeys recent;
#pragma omp for schedule(static)
    for (int v = 0; v < height; ++v)
      for (int u = 0; u < width; ++u)
      {
        const float d = depth[static_cast<std::size_t> (v) * width + u];
        if (!(d > 0.f))
          continue;
        const Eigen::Vector3f ray ((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.f);
        const Eigen::Vector3f a = r * (ray * (d - trunc)) + t;
        const Eigen::Vector3f b = r * (ray * (d + trunc)) + t;
        pcl::grasp_envelope::detail::traverseBlocks (
          a, b,
          [&] (const Eigen::Vector3i& cell)
          {
            if (!blockInRange (cell))
              return;
            const std::uint64_t key = pcl::grasp_envelope::packCellKey (cell);
            if (key != last_key) // neighbouring pixels mostly repeat the same blocks
            {
              if (!recent.seen (key))
                set.insert (key);
              last_key = key;
            }
          });
      }
  }
  KeySet all = std::move (sets[0]);
  for (int i = 1; i < num_threads; ++i)
    all.insert (sets[i].begin (), sets[i].end ());
  std::vector<std::uint64_t> keys (all.begin (), all.end ());
  std::sort (keys.begin (), keys.end ()); // a fixed order, whatever the thread count
  return keys;
}

} // namespace

bool
pcl::SparseTSDFVolume::integrate (const ProjectiveFrame& frame)
{
  constexpr const char* kWhere = "pcl::SparseTSDFVolume::integrate";
  std::string error;
  if (!frame.isValid (&error))
    return fail (kWhere, error);
  const int width = frame.width, height = frame.height;
  const std::size_t num_pixels = frame.numPixels ();
  // Depths outside [min_depth, max_depth] count as no measurement.
  std::vector<float> in_range (num_pixels);
  std::size_t valid = 0;
  const float lo = parameters_.min_depth, hi = parameters_.max_depth;
  for (std::size_t i = 0; i < num_pixels; ++i)
  {
    const float d = frame.depth[i];
    const bool ok = d >= lo && d <= hi; // false for NaN
    in_range[i] = ok ? d : kNaN;
    valid += ok;
  }
  if (valid == 0)
    return fail (kWhere, "the frame has no valid depth in [" + std::to_string (lo) + ", "
                           + std::to_string (hi) + "] m (empty or all-NaN)");
  const float* depth = in_range.data ();
  const std::uint8_t* rgb = parameters_.use_color && !frame.rgb.empty () ? frame.rgb.data () : nullptr;
  const CameraIntrinsics k = frame.intrinsics;
  // Re-orthonormalize so tiny numeric drift in the given pose does not shear the volume.
  Eigen::Isometry3f camera_to_map = frame.camera_to_map;
  {
    Eigen::Quaternionf q (camera_to_map.linear ());
    q.normalize ();
    camera_to_map.linear () = q.toRotationMatrix ();
  }
  const Eigen::Matrix3f r_cw = camera_to_map.linear ().transpose ();
  const Eigen::Vector3f t_cw = -(r_cw * camera_to_map.translation ());

  const float vs = parameters_.voxel_size;
  const float trunc = parameters_.truncation_distance;
  const float block_size = vs * kSide;
  const int num_threads = parameters_.num_threads > 0 ? parameters_.num_threads : omp_get_max_threads ();

  // Carve-only pixels allocate no band blocks.
  const std::uint8_t* carve_only = frame.carve_only.empty () ? nullptr : frame.carve_only.data ();
  std::vector<float> band_depth;
  if (carve_only)
  {
    band_depth = in_range;
    for (std::size_t i = 0; i < num_pixels; ++i)
      if (carve_only[i])
        band_depth[i] = kNaN;
  }

  // 1. The blocks of the truncation band; nothing is written before the budget check.
  const std::vector<std::uint64_t> band = collectBandBlocks (
    carve_only ? band_depth.data () : depth, width, height, k, camera_to_map, trunc, block_size, num_threads);
  std::size_t new_blocks = 0;
  for (std::uint64_t key : band)
    new_blocks += impl_->blocks.count (key) == 0;
  std::vector<grasp_envelope::detail::FreeBlockUpdate> free_updates;
  if (parameters_.track_free_space)
    free_updates = grasp_envelope::detail::collectFreeBlocks (depth, width, height, k, camera_to_map, trunc,
                                                              vs, parameters_.min_depth, impl_->free_blocks,
                                                              band, num_threads);
  std::size_t new_free = 0;
  for (const auto& up : free_updates)
    new_free += !impl_->free_blocks.contains (up.key) && impl_->blocks.count (up.key) == 0;
  if (parameters_.memory_budget_bytes > 0)
  {
    // Hash tables grow by doubling: count the growth the insertions would trigger.
    auto grown = [] (std::size_t size, std::size_t buckets, std::size_t add, float max_load)
    {
      std::size_t b = std::max<std::size_t> (buckets, 16);
      while (static_cast<float> (size + add) > max_load * static_cast<float> (b))
        b *= 2;
      return b;
    };
    // Colour is allocated for the band's blocks that have none yet (at most).
    std::size_t new_color = 0;
    if (rgb)
      for (std::uint64_t key : band)
      {
        auto it = impl_->blocks.find (key);
        new_color += it == impl_->blocks.end () || it->second->rgb.empty ();
      }
    const std::size_t needed = impl_->blockBytes () + new_blocks * grasp_envelope::detail::kBlockBytes
                               + new_color * grasp_envelope::detail::kColorBytes
                               + grown (impl_->blocks.size (), impl_->blocks.bucket_count (), new_blocks,
                                        impl_->blocks.max_load_factor ())
                                   * 24
                               + impl_->free_blocks.heapBytesAfterAdding (new_free);
    if (needed > parameters_.memory_budget_bytes)
    {
      return fail (kWhere,
                   "the frame needs " + std::to_string (new_blocks) + " new blocks; the volume would take "
                     + std::to_string (needed) + " bytes, over its memory budget of "
                     + std::to_string (parameters_.memory_budget_bytes) + " bytes (the volume is unchanged)");
    }
  }

  // 2. Allocate (serial: the hash map is not thread-safe for insertion).
  const std::uint64_t stamp = modification_count_ + 1;
  std::vector<TSDFBlock*> targets;
  targets.reserve (band.size ());
  try
  {
    impl_->blocks.reserve (impl_->blocks.size () + new_blocks);
    for (std::uint64_t key : band)
    {
      auto& slot = impl_->blocks[key];
      // Free-map entries of new blocks are dropped after integration (kept for a rollback).
      if (!slot)
        slot = newBlock (key, trunc, impl_->free_blocks);
      targets.push_back (slot.get ());
    }
  }
  catch (const std::bad_alloc&)
  {
    // Roll back the blocks of this frame that are still untouched (all of them: none has
    // been integrated yet), so the volume is as it was.
    for (std::uint64_t key : band)
    {
      auto it = impl_->blocks.find (key);
      if (it != impl_->blocks.end () && it->second && it->second->stamp == 0
          && std::all_of (it->second->weight.begin (), it->second->weight.end (),
                          [] (std::uint8_t c) { return c == 0; }))
        impl_->blocks.erase (it);
    }
    return fail (kWhere, "out of memory allocating " + std::to_string (new_blocks)
                           + " blocks (the volume is unchanged)");
  }

  // 3. Projective update, parallel over blocks: each voxel belongs to one block, so the
  // result does not depend on the thread count.
  const float max_weight = parameters_.max_weight;
  const bool depth_weighting = parameters_.depth_weighting;
  // With truncation of one voxel the drop-off would divide by zero: nothing to drop then.
  const bool dropoff = parameters_.weight_dropoff && trunc > vs * 1.001f;
  // The weight reaches its floor two voxels behind the surface (or at −truncation).
  const float dropoff_end = std::min (trunc, 2.f * vs);
  constexpr float kBehindWeight = 0.01f;
  const Eigen::Vector3f ax = r_cw.col (0) * vs, ay = r_cw.col (1) * vs, az = r_cw.col (2) * vs;
  const std::ptrdiff_t num_targets = static_cast<std::ptrdiff_t> (targets.size ());
  // Without colour and carve-only pixels, whole rows of 8 voxels at once (same results).
  const auto update_row = rgb || carve_only ? nullptr : grasp_envelope::detail::rowKernels ().update_row;
  grasp_envelope::detail::RowUpdateSettings row_settings
    = grasp_envelope::detail::RowUpdateSettings::forImage (depth, width, height, k, vs);
  row_settings.trunc = trunc;
  row_settings.max_weight = max_weight;
  row_settings.depth_weighting = depth_weighting;
  row_settings.dropoff = dropoff;
  row_settings.dropoff_end = dropoff_end;
  row_settings.behind_weight = kBehindWeight;
  const float sdf_unit = grasp_envelope::detail::distanceUnit (trunc);
  const float inv_sdf_unit = grasp_envelope::detail::inverseDistanceUnit (trunc);
  row_settings.sdf_unit = sdf_unit;
  row_settings.inv_sdf_unit = inv_sdf_unit;
#pragma omp parallel for schedule(dynamic, 16) num_threads(num_threads)
  for (std::ptrdiff_t bi = 0; bi < num_targets; ++bi)
  {
    TSDFBlock& block = *targets[bi];
    const Eigen::Vector3f origin
      = ((block.index * kSide).cast<float> () + Eigen::Vector3f::Constant (0.5f)) * vs;
    const Eigen::Vector3f p0 = r_cw * origin + t_cw;
    bool changed = false;
    if (update_row)
    {
      for (int kz = 0; kz < kSide; ++kz)
        for (int jy = 0; jy < kSide; ++jy)
        {
          const Eigen::Vector3f row = p0 + static_cast<float> (jy) * ay + static_cast<float> (kz) * az;
          const int first = TSDFBlock::linear (0, jy, kz);
          changed |= update_row (row_settings, row.data (), ax.data (), &block.sdf[first],
                                 &block.weight[first], block.free, jy + kSide * kz);
        }
      if (changed)
        block.stamp = stamp;
      continue;
    }
    for (int kz = 0; kz < kSide; ++kz)
      for (int jy = 0; jy < kSide; ++jy)
      {
        const Eigen::Vector3f row = p0 + static_cast<float> (jy) * ay + static_cast<float> (kz) * az;
        for (int ix = 0; ix < kSide; ++ix)
        {
          const float x = row.x () + ix * ax.x (), y = row.y () + ix * ax.y (), z = row.z () + ix * ax.z ();
          if (!(z > 0.f))
            continue;
          const float inv_z = 1.f / z;
          const float uf = k.fx * x * inv_z + k.cx + 0.5f, vf = k.fy * y * inv_z + k.cy + 0.5f;
          if (!(uf >= 0.f && vf >= 0.f && uf < static_cast<float> (width)
                && vf < static_cast<float> (height)))
            continue;
          const std::size_t pix
            = static_cast<std::size_t> (static_cast<int> (vf)) * width + static_cast<int> (uf);
          const float d = depth[pix];
          if (!(d > 0.f))
            continue;
          float sdf = d - z; // projective distance along the optical axis
          // Per-voxel free space: the ray passed the voxel centre more than a voxel in front
          // of the measured depth.
          if (sdf > vs && !TSDFBlock::test (block.free, TSDFBlock::linear (ix, jy, kz)))
          {
            TSDFBlock::set (block.free, TSDFBlock::linear (ix, jy, kz));
            changed = true;
          }
          if (carve_only && carve_only[pix] && sdf < trunc)
            continue; // a carve-only pixel clears space, it adds no surface
          if (sdf < -trunc)
            continue;
          sdf = std::min (sdf, trunc);
          float w = depth_weighting ? std::min (1.f, 1.f / (d * d)) : 1.f;
          if (dropoff && sdf < -vs)
          {
            // Linear from 1 at −1 voxel to 0 at −dropoff_end; beyond, a floor weight keeps
            // the space behind the surface observed without moving a thin wall's far face.
            const float fall = (dropoff_end + sdf) / (dropoff_end - vs);
            w *= dropoff_end < trunc ? std::max (kBehindWeight, fall) : fall;
            if (!(w > 0.f))
              continue;
          }
          // Running average on the decoded voxel, stored back as the nearest codes.
          const int li = TSDFBlock::linear (ix, jy, kz);
          const float old_w = TSDFBlock::decodeWeight (block.weight[li]);
          const float old_s = static_cast<float> (block.sdf[li]) * sdf_unit;
          const float w_sum = old_w + w;
          block.sdf[li] = TSDFBlock::encodeDistance ((old_s * old_w + sdf * w) / w_sum, inv_sdf_unit);
          if (rgb)
          {
            if (block.rgb.empty ())
              block.rgb.assign (3 * TSDFBlock::kVoxels, 0);
            std::uint8_t* c = &block.rgb[3 * static_cast<std::size_t> (li)];
            for (int ch = 0; ch < 3; ++ch)
              c[ch]
                = static_cast<std::uint8_t> (std::lround ((c[ch] * old_w + rgb[3 * pix + ch] * w) / w_sum));
          }
          block.weight[li] = TSDFBlock::encodeWeight (std::min (w_sum, max_weight));
          changed = true;
        }
      }
    if (changed)
      block.stamp = stamp;
  }
  // Blocks of the band that no voxel update reached stay allocated (they are in the band
  // of a measured surface); mark them so meshers see them.
  for (TSDFBlock* b : targets)
    if (b->stamp == 0)
      b->stamp = stamp;

  // 4. Evidence: the voxel holding each measured point of the frame (carve-only pixels add
  // none), whatever the averaged distance says. Its block is in the band (the band spans
  // the whole ray segment d ± trunc), so it is allocated.
  // Parallel over image rows: the block map is only read, bits are set by atomic OR (the
  // result is the same for any thread count), and the stamp, the same value from every
  // thread, atomically.
  {
    const Eigen::Matrix3f r_wc = camera_to_map.linear () / vs;
    const Eigen::Vector3f t_wc = camera_to_map.translation () / vs;
    const auto& blocks = impl_->blocks;
#pragma omp parallel num_threads(num_threads)
    {
      TSDFBlock* cached = nullptr;
      Eigen::Vector3i cached_index (std::numeric_limits<int>::min (), 0, 0);
#pragma omp for schedule(static)
      for (int v = 0; v < height; ++v)
        for (int u = 0; u < width; ++u)
        {
          const std::size_t pix = static_cast<std::size_t> (v) * width + u;
          const float d = depth[pix];
          if (!(d > 0.f) || (carve_only && carve_only[pix]))
            continue;
          // Pixel (u, v) has its centre at (u, v): the inverse of the update's projection.
          const Eigen::Vector3f q
            = r_wc * Eigen::Vector3f ((u - k.cx) / k.fx * d, (v - k.cy) / k.fy * d, d) + t_wc;
          const Eigen::Vector3i g (static_cast<int> (std::floor (q.x ())),
                                   static_cast<int> (std::floor (q.y ())),
                                   static_cast<int> (std::floor (q.z ())));
          const Eigen::Vector3i b = grasp_envelope::detail::blockOfVoxel (g);
          if (b != cached_index)
          {
            cached_index = b;
            auto it = blockInRange (b) ? blocks.find (grasp_envelope::packCellKey (b)) : blocks.end ();
            cached = it == blocks.end () ? nullptr : it->second.get ();
          }
          if (!cached)
            continue; // only out of the key range
          const int li = TSDFBlock::linear (g.x () & 7, g.y () & 7, g.z () & 7);
          std::uint64_t& word = cached->evidence[li >> 6];
          const std::uint64_t bit = std::uint64_t (1) << (li & 63);
          if (!(__atomic_load_n (&word, __ATOMIC_RELAXED) & bit))
          {
            __atomic_fetch_or (&word, bit, __ATOMIC_RELAXED);
            __atomic_store_n (&cached->stamp, stamp, __ATOMIC_RELAXED);
          }
        }
    }
  }

  // 5. Free space outside the band: into the block when it is allocated, else the free map.
  for (const auto& up : free_updates)
  {
    auto it = impl_->blocks.find (up.key);
    if (it == impl_->blocks.end ())
    {
      impl_->free_blocks.merge (up.key, up.mask);
      continue;
    }
    TSDFBlock::VoxelMask& mask = it->second->free;
    for (int w = 0; w < static_cast<int> (mask.size ()); ++w)
      mask[w] |= up.mask[w];
  }
  for (std::uint64_t key : band)
    impl_->free_blocks.erase (key); // now kept by the block
  modification_count_ = stamp;
  last_error_.clear ();
  return true;
}

bool
pcl::SparseTSDFVolume::addEvidencePoints (const std::vector<Eigen::Vector3f>& points_map)
{
  constexpr const char* kWhere = "pcl::SparseTSDFVolume::addEvidencePoints";
  if (points_map.empty ())
  {
    last_error_.clear ();
    return true;
  }
  const float vs = parameters_.voxel_size;
  std::vector<std::pair<std::uint64_t, int>> marks; // block key, voxel of the block
  marks.reserve (points_map.size ());
  KeySet new_keys;
  for (const Eigen::Vector3f& p : points_map)
  {
    if (!p.allFinite ())
      return fail (kWhere, "a point is not finite (the volume is unchanged)");
    const Eigen::Vector3f q = p / vs;
    const Eigen::Vector3i g (static_cast<int> (std::floor (q.x ())), static_cast<int> (std::floor (q.y ())),
                             static_cast<int> (std::floor (q.z ())));
    const Eigen::Vector3i b = grasp_envelope::detail::blockOfVoxel (g);
    if (!blockInRange (b))
      return fail (kWhere, "a point lies outside the volume's index range (the volume is unchanged)");
    const std::uint64_t key = grasp_envelope::packCellKey (b);
    if (!impl_->blocks.count (key))
      new_keys.insert (key);
    marks.emplace_back (key, TSDFBlock::linear (g.x () & 7, g.y () & 7, g.z () & 7));
  }
  if (parameters_.memory_budget_bytes > 0)
  {
    const std::size_t block_bytes = grasp_envelope::detail::kBlockBytes + 48; // and its hash-map slot
    if (memoryUsage () + new_keys.size () * block_bytes > parameters_.memory_budget_bytes)
      return fail (kWhere, "the points need " + std::to_string (new_keys.size ())
                             + " new blocks, over the memory budget of "
                             + std::to_string (parameters_.memory_budget_bytes)
                             + " bytes (the volume is unchanged)");
  }
  const std::uint64_t stamp = modification_count_ + 1;
  const float trunc = parameters_.truncation_distance;
  for (const auto& [key, li] : marks)
  {
    auto& slot = impl_->blocks[key];
    if (!slot)
    {
      slot = newBlock (key, trunc, impl_->free_blocks);
      impl_->free_blocks.erase (key); // now kept by the block
    }
    if (!TSDFBlock::test (slot->evidence, li))
    {
      TSDFBlock::set (slot->evidence, li);
      slot->stamp = stamp;
    }
  }
  modification_count_ = stamp;
  last_error_.clear ();
  return true;
}
