// TSDFMesher, SurfaceRaycaster and the packet path of RaycastScene; accuracy on analytic
// scenes (plane, sphere, box, thin-walled cup).
#include <pcl_grasp_envelope/raycast/raycast_scene.h>
#include <pcl_grasp_envelope/tsdf/sparse_tsdf_volume.h>
#include <pcl_grasp_envelope/tsdf/surface_raycaster.h>
#include <pcl_grasp_envelope/tsdf/tsdf_mesher.h>

#include <pcl/exceptions.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <map>
#include <random>
#include <set>
#include <tuple>
#include <unistd.h>

#include "support/tsdf_scenes.h"

using pcl_ge_test::AnalyticScene;

namespace
{

pcl::SparseTSDFVolume::Ptr
fused (const AnalyticScene& scene, const std::vector<Eigen::Isometry3f>& poses, float voxel,
       float trunc_voxels = 4.f, const pcl::CameraIntrinsics& k = pcl_ge_test::smallCamera ())
{
  pcl::SparseTSDFVolume::Parameters p;
  p.voxel_size = voxel;
  p.truncation_distance = trunc_voxels * voxel;
  pcl::SparseTSDFVolume::Ptr volume (new pcl::SparseTSDFVolume (p));
  volume->setIntrinsics (k);
  for (const auto& pose : poses)
  {
    volume->setInputCloud<pcl::PointXYZ> (pcl_ge_test::renderScene (scene, k, pose));
    volume->setSensorPose (pose);
    EXPECT_TRUE (volume->integrate ());
  }
  return volume;
}

// Cameras all around, above and below an object (one from straight above, into a cup, and
// one from straight below, so closed objects are seen whole).
std::vector<Eigen::Isometry3f>
aroundPoses (const Eigen::Vector3f& c, float radius)
{
  auto poses = pcl_ge_test::posesAround (c, radius, 0.5f * radius, 6);
  auto low = pcl_ge_test::posesAround (c, radius, -0.3f * radius, 4, 0.4f);
  poses.insert (poses.end (), low.begin (), low.end ());
  poses.push_back (pcl_ge_test::lookAt (c + Eigen::Vector3f (0.05f, 0.f, radius), c));
  poses.push_back (pcl_ge_test::lookAt (c - Eigen::Vector3f (0.05f, 0.f, radius), c));
  return poses;
}

float
rmsToSurface (const pcl::TSDFMesher& mesher, const AnalyticScene& scene, std::size_t& count)
{
  std::vector<Eigen::Vector3f> v;
  std::vector<Eigen::Vector3i> t;
  mesher.getWeldedMesh (v, t);
  double sum = 0.0;
  for (const auto& p : v)
  {
    const double d = scene.distance (p);
    sum += d * d;
  }
  count = v.size ();
  return v.empty () ? INFINITY : static_cast<float> (std::sqrt (sum / v.size ()));
}

} // namespace

