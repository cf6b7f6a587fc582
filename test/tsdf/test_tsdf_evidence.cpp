// Evidence cells (every measured point keeps its cell occupied) and per-voxel free space
// (Free only where some frame's ray passed in front of its measured depth) of
// SparseTSDFVolume and MultiTSDFMap, checked against the frames themselves: the references
// here re-project the test's own depth images and share no code with the volume.
#include <pcl_grasp_envelope/io/frame_sequence.h>
#include <pcl_grasp_envelope/tsdf/multi_tsdf_map.h>
#include <pcl_grasp_envelope/tsdf/sparse_tsdf_volume.h>

#include <pcl/point_types.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <tuple>
#include <unistd.h>

#include "support/semantic_fusion.h"
#include "support/test_data_path.h"
#include "support/tsdf_scenes.h"

using pcl_ge_test::AnalyticScene;

namespace
{

struct Frame
{
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud; // camera frame
  Eigen::Isometry3f pose;                    // camera to map
};

pcl::SparseTSDFVolume::Parameters
params (float voxel, float trunc_voxels)
{
  pcl::SparseTSDFVolume::Parameters p;
  p.voxel_size = voxel;
  p.truncation_distance = trunc_voxels * voxel;
  return p;
}

void
integrate (pcl::SparseTSDFVolume& volume, const Frame& f)
{
  volume.setIntrinsics (pcl_ge_test::smallCamera ());
  volume.setInputCloud<pcl::PointXYZ> (f.cloud);
  volume.setSensorPose (f.pose);
  ASSERT_TRUE (volume.integrate ()) << volume.getLastError ();
}

// Measured points of a frame in the map frame.
std::vector<Eigen::Vector3f>
mapPoints (const Frame& f)
{
  std::vector<Eigen::Vector3f> out;
  for (const auto& p : *f.cloud)
    if (std::isfinite (p.z))
      out.push_back (f.pose * p.getVector3fMap ());
  return out;
}

using Key = std::tuple<int, int, int>;

std::set<Key>
cellSet (const std::vector<pcl::OccupancyCell>& cells, bool occupied_only)
{
  std::set<Key> s;
  for (const auto& c : cells)
    if (!occupied_only || c.label != pcl::CellLabel::UNKNOWN)
      s.emplace (c.index.x (), c.index.y (), c.index.z ());
  return s;
}

// Every point's cell (at resolution res) is listed occupied by getCells and labelAt.
void
expectPointsOccupied (const pcl::OccupancySource& source, const std::vector<Eigen::Vector3f>& points,
                      float res, const char* what)
{
  Eigen::AlignedBox3f box;
  for (const auto& p : points)
    box.extend (p);
  box.min () -= Eigen::Vector3f::Constant (2 * res);
  box.max () += Eigen::Vector3f::Constant (2 * res);
  std::vector<pcl::OccupancyCell> cells;
  ASSERT_TRUE (source.getCells (box, res, false, cells));
  const std::set<Key> occupied = cellSet (cells, true);
  std::size_t missing = 0, missing_label = 0;
  for (const auto& p : points)
  {
    // The volume back-projects the pixel itself: a point within float rounding of a cell
    // face may land in the neighbouring cell, so such points are not counted.
    const Eigen::Vector3f r = p / res - (p / res).array ().floor ().matrix ();
    if ((r.array () < 1e-4f).any () || (r.array () > 1.f - 1e-4f).any ())
      continue;
    const Eigen::Vector3i c ((p / res).array ().floor ().cast<int> ());
    missing += occupied.count ({c.x (), c.y (), c.z ()}) == 0;
    const pcl::CellLabel l = source.labelAt (p, res);
    missing_label += l == pcl::CellLabel::FREE || l == pcl::CellLabel::UNKNOWN;
  }
  EXPECT_EQ (missing, 0u) << what << ": " << missing << " of " << points.size ()
                          << " measured points lie in cells getCells does not list occupied (res " << res
                          << ")";
  EXPECT_EQ (missing_label, 0u) << what << ": labelAt misses " << missing_label << " points (res " << res
                                << ")";
}

// Reference free-space rule from the frames alone: some frame's ray through the point (the
// pixel it projects to, or a neighbour, for rounding) measured a depth more than `margin`
// beyond it.
bool
someFrameSeesInFront (const std::vector<Frame>& frames, const Eigen::Vector3f& p_map, float margin,
                      int radius)
{
  const pcl::CameraIntrinsics k = pcl_ge_test::smallCamera ();
  for (const Frame& f : frames)
  {
    const Eigen::Vector3f c = f.pose.inverse () * p_map;
    if (!(c.z () > 0.f))
      continue;
    const int u = static_cast<int> (std::floor (k.fx * c.x () / c.z () + k.cx + 0.5f));
    const int v = static_cast<int> (std::floor (k.fy * c.y () / c.z () + k.cy + 0.5f));
    for (int dv = -radius; dv <= radius; ++dv)
      for (int du = -radius; du <= radius; ++du)
      {
        const int uu = u + du, vv = v + dv;
        if (uu < 0 || vv < 0 || uu >= static_cast<int> (f.cloud->width)
            || vv >= static_cast<int> (f.cloud->height))
          continue;
        const float d = (*f.cloud) (uu, vv).z;
        if (std::isfinite (d) && d > c.z () + margin)
          return true;
      }
  }
  return false;
}

// No frame can have seen any point within `radius` of the point (a voxel's half diagonal):
// outside every image, or behind every measured depth around its pixel (the pixels the
// sphere of `radius` covers, plus one) by more than `behind`.
bool
noFrameSees (const std::vector<Frame>& frames, const Eigen::Vector3f& p_map, float behind, float radius)
{
  const pcl::CameraIntrinsics k = pcl_ge_test::smallCamera ();
  for (const Frame& f : frames)
  {
    const Eigen::Vector3f c = f.pose.inverse () * p_map;
    if (!(c.z () > radius))
    {
      if (c.z () > -radius)
        return false; // next to the camera: do not guess
      continue;
    }
    const int border = static_cast<int> (std::ceil (k.fx * radius / (c.z () - radius))) + 1;
    const float uf = k.fx * c.x () / c.z () + k.cx, vf = k.fy * c.y () / c.z () + k.cy;
    if (uf < -border || vf < -border || uf > f.cloud->width - 1 + border || vf > f.cloud->height - 1 + border)
      continue;
    for (int dv = -border; dv <= border; ++dv)
      for (int du = -border; du <= border; ++du)
      {
        const int uu = static_cast<int> (std::floor (uf + 0.5f)) + du,
                  vv = static_cast<int> (std::floor (vf + 0.5f)) + dv;
        if (uu < 0 || vv < 0 || uu >= static_cast<int> (f.cloud->width)
            || vv >= static_cast<int> (f.cloud->height))
          continue;
        const float d = (*f.cloud) (uu, vv).z;
        if (std::isfinite (d) && !(c.z () - radius > d + behind))
          return false;
      }
  }
  return true;
}

Eigen::Isometry3f
shifted (const Eigen::Isometry3f& pose, const Eigen::Vector3f& offset_map)
{
  Eigen::Isometry3f p = pose;
  p.translation () += offset_map;
  return p;
}

} // namespace

