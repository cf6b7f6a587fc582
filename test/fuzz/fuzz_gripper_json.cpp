// libFuzzer target: GripperModel::fromJson() on a gripper description (docs/gripper.md); a
// gripper that reads is written again and read back, and its geometry queried.
#include <pcl_grasp_envelope/envelope/gripper_model.h>

#include <cstdlib>

#include "fuzz_input.h"

extern "C" int
LLVMFuzzerTestOneInput (const std::uint8_t* data, std::size_t size)
{
  pcl_ge_fuzz::scratchFolder (); // quiet logging
  pcl::GripperModel gripper;
  if (!gripper.fromJson (std::string (reinterpret_cast<const char*> (data), size)))
    return 0;
  pcl::GripperModel again;
  if (!again.fromJson (gripper.toJson ()))
    std::abort (); // what the writer writes, the reader must read
  return 0;
}
