// GraspEnvelopeEstimation: the collision pass against the exact reference on cluttered scenes,
// envelopes, occupancy sources, unknown-space policy, approach cone and bad input.
#include <pcl_grasp_envelope/envelope/grasp_envelope_estimation.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_reference.h>
#include <pcl_grasp_envelope/envelope/point_cloud_occupancy_source.h>

#include <pcl/common/io.h>
#include <pcl/exceptions.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <map>
#include <thread>

#include "support/cluttered_scene.h"

namespace
{

pcl::GraspEnvelopePrimitive
smallGrid (bool sphere)
{
  return sphere ? pcl::GraspEnvelopePrimitive::sphere (0.1f, 0.3f, 5, 40, 0.f, 1.5f, 4)
                : pcl::GraspEnvelopePrimitive::cylinder (0.1f, 0.3f, 5, 40, -0.1f, 0.1f, 4);
}

pcl::CollisionMap::ConstPtr
mapFor (const pcl::GraspEnvelopePrimitive& prim, float res)
{
  static std::map<std::string, pcl::CollisionMap::ConstPtr> cache;
  const std::string key = prim.getParameterSignature () + "@" + std::to_string (res);
  auto it = cache.find (key);
  if (it != cache.end ())
    return it->second;
  pcl::CollisionMapPrecompute pre;
  pre.setGripper (pcl::GripperModel::velvetFingers ());
  pre.setPrimitive (prim);
  pre.setResolution (res);
  auto map = std::make_shared<pcl::CollisionMap> ();
  EXPECT_TRUE (pre.compute (*map));
  cache[key] = map;
  return map;
}

std::vector<Eigen::Vector3f>
positions (const pcl::PointCloud<pcl::PointXYZL>& cloud)
{
  std::vector<Eigen::Vector3f> p;
  for (const auto& q : cloud)
    p.push_back (q.getVector3fMap ());
  return p;
}

std::vector<std::uint8_t>
targetFlags (const pcl::PointCloud<pcl::PointXYZL>& cloud)
{
  std::vector<std::uint8_t> t;
  for (const auto& q : cloud)
    t.push_back (q.label == pcl_ge_test::kTarget ? 1 : 0);
  return t;
}

struct Comparison
{
  pcl::grasp_envelope::reference::SampleStateComparison cmp;
  std::vector<pcl::GraspEnvelope> envelopes;
  std::vector<pcl::GraspSampleState> exact;
};

Comparison
runAgainstReference (unsigned seed, bool sphere, float res, int clutter)
{
  const auto scene = pcl_ge_test::makeClutteredShelf (seed, clutter, 0.005f);
  pcl::GraspEnvelopePrimitive prim = smallGrid (sphere);
  // A little tilt and rotation: the map must not depend on the scene being grid-aligned.
  Eigen::Isometry3f pose = scene.primitive_pose;
  pose.linear () = (Eigen::AngleAxisf (0.3f * (seed % 7), Eigen::Vector3f::UnitZ ())
                    * Eigen::AngleAxisf (0.05f * (seed % 3), Eigen::Vector3f::UnitX ()))
                     .toRotationMatrix ();
  prim.setPose (pose);
  const auto map = mapFor (prim, res);

  pcl::GraspEnvelopeEstimation<pcl::PointXYZL> est;
  est.setInputCloud (scene.cloud);
  est.setTargetLabel (pcl_ge_test::kTarget);
  est.setPrimitive (prim);
  est.setCollisionMap (map);
  est.setMaxEnvelopes (3);
  Comparison out;
  EXPECT_TRUE (est.compute (out.envelopes)) << est.getLastError ();
  pcl::grasp_envelope::reference::sampleStatesExhaustive (prim, map->getGripper (), positions (*scene.cloud),
                                                          targetFlags (*scene.cloud), -est.getContactInset (),
                                                          out.exact);
  out.cmp = pcl::grasp_envelope::reference::compareSampleStates (prim, est.getSampleStates (), out.exact);
  return out;
}

} // namespace

