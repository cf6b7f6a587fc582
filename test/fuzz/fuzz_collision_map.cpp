// libFuzzer target: CollisionMap::load() on a collision-map file (docs/collision_map_format.md).
// The trailing CRC-32 is repaired first, so that mutations reach the header and table checks;
// a map that loads is then queried the way the estimator does.
#include <pcl_grasp_envelope/envelope/collision_map.h>

#include "fuzz_input.h"

extern "C" int
LLVMFuzzerTestOneInput (const std::uint8_t* data, std::size_t size)
{
  const std::string bytes = pcl_ge_fuzz::withRepairedCRC (data, size);
  const std::string path = pcl_ge_fuzz::writeInput (
    "map.cmap", reinterpret_cast<const std::uint8_t*> (bytes.data ()), bytes.size ());
  pcl::CollisionMap map;
  if (!map.load (path))
    return 0;
  // every cell of a small cube around the primitive, each listed run dereferenced
  const float r = map.getResolution ();
  for (int x = -3; x <= 3; ++x)
    for (int y = -3; y <= 3; ++y)
      for (int z = -3; z <= 3; ++z)
      {
        std::uint32_t key;
        int t;
        if (!map.lookup (Eigen::Vector3f (x * r * 4.f, y * r * 4.f, z * r * 4.f), key, t))
          continue;
        volatile std::size_t sum = 0;
        auto [pb, pe] = map.palmRuns (key);
        for (auto* p = pb; p != pe; ++p)
          sum = sum + reinterpret_cast<const unsigned char*> (p)[0];
        auto [fb, fe] = map.fingerRuns (key);
        for (auto* f = fb; f != fe; ++f)
          sum = sum + reinterpret_cast<const unsigned char*> (f)[0];
        auto [ab, ae] = map.approachFingerRuns (key);
        for (auto* a = ab; a != ae; ++a)
          sum = sum + reinterpret_cast<const unsigned char*> (a)[0];
      }
  return 0;
}
