#include <pcl_grasp_envelope/io/openni2_frame_source.h>

#include <pcl/exceptions.h>
#include <pcl/io/openni2_grabber.h>

#include <chrono>
#include <condition_variable>
#include <functional>
#include <mutex>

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

pcl::OpenNI2Source::OpenNI2Source (const std::string& device_uri, std::size_t num_frames, double timeout_s) :
  device_uri_ (device_uri), num_frames_ (num_frames), timeout_s_ (timeout_s)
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
    return fail ("pcl::OpenNI2Source::open", "OpenNI2: the number of frames must be at least 1");
  impl_.reset (new Impl);
  const std::string device
    = device_uri_.empty () ? "the first OpenNI2 device" : "OpenNI2 device '" + device_uri_ + "'";
  try
  {
    impl_->grabber.reset (new pcl::io::OpenNI2Grabber (device_uri_));
    Impl* impl = impl_.get ();
    std::function<void (const pcl::PointCloud<pcl::PointXYZRGBA>::ConstPtr&)> callback
      = [impl] (const pcl::PointCloud<pcl::PointXYZRGBA>::ConstPtr& cloud)
    {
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
    return fail ("pcl::OpenNI2Source::open",
                 "cannot open " + device + ": " + e.detailedMessage ()
                   + " (is the sensor connected and its OpenNI2 driver installed?)");
  }
  catch (const std::exception& e)
  {
    impl_.reset ();
    return fail ("pcl::OpenNI2Source::open", "cannot open " + device + ": " + e.what ());
  }
  return true;
}

bool
pcl::OpenNI2Source::next (SensorFrame& frame)
{
  last_error_.clear ();
  if (!impl_)
    return fail ("pcl::OpenNI2Source::next", "OpenNI2: the source is not open");
  if (position_ >= num_frames_)
    return false;
  pcl::PointCloud<pcl::PointXYZRGBA>::ConstPtr cloud;
  {
    std::unique_lock<std::mutex> lock (impl_->mutex);
    const bool got = impl_->arrived.wait_for (lock, std::chrono::duration<double> (timeout_s_),
                                              [this] { return impl_->received > impl_->consumed; });
    if (!got)
      return fail ("pcl::OpenNI2Source::next",
                   "OpenNI2: no frame arrived within " + std::to_string (timeout_s_) + " s");
    cloud = impl_->latest;
    impl_->consumed = impl_->received;
  }
  SensorFrame f;
  f.cloud.reset (new SensorFrame::Cloud);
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
    return fail ("pcl::OpenNI2Source::next", "OpenNI2: cannot estimate the intrinsics of frame "
                                               + std::to_string (position_) + ": " + why);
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
