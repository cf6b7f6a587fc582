// SceneSimulator, DepthNoiseModel and the primitive meshes.
#include <pcl_grasp_envelope/common/pose_utils.h>
#include <pcl_grasp_envelope/io/frame_sequence.h>
#include <pcl_grasp_envelope/raycast/raycast_scene.h>
#include <pcl_grasp_envelope/simulation/depth_noise_model.h>
#include <pcl_grasp_envelope/simulation/indexed_triangle_mesh.h>
#include <pcl_grasp_envelope/simulation/scene_simulator.h>
#include <pcl_grasp_envelope/simulation/simulated_object_model.h>
#include <pcl_grasp_envelope/simulation/simulated_object_placement.h>
#include <pcl_grasp_envelope/simulation/simulated_scene_layout.h>
#include <pcl_grasp_envelope/simulation/simulated_scene_renderer.h>

#include <pcl/io/ply_io.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <support/test_data_path.h>

namespace fs = std::filesystem;

namespace
{

// Signed volume by the divergence theorem: positive when triangles face outward.
double
volume (const pcl::IndexedTriangleMesh& m)
{
  double v = 0.0;
  for (const auto& t : m.triangles)
    v += m.vertices[t[0]].cast<double> ().dot (
      m.vertices[t[1]].cast<double> ().cross (m.vertices[t[2]].cast<double> ()));
  return v / 6.0;
}

// Largest horizontal distance of a mesh from the vertical line through \a axis_xy.
float
footprintAbout (const pcl::IndexedTriangleMesh& m, const Eigen::Vector2f& axis_xy)
{
  float r = 0.f;
  for (const auto& v : m.vertices)
    r = std::max (r, (v.head<2> () - axis_xy).norm ());
  return r;
}

bool
sameCloud (const pcl::PointCloud<pcl::PointXYZRGBL>& a, const pcl::PointCloud<pcl::PointXYZRGBL>& b)
{
  if (a.width != b.width || a.height != b.height)
    return false;
  for (std::size_t i = 0; i < a.size (); ++i)
  {
    const auto &p = a[i], &q = b[i];
    const bool fp = std::isfinite (p.z), fq = std::isfinite (q.z);
    if (fp != fq
        || (fp && (p.x != q.x || p.y != q.y || p.z != q.z || p.label != q.label || p.rgba != q.rgba)))
      return false;
  }
  return true;
}

// Exact reference for the renderer: the nearest Möller–Trumbore intersection over every
// triangle of every mesh (no acceleration structure). Returns t (infinity: no hit) and the label.
std::pair<double, std::uint32_t>
castBruteForce (const pcl::SimulatedScene& scene, const Eigen::Vector3d& o, const Eigen::Vector3d& d)
{
  double best = std::numeric_limits<double>::infinity ();
  std::uint32_t label = 0;
  auto test = [&] (const pcl::IndexedTriangleMesh& m, std::uint32_t id)
  {
    for (const auto& t : m.triangles)
    {
      const Eigen::Vector3d a = m.vertices[t[0]].cast<double> (), b = m.vertices[t[1]].cast<double> (),
                            c = m.vertices[t[2]].cast<double> ();
      const Eigen::Vector3d e1 = b - a, e2 = c - a, p = d.cross (e2);
      const double det = e1.dot (p);
      if (std::abs (det) < 1e-15)
        continue;
      const Eigen::Vector3d s = o - a;
      const double u = s.dot (p) / det;
      if (u < 0.0 || u > 1.0)
        continue;
      const Eigen::Vector3d q = s.cross (e1);
      const double v = d.dot (q) / det;
      if (v < 0.0 || u + v > 1.0)
        continue;
      const double tt = e2.dot (q) / det;
      if (tt > 0.0 && tt < best)
      {
        best = tt;
        label = id;
      }
    }
  };
  for (const auto& s : scene.background)
    test (s.mesh, 0);
  for (const auto& o : scene.objects)
    test (o.mesh, o.id);
  return {best, label};
}

// A camera 1 m in front of the shelf board, looking at it.
Eigen::Isometry3f
lookAtCameraPoseForTest ()
{
  return pcl::lookAtCameraPose (Eigen::Vector3f (0.f, -1.f, 1.1f), Eigen::Vector3f (0.f, 0.2f, 0.85f));
}

// A fresh, empty directory under the build tree for one test.
std::string
scratchDir (const std::string& name)
{
  return pcl_ge_test::scratchDirectory ("scene_simulator", name);
}

} // namespace

// ------------------------------------------------------------------ primitive meshes

TEST (MeshPrimitives, ClosedSolidsHaveTheirVolumeAndFaceOutward)
{
  const double pi = M_PI;
  EXPECT_NEAR (volume (pcl::grasp_envelope::mesh_primitives::box ({0.1f, 0.2f, 0.3f})), 0.006, 1e-9);
  // Polygonal approximations: volumes slightly below the smooth solid's.
  const double cyl = volume (pcl::grasp_envelope::mesh_primitives::cylinder (0.05f, 0.2f, 96));
  EXPECT_NEAR (cyl, pi * 0.05 * 0.05 * 0.2, 0.005 * pi * 0.05 * 0.05 * 0.2);
  const double sph = volume (pcl::grasp_envelope::mesh_primitives::sphere (0.1f, 96, 48));
  EXPECT_NEAR (sph, 4.0 / 3.0 * pi * 1e-3, 0.01 * 4.0 / 3.0 * pi * 1e-3);
  const double ell = volume (pcl::grasp_envelope::mesh_primitives::ellipsoid ({0.1f, 0.05f, 0.02f}, 96, 48));
  EXPECT_NEAR (ell, 4.0 / 3.0 * pi * 1e-4, 0.01 * 4.0 / 3.0 * pi * 1e-4);
  // Thin-walled cup: outer cylinder minus the cavity.
  const float r = 0.04f, h = 0.1f, wall = 0.005f, bottom = 0.008f;
  const double cup = volume (pcl::grasp_envelope::mesh_primitives::lathe (
    {{0.f, 0.f}, {r, 0.f}, {r, h}, {r - wall, h}, {r - wall, bottom}, {0.f, bottom}}, 128));
  const double expected = pi * (r * r * h - (r - wall) * (r - wall) * (h - bottom));
  EXPECT_NEAR (cup, expected, 0.005 * expected);
}

