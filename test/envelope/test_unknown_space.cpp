// Unknown space of point clouds (the viewpoint), the conservative unknown-space default, the
// target's hidden side, target surface points and the no-envelope diagnosis, on a synthetic
// organized cloud rendered from a camera: a cylinder on a table with an obstacle hidden behind
// it. The checks use the test oracle (test/support/gripper_oracle.h) against the TRUE scene,
// which includes the hidden obstacle the cloud never saw.
#include <pcl_grasp_envelope/envelope/grasp_envelope_estimation.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_set.h>
#include <pcl_grasp_envelope/envelope/point_cloud_occupancy_source.h>

#include <pcl/point_types.h>

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <map>

#include "support/gripper_oracle.h"

namespace
{

constexpr std::uint32_t kTable = 1, kTarget = 2, kHidden = 3;
constexpr float kRadius = 0.035f;    // target cylinder radius
constexpr float kHalfHeight = 0.07f; // target half height (axis along −y, camera y points down)
const Eigen::Vector3f kCentre (0.f, 0.f, 0.6f);
constexpr float kTableY = 0.07f; // table plane y = kTableY (the cylinder stands on it)
// The hidden obstacle: a box just behind the target, inside its shadow.
const Eigen::Vector3f kBoxCentre (0.f, 0.03f, 0.68f), kBoxHalf (0.015f, 0.04f, 0.01f);

// First hit of the ray t·d (t > 0) with the scene; label 0 when nothing is hit.
float
castRay (const Eigen::Vector3f& d, std::uint32_t& label)
{
  float best = std::numeric_limits<float>::infinity ();
  label = 0;
  // cylinder side: x² + (z − cz)² = r², |y| ≤ h
  {
    const float a = d.x () * d.x () + d.z () * d.z ();
    const float b = -2.f * d.z () * kCentre.z ();
    const float c = kCentre.z () * kCentre.z () - kRadius * kRadius;
    const float disc = b * b - 4.f * a * c;
    if (disc >= 0.f)
      for (const float t : {(-b - std::sqrt (disc)) / (2.f * a), (-b + std::sqrt (disc)) / (2.f * a)})
        if (t > 0.f && std::abs (t * d.y ()) <= kHalfHeight && t < best)
        {
          best = t;
          label = kTarget;
          break;
        }
  }
  // table plane y = kTableY, |x| ≤ 0.5, z ∈ [0.3, 1.2]
  if (d.y () > 1e-6f)
  {
    const float t = kTableY / d.y ();
    const Eigen::Vector3f p = t * d;
    if (t < best && std::abs (p.x ()) <= 0.5f && p.z () >= 0.3f && p.z () <= 1.2f)
    {
      best = t;
      label = kTable;
    }
  }
  // the box (slab test)
  {
    float t0 = 0.f, t1 = std::numeric_limits<float>::infinity ();
    for (int i = 0; i < 3; ++i)
    {
      const float lo = kBoxCentre[i] - kBoxHalf[i], hi = kBoxCentre[i] + kBoxHalf[i];
      if (std::abs (d[i]) < 1e-9f)
      {
        if (0.f < lo || 0.f > hi)
          t0 = std::numeric_limits<float>::infinity ();
        continue;
      }
      float a = lo / d[i], b = hi / d[i];
      if (a > b)
        std::swap (a, b);
      t0 = std::max (t0, a);
      t1 = std::min (t1, b);
    }
    if (t0 <= t1 && t0 > 0.f && t0 < best)
    {
      best = t0;
      label = kHidden;
    }
  }
  return best;
}

struct Scene
{
  pcl::PointCloud<pcl::PointXYZL>::Ptr cloud; // organized, camera frame = map frame
  std::vector<Eigen::Vector3f> truth;         // every surface point, hidden box included
  std::vector<std::uint8_t> truth_target;
  std::vector<Eigen::Vector3f> observed; // the cloud's finite points (a prefix of truth)
  std::size_t hidden_pixels = 0;         // pixels that see the box (must be 0)
};

const Scene&
scene ()
{
  static const Scene s = []
  {
    Scene out;
    out.cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZL>> ();
    const int w = 320, h = 240;
    const float f = 300.f;
    out.cloud->resize (static_cast<std::size_t> (w) * h);
    out.cloud->width = w;
    out.cloud->height = h;
    out.cloud->is_dense = false;
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u)
      {
        const Eigen::Vector3f d ((u - 0.5f * w) / f, (v - 0.5f * h) / f, 1.f);
        std::uint32_t label;
        const float t = castRay (d, label);
        pcl::PointXYZL& p = (*out.cloud)[static_cast<std::size_t> (v) * w + u];
        p.label = label;
        if (label == 0)
          p.x = p.y = p.z = std::numeric_limits<float>::quiet_NaN ();
        else
          p.getVector3fMap () = t * d;
        out.hidden_pixels += label == kHidden ? 1 : 0;
      }
    for (const auto& p : *out.cloud)
      if (p.label != 0)
      {
        out.truth.push_back (p.getVector3fMap ());
        out.truth_target.push_back (p.label == kTarget);
      }
    out.observed = out.truth;
    // The hidden box's surface, 2 mm apart.
    for (float x = -kBoxHalf.x (); x <= kBoxHalf.x () + 1e-6f; x += 0.002f)
      for (float y = -kBoxHalf.y (); y <= kBoxHalf.y () + 1e-6f; y += 0.002f)
        for (float z = -kBoxHalf.z (); z <= kBoxHalf.z () + 1e-6f; z += 0.002f)
        {
          out.truth.push_back (kBoxCentre + Eigen::Vector3f (x, y, z));
          out.truth_target.push_back (0);
        }
    return out;
  }();
  return s;
}

