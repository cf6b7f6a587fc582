#include <pcl_grasp_envelope/frame_source.h>

#include <pcl/console/print.h>
#include <pcl/exceptions.h>
#include <pcl/io/openni2_grabber.h>

#include <boost/algorithm/string.hpp>

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <sstream>

// ----------------------------------------------------------------------------- FrameSource

bool
pcl::FrameSource::fail (const std::string& reason)
{
  last_error_ = reason;
  return false;
}

// -------------------------------------------------------------------- SimulatorFrameSource

bool
pcl::SimulatorFrameSource::open ()
{
  last_error_.clear ();
  scene_.reset (new SimulatedScene);
  if (!simulator_.compute (*scene_))
  {
    scene_.reset ();
    return fail ("simulator: " + simulator_.getLastError ());
  }
  frames_ = toFrames (*scene_);
  position_ = 0;
  if (frames_.empty ())
    return fail ("simulator: the scene has no frames");
  return true;
}

bool
pcl::SimulatorFrameSource::next (Frame& frame)
{
  if (position_ >= frames_.size ())
    return false;
  frame = frames_[position_++];
  return true;
}

std::string
pcl::SimulatorFrameSource::describe () const
{
  std::ostringstream s;
  s << "simulator (" << (simulator_.getSceneKind () == SimulatedSceneKind::SHELF ? "shelf" : "table") << ", seed "
    << simulator_.getSeed () << ", " << simulator_.getNumObjects () << " objects, target "
    << toString (simulator_.getTargetKind ()) << ")";
  return s.str ();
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
                                          float depth_scale, const std::string& tum_poses, std::size_t max_frames,
                                          std::size_t stride)
{
  std::shared_ptr<SequenceFrameSource> s (new SequenceFrameSource);
  s->depth_ = true;
  s->directory_ = directory;
  s->tum_poses_ = tum_poses;
  s->intrinsics_ = intrinsics;
  s->depth_scale_ = depth_scale;
  s->sequence_.setMaxFrames (max_frames);
  s->sequence_.setStride (stride);
  return s;
}

