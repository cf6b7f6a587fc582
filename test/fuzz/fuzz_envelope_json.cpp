// libFuzzer target: GraspEnvelopeSet::fromJson() on an envelope JSON document
// (docs/envelope_json.md); a set that reads is written again and read back.
#include <pcl_grasp_envelope/envelope/grasp_envelope_set.h>

#include <cstdlib>

#include "fuzz_input.h"

extern "C" int
LLVMFuzzerTestOneInput (const std::uint8_t* data, std::size_t size)
{
  pcl_ge_fuzz::scratchFolder (); // quiet logging
  pcl::GraspEnvelopeSet set;
  if (!set.fromJson (std::string (reinterpret_cast<const char*> (data), size)))
    return 0;
  pcl::GraspEnvelopeSet again;
  if (!again.fromJson (set.toJson ()))
    std::abort (); // what the writer writes, the reader must read
  return 0;
}
