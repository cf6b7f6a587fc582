#include <pcl_grasp_envelope/common/pose_utils.h>
#include <pcl_grasp_envelope/segmentation/target_primitive_fitting.h>

#include <pcl/point_types.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

namespace
{

constexpr float kVoxel = 0.005f; // the fine map resolution: one voxel of the fine object maps

/** Points of a cylinder (centre, axis, radius, height) seen from \a camera: mantle and caps
 * facing the camera, sampled at ~\a spacing, with Gaussian noise \a sigma along the normal. */
pcl::PointCloud<pcl::PointXYZ>
cylinderView (const Eigen::Vector3f& center, const Eigen::Vector3f& axis, float r, float h,
              const Eigen::Vector3f& camera, float sigma, unsigned seed, float spacing = 0.003f)
{
  std::mt19937 rng (seed);
  std::normal_distribution<float> noise (0.f, sigma);
  const Eigen::Isometry3f frame = pcl::makePrimitivePose (center, axis);
  pcl::PointCloud<pcl::PointXYZ> cloud;
  auto emit = [&] (const Eigen::Vector3f& p_local, const Eigen::Vector3f& n_local)
  {
    const Eigen::Vector3f p = frame * p_local;
    const Eigen::Vector3f n = frame.linear () * n_local;
    if (n.dot (camera - p) <= 0.f)
      return; // back-facing: a single-sided view
    const Eigen::Vector3f q = p + noise (rng) * n;
    cloud.push_back (pcl::PointXYZ (q.x (), q.y (), q.z ()));
  };
  const int na = static_cast<int> (2.f * M_PI * r / spacing), nh = static_cast<int> (h / spacing);
  for (int i = 0; i < na; ++i)
    for (int j = 0; j <= nh; ++j)
    {
      const float a = 2.f * M_PI * i / na, z = -0.5f * h + h * j / nh;
      emit ({r * std::cos (a), r * std::sin (a), z}, {std::cos (a), std::sin (a), 0.f});
    }
  for (float x = -r; x <= r; x += spacing)
    for (float y = -r; y <= r; y += spacing)
      if (x * x + y * y < r * r)
      {
        emit ({x, y, 0.5f * h}, Eigen::Vector3f::UnitZ ());
        emit ({x, y, -0.5f * h}, -Eigen::Vector3f::UnitZ ());
      }
  return cloud;
}

pcl::PointCloud<pcl::PointXYZ>
sphereView (const Eigen::Vector3f& center, float r, const Eigen::Vector3f& camera, float sigma, unsigned seed,
            float spacing = 0.003f)
{
  std::mt19937 rng (seed);
  std::normal_distribution<float> noise (0.f, sigma);
  pcl::PointCloud<pcl::PointXYZ> cloud;
  const int nt = static_cast<int> (M_PI * r / spacing);
  for (int i = 0; i <= nt; ++i)
  {
    const float t = M_PI * i / nt;
    const int np = std::max (1, static_cast<int> (2.f * M_PI * r * std::sin (t) / spacing));
    for (int j = 0; j < np; ++j)
    {
      const float p = 2.f * M_PI * j / np;
      const Eigen::Vector3f n (std::sin (t) * std::cos (p), std::sin (t) * std::sin (p), std::cos (t));
      const Eigen::Vector3f x = center + r * n;
      if (n.dot (camera - x) <= 0.f)
        continue;
      const Eigen::Vector3f q = x + noise (rng) * n;
      cloud.push_back (pcl::PointXYZ (q.x (), q.y (), q.z ()));
    }
  }
  return cloud;
}

pcl::TargetPrimitive
fit (const pcl::PointCloud<pcl::PointXYZ>& cloud,
     pcl::TargetPrimitiveFitting<pcl::PointXYZ>::AxisSource axis_source
     = pcl::TargetPrimitiveFitting<pcl::PointXYZ>::AxisSource::UP_VECTOR,
     pcl::TargetPrimitiveFitting<pcl::PointXYZ>::ShapeChoice shape
     = pcl::TargetPrimitiveFitting<pcl::PointXYZ>::ShapeChoice::AUTOMATIC)
{
  pcl::TargetPrimitiveFitting<pcl::PointXYZ> fitting;
  fitting.setInputCloud (cloud.makeShared ());
  fitting.setAxisSource (axis_source);
  fitting.setShape (shape);
  pcl::TargetPrimitive primitive;
  EXPECT_TRUE (fitting.compute (primitive)) << fitting.getLastError ();
  return primitive;
}

using Fitting = pcl::TargetPrimitiveFitting<pcl::PointXYZ>;

} // namespace

