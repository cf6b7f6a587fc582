#include <pcl_grasp_envelope/common/pose_utils.h>
#include <pcl_grasp_envelope/tsdf/impl/sparse_tsdf_volume.hpp>
#include <pcl_grasp_envelope/tsdf/sparse_tsdf_volume.h>

#include <pcl/console/print.h>
#include <pcl/exceptions.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <omp.h>

#include "sparse_tsdf_volume_impl.h"

namespace
{

constexpr int kSide = pcl::TSDFBlock::kSide;
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN ();

// Visits the blocks (block-unit grid) crossed by the segment a → b (Amanatides & Woo).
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

bool
blockInRange (const Eigen::Vector3i& b)
{
  return b.cwiseAbs ().maxCoeff () <= pcl::grasp_envelope::detail::kMaxBlockCoordinate;
}

} // namespace

// ------------------------------------------------------------------------ frame of input
struct pcl::SparseTSDFVolume::PreparedFrame
{
  const float* depth = nullptr;      // metres, NaN where invalid or out of range
  const std::uint8_t* rgb = nullptr; // 3 bytes per pixel or null
  int width = 0, height = 0;
  CameraIntrinsics k;
  Eigen::Matrix3f r_cw; // map → camera
  Eigen::Vector3f t_cw;
  Eigen::Isometry3f camera_to_map;
  std::vector<float> filtered; // owns depth
};

pcl::SparseTSDFVolume::SparseTSDFVolume (const Parameters& p) : parameters_ (p), impl_ (new Impl)
{
  auto bad = [] (const std::string& what)
  { throw pcl::BadArgumentException ("SparseTSDFVolume: " + what, __FILE__, "SparseTSDFVolume", __LINE__); };
  if (!(p.voxel_size > 0.f) || !std::isfinite (p.voxel_size))
    bad ("voxel size must be positive and finite (got " + std::to_string (p.voxel_size) + ")");
  if (!(p.truncation_distance >= p.voxel_size) || !std::isfinite (p.truncation_distance))
    bad ("truncation distance " + std::to_string (p.truncation_distance) + " m is below one voxel ("
         + std::to_string (p.voxel_size) + " m)");
  if (!(p.max_weight > 0.f))
    bad ("max_weight must be positive");
  if (!(p.min_depth >= 0.f) || !(p.max_depth > p.min_depth))
    bad ("depth range [" + std::to_string (p.min_depth) + ", " + std::to_string (p.max_depth) + "] is empty");
}

pcl::SparseTSDFVolume::~SparseTSDFVolume () = default;

void
pcl::SparseTSDFVolume::clear ()
{
  impl_->blocks.clear ();
  impl_->free_blocks.clear ();
  ++modification_count_;
}

void
pcl::SparseTSDFVolume::setInputDepthImage (const std::uint16_t* depth, int width, int height,
                                           float depth_scale, const std::uint8_t* rgb)
{
  has_input_ = false;
  has_estimated_intrinsics_ = false;
  if (!depth || width <= 0 || height <= 0 || !(depth_scale > 0.f))
  {
    PCL_ERROR (
      "[pcl::SparseTSDFVolume::setInputDepthImage] null image, non-positive size or depth scale %g\n",
      depth_scale);
    return;
  }
  const std::size_t n = static_cast<std::size_t> (width) * height;
  input_depth_.resize (n);
  const float inv_scale = 1.f / depth_scale;
  for (std::size_t i = 0; i < n; ++i)
    input_depth_[i] = (depth[i] == 0 || depth[i] == 65535) ? kNaN : depth[i] * inv_scale;
  input_rgb_.assign (rgb && parameters_.use_color ? rgb : nullptr,
                     rgb && parameters_.use_color ? rgb + 3 * n : nullptr);
  input_width_ = width;
  input_height_ = height;
  input_organized_ = true;
  input_is_cloud_ = false;
  has_input_ = true;
}

void
pcl::SparseTSDFVolume::setInputDepthImage (const float* depth, int width, int height, const std::uint8_t* rgb)
{
  has_input_ = false;
  has_estimated_intrinsics_ = false;
  if (!depth || width <= 0 || height <= 0)
  {
    PCL_ERROR ("[pcl::SparseTSDFVolume::setInputDepthImage] null image or non-positive size\n");
    return;
  }
  const std::size_t n = static_cast<std::size_t> (width) * height;
  input_depth_.assign (depth, depth + n);
  input_rgb_.assign (rgb && parameters_.use_color ? rgb : nullptr,
                     rgb && parameters_.use_color ? rgb + 3 * n : nullptr);
  input_width_ = width;
  input_height_ = height;
  input_organized_ = true;
  input_is_cloud_ = false;
  has_input_ = true;
}

