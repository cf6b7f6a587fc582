// SparseTSDFVolume free-space tracking: voxels in front of the measured surfaces that a frame
// certifies empty, so that occupancy queries answer Free there (and only there) without
// allocating TSDF voxels: one bit per voxel, kept per 8³ block.
#include <pcl_grasp_envelope/tsdf/sparse_tsdf_volume.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <omp.h>

#include "sparse_tsdf_volume_impl.h"
#include "tsdf_row_kernels.h"

namespace
{

constexpr int kSide = pcl::TSDFBlock::kSide;

// Tiles of kTile × kTile pixels keep the minimum depth of the tile (0 when a pixel of the
// tile has no measurement: no whole block can be certified through it) and the maximum
// measured depth (how far a ray of the tile may certify anything).
constexpr int kTile = 8;

struct TileImage
{
  int tw = 0, th = 0;
  std::vector<float> min_depth, max_depth;
};

TileImage
makeTiles (const float* depth, int width, int height)
{
  TileImage t;
  t.tw = (width + kTile - 1) / kTile;
  t.th = (height + kTile - 1) / kTile;
  t.min_depth.assign (static_cast<std::size_t> (t.tw) * t.th, std::numeric_limits<float>::infinity ());
  t.max_depth.assign (static_cast<std::size_t> (t.tw) * t.th, 0.f);
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u)
    {
      const float d = depth[static_cast<std::size_t> (v) * width + u];
      const std::size_t ti = static_cast<std::size_t> (v / kTile) * t.tw + u / kTile;
      float& m = t.min_depth[ti];
      m = (d > 0.f) ? std::min (m, d) : 0.f; // NaN → 0, and 0 stays 0 (min)
      if (d > 0.f)
        t.max_depth[ti] = std::max (t.max_depth[ti], d);
    }
  return t;
}

enum class BlockFreedom
{
  NONE,    // no voxel centre can lie more than the margin in front of a measured depth
  PARTIAL, // voxel by voxel
  FULL     // the whole block lies more than the margin in front of every ray through it
};

// Classifies a block (corners c, camera frame) against the depths of its image footprint:
// FULL when all pixels of the footprint are measured and the block's largest depth plus the
// margin is below their smallest depth; NONE when its smallest depth plus the margin reaches
// beyond their largest (every voxel centre projects into the footprint and lies deeper).
BlockFreedom
classifyBlock (const Eigen::Vector3f corners_cam[8], const pcl::CameraIntrinsics& k, const TileImage& tiles,
               float min_depth, float margin)
{
  float u_lo = std::numeric_limits<float>::infinity (), v_lo = u_lo, u_hi = -u_lo, v_hi = -u_lo, z_hi = 0.f,
        z_lo = u_lo;
  for (int c = 0; c < 8; ++c)
  {
    const Eigen::Vector3f& p = corners_cam[c];
    if (!(p.z () > min_depth))
      return BlockFreedom::PARTIAL;
    const float u = k.fx * p.x () / p.z () + k.cx, v = k.fy * p.y () / p.z () + k.cy;
    u_lo = std::min (u_lo, u);
    u_hi = std::max (u_hi, u);
    v_lo = std::min (v_lo, v);
    v_hi = std::max (v_hi, v);
    z_hi = std::max (z_hi, p.z ());
    z_lo = std::min (z_lo, p.z ());
  }
  // Pixel centres at integers: the footprint's pixels are round(u_lo) .. round(u_hi).
  const int u0 = static_cast<int> (std::floor (u_lo + 0.5f)),
            u1 = static_cast<int> (std::floor (u_hi + 0.5f));
  const int v0 = static_cast<int> (std::floor (v_lo + 0.5f)),
            v1 = static_cast<int> (std::floor (v_hi + 0.5f));
  const bool inside = u0 >= 0 && v0 >= 0 && u1 < k.width && v1 < k.height;
  const int cu0 = std::max (u0, 0), cv0 = std::max (v0, 0), cu1 = std::min (u1, k.width - 1),
            cv1 = std::min (v1, k.height - 1);
  if (cu0 > cu1 || cv0 > cv1)
    return BlockFreedom::NONE;
  float lowest = std::numeric_limits<float>::infinity (), deepest = 0.f;
  for (int tv = cv0 / kTile; tv <= cv1 / kTile; ++tv)
    for (int tu = cu0 / kTile; tu <= cu1 / kTile; ++tu)
    {
      const std::size_t ti = static_cast<std::size_t> (tv) * tiles.tw + tu;
      lowest = std::min (lowest, tiles.min_depth[ti]);
      deepest = std::max (deepest, tiles.max_depth[ti]);
    }
  if (inside && lowest > z_hi + margin)
    return BlockFreedom::FULL;
  if (!(deepest > z_lo + margin))
    return BlockFreedom::NONE;
  return BlockFreedom::PARTIAL;
}

} // namespace

