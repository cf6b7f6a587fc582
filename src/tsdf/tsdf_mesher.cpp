#include <pcl_grasp_envelope/common/atomic_file.h>
#include <pcl_grasp_envelope/common/error.h>
#include <pcl_grasp_envelope/tsdf/tsdf_mesher.h>

#include <pcl/console/print.h>
#include <pcl/conversions.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/io/vtk_io.h>
#include <pcl/surface/marching_cubes.h>

#include <algorithm>
#include <filesystem>

#include "sparse_tsdf_volume_impl.h"

namespace
{

constexpr int kSide = pcl::TSDFBlock::kSide;

// Corner offsets in the order of PCL's tables (pcl/surface/impl/marching_cubes.hpp).
const int kCorner[8][3]
  = {{0, 0, 0}, {1, 0, 0}, {1, 0, 1}, {0, 0, 1}, {0, 1, 0}, {1, 1, 0}, {1, 1, 1}, {0, 1, 1}};
const int kEdge[12][2]
  = {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {4, 5}, {5, 6}, {6, 7}, {7, 4}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};

// Key of the voxel edge from voxel g along axis (0, 1, 2), the welding id of the vertex on it:
// 20 bits a coordinate (offset 2^19) and 2 bits for the axis, so not a common/cell_key.h key.
std::uint64_t
packVoxelEdgeKey (const Eigen::Vector3i& g, int axis)
{
  constexpr std::uint64_t mask = (std::uint64_t (1) << 20) - 1;
  constexpr int offset = 1 << 19;
  return ((std::uint64_t (g.x () + offset) & mask) << 42) | ((std::uint64_t (g.y () + offset) & mask) << 22)
         | ((std::uint64_t (g.z () + offset) & mask) << 2) | static_cast<std::uint64_t> (axis);
}

struct CubeCorners
{
  float sdf[8];
  const std::uint8_t* rgb[8];
};

// Meshes the cubes with lowest corner in block `b`; `blocks[c]` are the blocks at offsets
// kCorner-style (dx, dy, dz) ∈ {0,1}³ indexed dx + 2·dy + 4·dz (null when absent).
void
meshBlock (const pcl::TSDFBlock* blocks[8], float vs, float min_weight, bool color, pcl::TSDFBlockMesh& out)
{
  out.vertices.clear ();
  out.edge_ids.clear ();
  out.rgb.clear ();
  out.triangles.clear ();
  const pcl::TSDFBlock& self = *blocks[0];
  tsl::robin_map<std::uint64_t, int> local;
  for (int k = 0; k < kSide; ++k)
    for (int j = 0; j < kSide; ++j)
      for (int i = 0; i < kSide; ++i)
      {
        CubeCorners cc;
        bool valid = true;
        int cube_index = 0;
        for (int c = 0; c < 8 && valid; ++c)
        {
          int x = i + kCorner[c][0], y = j + kCorner[c][1], z = k + kCorner[c][2];
          const int nb = (x >> 3) + 2 * (y >> 3) + 4 * (z >> 3);
          const pcl::TSDFBlock* blk = blocks[nb];
          if (!blk)
          {
            valid = false;
            break;
          }
          x &= 7;
          y &= 7;
          z &= 7;
          const int lin = pcl::TSDFBlock::linear (x, y, z);
          const pcl::TSDFVoxel v = blk->voxel (lin);
          if (!(v.weight > 0.f) || v.weight < min_weight)
          {
            valid = false;
            break;
          }
          cc.sdf[c] = v.sdf;
          // A block that never fused a coloured frame has no colour: black, as before any.
          static const std::uint8_t kNoColor[3] = {0, 0, 0};
          cc.rgb[c] = !color ? nullptr : blk->rgb.empty () ? kNoColor : &blk->rgb[3 * lin];
          if (v.sdf < 0.f)
            cube_index |= 1 << c;
        }
        if (!valid || pcl::edgeTable[cube_index] == 0)
          continue;
        const Eigen::Vector3i g0 = self.index * kSide + Eigen::Vector3i (i, j, k);
        int vert[12];
        for (int e = 0; e < 12; ++e)
        {
          if (!(pcl::edgeTable[cube_index] & (1 << e)))
            continue;
          int a = kEdge[e][0], b = kEdge[e][1];
          // Orient every edge from its lower to its upper corner so both blocks sharing
          // it compute bit-identical vertices.
          int axis = 0;
          for (int d = 0; d < 3; ++d)
            if (kCorner[a][d] != kCorner[b][d])
              axis = d;
          if (kCorner[a][axis] > kCorner[b][axis])
            std::swap (a, b);
          const Eigen::Vector3i ga = g0 + Eigen::Vector3i (kCorner[a][0], kCorner[a][1], kCorner[a][2]);
          const std::uint64_t id = packVoxelEdgeKey (ga, axis);
          auto it = local.find (id);
          if (it != local.end ())
          {
            vert[e] = it->second;
            continue;
          }
          const float sa = cc.sdf[a], sb = cc.sdf[b];
          const float t = sa / (sa - sb); // sa, sb differ in sign
          Eigen::Vector3f p = (ga.cast<float> () + Eigen::Vector3f::Constant (0.5f)) * vs;
          p[axis] += t * vs;
          const int idx = static_cast<int> (out.vertices.size ());
          out.vertices.push_back (p);
          out.edge_ids.push_back (id);
          if (color)
            for (int ch = 0; ch < 3; ++ch)
              out.rgb.push_back (
                static_cast<std::uint8_t> (std::lround ((1.f - t) * cc.rgb[a][ch] + t * cc.rgb[b][ch])));
          local.emplace (id, idx);
          vert[e] = idx;
        }
        for (int t = 0; pcl::triTable[cube_index][t] != -1; t += 3)
        {
          const Eigen::Vector3i tri (vert[pcl::triTable[cube_index][t]],
                                     vert[pcl::triTable[cube_index][t + 1]],
                                     vert[pcl::triTable[cube_index][t + 2]]);
          // Zero-area triangles (a vertex at a voxel centre, t = 0 or 1) are kept: their
          // vertices have distinct edge ids, and dropping them would open the welded surface.
          out.triangles.push_back (tri);
        }
      }
}

} // namespace