TEST (TargetPrimitiveFitting, UprightCylinderFromOneSideWithinOneVoxel)
{
  // Random cans seen from the side and slightly above, 1.5 mm noise: every seed within 5 mm.
  for (unsigned seed = 1; seed <= 10; ++seed)
  {
    std::mt19937 rng (seed);
    std::uniform_real_distribution<float> radius (0.025f, 0.06f), height (0.08f, 0.2f),
      angle (0.f, 2.f * M_PI);
    const float r = radius (rng), h = height (rng), a = angle (rng);
    const Eigen::Vector3f center (0.3f, -0.1f, 0.5f * h + 0.7f);
    const Eigen::Vector3f camera = center + Eigen::Vector3f (std::cos (a), std::sin (a), 0.4f);
    const auto cloud = cylinderView (center, Eigen::Vector3f::UnitZ (), r, h, camera, 0.0015f, seed);
    const pcl::TargetPrimitive p = fit (cloud);
    SCOPED_TRACE ("seed " + std::to_string (seed) + " r " + std::to_string (r) + " h " + std::to_string (h));
    EXPECT_EQ (p.shape, pcl::PrimitiveShape::CYLINDER);
    EXPECT_NEAR (p.radius, r, kVoxel);
    EXPECT_NEAR (p.height, h, kVoxel);
    EXPECT_LT ((p.center () - center).norm (), kVoxel);
    EXPECT_GT (p.axis ().dot (Eigen::Vector3f::UnitZ ()), 0.999f);
    EXPECT_TRUE (pcl::isRigidTransform (p.pose));
    EXPECT_FALSE (p.manual);
    EXPECT_GT (p.inlier_fraction, 0.9f);
  }
}

TEST (TargetPrimitiveFitting, TiltedCylinderAxisFromNormals)
{
  for (unsigned seed = 1; seed <= 5; ++seed)
  {
    std::mt19937 rng (seed);
    std::uniform_real_distribution<float> tilt (-0.6f, 0.6f);
    const Eigen::Vector3f axis = Eigen::Vector3f (tilt (rng), tilt (rng), 1.f).normalized ();
    const Eigen::Vector3f center (0.f, 0.f, 0.8f);
    const float r = 0.04f, h = 0.18f;
    const auto cloud
      = cylinderView (center, axis, r, h, center + Eigen::Vector3f (0.6f, 0.1f, 0.2f), 0.001f, seed);
    const pcl::TargetPrimitive p = fit (cloud, Fitting::AxisSource::NORMALS, Fitting::ShapeChoice::CYLINDER);
    SCOPED_TRACE ("seed " + std::to_string (seed));
    EXPECT_GT (std::abs (p.axis ().dot (axis)), std::cos (3.f * M_PI / 180.f));
    EXPECT_NEAR (p.radius, r, kVoxel);
    EXPECT_NEAR (p.height, h, kVoxel);
    EXPECT_LT ((p.center () - center).norm (), kVoxel);
  }
}

TEST (TargetPrimitiveFitting, ElongatedCylinderAxisFromPCA)
{
  const Eigen::Vector3f axis = Eigen::Vector3f (1.f, 0.2f, 0.1f).normalized (); // a bottle lying down
  const Eigen::Vector3f center (0.1f, 0.2f, 0.03f);
  const float r = 0.03f, h = 0.3f;
  const auto cloud
    = cylinderView (center, axis, r, h, center + Eigen::Vector3f (0.f, -0.3f, 0.6f), 0.001f, 3);
  const pcl::TargetPrimitive p = fit (cloud, Fitting::AxisSource::PCA, Fitting::ShapeChoice::CYLINDER);
  EXPECT_GT (std::abs (p.axis ().dot (axis)), std::cos (2.f * M_PI / 180.f));
  EXPECT_NEAR (p.radius, r, kVoxel);
  EXPECT_NEAR (p.height, h, kVoxel);
  EXPECT_LT ((p.center () - center).norm (), kVoxel);
  EXPECT_GE (p.axis ().z (), 0.f); // oriented towards the up vector
}

