// GraspEnvelopePrimitive: sample grids, index order, poses per the DESIGN conventions, symmetry.
#include <pcl_grasp_envelope/envelope/grasp_envelope_primitive.h>

#include <pcl/exceptions.h>

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>

using pcl::GraspEnvelopeAxis;
using pcl::GraspEnvelopePrimitive;
using pcl::parsePrimitiveShape;
using pcl::PrimitiveShape;

namespace
{

constexpr float kPi = static_cast<float> (M_PI);

void
expectRotation (const Eigen::Matrix3f& r)
{
  EXPECT_LT ((r.transpose () * r - Eigen::Matrix3f::Identity ()).cwiseAbs ().maxCoeff (), 1e-5f);
  EXPECT_NEAR (r.determinant (), 1.f, 1e-5f);
}

} // namespace

TEST (GraspEnvelopeAxis, ValuesOnPlainAndWrapAxes)
{
  const GraspEnvelopeAxis h ("h", -0.1f, 0.1f, 7, false);
  EXPECT_FLOAT_EQ (h.value (0), -0.1f);
  EXPECT_FLOAT_EQ (h.value (6), 0.1f);
  EXPECT_NEAR (h.value (3), 0.f, 1e-7f);
  EXPECT_NEAR (h.step (), 0.2f / 6.f, 1e-7f);
  const GraspEnvelopeAxis a ("alpha", 0.f, 2.f * kPi, 100, true);
  EXPECT_FLOAT_EQ (a.value (0), 0.f);
  EXPECT_NEAR (a.value (99), 2.f * kPi * 99.f / 100.f, 1e-6f);
  EXPECT_FLOAT_EQ (a.value (100), a.value (0)); // wraps
  EXPECT_FLOAT_EQ (a.value (-1), a.value (99));
  const GraspEnvelopeAxis one ("d", 0.2f, 0.2f, 1, false);
  EXPECT_FLOAT_EQ (one.value (0), 0.2f);
  EXPECT_EQ (one.step (), 0.f);
}

TEST (GraspEnvelopeAxis, NearestIndexClampsOrWraps)
{
  const GraspEnvelopeAxis h ("h", -0.1f, 0.1f, 7, false);
  EXPECT_EQ (h.nearestIndex (-5.f), 0);
  EXPECT_EQ (h.nearestIndex (5.f), 6);
  EXPECT_EQ (h.nearestIndex (h.value (4) + 0.4f * h.step ()), 4);
  EXPECT_EQ (h.nearestIndex (h.value (4) - 0.4f * h.step ()), 4);
  const GraspEnvelopeAxis a ("alpha", 0.f, 2.f * kPi, 100, true);
  EXPECT_EQ (a.nearestIndex (2.f * kPi - 0.2f * a.step ()), 0);
  EXPECT_EQ (a.nearestIndex (-0.6f * a.step ()), 99);
  EXPECT_EQ (a.nearestIndex (4.f * kPi + a.value (17)), 17);
}

TEST (GraspEnvelopeAxis, RejectsBadRanges)
{
  std::string why;
  EXPECT_FALSE (GraspEnvelopeAxis ("d", 0.1f, 0.3f, 0, false).isValid (&why));
  EXPECT_NE (why.find ("0 samples"), std::string::npos) << why;
  EXPECT_FALSE (GraspEnvelopeAxis ("d", 0.3f, 0.1f, 5, false).isValid (&why));
  EXPECT_NE (why.find ("min"), std::string::npos) << why;
  EXPECT_FALSE (GraspEnvelopeAxis ("d", NAN, 0.1f, 5, false).isValid (&why));
  EXPECT_NE (why.find ("non-finite"), std::string::npos) << why;
  EXPECT_FALSE (GraspEnvelopeAxis ("alpha", 1.f, 1.f, 5, true).isValid (&why));
  EXPECT_TRUE (GraspEnvelopeAxis ("d", 0.1f, 0.1f, 1, false).isValid (&why));
}

