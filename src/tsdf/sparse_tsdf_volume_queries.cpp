// SparseTSDFVolume queries: voxels, trilinear distance and gradient, dense export, bounds and
// the occupancy of OccupancySource.
#include <pcl_grasp_envelope/common/error.h>
#include <pcl_grasp_envelope/tsdf/sparse_tsdf_volume.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "sparse_tsdf_volume_impl.h"

namespace
{

constexpr int kSide = pcl::TSDFBlock::kSide;

using pcl::grasp_envelope::detail::blockInRange;

} // namespace

Eigen::Vector3i
pcl::SparseTSDFVolume::voxelIndexOf (const Eigen::Vector3f& p) const
{
  const Eigen::Vector3f q = p / parameters_.voxel_size;
  return {static_cast<int> (std::floor (q.x ())), static_cast<int> (std::floor (q.y ())),
          static_cast<int> (std::floor (q.z ()))};
}

bool
pcl::SparseTSDFVolume::getVoxel (const Eigen::Vector3i& g, TSDFVoxel& voxel) const
{
  const Eigen::Vector3i b = grasp_envelope::detail::blockOfVoxel (g);
  if (!blockInRange (b))
    return false;
  const TSDFBlock* block = impl_->find (b);
  if (!block)
    return false;
  voxel = block->voxel (TSDFBlock::linear (g.x () & 7, g.y () & 7, g.z () & 7));
  return true;
}

namespace
{

// The 8 voxels around a point for trilinear interpolation; false when one is unobserved.
bool
gatherCorners (const pcl::SparseTSDFVolume& volume, const Eigen::Vector3f& p, float values[8],
               Eigen::Vector3f& frac)
{
  const float vs = volume.getVoxelSize ();
  const Eigen::Vector3f q = p / vs - Eigen::Vector3f::Constant (0.5f);
  if (!q.allFinite ())
    return false;
  const Eigen::Vector3f fl (std::floor (q.x ()), std::floor (q.y ()), std::floor (q.z ()));
  frac = q - fl;
  const Eigen::Vector3i g0 = fl.cast<int> ();
  const pcl::TSDFBlock* cached = nullptr;
  Eigen::Vector3i cached_index (std::numeric_limits<int>::min (), 0, 0);
  for (int c = 0; c < 8; ++c)
  {
    const Eigen::Vector3i g = g0 + Eigen::Vector3i (c & 1, (c >> 1) & 1, (c >> 2) & 1);
    const Eigen::Vector3i b = pcl::grasp_envelope::detail::blockOfVoxel (g);
    if (b != cached_index)
    {
      cached_index = b;
      cached = blockInRange (b) ? volume.findBlock (b) : nullptr;
    }
    if (!cached)
      return false;
    const pcl::TSDFVoxel v = cached->voxel (pcl::TSDFBlock::linear (g.x () & 7, g.y () & 7, g.z () & 7));
    if (!(v.weight > 0.f))
      return false;
    values[c] = v.sdf;
  }
  return true;
}

} // namespace

bool
pcl::SparseTSDFVolume::getDistance (const Eigen::Vector3f& p, float& distance) const
{
  float c[8];
  Eigen::Vector3f f;
  if (!gatherCorners (*this, p, c, f))
    return false;
  const float c00 = c[0] + f.x () * (c[1] - c[0]), c10 = c[2] + f.x () * (c[3] - c[2]);
  const float c01 = c[4] + f.x () * (c[5] - c[4]), c11 = c[6] + f.x () * (c[7] - c[6]);
  const float c0 = c00 + f.y () * (c10 - c00), c1 = c01 + f.y () * (c11 - c01);
  distance = c0 + f.z () * (c1 - c0);
  return true;
}

bool
pcl::SparseTSDFVolume::getDistanceAndGradient (const Eigen::Vector3f& p, float& distance,
                                               Eigen::Vector3f& gradient) const
{
  float c[8];
  Eigen::Vector3f f;
  if (!gatherCorners (*this, p, c, f))
    return false;
  const float x = f.x (), y = f.y (), z = f.z ();
  const float c00 = c[0] + x * (c[1] - c[0]), c10 = c[2] + x * (c[3] - c[2]);
  const float c01 = c[4] + x * (c[5] - c[4]), c11 = c[6] + x * (c[7] - c[6]);
  const float c0 = c00 + y * (c10 - c00), c1 = c01 + y * (c11 - c01);
  distance = c0 + z * (c1 - c0);
  // Partial derivatives of the trilinear interpolant, per voxel then per metre.
  const float dx0 = (1 - y) * (c[1] - c[0]) + y * (c[3] - c[2]);
  const float dx1 = (1 - y) * (c[5] - c[4]) + y * (c[7] - c[6]);
  const float dy0 = c10 - c00, dy1 = c11 - c01;
  gradient
    = Eigen::Vector3f ((1 - z) * dx0 + z * dx1, (1 - z) * dy0 + z * dy1, c1 - c0) / parameters_.voxel_size;
  return true;
}

