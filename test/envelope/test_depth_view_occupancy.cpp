// DepthViewOccupancySource against scenes whose answer follows from geometry: depth images
// ray-cast here (axis-aligned boxes, pinhole cameras; no library code), and cells whose
// label is known from where they lie relative to the boxes and the cameras.
#include <pcl_grasp_envelope/envelope/depth_view_occupancy_source.h>

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <vector>

namespace
{

const pcl::CameraIntrinsics kK (300.f, 300.f, 159.5f, 119.5f, 320, 240);
constexpr float kRes = 0.01f;

struct Box
{
  Eigen::Vector3f lo, hi;
  std::uint32_t label;
};

// A camera at `eye` looking along +z of the map (optical frame = map axes, shifted).
Eigen::Isometry3f
cameraAt (const Eigen::Vector3f& eye)
{
  Eigen::Isometry3f T = Eigen::Isometry3f::Identity ();
  T.translation () = eye;
  return T;
}

// Ray-casts the boxes: per pixel the depth (camera z) of the nearest box hit, NaN when none, and
// its label. `drop` marks pixels that return nothing (dark or shiny surfaces).
pcl::DepthView
render (const std::vector<Box>& boxes, const Eigen::Isometry3f& camera_to_map, bool labels = false,
        const std::function<bool (int, int)>& drop = nullptr)
{
  pcl::DepthView v;
  v.intrinsics = kK;
  v.camera_to_map = camera_to_map;
  v.depth.assign (static_cast<std::size_t> (kK.width) * kK.height, std::numeric_limits<float>::quiet_NaN ());
  if (labels)
    v.labels.assign (v.depth.size (), 0);
  const Eigen::Vector3f eye = camera_to_map.translation ();
  for (int w = 0; w < kK.height; ++w)
    for (int u = 0; u < kK.width; ++u)
    {
      if (drop && drop (u, w))
        continue;
      const Eigen::Vector3f dir
        = camera_to_map.linear () * Eigen::Vector3f ((u - kK.cx) / kK.fx, (w - kK.cy) / kK.fy, 1.f);
      float best = std::numeric_limits<float>::infinity ();
      std::uint32_t label = 0;
      for (const Box& b : boxes)
      {
        float t0 = 0.f, t1 = std::numeric_limits<float>::infinity ();
        for (int a = 0; a < 3; ++a)
        {
          float ta = (b.lo[a] - eye[a]) / dir[a], tb = (b.hi[a] - eye[a]) / dir[a];
          if (ta > tb)
            std::swap (ta, tb);
          t0 = std::max (t0, ta);
          t1 = std::min (t1, tb);
        }
        if (t0 <= t1 && t0 > 0.f && t0 < best)
        {
          best = t0;
          label = b.label;
        }
      }
      if (std::isfinite (best))
      {
        v.depth[static_cast<std::size_t> (w) * kK.width + u] = best; // dir has camera z = 1
        if (labels)
          v.labels[static_cast<std::size_t> (w) * kK.width + u] = label;
      }
    }
  return v;
}

pcl::CellLabel
labelAt (const pcl::DepthViewOccupancySource& s, const Eigen::Vector3f& p)
{
  return s.labelAt (p, kRes);
}

// A wall 1 m in front of the camera, 2 m wide: everything a camera at the origin sees.
const std::vector<Box> kWall = {{Eigen::Vector3f (-1.f, -1.f, 1.f), Eigen::Vector3f (1.f, 1.f, 1.05f), 0}};

} // namespace