// ------------------------------------------------------------------------------ mesher
TEST (TSDFMesher, MatchesThePerCubeReference)
{
  const AnalyticScene sphere = pcl_ge_test::sphereScene ({0.f, 0.f, 0.2f}, 0.12f);
  auto volume = fused (sphere, aroundPoses (sphere.center, 0.6f), 0.01f);
  pcl::TSDFMesher mesher;
  mesher.setInputVolume (volume);
  mesher.update ();
  std::vector<Eigen::Vector3f> v;
  std::vector<Eigen::Vector3i> t;
  mesher.getWeldedMesh (v, t);
  std::vector<Eigen::Vector3f> soup;
  pcl::grasp_envelope::reference::marchingCubesSoup (*volume, soup);
  ASSERT_EQ (soup.size (), 3 * t.size ());
  // Each of our triangles has a reference triangle with the same vertices in the same cyclic
  // order (vertices are computed the same way up to float rounding of the interpolation):
  // candidates come from a hash of centroids on a 0.1 mm grid, neighbouring cells included.
  auto cell = [] (const Eigen::Vector3f& c)
  {
    const Eigen::Vector3i q = (c / 1e-4f).array ().floor ().cast<int> ();
    return std::make_tuple (q.x (), q.y (), q.z ());
  };
  std::map<std::tuple<int, int, int>, std::vector<std::size_t>> by_cell;
  for (std::size_t i = 0; i < soup.size (); i += 3)
    by_cell[cell ((soup[i] + soup[i + 1] + soup[i + 2]) / 3.f)].push_back (i);
  std::size_t matched = 0;
  for (const auto& tri : t)
  {
    const Eigen::Vector3f a = v[tri[0]], b = v[tri[1]], c = v[tri[2]];
    const auto [cx, cy, cz] = cell ((a + b + c) / 3.f);
    bool found = false;
    for (int dx = -1; dx <= 1 && !found; ++dx)
      for (int dy = -1; dy <= 1 && !found; ++dy)
        for (int dz = -1; dz <= 1 && !found; ++dz)
        {
          auto it = by_cell.find ({cx + dx, cy + dy, cz + dz});
          if (it == by_cell.end ())
            continue;
          for (std::size_t i : it->second)
            for (int r = 0; r < 3 && !found; ++r)
            {
              const float err = std::max ({(soup[i + r] - a).cwiseAbs ().maxCoeff (),
                                           (soup[i + (r + 1) % 3] - b).cwiseAbs ().maxCoeff (),
                                           (soup[i + (r + 2) % 3] - c).cwiseAbs ().maxCoeff ()});
              found = err < 1e-5f;
            }
        }
    matched += found;
  }
  const std::size_t ours_size = t.size ();
  EXPECT_EQ (matched, ours_size);
}

TEST (TSDFMesher, WeldedSphereIsClosedAndOriented)
{
  const AnalyticScene sphere = pcl_ge_test::sphereScene ({0.f, 0.f, 0.2f}, 0.12f);
  auto volume = fused (sphere, aroundPoses (sphere.center, 0.6f), 0.01f);
  pcl::TSDFMesher mesher;
  mesher.setInputVolume (volume);
  mesher.update ();
  std::vector<Eigen::Vector3f> v, n;
  std::vector<Eigen::Vector3i> t;
  mesher.getWeldedMesh (v, t, &n);
  ASSERT_GT (t.size (), 1000u);
  // Every edge shared by exactly two triangles, in opposite directions: closed across
  // block borders.
  std::map<std::pair<int, int>, int> directed;
  for (const auto& tri : t)
    for (int e = 0; e < 3; ++e)
      ++directed[{tri[e], tri[(e + 1) % 3]}];
  std::size_t open = 0;
  for (const auto& kv : directed)
    if (kv.second != 1 || !directed.count ({kv.first.second, kv.first.first}))
      ++open;
  EXPECT_EQ (open, 0u);
  // Normals point away from the centre (to free space).
  std::size_t outward = 0;
  for (std::size_t i = 0; i < v.size (); ++i)
    outward += n[i].dot ((v[i] - sphere.center).normalized ()) > 0.8f;
  EXPECT_GT (outward, v.size () * 98 / 100);
}

TEST (TSDFMesher, IncrementalUpdateEqualsMeshingFromScratch)
{
  const AnalyticScene box = pcl_ge_test::boxScene ({0.f, 0.f, 0.1f}, {0.2f, 0.3f, 0.2f});
  const auto poses = aroundPoses (box.center, 0.7f);
  const pcl::CameraIntrinsics k = pcl_ge_test::smallCamera ();
  pcl::SparseTSDFVolume::Parameters p;
  p.voxel_size = 0.01f;
  p.truncation_distance = 0.04f;
  pcl::SparseTSDFVolume::Ptr volume (new pcl::SparseTSDFVolume (p));
  volume->setIntrinsics (k);
  pcl::TSDFMesher incremental;
  incremental.setInputVolume (volume);
  std::size_t last_remeshed = 0;
  for (const auto& pose : poses)
  {
    volume->setInputCloud<pcl::PointXYZ> (pcl_ge_test::renderScene (box, k, pose));
    volume->setSensorPose (pose);
    ASSERT_TRUE (volume->integrate ());
    last_remeshed = incremental.update ();
  }
  EXPECT_LT (last_remeshed, volume->numBlocks ()) << "the last view re-meshes only what it changed";
  EXPECT_EQ (incremental.update (), 0u) << "nothing changed";
  pcl::TSDFMesher scratch;
  scratch.setInputVolume (volume);
  scratch.update ();
  std::vector<Eigen::Vector3f> va, vb;
  std::vector<Eigen::Vector3i> ta, tb;
  incremental.getWeldedMesh (va, ta);
  scratch.getWeldedMesh (vb, tb);
  EXPECT_EQ (va, vb);
  EXPECT_EQ (ta, tb);
}

