#include <pcl_grasp_envelope/common/error.h>
#include <pcl_grasp_envelope/common/pose_utils.h>
#include <pcl_grasp_envelope/io/depth_image.h>
#include <pcl_grasp_envelope/io/frame_sequence.h>
#include <pcl_grasp_envelope/io/impl/depth_image.hpp>
#include <pcl_grasp_envelope/io/intrinsics_io.h>
#include <pcl_grasp_envelope/io/pcd_inspection.h>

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

std::string frameStem (const std::string& frame_path);

// `X.depth.png`, `X.png` and `X.pcd` have their pose in `X.pose.txt`.
std::string
poseFileFor (const std::string& frame_path)
{
  return frameStem (frame_path) + ".pose.txt";
}

// `X` of a frame `X.depth.png`, `X.png` or `X.pcd` (with its directory).
std::string
frameStem (const std::string& frame_path)
{
  std::string stem = frame_path;
  for (const char* suffix : {".depth.png", ".png", ".pcd"})
    if (endsWith (stem, suffix))
    {
      stem.erase (stem.size () - std::strlen (suffix));
      break;
    }
  return stem;
}

// N of a frame `NAME-N.depth.png` (the digits after the last '-'); -1 when there are none.
int
cameraNumber (const std::string& frame_path)
{
  const std::string stem = fs::path (frameStem (frame_path)).filename ().string ();
  const auto dash = stem.rfind ('-');
  if (dash == std::string::npos || dash + 1 >= stem.size () || stem.size () - dash - 1 > 6)
    return -1;
  const std::string digits = stem.substr (dash + 1);
  if (!std::all_of (digits.begin (), digits.end (),
                    [] (char c) { return std::isdigit (static_cast<unsigned char> (c)); }))
    return -1;
  return std::stoi (digits);
}

std::string
cameraFile (const std::string& directory, int camera, const char* what)
{
  return (fs::path (directory) / ("camera-" + std::to_string (camera) + "." + what + ".txt")).string ();
}

