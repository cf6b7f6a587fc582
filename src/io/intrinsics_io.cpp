#include <pcl_grasp_envelope/common/error.h>
#include <pcl_grasp_envelope/io/intrinsics_io.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <vector>

namespace
{

bool
parseNumber (const std::string& token, double& value)
{
  const char* begin = token.c_str ();
  char* end = nullptr;
  value = std::strtod (begin, &end);
  return end == begin + token.size () && !token.empty () && std::isfinite (value);
}

std::string
shortNumber (double v)
{
  std::ostringstream s;
  s << std::setprecision (6) << v;
  return s.str ();
}

} // namespace

bool
pcl::readIntrinsicsMatrixFile (const std::string& path, CameraIntrinsics& intrinsics, std::string* error)
{
  const char* where = "pcl::readIntrinsicsMatrixFile";
  if (std::filesystem::is_directory (path))
    return grasp_envelope::reportError (where, path + " is a directory, not an intrinsics file", error);
  std::ifstream in (path);
  if (!in)
    return grasp_envelope::reportError (where, "cannot open the intrinsics file " + path, error);
  std::vector<std::vector<double>> rows;
  std::vector<int> row_lines;
  std::string line;
  int line_number = 0;
  while (std::getline (in, line))
  {
    ++line_number;
    std::istringstream ls (line);
    std::string token;
    std::vector<double> row;
    while (ls >> token)
    {
      if (row.empty () && token[0] == '#')
        break;
      double v = 0.0;
      if (!parseNumber (token, v))
        return grasp_envelope::reportError (where,
                                            path + ":" + std::to_string (line_number) + ": '" + token
                                              + "' is not a finite number (expected a 3 x 3 camera matrix)",
                                            error);
      row.push_back (v);
    }
    if (row.empty ())
      continue;
    rows.push_back (row);
    row_lines.push_back (line_number);
  }
  if (in.bad ())
    return grasp_envelope::reportError (where, "cannot read the intrinsics file " + path, error);
  if (rows.size () < 3 || rows.size () > 4)
    return grasp_envelope::reportError (where,
                                        "the intrinsics file " + path + " has "
                                          + std::to_string (rows.size ())
                                          + " rows of numbers; expected the 3 x 3 camera matrix K (three "
                                            "rows of three), optionally followed by 'width height'",
                                        error);
  for (int r = 0; r < 3; ++r)
    if (rows[r].size () != 3)
      return grasp_envelope::reportError (where,
                                          path + ":" + std::to_string (row_lines[r]) + ": row "
                                            + std::to_string (r + 1) + " of K has "
                                            + std::to_string (rows[r].size ()) + " numbers, expected 3",
                                          error);
  const auto& K = rows;
  if (std::abs (K[2][0]) > 1e-9 || std::abs (K[2][1]) > 1e-9 || std::abs (K[2][2] - 1.0) > 1e-6
      || std::abs (K[1][0]) > 1e-9)
    return grasp_envelope::reportError (
      where,
      "the intrinsics file " + path
        + " is not a pinhole camera matrix: expected rows 'fx 0 cx', '0 fy cy', '0 0 1'",
      error);
  if (std::abs (K[0][1]) > 1e-6 * std::abs (K[0][0]))
    return grasp_envelope::reportError (where,
                                        "the camera matrix in " + path + " has skew " + shortNumber (K[0][1])
                                          + "; only matrices without skew are supported",
                                        error);
  if (!(K[0][0] > 0.0) || !(K[1][1] > 0.0))
    return grasp_envelope::reportError (where,
                                        "the camera matrix in " + path
                                          + " has focal lengths fx = " + shortNumber (K[0][0])
                                          + ", fy = " + shortNumber (K[1][1]) + "; both must be positive",
                                        error);
  CameraIntrinsics k (static_cast<float> (K[0][0]), static_cast<float> (K[1][1]),
                      static_cast<float> (K[0][2]), static_cast<float> (K[1][2]), 0, 0);
  if (rows.size () == 4)
  {
    const auto& s = rows[3];
    if (s.size () != 2 || s[0] != std::floor (s[0]) || s[1] != std::floor (s[1]) || !(s[0] >= 1.0)
        || !(s[1] >= 1.0) || s[0] > 1e6 || s[1] > 1e6)
      return grasp_envelope::reportError (where,
                                          path + ":" + std::to_string (row_lines[3])
                                            + ": the line after K must be the image size 'width height' "
                                              "(two positive whole numbers)",
                                          error);
    k.width = static_cast<int> (s[0]);
    k.height = static_cast<int> (s[1]);
  }
  intrinsics = k;
  return true;
}

bool
pcl::writeIntrinsicsMatrixFile (const std::string& path, const CameraIntrinsics& intrinsics, bool with_size,
                                std::string* error)
{
  const char* where = "pcl::writeIntrinsicsMatrixFile";
  std::string why;
  if (with_size && !intrinsics.isValid (&why))
    return grasp_envelope::reportError (where, "invalid intrinsics: " + why, error);
  if (!(intrinsics.fx > 0.f) || !(intrinsics.fy > 0.f) || !std::isfinite (intrinsics.fx)
      || !std::isfinite (intrinsics.fy) || !std::isfinite (intrinsics.cx) || !std::isfinite (intrinsics.cy))
    return grasp_envelope::reportError (where,
                                        "invalid intrinsics: the focal lengths must be positive and "
                                        "all values finite",
                                        error);
  std::ofstream out (path);
  out << std::setprecision (9) << intrinsics.fx << " 0 " << intrinsics.cx << "\n0 " << intrinsics.fy << " "
      << intrinsics.cy << "\n0 0 1\n";
  if (with_size)
    out << intrinsics.width << " " << intrinsics.height << "\n";
  out.close ();
  if (!out)
    return grasp_envelope::reportError (where, "cannot write the intrinsics file " + path, error);
  return true;
}

bool
pcl::fitIntrinsicsToImage (CameraIntrinsics& intrinsics, int width, int height, std::string* error)
{
  const auto size = [] (int w, int h) { return std::to_string (w) + " x " + std::to_string (h); };
  if (intrinsics.width != 0 || intrinsics.height != 0)
  {
    if (!intrinsics.matchesSize (width, height))
    {
      if (error)
        *error = "the intrinsics are for " + size (intrinsics.width, intrinsics.height)
                 + " images, the image is " + size (width, height);
      return false;
    }
    return true;
  }
  if (std::abs (intrinsics.cx - 0.5f * width) > 0.25f * width
      || std::abs (intrinsics.cy - 0.5f * height) > 0.25f * height)
  {
    if (error)
      *error = "the principal point (" + shortNumber (intrinsics.cx) + ", " + shortNumber (intrinsics.cy)
               + ") is far from the centre of the " + size (width, height)
               + " image: a camera matrix for another image size?";
    return false;
  }
  CameraIntrinsics k = intrinsics;
  k.width = width;
  k.height = height;
  std::string why;
  if (!k.isValid (&why))
  {
    if (error)
      *error = why;
    return false;
  }
  intrinsics = k;
  return true;
}
