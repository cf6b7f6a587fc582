// libFuzzer target: SparseTSDFVolume::load() on a volume file (docs/volume_format.md). The
// trailing CRC-32 is repaired first, so that mutations reach the header and block checks; a
// volume that loads is then queried (bounds, cells, labels).
#include <pcl_grasp_envelope/tsdf/sparse_tsdf_volume.h>

#include <algorithm>

#include "fuzz_input.h"

extern "C" int
LLVMFuzzerTestOneInput (const std::uint8_t* data, std::size_t size)
{
  const std::string bytes = pcl_ge_fuzz::withRepairedCRC (data, size);
  const std::string path = pcl_ge_fuzz::writeInput (
    "volume.tsdf", reinterpret_cast<const std::uint8_t*> (bytes.data ()), bytes.size ());
  pcl::SparseTSDFVolume volume;
  if (!volume.load (path))
    return 0;
  // the queries the estimator makes, over the volume's bounds at about 4 cells per axis
  const Eigen::AlignedBox3f b = volume.bounds ();
  if (!b.isEmpty () && b.sizes ().allFinite ())
  {
    const float cell = std::max (b.sizes ().maxCoeff () / 4.f, volume.getVoxelSize ());
    std::vector<pcl::OccupancyCell> cells;
    volume.getCells (b, cell, true, cells);
    volume.labelAt (b.center (), cell);
  }
  return 0;
}
