// Grasps out of envelopes: the representative posture, the member nearest a given gripper pose,
// iteration, pre-grasp / TCP / flange poses and opening widths. Validity is checked with the test
// oracle (test/support/gripper_oracle.h) against the scene points, nearest members against a
// brute-force search written here.
#include <pcl_grasp_envelope/envelope/grasp_envelope.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_estimation.h>

#include <pcl/exceptions.h>

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>

#include "support/cluttered_scene.h"
#include "support/gripper_oracle.h"

namespace
{

pcl::CollisionMap::ConstPtr
mapFor (const pcl::GraspEnvelopePrimitive& prim, const pcl::GripperModel& gripper, float res)
{
  static std::map<std::string, pcl::CollisionMap::ConstPtr> cache;
  const std::string key = prim.getParameterSignature () + gripper.signature () + std::to_string (res);
  auto& m = cache[key];
  if (!m)
  {
    pcl::CollisionMapPrecompute pre;
    pre.setGripper (gripper);
    pre.setPrimitive (prim);
    pre.setResolution (res);
    auto map = std::make_shared<pcl::CollisionMap> ();
    EXPECT_TRUE (pre.compute (*map)) << pre.getLastError ();
    m = map;
  }
  return m;
}

struct Extracted
{
  pcl_ge_test::ClutteredScene scene;
  std::vector<pcl::GraspEnvelope> envelopes;
  std::vector<Eigen::Vector3f> points;
  std::vector<std::uint8_t> is_target;
};

Extracted
extract (unsigned seed, bool sphere)
{
  Extracted x;
  x.scene = pcl_ge_test::makeClutteredShelf (seed, 4, 0.005f, false);
  pcl::GraspEnvelopePrimitive prim
    = sphere ? pcl::GraspEnvelopePrimitive::sphere (0.1f, 0.3f, 5, 40, 0.f, 1.5f, 4)
             : pcl::GraspEnvelopePrimitive::cylinder (0.1f, 0.3f, 5, 40, -0.1f, 0.1f, 4);
  prim.setPose (x.scene.primitive_pose);
  pcl::GraspEnvelopeEstimation<pcl::PointXYZL> est;
  est.setInputCloud (x.scene.cloud);
  est.setTargetLabel (pcl_ge_test::kTarget);
  est.setPrimitive (prim);
  est.setCollisionMap (mapFor (prim, pcl::GripperModel::velvetFingers (), 0.01f));
  est.setMaxEnvelopes (3);
  est.setUnknownPolicy (false, false); // a complete synthetic scene: nothing is unobserved
  EXPECT_TRUE (est.compute (x.envelopes)) << est.getLastError ();
  for (const auto& p : *x.scene.cloud)
  {
    x.points.push_back (p.getVector3fMap ());
    x.is_target.push_back (p.label == pcl_ge_test::kTarget ? 1 : 0);
  }
  return x;
}

// Circular offset of index j from lo along an axis of n cells, in [0, n).
int
offsetFrom (int lo, int j, int n)
{
  return ((j - lo) % n + n) % n;
}

} // namespace

TEST (Grasp, RepresentativeLiesInsideTheBoxAndIsAValidPosture)
{
  const auto oracle
    = pcl_ge_test::OracleGripper::fromJsonText (pcl::GripperModel::velvetFingers ().toJson (-1));
  std::size_t checked = 0;
  for (unsigned seed = 1; seed <= 3; ++seed)
    for (const bool sphere : {false, true})
    {
      const Extracted x = extract (seed, sphere);
      SCOPED_TRACE (::testing::Message () << "seed " << seed << (sphere ? " sphere" : " cylinder"));
      for (const auto& e : x.envelopes)
      {
        const auto dims = e.primitive.getDimensions ();
        const auto c = e.representativeIndex ();
        ASSERT_TRUE (e.index_box.contains (c, dims));
        // the centre: at most one cell further from one end than from the other, on every axis
        for (int a = 0; a < 3; ++a)
        {
          const int from_lo = offsetFrom (e.index_box.lo[a], c[a], dims[a]);
          const int to_hi = e.index_box.extent[a] - 1 - from_lo;
          EXPECT_GE (to_hi, 0);
          EXPECT_LE (std::abs (from_lo - to_hi), 1) << "axis " << a;
        }
        const pcl::Grasp g = e.representativeGrasp (pcl::GripperModel::velvetFingers (), 0.1f);
        EXPECT_EQ (g.index, c);
        EXPECT_TRUE (e.contains (g.pose, g.opening ()));
        EXPECT_TRUE (e.satisfiesConstraints (g.pose, 1e-4f));
        // the posture itself, against the scene points, by the oracle
        const auto v
          = pcl_ge_test::checkPosture (oracle, g.pose, g.q_min, g.q_max, x.points, x.is_target, 0.001f);
        EXPECT_EQ (v.palm_points, 0u);
        EXPECT_EQ (v.finger_points, 0u);
        EXPECT_TRUE (v.contact) << "closing from the mid opening must meet the target first";
        ++checked;
      }
    }
  EXPECT_GE (checked, 6u) << "the scenes must give envelopes, or the test proves nothing";
}

