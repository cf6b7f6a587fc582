// GraspEnvelopeEstimation: the collision pass against the exact reference on cluttered scenes,
// envelopes, occupancy sources, unknown-space policy, approach cone and bad input.
#include <pcl_grasp_envelope/grasp_envelope_estimation.h>
#include <pcl_grasp_envelope/grasp_envelope_reference.h>
#include <pcl_grasp_envelope/point_cloud_occupancy_source.h>

#include "common/cluttered_scene.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>

namespace {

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
  pcl::reference::SampleStateComparison cmp;
  std::vector<pcl::GraspEnvelope> envelopes;
  std::vector<pcl::GraspSampleState> exact;
};

Comparison
runAgainstReference (unsigned seed, bool sphere, float res, int clutter)
{
  const auto scene = pcl_ge_test::makeClutteredShelf (seed, clutter);
  pcl::GraspEnvelopePrimitive prim = smallGrid (sphere);
  // A little tilt and rotation: the map must not depend on the scene being grid-aligned.
  Eigen::Isometry3f pose = scene.primitive_pose;
  pose.linear () = (Eigen::AngleAxisf (0.3f * (seed % 7), Eigen::Vector3f::UnitZ ()) *
                    Eigen::AngleAxisf (0.05f * (seed % 3), Eigen::Vector3f::UnitX ())).toRotationMatrix ();
  prim.setPose (pose);
  const auto map = mapFor (prim, res);

  pcl::GraspEnvelopeEstimation<pcl::PointXYZL> est;
  est.setInputCloud (scene.cloud);
  est.setTargetLabel (pcl_ge_test::kTarget);
  est.setPrimitive (prim);
  est.setCollisionMap (map);
  est.setMaxEnvelopes (3);
  Comparison out;
  EXPECT_TRUE (est.compute (out.envelopes)) << est.getReason ();
  pcl::reference::sampleStatesExhaustive (prim, map->getGripper (), positions (*scene.cloud), targetFlags (*scene.cloud),
                                          2.f * map->getMargin (), out.exact);
  out.cmp = pcl::reference::compareSampleStates (prim, est.getSampleStates (), out.exact);
  return out;
}

} // namespace

TEST (GraspEnvelopeEstimation, NoFalseValidSampleOnClutteredScenes)
{
  // Randomized: scenes, primitive types, resolutions. Seeds are printed on failure.
  double worst_kept = 1.0, sum_kept = 0.0;
  int runs = 0;
  std::size_t total_ref_valid = 0;
  for (unsigned seed = 1; seed <= 6; ++seed)
    for (const bool sphere : {false, true})
      for (const float res : {0.01f, 0.005f})
      {
        if (res < 0.009f && seed > 3)
          continue;  // 5 mm on half of the scenes keeps the suite fast
        const Comparison c = runAgainstReference (seed, sphere, res, 4 + static_cast<int> (seed % 4));
        SCOPED_TRACE (::testing::Message () << "seed " << seed << (sphere ? " sphere " : " cylinder ") << res << " m");
        EXPECT_TRUE (c.cmp.sound ()) << c.cmp.first_problem;
        EXPECT_EQ (c.cmp.false_valid, 0u);
        std::string why;
        EXPECT_EQ (pcl::reference::verifyEnvelopes (c.envelopes, c.exact, &why), 0u) << why;
        worst_kept = std::min (worst_kept, c.cmp.keptShare ());
        sum_kept += c.cmp.keptShare ();
        total_ref_valid += c.cmp.reference_valid;
        ++runs;
        std::cout << "[ kept ] seed " << seed << (sphere ? " sphere  " : " cylinder ") << res * 1000 << " mm: fast "
                  << c.cmp.fast_valid << " / reference " << c.cmp.reference_valid << " valid, kept "
                  << 100.0 * c.cmp.keptShare () << " %\n";
      }
  std::cout << "[ kept ] mean " << 100.0 * sum_kept / runs << " %, worst " << 100.0 * worst_kept << " %\n";
  EXPECT_GT (total_ref_valid, 0u) << "the scenes must leave valid postures, or the test proves nothing";
  // The cost of being conservative, bounded (measured: see the printed shares).
  EXPECT_GE (sum_kept / runs, 0.5);
}
