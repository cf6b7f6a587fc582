// Every valid sample on real scenes, checked by the test oracle (test/support/gripper_oracle.h,
// point-in-box tests at dense openings, no code shared with the fast path): on every labelled
// mOSD tabletop scene (label / 10 = object id; 1 the table) and every object a cylinder or a
// sphere fits, with the paper's 15 × 100 × 7 grids, both gripper presets, 10 and 5 mm, the
// conservative unknown-space default (the organized clouds' camera at the origin is the
// viewpoint) and the fitted solid standing for the hidden side:
// - no valid sample's palm holds a scene point, nor its fingers at the mid opening;
// - every valid sample's fingers, closing from the mid opening, meet the target first.
// One test per (gripper, resolution, quarter of the scenes), each well under a minute on one core.
#include <pcl_grasp_envelope/envelope/grasp_envelope_estimation.h>
#include <pcl_grasp_envelope/segmentation/target_primitive_fitting.h>

#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>
#include <tuple>

#include "support/gripper_oracle.h"
#include "support/instance_matching.h"
#include "support/test_data_path.h"

namespace
{

const char* const kScenes[]
  = {"learn0",  "learn8",  "learn16", "learn17", "learn21", "learn24", "learn25", "learn29", "learn32",
     "learn33", "learn38", "learn44", "test44",  "test49",  "test54",  "test60",  "test64"};
constexpr std::size_t kSceneCount = sizeof (kScenes) / sizeof (kScenes[0]);

// An object counts as fitted when the fit succeeds with most points on the surface: the
// threshold separates the mOSD cylinders and balls from its boxes (measured: fitted objects
// have rms ≤ ~3 mm and inlier share ≥ ~0.8, boxes fitted by a cylinder rms ≥ ~6 mm).
constexpr float kMaxRms = 0.005f;
constexpr float kMinInliers = 0.7f;

pcl::CollisionMap::ConstPtr
mapFor (const std::string& gripper, pcl::PrimitiveShape shape, float res)
{
  static std::map<std::tuple<std::string, int, float>, pcl::CollisionMap::ConstPtr> cache;
  auto& m = cache[{gripper, static_cast<int> (shape), res}];
  if (!m)
  {
    pcl::CollisionMapPrecompute pre;
    pre.setGripper (gripper == "parallel_jaw" ? pcl::GripperModel::parallelJaw ()
                                              : pcl::GripperModel::velvetFingers ());
    // The paper's 15 × 100 × 7 grids; for the parallel jaws (45 mm fingers, which never reach
    // a 7 cm object from 10 cm) the distance axis starts at 3 cm instead of 10 cm.
    const float lo = gripper == "parallel_jaw" ? 0.03f : 0.1f, hi = lo + 0.2f;
    pre.setPrimitive (shape == pcl::PrimitiveShape::SPHERE ? pcl::GraspEnvelopePrimitive::sphere (lo, hi)
                                                           : pcl::GraspEnvelopePrimitive::cylinder (lo, hi));
    pre.setResolution (res);
    auto map = std::make_shared<pcl::CollisionMap> ();
    EXPECT_TRUE (pre.compute (*map)) << pre.getLastError ();
    m = map;
  }
  return m;
}

struct Totals
{
  std::size_t objects = 0, fitted = 0, valid = 0, with_valid = 0;
  std::size_t palm = 0, fingers = 0, no_contact = 0;
};

void
checkScene (const std::string& name, const std::string& gripper, float res, Totals& totals)
{
  auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZL>> ();
  ASSERT_EQ (pcl::io::loadPCDFile (pcl_ge_test::dataPath ("mosd_tabletop/" + name + ".pcd"), *cloud), 0);
  ASSERT_GT (cloud->height, 1u) << "mOSD clouds are organized";
  // The table's normal, towards the camera: the up vector of the fit.
  std::set<std::uint32_t> objects;
  Eigen::Vector3f up = Eigen::Vector3f::Zero ();
  ASSERT_GT (pcl_ge_test::mosdTableUp (*cloud, up, objects), 1000u);
  const auto oracle_gripper = pcl_ge_test::OracleGripper::fromJsonText (
    (gripper == "parallel_jaw" ? pcl::GripperModel::parallelJaw () : pcl::GripperModel::velvetFingers ())
      .toJson (-1));

  for (const std::uint32_t id : objects)
  {
    ++totals.objects;
    auto target = std::make_shared<pcl::PointCloud<pcl::PointXYZ>> ();
    for (const auto& p : *cloud)
      if (std::isfinite (p.x) && p.label / 10 == id)
        target->push_back (pcl::PointXYZ (p.x, p.y, p.z));
    if (target->size () < 50)
      continue;
    pcl::TargetPrimitiveFitting<pcl::PointXYZ> fit;
    fit.setInputCloud (target);
    fit.setUpVector (up);
    pcl::TargetPrimitive prim;
    if (!fit.compute (prim) || prim.rms_residual > kMaxRms || prim.inlier_fraction < kMinInliers)
      continue;
    ++totals.fitted;
    const auto map = mapFor (gripper, prim.shape, res);
    pcl::GraspEnvelopePrimitive grid = map->getPrimitive ();
    grid.setPose (prim.pose);
    pcl::GraspEnvelopeEstimation<pcl::PointXYZL> est;
    est.setInputCloud (cloud);
    est.setTargetLabel (id, 10);
    est.setPrimitive (grid);
    est.setCollisionMap (map);
    est.setTargetShape (prim.shape, prim.pose, prim.radius, prim.height);
    std::vector<pcl::GraspEnvelope> envelopes;
    ASSERT_TRUE (est.compute (envelopes)) << est.getLastError ();

    // The scene points the gripper can reach, once per object.
    const float reach = map->getReachRadius () + 0.05f;
    std::vector<Eigen::Vector3f> near;
    std::vector<std::uint8_t> near_target;
    for (const auto& p : *cloud)
      if (std::isfinite (p.x) && (p.getVector3fMap () - prim.pose.translation ()).norm () < 2.f * reach)
      {
        near.push_back (p.getVector3fMap ());
        near_target.push_back (p.label / 10 == id ? 1 : 0);
      }
    std::size_t valid = 0;
    const auto& states = est.getSampleStates ();
    for (std::size_t n = 0; n < states.size (); ++n)
    {
      if (!states[n].valid ())
        continue;
      ++valid;
      const Eigen::Isometry3f pose = grid.getPose () * grid.samplePose (n);
      const auto v = pcl_ge_test::checkPosture (oracle_gripper, pose, states[n].q_min, states[n].q_max, near,
                                                near_target, 0.001f);
      const bool bad = v.palm_points > 0 || v.finger_points > 0 || !v.contact;
      totals.palm += v.palm_points > 0;
      totals.fingers += v.finger_points > 0;
      totals.no_contact += !v.contact;
      if (bad)
        ADD_FAILURE () << name << " object " << id << " sample " << n << ": palm points " << v.palm_points
                       << ", finger points " << v.finger_points << ", contact " << v.contact
                       << (v.met_obstacle_first ? " (obstacle met first)" : "");
    }
    EXPECT_EQ (valid, est.getValidCount ());
    totals.valid += valid;
    totals.with_valid += valid > 0;
    std::printf ("[ mosd ] %s object %u %s r %.3f: %zu valid, Q %zu; %s\n", name.c_str (), id,
                 pcl::primitiveShapeName (prim.shape), prim.radius, valid,
                 envelopes.empty () ? std::size_t{0} : envelopes.front ().quality,
                 est.getDiagnosis ().summary ().c_str ());
  }
}

using Param = std::tuple<std::string, float, int>; // gripper, resolution, quarter of the scenes

class MosdOracle : public ::testing::TestWithParam<Param>
{
};

} // namespace