TEST (MeshPrimitives, PolygonMeshRoundTrip)
{
  const pcl::IndexedTriangleMesh cyl = pcl::grasp_envelope::mesh_primitives::cylinder (0.05f, 0.2f, 24);
  const pcl::PolygonMesh pm = pcl::toPolygonMesh ({&cyl}, {{{10, 20, 30}}});
  pcl::IndexedTriangleMesh back;
  std::string why;
  ASSERT_TRUE (pcl::fromPolygonMesh (pm, back, &why)) << why;
  ASSERT_EQ (back.triangles.size (), cyl.triangles.size ());
  EXPECT_NEAR (volume (back), volume (cyl), 1e-12);
  pcl::PolygonMesh bad = pm;
  bad.polygons[0].vertices[0] = 100000;
  EXPECT_FALSE (pcl::fromPolygonMesh (bad, back, &why));
  EXPECT_NE (why.find ("out of range"), std::string::npos) << why;
}

// ------------------------------------------------------------------ noise model

TEST (DepthNoiseModel, AxialNoiseMatchesTheModelOnAFlatWall)
{
  const pcl::CameraIntrinsics k = pcl::CameraIntrinsics::primeSenseDefault ();
  pcl::DepthNoiseModel model;
  model.random_dropout = 0.f;
  for (float z : {0.8f, 1.5f, 2.5f})
  {
    // Constant depth: no edges; incidence 0.
    std::vector<float> depth (640 * 480, z), noisy;
    std::mt19937_64 rng (42);
    model.apply (k, depth, {}, rng, noisy);
    double sum = 0, sq = 0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < noisy.size (); ++i)
    {
      // Skip the image border (neighbours off the image are not edges, but keep it simple).
      ASSERT_TRUE (std::isfinite (noisy[i])) << "pixel " << i << " dropped at z " << z;
      sum += noisy[i] - z;
      sq += (noisy[i] - z) * (noisy[i] - z);
      ++n;
    }
    const double mean = sum / n, sd = std::sqrt (sq / n - mean * mean);
    // Gaussian σ plus the uniform rounding error of one disparity step (variance Δ²/12).
    const double sigma = pcl::DepthNoiseModel::axialSigma (z), step = model.quantizationStep (z, k.fx);
    const double expected = std::sqrt (sigma * sigma + step * step / 12.0);
    EXPECT_NEAR (sd, expected, 0.05 * expected) << "z " << z;
    EXPECT_NEAR (mean, 0.0, 0.1 * expected) << "z " << z;
  }
  // The published curve: 1.2 mm + 1.9 mm · (z − 0.4)², growing with the angle.
  EXPECT_NEAR (pcl::DepthNoiseModel::axialSigma (1.4f), 0.0012 + 0.0019, 1e-6);
  EXPECT_GT (pcl::DepthNoiseModel::axialSigma (1.f, 1.0f), pcl::DepthNoiseModel::axialSigma (1.f, 0.2f));
}

TEST (DepthNoiseModel, DepthsLieOnTheDisparityGrid)
{
  const pcl::CameraIntrinsics k (525.f, 525.f, 15.5f, 11.5f, 32, 24);
  pcl::DepthNoiseModel model;
  model.axial_noise = false;
  model.random_dropout = 0.f;
  model.edge_dropout = 0.f; // rows of the ramp differ by 10 cm: edges
  std::vector<float> depth (32 * 24), noisy;
  for (std::size_t i = 0; i < depth.size (); ++i)
    depth[i] = 0.6f + 2.5f * i / depth.size (); // a smooth ramp, no edges
  std::mt19937_64 rng (1);
  model.apply (k, depth, {}, rng, noisy);
  const double bf = model.baseline * k.fx * model.subpixel_steps;
  for (std::size_t i = 0; i < noisy.size (); ++i)
  {
    ASSERT_TRUE (std::isfinite (noisy[i]));
    const double steps = bf / noisy[i];
    EXPECT_NEAR (steps, std::round (steps), 1e-3) << "pixel " << i;
    EXPECT_LE (std::abs (noisy[i] - depth[i]), 0.5 * model.quantizationStep (depth[i], k.fx) * 1.01 + 1e-6);
  }
  // One step at 1 m is z² / (8 · b · f) ≈ 3.2 mm for the Xtion's 7.5 cm baseline.
  EXPECT_NEAR (model.quantizationStep (1.f, 525.f), 1.0 / (8 * 0.075 * 525), 1e-7);
}