TEST (TSDFEvidence, EveryMeasuredPointStaysOccupiedUnderInconsistentPoses)
{
  // The same frame fused at two poses 12 mm apart along the view axis: the averaged surface
  // lies between the two copies, more than a voxel from both at 5 mm voxels. (The box's faces
  // are off the voxel grid, so no point lies on a voxel face where rounding decides.)
  const float vs = 0.005f;
  const AnalyticScene scene = pcl_ge_test::boxScene ({0.0013f, -0.0021f, 0.0517f}, {0.12f, 0.16f, 0.1f});
  const Eigen::Isometry3f pose
    = pcl_ge_test::lookAt (Eigen::Vector3f (0.35f, 0.1f, 0.45f), scene.center, Eigen::Vector3f::UnitZ ());
  Frame a{pcl_ge_test::renderScene (scene, pcl_ge_test::smallCamera (), pose), pose};
  Frame b{a.cloud, shifted (pose, pose.linear ().col (2) * 0.012f)};
  pcl::SparseTSDFVolume volume (params (vs, 4.f));
  integrate (volume, a);
  integrate (volume, b);
  std::vector<Eigen::Vector3f> points = mapPoints (a);
  const std::vector<Eigen::Vector3f> more = mapPoints (b);
  points.insert (points.end (), more.begin (), more.end ());
  ASSERT_GT (points.size (), 2000u);
  // The averaging did erase surface: some points' voxels read free by their distance alone.
  std::size_t erased = 0;
  for (const auto& p : points)
  {
    pcl::TSDFVoxel v;
    ASSERT_TRUE (volume.getVoxel (volume.voxelIndexOf (p), v));
    erased += v.weight > 0.f && v.sdf > 0.5f * std::sqrt (3.f) * vs;
    EXPECT_TRUE (volume.hasEvidence (volume.voxelIndexOf (p)));
  }
  EXPECT_GT (erased, points.size () / 10) << "the two copies should disagree by more than a voxel";
  EXPECT_GT (volume.numEvidenceVoxels (), 0u);
  for (float res : {vs, 0.01f, 0.007f, 0.003f})
    expectPointsOccupied (volume, points, res, "two poses");
}