// Candidate blocks in front of the surfaces: marched along one ray per tile (block-unit DDA
// from the near plane to the tile's farthest depth minus a voxel); each is then certified
// whole or skipped by classifyBlock(), or certified voxel by voxel (the ray through the voxel centre, the
// pixel the projective update would use, measured more than a voxel beyond it).
std::vector<pcl::grasp_envelope::detail::FreeBlockUpdate>
pcl::grasp_envelope::detail::collectFreeBlocks (const float* depth, int width, int height,
                                                const CameraIntrinsics& k,
                                                const Eigen::Isometry3f& camera_to_map, float trunc,
                                                float voxel_size, float min_depth, const FreeMap& known_free,
                                                const std::vector<std::uint64_t>& band, int num_threads)
{
  (void)trunc;
  const float block_size = voxel_size * kSide;
  const TileImage tiles = makeTiles (depth, width, height);
  const Eigen::Matrix3f r = camera_to_map.linear () / block_size;
  const Eigen::Vector3f t = camera_to_map.translation () / block_size;
  const Eigen::Matrix3f r_cw = camera_to_map.linear ().transpose ();
  const Eigen::Vector3f t_cw = -(r_cw * camera_to_map.translation ());
  // Each thread drops, from the blocks its tiles reached, those of the band (the projective
  // update sets their voxels' free bits) and those already entirely free; the rest are merged
  // into one sorted list (a fixed order, whatever the thread count).
  std::vector<std::vector<std::uint64_t>> kept (num_threads);
#pragma omp parallel num_threads(num_threads)
  {
    KeySet mine;
    RecentKeys recent;
#pragma omp for schedule(dynamic, 4)
    for (int ti = 0; ti < tiles.tw * tiles.th; ++ti)
    {
      const float far = tiles.max_depth[ti] - voxel_size;
      if (!(far > min_depth))
        continue;
      const float u = (ti % tiles.tw) * kTile + 0.5f * (kTile - 1),
                  v = (ti / tiles.tw) * kTile + 0.5f * (kTile - 1);
      const Eigen::Vector3f ray ((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.f);
      std::uint64_t last_key = ~std::uint64_t (0);
      traverseBlocks (r * (ray * min_depth) + t, r * (ray * far) + t,
                      [&] (const Eigen::Vector3i& b)
                      {
                        if (!blockInRange (b))
                          return;
                        const std::uint64_t key = packCellKey (b);
                        if (key != last_key && !recent.seen (key))
                          mine.insert (key);
                        last_key = key;
                      });
    }
    std::vector<std::uint64_t>& out = kept[omp_get_thread_num ()];
    out.reserve (mine.size ());
    for (std::uint64_t key : mine)
    {
      if (std::binary_search (band.begin (), band.end (), key))
        continue;
      if (known_free.isFull (key))
        continue;
      out.push_back (key);
    }
    std::sort (out.begin (), out.end ());
  }
  std::vector<std::uint64_t> candidates = std::move (kept[0]);
  for (int i = 1; i < num_threads; ++i)
  {
    const std::size_t mid = candidates.size ();
    candidates.insert (candidates.end (), kept[i].begin (), kept[i].end ());
    std::inplace_merge (candidates.begin (), candidates.begin () + static_cast<std::ptrdiff_t> (mid),
                        candidates.end ());
  }
  candidates.erase (std::unique (candidates.begin (), candidates.end ()), candidates.end ());

  std::vector<FreeBlockUpdate> updates (candidates.size ());
  std::vector<std::uint8_t> keep (candidates.size (), 0);
  const std::ptrdiff_t n = static_cast<std::ptrdiff_t> (candidates.size ());
  const Eigen::Vector3f ax = r_cw.col (0) * voxel_size, ay = r_cw.col (1) * voxel_size,
                        az = r_cw.col (2) * voxel_size;
  const auto free_row = rowKernels ().free_row; // whole rows of 8 voxels (same results)
  RowUpdateSettings row_settings = RowUpdateSettings::forImage (depth, width, height, k, voxel_size);
#pragma omp parallel for schedule(dynamic, 16) num_threads(num_threads)
  for (std::ptrdiff_t ci = 0; ci < n; ++ci)
  {
    FreeBlockUpdate& up = updates[ci];
    up.key = candidates[ci];
    const Eigen::Vector3i b = unpackCellKey (up.key);
    Eigen::Vector3f corners[8];
    for (int c = 0; c < 8; ++c)
    {
      const Eigen::Vector3f pm
        = (b + Eigen::Vector3i (c & 1, (c >> 1) & 1, (c >> 2) & 1)).cast<float> () * block_size;
      corners[c] = r_cw * pm + t_cw;
    }
    const BlockFreedom freedom = classifyBlock (corners, k, tiles, min_depth, voxel_size);
    if (freedom == BlockFreedom::FULL)
    {
      up.mask.fill (~std::uint64_t (0));
      keep[ci] = 1;
      continue;
    }
    if (freedom == BlockFreedom::NONE)
      continue;
    const Eigen::Vector3f p0
      = r_cw * (((b * kSide).cast<float> () + Eigen::Vector3f::Constant (0.5f)) * voxel_size) + t_cw;
    bool any = false;
    if (free_row)
    {
      for (int kz = 0; kz < kSide; ++kz)
        for (int jy = 0; jy < kSide; ++jy)
        {
          const Eigen::Vector3f row = p0 + static_cast<float> (jy) * ay + static_cast<float> (kz) * az;
          const std::uint64_t bits = free_row (row_settings, row.data (), ax.data (), min_depth);
          const int ri = jy + kSide * kz; // voxels 8·ri .. 8·ri + 7: byte ri % 8 of word ri / 8
          up.mask[ri >> 3] |= bits << ((ri & 7) * 8);
          any |= bits != 0;
        }
      keep[ci] = any;
      continue;
    }
    for (int kz = 0; kz < kSide; ++kz)
      for (int jy = 0; jy < kSide; ++jy)
      {
        const Eigen::Vector3f row = p0 + static_cast<float> (jy) * ay + static_cast<float> (kz) * az;
        for (int ix = 0; ix < kSide; ++ix)
        {
          const float x = row.x () + ix * ax.x (), y = row.y () + ix * ax.y (), z = row.z () + ix * ax.z ();
          if (!(z > min_depth))
            continue;
          const float inv_z = 1.f / z;
          const float uf = k.fx * x * inv_z + k.cx + 0.5f, vf = k.fy * y * inv_z + k.cy + 0.5f;
          if (!(uf >= 0.f && vf >= 0.f && uf < static_cast<float> (width)
                && vf < static_cast<float> (height)))
            continue;
          const float d
            = depth[static_cast<std::size_t> (static_cast<int> (vf)) * width + static_cast<int> (uf)];
          if (d > z + voxel_size) // false for NaN
          {
            TSDFBlock::set (up.mask, TSDFBlock::linear (ix, jy, kz));
            any = true;
          }
        }
      }
    keep[ci] = any;
  }
  std::vector<FreeBlockUpdate> out;
  out.reserve (updates.size ());
  for (std::size_t i = 0; i < updates.size (); ++i)
    if (keep[i])
      out.push_back (updates[i]);
  return out;
}