TEST (TSDFMesher, ExportsPlyVtkPcdWithColorsAndNormals)
{
  auto volume = fused (pcl_ge_test::planeScene (1.f, 0.f),
                       {pcl_ge_test::lookAt ({0.1f, 0.f, 0.8f}, {0.f, 0.f, 0.f})}, 0.01f);
  pcl::TSDFMesher mesher;
  mesher.setInputVolume (volume);
  mesher.update ();
  pcl::PolygonMesh mesh;
  mesher.getMesh (mesh);
  ASSERT_GT (mesh.polygons.size (), 100u);
  const std::string base
    = (std::filesystem::temp_directory_path () / ("pcl_ge_mesh_" + std::to_string (::getpid ()))).string ();
  for (const std::string ext : {".ply", ".vtk", ".pcd"})
    EXPECT_TRUE (pcl::saveMesh (base + ext, mesh)) << ext;
  pcl::PolygonMesh back;
  ASSERT_EQ (pcl::io::loadPLYFile (base + ".ply", back), 0);
  EXPECT_EQ (back.polygons.size (), mesh.polygons.size ());
  EXPECT_EQ (back.cloud.width * back.cloud.height, mesh.cloud.width * mesh.cloud.height);
  pcl::PointCloud<pcl::PointXYZRGBNormal> cloud;
  ASSERT_EQ (pcl::io::loadPCDFile (base + ".pcd", cloud), 0);
  EXPECT_EQ (cloud.size (), mesh.cloud.width * mesh.cloud.height);
  EXPECT_GT (cloud[0].normal_z, 0.9f);
  EXPECT_GT (std::filesystem::file_size (base + ".vtk"), 1000u);
  EXPECT_FALSE (pcl::saveMesh (base + ".xyz", mesh));
  for (const std::string ext : {".ply", ".vtk", ".pcd"})
    std::filesystem::remove (base + ext);
}

// ---------------------------------------------------------------- accuracy (analytic)
struct AccuracyCase
{
  AnalyticScene scene;
  float camera_distance;
};

class TSDFAccuracy : public ::testing::TestWithParam<int>
{
};

TEST_P (TSDFAccuracy, FusedSurfaceWithinHalfAVoxelRms)
{
  const float vs = 0.01f;
  std::vector<AccuracyCase> cases = {{pcl_ge_test::planeScene (2.f, 0.f), 0.8f},
                                     {pcl_ge_test::sphereScene ({0.f, 0.f, 0.2f}, 0.12f), 0.6f},
                                     {pcl_ge_test::boxScene ({0.f, 0.f, 0.1f}, {0.2f, 0.3f, 0.2f}), 0.7f},
                                     {pcl_ge_test::cupScene ({0.f, 0.f}, 0.06f, 0.12f, 2 * vs), 0.45f}};
  const AccuracyCase& c = cases[GetParam ()];
  std::vector<Eigen::Isometry3f> poses;
  if (c.scene.name == "plane")
    poses = {pcl_ge_test::lookAt ({0.3f, 0.f, 0.8f}, {0.f, 0.f, 0.f}),
             pcl_ge_test::lookAt ({-0.2f, 0.3f, 0.7f}, {0.f, 0.f, 0.f}),
             pcl_ge_test::lookAt ({0.f, -0.3f, 0.9f}, {0.05f, 0.f, 0.f})};
  else
    poses = aroundPoses (c.scene.center, c.camera_distance);
  auto volume = fused (c.scene, poses, vs);
  pcl::TSDFMesher mesher;
  mesher.setInputVolume (volume);
  mesher.update ();
  std::size_t n = 0;
  const float rms = rmsToSurface (mesher, c.scene, n);
  EXPECT_GT (n, 200u) << c.scene.name;
  EXPECT_LE (rms, 0.5f * vs) << c.scene.name << ": RMS " << rms * 1000 << " mm over " << n << " vertices";
  RecordProperty ("rms_mm", std::to_string (rms * 1000));
}