TEST (GraspEnvelopeEstimation, NoFalseValidSampleOnClutteredScenes)
{
  // Randomized: scenes, primitive types, resolutions. Seeds are printed on failure.
  // kept share = reference-valid samples the fast pass also keeps: the cost of the map's
  // conservative margin (√3·R around every footprint) and of whole-cell occupancy.
  std::map<float, double> sum_kept, worst_kept;
  std::map<float, int> runs;
  std::size_t total_ref_valid = 0;
  int runs_with_valid = 0;
  for (unsigned seed = 1; seed <= 5; ++seed)
    for (const bool sphere : {false, true})
      for (const float res : {0.01f, 0.005f})
      {
        if (res < 0.009f && seed > 2)
          continue; // 5 mm on two scenes keeps the suite fast
        const Comparison c = runAgainstReference (seed, sphere, res, 4 + static_cast<int> (seed % 4));
        SCOPED_TRACE (::testing::Message ()
                      << "seed " << seed << (sphere ? " sphere " : " cylinder ") << res << " m");
        EXPECT_TRUE (c.cmp.sound ()) << c.cmp.first_problem;
        EXPECT_EQ (c.cmp.false_valid, 0u);
        EXPECT_EQ (c.cmp.interval_escapes, 0u);
        std::string why;
        EXPECT_EQ (pcl::grasp_envelope::reference::verifyEnvelopes (c.envelopes, c.exact, &why), 0u) << why;
        runs_with_valid += c.cmp.fast_valid > 0 ? 1 : 0;
        worst_kept.emplace (res, 1.0);
        worst_kept[res] = std::min (worst_kept[res], c.cmp.keptShare ());
        sum_kept[res] += c.cmp.keptShare ();
        ++runs[res];
        total_ref_valid += c.cmp.reference_valid;
        std::cout << "[ kept ] seed " << seed << (sphere ? " sphere  " : " cylinder ") << res * 1000
                  << " mm: fast " << c.cmp.fast_valid << " / reference " << c.cmp.reference_valid
                  << " valid, kept " << 100.0 * c.cmp.keptShare () << " %\n";
      }
  for (const auto& [res, n] : runs)
    std::cout << "[ kept ] " << res * 1000 << " mm: mean " << 100.0 * sum_kept[res] / n << " %, worst "
              << 100.0 * worst_kept[res] << " % over " << n << " runs\n";
  EXPECT_GT (total_ref_valid, 0u) << "the scenes must leave valid postures, or the test proves nothing";
  // The cost of being conservative against the exact reference (contact only where a finger
  // box really sweeps a target point), bounded from the measured shares with slack for other
  // random scenes. With the narrow phase (every sample with grown contact tested against the
  // real 2.5 mm cubes its cells hold, not against cells grown by √3·R) measured: 10 mm mean
  // 0.97, worst 0.89; 5 mm mean 0.97, worst 0.94. (The grown footprints alone kept 0.37 / 0.80
  // on average.)
  EXPECT_GE (runs_with_valid, 13) << "of 14 runs, the fast pass must keep something in almost all";
  EXPECT_GE (sum_kept[0.01f] / runs[0.01f], 0.9);
  EXPECT_GE (sum_kept[0.005f] / runs[0.005f], 0.9);
  EXPECT_GE (worst_kept[0.01f], 0.8);
  EXPECT_GE (worst_kept[0.005f], 0.85);
}

namespace
{

// The scene of runAgainstReference, without tilt, for the API tests.
struct EstimationFixture
{
  pcl_ge_test::ClutteredScene scene;
  pcl::GraspEnvelopePrimitive primitive;
  pcl::CollisionMap::ConstPtr map;
};

EstimationFixture
makeSetup (unsigned seed, bool sphere = false, int clutter = 5)
{
  EstimationFixture s;
  s.scene = pcl_ge_test::makeClutteredShelf (seed, clutter);
  s.primitive = smallGrid (sphere);
  s.primitive.setPose (s.scene.primitive_pose);
  s.map = mapFor (s.primitive, 0.01f);
  return s;
}

std::size_t
countValid (const std::vector<pcl::GraspSampleState>& states)
{
  std::size_t n = 0;
  for (const auto& s : states)
    n += s.valid () ? 1 : 0;
  return n;
}

bool
sameStates (const std::vector<pcl::GraspSampleState>& a, const std::vector<pcl::GraspSampleState>& b)
{
  if (a.size () != b.size ())
    return false;
  for (std::size_t n = 0; n < a.size (); ++n)
    if (a[n].valid () != b[n].valid () || a[n].palm_collision != b[n].palm_collision
        || a[n].target_contact != b[n].target_contact || a[n].q_min != b[n].q_min || a[n].q_max != b[n].q_max)
      return false;
  return true;
}

} // namespace