TEST (Grasp, RepresentativeOfABoxAcrossTheAngularBorderIsBetweenItsEnds)
{
  pcl::GraspEnvelopePrimitive prim
    = pcl::GraspEnvelopePrimitive::cylinder (0.1f, 0.3f, 5, 100, -0.1f, 0.1f, 4);
  std::vector<pcl::GraspSampleState> states (prim.size (), pcl::GraspSampleState (1.f));
  for (auto& s : states)
  {
    s.q_min = 0.2f;
    s.q_max = 0.8f;
    s.target_contact = true;
  }
  pcl::IndexBox box;
  box.lo = {1, 90, 0};
  box.extent = {3, 21, 4}; // angular cells 90 … 99, 0 … 10: centre 100 ≡ 0
  const auto e = pcl::GraspEnvelope::fromBox (prim, box, states);
  ASSERT_TRUE (e.index_box.crossesBorder (1, prim.getDimensions ()));
  const auto c = e.representativeIndex ();
  EXPECT_EQ (c[0], 2);
  EXPECT_EQ (c[1], 0);
  EXPECT_EQ (c[2], 1);
  // the naive mean of the angular bounds (5.65 and 0.63 rad) lies on the far side of the ring
  const float naive = 0.5f * (e.parameter_bounds[1][0] + e.parameter_bounds[1][1]);
  Eigen::Vector3f p = prim.parameters (c);
  EXPECT_NEAR (p[1], 0.f, 1e-6f);
  p[1] = naive;
  EXPECT_FALSE (e.containsParameters (p));
  // a whole ring: any cell is central; the choice is the middle index
  box.lo = {0, 0, 0};
  box.extent = {5, 100, 4};
  const auto ring = pcl::GraspEnvelope::fromBox (prim, box, states);
  EXPECT_EQ (ring.representativeIndex ()[1], 49);
  EXPECT_EQ (ring.representativeGrasp (pcl::GripperModel::velvetFingers ()).index,
             ring.representativeIndex ());
}

TEST (Grasp, NearestMemberMatchesABruteForceSearch)
{
  pcl::GraspEnvelopePrimitive prim = pcl::GraspEnvelopePrimitive::sphere (0.1f, 0.3f, 5, 40, 0.f, 1.5f, 4);
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity ();
  pose.translation () = Eigen::Vector3f (0.3f, -0.2f, 0.8f);
  pose.linear ()
    = Eigen::AngleAxisf (0.7f, Eigen::Vector3f (1.f, 2.f, 3.f).normalized ()).toRotationMatrix ();
  prim.setPose (pose);
  std::vector<pcl::GraspSampleState> states (prim.size (), pcl::GraspSampleState (1.f));
  for (auto& s : states)
  {
    s.q_min = 0.3f;
    s.q_max = 0.7f;
    s.target_contact = true;
  }
  pcl::IndexBox box;
  box.lo = {1, 35, 1};
  box.extent = {3, 12, 3}; // crosses the border
  const auto e = pcl::GraspEnvelope::fromBox (prim, box, states);
  // the members' poses, written out here from the documented sphere sample poses
  std::vector<Eigen::Isometry3f> member_poses;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 12; ++j)
      for (int k = 0; k < 3; ++k)
      {
        const float r = 0.1f + (1 + i) * 0.2f / 4.f;
        const float phi = static_cast<float> ((35 + j) % 40) * 2.f * float (M_PI) / 40.f;
        const float theta = (1 + k) * 1.5f / 3.f;
        const Eigen::Vector3f n (std::sin (theta) * std::cos (phi), std::sin (theta) * std::sin (phi),
                                 std::cos (theta));
        const Eigen::Vector3f z = -n, y (-std::sin (phi), std::cos (phi), 0.f);
        Eigen::Isometry3f m = Eigen::Isometry3f::Identity ();
        m.linear ().col (0) = y.cross (z);
        m.linear ().col (1) = y;
        m.linear ().col (2) = z;
        m.translation () = r * n;
        member_poses.push_back (pose * m);
      }
  ASSERT_EQ (member_poses.size (), e.memberCount ());
  std::mt19937 rng (7);
  std::uniform_real_distribution<float> u (-1.f, 1.f);
  for (int trial = 0; trial < 200; ++trial)
  {
    Eigen::Isometry3f current = Eigen::Isometry3f::Identity ();
    current.translation () = pose.translation () + 0.4f * Eigen::Vector3f (u (rng), u (rng), u (rng));
    current.linear ()
      = Eigen::Quaternionf (u (rng), u (rng), u (rng), u (rng)).normalized ().toRotationMatrix ();
    const float weight = trial % 3 == 0 ? 0.f : (trial % 3 == 1 ? 0.1f : 1.f);
    float best = std::numeric_limits<float>::infinity ();
    for (const auto& m : member_poses)
    {
      const float angle
        = Eigen::Quaternionf (current.linear ()).angularDistance (Eigen::Quaternionf (m.linear ()));
      best = std::min (best, (m.translation () - current.translation ()).norm () + weight * angle);
    }
    const std::size_t n = e.nearestMember (current, weight);
    const Eigen::Isometry3f& got = member_poses[n];
    ASSERT_LT ((got.translation () - e.samples[n].pose.translation ()).norm (), 1e-5f);
    const float angle
      = Eigen::Quaternionf (current.linear ()).angularDistance (Eigen::Quaternionf (got.linear ()));
    EXPECT_NEAR ((got.translation () - current.translation ()).norm () + weight * angle, best, 1e-4f)
      << "trial " << trial;
    EXPECT_EQ (e.nearestGrasp (current, pcl::GripperModel::velvetFingers (), 0.1f, weight).index,
               e.samples[n].index);
  }
  // from a member's own pose, the nearest member is that member
  for (std::size_t n = 0; n < e.memberCount (); n += 7)
    EXPECT_EQ (e.nearestMember (e.samples[n].pose), n);
  EXPECT_THROW (e.nearestMember (pose, -1.f), pcl::BadArgumentException);
}

