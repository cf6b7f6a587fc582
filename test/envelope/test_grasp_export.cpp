// Planner exports: TSR chains of envelopes, sampled and checked against the envelope's parameter
// box (computed here from the documented sample poses) and its Cartesian constraints; the
// MoveIt-style grasp list.
#include <pcl_grasp_envelope/envelope/grasp_export.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <random>
#include <regex>

namespace
{

using Vector6f = Eigen::Matrix<float, 6, 1>;

pcl::GraspEnvelope
envelopeOf (pcl::GraspEnvelopePrimitive prim, const pcl::IndexBox& box)
{
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity ();
  pose.translation () = Eigen::Vector3f (0.4f, -0.3f, 0.75f);
  pose.linear ()
    = Eigen::AngleAxisf (0.4f, Eigen::Vector3f (0.2f, -0.5f, 1.f).normalized ()).toRotationMatrix ();
  prim.setPose (pose);
  std::vector<pcl::GraspSampleState> states (prim.size (), pcl::GraspSampleState (1.f));
  for (auto& s : states)
  {
    s.q_min = 0.25f;
    s.q_max = 0.75f;
    s.target_contact = true;
  }
  return pcl::GraspEnvelope::fromBox (prim, box, states);
}

float
wrapTwoPi (float a)
{
  a = std::fmod (a, 2.f * float (M_PI));
  return a < 0.f ? a + 2.f * float (M_PI) : a;
}

// The envelope's parameter box, independently: the pose's parameters from the documented sample
// poses (docs/architecture.md, "Conventions"), the orientation of the family at them, bounds
// (with the angular range from the first cell over extent − 1 steps, or the whole ring).
::testing::AssertionResult
insideParameterBox (const pcl::GraspEnvelope& e, const Eigen::Isometry3f& pose_in_map)
{
  const Eigen::Isometry3f g = e.primitive.getPose ().inverse () * pose_in_map;
  const Eigen::Vector3f p = g.translation ();
  const Eigen::Matrix3f r = g.linear ();
  const bool cylinder = e.primitive.getType () == pcl::PrimitiveShape::CYLINDER;
  // the angle from the gripper's y axis (−sin a, cos a, 0), defined also at the sphere's pole
  const float angle = std::atan2 (-r (0, 1), r (1, 1));
  float radial, third;
  Eigen::Matrix3f expected;
  const Eigen::Vector3f y (-std::sin (angle), std::cos (angle), 0.f);
  if (cylinder)
  {
    radial = std::hypot (p.x (), p.y ());
    third = p.z ();
    const Eigen::Vector3f z (-std::cos (angle), -std::sin (angle), 0.f);
    expected << y.cross (z), y, z;
    if ((p
         - (radial * Eigen::Vector3f (std::cos (angle), std::sin (angle), 0.f)
            + third * Eigen::Vector3f::UnitZ ()))
          .norm ()
        > 1e-4f)
      return ::testing::AssertionFailure () << "position not on the ray of the gripper's angle";
  }
  else
  {
    radial = p.norm ();
    third = std::acos (std::clamp (p.z () / radial, -1.f, 1.f));
    const Eigen::Vector3f n (std::sin (third) * std::cos (angle), std::sin (third) * std::sin (angle),
                             std::cos (third));
    expected << y.cross (-n), y, -n;
    if ((p - radial * n).norm () > 1e-4f)
      return ::testing::AssertionFailure () << "position not on the gripper's approach line";
  }
  if ((r - expected).cwiseAbs ().maxCoeff () > 1e-4f)
    return ::testing::AssertionFailure () << "orientation not of the primitive's family";
  const float tol = 1e-4f;
  const auto& b = e.parameter_bounds;
  if (radial < b[0][0] - tol || radial > b[0][1] + tol)
    return ::testing::AssertionFailure ()
           << "radial " << radial << " outside [" << b[0][0] << ", " << b[0][1] << "]";
  if (third < b[2][0] - tol || third > b[2][1] + tol)
    return ::testing::AssertionFailure () << "axis 2 value " << third << " outside bounds";
  const auto& axis = e.primitive.getAxis (1);
  if (e.index_box.extent[1] < axis.samples)
  {
    const float width = (e.index_box.extent[1] - 1) * axis.step ();
    const float offset = wrapTwoPi (angle - b[1][0]);
    if (offset > width + tol && offset < 2.f * float (M_PI) - tol)
      return ::testing::AssertionFailure ()
             << "angle " << angle << " outside the sector from " << b[1][0] << " over " << width;
  }
  return ::testing::AssertionSuccess ();
}

} // namespace