TEST (GraspEnvelopeEstimation, EnvelopesAreRankedValidAndWithinTop)
{
  const EstimationFixture s = makeSetup (3);
  pcl::GraspEnvelopeEstimation<pcl::PointXYZL> est;
  est.setInputCloud (s.scene.cloud);
  est.setTargetLabel (pcl_ge_test::kTarget);
  est.setPrimitive (s.primitive);
  est.setCollisionMap (s.map);
  est.setMaxEnvelopes (4);
  std::vector<pcl::GraspEnvelope> envs;
  ASSERT_TRUE (est.compute (envs)) << est.getLastError ();
  ASSERT_FALSE (envs.empty ()) << est.getNoEnvelopeReason ();
  EXPECT_LE (envs.size (), 4u);
  const auto& states = est.getSampleStates ();
  std::vector<bool> used (states.size (), false);
  for (std::size_t e = 0; e < envs.size (); ++e)
  {
    EXPECT_EQ (envs[e].rank, static_cast<int> (e));
    if (e > 0)
      EXPECT_LE (envs[e].quality, envs[e - 1].quality);
    EXPECT_EQ (envs[e].quality, envs[e].samples.size ());
    EXPECT_LT (envs[e].q_min, envs[e].q_max);
    for (const auto& m : envs[e].samples)
    {
      const std::size_t n = s.primitive.linearIndex (m.index);
      ASSERT_LT (n, states.size ());
      EXPECT_TRUE (states[n].valid ());
      EXPECT_FALSE (used[n]) << "envelopes must be disjoint";
      used[n] = true;
      EXPECT_GE (envs[e].q_min, states[n].q_min);
      EXPECT_LE (envs[e].q_max, states[n].q_max);
      // The member pose is the primitive pose times the sample pose.
      const Eigen::Isometry3f expected = s.primitive.getPose () * s.primitive.samplePose (n);
      EXPECT_TRUE (m.pose.isApprox (expected, 1e-4f));
    }
  }
  EXPECT_EQ (est.getValidCount (), countValid (states));
  EXPECT_GT (est.getTiming ().pass.target_cells, 0u);
}

TEST (GraspEnvelopeEstimation, IndicesLabelAndOccupancySourceAgree)
{
  // No cell holds both target and other points (board removed under the target), so the
  // label-only OccupancySource path sees the same cells as the flagged cloud path.
  EstimationFixture s = makeSetup (5);
  auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZL>> ();
  const Eigen::Vector3f c = s.scene.primitive_pose.translation ();
  std::vector<int> target;
  for (const auto& p : *s.scene.cloud)
  {
    if (p.label != pcl_ge_test::kTarget && std::hypot (p.x - c.x (), p.y - c.y ()) < 0.06f && p.z < 0.03f)
      continue;
    if (p.label == pcl_ge_test::kTarget)
      target.push_back (static_cast<int> (cloud->size ()));
    cloud->push_back (p);
  }
  pcl::GraspEnvelopeEstimation<pcl::PointXYZL> by_label, by_indices, by_source;
  for (auto* e : {&by_label, &by_indices, &by_source})
  {
    e->setPrimitive (s.primitive);
    e->setCollisionMap (s.map);
  }
  by_label.setInputCloud (cloud);
  by_label.setTargetLabel (pcl_ge_test::kTarget);
  by_indices.setInputCloud (cloud);
  by_indices.setIndices (target);
  auto source = std::make_shared<pcl::PointCloudOccupancySource<pcl::PointXYZL>> ();
  source->setInputCloud (cloud);
  source->setTargetIndices (target);
  ASSERT_TRUE (source->prepare (0.01f));
  by_source.setOccupancySource (source);
  std::vector<pcl::GraspEnvelope> a, b, d;
  ASSERT_TRUE (by_label.compute (a));
  ASSERT_TRUE (by_indices.compute (b));
  ASSERT_TRUE (by_source.compute (d));
  EXPECT_GT (countValid (by_label.getSampleStates ()), 0u);
  EXPECT_TRUE (sameStates (by_label.getSampleStates (), by_indices.getSampleStates ()));
  EXPECT_TRUE (sameStates (by_label.getSampleStates (), by_source.getSampleStates ()));
  ASSERT_EQ (a.size (), d.size ());
  for (std::size_t e = 0; e < a.size (); ++e)
    EXPECT_EQ (a[e].quality, d[e].quality);
  // PCL's index containers name the same target, under both names
  pcl::GraspEnvelopeEstimation<pcl::PointXYZL> by_ptr, by_point_indices;
  for (auto* e : {&by_ptr, &by_point_indices})
  {
    e->setPrimitive (s.primitive);
    e->setCollisionMap (s.map);
    e->setInputCloud (cloud);
  }
  EXPECT_EQ (by_ptr.getInputCloud (), cloud);
  by_ptr.setIndices (pcl::IndicesPtr (new pcl::Indices (target.begin (), target.end ())));
  auto point_indices = std::make_shared<pcl::PointIndices> ();
  point_indices->indices.assign (target.begin (), target.end ());
  by_point_indices.setTargetIndices (pcl::PointIndices::ConstPtr (point_indices));
  EXPECT_EQ (by_point_indices.getTargetIndices (), target);
  std::vector<pcl::GraspEnvelope> e1, e2;
  ASSERT_TRUE (by_ptr.compute (e1));
  ASSERT_TRUE (by_point_indices.compute (e2));
  EXPECT_TRUE (sameStates (by_label.getSampleStates (), by_ptr.getSampleStates ()));
  EXPECT_TRUE (sameStates (by_label.getSampleStates (), by_point_indices.getSampleStates ()));
  // A second compute reuses the cached voxelization and gives the same result.
  std::vector<pcl::GraspEnvelope> again;
  ASSERT_TRUE (by_label.compute (again));
  EXPECT_EQ (by_label.getTiming ().voxelization_ms, 0.0);
  ASSERT_EQ (again.size (), a.size ());
  for (std::size_t e = 0; e < a.size (); ++e)
    EXPECT_EQ (again[e].quality, a[e].quality);
}