INSTANTIATE_TEST_SUITE_P (
  AnalyticScenes, TSDFAccuracy, ::testing::Values (0, 1, 2, 3),
  [] (const ::testing::TestParamInfo<int>& info) {
    return std::string (std::array<const char*, 4>{"Plane", "Sphere", "Box", "ThinWalledCup"}[info.param]);
  });

TEST (TSDFAccuracy, ThinCupWallSurvivesAsTwoSurfaces)
{
  // A wall two voxels thick, seen from outside and from above (inside): both its faces
  // are in the mesh, and the wall is occupied along its whole height.
  const float vs = 0.01f, outer = 0.06f, wall = 2 * vs, height = 0.12f;
  const AnalyticScene cup = pcl_ge_test::cupScene ({0.f, 0.f}, outer, height, wall);
  auto volume = fused (cup, aroundPoses (cup.center, 0.45f), vs);
  pcl::TSDFMesher mesher;
  mesher.setInputVolume (volume);
  mesher.update ();
  std::vector<Eigen::Vector3f> v;
  std::vector<Eigen::Vector3i> t;
  mesher.getWeldedMesh (v, t);
  std::size_t near_outer = 0, near_inner = 0;
  for (const auto& p : v)
  {
    if (p.z () < 0.04f || p.z () > 0.1f)
      continue;
    const float r = p.head<2> ().norm ();
    near_outer += std::abs (r - outer) < 0.5f * vs;
    near_inner += std::abs (r - (outer - wall)) < 0.5f * vs;
  }
  EXPECT_GT (near_outer, 50u);
  EXPECT_GT (near_inner, 50u);
  // The wall's middle is occupied all around at half height.
  int occupied = 0;
  for (int i = 0; i < 36; ++i)
  {
    const float a = 2.f * 3.14159265f * i / 36;
    const float r = outer - 0.5f * wall;
    occupied
      += volume->labelAt ({r * std::cos (a), r * std::sin (a), 0.07f}, vs) == pcl::CellLabel::BACKGROUND;
  }
  EXPECT_EQ (occupied, 36);
  // And the cup's inside, at the axis, is free.
  EXPECT_EQ (volume->labelAt ({0.f, 0.f, 0.08f}, vs), pcl::CellLabel::FREE);
}