TEST (GraspEnvelopePrimitive, PaperDefaults)
{
  for (PrimitiveShape type : {pcl::PrimitiveShape::CYLINDER, pcl::PrimitiveShape::SPHERE})
  {
    const GraspEnvelopePrimitive p (type);
    EXPECT_EQ (p.size (), 10500u);
    EXPECT_EQ (p.getDimensions (), (GraspEnvelopePrimitive::Index{15, 100, 7}));
    EXPECT_EQ (p.getWrap (), (std::array<bool, 3>{false, true, false}));
    EXPECT_FLOAT_EQ (p.getAxis (0).min, 0.1f);
    EXPECT_FLOAT_EQ (p.getAxis (0).max, 0.3f);
    EXPECT_NEAR (p.getAxis (1).max - p.getAxis (1).min, 2.f * kPi, 1e-6f);
    EXPECT_EQ (p.getSymmetryAxis (), 1);
    EXPECT_TRUE (p.hasFullRotationalSymmetry ());
    EXPECT_NEAR (p.getSymmetryStep (), 2.f * kPi / 100.f, 1e-7f);
  }
  const GraspEnvelopePrimitive c (pcl::PrimitiveShape::CYLINDER);
  EXPECT_EQ (c.getAxis (0).name, "d");
  EXPECT_EQ (c.getAxis (1).name, "alpha");
  EXPECT_EQ (c.getAxis (2).name, "h");
  EXPECT_FLOAT_EQ (c.getAxis (2).min, -0.1f);
  EXPECT_FLOAT_EQ (c.getAxis (2).max, 0.1f);
  const GraspEnvelopePrimitive s (pcl::PrimitiveShape::SPHERE);
  EXPECT_EQ (s.getAxis (0).name, "r");
  EXPECT_EQ (s.getAxis (1).name, "phi");
  EXPECT_EQ (s.getAxis (2).name, "theta");
}

TEST (GraspEnvelopePrimitive, LinearIndexIsAxisZeroSlowestAndInvertible)
{
  const auto p = GraspEnvelopePrimitive::cylinder (0.1f, 0.3f, 4, 6, -0.1f, 0.1f, 3);
  EXPECT_EQ (p.linearIndex ({0, 0, 0}), 0u);
  EXPECT_EQ (p.linearIndex ({0, 0, 1}), 1u);
  EXPECT_EQ (p.linearIndex ({0, 1, 0}), 3u);
  EXPECT_EQ (p.linearIndex ({1, 0, 0}), 18u);
  EXPECT_EQ (p.linearIndex ({3, 5, 2}), 71u);
  for (std::size_t l = 0; l < p.size (); ++l)
    EXPECT_EQ (p.linearIndex (p.gridIndex (l)), l);
  EXPECT_THROW (p.linearIndex ({4, 0, 0}), pcl::BadArgumentException);
  EXPECT_THROW (p.linearIndex ({0, -1, 0}), pcl::BadArgumentException);
  EXPECT_THROW (p.gridIndex (72), pcl::BadArgumentException);
}