TEST (GraspEnvelopeEstimation, ApproachConeKeepsOnlyDirectionsInside)
{
  const EstimationFixture s = makeSetup (2);
  pcl::GraspEnvelopeEstimation<pcl::PointXYZL> est;
  est.setInputCloud (s.scene.cloud);
  est.setTargetLabel (pcl_ge_test::kTarget);
  est.setPrimitive (s.primitive);
  est.setCollisionMap (s.map);
  est.setMaxEnvelopes (3);
  std::vector<pcl::GraspEnvelope> free_envs;
  ASSERT_TRUE (est.compute (free_envs));
  const std::size_t all_valid = est.getValidCount ();
  ASSERT_GT (all_valid, 0u);

  // Approach from the open front of the shelf (−y, towards +y): the π/2 cone of Sec. IV-B.
  const Eigen::Vector3f dir = Eigen::Vector3f::UnitY ();
  est.setApproachCone (dir);
  std::vector<pcl::GraspEnvelope> cone_envs;
  ASSERT_TRUE (est.compute (cone_envs)) << est.getLastError ();
  EXPECT_LT (est.getValidCount (), all_valid);
  // Brute force: samples valid but for the cone whose approach axis is within π/4 (the default
  // half-angle) of the direction. getSampleStates() carries the cone (outside_cone), so its
  // valid() agrees with getValidCount().
  std::size_t expected = 0;
  for (std::size_t n = 0; n < est.getSampleStates ().size (); ++n)
  {
    const pcl::GraspSampleState& st = est.getSampleStates ()[n];
    const Eigen::Vector3f z = (s.primitive.getPose () * s.primitive.samplePose (n)).linear ().col (2);
    const bool inside = z.dot (dir) >= std::cos (static_cast<float> (M_PI / 4.0));
    EXPECT_EQ (st.outside_cone, !inside) << "sample " << n;
    if (!st.palm_collision && st.target_contact && st.q_min < st.q_max)
      expected += inside ? 1 : 0;
  }
  EXPECT_EQ (est.getValidCount (), expected);
  EXPECT_EQ (countValid (est.getSampleStates ()), est.getValidCount ());
  EXPECT_EQ (est.getDiagnosis ().valid, est.getValidCount ());
  EXPECT_GT (est.getDiagnosis ().outside_cone, 0u);
  // computeSampleStates() applies the same cone.
  std::vector<pcl::GraspSampleState> states;
  ASSERT_TRUE (est.computeSampleStates (states));
  EXPECT_EQ (countValid (states), expected);
  EXPECT_EQ (est.getValidCount (), expected);
  // The half-angle is the one the envelopes' APPROACH_CONE constraints use: a cone of
  // half-angle θ keeps exactly the samples within θ of the direction.
  EXPECT_FLOAT_EQ (est.getApproachConeHalfAngle (), static_cast<float> (M_PI / 4.0));
  for (const auto& env : cone_envs)
    for (const auto& m : env.samples)
      EXPECT_GE (m.pose.linear ().col (2).dot (dir), std::cos (static_cast<float> (M_PI / 4.0)) - 1e-5f);

  // A full-sphere cone (half-angle π) removes nothing; clearing it restores the result.
  est.setApproachCone (dir, static_cast<float> (M_PI));
  ASSERT_TRUE (est.compute (cone_envs));
  EXPECT_EQ (est.getValidCount (), all_valid);
  est.clearApproachCone ();
  ASSERT_TRUE (est.compute (cone_envs));
  EXPECT_EQ (est.getValidCount (), all_valid);
  // A cone pointing where no valid sample approaches from gives an empty result with a reason.
  est.setApproachCone (-Eigen::Vector3f::UnitZ (), 0.05f);
  ASSERT_TRUE (est.compute (cone_envs));
  if (est.getValidCount () == 0)
  {
    EXPECT_TRUE (cone_envs.empty ());
    EXPECT_FALSE (est.getNoEnvelopeReason ().empty ());
  }
}