bool
isFile (const std::string& path)
{
  std::error_code ec;
  return fs::is_regular_file (path, ec);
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
  cameras_.clear ();
  intrinsics_.clear ();
  backgrounds_.clear ();
  directory_ = directory;
  pose_source_ = PoseSource::NONE;
  std::string why;
  if (kind == Kind::PCD)
  {
    if (!listFilesWithSuffix (directory, ".pcd", files_, &why))
      return keepError (why);
    if (files_.empty ())
      return fail (where, "no frames: no *.pcd files in " + directory);
    if (!frame_prefix_.empty ())
      files_.erase (std::remove_if (files_.begin (), files_.end (),
                                    [&] (const std::string& f) {
                                      return fs::path (f).filename ().string ().rfind (frame_prefix_, 0) != 0;
                                    }),
                    files_.end ());
    if (files_.empty ())
      return fail (where,
                   "no frames: no *.pcd file in " + directory + " starts with '" + frame_prefix_ + "'");
    cameras_.assign (files_.size (), -1);
  }
  else
  {
    if (!listFilesWithSuffix (directory, ".depth.png", files_, &why))
      return keepError (why);
    if (files_.empty () && !listFilesWithSuffix (directory, ".png", files_, &why))
      return keepError (why);
    if (files_.empty ())
      return fail (where, "no frames: no *.depth.png or *.png files in " + directory);
    if (!selectDepthFrames (where, directory))
      return false;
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
    // X.pose.txt beside the frame, else its camera's camera-N.pose.txt.
    std::vector<std::string> pose_files (files_.size ());
    std::size_t with_pose = 0;
    std::string first_missing;
    for (std::size_t i = 0; i < files_.size (); ++i)
    {
      const std::string own = poseFileFor (files_[i]);
      if (isFile (own))
        pose_files[i] = own;
      else if (cameras_[i] >= 0 && isFile (cameraFile (directory, cameras_[i], "pose")))
        pose_files[i] = cameraFile (directory, cameras_[i], "pose");
      if (!pose_files[i].empty ())
        ++with_pose;
      else if (first_missing.empty ())
        first_missing = own;
    }
    if (with_pose > 0 && with_pose < files_.size ())
      return fail (where, "only " + std::to_string (with_pose) + " of " + std::to_string (files_.size ())
                            + " frames in " + directory + " have a pose file; missing e.g. " + first_missing);
    if (with_pose == files_.size ())
    {
      poses_.resize (files_.size ());
      for (std::size_t i = 0; i < files_.size (); ++i)
      {
        if (!readPoseMatrixFile (pose_files[i], poses_[i].camera_to_map, &why))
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
pcl::FrameSequence::selectDepthFrames (const char* where, const std::string& directory)
{
  std::vector<std::string> frames, not_frames;
  std::vector<int> cameras;
  bool rig = false;
  for (const auto& f : files_)
  {
    const std::string name = fs::path (f).filename ().string ();
    const int n = cameraNumber (f);
    if (n >= 0 && name.rfind ("background-", 0) == 0)
    {
      backgrounds_.emplace_back (n, f);
      continue;
    }
    if (!frame_prefix_.empty () && name.rfind (frame_prefix_, 0) != 0)
      continue;
    const bool has_camera
      = n >= 0
        && (isFile (cameraFile (directory, n, "intrinsics")) || isFile (cameraFile (directory, n, "pose")));
    rig = rig || has_camera;
    frames.push_back (f);
    cameras.push_back (has_camera ? n : -1);
  }
  if (rig)
  {
    // A rig's depth images that belong to no camera and have no intrinsics of their own are
    // something else (a height map, a mask), not frames.
    std::vector<std::string> kept;
    std::vector<int> kept_cameras;
    for (std::size_t i = 0; i < frames.size (); ++i)
      if (cameras[i] >= 0 || isFile (frameStem (frames[i]) + ".intrinsics.txt"))
      {
        kept.push_back (frames[i]);
        kept_cameras.push_back (cameras[i]);
      }
      else
        not_frames.push_back (fs::path (frames[i]).filename ().string ());
    frames.swap (kept);
    cameras.swap (kept_cameras);
  }
  if (!not_frames.empty ())
  {
    std::string list;
    for (const auto& n : not_frames)
      list += (list.empty () ? "" : ", ") + n;
    PCL_WARN ("[%s] %s holds camera files (camera-N.*); %zu depth image(s) that belong to no camera are not "
              "frames: %s\n",
              where, directory.c_str (), not_frames.size (), list.c_str ());
  }
  std::sort (backgrounds_.begin (), backgrounds_.end ());
  if (frames.empty ())
    return fail (where,
                 "no frames in " + directory + ": no depth image"
                   + (frame_prefix_.empty () ? std::string () : " starting with '" + frame_prefix_ + "'")
                   + " besides backgrounds (background-N.*)"
                   + (not_frames.empty () ? std::string () : " and images of no camera"));
  files_.swap (frames);
  cameras_.swap (cameras);
  return true;
}

bool
pcl::FrameSequence::resolveIntrinsics (const char* where, const std::string& frame_path, int camera,
                                       IntrinsicsEntry& entry)
{
  std::string why;
  const std::string own = frameStem (frame_path) + ".intrinsics.txt";
  std::string file;
  if (isFile (own))
    file = own;
  else if (camera >= 0 && isFile (cameraFile (directory_, camera, "intrinsics")))
    file = cameraFile (directory_, camera, "intrinsics");
  if (!file.empty ())
  {
    entry.path = file;
    if (!readIntrinsicsMatrixFile (file, entry.intrinsics, &why))
      return keepError (why);
    return true;
  }
  if (has_depth_intrinsics_)
  {
    entry.intrinsics = depth_intrinsics_;
    entry.path.clear ();
    return true;
  }
  return fail (
    where, "the frame " + frame_path + " has no intrinsics: no " + fs::path (own).filename ().string ()
             + " beside it"
             + (camera >= 0 ? ", no camera-" + std::to_string (camera) + ".intrinsics.txt" : std::string ())
             + " and no intrinsics were given");
}

bool
pcl::FrameSequence::readDepthFrame (const char* where, const std::string& path, const IntrinsicsEntry& entry,
                                    SensorFrame& result)
{
  std::string why;
  RawDepthImage image;
  if (!readDepthPNG (path, image, &why))
    return keepError (why);
  CameraIntrinsics k = entry.intrinsics;
  if (entry.path.empty ())
  {
    if (!k.matchesSize (image.width, image.height))
      return fail (where, "the depth image " + path + " is " + std::to_string (image.width) + " x "
                            + std::to_string (image.height) + " but the intrinsics are for "
                            + std::to_string (k.width) + " x " + std::to_string (k.height));
  }
  else if (!fitIntrinsicsToImage (k, image.width, image.height, &why))
    return fail (where,
                 "the intrinsics file " + entry.path + " does not fit the depth image " + path + ": " + why);
  result.cloud.reset (new SensorFrame::Cloud);
  if (!grasp_envelope::detail::depthImageToCloud (image, k, depth_scale_, *result.cloud, max_depth_, why))
    return fail (where, path + ": " + why);
  // No registered color: mid grey, so viewers show the geometry.
  for (auto& p : *result.cloud)
  {
    p.r = p.g = p.b = 128;
    p.a = 255;
    p.label = 0;
  }
  result.intrinsics = k;
  result.intrinsics_path = entry.path;
  result.source_path = path;
  return true;
}

bool
pcl::FrameSequence::openDepth (const char* where, const std::string& directory,
                               const CameraIntrinsics* intrinsics, float depth_scale,
                               const std::string& tum_poses)
{
  last_error_.clear ();
  kind_ = Kind::NONE;
  std::string why;
  if (intrinsics && !intrinsics->isValid (&why))
    return fail (where, "invalid intrinsics: " + why);
  if (!(depth_scale > 0.f) || !std::isfinite (depth_scale))
    return fail (where, "the depth scale must be positive (depth units per metre), got "
                          + std::to_string (depth_scale));
  has_depth_intrinsics_ = intrinsics != nullptr;
  depth_intrinsics_ = intrinsics ? *intrinsics : CameraIntrinsics ();
  depth_scale_ = depth_scale;
  if (!openCommon (where, directory, Kind::DEPTH_PNG, tum_poses))
    return false;
  kind_ = Kind::NONE;
  intrinsics_.resize (files_.size ());
  for (std::size_t i = 0; i < files_.size (); ++i)
    if (!resolveIntrinsics (where, files_[i], cameras_[i], intrinsics_[i]))
      return false;
  // Fail early, before a long run, when the images do not fit their intrinsics.
  SensorFrame first;
  if (!readDepthFrame (where, files_.front (), intrinsics_.front (), first))
    return false;
  kind_ = Kind::DEPTH_PNG;
  return true;
}

bool
pcl::FrameSequence::openDepthDirectory (const std::string& directory, const CameraIntrinsics& intrinsics,
                                        float depth_scale, const std::string& tum_poses)
{
  return openDepth ("pcl::FrameSequence::openDepthDirectory", directory, &intrinsics, depth_scale, tum_poses);
}

bool
pcl::FrameSequence::openDepthDirectory (const std::string& directory, float depth_scale,
                                        const std::string& tum_poses)
{
  return openDepth ("pcl::FrameSequence::openDepthDirectory", directory, nullptr, depth_scale, tum_poses);
}

std::size_t
pcl::FrameSequence::numFramesWithIntrinsicsFiles () const
{
  std::size_t n = 0;
  if (kind_ == Kind::DEPTH_PNG)
    for (std::size_t i = 0; i < size (); ++i)
      n += intrinsics_[fileIndex (i)].path.empty () ? 0 : 1;
  return n;
}

std::vector<int>
pcl::FrameSequence::getBackgroundCameras () const
{
  std::vector<int> cameras;
  if (kind_ == Kind::DEPTH_PNG)
    for (const auto& b : backgrounds_)
      cameras.push_back (b.first);
  return cameras;
}

bool
pcl::FrameSequence::hasBackground (int camera) const
{
  const auto cameras = getBackgroundCameras ();
  return std::find (cameras.begin (), cameras.end (), camera) != cameras.end ();
}

bool
pcl::FrameSequence::readBackground (int camera, SensorFrame& frame)
{
  const char* where = "pcl::FrameSequence::readBackground";
  last_error_.clear ();
  if (kind_ != Kind::DEPTH_PNG)
    return fail (where, "no depth directory is open");
  const auto it
    = std::find_if (backgrounds_.begin (), backgrounds_.end (),
                    [camera] (const std::pair<int, std::string>& b) { return b.first == camera; });
  if (it == backgrounds_.end ())
    return fail (where, "camera " + std::to_string (camera) + " has no background image (background-"
                          + std::to_string (camera) + ".depth.png) in " + directory_);
  const std::string& path = it->second;
  IntrinsicsEntry entry;
  if (!resolveIntrinsics (where, path, camera, entry))
    return false;
  SensorFrame result;
  if (!readDepthFrame (where, path, entry, result))
    return false;
  std::string why;
  const std::string own_pose = poseFileFor (path), camera_pose = cameraFile (directory_, camera, "pose");
  const std::string pose_file = isFile (own_pose) ? own_pose : (isFile (camera_pose) ? camera_pose : "");
  if (!pose_file.empty ())
  {
    if (!readPoseMatrixFile (pose_file, result.camera_to_map, &why))
      return keepError (why);
    result.has_pose = true;
  }
  result.camera = camera;
  frame = std::move (result);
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
    // The header and the data checked first: PCL's reader allocates what the header declares and
    // skips or zero-fills malformed ASCII lines and fields of another type.
    PCDFileInfo info;
    if (!readPCDFileInfo (path, info, &why) || !checkPCDFileData (info, 0, &why))
      return fail (where, why);
    for (const char* name : {"x", "y", "z", "label"})
    {
      const int f = info.fieldIndex (name);
      const std::uint8_t wanted = name[0] == 'l' ? pcl::PCLPointField::UINT32 : pcl::PCLPointField::FLOAT32;
      if (f >= 0 && (info.datatypes[f] != wanted || info.counts[f] != 1))
        return fail (where, "the field '" + std::string (name) + "' of " + path + " is "
                              + pcdDatatypeName (info.datatypes[f]) + ", not " + pcdDatatypeName (wanted));
    }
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
    if (!readDepthFrame (where, path, intrinsics_[file_index], result))
      return false;
    result.camera = cameras_[file_index];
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
