// CollisionMapPrecompute's cancel callback: asked after every slice posture; a cancelled
// precomputation fails with "cancelled" and leaves the map as it was.
#include <pcl_grasp_envelope/envelope/collision_map.h>

#include <gtest/gtest.h>

TEST (CollisionMapPrecomputeCancel, StopsAfterTheRequestedPostureAndKeepsTheMap)
{
  const auto prim = pcl::GraspEnvelopePrimitive::cylinder (0.1f, 0.3f, 4, 24, -0.05f, 0.05f, 3);
  pcl::CollisionMapPrecompute pre;
  pre.setGripper (pcl::GripperModel::velvetFingers ());
  pre.setPrimitive (prim);
  pre.setResolution (0.02f);
  pcl::CollisionMap before;
  ASSERT_TRUE (pre.compute (before)) << pre.getLastError ();
  const int postures = before.getPostureCount (); // 4 radial × 3 height samples
  ASSERT_EQ (postures, 12);

  pcl::CollisionMap map = before;
  int asked = 0, progress = 0;
  pre.setProgressCallback ([&] (int done, int) { progress = done; });
  pre.setCancelCallback ([&] { return ++asked == 5; });
  EXPECT_FALSE (pre.compute (map));
  EXPECT_TRUE (pcl::grasp_envelope::isCancelledError (pre.getLastError ())) << pre.getLastError ();
  EXPECT_EQ (asked, 5);    // asked once per posture, and not after it said stop
  EXPECT_EQ (progress, 5); // the fifth posture was the last one computed
  EXPECT_EQ (map.getKeyCount (), before.getKeyCount ());
  EXPECT_EQ (map.getEntryCount (), before.getEntryCount ());

  // a callback that never stops changes nothing
  asked = 0;
  pre.setCancelCallback ([&] { return ++asked < 0; });
  pcl::CollisionMap again;
  ASSERT_TRUE (pre.compute (again)) << pre.getLastError ();
  EXPECT_EQ (asked, postures);
  EXPECT_EQ (again.getEntryCount (), before.getEntryCount ());
  EXPECT_TRUE (pre.getLastError ().empty ());
}
