// libFuzzer target: SparseTSDFVolume::load() on a volume file (docs/volume_format.md). The
// trailing CRC-32 is repaired first, so that mutations reach the header and block checks; a
// volume that loads is then queried (bounds, cells, labels).
#include <pcl_grasp_envelope/tsdf/sparse_tsdf_volume.h>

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
  // the queries the estimator makes, on cells of two voxels over at most 8 cells per axis
  // from the volume's lower corner (a query costs in proportion to the voxels it covers)
  const Eigen::AlignedBox3f b = volume.bounds ();
  if (!b.isEmpty () && b.sizes ().allFinite ())
  {
    const float cell = 2.f * volume.getVoxelSize ();
    const Eigen::AlignedBox3f region (b.min (), b.min () + Eigen::Vector3f::Constant (8.f * cell));
    std::vector<pcl::OccupancyCell> cells;
    volume.getCells (region.intersection (b), cell, true, cells);
    volume.labelAt (b.min (), cell);
  }
  return 0;
}