TEST (GraspEnvelopeEstimation, ConcurrentEstimatorsOnOneSharedMap)
{
  const EstimationFixture s = makeSetup (4);
  const pcl::CollisionMap::ConstPtr map = s.map;
  auto run
    = [&] (const Eigen::Vector3f& shift, std::vector<pcl::GraspSampleState>& states, std::size_t& quality)
  {
    pcl::GraspEnvelopeEstimation<pcl::PointXYZL> est;
    est.setInputCloud (s.scene.cloud);
    est.setTargetLabel (pcl_ge_test::kTarget);
    pcl::GraspEnvelopePrimitive p = s.primitive;
    Eigen::Isometry3f pose = p.getPose ();
    pose.translation () += shift;
    p.setPose (pose);
    est.setPrimitive (p);
    est.setCollisionMap (map);
    std::vector<pcl::GraspEnvelope> envs;
    EXPECT_TRUE (est.compute (envs));
    states = est.getSampleStates ();
    quality = envs.empty () ? 0 : envs.front ().quality;
  };
  const int kThreads = 4;
  std::vector<std::vector<pcl::GraspSampleState>> serial (kThreads), parallel (kThreads);
  std::vector<std::size_t> q_serial (kThreads), q_parallel (kThreads);
  auto shift = [] (int t) { return Eigen::Vector3f (0.005f * t, 0.f, 0.01f * t); };
  for (int t = 0; t < kThreads; ++t)
    run (shift (t), serial[t], q_serial[t]);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t)
    threads.emplace_back ([&, t] { run (shift (t), parallel[t], q_parallel[t]); });
  for (auto& th : threads)
    th.join ();
  for (int t = 0; t < kThreads; ++t)
  {
    EXPECT_TRUE (sameStates (serial[t], parallel[t])) << "thread " << t;
    EXPECT_EQ (q_serial[t], q_parallel[t]);
  }
}

