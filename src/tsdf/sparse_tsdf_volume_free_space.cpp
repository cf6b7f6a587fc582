// SparseTSDFVolume free-space tracking: blocks in front of the measured surfaces that a frame
// certifies empty, so that occupancy queries answer Free there without allocating voxels.
#include <pcl_grasp_envelope/tsdf/sparse_tsdf_volume.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <omp.h>

#include "sparse_tsdf_volume_impl.h"

namespace
{

constexpr int kSide = pcl::TSDFBlock::kSide;

// Free-space tracking: tiles of kTile × kTile pixels keep the minimum depth of the tile,
// or 0 when a pixel of the tile has no measurement (nothing can be certified through it).
constexpr int kTile = 8;

struct TileImage
{
  int tw = 0, th = 0;
  std::vector<float> min_depth;
};

TileImage
makeTiles (const float* depth, int width, int height)
{
  TileImage t;
  t.tw = (width + kTile - 1) / kTile;
  t.th = (height + kTile - 1) / kTile;
  t.min_depth.assign (static_cast<std::size_t> (t.tw) * t.th, std::numeric_limits<float>::infinity ());
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u)
    {
      const float d = depth[static_cast<std::size_t> (v) * width + u];
      float& m = t.min_depth[static_cast<std::size_t> (v / kTile) * t.tw + u / kTile];
      m = (d > 0.f) ? std::min (m, d) : 0.f; // NaN → 0, and 0 stays 0 (min)
    }
  return t;
}

// True when the whole block (corners c) lies in front of every measured surface along the
// rays through its image footprint: all pixels of the footprint measured, and the block's
// largest depth below their smallest depth minus a margin.
bool
blockCertifiedFree (const Eigen::Vector3f corners_cam[8], const pcl::CameraIntrinsics& k,
                    const TileImage& tiles, float min_depth, float margin)
{
  float u_lo = std::numeric_limits<float>::infinity (), v_lo = u_lo, u_hi = -u_lo, v_hi = -u_lo, z_hi = 0.f;
  for (int c = 0; c < 8; ++c)
  {
    const Eigen::Vector3f& p = corners_cam[c];
    if (!(p.z () > min_depth))
      return false;
    const float u = k.fx * p.x () / p.z () + k.cx, v = k.fy * p.y () / p.z () + k.cy;
    u_lo = std::min (u_lo, u);
    u_hi = std::max (u_hi, u);
    v_lo = std::min (v_lo, v);
    v_hi = std::max (v_hi, v);
    z_hi = std::max (z_hi, p.z ());
  }
  // Pixel centres at integers: the footprint's pixels are round(u_lo) .. round(u_hi).
  const int u0 = static_cast<int> (std::floor (u_lo + 0.5f)),
            u1 = static_cast<int> (std::floor (u_hi + 0.5f));
  const int v0 = static_cast<int> (std::floor (v_lo + 0.5f)),
            v1 = static_cast<int> (std::floor (v_hi + 0.5f));
  if (u0 < 0 || v0 < 0 || u1 >= k.width || v1 >= k.height)
    return false;
  for (int tv = v0 / kTile; tv <= v1 / kTile; ++tv)
    for (int tu = u0 / kTile; tu <= u1 / kTile; ++tu)
    {
      const float m = tiles.min_depth[static_cast<std::size_t> (tv) * tiles.tw + tu];
      if (!(m > z_hi + margin))
        return false;
    }
  return true;
}

} // namespace

// Candidate blocks in front of the surfaces: marched along one ray per tile (block-unit
// DDA from the near plane to the tile's nearest depth minus the truncation band), then
// each is certified by blockCertifiedFree().
std::vector<std::uint64_t>
pcl::grasp_envelope::detail::collectFreeBlocks (const float* depth, int width, int height,
                                                const CameraIntrinsics& k,
                                                const Eigen::Isometry3f& camera_to_map, float trunc,
                                                float block_size, float min_depth, const BlockMap& blocks,
                                                const KeySet& known_free,
                                                const std::vector<std::uint64_t>& band, int num_threads)
{
  const TileImage tiles = makeTiles (depth, width, height);
  const Eigen::Matrix3f r = camera_to_map.linear () / block_size;
  const Eigen::Vector3f t = camera_to_map.translation () / block_size;
  const Eigen::Matrix3f r_cw = camera_to_map.linear ().transpose ();
  const Eigen::Vector3f t_cw = -(r_cw * camera_to_map.translation ());
  KeySet band_set (band.begin (), band.end ());
  std::vector<std::vector<std::uint64_t>> found (num_threads);
  std::vector<KeySet> tried (num_threads);
#pragma omp parallel num_threads(num_threads)
  {
    const int tid = omp_get_thread_num ();
#pragma omp for schedule(dynamic, 4)
    for (int ti = 0; ti < tiles.tw * tiles.th; ++ti)
    {
      const float m = tiles.min_depth[ti];
      if (!(m > 0.f) || !std::isfinite (m))
        continue;
      const float far = m - trunc - block_size;
      if (!(far > min_depth))
        continue;
      const float u = (ti % tiles.tw) * kTile + 0.5f * (kTile - 1),
                  v = (ti / tiles.tw) * kTile + 0.5f * (kTile - 1);
      const Eigen::Vector3f ray ((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.f);
      traverseBlocks (r * (ray * min_depth) + t, r * (ray * far) + t,
                      [&] (const Eigen::Vector3i& b)
                      {
                        if (!blockInRange (b))
                          return;
                        const std::uint64_t key = packCellKey (b);
                        if (!tried[tid].insert (key).second || known_free.count (key) || band_set.count (key)
                            || blocks.count (key))
                          return;
                        Eigen::Vector3f corners[8];
                        for (int c = 0; c < 8; ++c)
                        {
                          const Eigen::Vector3f pm
                            = (b + Eigen::Vector3i (c & 1, (c >> 1) & 1, (c >> 2) & 1)).cast<float> ()
                              * block_size;
                          corners[c] = r_cw * pm + t_cw;
                        }
                        if (blockCertifiedFree (corners, k, tiles, min_depth, 0.5f * block_size / kSide))
                          found[tid].push_back (key);
                      });
    }
  }
  std::vector<std::uint64_t> keys;
  for (auto& f : found)
    keys.insert (keys.end (), f.begin (), f.end ());
  std::sort (keys.begin (), keys.end ());
  keys.erase (std::unique (keys.begin (), keys.end ()), keys.end ());
  return keys;
}
