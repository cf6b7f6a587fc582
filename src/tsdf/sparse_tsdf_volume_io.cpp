// SparseTSDFVolume save / load: a versioned little-endian binary file with a CRC-32 of
// everything before it (docs/volume_format.md).
//
//   char[8]  "PCLGTSDF"
//   uint32   version (3; versions 1 and 2 are still read)
//   float    voxel_size, truncation_distance, max_weight, min_depth, max_depth
//   uint8    use_color, depth_weighting, track_free_space, weight_dropoff
//   uint64   modification_count, number of blocks, number of free blocks,
//            v3: number of blocks with colour
//   blocks   int32 index[3], uint64 stamp,
//            v1, v2: 512 × (float sdf, float weight), [512 × 3 rgb when use_color];
//            v3: 512 × int16 distance code, 512 × uint8 weight code (TSDFBlock),
//                [uint8 has_color, [512 × 3 rgb when has_color] when use_color];
//            v2, v3: 64 bytes evidence bits, 64 bytes free bits
//   free     v1: uint64 key; v2, v3: uint64 key, 64 bytes free bits
//   uint32   CRC-32 of all bytes above
#include <pcl_grasp_envelope/tsdf/sparse_tsdf_volume.h>

#include <boost/crc.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "sparse_tsdf_volume_impl.h"

namespace
{

constexpr char kMagic[8] = {'P', 'C', 'L', 'G', 'T', 'S', 'D', 'F'};
constexpr std::uint32_t kVersion = 3;
constexpr std::size_t kMaskBytes = sizeof (pcl::TSDFBlock::VoxelMask);

class CrcWriter
{
public:
  explicit CrcWriter (std::ofstream& out) : out_ (out) {}
  void write (const void* data, std::size_t n)
  {
    crc_.process_bytes (data, n);
    out_.write (static_cast<const char*> (data), static_cast<std::streamsize> (n));
  }
  template <typename T> void put (const T& v) { write (&v, sizeof (T)); }
  std::uint32_t checksum () const { return crc_.checksum (); }

private:
  std::ofstream& out_;
  boost::crc_32_type crc_;
};

class CrcReader
{
public:
  explicit CrcReader (std::ifstream& in) : in_ (in) {}
  bool read (void* data, std::size_t n)
  {
    in_.read (static_cast<char*> (data), static_cast<std::streamsize> (n));
    if (static_cast<std::size_t> (in_.gcount ()) != n)
      return false;
    crc_.process_bytes (data, n);
    return true;
  }
  template <typename T> bool get (T& v) { return read (&v, sizeof (T)); }
  std::uint32_t checksum () const { return crc_.checksum (); }

private:
  std::ifstream& in_;
  boost::crc_32_type crc_;
};

} // namespace