TEST (GraspEnvelopeEstimation, BadInputErrorsNameTheProblem)
{
  const EstimationFixture s = makeSetup (1);
  auto configured = [&] (pcl::GraspEnvelopeEstimation<pcl::PointXYZL>& est)
  {
    est.setInputCloud (s.scene.cloud);
    est.setTargetLabel (pcl_ge_test::kTarget);
    est.setPrimitive (s.primitive);
    est.setCollisionMap (s.map);
  };
  std::vector<pcl::GraspEnvelope> envs;
  {
    pcl::GraspEnvelopeEstimation<pcl::PointXYZL> est;
    configured (est);
    est.setCollisionMap (nullptr);
    EXPECT_FALSE (est.compute (envs));
    EXPECT_NE (est.getLastError ().find ("collision map"), std::string::npos) << est.getLastError ();
    EXPECT_TRUE (est.getNoEnvelopeReason ().empty ()) << "an error is not an explanation of an empty result";
  }
  {
    pcl::GraspEnvelopeEstimation<pcl::PointXYZL> est;
    configured (est);
    est.setIndices ({0, 1, static_cast<int> (s.scene.cloud->size ())});
    EXPECT_FALSE (est.compute (envs));
    EXPECT_NE (est.getLastError ().find ("out of range"), std::string::npos) << est.getLastError ();
    est.setIndices ({-3});
    EXPECT_FALSE (est.compute (envs));
  }
  {
    pcl::GraspEnvelopeEstimation<pcl::PointXYZL> est;
    configured (est);
    Eigen::Isometry3f bad = s.primitive.getPose ();
    bad.linear () (0, 1) += 0.2f; // not orthonormal
    EXPECT_FALSE (est.setPrimitivePose (bad));
    EXPECT_NE (est.getLastError ().find ("rigid"), std::string::npos) << est.getLastError ();
    pcl::GraspEnvelopePrimitive p = s.primitive;
    EXPECT_THROW (p.setPose (bad), pcl::PCLException);
    // The rejected pose left the previous one in place.
    EXPECT_TRUE (est.compute (envs)) << est.getLastError ();
    EXPECT_TRUE (est.getPrimitive ().getPose ().isApprox (s.primitive.getPose ()));
  }
  {
    pcl::GraspEnvelopeEstimation<pcl::PointXYZL> est;
    configured (est);
    est.setGripper (pcl::GripperModel::parallelJaw ());
    EXPECT_FALSE (est.compute (envs));
    EXPECT_NE (est.getLastError ().find ("gripper"), std::string::npos) << est.getLastError ();
  }
  {
    pcl::GraspEnvelopeEstimation<pcl::PointXYZL> est;
    configured (est);
    est.setPrimitive (pcl::GraspEnvelopePrimitive::cylinder (0.1f, 0.3f, 6, 40, -0.1f, 0.1f, 4));
    EXPECT_FALSE (est.compute (envs)) << "a grid other than the map's";
    EXPECT_FALSE (est.getLastError ().empty ());
  }
  {
    pcl::GraspEnvelopeEstimation<pcl::PointXYZL> est;
    configured (est);
    est.setApproachCone (Eigen::Vector3f::Zero ());
    EXPECT_FALSE (est.compute (envs));
    EXPECT_NE (est.getLastError ().find ("cone"), std::string::npos);
    est.setApproachCone (Eigen::Vector3f::UnitZ (), 4.f); // more than π
    EXPECT_FALSE (est.compute (envs));
    EXPECT_NE (est.getLastError ().find ("half-angle"), std::string::npos) << est.getLastError ();
  }
  {
    // Neither setPrimitive() nor setPrimitivePose(): an error, not a silent default pose.
    pcl::GraspEnvelopeEstimation<pcl::PointXYZL> est;
    est.setInputCloud (s.scene.cloud);
    est.setTargetLabel (pcl_ge_test::kTarget);
    est.setCollisionMap (s.map);
    EXPECT_FALSE (est.compute (envs));
    EXPECT_NE (est.getLastError ().find ("primitive pose"), std::string::npos) << est.getLastError ();
  }
  {
    // A target label on a point type without labels.
    auto xyz = std::make_shared<pcl::PointCloud<pcl::PointXYZ>> ();
    pcl::copyPointCloud (*s.scene.cloud, *xyz);
    pcl::GraspEnvelopeEstimation<pcl::PointXYZ> est;
    est.setInputCloud (xyz);
    est.setTargetLabel (1);
    est.setPrimitive (s.primitive);
    est.setCollisionMap (s.map);
    EXPECT_FALSE (est.compute (envs));
    EXPECT_NE (est.getLastError ().find ("label"), std::string::npos) << est.getLastError ();
    // With indices, the same cloud works.
    est.setIndices (s.scene.target_indices);
    EXPECT_TRUE (est.compute (envs)) << est.getLastError ();
    EXPECT_FALSE (envs.empty ());
  }
  {
    pcl::GraspEnvelopeEstimation<pcl::PointXYZL> est;
    est.setPrimitive (s.primitive);
    est.setCollisionMap (s.map);
    EXPECT_FALSE (est.compute (envs));
    EXPECT_NE (est.getLastError ().find ("no scene"), std::string::npos);
  }
}

TEST (GraspEnvelopeEstimation, EmptyResultsCarryAReason)
{
  const EstimationFixture s = makeSetup (1);
  std::vector<pcl::GraspEnvelope> envs;
  auto expectEmpty = [&] (pcl::GraspEnvelopeEstimation<pcl::PointXYZL>& est, const char* what)
  {
    SCOPED_TRACE (what);
    est.setPrimitive (s.primitive);
    est.setCollisionMap (s.map);
    EXPECT_TRUE (est.compute (envs)) << est.getLastError ();
    EXPECT_TRUE (envs.empty ());
    EXPECT_FALSE (est.getNoEnvelopeReason ().empty ());
    EXPECT_TRUE (est.getLastError ().empty ()) << "an empty result is not an error";
    EXPECT_EQ (est.getValidCount (), 0u);
  };
  {
    pcl::GraspEnvelopeEstimation<pcl::PointXYZL> est;
    est.setInputCloud (std::make_shared<pcl::PointCloud<pcl::PointXYZL>> ());
    est.setIndices ({});
    expectEmpty (est, "empty scene");
  }
  {
    auto nan_cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZL>> ();
    pcl::PointXYZL p;
    p.x = std::numeric_limits<float>::quiet_NaN ();
    p.y = std::numeric_limits<float>::infinity ();
    p.z = 0.f;
    p.label = pcl_ge_test::kTarget;
    nan_cloud->resize (100, p);
    pcl::GraspEnvelopeEstimation<pcl::PointXYZL> est;
    est.setInputCloud (nan_cloud);
    est.setTargetLabel (pcl_ge_test::kTarget);
    expectEmpty (est, "only NaN / Inf points");
  }
  {
    pcl::GraspEnvelopeEstimation<pcl::PointXYZL> est;
    est.setInputCloud (s.scene.cloud);
    est.setTargetLabel (99); // no such object
    expectEmpty (est, "target label absent");
  }
  {
    // The primitive 2 m away from the target: no sample touches it.
    pcl::GraspEnvelopeEstimation<pcl::PointXYZL> est;
    est.setInputCloud (s.scene.cloud);
    est.setTargetLabel (pcl_ge_test::kTarget);
    pcl::GraspEnvelopePrimitive far = s.primitive;
    Eigen::Isometry3f pose = far.getPose ();
    pose.translation () += Eigen::Vector3f (2.f, 0.f, 0.f);
    far.setPose (pose);
    est.setPrimitive (far);
    est.setCollisionMap (s.map);
    EXPECT_TRUE (est.compute (envs));
    EXPECT_TRUE (envs.empty ());
    EXPECT_FALSE (est.getNoEnvelopeReason ().empty ());
  }
}