Eigen::Isometry3f
targetPose ()
{
  // z (the primitive's axis) up = −y of the camera; x = camera x; y = z × x.
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity ();
  const Eigen::Vector3f z (0.f, -1.f, 0.f), x (1.f, 0.f, 0.f);
  pose.linear ().col (0) = x;
  pose.linear ().col (1) = z.cross (x);
  pose.linear ().col (2) = z;
  pose.translation () = kCentre;
  return pose;
}

pcl::CollisionMap::ConstPtr
cylinderMap (float res)
{
  static std::map<float, pcl::CollisionMap::ConstPtr> cache;
  auto& m = cache[res];
  if (!m)
  {
    pcl::CollisionMapPrecompute pre;
    pre.setGripper (pcl::GripperModel::velvetFingers ());
    pre.setPrimitive (pcl::GraspEnvelopePrimitive::cylinder ()); // the paper's 15 × 100 × 7
    pre.setResolution (res);
    auto map = std::make_shared<pcl::CollisionMap> ();
    EXPECT_TRUE (pre.compute (*map)) << pre.getLastError ();
    m = map;
  }
  return m;
}

struct OracleCount
{
  std::size_t valid = 0;
  std::size_t colliding = 0;    // palm or fingers (mid opening) hold a true scene point
  std::size_t hidden_hits = 0;  // ... a point of the hidden box
  std::size_t hidden_first = 0; // closing, the fingers meet the hidden box before the target
  std::size_t no_contact = 0;   // closing, the fingers meet no observed target point first
};

OracleCount
checkAll (const pcl::GraspEnvelopePrimitive& prim, const std::vector<pcl::GraspSampleState>& states)
{
  const Scene& s = scene ();
  const auto g = pcl_ge_test::OracleGripper::fromJsonText (pcl::GripperModel::velvetFingers ().toJson (-1));
  OracleCount c;
  for (std::size_t n = 0; n < states.size (); ++n)
  {
    if (!states[n].valid ())
      continue;
    ++c.valid;
    const Eigen::Isometry3f pose = prim.getPose () * prim.samplePose (n);
    const auto v = pcl_ge_test::checkPosture (g, pose, states[n].q_min, states[n].q_max, s.truth,
                                              s.truth_target, 0.001f);
    c.colliding += v.collisionFree () ? 0 : 1;
    c.hidden_first += v.met_obstacle_first ? 1 : 0;
    // contact against what the sensor saw (the truth without the hidden box)
    const auto seen = pcl_ge_test::checkPosture (g, pose, states[n].q_min, states[n].q_max, s.observed,
                                                 s.truth_target, 0.001f);
    c.no_contact += seen.contact ? 0 : 1;
    // hits of the hidden box alone
    const Eigen::Isometry3f to_gripper = pose.inverse ();
    const float q_mid = 0.5f * (states[n].q_min + states[n].q_max);
    bool hit = false;
    for (std::size_t i = 0; i < s.truth.size () && !hit; ++i)
    {
      const Eigen::Vector3f p = s.truth[i];
      if (s.truth_target[i] || !((p - kBoxCentre).cwiseAbs ().array () <= kBoxHalf.array () + 1e-4f).all ())
        continue;
      const Eigen::Vector3f q = to_gripper * p;
      hit = pcl_ge_test::palmHolds (g, q) || pcl_ge_test::fingersHold (g, q_mid, q);
    }
    c.hidden_hits += hit ? 1 : 0;
  }
  return c;
}