struct pcl::TSDFMesher::Impl
{
  tsl::robin_map<std::uint64_t, std::unique_ptr<TSDFBlockMesh>, grasp_envelope::CellKeyHash> meshes;
};

pcl::TSDFMesher::TSDFMesher () : impl_ (new Impl) {}
pcl::TSDFMesher::~TSDFMesher () = default;

void
pcl::TSDFMesher::setInputVolume (const SparseTSDFVolume::ConstPtr& volume)
{
  if (volume != volume_)
  {
    impl_->meshes.clear ();
    seen_modification_ = 0;
  }
  volume_ = volume;
}

std::size_t
pcl::TSDFMesher::update ()
{
  removed_.clear ();
  if (!volume_)
  {
    grasp_envelope::reportError ("pcl::TSDFMesher::update", "no input volume: call setInputVolume() first");
    return 0;
  }
  const SparseTSDFVolume& vol = *volume_;
  // Blocks gone from the volume (cleared): drop their meshes.
  if (impl_->meshes.size () > vol.numBlocks () || vol.modificationCount () < seen_modification_)
  {
    for (auto it = impl_->meshes.begin (); it != impl_->meshes.end ();)
      if (!vol.findBlock (it->second->block_index))
      {
        removed_.push_back (it->second->block_index);
        it = impl_->meshes.erase (it);
      }
      else
        ++it;
    if (vol.modificationCount () < seen_modification_)
      seen_modification_ = 0;
  }
  // Dirty: changed blocks, and the blocks whose cubes reach into them (offsets −{0,1}³).
  grasp_envelope::detail::KeySet dirty;
  for (const Eigen::Vector3i& b : vol.getBlockIndices ())
  {
    const TSDFBlock* block = vol.findBlock (b);
    if (block->stamp <= seen_modification_ && impl_->meshes.count (grasp_envelope::packCellKey (b)))
      continue;
    for (int c = 0; c < 8; ++c)
    {
      const Eigen::Vector3i n = b - Eigen::Vector3i (c & 1, (c >> 1) & 1, (c >> 2) & 1);
      if (vol.findBlock (n))
        dirty.insert (grasp_envelope::packCellKey (n));
    }
  }
  seen_modification_ = vol.modificationCount ();
  if (dirty.empty () && removed_.empty ())
    return 0;
  ++generation_;
  std::vector<std::uint64_t> keys (dirty.begin (), dirty.end ());
  std::sort (keys.begin (), keys.end ());
  std::vector<TSDFBlockMesh*> targets;
  targets.reserve (keys.size ());
  for (std::uint64_t key : keys)
  {
    auto& slot = impl_->meshes[key];
    if (!slot)
    {
      slot.reset (new TSDFBlockMesh);
      slot->block_index = grasp_envelope::unpackCellKey (key);
    }
    targets.push_back (slot.get ());
  }
  const float vs = vol.getVoxelSize ();
  const bool color = vol.getParameters ().use_color;
  const float min_weight = min_weight_;
  const std::uint64_t gen = generation_;
  const std::ptrdiff_t n = static_cast<std::ptrdiff_t> (targets.size ());
#pragma omp parallel for schedule(dynamic, 8)
  for (std::ptrdiff_t t = 0; t < n; ++t)
  {
    TSDFBlockMesh& m = *targets[t];
    const TSDFBlock* blocks[8];
    for (int c = 0; c < 8; ++c)
      blocks[c] = vol.findBlock (m.block_index + Eigen::Vector3i (c & 1, (c >> 1) & 1, (c >> 2) & 1));
    meshBlock (blocks, vs, min_weight, color, m);
    m.generation = gen;
  }
  return targets.size ();
}

