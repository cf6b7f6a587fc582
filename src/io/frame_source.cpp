#include <pcl_grasp_envelope/common/error.h>
#include <pcl_grasp_envelope/io/frame_source.h>

#include <pcl/console/print.h>
#include <pcl/exceptions.h>

#include <boost/algorithm/string.hpp>

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <sstream>

// ----------------------------------------------------------------------------- FrameSource

bool
pcl::FrameSource::fail (const char* where, const std::string& message)
{
  return grasp_envelope::reportError (where, message, &last_error_);
}

bool
pcl::FrameSource::keepError (const std::string& message)
{
  last_error_ = message;
  return false;
}

bool
pcl::FrameSource::readBackground (int camera, SensorFrame& frame)
{
  (void)frame;
  return fail ("pcl::FrameSource::readBackground",
               describe () + " has no background frames (camera " + std::to_string (camera) + ")");
}

// --------------------------------------------------------------------- SequenceFrameSource

pcl::FrameSource::Ptr
pcl::SequenceFrameSource::pcdDirectory (const std::string& directory, const std::string& tum_poses,
                                        std::size_t max_frames, std::size_t stride)
{
  std::shared_ptr<SequenceFrameSource> s (new SequenceFrameSource);
  s->directory_ = directory;
  s->tum_poses_ = tum_poses;
  s->sequence_.setMaxFrames (max_frames);
  s->sequence_.setStride (stride);
  return s;
}

pcl::FrameSource::Ptr
pcl::SequenceFrameSource::depthDirectory (const std::string& directory, const CameraIntrinsics& intrinsics,
                                          float depth_scale, const std::string& tum_poses,
                                          std::size_t max_frames, std::size_t stride)
{
  std::shared_ptr<SequenceFrameSource> s (new SequenceFrameSource);
  s->depth_ = true;
  s->directory_ = directory;
  s->tum_poses_ = tum_poses;
  s->intrinsics_ = intrinsics;
  s->has_intrinsics_ = true;
  s->depth_scale_ = depth_scale;
  s->sequence_.setMaxFrames (max_frames);
  s->sequence_.setStride (stride);
  return s;
}

pcl::FrameSource::Ptr
pcl::SequenceFrameSource::depthDirectory (const std::string& directory, float depth_scale,
                                          const std::string& tum_poses, std::size_t max_frames,
                                          std::size_t stride)
{
  std::shared_ptr<SequenceFrameSource> s (new SequenceFrameSource);
  s->depth_ = true;
  s->directory_ = directory;
  s->tum_poses_ = tum_poses;
  s->depth_scale_ = depth_scale;
  s->sequence_.setMaxFrames (max_frames);
  s->sequence_.setStride (stride);
  return s;
}

bool
pcl::SequenceFrameSource::readBackground (int camera, SensorFrame& frame)
{
  last_error_.clear ();
  if (!sequence_.readBackground (camera, frame))
    return keepError (sequence_.getLastError ());
  return true;
}

bool
pcl::SequenceFrameSource::open ()
{
  last_error_.clear ();
  position_ = 0;
  has_labels_ = false;
  const bool ok = !depth_ ? sequence_.openPCDDirectory (directory_, tum_poses_)
                  : has_intrinsics_
                    ? sequence_.openDepthDirectory (directory_, intrinsics_, depth_scale_, tum_poses_)
                    : sequence_.openDepthDirectory (directory_, depth_scale_, tum_poses_);
  if (!ok)
    return keepError (sequence_.getLastError ());
  if (sequence_.size () == 0)
    return fail ("pcl::SequenceFrameSource::open", "no frames in " + directory_);
  if (!depth_)
  {
    // Labels are instance ids when the first frame has any; checking it also fails early on an
    // unreadable first file.
    SensorFrame first;
    if (!sequence_.readFrame (0, first))
      return keepError (sequence_.getLastError ());
    for (const auto& p : *first.cloud)
      if (p.label != 0)
      {
        has_labels_ = true;
        break;
      }
  }
  return true;
}

bool
pcl::SequenceFrameSource::next (SensorFrame& frame)
{
  last_error_.clear ();
  if (position_ >= sequence_.size ())
    return false;
  if (!sequence_.readFrame (position_, frame))
    return keepError (sequence_.getLastError ());
  ++position_;
  return true;
}

std::string
pcl::SequenceFrameSource::describe () const
{
  return std::string (depth_ ? "depth images in " : "PCD files in ") + directory_;
}

// ------------------------------------------------------------------------- parseIntrinsics

bool
pcl::parseIntrinsics (const std::string& text, CameraIntrinsics& intrinsics, std::string* error)
{
  const char* where = "pcl::parseIntrinsics";
  const std::string t = boost::algorithm::trim_copy (text);
  if (boost::algorithm::iequals (t, "primesense") || boost::algorithm::iequals (t, "xtion")
      || boost::algorithm::iequals (t, "kinect"))
  {
    intrinsics = CameraIntrinsics::primeSenseDefault ();
    return true;
  }
  std::vector<std::string> parts;
  boost::algorithm::split (parts, t, boost::algorithm::is_any_of (" ,"), boost::algorithm::token_compress_on);
  if (parts.size () != 6)
    return grasp_envelope::reportError (where,
                                        "intrinsics '" + text
                                          + "': expected 6 numbers \"fx fy cx cy width height\" or "
                                            "'primesense', got "
                                          + std::to_string (parts.size ()) + " fields",
                                        error);
  double v[6];
  for (int i = 0; i < 6; ++i)
  {
    std::size_t used = 0;
    try
    {
      v[i] = std::stod (parts[i], &used);
    }
    catch (...)
    {
      used = 0;
    }
    if (used != parts[i].size () || !std::isfinite (v[i]))
      return grasp_envelope::reportError (
        where, "intrinsics '" + text + "': '" + parts[i] + "' is not a number", error);
  }
  if (v[4] != std::floor (v[4]) || v[5] != std::floor (v[5]))
    return grasp_envelope::reportError (
      where, "intrinsics '" + text + "': width and height must be whole pixels", error);
  // checked before the conversion to int, which is undefined beyond its range
  constexpr double kMaxSide = 1e6; // pixels, as readIntrinsicsMatrixFile()
  if (v[4] < 1 || v[5] < 1 || v[4] > kMaxSide || v[5] > kMaxSide)
    return grasp_envelope::reportError (where,
                                        "intrinsics '" + text + "': width and height must be between 1 and "
                                          + std::to_string (static_cast<int> (kMaxSide)) + " pixels",
                                        error);
  CameraIntrinsics k (static_cast<float> (v[0]), static_cast<float> (v[1]), static_cast<float> (v[2]),
                      static_cast<float> (v[3]), static_cast<int> (v[4]), static_cast<int> (v[5]));
  std::string reason;
  if (!k.isValid (&reason))
    return grasp_envelope::reportError (where, "intrinsics '" + text + "': " + reason, error);
  intrinsics = k;
  return true;
}