TEST (TargetPrimitiveFitting, SphereFromOneSideWithinOneVoxel)
{
  for (unsigned seed = 1; seed <= 10; ++seed)
  {
    std::mt19937 rng (seed);
    std::uniform_real_distribution<float> radius (0.03f, 0.08f), angle (0.f, 2.f * M_PI);
    const float r = radius (rng), a = angle (rng);
    const Eigen::Vector3f center (-0.2f, 0.4f, r + 0.7f);
    const auto cloud
      = sphereView (center, r, center + Eigen::Vector3f (std::cos (a), std::sin (a), 0.5f), 0.0015f, seed);
    const pcl::TargetPrimitive p = fit (cloud);
    SCOPED_TRACE ("seed " + std::to_string (seed) + " r " + std::to_string (r));
    EXPECT_EQ (p.shape, pcl::PrimitiveShape::SPHERE);
    EXPECT_NEAR (p.radius, r, kVoxel);
    EXPECT_NEAR (p.height, 2.f * r, 2.f * kVoxel);
    EXPECT_LT ((p.center () - center).norm (), kVoxel);
    EXPECT_GT (p.axis ().z (), 0.999f); // z up for the sphere (docs/architecture.md)
    EXPECT_LT (p.sphere_cost, p.cylinder_cost);
  }
}

TEST (TargetPrimitiveFitting, AutomaticChoiceFollowsTheResidual)
{
  const Eigen::Vector3f c (0.f, 0.f, 0.1f), cam (0.7f, 0.f, 0.4f);
  const pcl::TargetPrimitive on_cylinder
    = fit (cylinderView (c, Eigen::Vector3f::UnitZ (), 0.04f, 0.12f, cam, 0.001f, 7));
  EXPECT_EQ (on_cylinder.shape, pcl::PrimitiveShape::CYLINDER);
  EXPECT_LT (on_cylinder.cylinder_cost, on_cylinder.sphere_cost);
  const pcl::TargetPrimitive on_sphere = fit (sphereView (c, 0.05f, cam, 0.001f, 7));
  EXPECT_EQ (on_sphere.shape, pcl::PrimitiveShape::SPHERE);
}

TEST (TargetPrimitiveFitting, ForcedShapeOverridesTheResidual)
{
  const auto cloud = sphereView ({0.f, 0.f, 0.f}, 0.05f, {0.7f, 0.f, 0.3f}, 0.001f, 2);
  const pcl::TargetPrimitive p = fit (cloud, Fitting::AxisSource::UP_VECTOR, Fitting::ShapeChoice::CYLINDER);
  EXPECT_EQ (p.shape, pcl::PrimitiveShape::CYLINDER);
  EXPECT_EQ (p.sphere_cost, 0.f); // not fitted
}

TEST (TargetPrimitiveFitting, OutliersAndNaNsDoNotMoveTheFit)
{
  const Eigen::Vector3f center (0.f, 0.f, 0.06f);
  auto cloud = cylinderView (center, Eigen::Vector3f::UnitZ (), 0.035f, 0.12f, {0.8f, 0.2f, 0.4f}, 0.001f, 5);
  std::mt19937 rng (5);
  std::uniform_real_distribution<float> u (-0.15f, 0.15f);
  const std::size_t n = cloud.size ();
  for (std::size_t i = 0; i < n / 20; ++i) // 5 % clutter around the object
    cloud.push_back (pcl::PointXYZ (u (rng), u (rng), 0.06f + u (rng)));
  const float nan = std::numeric_limits<float>::quiet_NaN ();
  for (int i = 0; i < 100; ++i)
    cloud.push_back (pcl::PointXYZ (nan, nan, nan));
  const pcl::TargetPrimitive p = fit (cloud);
  EXPECT_EQ (p.shape, pcl::PrimitiveShape::CYLINDER);
  EXPECT_NEAR (p.radius, 0.035f, kVoxel);
  EXPECT_LT ((p.center () - center).norm (), kVoxel);
  EXPECT_EQ (p.num_points, cloud.size () - 100);
}

TEST (TargetPrimitiveFitting, TooFewPointsIsAClearError)
{
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud (new pcl::PointCloud<pcl::PointXYZ>);
  for (int i = 0; i < 10; ++i)
    cloud->push_back (pcl::PointXYZ (0.01f * i, 0.f, 0.f));
  const float nan = std::numeric_limits<float>::quiet_NaN ();
  for (int i = 0; i < 50; ++i)
    cloud->push_back (pcl::PointXYZ (nan, nan, nan)); // NaNs do not count
  Fitting fitting;
  fitting.setInputCloud (cloud);
  pcl::TargetPrimitive p;
  EXPECT_FALSE (fitting.compute (p));
  EXPECT_NE (fitting.getLastError ().find ("too few finite points"), std::string::npos)
    << fitting.getLastError ();
  EXPECT_NE (fitting.getLastError ().find ("10"), std::string::npos);
}

