// Approach checking: with setCheckApproach() a posture is valid only when the palm and the
// fingers, at the pre-grasp opening, swept back along −z by the map's stand-off meet no scene
// point. Checked against a brute-force reference written here from the documented gripper
// model (exact segment-against-box tests of the swept solids, openings sampled densely):
// a kept posture's approach is free (exact solids), every posture whose approach is blocked
// at every opening of its interval is removed, and every removed posture's approach is blocked
// within the map's conservative margin. Also the collision-map file round trip with approach
// footprints.
#include <pcl_grasp_envelope/envelope/grasp_envelope_estimation.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>

#include "support/cluttered_scene.h"
#include "support/gripper_oracle.h"

namespace
{

constexpr float kStandoff = 0.1f;
constexpr float kResolution = 0.01f;

pcl::GraspEnvelopePrimitive
grid ()
{
  return pcl::GraspEnvelopePrimitive::cylinder (0.1f, 0.3f, 5, 40, -0.1f, 0.1f, 4);
}

const pcl::CollisionMap::ConstPtr&
approachMap ()
{
  static const pcl::CollisionMap::ConstPtr map = []
  {
    pcl::CollisionMapPrecompute pre;
    pre.setGripper (pcl::GripperModel::velvetFingers ());
    pre.setPrimitive (grid ());
    pre.setResolution (kResolution);
    pre.setApproachStandoff (kStandoff);
    auto m = std::make_shared<pcl::CollisionMap> ();
    EXPECT_TRUE (pre.compute (*m)) << pre.getLastError ();
    return m;
  }();
  return map;
}

// An oriented box of the documented model, gripper frame.
struct Box
{
  Eigen::Vector3f centre;
  Eigen::Matrix3f axes; // columns
  Eigen::Vector3f half;
};

Box
palmBox (const pcl_ge_test::OracleGripper& g)
{
  return {g.palm_center, Eigen::Matrix3f::Identity (), 0.5f * g.palm_size};
}

Box
fingerBox (const pcl_ge_test::OracleGripper& g, float q, int side)
{
  const float phi = q - std::asin (g.finger_base / g.finger_length);
  const Eigen::Vector3f u (0.f, side * std::sin (phi), std::cos (phi));
  const Eigen::Vector3f x = Eigen::Vector3f::UnitX ();
  Box b;
  b.axes.col (0) = x;
  b.axes.col (1) = u;
  b.axes.col (2) = x.cross (u);
  b.centre = Eigen::Vector3f (0.f, side * g.finger_base, 0.f) + 0.5f * g.finger_length * u;
  b.half = Eigen::Vector3f (0.5f * g.finger_width, 0.5f * g.finger_length, 0.5f * g.finger_thickness);
  return b;
}

// Does the gripper, backed off by s ∈ [0, D] along its −z, hold point p (final gripper frame) in
// box b grown by m? In the backed-off frame the point is p + s·z: a segment against the box's slabs.
bool
sweptHolds (const Box& b, const Eigen::Vector3f& p, float D, float m)
{
  float s0 = 0.f, s1 = D;
  for (int a = 0; a < 3; ++a)
  {
    const Eigen::Vector3f axis = b.axes.col (a);
    const float off = axis.dot (p - b.centre), slope = axis.z (), h = b.half[a] + m;
    if (std::abs (slope) < 1e-9f)
    {
      if (std::abs (off) > h)
        return false;
      continue;
    }
    float lo = (-h - off) / slope, hi = (h - off) / slope;
    if (lo > hi)
      std::swap (lo, hi);
    s0 = std::max (s0, lo);
    s1 = std::min (s1, hi);
    if (s0 > s1)
      return false;
  }
  return true;
}

struct Reference
{
  const pcl_ge_test::OracleGripper& g;
  std::vector<Eigen::Vector3f> near; // scene points near the posture's path, gripper frame

  Reference (const pcl_ge_test::OracleGripper& gripper, const Eigen::Isometry3f& pose,
             const std::vector<Eigen::Vector3f>& points, float grow) :
    g (gripper)
  {
    const Eigen::Isometry3f to_gripper = pose.inverse ();
    const float reach = g.finger_length + g.finger_thickness + g.finger_base + grow;
    const Eigen::Vector3f plo = g.palm_center - 0.5f * g.palm_size, phi = g.palm_center + 0.5f * g.palm_size;
    for (const auto& p : points)
    {
      const Eigen::Vector3f q = to_gripper * p;
      const bool in_x
        = std::abs (q.x ()) <= std::max (0.5f * g.finger_width, std::max (-plo.x (), phi.x ())) + grow;
      const bool in_y = std::abs (q.y ()) <= std::max (reach, std::max (-plo.y (), phi.y ())) + grow;
      const bool in_z = q.z () >= std::min (plo.z (), -g.finger_length) - kStandoff - grow && q.z () <= reach;
      if (in_x && in_y && in_z)
        near.push_back (q);
    }
  }