TEST (GraspEnvelopeEstimation, PrimitivePoseAloneUsesTheMapGrid)
{
  // setPrimitivePose() without setPrimitive(): the map's grid at that pose, the same result as
  // setPrimitive() with the same grid and pose (it used to be reset to identity).
  const EstimationFixture s = makeSetup (3);
  std::vector<pcl::GraspEnvelope> by_primitive, by_pose;
  pcl::GraspEnvelopeEstimation<pcl::PointXYZL> a, b;
  for (auto* est : {&a, &b})
  {
    est->setInputCloud (s.scene.cloud);
    est->setTargetLabel (pcl_ge_test::kTarget);
    est->setCollisionMap (s.map);
    est->setMaxEnvelopes (2);
  }
  a.setPrimitive (s.primitive);
  ASSERT_TRUE (b.setPrimitivePose (s.primitive.getPose ()));
  ASSERT_TRUE (a.compute (by_primitive)) << a.getLastError ();
  ASSERT_TRUE (b.compute (by_pose)) << b.getLastError ();
  ASSERT_FALSE (by_primitive.empty ()) << a.getNoEnvelopeReason ();
  ASSERT_EQ (by_pose.size (), by_primitive.size ()) << b.getNoEnvelopeReason ();
  EXPECT_TRUE (b.getPrimitive ().getPose ().isApprox (s.primitive.getPose ()));
  EXPECT_TRUE (b.getPrimitive ().sameGrid (s.map->getPrimitive ()));
  for (std::size_t e = 0; e < by_pose.size (); ++e)
  {
    EXPECT_EQ (by_pose[e].quality, by_primitive[e].quality);
    EXPECT_EQ (by_pose[e].index_box.lo, by_primitive[e].index_box.lo);
  }
  EXPECT_TRUE (sameStates (a.getSampleStates (), b.getSampleStates ()));
}

TEST (GraspEnvelopeEstimation, DiagnosisCountsEverySampleOnce)
{
  const EstimationFixture s = makeSetup (4);
  pcl::GraspEnvelopeEstimation<pcl::PointXYZL> est;
  est.setInputCloud (s.scene.cloud);
  est.setTargetLabel (pcl_ge_test::kTarget);
  est.setPrimitive (s.primitive);
  est.setCollisionMap (s.map);
  std::vector<pcl::GraspEnvelope> envs;
  ASSERT_TRUE (est.compute (envs)) << est.getLastError ();
  const pcl::GraspEnvelopeDiagnosis& d = est.getDiagnosis ();
  ASSERT_TRUE (d.available);
  EXPECT_EQ (d.samples, s.primitive.size ());
  EXPECT_EQ (d.no_target_contact + d.palm_occupied + d.palm_unknown + d.fingers_blocked + d.outside_cone
               + d.valid,
             d.samples);
  EXPECT_EQ (d.valid, est.getValidCount ());
  EXPECT_LE (d.fingers_blocked_by_unknown, d.fingers_blocked);
  // By brute force over the states, in the documented order.
  std::size_t no_contact = 0, palm = 0, blocked = 0;
  for (const auto& st : est.getSampleStates ())
  {
    if (!st.target_contact)
      ++no_contact;
    else if (st.palm_collision)
      ++palm;
    else if (!(st.q_min < st.q_max))
      ++blocked;
  }
  EXPECT_EQ (d.no_target_contact, no_contact);
  EXPECT_EQ (d.palm_occupied + d.palm_unknown, palm);
  EXPECT_EQ (d.fingers_blocked, blocked);
  // This cloud has no viewpoint (unorganized, default sensor pose): no unknown cell at all.
  EXPECT_EQ (d.unknown_cells, 0u);
  EXPECT_EQ (d.palm_unknown, 0u);
  EXPECT_EQ (d.blocking_unknown_cells, 0u);
  EXPECT_TRUE (d.palm_unknown_occupied && d.fingers_unknown_occupied) << "the conservative default";
  EXPECT_FALSE (d.summary ().empty ());
  EXPECT_FALSE (d.dominantRule ().empty ());
}

