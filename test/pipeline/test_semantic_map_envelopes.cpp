#include <pcl_grasp_envelope/envelope/collision_map.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_estimation.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_reference.h>
#include <pcl_grasp_envelope/pipeline/instance_primitive_fitting.h>
#include <pcl_grasp_envelope/segmentation/target_primitive_fitting.h>
#include <pcl_grasp_envelope/segmentation/unlabelled_instance_segmentation.h>
#include <pcl_grasp_envelope/tsdf/multi_tsdf_map.h>
#include <pcl_grasp_envelope/tsdf/sparse_tsdf_volume.h>

#include <pcl/conversions.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/kdtree/kdtree_flann.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include "support/semantic_fusion.h"
#include "support/semantic_scenes.h"
#include "support/test_data_path.h"

using pcl_ge_test::expectOneInstancePerObject;
using pcl_ge_test::fuseShelf;
using pcl_ge_test::fuseShelfWith;
using pcl_ge_test::kCamera;
using pcl_ge_test::kFine;
using pcl_ge_test::trueLabels;

namespace
{

/** Loads a mOSD cloud with labels mapped to object ids (label / 10 ≥ 2), 0 otherwise. */
pcl::PointCloud<pcl::PointXYZL>::Ptr
loadMosd (const std::string& name)
{
  pcl::PointCloud<pcl::PointXYZRGBL> raw;
  EXPECT_EQ (pcl::io::loadPCDFile (pcl_ge_test::dataPath ("mosd_tabletop/" + name + ".pcd"), raw), 0);
  pcl::PointCloud<pcl::PointXYZL>::Ptr cloud (new pcl::PointCloud<pcl::PointXYZL> (raw.width, raw.height));
  for (std::size_t i = 0; i < raw.size (); ++i)
  {
    (*cloud)[i].x = raw[i].x;
    (*cloud)[i].y = raw[i].y;
    (*cloud)[i].z = raw[i].z;
    (*cloud)[i].label = raw[i].label / 10 >= 2 ? raw[i].label / 10 : 0;
  }
  return cloud;
}

} // namespace

TEST (MultiTSDFMap, FittedPrimitivesOfInstancesWithinOneVoxel)
{
  const auto map = fuseShelf (pcl::InstanceLabelMode::PER_FRAME_SEGMENTS);
  const auto scene = pcl_ge_test::shelfScene ();
  double purity = 0.0;
  const auto truth = trueLabels (*map, scene, purity);
  for (const auto& [id, label] : truth)
  {
    const pcl_ge_test::SceneObject& o = scene.objects[label];
    if (o.kind == pcl_ge_test::SceneObject::Kind::Box)
      continue;
    // The class ("can", "ball") picks the shape.
    pcl::TargetPrimitive primitive;
    std::string why;
    ASSERT_TRUE (pcl::fitInstancePrimitive (*map, id, primitive, &why)) << why;
    SCOPED_TRACE ("object " + std::to_string (label));
    EXPECT_NEAR (primitive.radius, o.size.x (), kFine);
    EXPECT_LT ((primitive.center ().head<2> () - o.center.head<2> ()).norm (), kFine);
    if (o.kind == pcl_ge_test::SceneObject::Kind::Cylinder)
    {
      EXPECT_EQ (primitive.shape, pcl::PrimitiveShape::CYLINDER);
      EXPECT_NEAR (primitive.height, o.size.z (), kFine);
      EXPECT_NEAR (primitive.center ().z (), o.center.z (), kFine);
    }
    else
    {
      EXPECT_EQ (primitive.shape, pcl::PrimitiveShape::SPHERE);
      EXPECT_NEAR (primitive.center ().z (), o.center.z (), kFine);
    }
    // Without the class hint the residual chooses the same shape.
    pcl::PointCloud<pcl::PointXYZ>::Ptr surface (new pcl::PointCloud<pcl::PointXYZ>);
    ASSERT_TRUE (map->getInstanceSurface (id, *surface));
    pcl::TargetPrimitiveFitting<pcl::PointXYZ> fitting;
    fitting.setInputCloud (surface);
    pcl::TargetPrimitive automatic;
    ASSERT_TRUE (fitting.compute (automatic)) << fitting.getLastError ();
    EXPECT_EQ (automatic.shape, primitive.shape);
    // A forced shape wins over the class.
    pcl::TargetPrimitiveFitting<pcl::PointXYZ> forced;
    forced.setShape (o.kind == pcl_ge_test::SceneObject::Kind::Sphere
                       ? pcl::TargetPrimitiveFitting<pcl::PointXYZ>::ShapeChoice::CYLINDER
                       : pcl::TargetPrimitiveFitting<pcl::PointXYZ>::ShapeChoice::SPHERE);
    pcl::TargetPrimitive other;
    if (pcl::fitInstancePrimitive (*map, id, other, &why, &forced))
      EXPECT_NE (other.shape, primitive.shape);
    // A manual pose and size override stays available.
    pcl::TargetPrimitive manual;
    manual.shape = pcl::PrimitiveShape::CYLINDER;
    manual.pose = pcl::makePrimitivePose (o.center, Eigen::Vector3f::UnitZ ());
    manual.radius = 0.05f;
    manual.height = 0.2f;
    pcl::TargetPrimitiveFitting<pcl::PointXYZ> with_manual;
    with_manual.setManualPrimitive (manual);
    pcl::TargetPrimitive got;
    ASSERT_TRUE (pcl::fitInstancePrimitive (*map, id, got, &why, &with_manual)) << why;
    EXPECT_TRUE (got.manual);
    EXPECT_FLOAT_EQ (got.radius, 0.05f);
  }
}