TEST (GraspEnvelopePrimitive, CylinderSamplePosesFollowTheConvention)
{
  const GraspEnvelopePrimitive p (pcl::PrimitiveShape::CYLINDER);
  for (const GraspEnvelopePrimitive::Index idx :
       {GraspEnvelopePrimitive::Index{0, 0, 0}, {14, 25, 6}, {7, 50, 3}, {3, 99, 1}})
  {
    const Eigen::Vector3f v = p.parameters (idx);
    const float d = v[0], alpha = v[1], h = v[2];
    const Eigen::Isometry3f g = p.samplePose (idx);
    const Eigen::Vector3f radial (std::cos (alpha), std::sin (alpha), 0.f);
    EXPECT_TRUE (g.translation ().isApprox (d * radial + Eigen::Vector3f (0, 0, h), 1e-5f));
    EXPECT_TRUE (g.linear ().col (2).isApprox (-radial, 1e-5f)); // z = −r̂
    EXPECT_TRUE (
      g.linear ().col (1).isApprox (Eigen::Vector3f (-std::sin (alpha), std::cos (alpha), 0), 1e-5f));
    EXPECT_LT ((g.linear ().col (0) - Eigen::Vector3f::UnitZ ()).norm (), 1e-5f); // x = primitive z
    expectRotation (g.linear ());
    // The approach axis passes through the primitive's axis.
    const Eigen::Vector3f foot = g.translation () + d * g.linear ().col (2);
    EXPECT_NEAR (foot.head<2> ().norm (), 0.f, 1e-5f);
  }
  EXPECT_NEAR (p.parameters ({14, 25, 6})[1], kPi / 2.f, 1e-6f);
}

TEST (GraspEnvelopePrimitive, SphereSamplePosesFollowTheConvention)
{
  const auto p = GraspEnvelopePrimitive::sphere (0.1f, 0.3f, 15, 100, 0.1f, kPi - 0.1f, 9);
  std::mt19937 rng (7);
  for (int trial = 0; trial < 50; ++trial)
  {
    const GraspEnvelopePrimitive::Index idx{static_cast<int> (rng () % 15), static_cast<int> (rng () % 100),
                                            static_cast<int> (rng () % 9)};
    const Eigen::Vector3f v = p.parameters (idx);
    const float r = v[0], phi = v[1], theta = v[2];
    const Eigen::Vector3f n (std::sin (theta) * std::cos (phi), std::sin (theta) * std::sin (phi),
                             std::cos (theta));
    const Eigen::Isometry3f g = p.samplePose (idx);
    EXPECT_TRUE (g.translation ().isApprox (r * n, 1e-5f));
    EXPECT_TRUE (g.linear ().col (2).isApprox (-n, 1e-5f));
    EXPECT_TRUE (g.linear ().col (1).isApprox (Eigen::Vector3f (-std::sin (phi), std::cos (phi), 0), 1e-5f));
    EXPECT_NEAR (g.linear ().col (1).z (), 0.f, 1e-6f); // y stays horizontal
    EXPECT_TRUE (g.linear ().col (0).isApprox (g.linear ().col (1).cross (g.linear ().col (2)), 1e-5f));
    expectRotation (g.linear ());
    EXPECT_NEAR ((g.translation () + r * g.linear ().col (2)).norm (), 0.f, 1e-5f); // aims at the centre
  }
}

TEST (GraspEnvelopePrimitive, MapPoseIsPrimitivePoseTimesSamplePose)
{
  GraspEnvelopePrimitive p (pcl::PrimitiveShape::SPHERE);
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity ();
  pose.linear () = Eigen::AngleAxisf (0.7f, Eigen::Vector3f (1, 2, 3).normalized ()).toRotationMatrix ();
  pose.translation () = Eigen::Vector3f (1.f, -2.f, 0.5f);
  p.setPose (pose);
  const GraspEnvelopePrimitive::Index idx{4, 33, 5};
  EXPECT_TRUE (p.sampleMapPose (idx).matrix ().isApprox ((pose * p.samplePose (idx)).matrix (), 1e-6f));
  EXPECT_TRUE (p.getPose ().matrix ().isApprox (pose.matrix ()));
}

TEST (GraspEnvelopePrimitive, RejectsNonRigidPose)
{
  GraspEnvelopePrimitive p;
  Eigen::Isometry3f scaled = Eigen::Isometry3f::Identity ();
  scaled.linear () *= 1.5f;
  EXPECT_THROW (p.setPose (scaled), pcl::BadArgumentException);
  Eigen::Isometry3f reflected = Eigen::Isometry3f::Identity ();
  reflected.linear () (0, 0) = -1.f;
  EXPECT_THROW (p.setPose (reflected), pcl::BadArgumentException);
  Eigen::Isometry3f nan_pose = Eigen::Isometry3f::Identity ();
  nan_pose.translation ().x () = NAN;
  EXPECT_THROW (p.setPose (nan_pose), pcl::BadArgumentException);
  EXPECT_TRUE (p.getPose ().matrix ().isIdentity ()); // unchanged
}

