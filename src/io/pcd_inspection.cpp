#include <pcl_grasp_envelope/common/error.h>
#include <pcl_grasp_envelope/common/memory_budget.h>
#include <pcl_grasp_envelope/io/pcd_inspection.h>

#include <pcl/io/pcd_io.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

namespace
{

// A count read from a header as a double, for a message: whole below 10¹⁸, else like 6.1e+38
// (a cast of a larger value to an integer is undefined; fuzzing found one).
std::string
countText (double v)
{
  if (v >= 0.0 && v < 1e18)
    return std::to_string (static_cast<std::uint64_t> (v));
  std::ostringstream s;
  s << std::setprecision (3) << v;
  return s.str ();
}

// The first line that is not a comment must be a PCD header line: readHeader takes any file
// (a PNG too) as a cloud without fields.
bool
startsLikePCD (const std::string& path)
{
  std::ifstream in (path, std::ios::binary);
  std::string line;
  for (int i = 0; i < 64 && std::getline (in, line); ++i)
  {
    if (line.empty () || line[0] == '#')
      continue;
    return line.compare (0, 7, "VERSION") == 0 || line.compare (0, 6, "FIELDS") == 0;
  }
  return false;
}

// PCL's readHeader sizes the cloud's data buffer from WIDTH x HEIGHT x the point size before
// reading a byte of data: a few bytes declaring 2e9 points would take tens of GB. The header is
// read here first, and the declared size checked against the file (binary data) and the budget.
bool
preflightHeader (const std::string& path, std::string& why)
{
  std::ifstream in (path, std::ios::binary);
  std::string line;
  double step = 0.0, width = 0.0, height = 1.0, points = -1.0;
  std::vector<double> sizes, counts;
  std::size_t fields = 0;
  std::string encoding;
  std::size_t offset = 0;
  for (int i = 0; i < 256 && std::getline (in, line); ++i)
  {
    offset += line.size () + 1;
    std::istringstream s (line);
    std::string key;
    s >> key;
    // PCL matches a line by its first letters ("FIELDS&x y" is a FIELDS line): so does this
    const auto is = [&line] (const std::string& k) { return line.compare (0, k.size (), k) == 0; };
    double v = 0.0;
    std::string word;
    if (is ("FIELDS") || is ("COLUMNS"))
    {
      // The most fields of any FIELDS line: an over-estimate is safe (found by fuzzing: an empty
      // second FIELDS line estimated 0 fields while PCL kept the first line's and allocated 85 GB)
      std::size_t here = 0;
      while (s >> word)
        ++here;
      fields = std::max (fields, here);
    }
    else if (is ("SIZE"))
      while (s >> v)
        sizes.push_back (v);
    else if (is ("COUNT"))
      while (s >> v)
        counts.push_back (v);
    else if (is ("WIDTH"))
      s >> width;
    else if (is ("HEIGHT"))
      s >> height;
    else if (is ("POINTS"))
      s >> points;
    else if (is ("DATA"))
    {
      // PCL's reader goes on past a DATA line of another encoding (found by fuzzing: a POINTS
      // line after "DATA xyz" was not estimated but allocated)
      s >> encoding;
      if (encoding == "ascii" || encoding == "binary" || encoding == "binary_compressed")
        break;
      encoding.clear ();
    }
  }
  // a field without a SIZE gets 4 bytes from PCL's reader (found by fuzzing: a header without
  // a SIZE line had 4·10⁹ points estimated at 1 byte each, and PCL allocated 80 GB)
  for (std::size_t i = 0; i < std::max (sizes.size (), fields); ++i)
    step += (i < sizes.size () ? sizes[i] : 4.0) * (i < counts.size () ? counts[i] : 1.0);
  const double n = std::max (points, width * height);
  if (!pcl::grasp_envelope::checkMemoryEstimate (
        n * std::max (step, 1.0), 0,
        "the " + countText (n) + " points the PCD header of " + path + " declares", "", &why))
    return false;
  std::error_code ec;
  const double file_bytes = static_cast<double> (std::filesystem::file_size (path, ec));
  // An ASCII point is a line of at least one value and its end: two bytes.
  if (encoding == "ascii" && !ec && file_bytes < static_cast<double> (offset) + 2.0 * n)
  {
    why = path + " is truncated: its header declares " + countText (n) + " points but the file has "
          + countText (file_bytes) + " bytes";
    return false;
  }
  if (encoding == "binary" && !ec && file_bytes < static_cast<double> (offset) + n * step)
  {
    why = path + " is truncated: its header declares " + countText (n) + " points of " + countText (step)
          + " bytes but the file has " + countText (file_bytes) + " bytes";
    return false;
  }
  return true;
}

std::size_t
datatypeSize (std::uint8_t t)
{
  switch (t)
  {
  case pcl::PCLPointField::INT8:
  case pcl::PCLPointField::UINT8:
    return 1;
  case pcl::PCLPointField::INT16:
  case pcl::PCLPointField::UINT16:
    return 2;
  case pcl::PCLPointField::INT32:
  case pcl::PCLPointField::UINT32:
  case pcl::PCLPointField::FLOAT32:
    return 4;
  case pcl::PCLPointField::FLOAT64:
    return 8;
  default:
    return 0;
  }
}

// One ASCII token as a value of \a datatype: the whole token, a number, in the type's range.
bool
validToken (const std::string& token, std::uint8_t datatype)
{
  const char* begin = token.c_str ();
  char* end = nullptr;
  errno = 0;
  if (datatype == pcl::PCLPointField::FLOAT32 || datatype == pcl::PCLPointField::FLOAT64)
  {
    std::strtod (begin, &end);
    return end == begin + token.size (); // nan and inf are valid (invalid points)
  }
  const long long v = std::strtoll (begin, &end, 10);
  if (end != begin + token.size () || errno == ERANGE)
    return false;
  switch (datatype)
  {
  case pcl::PCLPointField::INT8:
    return v >= -128 && v <= 127;
  case pcl::PCLPointField::UINT8:
    return v >= 0 && v <= 255;
  case pcl::PCLPointField::INT16:
    return v >= -32768 && v <= 32767;
  case pcl::PCLPointField::UINT16:
    return v >= 0 && v <= 65535;
  case pcl::PCLPointField::INT32:
    return v >= -2147483648LL && v <= 2147483647LL;
  case pcl::PCLPointField::UINT32:
    return v >= 0 && v <= 4294967295LL;
  default:
    return true;
  }
}

} // namespace