  bool palmBlocked (float m) const
  {
    const Box b = palmBox (g);
    for (const auto& p : near)
      if (sweptHolds (b, p, kStandoff, m))
        return true;
    return false;
  }

  bool fingersBlocked (float q, float m) const
  {
    const Box b1 = fingerBox (g, q, 1), b2 = fingerBox (g, q, -1);
    for (const auto& p : near)
      if (sweptHolds (b1, p, kStandoff, m) || sweptHolds (b2, p, kStandoff, m))
        return true;
    return false;
  }
};

// CRC-32 (IEEE, reflected, as zlib and boost::crc_32_type), bit by bit.
std::uint32_t
crc32 (const char* data, std::size_t n)
{
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < n; ++i)
  {
    c ^= static_cast<unsigned char> (data[i]);
    for (int k = 0; k < 8; ++k)
      c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
  }
  return ~c;
}

// Rewrites a map file without approach footprints as format version 1: version field 1, the
// header without the approach keys (docs/collision_map_format.md), the CRC recomputed.
std::string
asVersion1 (const std::string& v2)
{
  std::uint32_t header_len;
  std::memcpy (&header_len, v2.data () + 12, 4);
  nlohmann::ordered_json h = nlohmann::ordered_json::parse (v2.substr (16, header_len));
  for (const char* key :
       {"approach_standoff", "approach_palm_runs", "approach_finger_runs", "approach_opening_entries"})
    h.erase (key);
  const std::string header = h.dump ();
  std::string out = v2.substr (0, 8);
  const std::uint32_t version = 1, len = static_cast<std::uint32_t> (header.size ());
  out.append (reinterpret_cast<const char*> (&version), 4);
  out.append (reinterpret_cast<const char*> (&len), 4);
  out += header;
  out += v2.substr (16 + header_len, v2.size () - 16 - header_len - 4);
  const std::uint32_t crc = crc32 (out.data (), out.size ());
  out.append (reinterpret_cast<const char*> (&crc), 4);
  return out;
}

} // namespace

TEST (ApproachCheck, RemovesExactlyThePosturesWhoseApproachIsBlocked)
{
  const auto oracle
    = pcl_ge_test::OracleGripper::fromJsonText (pcl::GripperModel::velvetFingers ().toJson (-1));
  // Conservative margin of the map's approach footprints: √3·R around every bin centre, half a
  // sweep step (≤ R/2), plus the half diagonal of a scene cell (√3/2·R) to reach its points.
  const float grown = (1.5f * std::sqrt (3.f) + 0.5f) * kResolution + 1e-4f;
  std::size_t kept_total = 0, removed_total = 0, exact_blocked_total = 0;
  for (unsigned seed = 1; seed <= 4; ++seed)
  {
    SCOPED_TRACE (::testing::Message () << "seed " << seed);
    const auto scene = pcl_ge_test::makeClutteredShelf (seed, 2 + static_cast<int> (seed % 3), 0.005f, false);
    pcl::GraspEnvelopePrimitive prim = grid ();
    prim.setPose (scene.primitive_pose);
    std::vector<pcl::GraspSampleState> plain, checked;
    pcl::GraspEnvelopeEstimation<pcl::PointXYZL> est;
    est.setInputCloud (scene.cloud);
    est.setTargetLabel (pcl_ge_test::kTarget);
    est.setPrimitive (prim);
    est.setCollisionMap (approachMap ());
    est.setUnknownPolicy (false, false); // a complete synthetic scene
    ASSERT_TRUE (est.computeSampleStates (plain)) << est.getLastError ();
    est.setCheckApproach (true);
    ASSERT_TRUE (est.computeSampleStates (checked)) << est.getLastError ();
    EXPECT_TRUE (est.getDiagnosis ().approach_checked);
    std::vector<Eigen::Vector3f> points;
    for (const auto& p : *scene.cloud)
      points.push_back (p.getVector3fMap ());
    std::size_t removed = 0, kept = 0, exact_blocked = 0;
    for (std::size_t n = 0; n < plain.size (); ++n)
    {
      if (!plain[n].valid ())
      {
        EXPECT_FALSE (checked[n].valid ()) << "approach checking must not add postures";
        continue;
      }
      const Eigen::Isometry3f pose = prim.getPose () * prim.samplePose (n);
      const Reference ref (oracle, pose, points, grown);
      // blocked at every opening of the interval the final posture allows (exact solids)
      bool free_somewhere = !ref.palmBlocked (0.f);
      if (free_somewhere)
      {
        free_somewhere = false;
        for (float q = plain[n].q_min + 0.0025f; q < plain[n].q_max && !free_somewhere; q += 0.005f)
          free_somewhere = !ref.fingersBlocked (q, 0.f);
      }
      exact_blocked += free_somewhere ? 0 : 1;
      if (checked[n].valid ())
      {
        ++kept;
        EXPECT_TRUE (free_somewhere) << "sample " << n << ": kept but its approach is blocked";
        EXPECT_GE (checked[n].q_min, plain[n].q_min);
        EXPECT_LE (checked[n].q_max, plain[n].q_max);
        // the approach at the kept openings is free for the exact solids
        EXPECT_FALSE (ref.palmBlocked (0.f)) << "sample " << n;
        const float span = checked[n].q_max - checked[n].q_min;
        for (const float f : {0.02f, 0.5f, 0.98f})
          EXPECT_FALSE (ref.fingersBlocked (checked[n].q_min + f * span, 0.f))
            << "sample " << n << " at q = " << checked[n].q_min + f * span;
      }
      else
      {
        ++removed;
        EXPECT_TRUE (checked[n].approach_blocked) << "sample " << n;
        // blocked within the conservative margin: the swept palm, or the swept fingers at some opening
        bool grown_blocked = ref.palmBlocked (grown);
        for (float q = 0.f; q <= oracle.q_open && !grown_blocked; q += 0.01f)
          grown_blocked = ref.fingersBlocked (q, grown);
        EXPECT_TRUE (grown_blocked) << "sample " << n << ": removed though nothing comes near its approach";
      }
    }
    EXPECT_EQ (est.getDiagnosis ().approach_blocked, removed);
    std::cout << "[ approach ] seed " << seed << ": " << kept + removed << " valid without the check, "
              << removed << " removed (exact reference: " << exact_blocked << " blocked at every opening), "
              << kept << " kept\n";
    kept_total += kept;
    removed_total += removed;
    exact_blocked_total += exact_blocked;
  }
  EXPECT_GT (exact_blocked_total, 0u) << "the scenes must block some approaches, or the test proves nothing";
  EXPECT_GT (kept_total, 0u) << "the scenes must keep some postures, or the test proves nothing";
  EXPECT_GE (removed_total, exact_blocked_total);
}

