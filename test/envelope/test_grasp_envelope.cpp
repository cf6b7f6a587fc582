// GraspEnvelope (bounds, constraints, contains) and GraspEnvelopeFitting (Sec. III-D: boxes of
// valid samples with one common opening interval).
#include <pcl_grasp_envelope/envelope/grasp_envelope.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_fitting.h>
#include <pcl_grasp_envelope/envelope/max_volume_box.h>

#include <pcl/exceptions.h>

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using pcl::GraspEnvelope;
using pcl::GraspEnvelopeFitting;
using pcl::GraspEnvelopePrimitive;
using pcl::GraspSampleState;
using pcl::IndexBox;
using pcl::parsePrimitiveShape;
using pcl::PrimitiveShape;
using Index = GraspEnvelopePrimitive::Index;

namespace
{

constexpr float kPi = static_cast<float> (M_PI);

IndexBox
box (Index lo, Index extent)
{
  IndexBox b;
  b.lo = lo;
  b.extent = extent;
  return b;
}

Eigen::Isometry3f
randomPose (std::mt19937& rng)
{
  std::uniform_real_distribution<float> u (-1.f, 1.f);
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity ();
  pose.linear ()
    = Eigen::Quaternionf (u (rng), u (rng), u (rng), u (rng) + 1.5f).normalized ().toRotationMatrix ();
  pose.translation () = Eigen::Vector3f (u (rng), u (rng), u (rng));
  return pose;
}

// All samples valid over [0.2, 0.9].
std::vector<GraspSampleState>
allValid (const GraspEnvelopePrimitive& p)
{
  std::vector<GraspSampleState> s (p.size (), GraspSampleState (1.f));
  for (auto& x : s)
  {
    x.q_min = 0.2f;
    x.q_max = 0.9f;
    x.target_contact = true;
  }
  return s;
}

// A random valid box of the grid (crossing the wrap border or a whole ring sometimes).
IndexBox
randomBox (const GraspEnvelopePrimitive& p, std::mt19937& rng)
{
  const auto dims = p.getDimensions ();
  IndexBox b;
  for (int a = 0; a < 3; ++a)
  {
    b.extent[a] = 1 + static_cast<int> (rng () % dims[a]);
    if (p.getAxis (a).wrap)
      b.lo[a] = b.extent[a] == dims[a] ? 0 : static_cast<int> (rng () % dims[a]);
    else
      b.lo[a] = static_cast<int> (rng () % (dims[a] - b.extent[a] + 1));
  }
  return b;
}

GraspEnvelopePrimitive
posedPrimitive (PrimitiveShape type, std::mt19937& rng)
{
  GraspEnvelopePrimitive p (type);
  p.setPose (randomPose (rng));
  return p;
}

} // namespace

TEST (GraspEnvelope, ParameterBoundsAreTheSampleValuesOfTheBoxEnds)
{
  const GraspEnvelopePrimitive p (pcl::PrimitiveShape::CYLINDER);
  const auto& d = p.getAxis (0);
  const auto& a = p.getAxis (1);
  const auto& h = p.getAxis (2);
  auto bounds = GraspEnvelope::parameterBounds (p, box ({2, 10, 1}, {5, 20, 3}));
  EXPECT_FLOAT_EQ (bounds[0][0], d.value (2));
  EXPECT_FLOAT_EQ (bounds[0][1], d.value (6));
  EXPECT_FLOAT_EQ (bounds[1][0], a.value (10));
  EXPECT_FLOAT_EQ (bounds[1][1], a.value (29));
  EXPECT_FLOAT_EQ (bounds[2][0], h.value (1));
  EXPECT_FLOAT_EQ (bounds[2][1], h.value (3));
  // Crossing the border: upper < lower.
  bounds = GraspEnvelope::parameterBounds (p, box ({0, 95, 0}, {1, 10, 1}));
  EXPECT_FLOAT_EQ (bounds[1][0], a.value (95));
  EXPECT_FLOAT_EQ (bounds[1][1], a.value (4));
  EXPECT_LT (bounds[1][1], bounds[1][0]);
  // A whole ring: the axis' full range.
  bounds = GraspEnvelope::parameterBounds (p, box ({0, 0, 0}, {1, 100, 1}));
  EXPECT_FLOAT_EQ (bounds[1][0], 0.f);
  EXPECT_NEAR (bounds[1][1], 2.f * kPi, 1e-6f);
}