TEST (TSDFEvidence, SparseDepthKeepsEveryPoint)
{
  // Every 9th pixel only, as from a sparse depth sensor: the fused distance field has gaps
  // but each measured point keeps its cell.
  const float vs = 0.01f;
  const AnalyticScene scene = pcl_ge_test::sphereScene ({0.f, 0.f, 0.1f}, 0.08f);
  std::vector<Frame> frames;
  pcl::SparseTSDFVolume volume (params (vs, 3.f));
  std::vector<Eigen::Vector3f> points;
  for (const auto& pose : pcl_ge_test::posesAround (scene.center, 0.5f, 0.3f, 2))
  {
    Frame f{pcl_ge_test::renderScene (scene, pcl_ge_test::smallCamera (), pose), pose};
    for (std::size_t i = 0; i < f.cloud->size (); ++i)
      if (i % 9 != 0)
        (*f.cloud)[i].x = (*f.cloud)[i].y = (*f.cloud)[i].z = std::numeric_limits<float>::quiet_NaN ();
    integrate (volume, f);
    const auto p = mapPoints (f);
    points.insert (points.end (), p.begin (), p.end ());
  }
  ASSERT_GT (points.size (), 100u);
  for (float res : {vs, 0.02f, 0.013f})
    expectPointsOccupied (volume, points, res, "sparse depth");
}

TEST (TSDFEvidence, EvidenceSurvivesSaveAndLoad)
{
  const float vs = 0.01f;
  const AnalyticScene scene = pcl_ge_test::boxScene ({0.0013f, -0.0021f, 0.0517f}, {0.12f, 0.16f, 0.1f});
  const Eigen::Isometry3f pose
    = pcl_ge_test::lookAt (Eigen::Vector3f (0.35f, 0.1f, 0.45f), scene.center, Eigen::Vector3f::UnitZ ());
  Frame a{pcl_ge_test::renderScene (scene, pcl_ge_test::smallCamera (), pose), pose};
  pcl::SparseTSDFVolume volume (params (vs, 4.f));
  integrate (volume, a);
  integrate (volume, Frame{a.cloud, shifted (pose, pose.linear ().col (2) * 0.02f)});
  const std::string path = (std::filesystem::temp_directory_path ()
                            / ("pcl_ge_evidence_" + std::to_string (::getpid ()) + ".tsdf"))
                             .string ();
  ASSERT_TRUE (volume.save (path)) << volume.getLastError ();
  pcl::SparseTSDFVolume loaded;
  ASSERT_TRUE (loaded.load (path)) << loaded.getLastError ();
  std::filesystem::remove (path);
  EXPECT_EQ (loaded.numEvidenceVoxels (), volume.numEvidenceVoxels ());
  EXPECT_EQ (loaded.numFreeBlocks (), volume.numFreeBlocks ());
  const Eigen::AlignedBox3f region (Eigen::Vector3f (-0.3f, -0.3f, -0.1f),
                                    Eigen::Vector3f (0.3f, 0.3f, 0.4f));
  for (float res : {0.01f, 0.02f})
  {
    std::vector<pcl::OccupancyCell> c1, c2;
    ASSERT_TRUE (volume.getCells (region, res, true, c1));
    ASSERT_TRUE (loaded.getCells (region, res, true, c2));
    EXPECT_EQ (cellSet (c1, false), cellSet (c2, false));
    EXPECT_EQ (cellSet (c1, true), cellSet (c2, true));
  }
}

