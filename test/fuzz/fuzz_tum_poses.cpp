// libFuzzer target: readTUMPoses() on a TUM trajectory file ("t tx ty tz qx qy qz qw" lines).
#include <pcl_grasp_envelope/io/pose_io.h>

#include "fuzz_input.h"

extern "C" int
LLVMFuzzerTestOneInput (const std::uint8_t* data, std::size_t size)
{
  const std::string path = pcl_ge_fuzz::writeInput ("poses.txt", data, size);
  std::vector<pcl::StampedPose> poses;
  std::string error;
  pcl::readTUMPoses (path, poses, &error);
  return 0;
}