TEST (GraspEnvelope, FromBoxListsMembersWithMapPosesAndTheCommonOpening)
{
  std::mt19937 rng (3);
  GraspEnvelopePrimitive p = posedPrimitive (pcl::PrimitiveShape::SPHERE, rng);
  auto states = allValid (p);
  const IndexBox b = box ({3, 97, 2}, {2, 6, 3});
  states[p.linearIndex ({4, 1, 3})].q_min = 0.35f;
  states[p.linearIndex ({3, 98, 4})].q_max = 0.7f;
  const GraspEnvelope e = GraspEnvelope::fromBox (p, b, states, 2);
  EXPECT_EQ (e.rank, 2);
  EXPECT_EQ (e.quality, 36u);
  ASSERT_EQ (e.samples.size (), 36u);
  EXPECT_FLOAT_EQ (e.q_min, 0.35f);
  EXPECT_FLOAT_EQ (e.q_max, 0.7f);
  for (const auto& m : e.samples)
  {
    EXPECT_TRUE (b.contains (m.index, p.getDimensions ()));
    EXPECT_TRUE (m.pose.isApprox (p.sampleMapPose (m.index)));
    EXPECT_LE (m.q_min, e.q_min);
    EXPECT_GE (m.q_max, e.q_max);
  }
  EXPECT_EQ (e.samples.front ().index, (Index{3, 97, 2}));
  EXPECT_EQ (e.samples.back ().index, (Index{4, 2, 4}));
}

TEST (GraspEnvelope, FromBoxRejectsBadInput)
{
  const GraspEnvelopePrimitive p (pcl::PrimitiveShape::CYLINDER);
  auto states = allValid (p);
  EXPECT_THROW (GraspEnvelope::fromBox (p, box ({14, 0, 0}, {2, 1, 1}), states), pcl::BadArgumentException);
  EXPECT_THROW (GraspEnvelope::fromBox (p, box ({0, 0, 0}, {1, 1, 1}), std::vector<GraspSampleState> (5)),
                pcl::BadArgumentException);
  states[p.linearIndex ({0, 0, 0})].palm_collision = true;
  EXPECT_THROW (GraspEnvelope::fromBox (p, box ({0, 0, 0}, {1, 1, 1}), states), pcl::BadArgumentException);
  states = allValid (p);
  states[p.linearIndex ({0, 0, 0})].q_max = 0.3f;
  states[p.linearIndex ({0, 0, 1})].q_min = 0.5f;
  try
  {
    GraspEnvelope::fromBox (p, box ({0, 0, 0}, {1, 1, 2}), states);
    FAIL () << "no exception";
  }
  catch (const pcl::BadArgumentException& e)
  {
    EXPECT_NE (std::string (e.what ()).find ("share no opening"), std::string::npos) << e.what ();
  }
}

TEST (GraspEnvelope, ContainsAgreesWithTheIndexBoxOnEverySample)
{
  for (PrimitiveShape type : {pcl::PrimitiveShape::CYLINDER, pcl::PrimitiveShape::SPHERE})
    for (unsigned seed = 1; seed <= 12; ++seed)
    {
      std::mt19937 rng (seed);
      const GraspEnvelopePrimitive p = posedPrimitive (type, rng);
      const auto states = allValid (p);
      const IndexBox b = randomBox (p, rng);
      const GraspEnvelope e = GraspEnvelope::fromBox (p, b, states);
      for (std::size_t l = 0; l < p.size (); ++l)
      {
        const Index idx = p.gridIndex (l);
        const Eigen::Isometry3f pose = p.sampleMapPose (idx);
        ASSERT_EQ (e.contains (pose, 0.5f), b.contains (idx, p.getDimensions ()))
          << p.getTypeName () << " seed " << seed << " box " << b.toString () << " sample " << idx[0] << " "
          << idx[1] << " " << idx[2];
        if (b.contains (idx, p.getDimensions ()))
        {
          EXPECT_TRUE (e.satisfiesConstraints (pose, 1e-4f)) << p.getTypeName () << " seed " << seed;
          EXPECT_FALSE (e.contains (pose, 0.2f)); // q must lie strictly inside (q_min, q_max)
          EXPECT_FALSE (e.contains (pose, 0.95f));
        }
      }
    }
}