int
pcl::PCDFileInfo::fieldIndex (const std::string& name) const
{
  const auto it = std::find (fields.begin (), fields.end (), name);
  return it == fields.end () ? -1 : static_cast<int> (it - fields.begin ());
}

std::size_t
pcl::PCDFileInfo::pointBytes () const
{
  std::size_t bytes = 0;
  for (std::size_t i = 0; i < datatypes.size (); ++i)
    bytes += datatypeSize (datatypes[i]) * (i < counts.size () ? counts[i] : 1);
  return bytes;
}

std::string
pcl::pcdDatatypeName (std::uint8_t datatype)
{
  switch (datatype)
  {
  case pcl::PCLPointField::INT8:
    return "int8";
  case pcl::PCLPointField::UINT8:
    return "uint8";
  case pcl::PCLPointField::INT16:
    return "int16";
  case pcl::PCLPointField::UINT16:
    return "uint16";
  case pcl::PCLPointField::INT32:
    return "int32";
  case pcl::PCLPointField::UINT32:
    return "uint32";
  case pcl::PCLPointField::FLOAT32:
    return "float32";
  case pcl::PCLPointField::FLOAT64:
    return "float64";
  default:
    return "unknown type " + std::to_string (datatype);
  }
}

bool
pcl::checkPCDFileData (const PCDFileInfo& info, std::size_t budget_bytes, std::string* error)
{
  constexpr const char* where = "pcl::checkPCDFileData";
  const std::string& path = info.path;
  const double points = static_cast<double> (info.width) * info.height;
  const std::size_t step = info.pointBytes ();
  // The cloud, its PCLPointCloud2 blob and the point type it is converted to: three copies.
  if (!grasp_envelope::checkMemoryEstimate (3.0 * points * std::max<std::size_t> (step, 16), budget_bytes,
                                            "loading the " + std::to_string (info.width) + " x "
                                              + std::to_string (info.height) + " points of " + path,
                                            "", error))
    return false;
  std::error_code ec;
  const std::uintmax_t file_size = std::filesystem::file_size (path, ec);
  if (ec)
    return grasp_envelope::reportError (where, "cannot read " + path + ": " + ec.message (), error);
  const double left = file_size > info.data_offset ? static_cast<double> (file_size - info.data_offset) : 0.0;
  if (info.data_encoding == "binary")
  {
    if (left < points * static_cast<double> (step))
      return grasp_envelope::reportError (
        where,
        path + " is truncated: its header declares " + std::to_string (static_cast<std::uint64_t> (points))
          + " points of " + std::to_string (step) + " bytes but it holds "
          + std::to_string (static_cast<std::uint64_t> (left)) + " bytes of data",
        error);
    return true;
  }
  if (info.data_encoding == "binary_compressed")
  {
    // Compressed data: at least the 8-byte block header; LZF expands at most ~100 times.
    if (points > 0 && (left < 8 || left * 110.0 < points * static_cast<double> (step)))
      return grasp_envelope::reportError (
        where,
        path + " is truncated: its compressed data (" + std::to_string (static_cast<std::uint64_t> (left))
          + " bytes) cannot hold the " + std::to_string (static_cast<std::uint64_t> (points))
          + " points its header declares",
        error);
    return true;
  }
  // A data line of V values takes at least 2V - 1 bytes: a header declaring more values per point
  // than the data can hold (a COUNT of 4·10⁹, found by fuzzing) is refused before they are listed.
  double values = 0.0;
  for (std::size_t i = 0; i < info.fields.size (); ++i)
    values += i < info.counts.size () ? info.counts[i] : 1.0;
  if (values > left / 2.0 + 1.0 && (points > 0 || values > 1e6))
    return grasp_envelope::reportError (
      where,
      path + ": its header declares " + std::to_string (static_cast<std::uint64_t> (values))
        + " values per point, more than its " + std::to_string (static_cast<std::uint64_t> (left))
        + " bytes of data can hold",
      error);
  std::ifstream in (path, std::ios::binary);
  in.seekg (static_cast<std::streamoff> (info.data_offset));
  std::vector<std::pair<std::uint8_t, std::string>> columns; // datatype, field name
  for (std::size_t i = 0; i < info.fields.size (); ++i)
    for (unsigned c = 0; c < (i < info.counts.size () ? info.counts[i] : 1u); ++c)
      columns.emplace_back (i < info.datatypes.size ()
                              ? info.datatypes[i]
                              : static_cast<std::uint8_t> (pcl::PCLPointField::FLOAT32),
                            info.fields[i]);
  std::string line, token;
  std::size_t rows = 0, line_number = 0;
  // Line numbers of the file: the header's lines first.
  {
    std::ifstream h (path, std::ios::binary);
    std::string l;
    while (static_cast<std::size_t> (h.tellg ()) < info.data_offset && std::getline (h, l))
      ++line_number;
  }
  while (std::getline (in, line))
  {
    ++line_number;
    if (!line.empty () && line.back () == '\r')
      line.pop_back ();
    if (line.find_first_not_of (" \t") == std::string::npos)
      continue;
    std::istringstream tokens (line);
    std::size_t n = 0;
    while (tokens >> token)
    {
      if (n < columns.size () && !validToken (token, columns[n].first))
        return grasp_envelope::reportError (where,
                                            path + ":" + std::to_string (line_number) + ": '" + token
                                              + "' is not a " + pcdDatatypeName (columns[n].first)
                                              + " value of the field '" + columns[n].second + "'",
                                            error);
      ++n;
    }
    if (n != columns.size ())
      return grasp_envelope::reportError (where,
                                          path + ":" + std::to_string (line_number) + ": "
                                            + std::to_string (n) + " values where the header's fields take "
                                            + std::to_string (columns.size ()),
                                          error);
    ++rows;
  }
  if (static_cast<double> (rows) != points)
    return grasp_envelope::reportError (where,
                                        path + " holds " + std::to_string (rows)
                                          + " data lines where its header declares "
                                          + std::to_string (static_cast<std::uint64_t> (points)) + " points",
                                        error);
  return true;
}