TEST (DepthViewOccupancy, FreeInFrontUnknownBehindOccupiedAtTheSurface)
{
  pcl::DepthViewOccupancySource s;
  ASSERT_TRUE (s.addView (render (kWall, cameraAt (Eigen::Vector3f::Zero ())))) << s.getLastError ();
  const Eigen::AlignedBox3f region (Eigen::Vector3f (-0.1f, -0.1f, 0.7f), Eigen::Vector3f (0.1f, 0.1f, 1.1f));
  ASSERT_TRUE (s.prepare (region, kRes, 4)) << s.getLastError ();
  // In front of the wall by far more than the noise (σ(1 m) = 1.9 mm): free.
  EXPECT_EQ (labelAt (s, Eigen::Vector3f (0.02f, 0.03f, 0.805f)), pcl::CellLabel::FREE);
  EXPECT_EQ (labelAt (s, Eigen::Vector3f (0.f, 0.f, 0.955f)), pcl::CellLabel::FREE);
  // The wall's face cell holds its points; behind it nothing was seen.
  EXPECT_EQ (labelAt (s, Eigen::Vector3f (0.f, 0.f, 1.005f)), pcl::CellLabel::BACKGROUND);
  EXPECT_EQ (labelAt (s, Eigen::Vector3f (0.f, 0.f, 1.055f)), pcl::CellLabel::UNKNOWN);
  // Every cell of the region: free exactly in front of the wall (at least 2σ + a cell away),
  // never free behind its face.
  std::vector<pcl::OccupancyCell> cells;
  ASSERT_TRUE (s.getCells (region, kRes, true, cells));
  std::size_t behind = 0, in_front_listed = 0;
  for (const auto& c : cells)
  {
    const float z = (c.index.z () + 0.5f) * kRes;
    behind += z > 1.f;
    in_front_listed += z < 0.98f;
  }
  EXPECT_EQ (in_front_listed, 0u);
  EXPECT_EQ (behind, 20u * 20u * 10u) << "every cell behind the wall's face is listed (occupied or unknown)";
}

TEST (DepthViewOccupancy, NoReturnAndOutsideTheImageCertifyNothing)
{
  // The wall returns nothing in the image's left half (a dark or shiny surface).
  pcl::DepthViewOccupancySource s;
  ASSERT_TRUE (s.addView (
    render (kWall, cameraAt (Eigen::Vector3f::Zero ()), false, [] (int u, int) { return u < 160; })));
  const Eigen::AlignedBox3f region (Eigen::Vector3f (-0.3f, -0.1f, 0.5f), Eigen::Vector3f (0.3f, 0.1f, 0.9f));
  ASSERT_TRUE (s.prepare (region, kRes, 4));
  EXPECT_EQ (labelAt (s, Eigen::Vector3f (0.1f, 0.f, 0.705f)), pcl::CellLabel::FREE) << "seen through";
  EXPECT_EQ (labelAt (s, Eigen::Vector3f (-0.1f, 0.f, 0.705f)), pcl::CellLabel::UNKNOWN) << "no return";
  // The field of view at 0.7 m spans ±0.37 m in x: a cell beyond it was never seen.
  pcl::DepthViewOccupancySource wide;
  ASSERT_TRUE (wide.addView (render (kWall, cameraAt (Eigen::Vector3f::Zero ()))));
  EXPECT_EQ (labelAt (wide, Eigen::Vector3f (0.5f, 0.f, 0.705f)), pcl::CellLabel::UNKNOWN);
  EXPECT_EQ (labelAt (wide, Eigen::Vector3f (0.2f, 0.f, 0.705f)), pcl::CellLabel::FREE);
}