TEST (TSDFFreeSpace, FreeOnlyWhereARayPassedInFront)
{
  // A box on a floor from two views: every voxel of every touched block, and a grid of
  // points through the scene, checked against the frames. Free must be backed by a ray that
  // passed more than a voxel in front of its depth; voxels behind the surfaces (beyond the
  // band) or outside both frusta must be Unknown even inside allocated blocks; voxels well in
  // front of a measured depth, away from every band, must be Free.
  const float vs = 0.01f, trunc = 2.f * vs;
  AnalyticScene scene = pcl_ge_test::boxScene ({0.f, 0.f, 0.06f}, {0.1f, 0.14f, 0.12f});
  const AnalyticScene floor = pcl_ge_test::planeScene (0.6f, 0.f);
  const int offset = static_cast<int> (scene.vertices.size ());
  scene.vertices.insert (scene.vertices.end (), floor.vertices.begin (), floor.vertices.end ());
  for (const auto& t : floor.triangles)
    scene.triangles.push_back (t + Eigen::Vector3i::Constant (offset));
  std::vector<Frame> frames;
  for (const auto& eye : {Eigen::Vector3f (0.45f, 0.05f, 0.35f), Eigen::Vector3f (0.3f, -0.35f, 0.4f)})
  {
    const Eigen::Isometry3f pose = pcl_ge_test::lookAt (eye, scene.center, Eigen::Vector3f::UnitZ ());
    frames.push_back ({pcl_ge_test::renderScene (scene, pcl_ge_test::smallCamera (), pose), pose});
  }
  pcl::SparseTSDFVolume volume (params (vs, 2.f));
  for (const Frame& f : frames)
    integrate (volume, f);

  const pcl::CameraIntrinsics k = pcl_ge_test::smallCamera ();
  // Some frame's ray (pixel and neighbours) has the point within [d − 2 vs, d + trunc + vs]:
  // the point is in that frame's band, where the averaged distance decides.
  auto near_band = [&] (const Eigen::Vector3f& p_map)
  {
    for (const Frame& f : frames)
    {
      const Eigen::Vector3f c = f.pose.inverse () * p_map;
      if (!(c.z () > 0.f))
        continue;
      const int u = static_cast<int> (std::floor (k.fx * c.x () / c.z () + k.cx + 0.5f));
      const int v = static_cast<int> (std::floor (k.fy * c.y () / c.z () + k.cy + 0.5f));
      for (int dv = -1; dv <= 1; ++dv)
        for (int du = -1; du <= 1; ++du)
        {
          const int uu = u + du, vv = v + dv;
          if (uu < 0 || vv < 0 || uu >= k.width || vv >= k.height)
            continue;
          const float d = (*f.cloud) (uu, vv).z;
          if (std::isfinite (d) && c.z () > d - 2.f * vs && c.z () < d + trunc + vs)
            return true;
        }
    }
    return false;
  };
  std::size_t expected_free = 0, expected_unknown = 0, free_total = 0;
  auto check = [&] (const Eigen::Vector3f& c, bool touched)
  {
    const pcl::CellLabel l = volume.labelAt (c, vs);
    if (l == pcl::CellLabel::FREE)
    {
      ++free_total;
      EXPECT_TRUE (someFrameSeesInFront (frames, c, vs - 1e-4f, 1))
        << "free without a ray passing in front: " << c.transpose ();
    }
    if (noFrameSees (frames, c, trunc + vs, 0.5f * std::sqrt (3.f) * vs))
    {
      expected_unknown += touched;
      EXPECT_EQ (l, pcl::CellLabel::UNKNOWN) << "never seen but " << pcl::cellLabelName (l) << ": "
                                             << c.transpose () << (touched ? " (touched block)" : "");
    }
    else if (touched && scene.distance (c) > 3.f * vs && someFrameSeesInFront (frames, c, 2.f * vs, 0)
             && !near_band (c))
    {
      ++expected_free;
      EXPECT_EQ (l, pcl::CellLabel::FREE)
        << "seen in front but " << pcl::cellLabelName (l) << ": " << c.transpose ();
    }
  };
  for (const Eigen::Vector3i& b : volume.getBlockIndices ())
    for (int z = 0; z < 8; ++z)
      for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 8; ++x)
          check (((b * 8 + Eigen::Vector3i (x, y, z)).cast<float> () + Eigen::Vector3f::Constant (0.5f)) * vs,
                 true);
  for (float z = -0.105f; z < 0.5f; z += 0.02f)
    for (float y = -0.405f; y < 0.4f; y += 0.02f)
      for (float x = -0.405f; x < 0.6f; x += 0.02f)
        check (Eigen::Vector3f (x, y, z), false);
  EXPECT_GT (expected_unknown, 100u) << "the scene should leave unseen voxels inside touched blocks";
  EXPECT_GT (expected_free, 100u);
  EXPECT_GT (free_total, expected_free);
}

namespace
{

std::uint32_t
crc32 (const char* data, std::size_t n)
{
  std::uint32_t crc = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < n; ++i)
  {
    crc ^= static_cast<unsigned char> (data[i]);
    for (int b = 0; b < 8; ++b)
      crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
  }
  return crc ^ 0xFFFFFFFFu;
}

} // namespace