TEST (GraspEnvelope, ContainedPosesHaveAMemberAsNearestSample)
{
  for (PrimitiveShape type : {pcl::PrimitiveShape::CYLINDER, pcl::PrimitiveShape::SPHERE})
    for (unsigned seed = 1; seed <= 20; ++seed)
    {
      std::mt19937 rng (100 + seed);
      const GraspEnvelopePrimitive p = posedPrimitive (type, rng);
      const IndexBox b = randomBox (p, rng);
      const GraspEnvelope e = GraspEnvelope::fromBox (p, b, allValid (p));
      std::uniform_real_distribution<float> u (0.f, 1.f);
      int inside = 0;
      for (int trial = 0; trial < 2000; ++trial)
      {
        // Per axis: a sample value of the box, a value near the box (one step around it) or any
        // value over (a little beyond) the grid's range.
        Eigen::Vector3f v;
        for (int a = 0; a < 3; ++a)
        {
          const auto& axis = p.getAxis (a);
          const float span = axis.max - axis.min;
          const int mode = static_cast<int> (rng () % 3);
          if (mode == 0)
            v[a] = axis.value (b.lo[a] + static_cast<int> (rng () % b.extent[a]));
          else if (mode == 1)
            v[a] = axis.value (b.lo[a]) + (u (rng) * (b.extent[a] + 1) - 1.f) * axis.step ();
          else
            v[a] = axis.min - 0.05f * span + 1.1f * span * u (rng);
        }
        if (type == pcl::PrimitiveShape::SPHERE)
          v[2] = std::clamp (v[2], 0.f, kPi);
        v[0] = std::max (v[0], 0.01f);
        const Eigen::Isometry3f pose = p.getPose () * p.poseAtParameters (v);
        Eigen::Vector3f back;
        ASSERT_TRUE (p.parametersOfPose (p.getPose ().inverse () * pose, back));
        const bool in = e.contains (pose, 0.5f);
        EXPECT_EQ (in, e.containsParameters (back)) << "seed " << seed;
        if (in)
        {
          ++inside;
          EXPECT_TRUE (b.contains (p.nearestIndex (back), p.getDimensions ()))
            << p.getTypeName () << " seed " << seed << " trial " << trial;
          // Off the primitive's family (rotated about the approach axis): not contained. (Not
          // on the sphere's pole, where that rotation is a change of azimuth.)
          if (type == pcl::PrimitiveShape::SPHERE && std::sin (back[2]) * back[0] < 1e-3f)
            continue;
          Eigen::Isometry3f twisted = pose;
          twisted.linear ()
            = pose.linear () * Eigen::AngleAxisf (0.1f, Eigen::Vector3f::UnitZ ()).toRotationMatrix ();
          EXPECT_FALSE (e.contains (twisted, 0.5f));
          EXPECT_TRUE (e.contains (twisted, 0.5f, 0.2f));
        }
      }
      EXPECT_GT (inside, 0) << "seed " << seed << ": the test drew no pose inside " << b.toString ();
    }
}

TEST (GraspEnvelope, ConstraintsAgreeWithTheParameterBounds)
{
  for (PrimitiveShape type : {pcl::PrimitiveShape::CYLINDER, pcl::PrimitiveShape::SPHERE})
    for (unsigned seed = 1; seed <= 30; ++seed)
    {
      std::mt19937 rng (200 + seed);
      const GraspEnvelopePrimitive p = posedPrimitive (type, rng);
      IndexBox b = randomBox (p, rng);
      if (seed % 5 == 0)
        b = box ({b.lo[0], 0, b.lo[2]}, {b.extent[0], 100, b.extent[2]}); // whole ring
      const GraspEnvelope e = GraspEnvelope::fromBox (p, b, allValid (p));
      std::uniform_real_distribution<float> u (0.f, 1.f);
      int compared = 0;
      for (int trial = 0; trial < 1000; ++trial)
      {
        Eigen::Vector3f v;
        for (int a = 0; a < 3; ++a)
        {
          const auto& axis = p.getAxis (a);
          const float span = axis.max - axis.min;
          v[a] = axis.min - 0.05f * span + 1.1f * span * u (rng);
        }
        if (type == pcl::PrimitiveShape::SPHERE)
          v[2] = std::clamp (v[2], 0.02f, kPi); // off the pole, where the sector is not defined by position
        const Eigen::Isometry3f pose = p.getPose () * p.poseAtParameters (v);
        const bool clearly_in = e.containsParameters (v, -1e-3f);
        const bool loosely_in = e.containsParameters (v, 1e-3f);
        if (clearly_in != loosely_in)
          continue; // within 1e-3 of a bound
        ++compared;
        ASSERT_EQ (e.satisfiesConstraints (pose, 1e-5f), clearly_in)
          << p.getTypeName () << " seed " << seed << " box " << b.toString () << " parameters "
          << v.transpose ();
      }
      EXPECT_GT (compared, 500);
    }
}