bool
pcl::SparseTSDFVolume::exportDenseRegion (const Eigen::AlignedBox3f& region, TSDFDenseGrid& grid,
                                          std::size_t max_voxels) const
{
  if (region.isEmpty () || !region.min ().allFinite () || !region.max ().allFinite ())
    return grasp_envelope::reportError ("pcl::SparseTSDFVolume::exportDenseRegion",
                                        "the region is empty or not finite");
  const float vs = parameters_.voxel_size;
  // Voxels whose centres (g + ½)·vs lie in the region.
  const Eigen::Vector3f lo = region.min () / vs - Eigen::Vector3f::Constant (0.5f);
  const Eigen::Vector3f hi = region.max () / vs - Eigen::Vector3f::Constant (0.5f);
  const Eigen::Vector3i g0 (static_cast<int> (std::ceil (lo.x ())), static_cast<int> (std::ceil (lo.y ())),
                            static_cast<int> (std::ceil (lo.z ())));
  const Eigen::Vector3i g1 (static_cast<int> (std::floor (hi.x ())), static_cast<int> (std::floor (hi.y ())),
                            static_cast<int> (std::floor (hi.z ())));
  const Eigen::Vector3i size = (g1 - g0 + Eigen::Vector3i::Ones ()).cwiseMax (0);
  const double total = static_cast<double> (size.x ()) * size.y () * size.z ();
  if (total > static_cast<double> (max_voxels))
    return grasp_envelope::reportError ("pcl::SparseTSDFVolume::exportDenseRegion",
                                        "the region holds "
                                          + std::to_string (static_cast<std::uint64_t> (total))
                                          + " voxels, more than the limit " + std::to_string (max_voxels));
  grid.origin_voxel = g0;
  grid.size = size;
  grid.voxel_size = vs;
  const std::size_t n = static_cast<std::size_t> (total);
  grid.sdf.assign (n, parameters_.truncation_distance);
  grid.weight.assign (n, 0.f);
  if (n == 0)
    return true;
  const Eigen::Vector3i b0 = grasp_envelope::detail::blockOfVoxel (g0),
                        b1 = grasp_envelope::detail::blockOfVoxel (g1);
  for (int bz = b0.z (); bz <= b1.z (); ++bz)
    for (int by = b0.y (); by <= b1.y (); ++by)
      for (int bx = b0.x (); bx <= b1.x (); ++bx)
      {
        const TSDFBlock* block = impl_->find ({bx, by, bz});
        if (!block)
          continue;
        for (int k = 0; k < kSide; ++k)
          for (int j = 0; j < kSide; ++j)
            for (int i = 0; i < kSide; ++i)
            {
              const Eigen::Vector3i g = Eigen::Vector3i (bx, by, bz) * kSide + Eigen::Vector3i (i, j, k) - g0;
              if ((g.array () < 0).any () || (g.array () >= size.array ()).any ())
                continue;
              const std::size_t idx = g.x ()
                                      + static_cast<std::size_t> (size.x ())
                                          * (g.y () + static_cast<std::size_t> (size.y ()) * g.z ());
              const TSDFVoxel v = block->voxel (TSDFBlock::linear (i, j, k));
              grid.sdf[idx] = v.sdf;
              grid.weight[idx] = v.weight;
            }
      }
  return true;
}

Eigen::AlignedBox3f
pcl::SparseTSDFVolume::bounds () const
{
  Eigen::AlignedBox3f box;
  const float bs = parameters_.voxel_size * kSide;
  auto add = [&] (const Eigen::Vector3i& b)
  {
    box.extend (b.cast<float> () * bs);
    box.extend ((b + Eigen::Vector3i::Ones ()).cast<float> () * bs);
  };
  for (const auto& kv : impl_->blocks)
    add (kv.second->index);
  impl_->free_blocks.forEach ([&add] (std::uint64_t key, const TSDFBlock::VoxelMask&)
                              { add (grasp_envelope::unpackCellKey (key)); });
  return box;
}