// --------------------------------------------------------------------------- raycast
TEST (RaycastScene, PacketsMatchSingleRays)
{
  const AnalyticScene sphere = pcl_ge_test::sphereScene ({0.f, 0.f, 0.2f}, 0.12f);
  pcl::RaycastScene scene;
  scene.addMesh (sphere.vertices, sphere.triangles, 7);
  scene.commit ();
  // An image size that is not a multiple of the 4 × 4 tile.
  const pcl::CameraIntrinsics k (120.f, 120.f, 70.f, 50.f, 141, 103);
  const Eigen::Isometry3f pose = pcl_ge_test::lookAt ({0.5f, 0.2f, 0.4f}, sphere.center);
  std::vector<pcl::RaycastScene::Hit> packet, single;
  scene.castCamera (k, pose, packet);
  std::vector<pcl::RaycastScene::Ray> rays (static_cast<std::size_t> (k.width) * k.height);
  for (int v = 0; v < k.height; ++v)
    for (int u = 0; u < k.width; ++u)
    {
      pcl::RaycastScene::Ray& r = rays[static_cast<std::size_t> (v) * k.width + u];
      r.origin = pose.translation ();
      r.direction = pose.linear () * Eigen::Vector3f ((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.f);
    }
  scene.castRays (rays, single);
  ASSERT_EQ (packet.size (), single.size ());
  std::size_t hits = 0;
  for (std::size_t i = 0; i < packet.size (); ++i)
  {
    ASSERT_EQ (packet[i].hit (), single[i].hit ()) << "pixel " << i;
    if (!packet[i].hit ())
      continue;
    ++hits;
    EXPECT_NEAR (packet[i].t, single[i].t, 1e-5f);
    EXPECT_EQ (packet[i].primitive_id, single[i].primitive_id);
    EXPECT_EQ (packet[i].user_id, 7u);
  }
  EXPECT_GT (hits, 1000u);
  std::vector<float> depth;
  std::vector<std::uint32_t> ids;
  scene.castCameraImages (k, pose, depth, nullptr, &ids);
  for (std::size_t i = 0; i < packet.size (); ++i)
  {
    EXPECT_EQ (std::isfinite (depth[i]), packet[i].hit ());
    EXPECT_EQ (ids[i], packet[i].hit () ? 7u : 0u);
  }
}

TEST (SurfaceRaycaster, AgreesWithRayMarchingWithinOneVoxel)
{
  const float vs = 0.01f;
  for (const AnalyticScene& scene : {pcl_ge_test::sphereScene ({0.f, 0.f, 0.2f}, 0.12f),
                                     pcl_ge_test::cupScene ({0.f, 0.f}, 0.06f, 0.12f, 2 * vs)})
  {
    auto volume = fused (scene, aroundPoses (scene.center, 0.5f), vs);
    pcl::SurfaceRaycaster caster;
    caster.setInputVolume (volume);
    caster.update ();
    EXPECT_GT (caster.numGeometries (), 10u);
    const pcl::CameraIntrinsics k = pcl_ge_test::smallCamera ();
    for (const auto& pose :
         {pcl_ge_test::lookAt (scene.center + Eigen::Vector3f (0.4f, 0.1f, 0.3f), scene.center),
          pcl_ge_test::lookAt (scene.center + Eigen::Vector3f (-0.3f, -0.3f, 0.2f), scene.center)})
    {
      pcl::PointCloud<pcl::PointNormal> embree, march;
      caster.render (k, pose, embree);
      pcl::grasp_envelope::reference::raymarchTSDF (*volume, k, pose, march);
      ASSERT_TRUE (embree.isOrganized ());
      std::size_t both = 0, agree = 0, only_one = 0, normals_agree = 0;
      for (std::size_t i = 0; i < embree.size (); ++i)
      {
        const bool a = std::isfinite (embree[i].z), b = std::isfinite (march[i].z);
        if (a != b)
          ++only_one;
        if (!a || !b)
          continue;
        ++both;
        agree += std::abs (embree[i].z - march[i].z) <= vs;
        normals_agree += embree[i].getNormalVector3fMap ().dot (march[i].getNormalVector3fMap ()) > 0.7f;
      }
      EXPECT_GT (both, 1000u) << scene.name;
      EXPECT_GE (agree, both * 99 / 100) << scene.name;
      EXPECT_GE (normals_agree, both * 95 / 100) << scene.name;
      // Silhouettes may differ by a pixel.
      EXPECT_LT (only_one, both / 20) << scene.name;
      // Rendered depth is close to the true surface.
      std::size_t close = 0;
      for (std::size_t i = 0; i < embree.size (); ++i)
        if (std::isfinite (embree[i].z))
          close += scene.distance (pose * embree[i].getVector3fMap ()) < vs;
      EXPECT_GE (close, both * 99 / 100) << scene.name;
    }
  }
}

// The z-buffer against Embree's watertight ray–triangle traversal of the same block meshes
// (an implementation sharing no code with it): the same first hits. Measured on these 12 views
// (10 mm, 160 × 120 and 640 × 480, 1 400 – 82 000 hit pixels each): hit sets identical, depth
// differences ≤ 1.1e-5 m, normals differing (dot < 0.9999: a ray through an edge shared by two
// triangles, each method taking one) on ≤ 1 pixel. Bounds: 1 pixel in 10^3 for the hit sets
// and the normals, ~10× the measured depth difference.
TEST (SurfaceRaycaster, ZBufferEqualsEmbreeOnTheSameMeshes)
{
  const float vs = 0.01f;
  for (const AnalyticScene& scene : {pcl_ge_test::sphereScene ({0.f, 0.f, 0.2f}, 0.12f),
                                     pcl_ge_test::cupScene ({0.f, 0.f}, 0.06f, 0.12f, 2 * vs)})
  {
    auto volume = fused (scene, aroundPoses (scene.center, 0.5f), vs);
    pcl::SurfaceRaycaster zbuffer, embree;
    zbuffer.setInputVolume (volume);
    embree.setInputVolume (volume);
    embree.setMethod (pcl::SurfaceRaycaster::Method::EMBREE);
    EXPECT_EQ (zbuffer.getMethod (), pcl::SurfaceRaycaster::Method::ZBUFFER);
    zbuffer.update ();
    embree.update ();
    EXPECT_EQ (zbuffer.numGeometries (), embree.numGeometries ());
    EXPECT_EQ (zbuffer.numGeometries (), embree.getScene ().numMeshes ());
    for (const pcl::CameraIntrinsics& k :
         {pcl_ge_test::smallCamera (), pcl::CameraIntrinsics (585.f, 585.f, 319.5f, 239.5f, 640, 480)})
      for (const auto& pose :
           {pcl_ge_test::lookAt (scene.center + Eigen::Vector3f (0.4f, 0.1f, 0.3f), scene.center),
            pcl_ge_test::lookAt (scene.center + Eigen::Vector3f (-0.3f, -0.3f, 0.2f), scene.center),
            pcl_ge_test::lookAt (scene.center + Eigen::Vector3f (0.f, 0.05f, 0.45f), scene.center)})
      {
        std::vector<float> dz, de, nz, ne;
        std::vector<std::uint32_t> lz, le;
        zbuffer.renderDepth (k, pose, dz, &nz, &lz, 2.f);
        embree.renderDepth (k, pose, de, &ne, &le, 2.f);
        ASSERT_EQ (dz.size (), de.size ());
        ASSERT_EQ (nz.size (), ne.size ());
        std::size_t both = 0, only_one = 0, normals_differ = 0;
        float worst = 0.f;
        for (std::size_t i = 0; i < dz.size (); ++i)
        {
          const bool a = std::isfinite (dz[i]), b = std::isfinite (de[i]);
          EXPECT_EQ (lz[i], 0u);
          only_one += a != b;
          if (!a || !b)
            continue;
          ++both;
          worst = std::max (worst, std::abs (dz[i] - de[i]));
          const Eigen::Vector3f na (nz[3 * i], nz[3 * i + 1], nz[3 * i + 2]);
          const Eigen::Vector3f nb (ne[3 * i], ne[3 * i + 1], ne[3 * i + 2]);
          EXPECT_NEAR (na.norm (), 1.f, 1e-5f);
          normals_differ += na.dot (nb) < 0.9999f;
        }
        EXPECT_GT (both, k.width * k.height / 20u) << scene.name;
        EXPECT_LE (only_one, std::max<std::size_t> (1, both / 1000)) << scene.name;
        EXPECT_LE (worst, 1e-4f) << scene.name;
        EXPECT_LE (normals_differ, 1 + both / 1000) << scene.name;
      }
  }
}

// Normals against the analytic sphere: the z-buffer's (the hit triangle's) normal vs the true
// normal at the hit point, and the depth against the true surface. Measured (10 mm voxels,
// sphere of radius 0.12 m, 3 627 pixels; the facets of the marching-cubes mesh): mean angle
// 6.5°, 81 % of the pixels within 10°, hit points within 2.0 mm of the sphere. Bounds: 9°,
// 70 %, 3 mm.
TEST (SurfaceRaycaster, ZBufferNormalsMatchTheAnalyticSphere)
{
  const float vs = 0.01f, radius = 0.12f;
  const Eigen::Vector3f c (0.f, 0.f, 0.2f);
  const AnalyticScene scene = pcl_ge_test::sphereScene (c, radius);
  auto volume = fused (scene, aroundPoses (c, 0.5f), vs);
  pcl::SurfaceRaycaster caster;
  caster.setInputVolume (volume);
  caster.update ();
  const pcl::CameraIntrinsics k = pcl_ge_test::smallCamera ();
  const Eigen::Isometry3f pose = pcl_ge_test::lookAt (c + Eigen::Vector3f (0.4f, 0.1f, 0.3f), c);
  std::vector<float> depth, normals;
  caster.renderDepth (k, pose, depth, &normals);
  std::size_t hits = 0, within10 = 0;
  double sum_deg = 0.0;
  float worst_distance = 0.f;
  for (int v = 0; v < k.height; ++v)
    for (int u = 0; u < k.width; ++u)
    {
      const std::size_t i = static_cast<std::size_t> (v) * k.width + u;
      if (!std::isfinite (depth[i]))
        continue;
      ++hits;
      const Eigen::Vector3f p
        = pose * (Eigen::Vector3f ((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.f) * depth[i]);
      worst_distance = std::max (worst_distance, std::abs ((p - c).norm () - radius));
      const Eigen::Vector3f n (normals[3 * i], normals[3 * i + 1], normals[3 * i + 2]);
      const double deg = std::acos (std::min (1.f, n.dot ((p - c).normalized ()))) * 180.0 / M_PI;
      sum_deg += deg;
      within10 += deg <= 10.0;
    }
  ASSERT_GT (hits, 1000u);
  EXPECT_LT (sum_deg / hits, 9.0);
  EXPECT_GE (within10, hits * 70 / 100);
  EXPECT_LT (worst_distance, 0.003f);
}

// The bands of rows change with the thread count; each pixel's result must not.
TEST (SurfaceRaycaster, ZBufferIsTheSameForAnyThreadCount)
{
  const float vs = 0.01f;
  const AnalyticScene scene = pcl_ge_test::cupScene ({0.f, 0.f}, 0.06f, 0.12f, 2 * vs);
  auto volume = fused (scene, aroundPoses (scene.center, 0.5f), vs);
  pcl::SurfaceRaycaster caster;
  caster.setInputVolume (volume);
  caster.update ();
  const pcl::CameraIntrinsics k = pcl_ge_test::smallCamera ();
  const Eigen::Isometry3f pose
    = pcl_ge_test::lookAt (scene.center + Eigen::Vector3f (0.4f, 0.1f, 0.3f), scene.center);
  std::vector<float> d1, n1, d3, n3;
  caster.setNumberOfThreads (1);
  caster.renderDepth (k, pose, d1, &n1);
  caster.setNumberOfThreads (3);
  caster.renderDepth (k, pose, d3, &n3);
  ASSERT_EQ (d1.size (), d3.size ());
  std::size_t hits = 0;
  for (std::size_t i = 0; i < d1.size (); ++i)
  {
    ASSERT_EQ (std::isfinite (d1[i]), std::isfinite (d3[i]));
    if (!std::isfinite (d1[i]))
      continue;
    ++hits;
    EXPECT_EQ (d1[i], d3[i]);
    for (int c = 0; c < 3; ++c)
      EXPECT_EQ (n1[3 * i + c], n3[3 * i + c]);
  }
  EXPECT_GT (hits, 1000u);
  // Bad intrinsics are an error; nothing to draw gives an empty image.
  EXPECT_THROW (caster.renderDepth (pcl::CameraIntrinsics (), pose, d1), pcl::BadArgumentException);
  pcl::SurfaceRaycaster empty;
  empty.update ();
  std::vector<std::uint32_t> labels;
  empty.renderDepth (k, pose, d1, &n1, &labels);
  ASSERT_EQ (d1.size (), static_cast<std::size_t> (k.width) * k.height);
  EXPECT_TRUE (std::none_of (d1.begin (), d1.end (), [] (float d) { return std::isfinite (d); }));
  EXPECT_TRUE (std::all_of (labels.begin (), labels.end (), [] (std::uint32_t l) { return l == 0u; }));
}

TEST (SurfaceRaycaster, LabelImageNamesTheVolume)
{
  const float vs = 0.01f;
  const AnalyticScene left = pcl_ge_test::sphereScene ({0.f, -0.15f, 0.2f}, 0.1f);
  const AnalyticScene right = pcl_ge_test::boxScene ({0.f, 0.15f, 0.2f}, {0.15f, 0.15f, 0.15f});
  const Eigen::Vector3f c (0.f, 0.f, 0.2f);
  auto a = fused (left, aroundPoses (c, 0.7f), vs);
  auto b = fused (right, aroundPoses (c, 0.7f), vs);
  pcl::SurfaceRaycaster caster;
  caster.addVolume (a, 3);
  caster.addVolume (b, 9);
  caster.update ();
  const pcl::CameraIntrinsics k = pcl_ge_test::smallCamera ();
  const Eigen::Isometry3f pose = pcl_ge_test::lookAt ({0.8f, 0.f, 0.3f}, c);
  pcl::PointCloud<pcl::PointNormal> image;
  std::vector<std::uint32_t> labels;
  caster.render (k, pose, image, &labels);
  std::size_t n3 = 0, n9 = 0;
  for (std::size_t i = 0; i < image.size (); ++i)
  {
    if (!std::isfinite (image[i].z))
    {
      EXPECT_EQ (labels[i], 0u);
      continue;
    }
    const Eigen::Vector3f p = pose * image[i].getVector3fMap ();
    if (labels[i] == 3)
    {
      ++n3;
      EXPECT_LT (p.y (), 0.f);
    }
    else if (labels[i] == 9)
    {
      ++n9;
      EXPECT_GT (p.y (), 0.f);
    }
    else
      ADD_FAILURE () << "label " << labels[i];
  }
  EXPECT_GT (n3, 500u);
  EXPECT_GT (n9, 500u);
}

TEST (SurfaceRaycaster, UpdatesOnlyChangedBlocks)
{
  const float vs = 0.01f;
  const AnalyticScene plane = pcl_ge_test::planeScene (4.f, 0.f);
  const pcl::CameraIntrinsics k = pcl_ge_test::smallCamera ();
  pcl::SparseTSDFVolume::Parameters p;
  p.voxel_size = vs;
  p.truncation_distance = 4 * vs;
  pcl::SparseTSDFVolume::Ptr volume (new pcl::SparseTSDFVolume (p));
  volume->setIntrinsics (k);
  auto integrate = [&] (const Eigen::Isometry3f& pose)
  {
    volume->setInputCloud<pcl::PointXYZ> (pcl_ge_test::renderScene (plane, k, pose));
    volume->setSensorPose (pose);
    ASSERT_TRUE (volume->integrate ());
  };
  pcl::SurfaceRaycaster caster;
  caster.setInputVolume (volume);
  integrate (pcl_ge_test::lookAt ({-0.8f, 0.f, 0.6f}, {-0.8f, 0.1f, 0.f}));
  const std::size_t first = caster.update ();
  EXPECT_GT (first, 0u);
  EXPECT_EQ (caster.update (), 0u);
  const std::uint64_t first_generation = caster.getMesher ().generation ();
  std::size_t first_with_triangles = 0;
  caster.getMesher ().forEachBlockMesh ([&] (const pcl::TSDFBlockMesh& m)
                                        { first_with_triangles += !m.triangles.empty (); });
  EXPECT_EQ (caster.numGeometries (), first_with_triangles);
  // A view of a far part of the floor: old geometries stay, new ones are added.
  integrate (pcl_ge_test::lookAt ({0.8f, 0.f, 0.6f}, {0.8f, 0.1f, 0.f}));
  const std::size_t geometries_before = caster.numGeometries ();
  const std::size_t second = caster.update ();
  EXPECT_GT (second, 0u);
  EXPECT_GT (caster.numGeometries (), geometries_before);
  std::size_t with_triangles = 0, untouched = 0;
  caster.getMesher ().forEachBlockMesh (
    [&] (const pcl::TSDFBlockMesh& m)
    {
      with_triangles += !m.triangles.empty ();
      untouched += !m.triangles.empty () && m.generation == first_generation;
    });
  EXPECT_EQ (caster.numGeometries (), with_triangles);
  EXPECT_EQ (untouched, first_with_triangles) << "the first view's geometries were not rebuilt";
}