TEST (Grasp, MembersIterateTheSameWithAndWithoutTheListedSamples)
{
  const Extracted x = extract (2, false);
  ASSERT_FALSE (x.envelopes.empty ());
  const auto& e = x.envelopes.front ();
  pcl::GraspEnvelope bare = e;
  bare.samples.clear ();
  ASSERT_EQ (bare.memberCount (), e.memberCount ());
  const auto grasps = e.grasps (pcl::GripperModel::velvetFingers ());
  ASSERT_EQ (grasps.size (), e.memberCount ());
  for (std::size_t n = 0; n < e.memberCount (); ++n)
  {
    EXPECT_EQ (bare.memberIndex (n), e.samples[n].index);
    EXPECT_EQ (bare.findMember (e.samples[n].index), static_cast<long> (n));
    EXPECT_EQ (e.findMember (e.samples[n].index), static_cast<long> (n));
    EXPECT_TRUE (bare.memberPose (n).isApprox (e.samples[n].pose, 1e-5f));
    EXPECT_EQ (grasps[n].index, e.samples[n].index);
    EXPECT_TRUE (e.contains (grasps[n].pose, grasps[n].opening ()));
  }
  EXPECT_EQ (e.findMember ({0, 0, 0}) < 0, !e.index_box.contains ({0, 0, 0}, e.primitive.getDimensions ()));
}

TEST (Grasp, PreGraspTcpFlangeAndWidths)
{
  const pcl::GripperModel jaw = pcl::GripperModel::parallelJaw ();
  EXPECT_EQ (jaw.getKinematics (), pcl::GripperModel::Kinematics::PARALLEL_JAW);
  EXPECT_NEAR (jaw.openingWidth (0.f), 0.f, 1e-6f);
  EXPECT_NEAR (jaw.openingWidth (jaw.getOpeningMax ()), 0.085f, 1e-5f);
  float q = -1.f;
  ASSERT_TRUE (jaw.openingForWidth (0.05f, q));
  EXPECT_NEAR (jaw.openingWidth (q), 0.05f, 1e-5f);
  EXPECT_FALSE (jaw.openingForWidth (0.09f, q));
  const pcl::GripperModel velvet = pcl::GripperModel::velvetFingers ();
  // fingertips ~210 mm apart fully open (the preset's documented figure)
  EXPECT_NEAR (velvet.openingWidth (1.f), 0.208f, 0.003f);

  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity ();
  pose.linear ()
    = Eigen::AngleAxisf (1.1f, Eigen::Vector3f (0.f, 1.f, 1.f).normalized ()).toRotationMatrix ();
  pose.translation () = Eigen::Vector3f (0.5f, 0.1f, 0.9f);
  const pcl::Grasp g = pcl::Grasp::atPose (pose, 0.2f, 0.6f, jaw, 0.12f);
  const Eigen::Vector3f z = pose.linear ().col (2);
  EXPECT_TRUE ((g.pre_grasp.translation () - (pose.translation () - 0.12f * z)).norm () < 1e-6f);
  EXPECT_TRUE (g.pre_grasp.linear ().isApprox (pose.linear ()));
  EXPECT_TRUE ((g.tcp.translation () - (pose.translation () + 0.02f * z)).norm () < 1e-6f);
  EXPECT_TRUE ((g.flange.translation () - (pose.translation () - 0.11f * z)).norm () < 1e-6f);
  EXPECT_EQ (g.flange_frame, "flange");
  EXPECT_TRUE (g.parallel_jaw);
  EXPECT_NEAR (g.opening (), 0.4f, 1e-6f);
  EXPECT_NEAR (g.width_min, jaw.openingWidth (0.2f), 1e-7f);
  EXPECT_NEAR (g.width_max, jaw.openingWidth (0.6f), 1e-7f);
  EXPECT_LT (g.width_min, g.width);
  EXPECT_LT (g.width, g.width_max);
}