bool
pcl::SparseTSDFVolume::prepareFrame (PreparedFrame& f, std::string& why) const
{
  if (!has_input_)
  {
    why = "no input: call setInputCloud() or setInputDepthImage() first";
    return false;
  }
  if (!input_organized_)
  {
    why = "the input cloud is not organized (" + std::to_string (input_width_) + " × "
          + std::to_string (input_height_) + "); projective integration needs an organized cloud";
    return false;
  }
  if (has_intrinsics_)
    f.k = intrinsics_;
  else if (input_is_cloud_ && has_estimated_intrinsics_)
    f.k = estimated_intrinsics_;
  else
  {
    why = input_is_cloud_ ? "no intrinsics given and they could not be estimated from the cloud"
                          : "a depth image needs intrinsics: call setIntrinsics()";
    return false;
  }
  if (!grasp_envelope::detail::checkProjection (f.k, input_width_, input_height_, pose_, why))
    return false;
  f.width = input_width_;
  f.height = input_height_;
  const std::size_t n = static_cast<std::size_t> (f.width) * f.height;
  f.filtered.resize (n);
  std::size_t valid = 0;
  const float lo = parameters_.min_depth, hi = parameters_.max_depth;
  for (std::size_t i = 0; i < n; ++i)
  {
    const float d = input_depth_[i];
    const bool ok = d >= lo && d <= hi; // false for NaN
    f.filtered[i] = ok ? d : kNaN;
    valid += ok;
  }
  if (valid == 0)
  {
    why = "the frame has no valid depth in [" + std::to_string (lo) + ", " + std::to_string (hi)
          + "] m (empty or all-NaN)";
    return false;
  }
  f.depth = f.filtered.data ();
  f.rgb = input_rgb_.size () == 3 * n ? input_rgb_.data () : nullptr;
  f.camera_to_map = pose_;
  // Re-orthonormalize so tiny numeric drift in the given pose does not shear the volume.
  Eigen::Quaternionf q (pose_.linear ());
  q.normalize ();
  f.camera_to_map.linear () = q.toRotationMatrix ();
  f.r_cw = f.camera_to_map.linear ().transpose ();
  f.t_cw = -(f.r_cw * f.camera_to_map.translation ());
  return true;
}

// -------------------------------------------------------------------------- integration
namespace
{

// Blocks of the truncation band: for every valid pixel, the segment of its ray between
// depths d − trunc and d + trunc (the voxels projective integration will update).
std::vector<std::uint64_t>
collectBandBlocks (const float* depth, int width, int height, const pcl::CameraIntrinsics& k,
                   const Eigen::Isometry3f& camera_to_map, float trunc, float block_size, int num_threads)
{
  const Eigen::Matrix3f r = camera_to_map.linear () / block_size;
  const Eigen::Vector3f t = camera_to_map.translation () / block_size;
  std::vector<pcl::grasp_envelope::detail::KeySet> sets (num_threads);
#pragma omp parallel num_threads(num_threads)
  {
    pcl::grasp_envelope::detail::KeySet& set = sets[omp_get_thread_num ()];
    set.reserve (4096);
    std::uint64_t last_key = ~std::uint64_t (0);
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
        traverseBlocks (a, b,
                        [&] (const Eigen::Vector3i& cell)
                        {
                          if (!blockInRange (cell))
                            return;
                          const std::uint64_t key = pcl::grasp_envelope::detail::packBlockKey (cell);
                          if (key != last_key) // neighbouring pixels mostly repeat the same blocks
                          {
                            set.insert (key);
                            last_key = key;
                          }
                        });
      }
  }
  pcl::grasp_envelope::detail::KeySet all = std::move (sets[0]);
  for (int i = 1; i < num_threads; ++i)
    all.insert (sets[i].begin (), sets[i].end ());
  std::vector<std::uint64_t> keys (all.begin (), all.end ());
  std::sort (keys.begin (), keys.end ()); // a fixed order, whatever the thread count
  return keys;
}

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