TEST (TSDFFreeSpace, VersionOneFilesStillLoad)
{
  // A saved (version-3) file rewritten in the version-1 layout (docs/volume_format.md: float
  // distance and weight per voxel, no evidence and free masks per block, free blocks as bare
  // keys) loads, with no evidence.
  const float vs = 0.01f;
  const AnalyticScene scene = pcl_ge_test::boxScene ({0.0013f, -0.0021f, 0.0517f}, {0.12f, 0.16f, 0.1f});
  const Eigen::Isometry3f pose
    = pcl_ge_test::lookAt (Eigen::Vector3f (0.35f, 0.1f, 0.45f), scene.center, Eigen::Vector3f::UnitZ ());
  pcl::SparseTSDFVolume volume (params (vs, 4.f));
  integrate (volume, Frame{pcl_ge_test::renderScene (scene, pcl_ge_test::smallCamera (), pose), pose});
  const std::string path
    = (std::filesystem::temp_directory_path () / ("pcl_ge_v1_" + std::to_string (::getpid ()) + ".tsdf"))
        .string ();
  ASSERT_TRUE (volume.save (path));
  std::vector<char> v3;
  {
    std::ifstream in (path, std::ios::binary);
    v3.assign (std::istreambuf_iterator<char> (in), std::istreambuf_iterator<char> ());
  }
  std::uint64_t blocks = 0, frees = 0;
  std::memcpy (&blocks, &v3[44], 8);
  std::memcpy (&frees, &v3[52], 8);
  ASSERT_EQ (blocks, volume.numBlocks ());
  // Version 3 without colour: 68-byte header, 20 + 3·512 + 128 bytes per block.
  const std::size_t block3 = 20 + 3 * 512 + 128;
  ASSERT_EQ (v3.size (), 68 + blocks * block3 + frees * 72 + 4);
  std::vector<char> v1 (v3.begin (), v3.begin () + 60);
  const std::uint32_t one = 1;
  std::memcpy (&v1[8], &one, 4);
  for (std::uint64_t b = 0; b < blocks; ++b)
  {
    const auto at = v3.begin () + 68 + b * block3;
    v1.insert (v1.end (), at, at + 20); // index and stamp
    Eigen::Vector3i index;
    std::memcpy (index.data (), &*at, 12);
    const pcl::TSDFBlock* block = volume.findBlock (index);
    ASSERT_NE (block, nullptr);
    for (int i = 0; i < pcl::TSDFBlock::kVoxels; ++i)
    {
      const pcl::TSDFVoxel v = block->voxel (i);
      const char* bytes[2]
        = {reinterpret_cast<const char*> (&v.sdf), reinterpret_cast<const char*> (&v.weight)};
      for (const char* f : bytes)
        v1.insert (v1.end (), f, f + 4);
    }
  }
  for (std::uint64_t f = 0; f < frees; ++f)
  {
    const auto at = v3.begin () + 68 + blocks * block3 + f * 72;
    v1.insert (v1.end (), at, at + 8);
  }
  const std::uint32_t crc = crc32 (v1.data (), v1.size ());
  v1.resize (v1.size () + 4);
  std::memcpy (&v1[v1.size () - 4], &crc, 4);
  {
    std::ofstream out (path, std::ios::binary | std::ios::trunc);
    out.write (v1.data (), static_cast<std::streamsize> (v1.size ()));
  }
  pcl::SparseTSDFVolume loaded;
  EXPECT_TRUE (loaded.load (path)) << loaded.getLastError ();
  std::filesystem::remove (path);
  EXPECT_EQ (loaded.numBlocks (), volume.numBlocks ());
  EXPECT_EQ (loaded.numEvidenceVoxels (), 0u);
  // The fused surface itself is still there.
  EXPECT_EQ (loaded.labelAt ({0.f, 0.f, 0.1f}, vs), pcl::CellLabel::BACKGROUND);
}