TEST_P (MosdOracle, EveryValidSampleIsFreeAndTouchesTheTarget)
{
  PCL_GE_REQUIRE_DATA ("mosd_tabletop/learn38.pcd");
  const auto& [gripper, res, part] = GetParam ();
  Totals totals;
  for (std::size_t s = 0; s < kSceneCount; ++s)
    if (static_cast<int> (s % 4) == part)
    {
      SCOPED_TRACE (kScenes[s]);
      checkScene (kScenes[s], gripper, res, totals);
    }
  std::printf ("[ mosd ] %s %.0f mm part %d: %zu objects, %zu fitted, %zu with valid samples, %zu valid\n",
               gripper.c_str (), res * 1000.f, part, totals.objects, totals.fitted, totals.with_valid,
               totals.valid);
  EXPECT_EQ (totals.palm, 0u);
  EXPECT_EQ (totals.fingers, 0u);
  EXPECT_EQ (totals.no_contact, 0u);
  EXPECT_GT (totals.fitted, 0u) << "the scenes hold cylinders";
  // The idealized parallel jaws (finger boxes 50.5 mm thick around the pad's path, 85 mm stroke)
  // enclose at most about 35 mm between the boxes, less the map's margin: none of the mOSD
  // objects (70 mm and wider) fits, so only the velvet fingers leave samples to check.
  if (gripper == "velvet_fingers")
    EXPECT_GT (totals.valid, 0u) << "the check proves nothing without valid samples";
}

static std::string
paramName (const ::testing::TestParamInfo<Param>& info)
{
  return std::get<0> (info.param) + "_"
         + std::to_string (static_cast<int> (std::get<1> (info.param) * 1000.f + 0.5f)) + "mm_part"
         + std::to_string (std::get<2> (info.param));
}

INSTANTIATE_TEST_SUITE_P (Presets, MosdOracle,
                          ::testing::Combine (::testing::Values ("velvet_fingers"),
                                              ::testing::Values (0.01f, 0.005f),
                                              ::testing::Values (0, 1, 2, 3)),
                          paramName);
// The parallel jaws leave no valid sample on these objects (see above), at either resolution;
// one resolution shows that (and that nothing false slips through) at a fraction of the time.
INSTANTIATE_TEST_SUITE_P (ParallelJaw, MosdOracle,
                          ::testing::Combine (::testing::Values ("parallel_jaw"), ::testing::Values (0.01f),
                                              ::testing::Values (0, 1, 2, 3)),
                          paramName);