std::string
pcl::PCDFileInfo::fieldString () const
{
  std::string s;
  for (const auto& f : fields)
    s += (s.empty () ? "" : " ") + f;
  return s;
}

bool
pcl::readPCDFileInfo (const std::string& path, PCDFileInfo& info, std::string* error)
{
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_regular_file (path, ec))
    return grasp_envelope::reportError ("pcl::readPCDFileInfo", "no such file: " + path, error);
  if (!startsLikePCD (path))
    return grasp_envelope::reportError (
      "pcl::readPCDFileInfo", path + " is not a PCD file (it does not begin with a PCD header)", error);
  std::string why;
  if (!preflightHeader (path, why))
    return grasp_envelope::reportError ("pcl::readPCDFileInfo", why, error);
  pcl::PCDReader reader;
  pcl::PCLPointCloud2 header;
  Eigen::Vector4f origin;
  Eigen::Quaternionf orientation;
  int version = 0, data_type = 0;
  unsigned int data_idx = 0;
  // PCL's readHeader throws on some malformed headers (std::out_of_range from a FIELDS line
  // longer than its SIZE line, found by fuzzing) instead of returning an error.
  int header_result = -1;
  try
  {
    header_result = reader.readHeader (path, header, origin, orientation, version, data_type, data_idx);
  }
  catch (const std::exception& e)
  {
    return grasp_envelope::reportError ("pcl::readPCDFileInfo",
                                        "invalid PCD header in " + path + " (" + e.what () + ")", error);
  }
  if (header_result != 0)
    return grasp_envelope::reportError ("pcl::readPCDFileInfo", "invalid PCD header in " + path, error);
  if (header.fields.empty ())
    return grasp_envelope::reportError ("pcl::readPCDFileInfo",
                                        "the PCD header of " + path + " has no fields", error);
  info = PCDFileInfo ();
  info.path = path;
  info.data_offset = data_idx;
  for (const auto& f : header.fields)
  {
    info.fields.push_back (f.name);
    info.datatypes.push_back (f.datatype);
    info.counts.push_back (f.count);
  }
  info.width = header.width;
  info.height = header.height;
  info.version = version;
  info.data_encoding = data_type == 0 ? "ascii" : data_type == 1 ? "binary" : "binary_compressed";
  return true;
}

std::vector<std::string>
pcl::findPCDFiles (const std::string& root)
{
  namespace fs = std::filesystem;
  std::vector<std::string> files;
  std::error_code ec;
  if (!fs::is_directory (root, ec))
    return files;
  for (auto it = fs::recursive_directory_iterator (root, ec);
       !ec && it != fs::recursive_directory_iterator (); it.increment (ec))
    if (it->is_regular_file () && it->path ().extension () == ".pcd")
      files.push_back (it->path ().string ());
  std::sort (files.begin (), files.end ());
  return files;
}
