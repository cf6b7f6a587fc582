// libFuzzer target: loadMultiTSDFMap() on a multi-TSDF map folder's map.json (the manifest of
// docs/volume_format.md). The folder holds real volume files written once by saveMultiTSDFMap()
// (background.tsdf, instance_1.tsdf, instance_2.tsdf); the input replaces its map.json.
#include <pcl_grasp_envelope/tsdf/multi_tsdf_map.h>
#include <pcl_grasp_envelope/tsdf/multi_tsdf_map_io.h>

#include <cstdlib>

#include "fuzz_input.h"

namespace
{

// The folder with the volume files, made on first use.
const std::filesystem::path&
mapFolder ()
{
  static const std::filesystem::path folder = []
  {
    const std::filesystem::path dir = pcl_ge_fuzz::scratchFolder () / "map";
    pcl::MultiTSDFMap map;
    for (std::uint32_t id : {1u, 2u})
    {
      auto instance = std::make_shared<pcl::ObjectInstance> ();
      instance->id = id;
      instance->volume = std::make_shared<pcl::SparseTSDFVolume> (map.getParameters ().instance);
      instance->class_votes["cup"] = id;
      instance->observations = id;
      map.addInstance (instance);
    }
    std::string error;
    if (!pcl::saveMultiTSDFMap (map, dir.string (), &error))
    {
      std::fprintf (stderr, "fuzz_multi_map: cannot write the volume files: %s\n", error.c_str ());
      std::abort ();
    }
    return dir;
  }();
  return folder;
}

} // namespace

extern "C" int
LLVMFuzzerTestOneInput (const std::uint8_t* data, std::size_t size)
{
  const std::filesystem::path& dir = mapFolder ();
  if (std::FILE* f = std::fopen ((dir / "map.json").c_str (), "wb"))
  {
    if (size > 0)
      std::fwrite (data, 1, size, f);
    std::fclose (f);
  }
  pcl::MultiTSDFMap map;
  std::string error;
  pcl::loadMultiTSDFMap (dir.string (), map, &error);
  return 0;
}
