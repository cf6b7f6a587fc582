#include <pcl_grasp_envelope/common/error.h>
#include <pcl_grasp_envelope/common/pose_utils.h>
#include <pcl_grasp_envelope/io/depth_image.h>
#include <pcl_grasp_envelope/io/frame_sequence.h>
#include <pcl_grasp_envelope/io/impl/depth_image.hpp>

#include <pcl/common/io.h>
#include <pcl/console/print.h>
#include <pcl/conversions.h>
#include <pcl/io/pcd_io.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <system_error>

namespace fs = std::filesystem;

namespace
{

bool
endsWith (const std::string& s, const std::string& suffix)
{
  return s.size () >= suffix.size () && s.compare (s.size () - suffix.size (), suffix.size (), suffix) == 0;
}

// `X.depth.png`, `X.png` and `X.pcd` have their pose in `X.pose.txt`.
std::string
poseFileFor (const std::string& frame_path)
{
  std::string stem = frame_path;
  for (const char* suffix : {".depth.png", ".png", ".pcd"})
    if (endsWith (stem, suffix))
    {
      stem.erase (stem.size () - std::strlen (suffix));
      break;
    }
  return stem + ".pose.txt";
}

// Seconds since 1970 from a PCL grabber name `frame_YYYYMMDDTHHMMSS.ffffff.pcd`; NaN otherwise.
double
grabberTimestamp (const std::string& path)
{
  const std::string name = fs::path (path).filename ().string ();
  const auto pos = name.find ('T');
  if (pos == std::string::npos || pos < 8 || pos + 7 > name.size ())
    return std::nan ("");
  const std::string date = name.substr (pos - 8, 8), time = name.substr (pos + 1, 6);
  if (!std::all_of (date.begin (), date.end (), ::isdigit)
      || !std::all_of (time.begin (), time.end (), ::isdigit))
    return std::nan ("");
  std::tm tm{};
  tm.tm_year = std::stoi (date.substr (0, 4)) - 1900;
  tm.tm_mon = std::stoi (date.substr (4, 2)) - 1;
  tm.tm_mday = std::stoi (date.substr (6, 2));
  tm.tm_hour = std::stoi (time.substr (0, 2));
  tm.tm_min = std::stoi (time.substr (2, 2));
  tm.tm_sec = std::stoi (time.substr (4, 2));
  double fraction = 0.0;
  if (pos + 7 < name.size () && name[pos + 7] == '.')
  {
    std::size_t end = pos + 8;
    while (end < name.size () && std::isdigit (static_cast<unsigned char> (name[end])))
      ++end;
    if (end > pos + 8)
      fraction = std::stod ("0." + name.substr (pos + 8, end - pos - 8));
  }
  return static_cast<double> (timegm (&tm)) + fraction;
}

bool
hasField (const pcl::PCLPointCloud2& blob, const std::string& name)
{
  return std::any_of (blob.fields.begin (), blob.fields.end (),
                      [&] (const pcl::PCLPointField& f) { return f.name == name; });
}

} // namespace

bool
pcl::listFilesWithSuffix (const std::string& directory, const std::string& suffix,
                          std::vector<std::string>& files, std::string* error)
{
  const char* where = "pcl::listFilesWithSuffix";
  files.clear ();
  std::error_code ec;
  if (!fs::exists (directory, ec))
    return grasp_envelope::reportError (where, "the directory " + directory + " does not exist", error);
  if (!fs::is_directory (directory, ec))
    return grasp_envelope::reportError (where, directory + " is not a directory", error);
  fs::directory_iterator it (directory, ec), end;
  if (ec)
    return grasp_envelope::reportError (
      where, "cannot read the directory " + directory + ": " + ec.message (), error);
  for (; it != end; it.increment (ec))
  {
    if (ec)
      return grasp_envelope::reportError (
        where, "cannot read the directory " + directory + ": " + ec.message (), error);
    const std::string name = it->path ().filename ().string ();
    if (endsWith (name, suffix) && !it->is_directory (ec))
      files.push_back (it->path ().string ());
  }
  std::sort (files.begin (), files.end ());
  return true;
}

bool
pcl::FrameSequence::fail (const char* where, const std::string& message)
{
  return grasp_envelope::reportError (where, message, &last_error_);
}

bool
pcl::FrameSequence::keepError (const std::string& message)
{
  // The callee (a file reader) has logged it already: logged once, kept for getLastError().
  last_error_ = message;
  return false;
}