bool
pcl::SparseTSDFVolume::save (const std::string& path) const
{
  constexpr const char* kWhere = "pcl::SparseTSDFVolume::save";
  namespace fs = std::filesystem;
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out (tmp, std::ios::binary | std::ios::trunc);
    if (!out)
    {
      return fail (kWhere, "cannot open " + tmp + " for writing");
    }
    CrcWriter w (out);
    w.write (kMagic, sizeof (kMagic));
    w.put (kVersion);
    const Parameters& p = parameters_;
    w.put (p.voxel_size);
    w.put (p.truncation_distance);
    w.put (p.max_weight);
    w.put (p.min_depth);
    w.put (p.max_depth);
    const std::uint8_t flags[4] = {p.use_color, p.depth_weighting, p.track_free_space, p.weight_dropoff};
    w.write (flags, 4);
    w.put (static_cast<std::uint64_t> (modification_count_));
    w.put (static_cast<std::uint64_t> (impl_->blocks.size ()));
    w.put (static_cast<std::uint64_t> (impl_->free_blocks.size ()));
    std::uint64_t colored = 0;
    for (const auto& kv : impl_->blocks)
      colored += !kv.second->rgb.empty ();
    w.put (colored);
    // Sorted keys: the same volume always gives the same bytes.
    std::vector<std::uint64_t> keys;
    keys.reserve (impl_->blocks.size ());
    for (const auto& kv : impl_->blocks)
      keys.push_back (kv.first);
    std::sort (keys.begin (), keys.end ());
    for (std::uint64_t key : keys)
    {
      const TSDFBlock& b = *impl_->blocks.find (key)->second;
      const std::int32_t idx[3] = {b.index.x (), b.index.y (), b.index.z ()};
      w.write (idx, sizeof (idx));
      w.put (static_cast<std::uint64_t> (b.stamp));
      static_assert (sizeof (b.sdf) == 2 * TSDFBlock::kVoxels && sizeof (b.weight) == TSDFBlock::kVoxels,
                     "voxel codes are part of the file format");
      w.write (b.sdf.data (), sizeof (b.sdf));
      w.write (b.weight.data (), sizeof (b.weight));
      if (p.use_color)
      {
        const std::uint8_t has_color = !b.rgb.empty ();
        w.put (has_color);
        if (has_color)
          w.write (b.rgb.data (), 3 * TSDFBlock::kVoxels);
      }
      w.write (b.evidence.data (), kMaskBytes);
      w.write (b.free.data (), kMaskBytes);
    }
    keys.clear ();
    impl_->free_blocks.forEach ([&keys] (std::uint64_t key, const TSDFBlock::VoxelMask&)
                                { keys.push_back (key); });
    std::sort (keys.begin (), keys.end ());
    for (std::uint64_t key : keys)
    {
      w.put (key);
      w.write (impl_->free_blocks.find (key)->data (), kMaskBytes);
    }
    const std::uint32_t crc = w.checksum ();
    out.write (reinterpret_cast<const char*> (&crc), sizeof (crc));
    out.flush ();
    if (!out)
    {
      std::error_code ec;
      out.close ();
      fs::remove (tmp, ec);
      return fail (kWhere, "write to " + tmp + " failed (disk full?); " + path + " is untouched");
    }
  }
  std::error_code ec;
  fs::rename (tmp, path, ec);
  if (ec)
  {
    const std::string reason = ec.message ();
    fs::remove (tmp, ec);
    return fail (kWhere, "cannot rename " + tmp + " to " + path + ": " + reason);
  }
  last_error_.clear ();
  return true;
}