TEST (TargetPrimitiveFitting, NoInputIsAClearError)
{
  Fitting fitting;
  pcl::TargetPrimitive p;
  EXPECT_FALSE (fitting.compute (p));
  EXPECT_NE (fitting.getLastError ().find ("no input"), std::string::npos);
}

TEST (TargetPrimitiveFitting, ManualPrimitiveBypassesFitting)
{
  pcl::TargetPrimitive manual;
  manual.shape = pcl::PrimitiveShape::CYLINDER;
  manual.pose = pcl::makePrimitivePose ({0.1f, 0.2f, 0.3f}, {0.f, 0.f, 1.f});
  manual.radius = 0.04f;
  manual.height = 0.1f;
  Fitting fitting; // no input needed
  fitting.setManualPrimitive (manual);
  pcl::TargetPrimitive p;
  ASSERT_TRUE (fitting.compute (p));
  EXPECT_TRUE (p.manual);
  EXPECT_TRUE (p.pose.isApprox (manual.pose));
  EXPECT_EQ (p.radius, 0.04f);

  manual.pose.linear () *= 2.f; // a scaling is not a pose
  fitting.setManualPrimitive (manual);
  EXPECT_FALSE (fitting.compute (p));
  EXPECT_NE (fitting.getLastError ().find ("rigid"), std::string::npos);
  manual.pose = Eigen::Isometry3f::Identity ();
  manual.radius = -1.f;
  fitting.setManualPrimitive (manual);
  EXPECT_FALSE (fitting.compute (p));
}

TEST (TargetPrimitiveFitting, ClassNamesSuggestAShape)
{
  pcl::PrimitiveShape s;
  ASSERT_TRUE (pcl::shapeForClass ("Can", s));
  EXPECT_EQ (s, pcl::PrimitiveShape::CYLINDER);
  ASSERT_TRUE (pcl::shapeForClass ("ball", s));
  EXPECT_EQ (s, pcl::PrimitiveShape::SPHERE);
  EXPECT_FALSE (pcl::shapeForClass ("box", s));
}

TEST (TargetPrimitiveFitting, WorksOnLabelledPointTypes)
{
  const auto xyz
    = cylinderView ({0.f, 0.f, 0.05f}, Eigen::Vector3f::UnitZ (), 0.03f, 0.1f, {0.6f, 0.f, 0.3f}, 0.001f, 9);
  pcl::PointCloud<pcl::PointXYZRGBL>::Ptr cloud (new pcl::PointCloud<pcl::PointXYZRGBL>);
  pcl::Indices indices;
  for (const auto& p : xyz)
  {
    pcl::PointXYZRGBL q;
    q.x = p.x;
    q.y = p.y;
    q.z = p.z;
    q.label = 3;
    indices.push_back (static_cast<int> (cloud->size ()));
    cloud->push_back (q);
    q.x += 1.f; // a second object, excluded by the indices
    cloud->push_back (q);
  }
  pcl::TargetPrimitiveFitting<pcl::PointXYZRGBL> fitting;
  fitting.setInputCloud (cloud);
  fitting.setIndices (std::make_shared<pcl::Indices> (indices));
  pcl::TargetPrimitive p;
  ASSERT_TRUE (fitting.compute (p)) << fitting.getLastError ();
  EXPECT_NEAR (p.radius, 0.03f, kVoxel);
  EXPECT_LT (std::abs (p.center ().x ()), kVoxel);
}