TEST (GraspEnvelopePrimitive, RejectsBadAxesWithClearErrors)
{
  auto message = [] (auto&& f)
  {
    try
    {
      f ();
    }
    catch (const pcl::BadArgumentException& e)
    {
      return std::string (e.what ());
    }
    return std::string ("no exception");
  };
  EXPECT_NE (message ([] { GraspEnvelopePrimitive::cylinder (0.1f, 0.3f, 0); }).find ("0 samples"),
             std::string::npos);
  EXPECT_NE (message ([] { GraspEnvelopePrimitive::cylinder (0.1f, 0.3f, 15, 0); }).find ("alpha"),
             std::string::npos);
  EXPECT_NE (message ([] { GraspEnvelopePrimitive::cylinder (0.3f, 0.1f); }).find ("min 0.3 > max 0.1"),
             std::string::npos);
  EXPECT_NE (message ([] { GraspEnvelopePrimitive::cylinder (-0.1f, 0.3f); }).find ("negative"),
             std::string::npos);
  EXPECT_NE (message ([] { GraspEnvelopePrimitive::sphere (0.1f, 0.3f, 15, 100, 0.f, 4.f); }).find ("theta"),
             std::string::npos);
  GraspEnvelopePrimitive p;
  EXPECT_NE (
    message ([&] { p.setAxis (2, GraspEnvelopeAxis ("h", -0.1f, 0.1f, 7, true)); }).find ("cannot wrap"),
    std::string::npos);
  EXPECT_NE (
    message ([&] { p.setAxis (1, GraspEnvelopeAxis ("alpha", 0.f, 3.f, 7, true)); }).find ("span 2π"),
    std::string::npos);
  EXPECT_NE (
    message ([&] { p.setAxis (0, GraspEnvelopeAxis ("r", 0.1f, 0.2f, 7, false)); }).find ("named 'd'"),
    std::string::npos);
  EXPECT_THROW (p.setAxis (3, GraspEnvelopeAxis ("", 0.1f, 0.2f, 7, false)), pcl::BadArgumentException);
  EXPECT_THROW (p.getAxis (-1), pcl::BadArgumentException);
  EXPECT_EQ (p.size (), 10500u); // unchanged by the failed calls
  // A plain (non-wrapping) partial angular range is allowed.
  p.setAxis (1, GraspEnvelopeAxis ("", 0.f, kPi, 11, false));
  EXPECT_EQ (p.getAxis (1).name, "alpha");
  EXPECT_FALSE (p.hasFullRotationalSymmetry ());
}

TEST (GraspEnvelopePrimitive, OneStepAlongTheSymmetryAxisIsARotationAboutZ)
{
  for (PrimitiveShape type : {pcl::PrimitiveShape::CYLINDER, pcl::PrimitiveShape::SPHERE})
  {
    const GraspEnvelopePrimitive p (type);
    for (int steps : {1, 3, -2, 100})
      for (const GraspEnvelopePrimitive::Index idx :
           {GraspEnvelopePrimitive::Index{0, 0, 0}, {5, 98, 2}, {14, 47, 6}})
      {
        GraspEnvelopePrimitive::Index shifted = idx;
        shifted[1] = ((idx[1] + steps) % 100 + 100) % 100;
        const Eigen::Isometry3f expected = p.samplePose (shifted);
        const Eigen::Isometry3f rotated = p.symmetryRotation (steps) * p.samplePose (idx);
        EXPECT_LT ((expected.matrix () - rotated.matrix ()).cwiseAbs ().maxCoeff (), 2e-5f)
          << p.getTypeName () << " steps " << steps << " j " << idx[1];
      }
  }
}