TEST (GraspEnvelope, ConstraintTypesMatchTheSectorWidth)
{
  const GraspEnvelopePrimitive p (pcl::PrimitiveShape::CYLINDER);
  auto count = [] (const GraspEnvelope& e, pcl::CartesianConstraint::Type t)
  {
    return std::count_if (e.constraints.begin (), e.constraints.end (),
                          [t] (const auto& c) { return c.type == t; });
  };
  using C = pcl::CartesianConstraint::Type;
  const auto states = allValid (p);
  const GraspEnvelope narrow = GraspEnvelope::fromBox (p, box ({0, 90, 0}, {3, 20, 2}), states);
  EXPECT_EQ (count (narrow, C::DISTANCE_TO_AXIS), 1);
  EXPECT_EQ (count (narrow, C::PLANE), 4); // two height planes, two sector planes
  EXPECT_EQ (count (narrow, C::ANGULAR_SECTOR), 0);
  EXPECT_EQ (count (narrow, C::APPROACH_CONE), 1);
  const GraspEnvelope wide = GraspEnvelope::fromBox (p, box ({0, 90, 0}, {3, 70, 2}), states);
  EXPECT_EQ (count (wide, C::PLANE), 2);
  EXPECT_EQ (count (wide, C::ANGULAR_SECTOR), 1);
  const GraspEnvelope ring = GraspEnvelope::fromBox (p, box ({0, 0, 0}, {3, 100, 2}), states);
  EXPECT_EQ (count (ring, C::ANGULAR_SECTOR), 0);
  EXPECT_EQ (count (ring, C::APPROACH_CONE), 0);
  const GraspEnvelopePrimitive s (pcl::PrimitiveShape::SPHERE);
  const GraspEnvelope sphere = GraspEnvelope::fromBox (s, box ({0, 10, 0}, {3, 5, 2}), allValid (s));
  EXPECT_EQ (count (sphere, C::DISTANCE_TO_POINT), 1);
  EXPECT_EQ (count (sphere, C::POLAR_ANGLE), 1);
  EXPECT_EQ (count (sphere, C::PLANE), 2);
  EXPECT_EQ (count (sphere, C::APPROACH_CONE), 1);
  pcl::CartesianConstraint::Type t;
  for (C c : {C::PLANE, C::DISTANCE_TO_AXIS, C::DISTANCE_TO_POINT, C::POLAR_ANGLE, C::ANGULAR_SECTOR,
              C::APPROACH_CONE})
  {
    ASSERT_TRUE (pcl::CartesianConstraint::typeFromName (pcl::CartesianConstraint::typeName (c), t));
    EXPECT_EQ (t, c);
  }
  EXPECT_FALSE (pcl::CartesianConstraint::typeFromName ("cube", t));
}

// ------------------------------------------------------------------------------- fitting

TEST (GraspEnvelopeFitting, NoValidSampleGivesNoEnvelopeAndAReason)
{
  GraspEnvelopeFitting fitting;
  const GraspEnvelopePrimitive p (pcl::PrimitiveShape::CYLINDER);
  std::vector<GraspSampleState> states (p.size (), GraspSampleState (1.f));
  states[0].palm_collision = true;
  fitting.setPrimitive (p);
  fitting.setSampleStates (states);
  fitting.setMaxEnvelopes (3);
  std::vector<GraspEnvelope> envelopes (2);
  ASSERT_TRUE (fitting.compute (envelopes));
  EXPECT_TRUE (envelopes.empty ());
  EXPECT_NE (fitting.getShortfallReason ().find ("1 with a palm collision"), std::string::npos)
    << fitting.getShortfallReason ();
  EXPECT_NE (fitting.getShortfallReason ().find ("10499 without target contact"), std::string::npos)
    << fitting.getShortfallReason ();
  EXPECT_TRUE (fitting.getLastError ().empty ());
  EXPECT_EQ (fitting.getValidCount (), 0u);
}