TEST (MultiTSDFMap, TooFewPointsToFitAnInstanceIsAnError)
{
  const auto scene = pcl_ge_test::shelfScene ();
  const auto pose = pcl_ge_test::frontViews (1)[0];
  auto cloud = pcl_ge_test::renderLabelled (scene, kCamera, pose);
  // Keep only a sliver of object 1.
  int kept = 0;
  for (auto& p : *cloud)
    if (p.label == 1 && ++kept > 60)
      p.label = 0;
  pcl::MultiTSDFMap map;
  map.setInputCloud<pcl::PointXYZL> (cloud);
  map.setIntrinsics (kCamera);
  map.setSensorPose (pose);
  ASSERT_TRUE (map.integrate ());
  ASSERT_TRUE (map.hasInstance (1));
  pcl::TargetPrimitiveFitting<pcl::PointXYZ> fitting;
  fitting.setMinPoints (200);
  pcl::TargetPrimitive primitive;
  std::string why;
  EXPECT_FALSE (pcl::fitInstancePrimitive (map, 1, primitive, &why, &fitting));
  EXPECT_NE (why.find ("too few"), std::string::npos) << why;
  EXPECT_NE (why.find ("instance 1"), std::string::npos) << why;
  EXPECT_FALSE (pcl::fitInstancePrimitive (map, 42, primitive, &why));
  EXPECT_NE (why.find ("no instance with id 42"), std::string::npos) << why;
}

