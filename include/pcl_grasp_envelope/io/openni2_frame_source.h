#pragma once

#include <pcl_grasp_envelope/io/frame_source.h>

#include <cstddef>
#include <memory>
#include <string>

namespace pcl
{

/** \brief A live OpenNI2 device (the Asus Xtion) through pcl::io::OpenNI2Grabber: grabs
 * \a num_frames point clouds (XYZRGBA, registered depth) from a static camera.
 *
 * open() fails with a clear message (instead of an exception) when no device is connected or
 * the URI names none. */
class OpenNI2Source : public FrameSource
{
public:
  /** \param device_uri "" for the first device, "#N" for the N-th, or an OpenNI2 URI.
   * \param num_frames frames to grab (≥ 1). \param timeout_s give up when a frame takes longer. */
  explicit OpenNI2Source (const std::string& device_uri = "", std::size_t num_frames = 10,
                          double timeout_s = 5.0);
  ~OpenNI2Source () override;

  bool open () override;
  bool next (SensorFrame& frame) override;
  std::size_t size () const override { return num_frames_; }
  bool hasPoses () const override { return false; }
  std::string describe () const override;

private:
  struct Impl;
  std::string device_uri_;
  std::size_t num_frames_;
  double timeout_s_;
  std::size_t position_ = 0;
  std::unique_ptr<Impl> impl_;
};

} // namespace pcl