// Candidate blocks in front of the surfaces: marched along one ray per tile (block-unit
// DDA from the near plane to the tile's nearest depth minus the truncation band), then
// each is certified by blockCertifiedFree().
std::vector<std::uint64_t>
collectFreeBlocks (const float* depth, int width, int height, const pcl::CameraIntrinsics& k,
                   const Eigen::Isometry3f& camera_to_map, float trunc, float block_size, float min_depth,
                   const pcl::grasp_envelope::detail::BlockMap& blocks,
                   const pcl::grasp_envelope::detail::KeySet& known_free,
                   const std::vector<std::uint64_t>& band, int num_threads)
{
  const TileImage tiles = makeTiles (depth, width, height);
  const Eigen::Matrix3f r = camera_to_map.linear () / block_size;
  const Eigen::Vector3f t = camera_to_map.translation () / block_size;
  const Eigen::Matrix3f r_cw = camera_to_map.linear ().transpose ();
  const Eigen::Vector3f t_cw = -(r_cw * camera_to_map.translation ());
  pcl::grasp_envelope::detail::KeySet band_set (band.begin (), band.end ());
  std::vector<std::vector<std::uint64_t>> found (num_threads);
  std::vector<pcl::grasp_envelope::detail::KeySet> tried (num_threads);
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
                        const std::uint64_t key = pcl::grasp_envelope::detail::packBlockKey (b);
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

} // namespace

std::size_t
pcl::SparseTSDFVolume::bytesPerBlock () const
{
  // Block, its color, and a hash-map slot (key + pointer + robin hood bookkeeping) at
  // the map's default load factor of 0.5.
  return sizeof (TSDFBlock) + (parameters_.use_color ? 3 * TSDFBlock::kVoxels : 0) + 2 * 24 + 16;
}

std::size_t
pcl::SparseTSDFVolume::memoryUsage () const
{
  return impl_->blocks.size ()
           * (sizeof (TSDFBlock) + (parameters_.use_color ? 3 * TSDFBlock::kVoxels : 0) + 16)
         + impl_->blocks.bucket_count () * 24 + impl_->free_blocks.bucket_count () * 16;
}

bool
pcl::SparseTSDFVolume::integrate ()
{
  PreparedFrame f;
  std::string why;
  if (!prepareFrame (f, why))
  {
    PCL_ERROR ("[pcl::SparseTSDFVolume::integrate] %s\n", why.c_str ());
    return false;
  }
  const float vs = parameters_.voxel_size;
  const float trunc = parameters_.truncation_distance;
  const float block_size = vs * kSide;
  const int num_threads = parameters_.num_threads > 0 ? parameters_.num_threads : omp_get_max_threads ();

  // Carve-only pixels (setInputCarveOnlyMask) allocate no band blocks.
  const std::size_t num_pixels = static_cast<std::size_t> (f.width) * f.height;
  const std::uint8_t* carve_only = nullptr;
  std::vector<float> band_depth;
  if (!input_carve_only_.empty ())
  {
    if (input_carve_only_.size () != num_pixels)
    {
      PCL_ERROR (
        "[pcl::SparseTSDFVolume::integrate] the carve-only mask has %zu entries for a %d x %d input\n",
        input_carve_only_.size (), f.width, f.height);
      return false;
    }
    carve_only = input_carve_only_.data ();
    band_depth.assign (f.depth, f.depth + num_pixels);
    for (std::size_t i = 0; i < num_pixels; ++i)
      if (carve_only[i])
        band_depth[i] = kNaN;
  }

  // 1. The blocks of the truncation band; nothing is written before the budget check.
  const std::vector<std::uint64_t> band
    = collectBandBlocks (carve_only ? band_depth.data () : f.depth, f.width, f.height, f.k, f.camera_to_map,
                         trunc, block_size, num_threads);
  std::size_t new_blocks = 0;
  for (std::uint64_t key : band)
    new_blocks += impl_->blocks.count (key) == 0;
  std::vector<std::uint64_t> free_keys;
  if (parameters_.track_free_space)
    free_keys
      = collectFreeBlocks (f.depth, f.width, f.height, f.k, f.camera_to_map, trunc, block_size,
                           parameters_.min_depth, impl_->blocks, impl_->free_blocks, band, num_threads);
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
    const std::size_t block_bytes
      = sizeof (TSDFBlock) + (parameters_.use_color ? 3 * TSDFBlock::kVoxels : 0) + 16;
    const std::size_t needed = (impl_->blocks.size () + new_blocks) * block_bytes
                               + grown (impl_->blocks.size (), impl_->blocks.bucket_count (), new_blocks,
                                        impl_->blocks.max_load_factor ())
                                   * 24
                               + grown (impl_->free_blocks.size (), impl_->free_blocks.bucket_count (),
                                        free_keys.size (), impl_->free_blocks.max_load_factor ())
                                   * 16;
    if (needed > parameters_.memory_budget_bytes)
    {
      PCL_ERROR (
        "[pcl::SparseTSDFVolume::integrate] the frame needs %zu new blocks; the volume would take %zu bytes, "
        "over its memory budget of %zu bytes (the volume is unchanged)\n",
        new_blocks, needed, parameters_.memory_budget_bytes);
      return false;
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
      if (!slot)
      {
        slot.reset (new TSDFBlock);
        slot->index = grasp_envelope::detail::unpackBlockKey (key);
        for (auto& v : slot->voxels)
          v.sdf = trunc;
        if (parameters_.use_color)
          slot->rgb.assign (3 * TSDFBlock::kVoxels, 0);
      }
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
          && std::all_of (it->second->voxels.begin (), it->second->voxels.end (),
                          [] (const TSDFVoxel& v) { return v.weight == 0.f; }))
        impl_->blocks.erase (it);
    }
    PCL_ERROR (
      "[pcl::SparseTSDFVolume::integrate] out of memory allocating %zu blocks (the volume is unchanged)\n",
      new_blocks);
    return false;
  }

  // 3. Projective update, parallel over blocks: each voxel belongs to one block, so the
  // result does not depend on the thread count.
  const CameraIntrinsics k = f.k;
  const float* depth = f.depth;
  const std::uint8_t* rgb = f.rgb;
  const int width = f.width, height = f.height;
  const float max_weight = parameters_.max_weight;
  const bool depth_weighting = parameters_.depth_weighting;
  // With truncation of one voxel the drop-off would divide by zero: nothing to drop then.
  const bool dropoff = parameters_.weight_dropoff && trunc > vs * 1.001f;
  // The weight reaches its floor two voxels behind the surface (or at −truncation).
  const float dropoff_end = std::min (trunc, 2.f * vs);
  constexpr float kBehindWeight = 0.01f;
  const Eigen::Matrix3f r_cw = f.r_cw;
  const Eigen::Vector3f t_cw = f.t_cw;
  const Eigen::Vector3f ax = r_cw.col (0) * vs, ay = r_cw.col (1) * vs, az = r_cw.col (2) * vs;
  const std::ptrdiff_t num_targets = static_cast<std::ptrdiff_t> (targets.size ());