bool
pcl::SequenceFrameSource::open ()
{
  last_error_.clear ();
  position_ = 0;
  has_labels_ = false;
  const bool ok = depth_ ? sequence_.openDepthDirectory (directory_, intrinsics_, depth_scale_, tum_poses_)
                         : sequence_.openPCDDirectory (directory_, tum_poses_);
  if (!ok)
    return fail (sequence_.getLastError ());
  if (sequence_.size () == 0)
    return fail ("no frames in " + directory_);
  if (!depth_)
  {
    // Labels are instance ids when the first frame has any; checking it also fails early on an
    // unreadable first file.
    Frame first;
    if (!sequence_.readFrame (0, first))
      return fail (sequence_.getLastError ());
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
pcl::SequenceFrameSource::next (Frame& frame)
{
  if (position_ >= sequence_.size ())
    return false;
  if (!sequence_.readFrame (position_, frame))
    return fail (sequence_.getLastError ());
  ++position_;
  return true;
}

std::string
pcl::SequenceFrameSource::describe () const
{
  return std::string (depth_ ? "depth images in " : "PCD files in ") + directory_;
}

// --------------------------------------------------------------------------- OpenNI2Source

struct pcl::OpenNI2Source::Impl
{
  std::unique_ptr<pcl::io::OpenNI2Grabber> grabber;
  std::mutex mutex;
  std::condition_variable arrived;
  pcl::PointCloud<pcl::PointXYZRGBA>::ConstPtr latest;
  std::uint64_t received = 0;
  std::uint64_t consumed = 0;
};

pcl::OpenNI2Source::OpenNI2Source (const std::string& device_uri, std::size_t num_frames, double timeout_s)
  : device_uri_ (device_uri), num_frames_ (num_frames), timeout_s_ (timeout_s)
{
}

pcl::OpenNI2Source::~OpenNI2Source ()
{
  if (impl_ && impl_->grabber)
  {
    try
    {
      impl_->grabber->stop ();
    }
    catch (...)
    {
    }
  }
}

bool
pcl::OpenNI2Source::open ()
{
  last_error_.clear ();
  position_ = 0;
  if (num_frames_ == 0)
    return fail ("OpenNI2: the number of frames must be at least 1");
  impl_.reset (new Impl);
  const std::string device = device_uri_.empty () ? "the first OpenNI2 device" : "OpenNI2 device '" + device_uri_ + "'";
  try
  {
    impl_->grabber.reset (new pcl::io::OpenNI2Grabber (device_uri_));
    Impl* impl = impl_.get ();
    std::function<void (const pcl::PointCloud<pcl::PointXYZRGBA>::ConstPtr&)> callback =
        [impl] (const pcl::PointCloud<pcl::PointXYZRGBA>::ConstPtr& cloud) {
          std::lock_guard<std::mutex> lock (impl->mutex);
          impl->latest = cloud;
          ++impl->received;
          impl->arrived.notify_all ();
        };
    impl_->grabber->registerCallback (callback);
    impl_->grabber->start ();
  }
  catch (const pcl::PCLException& e)
  {
    impl_.reset ();
    return fail ("cannot open " + device + ": " + e.detailedMessage () +
                 " (is the sensor connected and its OpenNI2 driver installed?)");
  }
  catch (const std::exception& e)
  {
    impl_.reset ();
    return fail ("cannot open " + device + ": " + e.what ());
  }
  return true;
}

bool
pcl::OpenNI2Source::next (Frame& frame)
{
  if (!impl_)
    return fail ("OpenNI2: the source is not open");
  if (position_ >= num_frames_)
    return false;
  pcl::PointCloud<pcl::PointXYZRGBA>::ConstPtr cloud;
  {
    std::unique_lock<std::mutex> lock (impl_->mutex);
    const bool got = impl_->arrived.wait_for (lock, std::chrono::duration<double> (timeout_s_),
                                              [this] { return impl_->received > impl_->consumed; });
    if (!got)
      return fail ("OpenNI2: no frame arrived within " + std::to_string (timeout_s_) + " s");
    cloud = impl_->latest;
    impl_->consumed = impl_->received;
  }
  Frame f;
  f.cloud.reset (new Frame::Cloud);
  f.cloud->width = cloud->width;
  f.cloud->height = cloud->height;
  f.cloud->is_dense = cloud->is_dense;
  f.cloud->resize (cloud->size ());
  for (std::size_t i = 0; i < cloud->size (); ++i)
  {
    const auto& s = (*cloud)[i];
    auto& d = (*f.cloud)[i];
    d.x = s.x;
    d.y = s.y;
    d.z = s.z;
    d.rgba = s.rgba;
    d.label = 0;
  }
  std::string why;
  if (!estimateIntrinsicsFromOrganizedCloud (*f.cloud, f.intrinsics, &why))
    return fail ("OpenNI2: cannot estimate the intrinsics of frame " + std::to_string (position_) + ": " + why);
  f.intrinsics_estimated = true;
  f.has_pose = false;
  f.index = f.file_index = position_;
  f.timestamp = static_cast<double> (cloud->header.stamp) * 1e-6;
  f.source_path = "openni2:" + (device_uri_.empty () ? std::string ("default") : device_uri_);
  ++position_;
  frame = std::move (f);
  return true;
}

std::string
pcl::OpenNI2Source::describe () const
{
  return "OpenNI2 " + (device_uri_.empty () ? std::string ("(first device)") : device_uri_);
}

// ------------------------------------------------------------------------- parseIntrinsics

bool
pcl::parseIntrinsics (const std::string& text, CameraIntrinsics& intrinsics, std::string* why)
{
  const std::string t = boost::algorithm::trim_copy (text);
  if (boost::algorithm::iequals (t, "primesense") || boost::algorithm::iequals (t, "xtion") ||
      boost::algorithm::iequals (t, "kinect"))
  {
    intrinsics = CameraIntrinsics::primeSenseDefault ();
    return true;
  }
  std::vector<std::string> parts;
  boost::algorithm::split (parts, t, boost::algorithm::is_any_of (" ,"), boost::algorithm::token_compress_on);
  if (parts.size () != 6)
  {
    if (why)
      *why = "intrinsics '" + text + "': expected 6 numbers \"fx fy cx cy width height\" or 'primesense', got " +
             std::to_string (parts.size ()) + " fields";
    return false;
  }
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
    {
      if (why)
        *why = "intrinsics '" + text + "': '" + parts[i] + "' is not a number";
      return false;
    }
  }
  if (v[4] != std::floor (v[4]) || v[5] != std::floor (v[5]))
  {
    if (why)
      *why = "intrinsics '" + text + "': width and height must be whole pixels";
    return false;
  }
  CameraIntrinsics k (static_cast<float> (v[0]), static_cast<float> (v[1]), static_cast<float> (v[2]),
                      static_cast<float> (v[3]), static_cast<int> (v[4]), static_cast<int> (v[5]));
  std::string reason;
  if (!k.isValid (&reason))
  {
    if (why)
      *why = "intrinsics '" + text + "': " + reason;
    return false;
  }
  intrinsics = k;
  return true;
}
