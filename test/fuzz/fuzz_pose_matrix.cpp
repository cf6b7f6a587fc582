// libFuzzer target: readPoseMatrixFile() on a 4 × 4 camera-to-map matrix file (7-Scenes
// frame-XXXXXX.pose.txt), with the default and with a loose rotation tolerance.
#include <pcl_grasp_envelope/io/pose_io.h>

#include "fuzz_input.h"

extern "C" int
LLVMFuzzerTestOneInput (const std::uint8_t* data, std::size_t size)
{
  const std::string path = pcl_ge_fuzz::writeInput ("frame.pose.txt", data, size);
  Eigen::Isometry3f pose;
  std::string error;
  pcl::readPoseMatrixFile (path, pose, &error);
  pcl::readPoseMatrixFile (path, pose, 0.5f, &error);
  return 0;
}
