#include <pcl_grasp_envelope/common/atomic_file.h>
#include <pcl_grasp_envelope/common/error.h>
#include <pcl_grasp_envelope/common/pose_utils.h>
#include <pcl_grasp_envelope/io/pose_io.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

namespace
{

// Strips a `#` comment and surrounding white space; true when something is left.
bool
contentOf (std::string& line)
{
  const auto hash = line.find ('#');
  if (hash != std::string::npos)
    line.erase (hash);
  const auto first = line.find_first_not_of (" \t\r\n");
  if (first == std::string::npos)
    return false;
  line = line.substr (first, line.find_last_not_of (" \t\r\n") - first + 1);
  return true;
}

// Parses all white-space separated numbers of a line; false on anything that is not a number.
bool
parseNumbers (const std::string& line, std::vector<double>& values)
{
  values.clear ();
  std::istringstream in (line);
  std::string token;
  while (in >> token)
  {
    char* end = nullptr;
    const double x = std::strtod (token.c_str (), &end);
    if (end == token.c_str () || *end != '\0')
      return false;
    values.push_back (x);
  }
  return true;
}

} // namespace

bool
pcl::readTUMPoses (const std::string& path, std::vector<StampedPose>& poses, std::string* error)
{
  const char* where = "pcl::readTUMPoses";
  poses.clear ();
  if (std::filesystem::is_directory (path))
    return grasp_envelope::reportError (where, path + " is a directory, not a TUM pose file", error);
  std::ifstream in (path);
  if (!in)
    return grasp_envelope::reportError (where, "cannot open the TUM pose file " + path, error);
  std::string line;
  std::vector<double> values;
  for (std::size_t line_number = 1; std::getline (in, line); ++line_number)
  {
    if (!contentOf (line))
      continue;
    const std::string location = path + ":" + std::to_string (line_number);
    if (!parseNumbers (line, values))
      return grasp_envelope::reportError (where, location + ": not a number in '" + line + "'", error);
    if (values.size () != 8)
      return grasp_envelope::reportError (where,
                                          location
                                            + ": expected 8 values (timestamp tx ty tz qx qy qz qw), found "
                                            + std::to_string (values.size ()),
                                          error);
    std::array<float, 7> v;
    for (int k = 0; k < 7; ++k)
      v[k] = static_cast<float> (values[k + 1]);
    StampedPose pose;
    pose.timestamp = values[0];
    std::string reason;
    if (!std::isfinite (pose.timestamp))
      return grasp_envelope::reportError (where, location + ": the timestamp is not finite", error);
    if (!pcl::poseFromVector (v, pose.camera_to_map, &reason))
      return grasp_envelope::reportError (where, location + ": " + reason, error);
    poses.push_back (pose);
  }
  if (in.bad ())
    return grasp_envelope::reportError (where, "read error in " + path, error);
  return true;
}

bool
pcl::writeTUMPoses (const std::string& path, const std::vector<StampedPose>& poses, std::string* error)
{
  const char* where = "pcl::writeTUMPoses";
  std::ostringstream out;
  out << "# timestamp tx ty tz qx qy qz qw (camera-to-map, metres)\n";
  for (std::size_t i = 0; i < poses.size (); ++i)
  {
    std::string reason;
    if (!pcl::isRigidTransform (poses[i].camera_to_map, 1e-3f, &reason))
      return grasp_envelope::reportError (where, "pose " + std::to_string (i) + " is not rigid: " + reason,
                                          error);
    const auto v = pcl::poseToVector (poses[i].camera_to_map);
    out << std::fixed << std::setprecision (6) << poses[i].timestamp << std::defaultfloat
        << std::setprecision (9);
    for (float x : v)
      out << ' ' << x;
    out << '\n';
  }
  // Through a temporary file: a failed write leaves an existing trajectory as it was.
  std::string why;
  if (!grasp_envelope::writeFileAtomically (path, out.str (), &why))
    return grasp_envelope::reportError (where, "cannot write the TUM pose file " + path + ": " + why, error);
  return true;
}

bool
pcl::readPoseMatrixFile (const std::string& path, Eigen::Isometry3f& camera_to_map, std::string* error)
{
  return readPoseMatrixFile (path, camera_to_map, 1e-3f, error);
}

bool
pcl::readPoseMatrixFile (const std::string& path, Eigen::Isometry3f& camera_to_map, float tolerance,
                         std::string* error)
{
  const char* where = "pcl::readPoseMatrixFile";
  if (std::filesystem::is_directory (path))
    return grasp_envelope::reportError (where, path + " is a directory, not a pose matrix file", error);
  std::ifstream in (path);
  if (!in)
    return grasp_envelope::reportError (where, "cannot open the pose matrix file " + path, error);
  Eigen::Matrix4f m;
  int row = 0;
  std::string line;
  std::vector<double> values;
  for (std::size_t line_number = 1; std::getline (in, line); ++line_number)
  {
    if (!contentOf (line))
      continue;
    const std::string location = path + ":" + std::to_string (line_number);
    if (row == 4)
      return grasp_envelope::reportError (where, location + ": more than 4 rows in a 4 x 4 pose matrix",
                                          error);
    if (!parseNumbers (line, values))
      return grasp_envelope::reportError (where, location + ": not a number in '" + line + "'", error);
    if (values.size () != 4)
      return grasp_envelope::reportError (where,
                                          location
                                            + ": expected 4 values in a row of the 4 x 4 pose matrix, found "
                                            + std::to_string (values.size ()),
                                          error);
    for (int c = 0; c < 4; ++c)
      m (row, c) = static_cast<float> (values[c]);
    ++row;
  }
  if (in.bad ())
    return grasp_envelope::reportError (where, "read error in " + path, error);
  if (row != 4)
    return grasp_envelope::reportError (
      where, path + ": expected 4 rows of a 4 x 4 pose matrix, found " + std::to_string (row), error);
  std::string reason;
  if (!pcl::isRigidTransform (m, tolerance, &reason))
    return grasp_envelope::reportError (where, path + ": the pose is not rigid: " + reason, error);
  camera_to_map.matrix () = m;
  camera_to_map.makeAffine ();
  return true;
}

bool
pcl::writePoseMatrixFile (const std::string& path, const Eigen::Isometry3f& camera_to_map, std::string* error)
{
  const char* where = "pcl::writePoseMatrixFile";
  std::string reason;
  if (!pcl::isRigidTransform (camera_to_map, 1e-3f, &reason))
    return grasp_envelope::reportError (where, "the pose is not rigid: " + reason, error);
  std::ofstream file (path);
  if (!file)
    return grasp_envelope::reportError (where, "cannot write the pose matrix file " + path, error);
  file << std::setprecision (9);
  const Eigen::Matrix4f m = camera_to_map.matrix ();
  for (int r = 0; r < 4; ++r)
    file << m (r, 0) << ' ' << m (r, 1) << ' ' << m (r, 2) << ' ' << m (r, 3) << '\n';
  file.close ();
  if (!file)
    return grasp_envelope::reportError (where, "write error on " + path, error);
  return true;
}