TEST (GraspEnvelopePrimitive, ParametersOfPoseInvertSamplePoses)
{
  for (PrimitiveShape type : {pcl::PrimitiveShape::CYLINDER, pcl::PrimitiveShape::SPHERE})
  {
    const GraspEnvelopePrimitive p (type);
    for (std::size_t l = 0; l < p.size (); l += 37)
    {
      const auto idx = p.gridIndex (l);
      Eigen::Vector3f v;
      float err = 1.f;
      ASSERT_TRUE (p.parametersOfPose (p.samplePose (idx), v, &err));
      EXPECT_LT (err, 1e-3f);
      EXPECT_EQ (p.nearestIndex (v), idx) << p.getTypeName () << " sample " << l;
    }
    // A pose rotated about its approach axis is not of the family.
    Eigen::Isometry3f g = p.samplePose ({3, 10, 3});
    g.linear () = g.linear () * Eigen::AngleAxisf (0.3f, Eigen::Vector3f::UnitZ ()).toRotationMatrix ();
    Eigen::Vector3f v;
    float err = 0.f;
    ASSERT_TRUE (p.parametersOfPose (g, v, &err));
    EXPECT_NEAR (err, 0.3f, 1e-4f);
  }
  // On the sphere's pole the azimuth comes from the gripper's y axis.
  const GraspEnvelopePrimitive s (pcl::PrimitiveShape::SPHERE);
  const GraspEnvelopePrimitive::Index pole{2, 40, 0};
  Eigen::Vector3f v;
  float err = 1.f;
  ASSERT_TRUE (s.parametersOfPose (s.samplePose (pole), v, &err));
  EXPECT_EQ (s.nearestIndex (v), pole);
  EXPECT_LT (err, 1e-4f);
}

TEST (GraspEnvelopePrimitive, ParameterSignatureNamesTheGrid)
{
  const GraspEnvelopePrimitive a (pcl::PrimitiveShape::CYLINDER), b (pcl::PrimitiveShape::SPHERE);
  EXPECT_EQ (a.getParameterSignature ().rfind ("cylinder;d:0.1", 0), 0u) << a.getParameterSignature ();
  EXPECT_NE (a.getParameterSignature (), b.getParameterSignature ());
  auto c = GraspEnvelopePrimitive::cylinder (0.1f, 0.3f, 15, 101);
  EXPECT_NE (a.getParameterSignature (), c.getParameterSignature ());
  GraspEnvelopePrimitive moved (pcl::PrimitiveShape::CYLINDER);
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity ();
  pose.translation () << 1, 2, 3;
  moved.setPose (pose);
  EXPECT_EQ (a.getParameterSignature (), moved.getParameterSignature ());
  EXPECT_TRUE (a.sameGrid (moved));
  EXPECT_FALSE (a.sameGrid (c));
  PrimitiveShape t;
  EXPECT_TRUE (parsePrimitiveShape ("sphere", t));
  EXPECT_EQ (t, pcl::PrimitiveShape::SPHERE);
  EXPECT_FALSE (parsePrimitiveShape ("cone", t));
}

TEST (GraspEnvelopePrimitive, AllDefaultSamplesAreDistinct)
{
  for (PrimitiveShape type : {pcl::PrimitiveShape::CYLINDER, pcl::PrimitiveShape::SPHERE})
  {
    const GraspEnvelopePrimitive p (type);
    std::set<std::array<int, 12>> seen;
    for (std::size_t l = 0; l < p.size (); ++l)
    {
      const Eigen::Matrix4f m = p.samplePose (l).matrix ();
      std::array<int, 12> key;
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 4; ++c)
          key[r * 4 + c] = static_cast<int> (std::lround (m (r, c) * 1e4f));
      seen.insert (key);
    }
    EXPECT_EQ (seen.size (), p.size ()) << p.getTypeName ();
  }
}