TEST (ApproachCheck, MapFilesKeepTheApproachFootprintsAndOldMapsLoad)
{
  const auto& map = approachMap ();
  ASSERT_TRUE (map->hasApproach ());
  EXPECT_FLOAT_EQ (map->getApproachStandoff (), kStandoff);
  const auto dir = std::filesystem::temp_directory_path () / ("approach_map_" + std::to_string (::getpid ()));
  std::filesystem::create_directories (dir);
  const std::string path = (dir / "approach.gecm").string ();
  ASSERT_TRUE (map->save (path));
  pcl::CollisionMap back;
  ASSERT_TRUE (back.load (path)) << back.getLastError ();
  EXPECT_TRUE (back.hasApproach ());
  EXPECT_FLOAT_EQ (back.getApproachStandoff (), kStandoff);
  EXPECT_EQ (back.getMemoryBytes (), map->getMemoryBytes ());
  for (std::uint32_t k = 0; k < map->getKeyCount (); k += 97)
  {
    const auto a = map->approachFingerRuns (k), b = back.approachFingerRuns (k);
    ASSERT_EQ (a.second - a.first, b.second - b.first);
    const auto c = map->approachPalmRuns (k), d = back.approachPalmRuns (k);
    ASSERT_EQ (c.second - c.first, d.second - d.first);
  }
  // A version-1 file (no approach tables): the same bytes as a map without approach, with the
  // version field 1 and the header without the approach keys, as files before the approach were.
  pcl::CollisionMapPrecompute pre;
  pre.setPrimitive (grid ());
  pre.setResolution (0.02f);
  pcl::CollisionMap plain;
  ASSERT_TRUE (pre.compute (plain));
  EXPECT_FALSE (plain.hasApproach ());
  const std::string p2 = (dir / "plain.gecm").string ();
  ASSERT_TRUE (plain.save (p2));
  {
    std::ifstream in (p2, std::ios::binary);
    std::stringstream bytes;
    bytes << in.rdbuf ();
    std::ofstream (p2, std::ios::binary) << asVersion1 (bytes.str ());
  }
  pcl::CollisionMap plain_back;
  ASSERT_TRUE (plain_back.load (p2)) << plain_back.getLastError ();
  EXPECT_FALSE (plain_back.hasApproach ());
  EXPECT_EQ (plain_back.getMemoryBytes (), plain.getMemoryBytes ());
  EXPECT_EQ (plain_back.getEntryCount (), plain.getEntryCount ());
  // an estimator asked to check approaches refuses a map without footprints
  const auto scene = pcl_ge_test::makeClutteredShelf (1, 2, 0.01f, false);
  pcl::GraspEnvelopePrimitive prim = grid ();
  prim.setPose (scene.primitive_pose);
  pcl::GraspEnvelopeEstimation<pcl::PointXYZL> est;
  est.setInputCloud (scene.cloud);
  est.setTargetLabel (pcl_ge_test::kTarget);
  est.setPrimitive (prim);
  est.setCollisionMap (std::make_shared<pcl::CollisionMap> (plain_back));
  est.setCheckApproach (true);
  std::vector<pcl::GraspEnvelope> envelopes;
  EXPECT_FALSE (est.compute (envelopes));
  EXPECT_NE (est.getLastError ().find ("approach"), std::string::npos) << est.getLastError ();
  std::filesystem::remove_all (dir);
}