// ---------------------------------------------------------------------- semantic map
TEST (MultiTSDFMapEvidence, EveryLabelledPointKeepsItsInstanceLabel)
{
  const auto scene = pcl_ge_test::shelfScene ();
  pcl::MultiTSDFMap::Parameters p;
  pcl::MultiTSDFMap map (p);
  const auto views = pcl_ge_test::frontViews (2);
  std::vector<pcl::PointCloud<pcl::PointXYZL>::Ptr> clouds;
  for (std::size_t f = 0; f < views.size (); ++f)
  {
    // The second view's pose is off by 8 mm (an inconsistent pose).
    auto cloud = pcl_ge_test::renderLabelled (scene, pcl_ge_test::kCamera, views[f], 0.001f,
                                              static_cast<unsigned> (f + 1));
    Eigen::Isometry3f pose = views[f];
    if (f == 1)
      pose.translation () += Eigen::Vector3f (0.f, 0.006f, -0.005f);
    map.setInputCloud<pcl::PointXYZL> (cloud);
    map.setIntrinsics (pcl_ge_test::kCamera);
    map.setSensorPose (pose);
    ASSERT_TRUE (map.integrate ()) << map.getLastError ();
    for (auto& pt : *cloud)
      if (std::isfinite (pt.z))
        pt.getVector3fMap () = pose * pt.getVector3fMap ();
    clouds.push_back (cloud);
  }
  for (const std::uint32_t id : map.getInstanceIds ())
  {
    ASSERT_TRUE (map.setTargetInstance (id));
    std::size_t target_points = 0, wrong = 0;
    for (const auto& cloud : clouds)
      for (const auto& pt : *cloud)
      {
        if (!std::isfinite (pt.z) || pt.label != id)
          continue;
        ++target_points;
        wrong += map.labelAt (pt.getVector3fMap (), 0.01f) != pcl::CellLabel::TARGET;
      }
    EXPECT_GT (target_points, 0u) << "instance " << id << " should be the label it was fused from";
    EXPECT_EQ (wrong, 0u) << "instance " << id << ": " << wrong << " of " << target_points
                          << " of its measured points are not in Target cells";
    // The target's surface points: inside the region, near the true object.
    std::vector<Eigen::Vector3f> surface;
    const Eigen::AlignedBox3f region = map.getInstance (id)->point_bounds;
    map.getTargetSurfacePoints (region, surface);
    EXPECT_GT (surface.size (), 50u) << "instance " << id;
    const auto obj = std::find_if (scene.objects.begin (), scene.objects.end (),
                                   [&] (const pcl_ge_test::SceneObject& o) { return o.label == id; });
    ASSERT_NE (obj, scene.objects.end ());
    std::size_t far = 0;
    for (const auto& q : surface)
    {
      EXPECT_TRUE (region.contains (q));
      // Zero crossings and measured points: within the pose error (8 mm) and the depth noise;
      // 2 cm is a loose bound.
      far += obj->distance (q) > 0.02f;
    }
    EXPECT_EQ (far, 0u) << "instance " << id << ": " << far << " of " << surface.size ()
                        << " surface points are far from the object";
  }
  map.clearTargetInstance ();
  std::vector<Eigen::Vector3f> none;
  map.getTargetSurfacePoints (map.bounds (), none);
  EXPECT_TRUE (none.empty ());
  // Every measured point of every fused frame is in an occupied cell (any label).
  std::vector<Eigen::Vector3f> all;
  for (const auto& cloud : clouds)
    for (const auto& pt : *cloud)
      if (std::isfinite (pt.z))
        all.push_back (pt.getVector3fMap ());
  expectPointsOccupied (map, all, 0.01f, "semantic map");
}

TEST (MultiTSDFMapEvidence, PointsOfSegmentsWithoutAnInstanceStayOccupied)
{
  // Segments too small for an instance only carve the background; their measured points must
  // still be occupied (as background evidence). Here every segment is too small.
  const auto scene = pcl_ge_test::shelfScene ();
  pcl::MultiTSDFMap::Parameters p;
  p.label_mode = pcl::InstanceLabelMode::PER_FRAME_SEGMENTS;
  p.min_segment_pixels = std::size_t (1) << 30;
  pcl::MultiTSDFMap map (p);
  const Eigen::Isometry3f pose = pcl_ge_test::frontViews (1)[0];
  auto cloud = pcl_ge_test::renderLabelled (scene, pcl_ge_test::kCamera, pose, 0.001f, 1u);
  map.setInputCloud<pcl::PointXYZL> (cloud);
  map.setIntrinsics (pcl_ge_test::kCamera);
  map.setSensorPose (pose);
  ASSERT_TRUE (map.integrate ()) << map.getLastError ();
  EXPECT_EQ (map.numInstances (), 0u);
  ASSERT_FALSE (map.getLastAssociation ().ignored_segments.empty ());
  std::vector<Eigen::Vector3f> object_points;
  for (const auto& pt : *cloud)
    if (std::isfinite (pt.z) && pt.label != p.background_label)
      object_points.push_back (pose * pt.getVector3fMap ());
  ASSERT_GT (object_points.size (), 1000u);
  expectPointsOccupied (map, object_points, 0.01f, "ignored segments");
}

