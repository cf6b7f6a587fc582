// fitSampleGrid against the gripper model as documented: the reach is checked with the test
// oracle (support/gripper_oracle.h, point-in-box tests on the finger solids at dense
// openings), which shares no code with GripperModel.
#include <pcl_grasp_envelope/envelope/sample_grid.h>

#include <pcl/exceptions.h>

#include <gtest/gtest.h>

#include <cmath>

#include "support/gripper_oracle.h"

namespace
{

// Farthest point along the gripper's z that a finger holds at any opening (dense search).
float
oracleReach (const pcl::GripperModel& gripper)
{
  const auto g = pcl_ge_test::OracleGripper::fromJsonText (gripper.toJson ());
  float reach = 0.f;
  for (float q = 0.f; q <= g.q_open + 1e-6f; q += g.q_open / 400.f)
    for (float y = -0.2f; y <= 0.2f; y += 0.0005f)
      for (float z = reach; z <= 0.3f; z += 0.0005f)
        if (pcl_ge_test::fingersHold (g, q, Eigen::Vector3f (0.f, y, z)))
          reach = std::max (reach, z);
  return reach;
}

} // namespace

TEST (FitSampleGrid, DistancesSpanFromTheSurfaceToTheFingersReach)
{
  for (const auto& gripper : {pcl::GripperModel::velvetFingers (), pcl::GripperModel::parallelJaw ()})
  {
    const float reach = oracleReach (gripper);
    for (const float radius : {0.012f, 0.032f, 0.05f})
    {
      const auto grid = pcl::fitSampleGrid (pcl::PrimitiveShape::CYLINDER, radius, 0.14f, gripper);
      const auto d = grid.getAxis (0);
      SCOPED_TRACE (gripper.getName () + " radius " + std::to_string (radius));
      // From 5 mm off the surface (rounded down to 5 mm) ...
      EXPECT_LE (d.min, radius + 0.005f + 1e-6f);
      EXPECT_GT (d.min, radius + 1e-6f - 0.005f);
      EXPECT_GE (d.min, radius);
      // ... to where the fingers still reach the surface (rounded up to 5 mm; the oracle's
      // reach is within its 0.5 mm search step).
      EXPECT_GE (d.max, radius + reach - 0.0005f);
      EXPECT_LE (d.max, radius + reach + 0.0055f);
      EXPECT_EQ (d.samples, 15);
      const auto alpha = grid.getAxis (1);
      EXPECT_TRUE (alpha.wrap);
      EXPECT_EQ (alpha.samples, 100);
      const auto h = grid.getAxis (2);
      EXPECT_EQ (h.samples, 7);
      EXPECT_NEAR (h.max, 0.07f, 1e-6f); // ±height/2, 0.07 on the 5 mm step
      EXPECT_NEAR (h.min, -0.07f, 1e-6f);
    }
  }
}

TEST (FitSampleGrid, SphereAndRoundingShareGrids)
{
  const auto gripper = pcl::GripperModel::velvetFingers ();
  const auto s = pcl::fitSampleGrid (pcl::PrimitiveShape::SPHERE, 0.04f, 0.f, gripper);
  EXPECT_EQ (s.getType (), pcl::PrimitiveShape::SPHERE);
  EXPECT_NEAR (s.getAxis (0).min, 0.045f, 1e-6f);
  EXPECT_NEAR (s.getAxis (2).min, 0.f, 1e-6f);
  EXPECT_NEAR (s.getAxis (2).max, static_cast<float> (M_PI / 2.0), 1e-6f);
  // Targets within a few millimetres of each other share a grid (one cached collision map).
  const auto a = pcl::fitSampleGrid (pcl::PrimitiveShape::CYLINDER, 0.0312f, 0.131f, gripper);
  const auto b = pcl::fitSampleGrid (pcl::PrimitiveShape::CYLINDER, 0.0330f, 0.139f, gripper);
  EXPECT_TRUE (a.sameGrid (b));
}

TEST (FitSampleGrid, BadSizesThrow)
{
  const auto gripper = pcl::GripperModel::velvetFingers ();
  EXPECT_THROW (pcl::fitSampleGrid (pcl::PrimitiveShape::CYLINDER, 0.f, 0.1f, gripper),
                pcl::BadArgumentException);
  EXPECT_THROW (pcl::fitSampleGrid (pcl::PrimitiveShape::CYLINDER, 0.03f, NAN, gripper),
                pcl::BadArgumentException);
  EXPECT_THROW (pcl::fitSampleGrid (pcl::PrimitiveShape::SPHERE, INFINITY, 0.f, gripper),
                pcl::BadArgumentException);
}