TEST (GraspExport, TsrSamplesSatisfyTheEnvelopeConstraints)
{
  std::vector<pcl::GraspEnvelope> envelopes;
  const auto cyl = pcl::GraspEnvelopePrimitive::cylinder (0.1f, 0.3f, 5, 40, -0.1f, 0.1f, 4);
  const auto sph = pcl::GraspEnvelopePrimitive::sphere (0.1f, 0.3f, 5, 40, 0.f, 1.5f, 4);
  pcl::IndexBox box;
  box.lo = {1, 5, 1};
  box.extent = {3, 8, 2}; // narrow sector
  envelopes.push_back (envelopeOf (cyl, box));
  envelopes.push_back (envelopeOf (sph, box));
  box.lo = {0, 30, 0};
  box.extent = {2, 25, 4}; // across the border, wider than π
  envelopes.push_back (envelopeOf (cyl, box));
  envelopes.push_back (envelopeOf (sph, box));
  box.lo = {0, 0, 0};
  box.extent = {5, 40, 3}; // whole ring; the sphere's from the pole
  envelopes.push_back (envelopeOf (cyl, box));
  envelopes.push_back (envelopeOf (sph, box));

  std::mt19937 rng (3);
  std::uniform_real_distribution<float> u (0.f, 1.f);
  for (std::size_t n = 0; n < envelopes.size (); ++n)
  {
    const auto& e = envelopes[n];
    SCOPED_TRACE (::testing::Message () << "envelope " << n << " " << e.primitive.getTypeName () << " box "
                                        << e.index_box.toString ());
    const pcl::TaskSpaceRegionChain chain = pcl::taskSpaceRegionChain (e);
    ASSERT_EQ (chain.regions.size (), 2u);
    EXPECT_EQ (chain.q_min, e.q_min);
    for (const auto& r : chain.regions)
      for (int i = 3; i < 6; ++i)
      {
        EXPECT_GE (r.Bw[i][0], -float (M_PI) - 1e-6f);
        EXPECT_LE (r.Bw[i][1], float (M_PI) + 1e-6f);
      }
    for (int trial = 0; trial < 500; ++trial)
    {
      std::vector<Vector6f> d;
      for (const auto& r : chain.regions)
      {
        Vector6f v;
        for (int i = 0; i < 6; ++i)
        {
          // corners now and then: the bounds themselves must be inside too
          const float t = trial % 5 == 0 ? float ((trial / 5 + i) % 2) : u (rng);
          v[i] = r.Bw[i][0] + t * (r.Bw[i][1] - r.Bw[i][0]);
        }
        EXPECT_TRUE (r.inBounds (v, 1e-6f));
        d.push_back (v);
      }
      const Eigen::Isometry3f pose = chain.pose (d);
      ASSERT_TRUE (insideParameterBox (e, pose)) << "trial " << trial;
      EXPECT_TRUE (e.satisfiesConstraints (pose, 1e-4f)) << "trial " << trial;
      EXPECT_TRUE (e.contains (pose, 0.5f * (e.q_min + e.q_max))) << "trial " << trial;
    }
    // the lower corner of every bound is the box's first cell (both chains start there)
    std::vector<Vector6f> lower;
    for (const auto& r : chain.regions)
    {
      Vector6f v;
      for (int i = 0; i < 6; ++i)
        v[i] = r.Bw[i][0];
      lower.push_back (v);
    }
    if (e.index_box.extent[1] < e.primitive.getAxis (1).samples)
      EXPECT_TRUE (chain.pose (lower).isApprox (e.primitive.sampleMapPose (e.index_box.lo), 1e-4f));
  }

  // the document: one chain per envelope, with the regions as written
  const auto j
    = nlohmann::json::parse (pcl::taskSpaceRegionsJson (envelopes, pcl::GripperModel::parallelJaw ()));
  EXPECT_EQ (j["format"], "pcl_grasp_envelope_tsr/1");
  ASSERT_EQ (j["chains"].size (), envelopes.size ());
  const auto chain0 = pcl::taskSpaceRegionChain (envelopes[0]);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c)
      EXPECT_NEAR (j["chains"][0]["tsrs"][0]["T0_w"][r][c].get<float> (),
                   chain0.regions[0].T0_w.matrix () (r, c), 1e-6f);
  EXPECT_NEAR (j["chains"][0]["tsrs"][1]["Bw"][0][1].get<float> (), envelopes[0].parameter_bounds[0][1],
               1e-7f);
  EXPECT_NEAR (j["chains"][0]["opening"]["width_max"].get<float> (),
               pcl::GripperModel::parallelJaw ().openingWidth (envelopes[0].q_max), 1e-7f);
}