std::size_t
pcl::FrameSequence::size () const
{
  const std::size_t n = (files_.size () + stride_ - 1) / stride_;
  return max_frames_ > 0 ? std::min (n, max_frames_) : n;
}

bool
pcl::FrameSequence::openCommon (const char* where, const std::string& directory, Kind kind,
                                const std::string& tum_poses)
{
  kind_ = Kind::NONE;
  files_.clear ();
  poses_.clear ();
  pose_source_ = PoseSource::NONE;
  std::string why;
  if (kind == Kind::PCD)
  {
    if (!listFilesWithSuffix (directory, ".pcd", files_, &why))
      return keepError (why);
    if (files_.empty ())
      return fail (where, "no frames: no *.pcd files in " + directory);
  }
  else
  {
    if (!listFilesWithSuffix (directory, ".depth.png", files_, &why))
      return keepError (why);
    if (files_.empty () && !listFilesWithSuffix (directory, ".png", files_, &why))
      return keepError (why);
    if (files_.empty ())
      return fail (where, "no frames: no *.depth.png or *.png files in " + directory);
  }

  if (!tum_poses.empty ())
  {
    if (!readTUMPoses (tum_poses, poses_, &why))
      return keepError (why);
    if (poses_.size () < files_.size ())
      return fail (where, "the pose file " + tum_poses + " has " + std::to_string (poses_.size ())
                            + " poses for " + std::to_string (files_.size ()) + " frames in " + directory
                            + " (one line per frame needed)");
    if (poses_.size () > files_.size ())
      PCL_WARN ("[%s] the pose file %s has %zu poses for %zu frames; the extra ones are ignored\n", where,
                tum_poses.c_str (), poses_.size (), files_.size ());
    poses_.resize (files_.size ());
    pose_source_ = PoseSource::TUM_FILE;
  }
  else
  {
    std::size_t with_pose = 0;
    std::string first_missing;
    for (const auto& f : files_)
    {
      if (fs::exists (poseFileFor (f)))
        ++with_pose;
      else if (first_missing.empty ())
        first_missing = poseFileFor (f);
    }
    if (with_pose > 0 && with_pose < files_.size ())
      return fail (where, "only " + std::to_string (with_pose) + " of " + std::to_string (files_.size ())
                            + " frames in " + directory + " have a pose file; missing e.g. " + first_missing);
    if (with_pose == files_.size ())
    {
      poses_.resize (files_.size ());
      for (std::size_t i = 0; i < files_.size (); ++i)
      {
        if (!readPoseMatrixFile (poseFileFor (files_[i]), poses_[i].camera_to_map, &why))
          return keepError (why);
        poses_[i].timestamp = static_cast<double> (i);
      }
      pose_source_ = PoseSource::PER_FRAME_MATRIX;
    }
  }
  kind_ = kind;
  return true;
}

bool
pcl::FrameSequence::openPCDDirectory (const std::string& directory, const std::string& tum_poses)
{
  const char* where = "pcl::FrameSequence::openPCDDirectory";
  last_error_.clear ();
  std::string why;
  if (has_pcd_intrinsics_ && !pcd_intrinsics_.isValid (&why))
    return fail (where, "invalid intrinsics: " + why);
  return openCommon (where, directory, Kind::PCD, tum_poses);
}

bool
pcl::FrameSequence::openDepthDirectory (const std::string& directory, const CameraIntrinsics& intrinsics,
                                        float depth_scale, const std::string& tum_poses)
{
  const char* where = "pcl::FrameSequence::openDepthDirectory";
  last_error_.clear ();
  std::string why;
  if (!intrinsics.isValid (&why))
    return fail (where, "invalid intrinsics: " + why);
  if (!(depth_scale > 0.f) || !std::isfinite (depth_scale))
    return fail (where, "the depth scale must be positive (depth units per metre), got "
                          + std::to_string (depth_scale));
  depth_intrinsics_ = intrinsics;
  depth_scale_ = depth_scale;
  if (!openCommon (where, directory, Kind::DEPTH_PNG, tum_poses))
    return false;
  // Fail early, before a long run, when the images do not fit the intrinsics.
  RawDepthImage first;
  if (!readDepthPNG (files_.front (), first, &why))
  {
    kind_ = Kind::NONE;
    return keepError (why);
  }
  if (!intrinsics.matchesSize (first.width, first.height))
  {
    kind_ = Kind::NONE;
    return fail (where, "the depth image " + files_.front () + " is " + std::to_string (first.width) + " x "
                          + std::to_string (first.height) + " but the intrinsics are for "
                          + std::to_string (intrinsics.width) + " x " + std::to_string (intrinsics.height));
  }
  return true;
}