TEST (GraspEnvelopeEstimation, ContactInsetNeedsATargetPointThatDeepInsideAFinger)
{
  // Oracle from the gripper model alone: a valid sample's finger box, shrunk by the inset on
  // every face, holds a target point at some opening in [0, q_min] (dense scan of the openings,
  // point-in-box tests; no cover intervals). A sphere grid: many of its samples meet the
  // target with a finger's edge only (measured: 85 valid samples at insets 0 and 3 mm, 54 at 8 mm).
  const EstimationFixture s = makeSetup (2, true);
  const pcl::GripperModel& gripper = s.map->getGripper ();
  std::vector<Eigen::Vector3f> target;
  for (const auto& p : *s.scene.cloud)
    if (p.label == pcl_ge_test::kTarget)
      target.push_back (p.getVector3fMap ());
  ASSERT_GT (target.size (), 100u);
  const float reach = 0.5f * gripper.boundingBox ().diagonal ().norm ();
  const Eigen::Vector3f reach_centre = gripper.boundingBox ().center ();
  std::map<float, std::size_t> valid;
  for (const float inset : {0.f, 0.003f, 0.008f})
  {
    pcl::GraspEnvelopeEstimation<pcl::PointXYZL> est;
    est.setInputCloud (s.scene.cloud);
    est.setTargetLabel (pcl_ge_test::kTarget);
    est.setPrimitive (s.primitive);
    est.setCollisionMap (s.map);
    ASSERT_TRUE (est.setContactInset (inset));
    std::vector<pcl::GraspEnvelope> envelopes;
    ASSERT_TRUE (est.compute (envelopes)) << est.getLastError ();
    valid[inset] = est.getValidCount ();
    const auto& states = est.getSampleStates ();
    std::size_t checked = 0;
    for (std::size_t n = 0; n < states.size () && checked < 60; ++n)
    {
      if (!states[n].valid ())
        continue;
      ++checked;
      const Eigen::Isometry3f to_gripper = (s.primitive.getPose () * s.primitive.samplePose (n)).inverse ();
      bool deep = false;
      for (std::size_t i = 0; i < target.size () && !deep; ++i)
      {
        const Eigen::Vector3f g = to_gripper * target[i];
        if ((g - reach_centre).norm () > reach)
          continue;
        // 0.2 mm of slack absorbs the scan's opening step and float rounding.
        const float shrink = -inset + 2e-4f;
        const int steps = 600;
        for (int k = 0; k <= steps && !deep; ++k)
        {
          const float q = states[n].q_min * k / steps;
          deep
            = gripper.fingerBox (1, q).contains (g, shrink) || gripper.fingerBox (-1, q).contains (g, shrink);
        }
      }
      EXPECT_TRUE (deep) << "inset " << inset << ": valid sample " << n
                         << " has no target point that deep inside a finger below q_min " << states[n].q_min;
    }
    EXPECT_GT (checked, 0u) << "inset " << inset << ": no valid sample, the check proves nothing";
  }
  // A deeper inset only removes contacts.
  EXPECT_LE (valid[0.003f], valid[0.f]);
  EXPECT_LE (valid[0.008f], valid[0.003f]);
  EXPECT_LT (valid[0.008f], valid[0.f]) << "an 8 mm inset should drop some grazing contacts";

  pcl::GraspEnvelopeEstimation<pcl::PointXYZL> bad;
  EXPECT_FALSE (bad.setContactInset (-0.001f));
  EXPECT_FALSE (bad.setContactInset (std::numeric_limits<float>::quiet_NaN ()));
  EXPECT_FLOAT_EQ (bad.getContactInset (),
                   pcl::GraspEnvelopeEstimation<pcl::PointXYZL>::kDefaultContactInset);
  bad.setInputCloud (s.scene.cloud);
  bad.setTargetLabel (pcl_ge_test::kTarget);
  bad.setPrimitive (s.primitive);
  bad.setCollisionMap (s.map);
  // Half the thinnest finger dimension shrinks the finger to nothing.
  const float thinnest
    = std::min ({gripper.getFingerWidth (), gripper.getFingerThickness (), gripper.getFingerLength ()});
  ASSERT_TRUE (bad.setContactInset (0.5f * thinnest));
  std::vector<pcl::GraspEnvelope> none;
  EXPECT_FALSE (bad.compute (none));
  EXPECT_NE (bad.getLastError ().find ("contact inset"), std::string::npos) << bad.getLastError ();
}
