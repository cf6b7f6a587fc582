#include "exact_cell_tests.h"

#include <algorithm>
#include <cmath>

namespace
{
// Added to |R| so that nearly parallel axes never separate boxes that touch (the test may only
// err towards "hits").
constexpr float kAxisSlack = 1e-6f;
constexpr float kSqrt3 = 1.7320508f;
} // namespace

pcl::grasp_envelope::detail::SampleSolidTests::SampleSolidTests (const GripperModel& gripper) :
  gripper_ (gripper), palm_centre_ (gripper.getPalmCenter ()), palm_half_ (0.5f * gripper.getPalmSize ())
{
}

void
pcl::grasp_envelope::detail::SampleSolidTests::setSample (const Eigen::Isometry3f& map_to_gripper)
{
  to_gripper_ = map_to_gripper;
  abs_rotation_ = map_to_gripper.linear ().cwiseAbs ().array () + kAxisSlack;
}

bool
pcl::grasp_envelope::detail::SampleSolidTests::palmHits (const Eigen::Vector3f& centre_map, float half) const
{
  // Box A: the palm, axis-aligned in the gripper frame. Box B: the cube, whose axes are the
  // columns of R (the map axes seen from the gripper frame). t: B's centre relative to A's.
  const Eigen::Matrix3f& R = to_gripper_.linear ();
  const Eigen::Matrix3f& AR = abs_rotation_;
  const Eigen::Vector3f t = to_gripper_ * centre_map - palm_centre_;
  const Eigen::Vector3f& a = palm_half_;
  for (int i = 0; i < 3; ++i) // A's axes
    if (std::abs (t[i]) > a[i] + half * (AR (i, 0) + AR (i, 1) + AR (i, 2)))
      return false;
  for (int j = 0; j < 3; ++j) // B's axes
    if (std::abs (t.dot (R.col (j))) > a.dot (AR.col (j)) + half)
      return false;
  for (int i = 0; i < 3; ++i) // A's axis i × B's axis j
  {
    const int i1 = (i + 1) % 3, i2 = (i + 2) % 3;
    for (int j = 0; j < 3; ++j)
    {
      const int j1 = (j + 1) % 3, j2 = (j + 2) % 3;
      const float ra = a[i1] * AR (i2, j) + a[i2] * AR (i1, j);
      const float rb = half * (AR (i, j1) + AR (i, j2));
      const float d = t[i2] * R (i1, j) - t[i1] * R (i2, j);
      if (std::abs (d) > ra + rb)
        return false;
    }
  }
  return true;
}

bool
pcl::grasp_envelope::detail::SampleSolidTests::fingerHull (const Eigen::Vector3f& centre_map, float half,
                                                           OpeningInterval& hull) const
{
  return gripper_.fingerCoverHullBound (to_gripper_ * centre_map, kSqrt3 * half * 1.0001f, hull);
}

bool
pcl::grasp_envelope::detail::SampleSolidTests::fingerHullRefined (const Eigen::Vector3f& centre_map,
                                                                  float half, OpeningInterval& hull) const
{
  if (!fingerHull (centre_map, half, hull))
    return false;
  const float h = 0.5f * half;
  bool any = false;
  OpeningInterval child;
  for (int c = 0; c < 8; ++c)
  {
    const Eigen::Vector3f offset ((c & 1) ? h : -h, (c & 2) ? h : -h, (c & 4) ? h : -h);
    if (!fingerHull (centre_map + offset, h, child))
      continue;
    if (!any)
      hull = child;
    else
    {
      hull.lo = std::min (hull.lo, child.lo);
      hull.hi = std::max (hull.hi, child.hi);
    }
    any = true;
  }
  return any;
}