bool
pcl::FrameSequence::readFrame (std::size_t i, SensorFrame& frame)
{
  const char* where = "pcl::FrameSequence::readFrame";
  last_error_.clear ();
  if (kind_ == Kind::NONE)
    return fail (where, "no sequence is open");
  if (i >= size ())
    return fail (where, "frame " + std::to_string (i) + " is out of range (" + std::to_string (size ())
                          + " frames)");
  const std::size_t file_index = fileIndex (i);
  const std::string& path = files_[file_index];
  SensorFrame result;
  result.index = i;
  result.file_index = file_index;
  result.source_path = path;
  result.cloud.reset (new SensorFrame::Cloud);
  std::string why;

  if (kind_ == Kind::PCD)
  {
    pcl::PCLPointCloud2 blob;
    pcl::PCDReader reader;
    if (reader.read (path, blob) < 0)
      return fail (where, "cannot read the PCD file " + path + " (missing, truncated or corrupt)");
    if (!hasField (blob, "x") || !hasField (blob, "y") || !hasField (blob, "z"))
      return fail (where, "the PCD file " + path + " has no x y z fields");
    if (blob.height < 2)
      return fail (where, "the PCD file " + path + " is not an organized cloud (height "
                            + std::to_string (blob.height) + "); frames must be organized");
    const bool has_rgb = hasField (blob, "rgb") || hasField (blob, "rgba");
    const bool has_label = hasField (blob, "label");
    SensorFrame::Cloud& cloud = *result.cloud;
    // Convert through the matching point type, so missing fields get defaults without PCL's
    // per-field "failed to find match" warnings.
    if (has_rgb && has_label)
      pcl::fromPCLPointCloud2 (blob, cloud);
    else if (has_rgb)
    {
      pcl::PointCloud<pcl::PointXYZRGBA> tmp;
      pcl::fromPCLPointCloud2 (blob, tmp);
      pcl::copyPointCloud (tmp, cloud);
    }
    else if (has_label)
    {
      pcl::PointCloud<pcl::PointXYZL> tmp;
      pcl::fromPCLPointCloud2 (blob, tmp);
      pcl::copyPointCloud (tmp, cloud);
    }
    else
    {
      pcl::PointCloud<pcl::PointXYZ> tmp;
      pcl::fromPCLPointCloud2 (blob, tmp);
      pcl::copyPointCloud (tmp, cloud);
    }
    if (!has_label)
      for (auto& p : cloud)
        p.label = 0;
    if (has_pcd_intrinsics_)
    {
      if (!pcd_intrinsics_.matchesSize (static_cast<int> (cloud.width), static_cast<int> (cloud.height)))
        return fail (where, "the cloud " + path + " is " + std::to_string (cloud.width) + " x "
                              + std::to_string (cloud.height) + " but the intrinsics are for "
                              + std::to_string (pcd_intrinsics_.width) + " x "
                              + std::to_string (pcd_intrinsics_.height));
      result.intrinsics = pcd_intrinsics_;
    }
    else
    {
      if (!estimateIntrinsicsFromOrganizedCloud (cloud, result.intrinsics, &why))
        return fail (where, "cannot estimate intrinsics from " + path + ": " + why);
      result.intrinsics_estimated = true;
    }
  }
  else
  {
    RawDepthImage image;
    if (!readDepthPNG (path, image, &why))
      return keepError (why);
    if (!grasp_envelope::detail::depthImageToCloud (image, depth_intrinsics_, depth_scale_, *result.cloud,
                                                    max_depth_, why))
      return fail (where, path + ": " + why);
    // No registered color: mid grey, so viewers show the geometry.
    for (auto& p : *result.cloud)
    {
      p.r = p.g = p.b = 128;
      p.a = 255;
      p.label = 0;
    }
    result.intrinsics = depth_intrinsics_;
  }

  if (pose_source_ != PoseSource::NONE)
  {
    result.has_pose = true;
    result.camera_to_map = poses_[file_index].camera_to_map;
  }
  if (pose_source_ == PoseSource::TUM_FILE)
    result.timestamp = poses_[file_index].timestamp;
  else
  {
    const double t = grabberTimestamp (path);
    result.timestamp = std::isfinite (t) ? t : static_cast<double> (file_index);
  }
  frame = std::move (result);
  return true;
}