pcl::GraspEnvelopePrimitive
posedPrimitive (const pcl::CollisionMap& map)
{
  pcl::GraspEnvelopePrimitive prim = map.getPrimitive ();
  prim.setPose (targetPose ());
  return prim;
}

} // namespace

TEST (UnknownSpace, TheObstacleIsReallyHidden)
{
  EXPECT_EQ (scene ().hidden_pixels, 0u) << "the box must be occluded by the target in the rendered view";
  std::size_t target = 0;
  for (const auto& p : *scene ().cloud)
    target += p.label == kTarget;
  EXPECT_GT (target, 500u);
}

TEST (UnknownSpace, CellsBehindTheObservedSurfaceAreUnknown)
{
  const Scene& s = scene ();
  pcl::PointCloudOccupancySource<pcl::PointXYZL> source;
  source.setInputCloud (s.cloud);
  source.setTargetLabel (kTarget);
  ASSERT_TRUE (source.prepare (0.01f)) << source.getLastError ();
  Eigen::Vector3f origin;
  Eigen::Quaternionf orientation;
  ASSERT_TRUE (source.getViewpoint (origin, orientation)) << "an organized cloud: the camera at the origin";
  EXPECT_TRUE (origin.isZero ());
  // Geometry decides: the box centre lies behind the target, the space between camera and
  // target is free, the table's underside is unknown, a point above the table beside the target
  // and in front of everything is free.
  EXPECT_EQ (source.labelAt (kBoxCentre, 0.01f), pcl::CellLabel::UNKNOWN);
  EXPECT_EQ (source.labelAt (Eigen::Vector3f (0.f, 0.f, 0.4f), 0.01f), pcl::CellLabel::FREE);
  EXPECT_EQ (source.labelAt (Eigen::Vector3f (0.f, kTableY + 0.05f, 0.6f), 0.01f), pcl::CellLabel::UNKNOWN);
  EXPECT_EQ (source.labelAt (Eigen::Vector3f (0.15f, 0.f, 0.6f), 0.01f), pcl::CellLabel::FREE);
  std::vector<pcl::OccupancyCell> cells;
  const Eigen::AlignedBox3f region (Eigen::Vector3f (-0.2f, -0.15f, 0.4f),
                                    Eigen::Vector3f (0.2f, 0.1f, 0.9f));
  ASSERT_TRUE (source.getCells (region, 0.01f, true, cells));
  std::size_t unknown = 0;
  for (const auto& c : cells)
    unknown += c.label == pcl::CellLabel::UNKNOWN;
  EXPECT_GT (unknown, 100u);
  cells.clear ();
  ASSERT_TRUE (source.getCells (region, 0.01f, false, cells));
  for (const auto& c : cells)
    EXPECT_NE (c.label, pcl::CellLabel::UNKNOWN);
  // The target's surface points, for contact.
  std::vector<Eigen::Vector3f> surface;
  source.getTargetSurfacePoints (region, surface);
  EXPECT_EQ (surface.size (), source.getTargetPointCount ());
  // Cells inside the cylinder (behind its visible front) are in the target's own shadow.
  std::vector<std::uint8_t> shadow;
  source.getTargetShadow (
    {Eigen::Vector3i (0, 0, 62), Eigen::Vector3i (0, 4, 68), Eigen::Vector3i (15, 0, 60)}, 0.01f, shadow);
  ASSERT_EQ (shadow.size (), 3u);
  EXPECT_EQ (shadow[0], 1) << "behind the target's front surface";
  EXPECT_EQ (shadow[2], 0) << "beside the target, in front of the table";
}