TEST (DepthViewOccupancy, PointsOtherViewsSeeThroughAreDiscounted)
{
  // View 0 measures a small floating patch 0.3 m in front of the wall (a flying-pixel artefact:
  // rendered in view 0 only); views 1-3, beside it, see the wall behind where it would be.
  const Box patch{Eigen::Vector3f (-0.02f, -0.02f, 0.7f), Eigen::Vector3f (0.02f, 0.02f, 0.71f), 0};
  std::vector<Box> with_patch = kWall;
  with_patch.push_back (patch);
  pcl::DepthViewOccupancySource s;
  ASSERT_TRUE (s.addView (render (with_patch, cameraAt (Eigen::Vector3f::Zero ()))));
  for (const float x : {0.1f, -0.1f, 0.15f})
    ASSERT_TRUE (s.addView (render (kWall, cameraAt (Eigen::Vector3f (x, 0.05f, 0.f)))));
  const Eigen::AlignedBox3f region (Eigen::Vector3f (-0.1f, -0.1f, 0.6f), Eigen::Vector3f (0.1f, 0.1f, 0.8f));
  ASSERT_TRUE (s.prepare (region, kRes, 4));
  std::vector<pcl::DepthViewOccupancySource::DiscountedPoint> discounted;
  s.getDiscountedPoints (discounted);
  // The patch's face seen from view 0: 0.04 m at 0.7 m is 17 × 17 pixels; the views that see
  // through a point count a miss each (at most 3), and 1 hit (0.85) − 3 misses (3 × 0.41) < 0.
  EXPECT_GT (discounted.size (), 150u);
  for (const auto& d : discounted)
  {
    EXPECT_EQ (d.view, 0u);
    EXPECT_EQ (d.hits, 1u);
    EXPECT_EQ (d.misses, 3u);
    EXPECT_NEAR (d.point.z (), 0.7f, 0.011f);
  }
  EXPECT_EQ (labelAt (s, Eigen::Vector3f (0.f, 0.f, 0.705f)), pcl::CellLabel::FREE);

  // Seen by two views and contradicted by two: 2 · 0.85 − 2 · 0.41 > 0, it stays an obstacle.
  pcl::DepthViewOccupancySource t;
  ASSERT_TRUE (t.addView (render (with_patch, cameraAt (Eigen::Vector3f::Zero ()))));
  ASSERT_TRUE (t.addView (render (with_patch, cameraAt (Eigen::Vector3f (0.f, 0.01f, 0.f)))));
  for (const float x : {0.1f, -0.1f})
    ASSERT_TRUE (t.addView (render (kWall, cameraAt (Eigen::Vector3f (x, 0.05f, 0.f)))));
  ASSERT_TRUE (t.prepare (region, kRes, 4));
  EXPECT_EQ (labelAt (t, Eigen::Vector3f (0.f, 0.f, 0.705f)), pcl::CellLabel::BACKGROUND);
}

TEST (DepthViewOccupancy, TheTargetBoundComesFromTheViewsDisagreement)
{
  // A 6 cm target box in front of the wall, seen by two cameras; the second view's image shows
  // the box 8 mm deeper than its pose puts it (a pose error the frames disagree by).
  const Box target{Eigen::Vector3f (-0.03f, -0.03f, 0.9f), Eigen::Vector3f (0.03f, 0.03f, 0.96f), 7};
  Box shifted = target;
  shifted.lo.z () += 0.008f;
  shifted.hi.z () += 0.008f;
  pcl::DepthViewOccupancySource s;
  ASSERT_TRUE (s.addView (render ({kWall[0], target}, cameraAt (Eigen::Vector3f (0.f, 0.f, 0.1f)), true)));
  ASSERT_TRUE (s.addView (render ({kWall[0], shifted}, cameraAt (Eigen::Vector3f (0.02f, 0.f, 0.1f)), true)));
  // The target's fused surface: its front face as the first view saw it (3 mm spacing).
  std::vector<Eigen::Vector3f> surface;
  for (float x = -0.03f; x <= 0.03f; x += 0.003f)
    for (float y = -0.03f; y <= 0.03f; y += 0.003f)
      surface.emplace_back (x, y, 0.9f);
  s.setTarget (7, surface);
  const Eigen::AlignedBox3f region (Eigen::Vector3f (-0.1f, -0.1f, 0.8f),
                                    Eigen::Vector3f (0.1f, 0.1f, 0.99f));
  ASSERT_TRUE (s.prepare (region, kRes, 4));
  const auto& st = s.getStatistics ();
  // Every front-face point of the second view lies 8 mm behind the surface, and at most 2.1 mm
  // (half the 3 mm grid's diagonal) beside a surface point: its 90th percentile distance, so
  // the bound, is 8.0-8.3 mm (the floor 2σ(0.8 m) = 3.0 mm lies below it).
  EXPECT_GE (st.target_bound, 0.0079f);
  EXPECT_LE (st.target_bound, 0.0084f);
  // Its points are labelled target (their pixels say so), and certify no contact: the contact
  // points are the given surface only.
  EXPECT_GT (st.target_points, 0u);
  std::vector<Eigen::Vector3f> contact;
  s.getTargetSurfacePoints (region, contact);
  EXPECT_EQ (contact.size (), surface.size ());
}

