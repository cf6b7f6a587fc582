// libFuzzer target: the depth-PNG path of the frame readers, readDepthPNG() (16-bit grey PNG)
// then depthImageToCloud() as SequenceFrameSource does.
#include <pcl_grasp_envelope/io/depth_image.h>

#include <pcl/point_types.h>

#include "fuzz_input.h"

extern "C" int
LLVMFuzzerTestOneInput (const std::uint8_t* data, std::size_t size)
{
  const std::string path = pcl_ge_fuzz::writeInput ("depth.png", data, size);
  pcl::RawDepthImage image;
  std::string error;
  if (!pcl::readDepthPNG (path, image, &error))
    return 0;
  pcl::CameraIntrinsics k = pcl::CameraIntrinsics::primeSenseDefault ();
  k.width = image.width;
  k.height = image.height;
  k.cx = image.width / 2.f;
  k.cy = image.height / 2.f;
  pcl::PointCloud<pcl::PointXYZ> cloud;
  pcl::depthImageToCloud (image, k, 0.001f, cloud, &error);
  return 0;
}