// ---------------------------------------------------------------------------- occupancy
namespace
{

enum : std::uint8_t
{
  kCellOccupied = 1,
  kCellUnknown = 2
};

// A voxel's own state, evidence aside: occupied (observed at or behind the surface), free
// (some frame's ray passed its centre more than a voxel in front of the measured depth) or
// unknown.
inline std::uint8_t
voxelState (const pcl::TSDFBlock& block, int li, float occupied_below)
{
  const pcl::TSDFVoxel v = block.voxel (li);
  if (v.weight > 0.f && v.sdf <= occupied_below)
    return kCellOccupied;
  return pcl::TSDFBlock::test (block.free, li) ? 0 : kCellUnknown;
}

// Cells of size res overlapped by voxel g's cube (edge vs), along one axis: [lo, hi]. The
// cube is shrunk by a hair so that aligned grids (res a multiple of vs) give one cell despite
// rounding.
inline void
overlappedCells (int g, float vs, float res, int& lo, int& hi)
{
  const float eps = 1e-4f * vs;
  lo = static_cast<int> (std::floor ((g * vs + eps) / res));
  hi = static_cast<int> (std::floor (((g + 1) * vs - eps) / res));
}

} // namespace

bool
pcl::SparseTSDFVolume::getCells (const Eigen::AlignedBox3f& region, float res, bool include_unknown,
                                 std::vector<OccupancyCell>& cells) const
{
  if (!(res > 0.f) || !std::isfinite (res))
    return grasp_envelope::reportError ("pcl::SparseTSDFVolume::getCells",
                                        "resolution must be positive (got " + std::to_string (res) + ")");
  if (region.isEmpty () || !region.min ().allFinite () || !region.max ().allFinite ())
    return grasp_envelope::reportError ("pcl::SparseTSDFVolume::getCells",
                                        "the region is empty or not finite");
  const float vs = parameters_.voxel_size;
  const float occupied_below = 0.5f * std::sqrt (3.f) * vs;
  // Cells whose centres (i + ½)·res lie in the region.
  const Eigen::Vector3f lo = region.min () / res - Eigen::Vector3f::Constant (0.5f);
  const Eigen::Vector3f hi = region.max () / res - Eigen::Vector3f::Constant (0.5f);
  const Eigen::Vector3i c0 (static_cast<int> (std::ceil (lo.x ())), static_cast<int> (std::ceil (lo.y ())),
                            static_cast<int> (std::ceil (lo.z ())));
  const Eigen::Vector3i c1 (static_cast<int> (std::floor (hi.x ())), static_cast<int> (std::floor (hi.y ())),
                            static_cast<int> (std::floor (hi.z ())));
  if ((c1.array () < c0.array ()).any ())
    return true;
  const Eigen::Vector3i dims = c1 - c0 + Eigen::Vector3i::Ones ();
  const std::size_t slab = static_cast<std::size_t> (dims.x ()) * dims.y ();
  // z-slabs of at most ~32 M cells keep the scratch grid bounded for huge regions.
  const int slab_depth
    = static_cast<int> (std::max<std::size_t> (1, (std::size_t (1) << 25) / std::max<std::size_t> (slab, 1)));
  std::vector<std::uint8_t> flags;
  const float bs = vs * kSide;

  for (int z_begin = c0.z (); z_begin <= c1.z (); z_begin += slab_depth)
  {
    const int z_end = std::min (c1.z (), z_begin + slab_depth - 1);
    const int nz = z_end - z_begin + 1;
    flags.assign (slab * nz, 0);
    auto cell_flag = [&] (int ci, int cj, int ck) -> std::uint8_t*
    {
      if (ci < c0.x () || ci > c1.x () || cj < c0.y () || cj > c1.y () || ck < z_begin || ck > z_end)
        return nullptr;
      return &flags[(ci - c0.x ())
                    + dims.x ()
                        * (static_cast<std::size_t> (cj - c0.y ())
                           + static_cast<std::size_t> (dims.y ()) * (ck - z_begin))];
    };
    if (res >= vs)
    {
      // Every voxel centre falls into exactly one cell (floor(centre / res)); an evidence
      // voxel also marks every other cell its cube overlaps (the measured point may lie in
      // any of them), hence the one-voxel margin around the slab.
      const Eigen::Vector3f s_lo (c0.x () * res - vs, c0.y () * res - vs, z_begin * res - vs);
      const Eigen::Vector3f s_hi ((c1.x () + 1) * res + vs, (c1.y () + 1) * res + vs, (z_end + 1) * res + vs);
      const Eigen::Vector3i b0 ((s_lo / bs).array ().floor ().cast<int> ());
      const Eigen::Vector3i b1 ((s_hi / bs).array ().floor ().cast<int> ());
      for (int bz = b0.z (); bz <= b1.z (); ++bz)
        for (int by = b0.y (); by <= b1.y (); ++by)
          for (int bx = b0.x (); bx <= b1.x (); ++bx)
          {
            const Eigen::Vector3i b (bx, by, bz);
            const TSDFBlock* block = blockInRange (b) ? impl_->find (b) : nullptr;
            const TSDFBlock::VoxelMask* free_mask = block ? nullptr : impl_->freeMask (b);
            if (!block && free_mask && grasp_envelope::detail::allSet (*free_mask))
              continue;
            for (int k = 0; k < kSide; ++k)
            {
              const int gz = bz * kSide + k;
              const int ck = static_cast<int> (std::floor ((gz + 0.5f) * vs / res));
              for (int j = 0; j < kSide; ++j)
              {
                const int gy = by * kSide + j;
                const int cj = static_cast<int> (std::floor ((gy + 0.5f) * vs / res));
                for (int i = 0; i < kSide; ++i)
                {
                  const int gx = bx * kSide + i;
                  const int li = TSDFBlock::linear (i, j, k);
                  if (block && TSDFBlock::test (block->evidence, li))
                  {
                    int x0, x1, y0, y1, z0, z1;
                    overlappedCells (gx, vs, res, x0, x1);
                    overlappedCells (gy, vs, res, y0, y1);
                    overlappedCells (gz, vs, res, z0, z1);
                    for (int cz = z0; cz <= z1; ++cz)
                      for (int cy = y0; cy <= y1; ++cy)
                        for (int cx = x0; cx <= x1; ++cx)
                          if (std::uint8_t* fl = cell_flag (cx, cy, cz))
                            *fl |= kCellOccupied;
                    continue;
                  }
                  std::uint8_t* fl
                    = cell_flag (static_cast<int> (std::floor ((gx + 0.5f) * vs / res)), cj, ck);
                  if (!fl)
                    continue;
                  if (block)
                    *fl |= voxelState (*block, li, occupied_below);
                  else if (!(free_mask && TSDFBlock::test (*free_mask, li)))
                    *fl |= kCellUnknown;
                }
              }
            }
          }
    }
    else
    {
      // Cells smaller than a voxel: labelAt() (the voxel containing the cell centre, and
      // the evidence of every voxel the cell overlaps).
      for (int ck = z_begin; ck <= z_end; ++ck)
        for (int cj = c0.y (); cj <= c1.y (); ++cj)
          for (int ci = c0.x (); ci <= c1.x (); ++ci)
          {
            const CellLabel l = labelAt (Eigen::Vector3f (ci + 0.5f, cj + 0.5f, ck + 0.5f) * res, res);
            *cell_flag (ci, cj, ck) = l == CellLabel::BACKGROUND ? kCellOccupied
                                      : l == CellLabel::UNKNOWN  ? kCellUnknown
                                                                 : 0;
          }
    }
    for (int ck = z_begin; ck <= z_end; ++ck)
      for (int cj = c0.y (); cj <= c1.y (); ++cj)
      {
        const std::uint8_t* row = cell_flag (c0.x (), cj, ck);
        for (int ci = 0; ci < dims.x (); ++ci)
        {
          const std::uint8_t fl = row[ci];
          if (fl & kCellOccupied)
            cells.push_back ({Eigen::Vector3i (c0.x () + ci, cj, ck), CellLabel::BACKGROUND});
          else if ((fl & kCellUnknown) && include_unknown)
            cells.push_back ({Eigen::Vector3i (c0.x () + ci, cj, ck), CellLabel::UNKNOWN});
        }
      }
  }
  return true;
}

