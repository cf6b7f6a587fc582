#include <pcl_grasp_envelope/common/atomic_file.h>
#include <pcl_grasp_envelope/common/error.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <limits>
#include <sstream>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

namespace fs = std::filesystem;

namespace
{

constexpr const char* kWhere = "pcl::grasp_envelope::AtomicOutputSet";

std::string
errnoText ()
{
  return std::strerror (errno);
}

std::string
siblingName (const std::string& path, const char* kind)
{
  static std::atomic<unsigned> counter{0};
  const fs::path p (path);
  const std::string name = "." + p.filename ().string () + "." + kind + std::to_string (::getpid ()) + "-"
                           + std::to_string (++counter) + p.extension ().string ();
  return (p.parent_path () / name).string ();
}

bool
fsyncPath (const std::string& path, bool directory, std::string& why)
{
  const int fd
    = ::open (path.empty () ? "." : path.c_str (), directory ? (O_RDONLY | O_DIRECTORY) : O_RDONLY);
  if (fd < 0)
  {
    why = "cannot open " + path + " to flush it: " + errnoText ();
    return false;
  }
  const bool ok = ::fsync (fd) == 0 || (directory && (errno == EINVAL || errno == EROFS));
  if (!ok)
    why = "cannot flush " + path + " to the disk: " + errnoText ();
  ::close (fd);
  return ok;
}

// The file mapped read-only (empty files give an empty view).
class MappedFile
{
public:
  explicit MappedFile (const std::string& path)
  {
    fd_ = ::open (path.c_str (), O_RDONLY);
    if (fd_ < 0)
      return;
    struct stat st;
    if (::fstat (fd_, &st) != 0 || !S_ISREG (st.st_mode))
      return;
    size_ = static_cast<std::size_t> (st.st_size);
    ok_ = true;
    if (size_ == 0)
      return;
    void* p = ::mmap (nullptr, size_, PROT_READ, MAP_PRIVATE, fd_, 0);
    if (p == MAP_FAILED)
    {
      ok_ = false;
      return;
    }
    data_ = static_cast<const char*> (p);
  }
  ~MappedFile ()
  {
    if (data_)
      ::munmap (const_cast<char*> (data_), size_);
    if (fd_ >= 0)
      ::close (fd_);
  }
  bool ok () const { return ok_; }
  const char* data () const { return data_; }
  std::size_t size () const { return size_; }

private:
  int fd_ = -1;
  const char* data_ = nullptr;
  std::size_t size_ = 0;
  bool ok_ = false;
};

// Reads the header lines (up to and including the line \a last_key starts) from the front.
bool
headerLines (const MappedFile& f, const std::string& last_key, std::vector<std::string>& lines,
             std::size_t& body_offset)
{
  std::size_t pos = 0;
  const std::size_t limit = std::min<std::size_t> (f.size (), 1 << 20);
  while (pos < limit)
  {
    const char* start = f.data () + pos;
    const void* nl = std::memchr (start, '\n', limit - pos);
    if (!nl)
      return false;
    std::string line (start, static_cast<const char*> (nl));
    if (!line.empty () && line.back () == '\r')
      line.pop_back ();
    pos = static_cast<std::size_t> (static_cast<const char*> (nl) - f.data ()) + 1;
    lines.push_back (line);
    if (line.compare (0, last_key.size (), last_key) == 0)
    {
      body_offset = pos;
      return true;
    }
  }
  return false;
}

std::size_t
countLines (const char* begin, const char* end)
{
  std::size_t n = 0;
  bool content = false;
  for (const char* c = begin; c < end; ++c)
  {
    if (*c == '\n')
    {
      n += content;
      content = false;
    }
    else if (*c != ' ' && *c != '\t' && *c != '\r')
      content = true;
  }
  return n + content;
}

int
plyTypeSize (const std::string& t)
{
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8")
    return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16")
    return 2;
  if (t == "int" || t == "uint" || t == "float" || t == "int32" || t == "uint32" || t == "float32")
    return 4;
  if (t == "double" || t == "float64")
    return 8;
  return 0;
}

bool
checkPLY (const std::string& path, const MappedFile& f, std::string& why)
{
  std::vector<std::string> lines;
  std::size_t offset = 0;
  if (f.size () < 4 || std::memcmp (f.data (), "ply", 3) != 0
      || !headerLines (f, "end_header", lines, offset))
  {
    why = path + " has no complete PLY header";
    return false;
  }
  struct Property
  {
    int size = 0, count_size = 0; // count_size > 0 for a list
  };
  struct Element
  {
    std::uint64_t count = 0;
    std::vector<Property> properties;
  };
  std::vector<Element> elements;
  std::string format;
  for (const std::string& line : lines)
  {
    std::istringstream s (line);
    std::string key;
    s >> key;
    if (key == "format")
      s >> format;
    else if (key == "element")
    {
      std::string name;
      Element e;
      if (!(s >> name >> e.count))
      {
        why = path + ": bad PLY element line '" + line + "'";
        return false;
      }
      elements.push_back (e);
    }
    else if (key == "property" && !elements.empty ())
    {
      std::string type;
      s >> type;
      Property p;
      if (type == "list")
      {
        std::string count_type, item_type;
        s >> count_type >> item_type;
        p.count_size = plyTypeSize (count_type);
        p.size = plyTypeSize (item_type);
        if (p.count_size == 0)
          p.size = 0;
      }
      else
        p.size = plyTypeSize (type);
      if (p.size == 0)
      {
        why = path + ": unknown PLY property type in '" + line + "'";
        return false;
      }
      elements.back ().properties.push_back (p);
    }
  }
  const char* end = f.data () + f.size ();
  const char* at = f.data () + offset;
  if (format == "ascii")
  {
    std::uint64_t total = 0;
    for (const Element& e : elements)
      total += e.count;
    const std::size_t lines_found = countLines (at, end);
    if (lines_found < total)
    {
      why = path + " is cut short: " + std::to_string (lines_found) + " of " + std::to_string (total)
            + " PLY element lines";
      return false;
    }
    return true;
  }
  if (format != "binary_little_endian" && format != "binary_big_endian")
  {
    why = path + ": unknown PLY format '" + format + "'";
    return false;
  }
  const bool swap = format == "binary_big_endian";
  auto readCount = [&] (const char* p, int size) -> std::uint64_t
  {
    unsigned char b[8] = {0};
    std::memcpy (b, p, static_cast<std::size_t> (size));
    if (swap)
      std::reverse (b, b + size);
    std::uint64_t v = 0;
    for (int i = size - 1; i >= 0; --i)
      v = (v << 8) | b[i];
    return v;
  };
  // One property of a list element, false when the file ends first.
  auto skipProperty = [&] (const Property& p)
  {
    const std::uint64_t left = static_cast<std::uint64_t> (end - at);
    if (p.count_size == 0)
    {
      if (left < static_cast<std::uint64_t> (p.size))
        return false;
      at += p.size;
      return true;
    }
    if (left < static_cast<std::uint64_t> (p.count_size))
      return false;
    const std::uint64_t n = readCount (at, p.count_size);
    at += p.count_size;
    if (n > (left - p.count_size) / static_cast<std::uint64_t> (p.size))
      return false;
    at += n * static_cast<std::uint64_t> (p.size);
    return true;
  };
  for (const Element& e : elements)
  {
    bool fixed = true;
    std::uint64_t step = 0;
    for (const Property& p : e.properties)
    {
      fixed = fixed && p.count_size == 0;
      step += static_cast<std::uint64_t> (p.size);
    }
    const std::uint64_t left = static_cast<std::uint64_t> (end - at);
    if (fixed)
    {
      if (step != 0 && e.count > left / step)
      {
        why = path + " is cut short: it holds " + std::to_string (left)
              + " bytes where its PLY header declares " + std::to_string (e.count) + " elements of "
              + std::to_string (step) + " bytes";
        return false;
      }
      at += e.count * step;
      continue;
    }
    for (std::uint64_t i = 0; i < e.count; ++i)
      for (const Property& p : e.properties)
        if (!skipProperty (p))
        {
          why = path + " is cut short: its PLY list elements end before the header's count";
          return false;
        }
  }
  return true;
}

bool
checkPCD (const std::string& path, const MappedFile& f, std::string& why)
{
  std::vector<std::string> lines;
  std::size_t offset = 0;
  if (!headerLines (f, "DATA", lines, offset))
  {
    why = path + " has no complete PCD header";
    return false;
  }
  std::vector<std::uint64_t> sizes, counts;
  std::uint64_t points = 0, width = 0, height = 1;
  bool have_points = false;
  std::string encoding;
  for (const std::string& line : lines)
  {
    std::istringstream s (line);
    std::string key;
    s >> key;
    std::uint64_t v = 0;
    if (key == "SIZE")
      while (s >> v)
        sizes.push_back (v);
    else if (key == "COUNT")
      while (s >> v)
        counts.push_back (v);
    else if (key == "WIDTH")
      s >> width;
    else if (key == "HEIGHT")
      s >> height;
    else if (key == "POINTS")
      have_points = static_cast<bool> (s >> points);
    else if (key == "DATA")
      s >> encoding;
  }
  if (!have_points)
    points = width * height;
  const char* end = f.data () + f.size ();
  const char* at = f.data () + offset;
  const std::uint64_t left = static_cast<std::uint64_t> (end - at);
  if (encoding == "ascii")
  {
    const std::size_t found = countLines (at, end);
    if (found < points)
    {
      why = path + " is cut short: " + std::to_string (found) + " of " + std::to_string (points)
            + " PCD points";
      return false;
    }
    return true;
  }
  if (encoding == "binary_compressed")
  {
    std::uint32_t compressed = 0;
    if (left < 8 || (std::memcpy (&compressed, at, 4), left - 8 < compressed))
    {
      why = path + " is cut short: its compressed PCD data block is incomplete";
      return false;
    }
    return true;
  }
  if (encoding != "binary")
  {
    why = path + ": unknown PCD data encoding '" + encoding + "'";
    return false;
  }
  std::uint64_t step = 0;
  for (std::size_t i = 0; i < sizes.size (); ++i)
    step += sizes[i] * (i < counts.size () ? counts[i] : 1);
  if (step != 0 && points > left / step)
  {
    why = path + " is cut short: " + std::to_string (left) + " bytes of data for " + std::to_string (points)
          + " points of " + std::to_string (step) + " bytes";
    return false;
  }
  return true;
}

bool
checkPNG (const std::string& path, const MappedFile& f, std::string& why)
{
  static const unsigned char signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  static const unsigned char iend[12] = {0, 0, 0, 0, 'I', 'E', 'N', 'D', 0xae, 0x42, 0x60, 0x82};
  if (f.size () < 8 + 12 || std::memcmp (f.data (), signature, 8) != 0)
  {
    why = path + " is not a complete PNG file (" + std::to_string (f.size ()) + " bytes)";
    return false;
  }
  if (std::memcmp (f.data () + f.size () - 12, iend, 12) != 0)
  {
    why = path + " is cut short: the PNG has no IEND chunk at its end";
    return false;
  }
  return true;
}

bool
writeAll (const std::string& path, const std::string& contents, std::string& why)
{
  const int fd = ::open (path.c_str (), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
  if (fd < 0)
  {
    why = "cannot create " + path + ": " + errnoText ();
    return false;
  }
  const char* p = contents.data ();
  std::size_t left = contents.size ();
  while (left > 0)
  {
    const ssize_t n = ::write (fd, p, left);
    if (n < 0 && errno == EINTR)
      continue;
    if (n <= 0)
    {
      why = "writing " + path + " failed after " + std::to_string (contents.size () - left) + " of "
            + std::to_string (contents.size ()) + " bytes: " + (n < 0 ? errnoText () : "no progress")
            + " (disk full or file-size limit?)";
      ::close (fd);
      return false;
    }
    p += n;
    left -= static_cast<std::size_t> (n);
  }
  if (::fsync (fd) != 0)
  {
    why = "cannot flush " + path + " to the disk: " + errnoText ();
    ::close (fd);
    return false;
  }
  if (::close (fd) != 0)
  {
    why = "closing " + path + " failed: " + errnoText ();
    return false;
  }
  return true;
}

} // namespace

bool
pcl::grasp_envelope::checkWrittenFile (const std::string& path, std::string* error)
{
  constexpr const char* where = "pcl::grasp_envelope::checkWrittenFile";
  const MappedFile f (path);
  if (!f.ok ())
    return reportError (where, "cannot read the written file " + path + ": " + errnoText (), error);
  std::string ext = fs::path (path).extension ().string ();
  std::transform (ext.begin (), ext.end (), ext.begin (), [] (unsigned char c) { return std::tolower (c); });
  std::string why;
  bool ok = true;
  if (ext == ".ply")
    ok = checkPLY (path, f, why);
  else if (ext == ".pcd")
    ok = checkPCD (path, f, why);
  else if (ext == ".png")
    ok = checkPNG (path, f, why);
  if (!ok)
    return reportError (where, why, error);
  return true;
}

pcl::grasp_envelope::AtomicOutputSet::~AtomicOutputSet ()
{
  if (!committed_)
    discard ();
}

std::string
pcl::grasp_envelope::AtomicOutputSet::add (const std::string& path)
{
  for (const Entry& e : entries_)
    if (e.path == path)
      return e.temporary;
  committed_ = false;
  entries_.push_back ({path, siblingName (path, "tmp")});
  return entries_.back ().temporary;
}

void
pcl::grasp_envelope::AtomicOutputSet::adopt (const std::string& path, const std::string& temporary)
{
  committed_ = false;
  for (Entry& e : entries_)
    if (e.path == path)
    {
      e.temporary = temporary;
      return;
    }
  entries_.push_back ({path, temporary});
}

bool
pcl::grasp_envelope::AtomicOutputSet::write (const std::string& path, const std::string& contents,
                                             std::string* error)
{
  std::string why;
  if (!writeAll (add (path), contents, why))
    return reportError (kWhere, why + "; " + path + " is untouched", error);
  return true;
}

void
pcl::grasp_envelope::AtomicOutputSet::removeOnCommit (const std::string& path)
{
  remove_.push_back (path);
}

std::vector<std::string>
pcl::grasp_envelope::AtomicOutputSet::outputs () const
{
  std::vector<std::string> out;
  for (const Entry& e : entries_)
    out.push_back (e.path);
  return out;
}

void
pcl::grasp_envelope::AtomicOutputSet::discard ()
{
  std::error_code ec;
  for (const Entry& e : entries_)
    fs::remove (e.temporary, ec);
  entries_.clear ();
  remove_.clear ();
}

bool
pcl::grasp_envelope::AtomicOutputSet::commit (std::string* error)
{
  std::string why;
  auto failWith = [&] (const std::string& message)
  {
    discard ();
    return reportError (kWhere, message, error);
  };
  // Every temporary complete and on the disk before any output changes.
  for (const Entry& e : entries_)
  {
    std::error_code ec;
    if (!fs::is_regular_file (e.temporary, ec))
      return failWith ("the new " + e.path + " was not written; no output was changed");
    if (!checkWrittenFile (e.temporary, &why))
      return failWith ("the new " + e.path + " is incomplete: " + why
                       + " (disk full or file-size limit?); no output was changed");
    if (!fsyncPath (e.temporary, false, why))
      return failWith (why + "; no output was changed");
  }
  // Old outputs kept as hard links until every rename succeeded, to put them back otherwise.
  std::vector<std::string> backups (entries_.size ());
  std::error_code ec;
  for (std::size_t i = 0; i < entries_.size (); ++i)
    if (fs::is_regular_file (entries_[i].path, ec))
    {
      const std::string b = siblingName (entries_[i].path, "old");
      if (::link (entries_[i].path.c_str (), b.c_str ()) == 0)
        backups[i] = b;
    }
  for (std::size_t i = 0; i < entries_.size (); ++i)
  {
    if (::rename (entries_[i].temporary.c_str (), entries_[i].path.c_str ()) == 0)
      continue;
    const std::string reason = errnoText ();
    for (std::size_t j = 0; j < i; ++j)
    {
      if (!backups[j].empty ())
        ::rename (backups[j].c_str (), entries_[j].path.c_str ());
      else
        fs::remove (entries_[j].path, ec);
    }
    for (std::size_t j = i; j < entries_.size (); ++j)
      if (!backups[j].empty ())
        fs::remove (backups[j], ec);
    return failWith ("cannot rename " + entries_[i].temporary + " onto " + entries_[i].path + ": " + reason
                     + "; the outputs are as they were");
  }
  for (const std::string& b : backups)
    if (!b.empty ())
      fs::remove (b, ec);
  for (const std::string& r : remove_)
    if (std::find_if (entries_.begin (), entries_.end (), [&] (const Entry& e) { return e.path == r; })
        == entries_.end ())
      fs::remove (r, ec);
  std::vector<std::string> directories;
  for (const Entry& e : entries_)
  {
    const std::string d = fs::path (e.path).parent_path ().string ();
    if (std::find (directories.begin (), directories.end (), d) == directories.end ())
      directories.push_back (d);
  }
  for (const std::string& d : directories)
    fsyncPath (d, true, why); // best effort: the files themselves are on the disk
  entries_.clear ();
  remove_.clear ();
  committed_ = true;
  return true;
}

bool
pcl::grasp_envelope::writeFileAtomically (const std::string& path, const std::string& contents,
                                          std::string* error)
{
  AtomicOutputSet set;
  return set.write (path, contents, error) && set.commit (error);
}