TEST (DepthNoiseModel, RangeGrazingAndEdgeDropouts)
{
  const pcl::CameraIntrinsics k (525.f, 525.f, 99.5f, 49.5f, 200, 100);
  pcl::DepthNoiseModel model;
  model.random_dropout = 0.f;
  // Left half at 1 m, right half at 2 m: a vertical depth edge between columns 99 and 100.
  std::vector<float> depth (200 * 100), incidence (200 * 100, 0.f), noisy;
  for (int v = 0; v < 100; ++v)
    for (int u = 0; u < 200; ++u)
      depth[v * 200 + u] = u < 100 ? 1.f : 2.f;
  std::mt19937_64 rng (3);
  model.apply (k, depth, incidence, rng, noisy);
  std::size_t dropped_edge = 0, dropped_other = 0;
  for (int v = 0; v < 100; ++v)
    for (int u = 0; u < 200; ++u)
    {
      const bool dropped = !std::isfinite (noisy[v * 200 + u]);
      if (u == 99 || u == 100)
        dropped_edge += dropped;
      else
        dropped_other += dropped;
    }
  EXPECT_EQ (dropped_other, 0u);
  EXPECT_NEAR (dropped_edge / 200.0, model.edge_dropout, 0.1);

  // Out of range and grazing pixels give nothing.
  std::fill (depth.begin (), depth.end (), 0.4f);
  model.apply (k, depth, incidence, rng, noisy);
  EXPECT_TRUE (std::none_of (noisy.begin (), noisy.end (), [] (float z) { return std::isfinite (z); }));
  std::fill (depth.begin (), depth.end (), 3.6f);
  model.apply (k, depth, incidence, rng, noisy);
  EXPECT_TRUE (std::none_of (noisy.begin (), noisy.end (), [] (float z) { return std::isfinite (z); }));
  std::fill (depth.begin (), depth.end (), 1.f);
  std::fill (incidence.begin (), incidence.end (), 1.45f); // 83°
  model.apply (k, depth, incidence, rng, noisy);
  EXPECT_TRUE (std::none_of (noisy.begin (), noisy.end (), [] (float z) { return std::isfinite (z); }));

  // Random dropouts at the configured rate.
  model.random_dropout = 0.05f;
  std::fill (incidence.begin (), incidence.end (), 0.f);
  model.apply (k, depth, incidence, rng, noisy);
  const auto lost = std::count_if (noisy.begin (), noisy.end (), [] (float z) { return !std::isfinite (z); });
  EXPECT_NEAR (lost / 20000.0, 0.05, 0.01);

  EXPECT_THROW (model.apply (k, std::vector<float> (10, 1.f), {}, rng, noisy), pcl::BadArgumentException);
}

// ------------------------------------------------------------------ layout

TEST (SceneSimulator, ObjectsRestOnTheSupportAndDoNotInterpenetrate)
{
  for (auto kind : {pcl::SimulatedSceneKind::SHELF, pcl::SimulatedSceneKind::TABLE})
    for (std::uint64_t seed = 1; seed <= 25; ++seed)
    {
      pcl::SceneSimulator sim;
      sim.setSceneKind (kind);
      sim.setSeed (seed);
      sim.setNumObjects (kind == pcl::SimulatedSceneKind::SHELF ? 8 : 6);
      pcl::SimulatedScene scene;
      ASSERT_TRUE (sim.generateLayout (scene)) << "seed " << seed << ": " << sim.getLastError ();
      const std::string where = std::string (kind == pcl::SimulatedSceneKind::SHELF ? "shelf" : "table")
                                + " seed " + std::to_string (seed);
      ASSERT_EQ (scene.objects.size (), static_cast<std::size_t> (sim.getNumObjects ())) << where;
      for (const auto& o : scene.objects)
      {
        const auto b = o.mesh.bounds ();
        // Resting: the lowest point touches the support surface.
        EXPECT_NEAR (b.first.z (), scene.support_height, 1e-5f) << where << " object " << o.id;
        // On the support, inside the side walls, below the next board (shelf boards are 35 cm apart).
        EXPECT_GE (b.first.x (), scene.support_min.x () - 1e-5f) << where << " object " << o.id;
        EXPECT_LE (b.second.x (), scene.support_max.x () + 1e-5f) << where << " object " << o.id;
        EXPECT_GE (b.first.y (), scene.support_min.y () - 1e-5f) << where << " object " << o.id;
        EXPECT_LE (b.second.y (), scene.support_max.y () + 1e-5f) << where << " object " << o.id;
        EXPECT_LT (b.second.z (), scene.support_height + 0.33f) << where << " object " << o.id;
        EXPECT_TRUE (pcl::isRigidTransform (o.pose)) << where;
      }
      // No interpenetration: the vertical cylinders around each object's axis that contain its
      // mesh (measured from the meshes, not the layout's bookkeeping) are disjoint.
      for (std::size_t i = 0; i < scene.objects.size (); ++i)
        for (std::size_t j = i + 1; j < scene.objects.size (); ++j)
        {
          const auto &a = scene.objects[i], &b = scene.objects[j];
          const Eigen::Vector2f ca = a.pose.translation ().head<2> (), cb = b.pose.translation ().head<2> ();
          const float ra = footprintAbout (a.mesh, ca), rb = footprintAbout (b.mesh, cb);
          EXPECT_GT ((ca - cb).norm (), ra + rb) << where << " objects " << a.id << " and " << b.id;
        }
    }
}

TEST (SceneSimulator, DefaultSceneHasAGraspableTargetNearTheCentre)
{
  pcl::SceneSimulator sim;
  pcl::SimulatedScene scene;
  ASSERT_TRUE (sim.generateLayout (scene)) << sim.getLastError ();
  EXPECT_EQ (scene.kind, pcl::SimulatedSceneKind::SHELF);
  EXPECT_EQ (scene.objects.size (), 5u);
  EXPECT_TRUE (scene.intrinsics.matchesSize (640, 480));
  const pcl::SimulatedObject* target = scene.object (scene.target_id);
  ASSERT_NE (target, nullptr);
  EXPECT_EQ (target->kind, pcl::SimulatedObjectKind::BOTTLE);
  // A two-finger gripper opening ~10 cm closes around it.
  EXPECT_LT (2.f * target->primitive.radius, 0.09f);
  // Near the middle of the board, towards the open (−y) side.
  const float mid_x = 0.5f * (scene.support_min.x () + scene.support_max.x ());
  EXPECT_LT (std::abs (target->primitive.center.x () - mid_x), 0.05f);
  EXPECT_LT (target->primitive.center.y () - scene.support_min.y (), 0.2f);
  // Room for the fingers, and nothing between the target and the open side.
  for (const auto& o : scene.objects)
  {
    if (o.id == target->id)
      continue;
    const Eigen::Vector2f d = o.pose.translation ().head<2> () - target->pose.translation ().head<2> ();
    EXPECT_GE (d.norm (), target->footprint_radius + o.footprint_radius + 0.05f) << "object " << o.id;
    if (d.y () < 0.f)
      EXPECT_GT (std::abs (d.x ()), target->footprint_radius + o.footprint_radius) << "object " << o.id;
  }
}