TEST (GraspExport, MoveItGraspListHasEveryMemberCentralFirst)
{
  const auto cyl = pcl::GraspEnvelopePrimitive::cylinder (0.1f, 0.3f, 5, 40, -0.1f, 0.1f, 4);
  pcl::IndexBox box;
  box.lo = {1, 36, 1};
  box.extent = {3, 9, 2};
  const auto e = envelopeOf (cyl, box);
  pcl::GripperModel jaw = pcl::GripperModel::parallelJaw ();
  Eigen::Isometry3f flange = Eigen::Isometry3f::Identity ();
  flange.translation () = Eigen::Vector3f (0.f, 0.f, -0.12f);
  flange.linear () = Eigen::AngleAxisf (float (M_PI) / 2.f, Eigen::Vector3f::UnitY ()).toRotationMatrix ();
  jaw.setFlange ("tool0", flange);
  pcl::MoveItGraspOptions options;
  options.standoff = 0.15f;
  const std::string yaml = pcl::moveitGraspsYaml ({e}, jaw, options);
  std::size_t count = 0;
  for (std::size_t p = yaml.find ("- id: "); p != std::string::npos; p = yaml.find ("- id: ", p + 1))
    ++count;
  EXPECT_EQ (count, e.memberCount ());
  // the first grasp: the representative's flange pose, approach along the gripper's z in tool0
  const auto c = e.representativeIndex ();
  const std::string id
    = "envelope0_" + std::to_string (c[0]) + "_" + std::to_string (c[1]) + "_" + std::to_string (c[2]);
  EXPECT_LT (yaml.find ("- id: " + id), yaml.find ("- id: ", yaml.find ("- id: ") + 1))
    << yaml.substr (0, 800);
  std::smatch m;
  ASSERT_TRUE (
    std::regex_search (yaml, m, std::regex ("position: \\{x: ([^,]+), y: ([^,]+), z: ([^}]+)\\}")));
  const pcl::Grasp g = e.representativeGrasp (jaw, 0.15f);
  EXPECT_NEAR (std::stof (m[1]), g.flange.translation ().x (), 1e-6f);
  EXPECT_NEAR (std::stof (m[2]), g.flange.translation ().y (), 1e-6f);
  EXPECT_NEAR (std::stof (m[3]), g.flange.translation ().z (), 1e-6f);
  // gripper +z in a flange turned by 90° about y is −x of the flange
  ASSERT_TRUE (
    std::regex_search (yaml, m,
                       std::regex ("pre_grasp_approach:\\s+direction:\\s+header: \\{frame_id: "
                                   "tool0\\}\\s+vector: \\{x: ([^,]+), y: ([^,]+), z: ([^}]+)\\}")));
  EXPECT_NEAR (std::stof (m[1]), -1.f, 1e-6f);
  EXPECT_NEAR (std::stof (m[3]), 0.f, 1e-6f);
  EXPECT_NE (yaml.find ("desired_distance: 0.15"), std::string::npos);
  // parallel jaws: postures are jaw widths in metres
  ASSERT_TRUE (
    std::regex_search (yaml, m,
                       std::regex ("pre_grasp_posture:\\s+joint_names: \\[gripper_opening\\]\\s+points:\\s+- "
                                   "positions: \\[([^\\]]+)\\]")));
  EXPECT_NEAR (std::stof (m[1]), jaw.openingWidth (0.5f * (e.q_min + e.q_max)), 1e-6f);
  EXPECT_NE (yaml.find ("opening_unit: metre"), std::string::npos);
  options.max_per_envelope = 5;
  const std::string few = pcl::moveitGraspsYaml ({e}, jaw, options);
  count = 0;
  for (std::size_t p = few.find ("- id: "); p != std::string::npos; p = few.find ("- id: ", p + 1))
    ++count;
  EXPECT_EQ (count, 5u);
}