void
pcl::TSDFMesher::forEachBlockMesh (const std::function<void (const TSDFBlockMesh&)>& visit) const
{
  for (const auto& kv : impl_->meshes)
    visit (*kv.second);
}

std::size_t
pcl::TSDFMesher::numTriangles () const
{
  std::size_t n = 0;
  for (const auto& kv : impl_->meshes)
    n += kv.second->triangles.size ();
  return n;
}

void
pcl::TSDFMesher::getWeldedMesh (std::vector<Eigen::Vector3f>& vertices,
                                std::vector<Eigen::Vector3i>& triangles,
                                std::vector<Eigen::Vector3f>* normals, std::vector<std::uint8_t>* rgb) const
{
  vertices.clear ();
  triangles.clear ();
  if (rgb)
    rgb->clear ();
  // Blocks in key order: the same volume always gives the same mesh.
  std::vector<std::pair<std::uint64_t, const TSDFBlockMesh*>> order;
  order.reserve (impl_->meshes.size ());
  for (const auto& kv : impl_->meshes)
    order.emplace_back (kv.first, kv.second.get ());
  std::sort (order.begin (), order.end (), [] (const auto& a, const auto& b) { return a.first < b.first; });
  tsl::robin_map<std::uint64_t, int, grasp_envelope::CellKeyHash> welded;
  std::vector<int> remap;
  for (const auto& entry : order)
  {
    const TSDFBlockMesh& m = *entry.second;
    if (m.triangles.empty ())
      continue;
    remap.resize (m.vertices.size ());
    for (std::size_t v = 0; v < m.vertices.size (); ++v)
    {
      auto res = welded.emplace (m.edge_ids[v], static_cast<int> (vertices.size ()));
      if (res.second)
      {
        vertices.push_back (m.vertices[v]);
        if (rgb)
        {
          if (m.rgb.size () == 3 * m.vertices.size ())
            rgb->insert (rgb->end (), m.rgb.begin () + 3 * v, m.rgb.begin () + 3 * v + 3);
          else
            rgb->insert (rgb->end (), {200, 200, 200});
        }
      }
      remap[v] = res.first->second;
    }
    for (const auto& t : m.triangles)
      triangles.emplace_back (remap[t[0]], remap[t[1]], remap[t[2]]);
  }
  if (normals)
  {
    normals->assign (vertices.size (), Eigen::Vector3f::Zero ());
    for (const auto& t : triangles)
    {
      const Eigen::Vector3f n = (vertices[t[1]] - vertices[t[0]]).cross (vertices[t[2]] - vertices[t[0]]);
      for (int k = 0; k < 3; ++k)
        (*normals)[t[k]] += n; // area-weighted
    }
    for (auto& n : *normals)
      n.normalize ();
  }
}