TEST (MultiTSDFMap, MosdLabelledAndUnlabelledPathsFindTheSameObjects)
{
  PCL_GE_REQUIRE_DATA ("mosd_tabletop/learn0.pcd");
  const pcl::CameraIntrinsics k = pcl::CameraIntrinsics::primeSenseDefault (); // SOURCE.md
  for (const char* name : {"learn0", "learn8", "learn16", "learn44"})
  {
    SCOPED_TRACE (name);
    const auto cloud = loadMosd (name);
    // Labelled path: per-point labels into the semantic map.
    pcl::MultiTSDFMap::Parameters p;
    p.min_segment_pixels = 500;
    pcl::MultiTSDFMap map (p);
    map.setInputCloud<pcl::PointXYZL> (cloud);
    map.setIntrinsics (k);
    ASSERT_TRUE (map.integrate ());
    std::set<std::uint32_t> objects;
    std::map<std::uint32_t, std::size_t> pixels;
    for (const auto& pt : *cloud)
      if (pt.label != 0 && std::isfinite (pt.z))
        ++pixels[pt.label];
    for (const auto& [id, n] : pixels)
      if (n >= p.min_segment_pixels)
        objects.insert (id);
    const auto ids = map.getInstanceIds ();
    EXPECT_EQ (std::set<std::uint32_t> (ids.begin (), ids.end ()), objects);

    // Unlabelled path: the same cloud fused into one fine map, planes removed, clustered.
    pcl::SparseTSDFVolume plain (p.instance);
    plain.setInputCloud<pcl::PointXYZL> (cloud);
    plain.setIntrinsics (k);
    ASSERT_TRUE (plain.integrate ());
    pcl::PointCloud<pcl::PointXYZ>::Ptr surface (new pcl::PointCloud<pcl::PointXYZ>);
    pcl::grasp_envelope::detail::extractSurfacePoints (plain, *surface);
    pcl::UnlabelledInstanceSegmentation<pcl::PointXYZ> seg;
    seg.setInputCloud (surface);
    seg.setClusterTolerance (0.012f);
    seg.setClusterSizeLimits (200, 10000000);
    pcl::InstanceSegmentation result;
    ASSERT_TRUE (seg.segment (result));

    // Match: each cluster's points take the instance whose surface is within 1.5 voxels.
    pcl::PointCloud<pcl::PointXYZL>::Ptr instance_surface (new pcl::PointCloud<pcl::PointXYZL>);
    for (const std::uint32_t id : ids)
    {
      pcl::PointCloud<pcl::PointXYZ> s;
      map.getInstanceSurface (id, s);
      for (const auto& q : s)
      {
        pcl::PointXYZL l;
        l.x = q.x;
        l.y = q.y;
        l.z = q.z;
        l.label = id;
        instance_surface->push_back (l);
      }
    }
    pcl::KdTreeFLANN<pcl::PointXYZL> tree;
    tree.setInputCloud (instance_surface);
    std::map<std::uint32_t, std::size_t> cluster_of; // instance → clusters where it is the majority
    for (const auto& c : result.clusters)
    {
      std::map<std::uint32_t, std::size_t> votes;
      for (const int i : c.indices)
      {
        pcl::PointXYZL q;
        q.x = (*surface)[i].x;
        q.y = (*surface)[i].y;
        q.z = (*surface)[i].z;
        pcl::Indices nn (1);
        std::vector<float> d2 (1);
        if (tree.nearestKSearch (q, 1, nn, d2) == 1 && d2[0] < 0.0075f * 0.0075f)
          ++votes[(*instance_surface)[nn[0]].label];
        else
          ++votes[0];
      }
      std::uint32_t best = 0;
      std::size_t most = 0;
      for (const auto& [id, n] : votes)
        if (n > most)
          best = id, most = n;
      EXPECT_NE (best, 0u) << "a cluster of " << c.indices.size () << " points belongs to no instance";
      EXPECT_GE (static_cast<double> (most) / c.indices.size (), 0.8);
      ++cluster_of[best];
    }
    for (const std::uint32_t id : ids)
      EXPECT_EQ (cluster_of[id], 1u) << "instance " << id;
    EXPECT_EQ (result.clusters.size (), ids.size ());
  }
}