TEST (DepthViewOccupancy, LabelsComeFromTheViewsPixels)
{
  const Box target{Eigen::Vector3f (-0.05f, -0.03f, 0.9f), Eigen::Vector3f (-0.01f, 0.03f, 0.96f), 3};
  const Box other{Eigen::Vector3f (0.02f, -0.03f, 0.9f), Eigen::Vector3f (0.06f, 0.03f, 0.96f), 5};
  pcl::DepthViewOccupancySource s;
  ASSERT_TRUE (s.addView (render ({kWall[0], target, other}, cameraAt (Eigen::Vector3f::Zero ()), true)));
  s.setTarget (3, {});
  const Eigen::AlignedBox3f region (Eigen::Vector3f (-0.1f, -0.1f, 0.8f),
                                    Eigen::Vector3f (0.1f, 0.1f, 1.02f));
  ASSERT_TRUE (s.prepare (region, kRes, 4));
  EXPECT_EQ (labelAt (s, Eigen::Vector3f (-0.035f, 0.f, 0.905f)), pcl::CellLabel::TARGET);
  EXPECT_EQ (labelAt (s, Eigen::Vector3f (0.035f, 0.f, 0.905f)), pcl::CellLabel::OTHER_OBJECT);
  EXPECT_EQ (labelAt (s, Eigen::Vector3f (0.085f, 0.f, 1.005f)), pcl::CellLabel::BACKGROUND);
  // Without a given surface the target's own measured points certify contact.
  std::vector<Eigen::Vector3f> contact;
  s.getTargetSurfacePoints (region, contact);
  EXPECT_GT (contact.size (), 100u);
  for (const auto& p : contact)
    EXPECT_TRUE (p.x () >= -0.0501f && p.x () <= -0.0099f && p.z () >= 0.899f && p.z () <= 0.961f)
      << p.transpose ();
}

TEST (DepthViewOccupancy, BadInputIsRefused)
{
  pcl::DepthViewOccupancySource s;
  pcl::DepthView v = render (kWall, cameraAt (Eigen::Vector3f::Zero ()));
  v.depth.pop_back ();
  EXPECT_FALSE (s.addView (v));
  EXPECT_NE (s.getLastError ().find ("depth image"), std::string::npos) << s.getLastError ();
  v = render (kWall, cameraAt (Eigen::Vector3f::Zero ()));
  v.camera_to_map.linear () *= 2.f;
  EXPECT_FALSE (s.addView (v));
  EXPECT_FALSE (s.prepare (Eigen::AlignedBox3f (Eigen::Vector3f::Zero (), Eigen::Vector3f::Ones ()), kRes, 4))
    << "no view";
  ASSERT_TRUE (s.addView (render (kWall, cameraAt (Eigen::Vector3f::Zero ()))));
  EXPECT_FALSE (s.prepare (Eigen::AlignedBox3f (Eigen::Vector3f::Zero (), Eigen::Vector3f::Ones ()), 0.f, 4));
  EXPECT_FALSE (
    s.prepare (Eigen::AlignedBox3f (Eigen::Vector3f::Zero (), Eigen::Vector3f::Ones ()), kRes, 0));
  pcl::DepthViewOccupancyParameters p;
  p.log_odds_miss = 0.5f;
  EXPECT_FALSE (s.setParameters (p));
}