// A flashlight-like cylinder (r 12 mm, 9 cm) lying on the plane z = 0, seen from above, of
// which only what rises more than 16 mm above the plane is left (the rest fell into the
// support plane's band): a flat strip of the top that a free circle fit cannot size. On the
// support it rests: radius half the height above the plane, axis that radius above it.
TEST (TargetPrimitiveFitting, LyingCylinderRestsOnTheSupportPlane)
{
  const float r = 0.012f, h = 0.09f;
  const Eigen::Vector3f axis = Eigen::Vector3f (0.3f, 1.f, 0.f).normalized ();
  const Eigen::Vector3f center (0.5f, 0.2f, r);
  pcl::PointCloud<pcl::PointXYZ> strip;
  for (const auto& p :
       cylinderView (center, axis, r, h, center + Eigen::Vector3f (0.05f, 0.f, 0.7f), 0.0025f, 7, 0.002f))
    if (p.z > 0.017f)
      strip.push_back (p);
  ASSERT_GT (strip.size (), 100u);
  Fitting fitting;
  fitting.setInputCloud (strip.makeShared ());
  fitting.setAxisSource (Fitting::AxisSource::AUTOMATIC);
  fitting.setShape (Fitting::ShapeChoice::CYLINDER);
  fitting.setSupportPlane (Eigen::Vector4f (0.f, 0.f, 2.f, 0.f)); // z = 0, any normal length
  pcl::TargetPrimitive p;
  ASSERT_TRUE (fitting.compute (p)) << fitting.getLastError ();
  // The top of the strip is r + r = 24 mm up (its 98th percentile higher by about 2 sigma):
  // radius within 3 mm, the centre within 3 mm across the axis (the strip's middle), the axis
  // within 5°.
  EXPECT_NEAR (p.radius, r, 0.003f);
  EXPECT_GT (std::abs (p.axis ().dot (axis)), std::cos (5.f * M_PI / 180.f));
  const Eigen::Vector3f off = p.center () - center;
  EXPECT_LT ((off - off.dot (axis) * axis).norm (), 0.003f);
  // Without the plane the same strip gives a worse circle (measured: 15.8 mm against 13.9 mm
  // resting; on the real bin's flatter strip 234 mm).
  fitting.clearSupportPlane ();
  pcl::TargetPrimitive free_fit;
  if (fitting.compute (free_fit))
    EXPECT_GT (std::abs (free_fit.radius - r), std::abs (p.radius - r));
  std::printf ("resting fit r %.4f; free fit r %.4f\n", p.radius, free_fit.radius);
}

// A standing can on the plane keeps its fit when a support plane is given: the plane only
// extends it down (its foot hidden) and never lays it down.
TEST (TargetPrimitiveFitting, StandingCylinderStaysStandingOnTheSupportPlane)
{
  const float r = 0.033f, h = 0.12f;
  const Eigen::Vector3f center (0.1f, -0.2f, 0.5f * h);
  pcl::PointCloud<pcl::PointXYZ> upper;
  for (const auto& p : cylinderView (center, Eigen::Vector3f::UnitZ (), r, h,
                                     center + Eigen::Vector3f (0.6f, 0.f, 0.4f), 0.001f, 8))
    if (p.z > 0.03f) // the foot hidden by a neighbour
      upper.push_back (p);
  Fitting fitting;
  fitting.setInputCloud (upper.makeShared ());
  fitting.setAxisSource (Fitting::AxisSource::AUTOMATIC);
  fitting.setShape (Fitting::ShapeChoice::CYLINDER);
  fitting.setSupportPlane (Eigen::Vector4f (0.f, 0.f, 1.f, 0.f));
  pcl::TargetPrimitive p;
  ASSERT_TRUE (fitting.compute (p)) << fitting.getLastError ();
  EXPECT_GT (p.axis ().z (), std::cos (2.f * M_PI / 180.f));
  EXPECT_NEAR (p.radius, r, kVoxel);
  EXPECT_NEAR (p.height, h, 2.f * kVoxel);
  EXPECT_LT ((p.center () - center).norm (), 2.f * kVoxel);
}