TEST (UnknownSpace, HiddenObstacleBlocksWithTheConservativeRuleOnly)
{
  const auto map = cylinderMap (0.01f);
  const pcl::GraspEnvelopePrimitive prim = posedPrimitive (*map);
  auto run = [&] (bool conservative, bool with_shape, pcl::GraspEnvelopeDiagnosis* diag)
  {
    pcl::GraspEnvelopeEstimation<pcl::PointXYZL> est;
    est.setInputCloud (scene ().cloud);
    est.setTargetLabel (kTarget);
    est.setPrimitive (prim);
    est.setCollisionMap (map);
    if (!conservative)
      est.setUnknownPolicy (false, false);
    if (with_shape)
      est.setTargetShape (pcl::PrimitiveShape::CYLINDER, targetPose (), kRadius, 2.f * kHalfHeight);
    std::vector<pcl::GraspEnvelope> envs;
    EXPECT_TRUE (est.compute (envs)) << est.getLastError ();
    if (diag)
      *diag = est.getDiagnosis ();
    return est.getSampleStates ();
  };
  // Optimistic: the cloud's free-looking space behind the target hides the box; some valid
  // samples put a finger or the palm into it (this is what the conservative rule prevents).
  const OracleCount optimistic = checkAll (prim, run (false, false, nullptr));
  ASSERT_GT (optimistic.valid, 0u);
  EXPECT_GT (optimistic.hidden_hits + optimistic.hidden_first, 0u)
    << "the scene must tempt the optimistic rule, or the test proves little";
  EXPECT_EQ (optimistic.no_contact, 0u) << "contact is exact whatever the unknown rule";

  // Conservative (the default), with the target's fitted solid standing for its hidden side.
  pcl::GraspEnvelopeDiagnosis d;
  const OracleCount safe = checkAll (prim, run (true, true, &d));
  EXPECT_GT (safe.valid, 0u) << "the visible side of the cylinder must still be graspable: " << d.summary ();
  EXPECT_EQ (safe.hidden_hits, 0u);
  EXPECT_EQ (safe.hidden_first, 0u);
  EXPECT_EQ (safe.colliding, 0u);
  EXPECT_EQ (safe.no_contact, 0u);
  EXPECT_LT (safe.valid, optimistic.valid);
  // The diagnosis names unknown space and where it is: behind the target, seen from the camera.
  ASSERT_TRUE (d.available);
  EXPECT_GT (d.unknown_cells, 0u);
  EXPECT_GT (d.palm_unknown + d.fingers_blocked_by_unknown, 0u) << d.summary ();
  ASSERT_GT (d.blocking_unknown_cells, 0u) << d.summary ();
  EXPECT_GT (d.blocking_unknown_centroid.z (), kCentre.z ())
    << "blocking unknown space lies behind the target";
  EXPECT_LE (d.blocking_unknown_centres.size (), pcl::GraspEnvelopeDiagnosis::kMaxListedCells);
  EXPECT_TRUE (d.blocking_unknown_bounds.contains (d.blocking_unknown_centroid));

  // Without the target's shape its hidden side stays unknown: never more valid samples.
  const OracleCount no_shape = checkAll (prim, run (true, false, nullptr));
  EXPECT_LE (no_shape.valid, safe.valid);
  EXPECT_EQ (no_shape.hidden_hits, 0u);
  EXPECT_EQ (no_shape.hidden_first, 0u);
}

TEST (UnknownSpace, UnorganizedCloudWithoutViewpointWarnsAndCountsAsFree)
{
  const auto map = cylinderMap (0.01f);
  const pcl::GraspEnvelopePrimitive prim = posedPrimitive (*map);
  auto flat = std::make_shared<pcl::PointCloud<pcl::PointXYZL>> ();
  for (const auto& p : *scene ().cloud)
    if (std::isfinite (p.x))
      flat->push_back (p); // width = size, height = 1, default sensor pose
  ASSERT_EQ (flat->height, 1u);
  auto states = [&] (bool viewpoint, bool conservative, std::size_t& unknown, std::string* log)
  {
    pcl::GraspEnvelopeEstimation<pcl::PointXYZL> est;
    est.setInputCloud (flat);
    est.setTargetLabel (kTarget);
    est.setPrimitive (prim);
    est.setCollisionMap (map);
    est.setUnknownPolicy (conservative, conservative);
    if (viewpoint)
      est.setViewpoint (Eigen::Vector3f::Zero ());
    std::vector<pcl::GraspEnvelope> envs;
    if (log)
      ::testing::internal::CaptureStderr ();
    EXPECT_TRUE (est.compute (envs)) << est.getLastError ();
    if (log)
      *log = ::testing::internal::GetCapturedStderr ();
    unknown = est.getDiagnosis ().unknown_cells;
    return est.getSampleStates ();
  };
  std::size_t unknown = 0, unknown_free = 0, unknown_vp = 0;
  std::string log;
  const auto warned = states (false, true, unknown, &log);
  EXPECT_NE (log.find ("no viewpoint"), std::string::npos) << "expected a PCL_WARN, got: " << log;
  EXPECT_EQ (unknown, 0u);
  const auto optimistic = states (false, false, unknown_free, nullptr);
  ASSERT_EQ (warned.size (), optimistic.size ());
  for (std::size_t n = 0; n < warned.size (); ++n)
    ASSERT_EQ (warned[n].valid (), optimistic[n].valid ())
      << "treated as today: everything without points is free";
  // The same points with the viewpoint given: unknown space is back.
  const auto with_view = states (true, true, unknown_vp, nullptr);
  EXPECT_GT (unknown_vp, 0u);
  std::size_t valid_warned = 0, valid_view = 0;
  for (std::size_t n = 0; n < warned.size (); ++n)
  {
    valid_warned += warned[n].valid ();
    valid_view += with_view[n].valid ();
  }
  EXPECT_LT (valid_view, valid_warned);
}