// ------------------------------------------------------------------------- real data
TEST (TSDFEvidence, RedKitchenWithPerturbedPosesKeepsEveryDepthPoint)
{
  // Real Kinect frames whose poses are perturbed by a few millimetres (and a few tenths of a
  // degree): the fused surface drifts between the copies, the evidence voxels must still
  // hold every measured point of every fused frame.
  PCL_GE_REQUIRE_DATA ("7scenes_redkitchen/frames");
  pcl::FrameSequence seq;
  seq.setStride (10);
  seq.setMaxFrames (4);
  ASSERT_TRUE (seq.openDepthDirectory (pcl_ge_test::dataPath ("7scenes_redkitchen/frames"),
                                       pcl::CameraIntrinsics (585.f, 585.f, 320.f, 240.f, 640, 480), 1000.f))
    << seq.getLastError ();
  const float vs = 0.01f;
  pcl::SparseTSDFVolume::Parameters p = params (vs, 4.f);
  pcl::SparseTSDFVolume volume (p);
  const unsigned seed = 7;
  std::mt19937 rng (seed);
  std::uniform_real_distribution<float> shift (-0.004f, 0.004f), turn (-0.005f, 0.005f);
  std::vector<Eigen::Vector3f> points;
  pcl::SensorFrame f;
  for (std::size_t i = 0; i < seq.size (); ++i)
  {
    ASSERT_TRUE (seq.readFrame (i, f)) << seq.getLastError ();
    Eigen::Isometry3f pose = f.camera_to_map;
    pose.translation () += Eigen::Vector3f (shift (rng), shift (rng), shift (rng));
    const Eigen::Matrix3f wobble = (Eigen::AngleAxisf (turn (rng), Eigen::Vector3f::UnitX ())
                                    * Eigen::AngleAxisf (turn (rng), Eigen::Vector3f::UnitY ()))
                                     .toRotationMatrix ();
    // Orthonormal to float precision, as integrate() makes every pose.
    pose.linear ()
      = Eigen::Quaternionf (wobble * f.camera_to_map.linear ()).normalized ().toRotationMatrix ();
    volume.setInputCloud<pcl::PointXYZRGBL> (f.cloud);
    volume.setIntrinsics (f.intrinsics);
    volume.setSensorPose (pose);
    ASSERT_TRUE (volume.integrate ()) << volume.getLastError ();
    for (const auto& q : *f.cloud)
      if (std::isfinite (q.z) && q.z >= p.min_depth && q.z <= p.max_depth)
        points.push_back (pose * q.getVector3fMap ());
  }
  ASSERT_GT (points.size (), 500000u);
  std::size_t erased = 0, missing = 0, on_face = 0;
  for (const auto& q : points)
  {
    pcl::TSDFVoxel v;
    if (volume.getVoxel (volume.voxelIndexOf (q), v) && v.weight > 0.f && v.sdf > 0.5f * std::sqrt (3.f) * vs)
      ++erased;
    if (volume.labelAt (q, vs) == pcl::CellLabel::BACKGROUND)
      continue;
    // The volume back-projects the pixel itself: a point within float rounding (here 10 µm)
    // of a cell face may land in the neighbouring cell.
    const Eigen::Vector3f r = q / vs - (q / vs).array ().floor ().matrix ();
    if ((r.array () < 1e-3f).any () || (r.array () > 1.f - 1e-3f).any ())
      ++on_face;
    else
      ++missing;
  }
  std::printf ("redkitchen, 4 frames, poses perturbed (seed %u): %zu points, %zu in voxels the averaged "
               "distance alone reads free, %zu not in an occupied cell, %zu on a cell face; %zu evidence "
               "voxels\n",
               seed, points.size (), erased, missing, on_face, volume.numEvidenceVoxels ());
  EXPECT_GT (erased, 0u) << "the perturbation should move the fused surface off some points";
  EXPECT_EQ (missing, 0u);
  EXPECT_LT (on_face, points.size () / 100);
}