void
pcl::TSDFMesher::getSurfaceCloud (pcl::PointCloud<pcl::PointXYZRGBNormal>& cloud) const
{
  std::vector<Eigen::Vector3f> v, n;
  std::vector<Eigen::Vector3i> t;
  std::vector<std::uint8_t> rgb;
  getWeldedMesh (v, t, &n, &rgb);
  cloud.clear ();
  cloud.resize (v.size ());
  for (std::size_t i = 0; i < v.size (); ++i)
  {
    pcl::PointXYZRGBNormal& p = cloud[i];
    p.getVector3fMap () = v[i];
    p.getNormalVector3fMap () = n[i];
    p.r = rgb[3 * i];
    p.g = rgb[3 * i + 1];
    p.b = rgb[3 * i + 2];
    p.a = 255;
    p.curvature = 0.f;
  }
  cloud.width = static_cast<std::uint32_t> (v.size ());
  cloud.height = 1;
  cloud.is_dense = true;
}

void
pcl::TSDFMesher::getMesh (pcl::PolygonMesh& mesh) const
{
  std::vector<Eigen::Vector3f> v;
  std::vector<Eigen::Vector3i> t;
  {
    std::vector<Eigen::Vector3f> n;
    std::vector<std::uint8_t> rgb;
    getWeldedMesh (v, t, &n, &rgb);
    pcl::PointCloud<pcl::PointXYZRGBNormal> cloud;
    cloud.resize (v.size ());
    for (std::size_t i = 0; i < v.size (); ++i)
    {
      pcl::PointXYZRGBNormal& p = cloud[i];
      p.getVector3fMap () = v[i];
      p.getNormalVector3fMap () = n[i];
      p.r = rgb[3 * i];
      p.g = rgb[3 * i + 1];
      p.b = rgb[3 * i + 2];
      p.a = 255;
      p.curvature = 0.f;
    }
    cloud.width = static_cast<std::uint32_t> (v.size ());
    cloud.height = 1;
    cloud.is_dense = true;
    pcl::toPCLPointCloud2 (cloud, mesh.cloud);
  }
  mesh.polygons.resize (t.size ());
  for (std::size_t i = 0; i < t.size (); ++i)
    mesh.polygons[i].vertices = {static_cast<pcl::index_t> (t[i][0]), static_cast<pcl::index_t> (t[i][1]),
                                 static_cast<pcl::index_t> (t[i][2])};
}