TEST (GraspEnvelopeFitting, StatesOfTheWrongSizeAreAnError)
{
  GraspEnvelopeFitting fitting;
  fitting.setPrimitive (GraspEnvelopePrimitive (pcl::PrimitiveShape::SPHERE));
  fitting.setSampleStates (std::vector<GraspSampleState> (100));
  std::vector<GraspEnvelope> envelopes;
  EXPECT_FALSE (fitting.compute (envelopes));
  EXPECT_TRUE (envelopes.empty ());
  EXPECT_NE (fitting.getLastError ().find ("100 states"), std::string::npos) << fitting.getLastError ();
}

TEST (GraspEnvelopeFitting, FindsAPlantedBlockAcrossTheWrapBorder)
{
  GraspEnvelopePrimitive p (pcl::PrimitiveShape::CYLINDER);
  std::vector<GraspSampleState> states (p.size (), GraspSampleState (1.f));
  const IndexBox planted = box ({4, 93, 1}, {6, 15, 4});
  for (std::size_t l = 0; l < p.size (); ++l)
    if (planted.contains (p.gridIndex (l), p.getDimensions ()))
    {
      states[l].target_contact = true;
      states[l].q_min = 0.1f + 0.001f * (l % 7);
      states[l].q_max = 0.8f - 0.001f * (l % 5);
    }
  // A few scattered valid samples elsewhere.
  for (std::size_t l : {10u, 5000u, 7777u})
    states[l].target_contact = true;
  GraspEnvelopeFitting fitting;
  fitting.setPrimitive (p);
  fitting.setSampleStates (std::make_shared<const std::vector<GraspSampleState>> (states));
  fitting.setMaxEnvelopes (2);
  std::vector<GraspEnvelope> envelopes;
  ASSERT_TRUE (fitting.compute (envelopes));
  ASSERT_EQ (envelopes.size (), 2u);
  EXPECT_EQ (envelopes[0].index_box, planted);
  EXPECT_EQ (envelopes[0].quality, 360u);
  EXPECT_FLOAT_EQ (envelopes[0].q_min, 0.104f); // l % 7 is k, 1 … 4 in the block
  EXPECT_FLOAT_EQ (envelopes[0].q_max, 0.796f);
  EXPECT_LT (envelopes[0].parameter_bounds[1][1], envelopes[0].parameter_bounds[1][0]); // crosses 2π
  EXPECT_EQ (envelopes[1].rank, 1);
  EXPECT_EQ (envelopes[1].quality, 1u);
  EXPECT_EQ (fitting.getValidCount (), 363u);
}

TEST (GraspEnvelopeFitting, ShrinksABoxWhoseMembersShareNoOpening)
{
  const auto p = GraspEnvelopePrimitive::cylinder (0.1f, 0.3f, 1, 12, -0.1f, 0.1f, 1);
  std::vector<GraspSampleState> states (p.size (), GraspSampleState (1.f));
  for (auto& s : states)
  {
    s.target_contact = true;
    s.q_min = 0.1f;
    s.q_max = 0.9f;
  }
  // Samples 3..5 need more opening than sample 9 allows.
  for (int j : {3, 4, 5})
    states[j].q_min = 0.6f;
  states[9].q_max = 0.5f;
  GraspEnvelopeFitting fitting;
  fitting.setPrimitive (p);
  fitting.setSampleStates (states);
  fitting.setMaxEnvelopes (3);
  std::vector<GraspEnvelope> envelopes;
  ASSERT_TRUE (fitting.compute (envelopes));
  ASSERT_EQ (envelopes.size (), 2u);
  // The ring of 12 shares no opening; its largest sub-box that does is the 11 samples 10, 11,
  // 0 … 8 over [0.6, 0.9] (sample 9 needs q < 0.5).
  EXPECT_EQ (envelopes[0].index_box, box ({0, 10, 0}, {1, 11, 1}));
  EXPECT_FLOAT_EQ (envelopes[0].q_min, 0.6f);
  EXPECT_FLOAT_EQ (envelopes[0].q_max, 0.9f);
  // Sample 9, cut away by the shrinking, is the next envelope.
  EXPECT_EQ (envelopes[1].index_box, box ({0, 9, 0}, {1, 1, 1}));
  EXPECT_FLOAT_EQ (envelopes[1].q_max, 0.5f);
  EXPECT_NE (fitting.getShortfallReason ().find ("ran out after 2"), std::string::npos)
    << fitting.getShortfallReason ();
}