namespace
{

/** Points of a lathed object standing on z = 0 about the vertical axis through \a foot: the
 * profile \a profile ((radius, height) pairs, bottom to top) swept around the axis at
 * ~\a spacing, the faces seen from \a camera, with Gaussian noise \a sigma along the normal. */
pcl::PointCloud<pcl::PointXYZ>
latheView (const std::vector<Eigen::Vector2f>& profile, const Eigen::Vector3f& foot,
           const Eigen::Vector3f& camera, float sigma, unsigned seed, float spacing = 0.003f)
{
  std::mt19937 rng (seed);
  std::normal_distribution<float> noise (0.f, sigma);
  pcl::PointCloud<pcl::PointXYZ> cloud;
  for (std::size_t k = 1; k < profile.size (); ++k)
  {
    const Eigen::Vector2f a = profile[k - 1], b = profile[k];
    const Eigen::Vector2f along = b - a;
    const Eigen::Vector2f normal = Eigen::Vector2f (along.y (), -along.x ()).normalized (); // outwards
    const int ns = std::max (1, static_cast<int> (along.norm () / spacing));
    for (int j = 0; j <= ns; ++j)
    {
      const Eigen::Vector2f q = a + along * (static_cast<float> (j) / ns);
      const int na = std::max (1, static_cast<int> (2.f * M_PI * q.x () / spacing));
      for (int i = 0; i < na; ++i)
      {
        const float phi = 2.f * M_PI * i / na;
        const Eigen::Vector3f radial (std::cos (phi), std::sin (phi), 0.f);
        const Eigen::Vector3f p = foot + q.x () * radial + q.y () * Eigen::Vector3f::UnitZ ();
        const Eigen::Vector3f n = normal.x () * radial + normal.y () * Eigen::Vector3f::UnitZ ();
        if (n.dot (camera - p) <= 0.f)
          continue;
        const Eigen::Vector3f noisy = p + noise (rng) * n;
        cloud.push_back (pcl::PointXYZ (noisy.x (), noisy.y (), noisy.z ()));
      }
    }
  }
  return cloud;
}

/** The simulator's bottle profile: body of radius \a r up to 62 % of \a h, shoulder, a neck of
 * 12 mm radius from 80 to 93 %, a 13.5 mm cap to the top. */
std::vector<Eigen::Vector2f>
bottleProfile (float r, float h)
{
  return {{0.f, 0.f},
          {r, 0.f},
          {r, 0.62f * h},
          {0.75f * r, 0.72f * h},
          {0.012f, 0.80f * h},
          {0.012f, 0.93f * h},
          {0.0135f, 0.93f * h},
          {0.0135f, h},
          {0.f, h}};
}

/** The cylinder fitted to \a cloud with the support plane z = 0 (or none), as the pipeline fits it. */
pcl::TargetPrimitive
fitOnSupport (const pcl::PointCloud<pcl::PointXYZ>& cloud, bool with_support)
{
  Fitting fitting;
  fitting.setInputCloud (cloud.makeShared ());
  fitting.setAxisSource (Fitting::AxisSource::AUTOMATIC);
  fitting.setShape (Fitting::ShapeChoice::CYLINDER);
  if (with_support)
    fitting.setSupportPlane (Eigen::Vector4f (0.f, 0.f, 1.f, 0.f));
  pcl::TargetPrimitive p;
  EXPECT_TRUE (fitting.compute (p)) << fitting.getLastError ();
  return p;
}

} // namespace

// A bottle standing on the plane z = 0, seen from one side and above with its foot hidden
// (below 2 cm): the body's mantle ends at the shoulder, but with the support plane the
// cylinder spans from the plane to the cap's top, the object's extent above its support.
TEST (TargetPrimitiveFitting, StandingBottleSpansFromTheSupportToItsTop)
{
  for (unsigned seed = 1; seed <= 4; ++seed)
  {
    std::mt19937 rng (seed);
    std::uniform_real_distribution<float> radius (0.03f, 0.036f), height (0.2f, 0.25f),
      angle (0.f, 2.f * M_PI);
    const float r = radius (rng), h = height (rng), a = angle (rng);
    const Eigen::Vector3f foot (0.2f, 0.1f, 0.f);
    const Eigen::Vector3f camera = foot + Eigen::Vector3f (0.6f * std::cos (a), 0.6f * std::sin (a), 0.5f);
    pcl::PointCloud<pcl::PointXYZ> seen;
    for (const auto& p : latheView (bottleProfile (r, h), foot, camera, 0.001f, seed))
      if (p.z > 0.02f)
        seen.push_back (p);
    SCOPED_TRACE ("seed " + std::to_string (seed) + " r " + std::to_string (r) + " h " + std::to_string (h));
    const pcl::TargetPrimitive p = fitOnSupport (seen, true);
    EXPECT_EQ (p.shape, pcl::PrimitiveShape::CYLINDER);
    EXPECT_GT (p.axis ().z (), std::cos (2.f * M_PI / 180.f));
    EXPECT_NEAR (p.radius, r, kVoxel);
    // Foot on the plane within 2 mm (where the axis meets it); top within one fine voxel of the
    // cap's (the highest 1 % of the points above the body, about 1σ of the cap's noise, are
    // dropped, and the cap's edge ring is 3 mm apart).
    const float bottom = p.center ().z () - 0.5f * p.height, top = p.center ().z () + 0.5f * p.height;
    EXPECT_NEAR (bottom, 0.f, 0.002f);
    EXPECT_NEAR (top, h, kVoxel);
    EXPECT_LT ((p.center ().head<2> () - foot.head<2> ()).norm (), kVoxel);
    // Without the plane the height is the body's mantle as seen (from 2 cm up to the shoulder
    // at 62–72 % of the height), as before.
    const pcl::TargetPrimitive free_fit = fitOnSupport (seen, false);
    EXPECT_LT (free_fit.height, 0.75f * h);
    std::printf ("seed %u: h %.4f; on the support h %.4f (bottom %+.4f, top %+.4f); without %.4f\n", seed, h,
                 p.height, bottom, top - h, free_fit.height);
  }
}