bool
pcl::saveMesh (const std::string& path, const pcl::PolygonMesh& mesh, std::string* error)
{
  const std::string ext = std::filesystem::path (path).extension ().string ();
  int rc = -1;
  if (ext == ".ply")
    rc = pcl::io::savePLYFileBinary (path, mesh);
  else if (ext == ".vtk")
    rc = pcl::io::saveVTKFile (path, mesh, 5);
  else if (ext == ".pcd")
  {
    // PCL's blob writer pads between fields assuming they are sorted by offset, which
    // PointXYZRGBNormal's are not (rgb after the normal): sort them first.
    pcl::PCLPointCloud2 sorted = mesh.cloud;
    std::sort (sorted.fields.begin (), sorted.fields.end (),
               [] (const pcl::PCLPointField& a, const pcl::PCLPointField& b) { return a.offset < b.offset; });
    rc = pcl::io::savePCDFile (path, sorted, Eigen::Vector4f::Zero (), Eigen::Quaternionf::Identity (), true);
  }
  else
  {
    return grasp_envelope::reportError (
      "pcl::saveMesh", "unknown extension '" + ext + "' of " + path + " (use .ply, .vtk or .pcd)", error);
  }
  if (rc < 0)
    return grasp_envelope::reportError ("pcl::saveMesh", "writing " + path + " failed", error);
  // PCL's writers do not check their writes: a full disk leaves a file cut short.
  std::string why;
  if (!grasp_envelope::checkWrittenFile (path, &why))
    return grasp_envelope::reportError (
      "pcl::saveMesh", "writing " + path + " failed: " + why + " (disk full or file-size limit?)", error);
  return true;
}

void
pcl::grasp_envelope::reference::marchingCubesSoup (const SparseTSDFVolume& volume,
                                                   std::vector<Eigen::Vector3f>& out, float min_weight)
{
  out.clear ();
  const Eigen::AlignedBox3f box = volume.bounds ();
  if (box.isEmpty () || volume.numBlocks () == 0)
    return;
  TSDFDenseGrid grid;
  if (!volume.exportDenseRegion (box, grid))
    return;
  const float vs = grid.voxel_size;
  auto at = [&] (int x, int y, int z)
  {
    return static_cast<std::size_t> (x)
           + grid.size.x () * (y + static_cast<std::size_t> (grid.size.y ()) * z);
  };
  for (int z = 0; z + 1 < grid.size.z (); ++z)
    for (int y = 0; y + 1 < grid.size.y (); ++y)
      for (int x = 0; x + 1 < grid.size.x (); ++x)
      {
        float s[8];
        int cube_index = 0;
        bool valid = true;
        for (int c = 0; c < 8; ++c)
        {
          const std::size_t i = at (x + kCorner[c][0], y + kCorner[c][1], z + kCorner[c][2]);
          if (!(grid.weight[i] > 0.f) || grid.weight[i] < min_weight)
            valid = false;
          s[c] = grid.sdf[i];
          if (s[c] < 0.f)
            cube_index |= 1 << c;
        }
        if (!valid || pcl::edgeTable[cube_index] == 0)
          continue;
        Eigen::Vector3f vert[12];
        for (int e = 0; e < 12; ++e)
          if (pcl::edgeTable[cube_index] & (1 << e))
          {
            const int a = kEdge[e][0], b = kEdge[e][1];
            const Eigen::Vector3f pa
              = (grid.origin_voxel
                 + Eigen::Vector3i (x + kCorner[a][0], y + kCorner[a][1], z + kCorner[a][2]))
                  .cast<float> ();
            const Eigen::Vector3f pb
              = (grid.origin_voxel
                 + Eigen::Vector3i (x + kCorner[b][0], y + kCorner[b][1], z + kCorner[b][2]))
                  .cast<float> ();
            const float t = s[a] / (s[a] - s[b]);
            vert[e] = (pa + t * (pb - pa) + Eigen::Vector3f::Constant (0.5f)) * vs;
          }
        for (int t = 0; pcl::triTable[cube_index][t] != -1; t += 3)
        {
          const Eigen::Vector3f& p0 = vert[pcl::triTable[cube_index][t]];
          const Eigen::Vector3f& p1 = vert[pcl::triTable[cube_index][t + 1]];
          const Eigen::Vector3f& p2 = vert[pcl::triTable[cube_index][t + 2]];
          out.push_back (p0);
          out.push_back (p1);
          out.push_back (p2);
        }
      }
}
