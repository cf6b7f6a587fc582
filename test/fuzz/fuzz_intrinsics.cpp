// libFuzzer target: the intrinsics readers, readIntrinsicsMatrixFile() (a 3 × 3 K file with an
// optional size line) and parseIntrinsics() ("fx fy cx cy width height" or a preset name), on
// the same bytes; intrinsics that read are fitted to an image size.
#include <pcl_grasp_envelope/io/frame_source.h>
#include <pcl_grasp_envelope/io/intrinsics_io.h>

#include "fuzz_input.h"

extern "C" int
LLVMFuzzerTestOneInput (const std::uint8_t* data, std::size_t size)
{
  const std::string path = pcl_ge_fuzz::writeInput ("intrinsics.txt", data, size);
  pcl::CameraIntrinsics k;
  std::string error;
  if (pcl::readIntrinsicsMatrixFile (path, k, &error))
    pcl::fitIntrinsicsToImage (k, 640, 480, &error);
  pcl::CameraIntrinsics p;
  if (pcl::parseIntrinsics (std::string (reinterpret_cast<const char*> (data), size), p, &error))
    pcl::fitIntrinsicsToImage (p, 320, 240, &error);
  return 0;
}