#pragma omp parallel for schedule(dynamic, 16) num_threads(num_threads)
  for (std::ptrdiff_t bi = 0; bi < num_targets; ++bi)
  {
    TSDFBlock& block = *targets[bi];
    const Eigen::Vector3f origin
      = ((block.index * kSide).cast<float> () + Eigen::Vector3f::Constant (0.5f)) * vs;
    const Eigen::Vector3f p0 = r_cw * origin + t_cw;
    bool changed = false;
    for (int kz = 0; kz < kSide; ++kz)
      for (int jy = 0; jy < kSide; ++jy)
      {
        const Eigen::Vector3f row = p0 + static_cast<float> (jy) * ay + static_cast<float> (kz) * az;
        TSDFVoxel* voxels = &block.voxels[TSDFBlock::linear (0, jy, kz)];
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
          TSDFVoxel& vox = voxels[ix];
          const float w_sum = vox.weight + w;
          vox.sdf = (vox.sdf * vox.weight + sdf * w) / w_sum;
          if (rgb)
          {
            std::uint8_t* c = &block.rgb[3 * static_cast<std::size_t> (TSDFBlock::linear (ix, jy, kz))];
            for (int ch = 0; ch < 3; ++ch)
              c[ch] = static_cast<std::uint8_t> (
                std::lround ((c[ch] * vox.weight + rgb[3 * pix + ch] * w) / w_sum));
          }
          vox.weight = std::min (w_sum, max_weight);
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

  for (std::uint64_t key : free_keys)
    impl_->free_blocks.insert (key);
  modification_count_ = stamp;
  return true;
}

// ------------------------------------------------------------------------------ queries
const pcl::TSDFBlock*
pcl::SparseTSDFVolume::findBlock (const Eigen::Vector3i& block_index) const
{
  return impl_->find (block_index);
}

std::vector<Eigen::Vector3i>
pcl::SparseTSDFVolume::getBlockIndices () const
{
  std::vector<Eigen::Vector3i> out;
  out.reserve (impl_->blocks.size ());
  for (const auto& kv : impl_->blocks)
    out.push_back (kv.second->index);
  return out;
}

std::size_t
pcl::SparseTSDFVolume::numBlocks () const
{
  return impl_->blocks.size ();
}

std::size_t
pcl::SparseTSDFVolume::numFreeBlocks () const
{
  return impl_->free_blocks.size ();
}

std::size_t
pcl::SparseTSDFVolume::numObservedVoxels () const
{
  std::size_t n = 0;
  for (const auto& kv : impl_->blocks)
    for (const auto& v : kv.second->voxels)
      n += v.weight > 0.f;
  return n;
}

Eigen::Vector3i
pcl::SparseTSDFVolume::voxelIndexOf (const Eigen::Vector3f& p) const
{
  const Eigen::Vector3f q = p / parameters_.voxel_size;
  return {static_cast<int> (std::floor (q.x ())), static_cast<int> (std::floor (q.y ())),
          static_cast<int> (std::floor (q.z ()))};
}

bool
pcl::SparseTSDFVolume::getVoxel (const Eigen::Vector3i& g, TSDFVoxel& voxel) const
{
  const Eigen::Vector3i b = grasp_envelope::detail::blockOfVoxel (g);
  if (!blockInRange (b))
    return false;
  const TSDFBlock* block = impl_->find (b);
  if (!block)
    return false;
  voxel = block->voxels[TSDFBlock::linear (g.x () & 7, g.y () & 7, g.z () & 7)];
  return true;
}

namespace
{

// The 8 voxels around a point for trilinear interpolation; false when one is unobserved.
bool
gatherCorners (const pcl::SparseTSDFVolume& volume, const Eigen::Vector3f& p, float values[8],
               Eigen::Vector3f& frac)
{
  const float vs = volume.getVoxelSize ();
  const Eigen::Vector3f q = p / vs - Eigen::Vector3f::Constant (0.5f);
  if (!q.allFinite ())
    return false;
  const Eigen::Vector3f fl (std::floor (q.x ()), std::floor (q.y ()), std::floor (q.z ()));
  frac = q - fl;
  const Eigen::Vector3i g0 = fl.cast<int> ();
  const pcl::TSDFBlock* cached = nullptr;
  Eigen::Vector3i cached_index (std::numeric_limits<int>::min (), 0, 0);
  for (int c = 0; c < 8; ++c)
  {
    const Eigen::Vector3i g = g0 + Eigen::Vector3i (c & 1, (c >> 1) & 1, (c >> 2) & 1);
    const Eigen::Vector3i b = pcl::grasp_envelope::detail::blockOfVoxel (g);
    if (b != cached_index)
    {
      cached_index = b;
      cached = blockInRange (b) ? volume.findBlock (b) : nullptr;
    }
    if (!cached)
      return false;
    const pcl::TSDFVoxel& v = cached->voxels[pcl::TSDFBlock::linear (g.x () & 7, g.y () & 7, g.z () & 7)];
    if (!(v.weight > 0.f))
      return false;
    values[c] = v.sdf;
  }
  return true;
}

} // namespace

bool
pcl::SparseTSDFVolume::getDistance (const Eigen::Vector3f& p, float& distance) const
{
  float c[8];
  Eigen::Vector3f f;
  if (!gatherCorners (*this, p, c, f))
    return false;
  const float c00 = c[0] + f.x () * (c[1] - c[0]), c10 = c[2] + f.x () * (c[3] - c[2]);
  const float c01 = c[4] + f.x () * (c[5] - c[4]), c11 = c[6] + f.x () * (c[7] - c[6]);
  const float c0 = c00 + f.y () * (c10 - c00), c1 = c01 + f.y () * (c11 - c01);
  distance = c0 + f.z () * (c1 - c0);
  return true;
}

bool
pcl::SparseTSDFVolume::getDistanceAndGradient (const Eigen::Vector3f& p, float& distance,
                                               Eigen::Vector3f& gradient) const
{
  float c[8];
  Eigen::Vector3f f;
  if (!gatherCorners (*this, p, c, f))
    return false;
  const float x = f.x (), y = f.y (), z = f.z ();
  const float c00 = c[0] + x * (c[1] - c[0]), c10 = c[2] + x * (c[3] - c[2]);
  const float c01 = c[4] + x * (c[5] - c[4]), c11 = c[6] + x * (c[7] - c[6]);
  const float c0 = c00 + y * (c10 - c00), c1 = c01 + y * (c11 - c01);
  distance = c0 + z * (c1 - c0);
  // Partial derivatives of the trilinear interpolant, per voxel then per metre.
  const float dx0 = (1 - y) * (c[1] - c[0]) + y * (c[3] - c[2]);
  const float dx1 = (1 - y) * (c[5] - c[4]) + y * (c[7] - c[6]);
  const float dy0 = c10 - c00, dy1 = c11 - c01;
  gradient
    = Eigen::Vector3f ((1 - z) * dx0 + z * dx1, (1 - z) * dy0 + z * dy1, c1 - c0) / parameters_.voxel_size;
  return true;
}

bool
pcl::SparseTSDFVolume::exportDenseRegion (const Eigen::AlignedBox3f& region, TSDFDenseGrid& grid,
                                          std::size_t max_voxels) const
{
  if (region.isEmpty () || !region.min ().allFinite () || !region.max ().allFinite ())
  {
    PCL_ERROR ("[pcl::SparseTSDFVolume::exportDenseRegion] the region is empty or not finite\n");
    return false;
  }
  const float vs = parameters_.voxel_size;
  // Voxels whose centres (g + ½)·vs lie in the region.
  const Eigen::Vector3f lo = region.min () / vs - Eigen::Vector3f::Constant (0.5f);
  const Eigen::Vector3f hi = region.max () / vs - Eigen::Vector3f::Constant (0.5f);
  const Eigen::Vector3i g0 (static_cast<int> (std::ceil (lo.x ())), static_cast<int> (std::ceil (lo.y ())),
                            static_cast<int> (std::ceil (lo.z ())));
  const Eigen::Vector3i g1 (static_cast<int> (std::floor (hi.x ())), static_cast<int> (std::floor (hi.y ())),
                            static_cast<int> (std::floor (hi.z ())));
  const Eigen::Vector3i size = (g1 - g0 + Eigen::Vector3i::Ones ()).cwiseMax (0);
  const double total = static_cast<double> (size.x ()) * size.y () * size.z ();
  if (total > static_cast<double> (max_voxels))
  {
    PCL_ERROR (
      "[pcl::SparseTSDFVolume::exportDenseRegion] the region holds %.0f voxels, more than the limit %zu\n",
      total, max_voxels);
    return false;
  }
  grid.origin_voxel = g0;
  grid.size = size;
  grid.voxel_size = vs;
  const std::size_t n = static_cast<std::size_t> (total);
  grid.sdf.assign (n, parameters_.truncation_distance);
  grid.weight.assign (n, 0.f);
  if (n == 0)
    return true;
  const Eigen::Vector3i b0 = grasp_envelope::detail::blockOfVoxel (g0),
                        b1 = grasp_envelope::detail::blockOfVoxel (g1);
  for (int bz = b0.z (); bz <= b1.z (); ++bz)
    for (int by = b0.y (); by <= b1.y (); ++by)
      for (int bx = b0.x (); bx <= b1.x (); ++bx)
      {
        const TSDFBlock* block = impl_->find ({bx, by, bz});
        if (!block)
          continue;
        for (int k = 0; k < kSide; ++k)
          for (int j = 0; j < kSide; ++j)
            for (int i = 0; i < kSide; ++i)
            {
              const Eigen::Vector3i g = Eigen::Vector3i (bx, by, bz) * kSide + Eigen::Vector3i (i, j, k) - g0;
              if ((g.array () < 0).any () || (g.array () >= size.array ()).any ())
                continue;
              const std::size_t idx = g.x ()
                                      + static_cast<std::size_t> (size.x ())
                                          * (g.y () + static_cast<std::size_t> (size.y ()) * g.z ());
              const TSDFVoxel& v = block->voxels[TSDFBlock::linear (i, j, k)];
              grid.sdf[idx] = v.sdf;
              grid.weight[idx] = v.weight;
            }
      }
  return true;
}

Eigen::AlignedBox3f
pcl::SparseTSDFVolume::bounds () const
{
  Eigen::AlignedBox3f box;
  const float bs = parameters_.voxel_size * kSide;
  auto add = [&] (const Eigen::Vector3i& b)
  {
    box.extend (b.cast<float> () * bs);
    box.extend ((b + Eigen::Vector3i::Ones ()).cast<float> () * bs);
  };
  for (const auto& kv : impl_->blocks)
    add (kv.second->index);
  for (std::uint64_t key : impl_->free_blocks)
    add (grasp_envelope::detail::unpackBlockKey (key));
  return box;
}

// ---------------------------------------------------------------------------- occupancy
namespace
{

enum : std::uint8_t
{
  kCellOccupied = 1,
  kCellUnknown = 2
};

} // namespace

bool
pcl::SparseTSDFVolume::getCells (const Eigen::AlignedBox3f& region, float res, bool include_unknown,
                                 std::vector<OccupancyCell>& cells) const
{
  if (!(res > 0.f) || !std::isfinite (res))
  {
    PCL_ERROR ("[pcl::SparseTSDFVolume::getCells] resolution must be positive (got %g)\n", res);
    return false;
  }
  if (region.isEmpty () || !region.min ().allFinite () || !region.max ().allFinite ())
  {
    PCL_ERROR ("[pcl::SparseTSDFVolume::getCells] the region is empty or not finite\n");
    return false;
  }
  const float vs = parameters_.voxel_size;
  const float occupied_below = 0.5f * std::sqrt (3.f) * vs;
  // Cells whose centres (i + ½)·res lie in the region.
  const Eigen::Vector3f lo = region.min () / res - Eigen::Vector3f::Constant (0.5f);
  const Eigen::Vector3f hi = region.max () / res - Eigen::Vector3f::Constant (0.5f);
  const Eigen::Vector3i c0 (static_cast<int> (std::ceil (lo.x ())), static_cast<int> (std::ceil (lo.y ())),
                            static_cast<int> (std::ceil (lo.z ())));
  const Eigen::Vector3i c1 (static_cast<int> (std::floor (hi.x ())), static_cast<int> (std::floor (hi.y ())),
                            static_cast<int> (std::floor (hi.z ())));
  if ((c1.array () < c0.array ()).any ())
    return true;
  const Eigen::Vector3i dims = c1 - c0 + Eigen::Vector3i::Ones ();
  const std::size_t slab = static_cast<std::size_t> (dims.x ()) * dims.y ();
  // z-slabs of at most ~32 M cells keep the scratch grid bounded for huge regions.
  const int slab_depth
    = static_cast<int> (std::max<std::size_t> (1, (std::size_t (1) << 25) / std::max<std::size_t> (slab, 1)));
  std::vector<std::uint8_t> flags;
  const float bs = vs * kSide;

  for (int z_begin = c0.z (); z_begin <= c1.z (); z_begin += slab_depth)
  {
    const int z_end = std::min (c1.z (), z_begin + slab_depth - 1);
    const int nz = z_end - z_begin + 1;
    flags.assign (slab * nz, 0);
    auto cell_flag = [&] (int ci, int cj, int ck) -> std::uint8_t*
    {
      if (ci < c0.x () || ci > c1.x () || cj < c0.y () || cj > c1.y () || ck < z_begin || ck > z_end)
        return nullptr;
      return &flags[(ci - c0.x ())
                    + dims.x ()
                        * (static_cast<std::size_t> (cj - c0.y ())
                           + static_cast<std::size_t> (dims.y ()) * (ck - z_begin))];
    };
    if (res >= vs)
    {
      // Every voxel centre falls into exactly one cell (floor(centre / res)).
      const Eigen::Vector3f s_lo (c0.x () * res, c0.y () * res, z_begin * res);
      const Eigen::Vector3f s_hi ((c1.x () + 1) * res, (c1.y () + 1) * res, (z_end + 1) * res);
      const Eigen::Vector3i b0 ((s_lo / bs).array ().floor ().cast<int> ());
      const Eigen::Vector3i b1 ((s_hi / bs).array ().floor ().cast<int> ());
      for (int bz = b0.z (); bz <= b1.z (); ++bz)
        for (int by = b0.y (); by <= b1.y (); ++by)
          for (int bx = b0.x (); bx <= b1.x (); ++bx)
          {
            const Eigen::Vector3i b (bx, by, bz);
            const TSDFBlock* block = blockInRange (b) ? impl_->find (b) : nullptr;
            const bool block_free = impl_->isFree (b);
            if (!block && block_free)
              continue;
            for (int k = 0; k < kSide; ++k)
            {
              const int ck = static_cast<int> (std::floor (((bz * kSide + k) + 0.5f) * vs / res));
              if (ck < z_begin || ck > z_end)
                continue;
              for (int j = 0; j < kSide; ++j)
              {
                const int cj = static_cast<int> (std::floor (((by * kSide + j) + 0.5f) * vs / res));
                if (cj < c0.y () || cj > c1.y ())
                  continue;
                for (int i = 0; i < kSide; ++i)
                {
                  const int ci = static_cast<int> (std::floor (((bx * kSide + i) + 0.5f) * vs / res));
                  std::uint8_t* fl = cell_flag (ci, cj, ck);
                  if (!fl)
                    continue;
                  if (!block)
                  {
                    *fl |= kCellUnknown;
                    continue;
                  }
                  const TSDFVoxel& v = block->voxels[TSDFBlock::linear (i, j, k)];
                  if (v.weight > 0.f)
                  {
                    if (v.sdf <= occupied_below)
                      *fl |= kCellOccupied;
                  }
                  else if (!block_free)
                    *fl |= kCellUnknown;
                }
              }
            }
          }
    }
    else
    {
      // Cells smaller than a voxel: the voxel containing the cell centre decides.
      for (int ck = z_begin; ck <= z_end; ++ck)
        for (int cj = c0.y (); cj <= c1.y (); ++cj)
          for (int ci = c0.x (); ci <= c1.x (); ++ci)
          {
            const CellLabel l = labelAt (Eigen::Vector3f (ci + 0.5f, cj + 0.5f, ck + 0.5f) * res, res);
            *cell_flag (ci, cj, ck) = l == CellLabel::BACKGROUND ? kCellOccupied
                                      : l == CellLabel::UNKNOWN  ? kCellUnknown
                                                                 : 0;
          }
    }
    for (int ck = z_begin; ck <= z_end; ++ck)
      for (int cj = c0.y (); cj <= c1.y (); ++cj)
      {
        const std::uint8_t* row = cell_flag (c0.x (), cj, ck);
        for (int ci = 0; ci < dims.x (); ++ci)
        {
          const std::uint8_t fl = row[ci];
          if (fl & kCellOccupied)
            cells.push_back ({Eigen::Vector3i (c0.x () + ci, cj, ck), CellLabel::BACKGROUND});
          else if ((fl & kCellUnknown) && include_unknown)
            cells.push_back ({Eigen::Vector3i (c0.x () + ci, cj, ck), CellLabel::UNKNOWN});
        }
      }
  }
  return true;
}

pcl::CellLabel
pcl::SparseTSDFVolume::labelAt (const Eigen::Vector3f& point_map, float res) const
{
  if (!(res > 0.f) || !point_map.allFinite ())
    return CellLabel::UNKNOWN;
  const float vs = parameters_.voxel_size;
  const float occupied_below = 0.5f * std::sqrt (3.f) * vs;
  auto voxel_state = [&] (const Eigen::Vector3i& g) -> std::uint8_t
  {
    const Eigen::Vector3i b = grasp_envelope::detail::blockOfVoxel (g);
    if (!blockInRange (b))
      return kCellUnknown;
    const TSDFBlock* block = impl_->find (b);
    if (!block)
      return impl_->isFree (b) ? 0 : kCellUnknown;
    const TSDFVoxel& v = block->voxels[TSDFBlock::linear (g.x () & 7, g.y () & 7, g.z () & 7)];
    if (v.weight > 0.f)
      return v.sdf <= occupied_below ? kCellOccupied : 0;
    return impl_->isFree (b) ? 0 : kCellUnknown;
  };
  std::uint8_t fl = 0;
  if (res < vs)
  {
    const Eigen::Vector3f q = point_map / res;
    const Eigen::Vector3f centre = (q.array ().floor () + 0.5f).matrix () * res;
    fl = voxel_state (voxelIndexOf (centre));
  }
  else
  {
    const Eigen::Vector3i cell ((point_map / res).array ().floor ().cast<int> ());
    // Voxels whose centres fall into the cell, with the same rounding as getCells().
    Eigen::Vector3i g_lo, g_hi;
    for (int a = 0; a < 3; ++a)
    {
      g_lo[a] = static_cast<int> (std::floor (cell[a] * res / vs)) - 1;
      g_hi[a] = static_cast<int> (std::floor ((cell[a] + 1) * res / vs)) + 1;
    }
    for (int gz = g_lo.z (); gz <= g_hi.z (); ++gz)
    {
      if (static_cast<int> (std::floor ((gz + 0.5f) * vs / res)) != cell.z ())
        continue;
      for (int gy = g_lo.y (); gy <= g_hi.y (); ++gy)
      {
        if (static_cast<int> (std::floor ((gy + 0.5f) * vs / res)) != cell.y ())
          continue;
        for (int gx = g_lo.x (); gx <= g_hi.x (); ++gx)
          if (static_cast<int> (std::floor ((gx + 0.5f) * vs / res)) == cell.x ())
            fl |= voxel_state ({gx, gy, gz});
      }
    }
  }
  if (fl & kCellOccupied)
    return CellLabel::BACKGROUND;
  return (fl & kCellUnknown) ? CellLabel::UNKNOWN : CellLabel::FREE;
}

// -------------------------------------------------------------------- instantiations
#define PCL_GE_INSTANTIATE_TSDF(T)                                                                           \
  template void pcl::SparseTSDFVolume::setInputCloud<T> (const pcl::PointCloud<T>::ConstPtr&);
PCL_GE_INSTANTIATE_TSDF (pcl::PointXYZ)
PCL_GE_INSTANTIATE_TSDF (pcl::PointXYZRGB)
PCL_GE_INSTANTIATE_TSDF (pcl::PointXYZRGBA)
PCL_GE_INSTANTIATE_TSDF (pcl::PointXYZRGBL)
PCL_GE_INSTANTIATE_TSDF (pcl::PointXYZL)
#undef PCL_GE_INSTANTIATE_TSDF