TEST (UnknownSpace, DiagnosisSurvivesTheEnvelopeJson)
{
  const auto map = cylinderMap (0.01f);
  pcl::GraspEnvelopeEstimation<pcl::PointXYZL> est;
  est.setInputCloud (scene ().cloud);
  est.setTargetLabel (kTarget);
  est.setPrimitive (posedPrimitive (*map));
  est.setCollisionMap (map);
  est.setTargetShape (pcl::PrimitiveShape::CYLINDER, targetPose (), kRadius, 2.f * kHalfHeight);
  std::vector<pcl::GraspEnvelope> envs;
  ASSERT_TRUE (est.compute (envs)) << est.getLastError ();
  pcl::GraspEnvelopeSet set;
  set.primitive = est.getPrimitive ();
  set.gripper = map->getGripper ();
  set.map_resolution = map->getResolution ();
  set.envelopes = envs;
  set.diagnosis = est.getDiagnosis ();
  pcl::GraspEnvelopeSet back;
  ASSERT_TRUE (back.fromJson (set.toJson ())) << back.getLastError ();
  const pcl::GraspEnvelopeDiagnosis& a = set.diagnosis;
  const pcl::GraspEnvelopeDiagnosis& b = back.diagnosis;
  ASSERT_TRUE (b.available);
  EXPECT_EQ (b.samples, a.samples);
  EXPECT_EQ (b.valid, a.valid);
  EXPECT_EQ (b.no_target_contact, a.no_target_contact);
  EXPECT_EQ (b.palm_occupied, a.palm_occupied);
  EXPECT_EQ (b.palm_unknown, a.palm_unknown);
  EXPECT_EQ (b.fingers_blocked, a.fingers_blocked);
  EXPECT_EQ (b.fingers_blocked_by_unknown, a.fingers_blocked_by_unknown);
  EXPECT_EQ (b.blocking_unknown_cells, a.blocking_unknown_cells);
  EXPECT_EQ (b.blocking_unknown_centres.size (), a.blocking_unknown_centres.size ());
  EXPECT_TRUE (b.blocking_unknown_centroid.isApprox (a.blocking_unknown_centroid, 1e-5f));
  EXPECT_EQ (b.palm_unknown_occupied, a.palm_unknown_occupied);
  // A document without "diagnosis" still reads (older writers), with no diagnosis.
  pcl::GraspEnvelopeSet plain = set;
  plain.diagnosis = pcl::GraspEnvelopeDiagnosis ();
  pcl::GraspEnvelopeSet read_plain;
  ASSERT_TRUE (read_plain.fromJson (plain.toJson ())) << read_plain.getLastError ();
  EXPECT_FALSE (read_plain.diagnosis.available);
  // A malformed diagnosis is named.
  std::string text = set.toJson (-1);
  const std::size_t at = text.find ("\"palm_occupied\":");
  ASSERT_NE (at, std::string::npos);
  text.insert (at + std::string ("\"palm_occupied\":").size (), "-");
  pcl::GraspEnvelopeSet bad;
  EXPECT_FALSE (bad.fromJson (text));
  EXPECT_NE (bad.getLastError ().find ("diagnosis.removed.palm_occupied"), std::string::npos)
    << bad.getLastError ();
}
