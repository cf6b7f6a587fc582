#include <pcl_grasp_envelope/common/atomic_file.h>
#include <pcl_grasp_envelope/common/cell_key.h>
#include <pcl_grasp_envelope/common/error.h>
#include <pcl_grasp_envelope/tsdf/measured_point_set.h>

#include <boost/crc.hpp>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

namespace
{
constexpr char kMagic[8] = {'P', 'C', 'L', 'G', 'P', 'T', 'S', '1'};
constexpr std::uint32_t kVersion = 1;
// magic, version, spacing, count; then 12 bytes per point; then the CRC.
constexpr std::uintmax_t kHeaderBytes = 8 + 4 + 4 + 8;
} // namespace

pcl::MeasuredPointSet::MeasuredPointSet (float spacing) :
  spacing_ (std::isfinite (spacing) && spacing > 0.f ? spacing : 0.001f)
{
}

std::size_t
pcl::MeasuredPointSet::add (const std::vector<Eigen::Vector3f>& points)
{
  const float inv = 1.f / spacing_;
  std::size_t added = 0;
  for (const Eigen::Vector3f& p : points)
  {
    if (!p.allFinite ())
      continue;
    const Eigen::Array3f scaled = (p * inv).array ().floor ();
    // Points beyond the key's range (kilometres away) would alias: keep them unthinned.
    if ((scaled.abs () < 1e9f).all ())
    {
      const Eigen::Vector3i cell = scaled.cast<int> ().matrix ();
      if (grasp_envelope::cellKeyInRange (cell) && !cells_.insert (grasp_envelope::packCellKey (cell)).second)
        continue;
    }
    points_.push_back (p);
    ++added;
  }
  return added;
}

void
pcl::MeasuredPointSet::getPointsInside (const Eigen::AlignedBox3f& region,
                                        std::vector<Eigen::Vector3f>& out) const
{
  for (const Eigen::Vector3f& p : points_)
    if (region.contains (p))
      out.push_back (p);
}

void
pcl::MeasuredPointSet::clear ()
{
  cells_.clear ();
  points_.clear ();
}

bool
pcl::MeasuredPointSet::save (const std::string& path, std::string* error) const
{
  std::string bytes;
  bytes.reserve (kHeaderBytes + 12 * points_.size () + 4);
  auto put = [&] (const void* data, std::size_t n) { bytes.append (static_cast<const char*> (data), n); };
  const std::uint64_t count = points_.size ();
  put (kMagic, sizeof (kMagic));
  put (&kVersion, sizeof (kVersion));
  put (&spacing_, sizeof (spacing_));
  put (&count, sizeof (count));
  for (const Eigen::Vector3f& p : points_)
    put (p.data (), 3 * sizeof (float));
  boost::crc_32_type crc;
  crc.process_bytes (bytes.data (), bytes.size ());
  const std::uint32_t checksum = crc.checksum ();
  put (&checksum, sizeof (checksum));
  // Through a temporary beside the file: a failed write (full disk) leaves the old file.
  std::string why;
  if (!grasp_envelope::writeFileAtomically (path, bytes, &why))
    return grasp_envelope::reportError ("pcl::MeasuredPointSet::save", "cannot write " + path + ": " + why,
                                        error);
  return true;
}

bool
pcl::MeasuredPointSet::load (const std::string& path, std::string* error)
{
  auto fail = [&] (const std::string& reason)
  { return grasp_envelope::reportError ("pcl::MeasuredPointSet::load", path + ": " + reason, error); };
  std::error_code ec;
  const std::uintmax_t size = std::filesystem::file_size (path, ec);
  if (ec)
    return fail ("cannot read (" + ec.message () + ")");
  std::ifstream in (path, std::ios::binary);
  if (!in)
    return fail ("cannot open");
  boost::crc_32_type crc;
  auto get = [&] (void* data, std::size_t n)
  {
    in.read (static_cast<char*> (data), static_cast<std::streamsize> (n));
    if (static_cast<std::size_t> (in.gcount ()) != n)
      return false;
    crc.process_bytes (data, n);
    return true;
  };
  char magic[8];
  std::uint32_t version = 0;
  float spacing = 0.f;
  std::uint64_t count = 0;
  if (size < kHeaderBytes + 4 || !get (magic, sizeof (magic))
      || std::memcmp (magic, kMagic, sizeof (magic)) != 0)
    return fail ("not a measured point file");
  if (!get (&version, sizeof (version)) || version != kVersion)
    return fail ("unsupported version " + std::to_string (version));
  if (!get (&spacing, sizeof (spacing)) || !get (&count, sizeof (count)))
    return fail ("truncated header");
  if (!std::isfinite (spacing) || spacing <= 0.f)
    return fail ("spacing " + std::to_string (spacing) + " is not a positive length");
  // The count must match the file's size before anything is allocated.
  if (count > (size - kHeaderBytes - 4) / 12 || kHeaderBytes + 12 * count + 4 != size)
    return fail ("holds " + std::to_string (size) + " bytes, which does not match its count of "
                 + std::to_string (count) + " points");
  std::vector<Eigen::Vector3f> points (static_cast<std::size_t> (count));
  for (Eigen::Vector3f& p : points)
  {
    if (!get (p.data (), 3 * sizeof (float)))
      return fail ("truncated points");
    if (!p.allFinite ())
      return fail ("holds a point that is not finite");
  }
  const std::uint32_t computed = crc.checksum ();
  std::uint32_t stored = 0;
  in.read (reinterpret_cast<char*> (&stored), sizeof (stored));
  if (static_cast<std::size_t> (in.gcount ()) != sizeof (stored) || stored != computed)
    return fail ("checksum mismatch (corrupt file)");
  MeasuredPointSet loaded (spacing);
  loaded.add (points);
  *this = std::move (loaded);
  return true;
}