TEST (MultiTSDFMap, GraspEnvelopeEstimationReadsTargetOthersAndBackground)
{
  // Target = cylinder 1's fine map, other objects = the other instances, environment = the
  // background. With the default unknown policy (occupied for the palm) these four views
  // from the front leave every palm pose of this small grid touching unobserved space (the
  // background certifies free space in whole 8 cm blocks only), so the envelopes are checked
  // with unknown space free, and the default policy may only remove samples.
  const auto map = fuseShelf (pcl::InstanceLabelMode::CONSISTENT_IDS);
  const auto scene = pcl_ge_test::shelfScene ();
  ASSERT_TRUE (map->setTargetInstance (1));
  pcl::TargetPrimitive fitted;
  std::string why;
  ASSERT_TRUE (pcl::fitInstancePrimitive (*map, 1, fitted, &why)) << why;
  ASSERT_EQ (fitted.shape, pcl::PrimitiveShape::CYLINDER);

  const float res = 0.01f;
  pcl::GraspEnvelopePrimitive prim
    = pcl::GraspEnvelopePrimitive::cylinder (0.1f, 0.2f, 5, 40, -0.03f, 0.03f, 3);
  prim.setPose (fitted.pose);
  pcl::CollisionMapPrecompute pre;
  pre.setGripper (pcl::GripperModel::velvetFingers ());
  pre.setPrimitive (prim);
  pre.setResolution (res);
  auto collision_map = std::make_shared<pcl::CollisionMap> ();
  ASSERT_TRUE (pre.compute (*collision_map));

  pcl::GraspEnvelopeEstimation<pcl::PointXYZ> est;
  est.setOccupancySource (map);
  est.setPrimitive (prim);
  est.setCollisionMap (collision_map);
  est.setMaxEnvelopes (3);
  std::vector<pcl::GraspEnvelope> envelopes;
  ASSERT_TRUE (est.compute (envelopes)) << est.getLastError ();
  EXPECT_GT (est.getTiming ().pass.target_cells, 0u);
  std::printf ("unknown palm-occupied: %zu envelopes, %zu valid samples of %zu (%s)\n", envelopes.size (),
               est.getValidCount (), est.getSampleStates ().size (), est.getNoEnvelopeReason ().c_str ());
  // The exact reference on the same occupancy (known cells as points at their centres, the
  // unknown ones occupied for the palm only is not expressible there: compare the pass with
  // unknown space free against the reference on the known cells).
  std::vector<pcl::OccupancyCell> cells;
  ASSERT_TRUE (map->getCells (pcl::grasp_envelope::detail::reachRegion (*collision_map, prim.getPose ()), res,
                              false, cells));
  std::vector<Eigen::Vector3f> points;
  std::vector<std::uint8_t> is_target;
  std::size_t others = 0;
  for (const auto& c : cells)
  {
    points.push_back ((c.index.cast<float> () + Eigen::Vector3f::Constant (0.5f)) * res);
    is_target.push_back (c.label == pcl::CellLabel::TARGET);
    others += c.label == pcl::CellLabel::OTHER_OBJECT;
  }
  EXPECT_GT (others, 0u) << "the reach must include other objects, or the test proves little";
  pcl::GraspEnvelopeEstimation<pcl::PointXYZ> known_only;
  known_only.setOccupancySource (map);
  known_only.setPrimitive (prim);
  known_only.setCollisionMap (collision_map);
  known_only.setUnknownPolicy (false, false);
  std::vector<pcl::GraspEnvelope> free_envelopes;
  ASSERT_TRUE (known_only.compute (free_envelopes)) << known_only.getLastError ();
  ASSERT_FALSE (free_envelopes.empty ()) << known_only.getNoEnvelopeReason ();
  std::printf ("unknown free: %zu envelopes, Q %zu, %zu valid samples of %zu\n", free_envelopes.size (),
               free_envelopes[0].quality, known_only.getValidCount (), known_only.getSampleStates ().size ());
  std::vector<pcl::GraspSampleState> exact;
  pcl::grasp_envelope::reference::sampleStatesExhaustive (
    prim, collision_map->getGripper (), points, is_target, 2.f * collision_map->getMargin (), exact);
  const auto cmp
    = pcl::grasp_envelope::reference::compareSampleStates (prim, known_only.getSampleStates (), exact);
  EXPECT_TRUE (cmp.sound ()) << cmp.first_problem;
  EXPECT_GT (cmp.fast_valid, 0u);
  EXPECT_EQ (pcl::grasp_envelope::reference::verifyEnvelopes (free_envelopes, exact, &why), 0u) << why;
  // Treating unknown space as palm-occupied can only remove valid samples.
  EXPECT_LE (est.getValidCount (), known_only.getValidCount ());

  // Without a target the map has no target cells: the envelope estimation says so.
  map->clearTargetInstance ();
  std::vector<pcl::GraspEnvelope> none;
  ASSERT_TRUE (known_only.compute (none)) << known_only.getLastError ();
  EXPECT_TRUE (none.empty ());
  EXPECT_FALSE (known_only.getNoEnvelopeReason ().empty ());
}