TEST (GraspEnvelopeFitting, ShrinkEqualsExhaustiveSubBoxSearch)
{
  int shrunk = 0;
  for (unsigned seed = 1; seed <= 300; ++seed)
  {
    std::mt19937 rng (seed);
    const int n0 = 1 + rng () % 3, n1 = 2 + rng () % 6, n2 = 1 + rng () % 3;
    const auto p = GraspEnvelopePrimitive::cylinder (0.1f, 0.3f, n0, n1, -0.1f, 0.1f, n2);
    std::vector<GraspSampleState> states (p.size (), GraspSampleState (1.f));
    std::uniform_real_distribution<float> u (0.f, 1.f);
    for (auto& s : states)
    {
      s.target_contact = true;
      // Quantized ends so that ties and shared ends occur.
      const float a = std::round (u (rng) * 8.f) / 10.f;
      s.q_min = a;
      s.q_max = a + 0.1f + std::round (u (rng) * 5.f) / 10.f;
    }
    IndexBox b = randomBox (p, rng);
    const IndexBox fast = GraspEnvelopeFitting::shrinkToCommonOpening (p, states, b);
    const IndexBox exact = pcl::grasp_envelope::reference::shrinkToCommonOpeningExhaustive (p, states, b);
    ASSERT_EQ (fast, exact) << "seed " << seed << " grid " << n0 << "x" << n1 << "x" << n2 << " box "
                            << b.toString () << ": fast " << fast.toString () << ", exhaustive "
                            << exact.toString ();
    // The result is a sub-box with a common opening.
    EXPECT_NO_THROW (GraspEnvelope::fromBox (p, fast, states)) << "seed " << seed;
    shrunk += fast != b;
  }
  EXPECT_GT (shrunk, 100); // the comparison exercised the shrinking, not just the identity
}

TEST (GraspEnvelopeFitting, TopEnvelopesAreDisjointAndEveryMemberIsValidOverTheEnvelopeOpening)
{
  for (PrimitiveShape type : {pcl::PrimitiveShape::CYLINDER, pcl::PrimitiveShape::SPHERE})
    for (unsigned seed = 1; seed <= 8; ++seed)
    {
      std::mt19937 rng (seed);
      GraspEnvelopePrimitive p = posedPrimitive (type, rng);
      std::vector<GraspSampleState> states (p.size (), GraspSampleState (1.f));
      std::uniform_real_distribution<float> u (0.f, 1.f);
      // Valid blobs with smoothly varying opening bounds, as a cluttered scene leaves.
      const float cj = u (rng) * 100.f;
      for (std::size_t l = 0; l < p.size (); ++l)
      {
        const Index idx = p.gridIndex (l);
        float dj = std::abs (idx[1] - cj);
        dj = std::min (dj, 100.f - dj);
        states[l].target_contact = dj < 30.f && u (rng) < 0.97f;
        states[l].q_min = 0.1f + 0.01f * idx[0] + 0.05f * u (rng);
        states[l].q_max = 0.95f - 0.02f * dj * u (rng);
        states[l].palm_collision = u (rng) < 0.01f;
      }
      GraspEnvelopeFitting fitting;
      fitting.setPrimitive (p);
      fitting.setSampleStates (states);
      fitting.setMaxEnvelopes (4);
      std::vector<GraspEnvelope> envelopes;
      ASSERT_TRUE (fitting.compute (envelopes));
      ASSERT_FALSE (envelopes.empty ());
      std::vector<int> owner (p.size (), -1);
      for (const GraspEnvelope& e : envelopes)
      {
        EXPECT_LT (e.q_min, e.q_max);
        EXPECT_EQ (e.quality, e.index_box.volume ());
        for (const auto& m : e.samples)
        {
          const std::size_t l = p.linearIndex (m.index);
          EXPECT_TRUE (states[l].valid ());
          EXPECT_LE (states[l].q_min, e.q_min);
          EXPECT_GE (states[l].q_max, e.q_max);
          EXPECT_EQ (owner[l], -1) << "envelopes " << owner[l] << " and " << e.rank << " share a sample";
          owner[l] = e.rank;
        }
      }
    }
}
