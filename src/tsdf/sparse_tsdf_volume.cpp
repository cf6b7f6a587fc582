// SparseTSDFVolume: construction and block bookkeeping. The other concerns have their own files:
// frame input (_input), integration (_integration), free-space tracking (_free_space),
// occupancy and distance queries (_queries), persistence (_io).
#include <pcl_grasp_envelope/common/error.h>
#include <pcl_grasp_envelope/tsdf/sparse_tsdf_volume.h>

#include <pcl/exceptions.h>

#include <cmath>

#include "sparse_tsdf_volume_impl.h"

pcl::SparseTSDFVolume::SparseTSDFVolume (const Parameters& p) : parameters_ (p), impl_ (new Impl)
{
  auto bad = [] (const std::string& what)
  { throw pcl::BadArgumentException ("SparseTSDFVolume: " + what, __FILE__, "SparseTSDFVolume", __LINE__); };
  if (!(p.voxel_size > 0.f) || !std::isfinite (p.voxel_size))
    bad ("voxel size must be positive and finite (got " + std::to_string (p.voxel_size) + ")");
  if (!(p.truncation_distance >= p.voxel_size) || !std::isfinite (p.truncation_distance))
    bad ("truncation distance " + std::to_string (p.truncation_distance) + " m is below one voxel ("
         + std::to_string (p.voxel_size) + " m)");
  if (!(p.max_weight > 0.f) || !(p.max_weight <= TSDFBlock::kMaxWeight))
    bad ("max_weight must be positive and at most " + std::to_string (TSDFBlock::kMaxWeight)
         + ", the largest 8-bit weight code (got " + std::to_string (p.max_weight) + ")");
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

bool
pcl::SparseTSDFVolume::fail (const char* where, const std::string& message) const
{
  return grasp_envelope::reportError (where, message, &last_error_);
}

std::size_t
pcl::SparseTSDFVolume::bytesPerBlock () const
{
  // Block, its color (where a coloured frame reached it), and a hash-map slot (key + pointer +
  // robin hood bookkeeping) at the map's default load factor of 0.5.
  return grasp_envelope::detail::kBlockBytes
         + (parameters_.use_color ? grasp_envelope::detail::kColorBytes : 0) + 2 * 24;
}

std::size_t
pcl::SparseTSDFVolume::memoryUsage () const
{
  return impl_->blockBytes () + impl_->blocks.bucket_count () * 24 + impl_->free_blocks.heapBytes ();
}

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
    for (std::uint8_t c : kv.second->weight)
      n += c != 0;
  return n;
}

std::size_t
pcl::SparseTSDFVolume::numEvidenceVoxels () const
{
  std::size_t n = 0;
  for (const auto& kv : impl_->blocks)
    for (std::uint64_t w : kv.second->evidence)
      n += static_cast<std::size_t> (__builtin_popcountll (w));
  return n;
}

bool
pcl::SparseTSDFVolume::hasEvidence (const Eigen::Vector3i& g) const
{
  const Eigen::Vector3i b = grasp_envelope::detail::blockOfVoxel (g);
  if (!grasp_envelope::detail::blockInRange (b))
    return false;
  const TSDFBlock* block = impl_->find (b);
  return block && TSDFBlock::test (block->evidence, TSDFBlock::linear (g.x () & 7, g.y () & 7, g.z () & 7));
}

void
pcl::SparseTSDFVolume::getEvidencePoints (const Eigen::AlignedBox3f& region,
                                          std::vector<Eigen::Vector3f>& points) const
{
  if (region.isEmpty ())
    return;
  const float vs = parameters_.voxel_size;
  const float bs = vs * TSDFBlock::kSide;
  for (const auto& kv : impl_->blocks)
  {
    const TSDFBlock& b = *kv.second;
    const Eigen::Vector3f lo = b.index.cast<float> () * bs;
    if (!region.intersects (Eigen::AlignedBox3f (lo, lo + Eigen::Vector3f::Constant (bs))))
      continue;
    for (int w = 0; w < static_cast<int> (b.evidence.size ()); ++w)
      for (std::uint64_t bits = b.evidence[w]; bits; bits &= bits - 1)
      {
        const int li = 64 * w + __builtin_ctzll (bits);
        const Eigen::Vector3i local (li % TSDFBlock::kSide, (li / TSDFBlock::kSide) % TSDFBlock::kSide,
                                     li / (TSDFBlock::kSide * TSDFBlock::kSide));
        const Eigen::Vector3f c
          = ((b.index * TSDFBlock::kSide + local).cast<float> () + Eigen::Vector3f::Constant (0.5f)) * vs;
        if (region.contains (c))
          points.push_back (c);
      }
  }
}