TEST (SceneSimulator, SameSeedSameScenesDifferentSeedDifferentPlacement)
{
  pcl::SceneSimulator sim;
  pcl::SimulatedScene a, b, c;
  ASSERT_TRUE (sim.compute (a));
  ASSERT_TRUE (sim.compute (b));
  ASSERT_EQ (a.frames.size (), 3u);
  for (std::size_t i = 0; i < a.frames.size (); ++i)
    EXPECT_TRUE (sameCloud (*a.frames[i].cloud, *b.frames[i].cloud)) << "frame " << i;
  sim.setSeed (2);
  ASSERT_TRUE (sim.generateLayout (c));
  float moved = 0.f;
  for (std::size_t i = 1; i < a.objects.size (); ++i)
    moved = std::max (moved, (a.objects[i].pose.translation () - c.objects[i].pose.translation ()).norm ());
  EXPECT_GT (moved, 0.02f);
}

TEST (SceneSimulator, LabelsMatchTheInstanceWhoseMeshWasHit)
{
  pcl::SceneSimulator sim;
  sim.setNoise (false);
  pcl::SimulatedScene scene;
  ASSERT_TRUE (sim.compute (scene)) << sim.getLastError ();
  // One scene per instance (and one for the background): a ray through a pixel labelled L must
  // hit L's mesh alone at the pixel's depth.
  std::map<std::uint32_t, std::unique_ptr<pcl::RaycastScene>> alone;
  for (const auto& o : scene.objects)
  {
    alone[o.id].reset (new pcl::RaycastScene);
    alone[o.id]->addMesh (o.mesh.vertices, o.mesh.triangles, o.id);
    alone[o.id]->commit ();
  }
  alone[0].reset (new pcl::RaycastScene);
  for (const auto& s : scene.background)
    alone[0]->addMesh (s.mesh.vertices, s.mesh.triangles, 0);
  alone[0]->commit ();
  const pcl::CameraIntrinsics& k = scene.intrinsics;
  std::map<std::uint32_t, std::size_t> seen;
  for (const auto& frame : scene.frames)
  {
    std::map<std::uint32_t, std::vector<pcl::RaycastScene::Ray>> rays;
    std::map<std::uint32_t, std::vector<float>> depths;
    for (int v = 0; v < k.height; v += 3)
      for (int u = 0; u < k.width; u += 3)
      {
        const auto& p = (*frame.cloud) (u, v);
        if (!std::isfinite (p.z))
          continue;
        pcl::RaycastScene::Ray r;
        r.origin = frame.camera_to_map.translation ();
        r.direction
          = frame.camera_to_map.linear () * Eigen::Vector3f ((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.f);
        rays[p.label].push_back (r);
        depths[p.label].push_back (p.z);
      }
    for (const auto& [label, rs] : rays)
    {
      ASSERT_TRUE (alone.count (label)) << "label " << label << " is no instance";
      std::vector<pcl::RaycastScene::Hit> hits;
      alone[label]->castRays (rs, hits);
      for (std::size_t i = 0; i < hits.size (); ++i)
      {
        ASSERT_TRUE (hits[i].hit ()) << "label " << label;
        EXPECT_NEAR (hits[i].t, depths[label][i], 1e-4f) << "label " << label;
      }
      seen[label] += rs.size ();
    }
  }
  // Every object is seen in some frame (the layout keeps them visible from the front).
  for (const auto& o : scene.objects)
    EXPECT_GT (seen[o.id], 0u) << "object " << o.id << " (" << pcl::simulatedObjectKindName (o.kind)
                               << ") never seen";
  EXPECT_GT (seen[scene.target_id], 500u);
}

TEST (SceneSimulator, RenderingAgreesWithBruteForceRayCasting)
{
  pcl::SceneSimulator sim;
  sim.setNoise (false);
  pcl::SimulatedScene scene;
  ASSERT_TRUE (sim.compute (scene)) << sim.getLastError ();
  const pcl::CameraIntrinsics& k = scene.intrinsics;
  const unsigned seed = 2024;
  std::mt19937 rng (seed);
  std::uniform_int_distribution<int> du (0, k.width - 1), dv (0, k.height - 1);
  std::size_t compared = 0;
  for (int n = 0; n < 300; ++n)
  {
    const std::size_t fi = n % scene.frames.size ();
    const auto& frame = scene.frames[fi];
    int u = du (rng), v = dv (rng);
    const auto& p = (*frame.cloud) (u, v);
    const Eigen::Vector3d o = frame.camera_to_map.translation ().cast<double> ();
    const Eigen::Vector3d d
      = (frame.camera_to_map.linear () * Eigen::Vector3f ((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.f))
          .cast<double> ();
    const auto [t, label] = castBruteForce (scene, o, d);
    const bool in_range = t >= scene.noise_model.min_range && t <= scene.noise_model.max_range;
    ASSERT_EQ (std::isfinite (p.z), in_range)
      << "seed " << seed << " frame " << fi << " pixel " << u << "," << v;
    if (!in_range)
      continue;
    EXPECT_NEAR (p.z, t, 1e-4) << "seed " << seed << " frame " << fi << " pixel " << u << "," << v;
    EXPECT_EQ (p.label, label) << "seed " << seed << " frame " << fi << " pixel " << u << "," << v;
    ++compared;
  }
  EXPECT_GT (compared, 200u);
}

TEST (SceneSimulator, FramesConvertToTheSequenceForm)
{
  pcl::SceneSimulator sim;
  pcl::SimulatedScene scene;
  ASSERT_TRUE (sim.compute (scene));
  const auto frames = pcl::toFrames (scene);
  ASSERT_EQ (frames.size (), 3u);
  for (std::size_t i = 0; i < frames.size (); ++i)
  {
    EXPECT_EQ (frames[i].cloud, scene.frames[i].cloud);
    EXPECT_TRUE (frames[i].has_pose);
    EXPECT_TRUE (frames[i].camera_to_map.isApprox (scene.frames[i].camera_to_map));
    EXPECT_FLOAT_EQ (frames[i].intrinsics.fx, 525.f);
    EXPECT_FALSE (frames[i].intrinsics_estimated);
  }
}

TEST (SceneSimulator, NoisyFramesKeepLabelsAndRangeLimits)
{
  pcl::SceneSimulator sim;
  pcl::SimulatedScene clean, noisy;
  sim.setNoise (false);
  ASSERT_TRUE (sim.compute (clean));
  sim.setNoise (true);
  ASSERT_TRUE (sim.compute (noisy));
  const auto& c = *clean.frames[1].cloud;
  const auto& n = *noisy.frames[1].cloud;
  std::size_t both = 0, dropped = 0;
  double sq = 0;
  for (std::size_t i = 0; i < c.size (); ++i)
  {
    if (std::isfinite (n[i].z))
    {
      ASSERT_TRUE (std::isfinite (c[i].z)) << "noise created a point where there was none";
      EXPECT_EQ (n[i].label, c[i].label);
      EXPECT_GE (n[i].z, 0.45f);
      EXPECT_LE (n[i].z, 3.6f);
      sq += (n[i].z - c[i].z) * (n[i].z - c[i].z);
      ++both;
    }
    else if (std::isfinite (c[i].z))
      ++dropped;
  }
  ASSERT_GT (both, c.size () / 2);
  // At 0.5–1.5 m the model's σ is 1.2–3.5 mm (plus quantization): the RMS change is of that order.
  const double rms = std::sqrt (sq / both);
  EXPECT_GT (rms, 0.001);
  EXPECT_LT (rms, 0.006);
  EXPECT_GT (dropped, 0u);
}

TEST (SceneSimulator, HandheldTrajectory)
{
  pcl::SceneSimulator sim;
  sim.setCameraMode (pcl::SimulatedCameraMode::HANDHELD);
  sim.setNumFrames (8);
  sim.setSceneKind (pcl::SimulatedSceneKind::TABLE);
  pcl::SimulatedScene scene;
  ASSERT_TRUE (sim.compute (scene)) << sim.getLastError ();
  ASSERT_EQ (scene.frames.size (), 8u);
  for (std::size_t i = 0; i < scene.frames.size (); ++i)
  {
    const auto& f = scene.frames[i];
    EXPECT_TRUE (pcl::isRigidTransform (f.camera_to_map));
    EXPECT_LT (f.camera_to_map.translation ().y (), 0.f); // in front of the scene
    if (i > 0)
    {
      EXPECT_GT (f.timestamp, scene.frames[i - 1].timestamp);
      const float step
        = (f.camera_to_map.translation () - scene.frames[i - 1].camera_to_map.translation ()).norm ();
      EXPECT_GT (step, 0.01f);
      EXPECT_LT (step, 0.3f);
    }
    std::size_t target = 0;
    for (const auto& p : *f.cloud)
      target += std::isfinite (p.z) && p.label == scene.target_id;
    EXPECT_GT (target, 200u) << "frame " << i;
  }
}

TEST (SceneSimulator, TableObjectsAreSpacedApart)
{
  pcl::SceneSimulator sim;
  sim.setSceneKind (pcl::SimulatedSceneKind::TABLE);
  for (std::uint64_t seed = 1; seed <= 10; ++seed)
  {
    sim.setSeed (seed);
    pcl::SimulatedScene scene;
    ASSERT_TRUE (sim.generateLayout (scene)) << sim.getLastError ();
    for (std::size_t i = 0; i < scene.objects.size (); ++i)
      for (std::size_t j = i + 1; j < scene.objects.size (); ++j)
      {
        const auto &a = scene.objects[i], &b = scene.objects[j];
        const float gap = (a.pose.translation () - b.pose.translation ()).head<2> ().norm ()
                          - a.footprint_radius - b.footprint_radius;
        EXPECT_GE (gap, 0.06f) << "seed " << seed;
      }
  }
}

TEST (SceneSimulator, WrittenFilesReloadWithPCLAndTheFrameReaders)
{
  pcl::SceneSimulator sim;
  pcl::SimulatedScene scene;
  ASSERT_TRUE (sim.compute (scene)) << sim.getLastError ();
  const std::string dir = scratchDir ("written");
  pcl::SimulatedSceneWriter writer;
  writer.setWriteDepthImages (true);
  ASSERT_TRUE (writer.write (scene, dir)) << writer.getLastError ();

  pcl::FrameSequence seq;
  ASSERT_TRUE (seq.openPCDDirectory (dir, dir + "/poses.txt")) << seq.getLastError ();
  ASSERT_EQ (seq.size (), scene.frames.size ());
  for (std::size_t i = 0; i < seq.size (); ++i)
  {
    pcl::SensorFrame f;
    ASSERT_TRUE (seq.readFrame (i, f)) << seq.getLastError ();
    EXPECT_TRUE (sameCloud (*f.cloud, *scene.frames[i].cloud)) << "frame " << i;
    EXPECT_TRUE (f.camera_to_map.isApprox (scene.frames[i].camera_to_map, 1e-5f));
    EXPECT_NEAR (f.intrinsics.fx, scene.intrinsics.fx, 0.5f);
    EXPECT_NEAR (f.intrinsics.cx, scene.intrinsics.cx, 0.5f);
  }
  // Depth PNGs in the 7-Scenes layout, millimetres.
  pcl::FrameSequence depth;
  ASSERT_TRUE (depth.openDepthDirectory (dir + "/depth", scene.intrinsics, 1000.f)) << depth.getLastError ();
  EXPECT_EQ (depth.getPoseSource (), pcl::PoseSource::PER_FRAME_MATRIX);
  pcl::SensorFrame f;
  ASSERT_TRUE (depth.readFrame (0, f));
  const auto& original = *scene.frames[0].cloud;
  for (std::size_t i = 0; i < original.size (); i += 97)
    if (std::isfinite (original[i].z))
      EXPECT_NEAR ((*f.cloud)[i].z, original[i].z, 0.0005f + 1e-6f);

  pcl::PolygonMesh mesh;
  ASSERT_EQ (pcl::io::loadPLYFile (dir + "/scene_mesh.ply", mesh), 0);
  std::size_t triangles = 0;
  for (const auto& s : scene.background)
    triangles += s.mesh.triangles.size ();
  for (const auto& o : scene.objects)
    triangles += o.mesh.triangles.size ();
  EXPECT_EQ (mesh.polygons.size (), triangles);
  pcl::PolygonMesh target_mesh;
  ASSERT_EQ (pcl::io::loadPLYFile (dir + "/object-1.ply", target_mesh), 0);
  pcl::IndexedTriangleMesh target;
  ASSERT_TRUE (pcl::fromPolygonMesh (target_mesh, target));
  EXPECT_EQ (target.triangles.size (), scene.objects[0].mesh.triangles.size ());

  std::ifstream in (dir + "/ground_truth.json");
  const nlohmann::json j = nlohmann::json::parse (in);
  EXPECT_EQ (j["format"], "pcl_grasp_envelope/simulated_scene/1");
  EXPECT_EQ (j["target_id"], scene.target_id);
  ASSERT_EQ (j["objects"].size (), scene.objects.size ());
  EXPECT_EQ (j["objects"][0]["kind"], "bottle");
  EXPECT_EQ (j["objects"][0]["primitive"]["type"], "cylinder");
  EXPECT_NEAR (j["objects"][0]["primitive"]["radius"].get<double> (), scene.objects[0].primitive.radius,
               1e-6);
  EXPECT_EQ (j["objects"][0]["pose"].size (), 7u);
  EXPECT_EQ (j["intrinsics"]["fx"], 525.0);
  EXPECT_EQ (j["frames"].size (), scene.frames.size ());
}

TEST (SceneSimulator, BadOptionsAreClearErrors)
{
  pcl::SimulatedScene scene;
  {
    pcl::SceneSimulator sim;
    sim.setNumObjects (0);
    EXPECT_FALSE (sim.compute (scene));
    EXPECT_NE (sim.getLastError ().find ("number of objects"), std::string::npos) << sim.getLastError ();
    sim.setNumObjects (pcl::SceneSimulator::kMaxObjects + 1);
    EXPECT_FALSE (sim.compute (scene));
  }
  {
    pcl::SceneSimulator sim;
    sim.setCameraMode (pcl::SimulatedCameraMode::HANDHELD);
    sim.setNumFrames (0);
    EXPECT_FALSE (sim.compute (scene));
    EXPECT_NE (sim.getLastError ().find ("frames"), std::string::npos) << sim.getLastError ();
  }
  {
    pcl::SceneSimulator sim;
    sim.setIntrinsics (pcl::CameraIntrinsics (0.f, 525.f, 319.5f, 239.5f, 640, 480));
    EXPECT_FALSE (sim.compute (scene));
    EXPECT_NE (sim.getLastError ().find ("intrinsics"), std::string::npos) << sim.getLastError ();
  }
  {
    pcl::SceneSimulator sim;
    pcl::DepthNoiseModel m;
    m.max_range = 0.2f;
    sim.setNoiseModel (m);
    EXPECT_FALSE (sim.compute (scene));
    EXPECT_NE (sim.getLastError ().find ("range"), std::string::npos) << sim.getLastError ();
  }
  {
    // Twelve objects do not fit on one shelf board (seed 1): an error naming the way out, not a hang.
    pcl::SceneSimulator sim;
    sim.setNumObjects (12);
    EXPECT_FALSE (sim.generateLayout (scene));
    EXPECT_NE (sim.getLastError ().find ("use fewer"), std::string::npos) << sim.getLastError ();
  }
  {
    pcl::SceneSimulator sim;
    pcl::PointCloud<pcl::PointXYZRGBL> cloud;
    ASSERT_TRUE (sim.generateLayout (scene));
    Eigen::Isometry3f bad = Eigen::Isometry3f::Identity ();
    bad.linear () *= 2.f;
    EXPECT_FALSE (sim.renderFrame (scene, bad, 0, cloud));
    EXPECT_NE (sim.getLastError ().find ("not rigid"), std::string::npos) << sim.getLastError ();
  }
  EXPECT_FALSE (pcl::writeSimulatedScene (scene, "/proc/not_writable/x"));
}

// ------------------------------------------------------------------ the parts

TEST (SimulatedObjectModel, EveryKindBuildsAClosedSolidInsideItsFootprint)
{
  for (auto kind :
       {pcl::SimulatedObjectKind::BOTTLE, pcl::SimulatedObjectKind::MUG, pcl::SimulatedObjectKind::BOX,
        pcl::SimulatedObjectKind::BALL, pcl::SimulatedObjectKind::PLUSH_TOY,
        pcl::SimulatedObjectKind::BRICK_STACK, pcl::SimulatedObjectKind::PIG_TOY})
  {
    const std::string name = pcl::simulatedObjectKindName (kind);
    const pcl::SimulatedObjectModel::ConstPtr model = pcl::SimulatedObjectModel::create (kind);
    ASSERT_TRUE (model) << name;
    EXPECT_EQ (model->getKind (), kind) << name;
    std::mt19937_64 rng (17);
    for (int trial = 0; trial < 5; ++trial)
    {
      const pcl::SimulatedObjectShape shape = model->generate (rng);
      ASSERT_FALSE (shape.mesh.empty ()) << name;
      EXPECT_GT (volume (shape.mesh), 0.0) << name << ": faces point outward";
      // A ~10 cm gripper closes around every kind.
      EXPECT_GT (shape.primitive.radius, 0.02f) << name;
      EXPECT_LT (shape.primitive.radius, 0.1f) << name;
      const auto b = shape.mesh.bounds ();
      if (shape.primitive.type == pcl::PrimitiveShape::CYLINDER)
      {
        // Origin at the primitive centre: the solid spans ± height / 2 about it, and (but for the
        // mug's handle) lies inside the cylinder.
        EXPECT_NEAR (b.first.z (), -0.5f * shape.primitive.height, 1e-5f) << name;
        EXPECT_NEAR (b.second.z (), 0.5f * shape.primitive.height, 1e-5f) << name;
        const float reach = footprintAbout (shape.mesh, Eigen::Vector2f::Zero ());
        if (kind == pcl::SimulatedObjectKind::MUG)
          EXPECT_GT (reach, shape.primitive.radius + 0.01f) << "the handle sticks out";
        else
          EXPECT_LE (reach, shape.primitive.radius + 1e-5f) << name;
      }
      else
        for (const auto& v : shape.mesh.vertices)
          ASSERT_LE (v.norm (), shape.primitive.radius + 1e-5f) << name;
      const auto color = model->drawColor (rng);
      const auto& colors = model->getColors ();
      EXPECT_NE (std::find (colors.begin (), colors.end (), color), colors.end ()) << name;
    }
  }
}

TEST (SimulatedObjectModel, PigToyIsLongerThanWideWithTheHeadAtTheFront)
{
  const auto model = pcl::SimulatedObjectModel::create (pcl::SimulatedObjectKind::PIG_TOY);
  ASSERT_EQ (model->getKind (), pcl::SimulatedObjectKind::PIG_TOY);
  pcl::SimulatedObjectKind kind = pcl::SimulatedObjectKind::BOX;
  ASSERT_TRUE (pcl::objectKindFromString ("pig_toy", kind));
  EXPECT_EQ (kind, pcl::SimulatedObjectKind::PIG_TOY);
  std::mt19937_64 rng (3);
  for (int trial = 0; trial < 5; ++trial)
  {
    const pcl::SimulatedObjectShape shape = model->generate (rng);
    const auto b = shape.mesh.bounds ();
    const Eigen::Vector3f size = b.second - b.first;
    // body 8 cm wide, snout to tail 15 cm, ears 11.6 cm high, scaled by 0.85–1.05
    EXPECT_GT (size.y (), 1.5f * size.x ());
    EXPECT_GT (size.y (), 0.85f * 0.150f - 1e-3f);
    EXPECT_LT (size.y (), 1.05f * 0.154f + 1e-3f);
    EXPECT_NEAR (size.z (), size.y () * 0.116f / 0.152f, 0.01f);
    // the head (the highest part, with the ears) stands at the front, −y
    Eigen::Vector3f top = shape.mesh.vertices.front ();
    for (const auto& v : shape.mesh.vertices)
      if (v.z () > top.z ())
        top = v;
    EXPECT_LT (top.y (), -0.15f * size.y ());
    EXPECT_EQ (shape.primitive.type, pcl::PrimitiveShape::SPHERE);
  }
  // as the target of a scene: placed, rendered, labelled
  pcl::SceneSimulator sim;
  sim.setTargetKind (pcl::SimulatedObjectKind::PIG_TOY);
  sim.setSeed (4);
  pcl::SimulatedScene scene;
  ASSERT_TRUE (sim.compute (scene)) << sim.getLastError ();
  ASSERT_NE (scene.object (scene.target_id), nullptr);
  EXPECT_EQ (scene.object (scene.target_id)->kind, pcl::SimulatedObjectKind::PIG_TOY);
  std::size_t target_points = 0;
  for (const auto& f : scene.frames)
    for (const auto& p : *f.cloud)
      target_points += p.label == scene.target_id;
  EXPECT_GT (target_points, 1000u);
}

TEST (SimulatedObjectModel, SameGeneratorStateSameShape)
{
  const auto model = pcl::SimulatedObjectModel::create (pcl::SimulatedObjectKind::BRICK_STACK);
  std::mt19937_64 a (5), b (5);
  const pcl::SimulatedObjectShape x = model->generate (a), y = model->generate (b);
  ASSERT_EQ (x.mesh.vertices.size (), y.mesh.vertices.size ());
  for (std::size_t i = 0; i < x.mesh.vertices.size (); ++i)
    EXPECT_EQ (x.mesh.vertices[i], y.mesh.vertices[i]);
  EXPECT_EQ (x.primitive.radius, y.primitive.radius);
}

TEST (SimulatedSceneLayout, SupportAreaLiesOnTheFurniture)
{
  for (auto kind : {pcl::SimulatedSceneKind::SHELF, pcl::SimulatedSceneKind::TABLE})
  {
    const auto layout = pcl::SimulatedSceneLayout::create (kind);
    EXPECT_EQ (layout->getKind (), kind);
    pcl::SimulatedScene scene;
    layout->build (scene);
    ASSERT_EQ (scene.background.size (), 2u);
    EXPECT_EQ (scene.background[0].name, "floor");
    EXPECT_LT ((scene.support_max - scene.support_min).minCoeff (), 1.f);
    EXPECT_GT ((scene.support_max - scene.support_min).minCoeff (), 0.3f);
    // A ray straight down onto the middle of the support, from below the next shelf board,
    // hits the furniture's top there.
    pcl::RaycastScene raycast;
    raycast.addMesh (scene.background[1].mesh.vertices, scene.background[1].mesh.triangles, 0);
    raycast.commit ();
    pcl::RaycastScene::Ray ray;
    const Eigen::Vector2f mid = 0.5f * (scene.support_min + scene.support_max);
    ray.origin = Eigen::Vector3f (mid.x (), mid.y (), scene.support_height + 0.3f);
    ray.direction = -Eigen::Vector3f::UnitZ ();
    std::vector<pcl::RaycastScene::Hit> hits;
    raycast.castRays ({ray}, hits);
    ASSERT_TRUE (hits[0].hit ());
    EXPECT_NEAR (hits[0].t, 0.3f, 1e-5f) << layout->getSupportName ();
    // The target is drawn near the middle of the support's width.
    std::mt19937_64 rng (3);
    for (int i = 0; i < 50; ++i)
    {
      const Eigen::Vector2f xy = layout->drawTargetPosition (rng, 0.03f, scene);
      EXPECT_LE (std::abs (xy.x () - mid.x ()), 0.03f + 1e-6f);
      EXPECT_GT (xy.y (), scene.support_min.y ());
      EXPECT_LT (xy.y (), scene.support_max.y ());
    }
  }
}

TEST (SimulatedCameraPath, HandheldPathIsReproducibleAndInFront)
{
  pcl::SceneSimulator sim;
  pcl::SimulatedScene scene;
  ASSERT_TRUE (sim.generateLayout (scene)) << sim.getLastError ();
  pcl::SimulatedHandheldCameraPath path;
  path.setSeed (9);
  path.setNumFrames (12);
  const auto a = path.generate (scene), b = path.generate (scene);
  ASSERT_EQ (a.size (), 12u);
  for (std::size_t i = 0; i < a.size (); ++i)
  {
    EXPECT_TRUE (a[i].isApprox (b[i], 0.f)) << "frame " << i;
    EXPECT_TRUE (pcl::isRigidTransform (a[i]));
    EXPECT_LT (a[i].translation ().y (), 0.f);
  }
  path.setSeed (10);
  const auto c = path.generate (scene);
  EXPECT_GT ((a[5].translation () - c[5].translation ()).norm (), 1e-4f);
  // The robot path looks at the target's centre from three poses.
  const auto robot = pcl::SimulatedRobotCameraPath ().generate (scene);
  ASSERT_EQ (robot.size (), 3u);
  const Eigen::Vector3f target = scene.object (scene.target_id)->primitive.center;
  for (const auto& pose : robot)
  {
    const Eigen::Vector3f forward = pose.linear ().col (2);
    const Eigen::Vector3f to_target = (target - pose.translation ()).normalized ();
    EXPECT_NEAR (forward.dot (to_target), 1.f, 1e-5f);
  }
}

TEST (SceneSimulator, FacadeIsTheCompositionOfItsParts)
{
  pcl::SceneSimulator sim;
  sim.setSeed (4);
  sim.setSceneKind (pcl::SimulatedSceneKind::TABLE);
  sim.setCameraMode (pcl::SimulatedCameraMode::HANDHELD);
  sim.setNumFrames (3);
  pcl::SimulatedScene whole;
  ASSERT_TRUE (sim.compute (whole)) << sim.getLastError ();

  pcl::SimulatedScene parts;
  parts.kind = pcl::SimulatedSceneKind::TABLE;
  parts.seed = 4;
  parts.intrinsics = sim.getIntrinsics ();
  parts.noise_model = sim.getNoiseModel ();
  const auto layout = pcl::SimulatedSceneLayout::create (pcl::SimulatedSceneKind::TABLE);
  layout->build (parts);
  pcl::SimulatedObjectPlacement placement;
  placement.setSeed (4);
  ASSERT_TRUE (placement.place (*layout, parts)) << placement.getLastError ();
  ASSERT_EQ (parts.objects.size (), whole.objects.size ());
  for (std::size_t i = 0; i < parts.objects.size (); ++i)
    EXPECT_TRUE (parts.objects[i].pose.isApprox (whole.objects[i].pose, 0.f)) << "object " << i;
  pcl::SimulatedHandheldCameraPath path;
  path.setSeed (4);
  path.setNumFrames (3);
  const auto poses = path.generate (parts);
  pcl::SimulatedSceneRenderer renderer;
  renderer.setInputScene (parts);
  for (std::size_t i = 0; i < poses.size (); ++i)
  {
    EXPECT_TRUE (poses[i].isApprox (whole.frames[i].camera_to_map, 0.f)) << "frame " << i;
    pcl::PointCloud<pcl::PointXYZRGBL> cloud;
    ASSERT_TRUE (renderer.render (poses[i], i, cloud)) << renderer.getLastError ();
    EXPECT_TRUE (sameCloud (cloud, *whole.frames[i].cloud)) << "frame " << i;
  }
  EXPECT_EQ (pcl::SimulatedSceneWriter::groundTruthJSON (whole), whole.groundTruthJSON ());
}

TEST (SimulatedSceneRenderer, NoSceneOrBadPoseIsAnError)
{
  pcl::SimulatedSceneRenderer renderer;
  pcl::PointCloud<pcl::PointXYZRGBL> cloud;
  EXPECT_FALSE (renderer.render (Eigen::Isometry3f::Identity (), 0, cloud));
  EXPECT_NE (renderer.getLastError ().find ("no scene"), std::string::npos) << renderer.getLastError ();
  pcl::SceneSimulator sim;
  pcl::SimulatedScene scene;
  ASSERT_TRUE (sim.generateLayout (scene));
  renderer.setInputScene (scene);
  Eigen::Isometry3f sheared = lookAtCameraPoseForTest ();
  sheared.linear () (0, 1) += 0.3f;
  EXPECT_FALSE (renderer.render (sheared, 0, cloud));
  EXPECT_NE (renderer.getLastError ().find ("not rigid"), std::string::npos) << renderer.getLastError ();
  ASSERT_TRUE (renderer.render (lookAtCameraPoseForTest (), 0, cloud));
  EXPECT_TRUE (renderer.getLastError ().empty ());
  EXPECT_EQ (cloud.width, 640u);
}