// The top comes only from the points the cylinder contains, connected to the body: a taller
// neighbour's points beside the bottle in the same segment, a stray fragment above it and a few
// outliers just over the cap leave it at the bottle's top.
TEST (TargetPrimitiveFitting, StandingTopIgnoresNeighboursFragmentsAndOutliers)
{
  const float r = 0.033f, h = 0.22f;
  const Eigen::Vector3f foot (0.f, 0.f, 0.f), camera (0.6f, -0.2f, 0.5f);
  pcl::PointCloud<pcl::PointXYZ> cloud = latheView (bottleProfile (r, h), foot, camera, 0.001f, 3);
  const std::size_t bottle_points = cloud.size ();
  // A strip of a neighbour 0.35 m tall standing 1 cm from the bottle (beyond the inlier
  // distance), wrongly in the segment: 10 % of the points.
  for (float z = 0.f; z <= 0.35f; z += 0.006f)
    for (float y = -0.01f; y <= 0.01f; y += 0.005f)
      cloud.push_back (pcl::PointXYZ (r + 0.01f, y, z));
  // A fragment 4 cm above the cap (beyond the 2 cm gap a surface may have).
  for (float x = -0.01f; x <= 0.01f; x += 0.003f)
    for (float y = -0.01f; y <= 0.01f; y += 0.003f)
      cloud.push_back (pcl::PointXYZ (x, y, h + 0.04f));
  // Three outliers 1 cm above the cap.
  for (int i = 0; i < 3; ++i)
    cloud.push_back (pcl::PointXYZ (0.003f * i, 0.f, h + 0.01f));
  ASSERT_GT (cloud.size (), bottle_points + 300);
  const pcl::TargetPrimitive p = fitOnSupport (cloud, true);
  EXPECT_NEAR (p.radius, r, kVoxel);
  EXPECT_NEAR (p.center ().z () - 0.5f * p.height, 0.f, 0.002f);
  EXPECT_NEAR (p.center ().z () + 0.5f * p.height, h, kVoxel);
}

// A support plane given with its normal pointing down (away from the object) is the same plane.
TEST (TargetPrimitiveFitting, SupportNormalSignDoesNotMatter)
{
  const float r = 0.033f, h = 0.22f;
  pcl::PointCloud<pcl::PointXYZ> seen;
  for (const auto& p :
       latheView (bottleProfile (r, h), Eigen::Vector3f::Zero (), {0.6f, 0.f, 0.5f}, 0.001f, 4))
    if (p.z > 0.03f)
      seen.push_back (p);
  Fitting fitting;
  fitting.setInputCloud (seen.makeShared ());
  fitting.setShape (Fitting::ShapeChoice::CYLINDER);
  fitting.setSupportPlane (Eigen::Vector4f (0.f, 0.f, 1.f, 0.f));
  pcl::TargetPrimitive up, down;
  ASSERT_TRUE (fitting.compute (up)) << fitting.getLastError ();
  fitting.setSupportPlane (Eigen::Vector4f (0.f, 0.f, -1.f, 0.f));
  ASSERT_TRUE (fitting.compute (down)) << fitting.getLastError ();
  EXPECT_NEAR (up.center ().z () - 0.5f * up.height, 0.f, 0.002f);
  EXPECT_NEAR (up.height, h, kVoxel);
  EXPECT_NEAR (down.height, up.height, 1e-6f);
  EXPECT_LT ((down.center () - up.center ()).norm (), 1e-6f);
}