pcl::CellLabel
pcl::SparseTSDFVolume::labelAt (const Eigen::Vector3f& point_map, float res) const
{
  if (!(res > 0.f) || !point_map.allFinite ())
    return CellLabel::UNKNOWN;
  const float vs = parameters_.voxel_size;
  const float occupied_below = 0.5f * std::sqrt (3.f) * vs;
  auto voxel_state = [&] (const Eigen::Vector3i& g) -> std::uint8_t
  {
    const Eigen::Vector3i b = grasp_envelope::detail::blockOfVoxel (g);
    if (!blockInRange (b))
      return kCellUnknown;
    const int li = TSDFBlock::linear (g.x () & 7, g.y () & 7, g.z () & 7);
    const TSDFBlock* block = impl_->find (b);
    if (!block)
    {
      const TSDFBlock::VoxelMask* mask = impl_->freeMask (b);
      return mask && TSDFBlock::test (*mask, li) ? 0 : kCellUnknown;
    }
    return voxelState (*block, li, occupied_below);
  };
  auto has_evidence = [&] (const Eigen::Vector3i& g)
  {
    const Eigen::Vector3i b = grasp_envelope::detail::blockOfVoxel (g);
    const TSDFBlock* block = blockInRange (b) ? impl_->find (b) : nullptr;
    return block && TSDFBlock::test (block->evidence, TSDFBlock::linear (g.x () & 7, g.y () & 7, g.z () & 7));
  };
  const Eigen::Vector3i cell ((point_map / res).array ().floor ().cast<int> ());
  // Evidence: any voxel whose cube overlaps the cell (shrunk by a hair, as getCells()).
  {
    const float eps = 1e-4f * vs;
    Eigen::Vector3i e_lo, e_hi;
    for (int a = 0; a < 3; ++a)
    {
      e_lo[a] = static_cast<int> (std::floor ((cell[a] * res + eps) / vs));
      e_hi[a] = static_cast<int> (std::floor (((cell[a] + 1) * res - eps) / vs));
    }
    for (int gz = e_lo.z (); gz <= e_hi.z (); ++gz)
      for (int gy = e_lo.y (); gy <= e_hi.y (); ++gy)
        for (int gx = e_lo.x (); gx <= e_hi.x (); ++gx)
          if (has_evidence ({gx, gy, gz}))
            return CellLabel::BACKGROUND;
  }
  std::uint8_t fl = 0;
  if (res < vs)
  {
    const Eigen::Vector3f centre = (cell.cast<float> () + Eigen::Vector3f::Constant (0.5f)) * res;
    fl = voxel_state (voxelIndexOf (centre));
  }
  else
  {
    // Voxels whose centres fall into the cell, with the same rounding as getCells().
    Eigen::Vector3i g_lo, g_hi;
    for (int a = 0; a < 3; ++a)
    {
      g_lo[a] = static_cast<int> (std::floor (cell[a] * res / vs)) - 1;
      g_hi[a] = static_cast<int> (std::floor ((cell[a] + 1) * res / vs)) + 1;
    }
    for (int gz = g_lo.z (); gz <= g_hi.z (); ++gz)
    {
      if (static_cast<int> (std::floor ((gz + 0.5f) * vs / res)) != cell.z ())
        continue;
      for (int gy = g_lo.y (); gy <= g_hi.y (); ++gy)
      {
        if (static_cast<int> (std::floor ((gy + 0.5f) * vs / res)) != cell.y ())
          continue;
        for (int gx = g_lo.x (); gx <= g_hi.x (); ++gx)
          if (static_cast<int> (std::floor ((gx + 0.5f) * vs / res)) == cell.x ())
            fl |= voxel_state ({gx, gy, gz});
      }
    }
  }
  if (fl & kCellOccupied)
    return CellLabel::BACKGROUND;
  return (fl & kCellUnknown) ? CellLabel::UNKNOWN : CellLabel::FREE;
}

bool
pcl::SparseTSDFVolume::getSubCells (const std::vector<OccupancyCell>& coarse, float resolution,
                                    int subdivision, bool include_unknown, std::vector<OccupancyCell>& fine,
                                    std::vector<std::uint32_t>& begin) const
{
  // Aligned grids: a cell no larger than a voxel lies in one voxel, whose label all its fine
  // cells take (getCells()), so it is uniform.
  if (subdivision >= 1 && resolution <= parameters_.voxel_size * 1.0001f)
  {
    fine.clear ();
    begin.assign (coarse.size () + 1, 0);
    return true;
  }
  return OccupancySource::getSubCells (coarse, resolution, subdivision, include_unknown, fine, begin);
}