bool
pcl::SparseTSDFVolume::load (const std::string& path)
{
  auto reject
    = [&] (const std::string& reason) { return fail ("pcl::SparseTSDFVolume::load", path + ": " + reason); };
  std::error_code ec;
  const auto file_size = std::filesystem::file_size (path, ec);
  if (ec)
    return reject ("cannot read the file (" + ec.message () + ")");
  std::ifstream in (path, std::ios::binary);
  if (!in)
    return reject ("cannot open the file");
  CrcReader r (in);
  char magic[8];
  if (!r.read (magic, 8) || std::memcmp (magic, kMagic, 8) != 0)
    return reject ("not a TSDF volume file (bad magic)");
  std::uint32_t version = 0;
  if (!r.get (version))
    return reject ("truncated header");
  if (version < 1 || version > kVersion)
    return reject ("unsupported version " + std::to_string (version) + " (this library reads versions 1 to "
                   + std::to_string (kVersion) + ")");
  const bool v1 = version == 1;
  const bool float_voxels = version < 3; // versions 1 and 2 stored float distance and weight
  Parameters p;
  std::uint8_t flags[4];
  std::uint64_t mod_count = 0, num_blocks = 0, num_free = 0, num_colored = 0;
  if (!r.get (p.voxel_size) || !r.get (p.truncation_distance) || !r.get (p.max_weight) || !r.get (p.min_depth)
      || !r.get (p.max_depth) || !r.read (flags, 4) || !r.get (mod_count) || !r.get (num_blocks)
      || !r.get (num_free) || (!float_voxels && !r.get (num_colored)))
    return reject ("truncated header");
  p.use_color = flags[0] != 0;
  p.depth_weighting = flags[1] != 0;
  p.track_free_space = flags[2] != 0;
  p.weight_dropoff = flags[3] != 0;
  constexpr std::uint64_t kColorBytes = 3 * TSDFBlock::kVoxels;
  // v1, v2: colour in every block of a colour volume; v3: a flag, and colour where it is set.
  const std::uint64_t block_bytes = 12 + 8 + (float_voxels ? 8 : 3) * std::uint64_t (TSDFBlock::kVoxels)
                                    + (p.use_color ? (float_voxels ? kColorBytes : 1) : 0)
                                    + (v1 ? 0 : 2 * kMaskBytes);
  const std::uint64_t free_bytes = v1 ? 8 : 8 + kMaskBytes;
  const std::uint64_t header_bytes = 8 + 4 + 5 * 4 + 4 + (float_voxels ? 3 : 4) * 8;
  // Check the counts against the file size before allocating anything they imply.
  if (num_blocks > file_size / block_bytes || num_free > file_size / free_bytes || num_colored > num_blocks
      || (num_colored > 0 && !p.use_color)
      || header_bytes + num_blocks * block_bytes + num_colored * kColorBytes + num_free * free_bytes + 4
           != file_size)
    return reject ("the file size (" + std::to_string (file_size) + " bytes) does not match its header ("
                   + std::to_string (num_blocks) + " blocks, " + std::to_string (num_colored)
                   + " with colour, " + std::to_string (num_free) + " free blocks): truncated or corrupt");
  // The run-time settings are this volume's, not the file's.
  p.memory_budget_bytes = parameters_.memory_budget_bytes;
  p.num_threads = parameters_.num_threads;
  try
  {
    SparseTSDFVolume check (p); // the constructor's validation
  }
  catch (const std::exception& e)
  {
    return reject (std::string ("invalid parameters in the header: ") + e.what ());
  }
  // Read into new storage; this volume changes only once the whole file checked out.
  std::unique_ptr<Impl> staged (new Impl);
  staged->blocks.reserve (num_blocks);
  const float sdf_unit = grasp_envelope::detail::distanceUnit (p.truncation_distance);
  const float inv_sdf_unit = grasp_envelope::detail::inverseDistanceUnit (p.truncation_distance);
  std::uint64_t colored = 0;
  std::vector<float> float_voxels_buffer (float_voxels ? 2 * TSDFBlock::kVoxels : 0);
  for (std::uint64_t i = 0; i < num_blocks; ++i)
  {
    std::unique_ptr<TSDFBlock> b (new TSDFBlock);
    b->sdf_unit = sdf_unit;
    std::int32_t idx[3];
    std::uint64_t stamp;
    if (!r.read (idx, sizeof (idx)) || !r.get (stamp))
      return reject ("truncated block data");
    if (float_voxels)
    {
      // Versions 1 and 2: (float sdf, float weight) per voxel, converted to the nearest codes.
      if (!r.read (float_voxels_buffer.data (), sizeof (float) * float_voxels_buffer.size ()))
        return reject ("truncated block data");
      for (int li = 0; li < TSDFBlock::kVoxels; ++li)
      {
        const float sdf = float_voxels_buffer[2 * li], weight = float_voxels_buffer[2 * li + 1];
        if (!std::isfinite (sdf) || !std::isfinite (weight) || weight < 0.f)
          return reject ("a voxel with a non-finite distance or a negative weight (corrupt)");
        b->sdf[li] = TSDFBlock::encodeDistance (
          std::max (-p.truncation_distance, std::min (sdf, p.truncation_distance)), inv_sdf_unit);
        b->weight[li] = weight > 0.f ? TSDFBlock::encodeWeight (std::min (weight, p.max_weight)) : 0;
      }
      if (p.use_color)
      {
        b->rgb.resize (kColorBytes);
        if (!r.read (b->rgb.data (), b->rgb.size ()))
          return reject ("truncated color data");
      }
    }
    else
    {
      if (!r.read (b->sdf.data (), sizeof (b->sdf)) || !r.read (b->weight.data (), sizeof (b->weight)))
        return reject ("truncated block data");
      for (std::int16_t& q : b->sdf) // −32768 is no code
        q = std::max<std::int16_t> (q, -TSDFBlock::kDistanceCodeMax);
      std::uint8_t has_color = 0;
      if (p.use_color && !r.get (has_color))
        return reject ("truncated block data");
      if (has_color > 1 || (has_color && ++colored > num_colored))
        return reject ("more blocks with colour than the header lists (corrupt)");
      if (has_color)
      {
        b->rgb.resize (kColorBytes);
        if (!r.read (b->rgb.data (), b->rgb.size ()))
          return reject ("truncated color data");
      }
    }
    if (!v1 && (!r.read (b->evidence.data (), kMaskBytes) || !r.read (b->free.data (), kMaskBytes)))
      return reject ("truncated evidence / free-space data");
    if (v1)
    {
      // Version 1 kept no per-voxel free space: a voxel whose (weighted mean) distance exceeds
      // one voxel had some frame's ray pass more than a voxel in front of its surface. No
      // evidence either: only the surfaces the averaging kept.
      for (int li = 0; li < TSDFBlock::kVoxels; ++li)
        if (float_voxels_buffer[2 * li + 1] > 0.f && float_voxels_buffer[2 * li] > p.voxel_size)
          TSDFBlock::set (b->free, li);
    }
    b->index = Eigen::Vector3i (idx[0], idx[1], idx[2]);
    if (!grasp_envelope::cellKeyInRange (b->index))
      return reject ("block index out of range (corrupt)");
    b->stamp = stamp;
    const std::uint64_t key = grasp_envelope::packCellKey (b->index);
    if (!staged->blocks.emplace (key, std::move (b)).second)
      return reject ("duplicate block (corrupt)");
  }
  if (colored != num_colored)
    return reject ("fewer blocks with colour than the header lists (corrupt)");
  for (std::uint64_t i = 0; i < num_free; ++i)
  {
    std::uint64_t key;
    TSDFBlock::VoxelMask mask;
    mask.fill (~std::uint64_t (0)); // version 1: whole blocks
    if (!r.get (key) || (!v1 && !r.read (mask.data (), kMaskBytes)))
      return reject ("truncated free-space data");
    auto block = staged->blocks.find (key);
    if (block != staged->blocks.end ())
    {
      // Version 1 could list a block certified free before it was allocated: its voxels
      // were all certified by that frame.
      for (std::size_t w = 0; w < mask.size (); ++w)
        block->second->free[w] |= mask[w];
    }
    else if (staged->free_blocks.contains (key))
      return reject ("duplicate free block (corrupt)");
    else
      staged->free_blocks.merge (key, mask);
  }
  const std::uint32_t computed = r.checksum ();
  std::uint32_t stored = 0;
  in.read (reinterpret_cast<char*> (&stored), sizeof (stored));
  if (in.gcount () != sizeof (stored))
    return reject ("missing checksum (truncated)");
  if (stored != computed)
    return reject ("checksum mismatch (the file is corrupt)");
  // A fresh volume keeps the file's block stamps; one with a history (observers may hold
  // meshes of its old blocks) stamps every loaded block as changed.
  const std::uint64_t count = std::max<std::uint64_t> (mod_count, modification_count_) + 1;
  if (modification_count_ > 0)
    for (auto& kv : staged->blocks)
      kv.second->stamp = count;
  parameters_ = p;
  impl_ = std::move (staged);
  modification_count_ = count;
  last_error_.clear ();
  return true;
}