TEST (MultiTSDFMapMeasuredPoints, AreTheFramesOwnPointsThinnedAndSurviveSaveAndLoad)
{
  // Coarse 10 mm instance voxels: an evidence voxel's centre can lie 8.7 mm from the point that
  // marked it, so contact needs the measurements themselves. The reference is the test's own
  // rendered clouds, moved to the map frame.
  const auto scene = pcl_ge_test::shelfScene ();
  pcl::MultiTSDFMap::Parameters p;
  p.instance = pcl::MultiTSDFMap::Parameters::makeVolume (0.01f, 0.04f);
  pcl::MultiTSDFMap map (p);
  const float spacing = map.measuredPointSpacing ();
  EXPECT_FLOAT_EQ (spacing, 0.0025f) << "default: a quarter of the instance voxel";
  std::map<std::uint32_t, std::vector<Eigen::Vector3f>> measured; // label -> map-frame points
  const auto views = pcl_ge_test::frontViews (2);
  for (std::size_t f = 0; f < views.size (); ++f)
  {
    auto cloud = pcl_ge_test::renderLabelled (scene, pcl_ge_test::kCamera, views[f], 0.001f,
                                              static_cast<unsigned> (f + 7));
    map.setInputCloud<pcl::PointXYZL> (cloud);
    map.setIntrinsics (pcl_ge_test::kCamera);
    map.setSensorPose (views[f]);
    ASSERT_TRUE (map.integrate ()) << map.getLastError ();
    for (const auto& pt : *cloud)
      if (std::isfinite (pt.z) && pt.label != p.background_label)
        measured[pt.label].push_back (views[f] * pt.getVector3fMap ());
  }
  ASSERT_FALSE (map.getInstanceIds ().empty ());
  for (const std::uint32_t id : map.getInstanceIds ())
  {
    const pcl::MeasuredPointSet& kept = map.getInstance (id)->measured_points;
    const std::vector<Eigen::Vector3f>& reference = measured[id];
    ASSERT_FALSE (reference.empty ()) << "instance " << id;
    ASSERT_FALSE (kept.empty ()) << "instance " << id;
    EXPECT_LT (kept.size (), reference.size ()) << "instance " << id << " should be thinned";
    // Every kept point is one of the frames' measurements (up to float rounding of the two
    // back-projections, 0.1 mm), and no two share a thinning cell.
    std::set<std::tuple<int, int, int>> cells;
    std::size_t not_measured = 0;
    for (const Eigen::Vector3f& q : kept.getPoints ())
    {
      const Eigen::Vector3i c = (q / spacing).array ().floor ().cast<int> ();
      EXPECT_TRUE (cells.insert ({c.x (), c.y (), c.z ()}).second) << "two points in one cell";
      bool found = false;
      for (const Eigen::Vector3f& m : reference)
        if ((m - q).squaredNorm () < 1e-8f)
        {
          found = true;
          break;
        }
      not_measured += !found;
    }
    EXPECT_EQ (not_measured, 0u) << "instance " << id << ": " << not_measured << " of " << kept.size ()
                                 << " kept points are no measurement of the instance";
    // Every measurement has a kept point in its own cell (the first one that fell there).
    std::size_t uncovered = 0;
    for (const Eigen::Vector3f& m : reference)
    {
      const Eigen::Vector3i c = (m / spacing).array ().floor ().cast<int> ();
      uncovered += !cells.count ({c.x (), c.y (), c.z ()});
    }
    // Pixels outside the instance map's depth range are not kept; here all lie inside.
    EXPECT_EQ (uncovered, 0u) << "instance " << id;
    // They are part of the target's surface points.
    ASSERT_TRUE (map.setTargetInstance (id));
    std::vector<Eigen::Vector3f> surface;
    map.getTargetSurfacePoints (map.getInstance (id)->point_bounds, surface);
    std::size_t missing = 0;
    for (const Eigen::Vector3f& q : kept.getPoints ())
      missing += std::find_if (surface.begin (), surface.end (),
                               [&] (const Eigen::Vector3f& s) { return (s - q).squaredNorm () == 0.f; })
                 == surface.end ();
    EXPECT_EQ (missing, 0u) << "instance " << id;
  }

  // Save and load keep them exactly; damaged points files are refused with their name.
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path () / ("pcl_ge_points_" + std::to_string (::getpid ()));
  fs::remove_all (dir);
  ASSERT_TRUE (map.save (dir.string ())) << map.getLastError ();
  {
    pcl::MultiTSDFMap loaded;
    ASSERT_TRUE (loaded.load (dir.string ())) << loaded.getLastError ();
    EXPECT_FLOAT_EQ (loaded.measuredPointSpacing (), spacing);
    for (const std::uint32_t id : map.getInstanceIds ())
    {
      ASSERT_TRUE (loaded.hasInstance (id));
      EXPECT_EQ (loaded.getInstance (id)->measured_points.getPoints (),
                 map.getInstance (id)->measured_points.getPoints ())
        << "instance " << id;
    }
  }
  const std::uint32_t first = map.getInstanceIds ().front ();
  const fs::path points_file = dir / ("instance_" + std::to_string (first) + ".points");
  ASSERT_TRUE (fs::exists (points_file));
  std::string bytes;
  {
    std::ifstream in (points_file, std::ios::binary);
    bytes.assign (std::istreambuf_iterator<char> (in), std::istreambuf_iterator<char> ());
  }
  auto expect_refused = [&] (const std::string& content, const std::string& why)
  {
    {
      std::ofstream out (points_file, std::ios::binary | std::ios::trunc);
      out << content;
    }
    pcl::MultiTSDFMap loaded;
    EXPECT_FALSE (loaded.load (dir.string ())) << why;
    EXPECT_NE (loaded.getLastError ().find (points_file.filename ().string ()), std::string::npos)
      << why << ": " << loaded.getLastError ();
  };
  std::string flipped = bytes;
  flipped[bytes.size () / 2] ^= 0x10;
  expect_refused (flipped, "a flipped byte");
  expect_refused (bytes.substr (0, bytes.size () - 7), "a truncated file");
  std::string huge = bytes;
  const std::uint64_t absurd = std::uint64_t (1) << 60;
  std::memcpy (&huge[16], &absurd, sizeof (absurd));
  expect_refused (huge, "a count the size does not hold");
  fs::remove_all (dir);
}
