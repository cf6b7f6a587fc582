// NextBestViewPlanner: synthetic scenes of labelled cells (a wall hiding a block of unknown
// cells, an enclosed block, a slab of occupied or unknown space), checked against a dense
// sampling of the lines of sight written here; bad inputs; and the fused simulator shelf.
#include <pcl_grasp_envelope/common/pose_utils.h>
#include <pcl_grasp_envelope/pipeline/labelled_scene_model.h>
#include <pcl_grasp_envelope/pipeline/next_best_view.h>
#include <pcl_grasp_envelope/simulation/simulator_frame_source.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <limits>
#include <unordered_map>
#include <vector>

namespace
{

constexpr float kPi = static_cast<float> (M_PI);

std::int64_t
key (int i, int j, int k)
{
  return ((static_cast<std::int64_t> (i) + (1 << 20)) << 42)
         | ((static_cast<std::int64_t> (j) + (1 << 20)) << 21) | (static_cast<std::int64_t> (k) + (1 << 20));
}

/** An OccupancySource holding a set of labelled cells of one grid; every other cell is free. */
class CellSetSource : public pcl::OccupancySource
{
public:
  explicit CellSetSource (float res) : res_ (res) {}

  void set (int i, int j, int k, pcl::CellLabel label)
  {
    cells_[key (i, j, k)] = {Eigen::Vector3i (i, j, k), label};
    box_.extend (Eigen::Vector3f (i, j, k) * res_);
    box_.extend (Eigen::Vector3f (i + 1, j + 1, k + 1) * res_);
  }

  /** Cells i0..i1 × j0..j1 × k0..k1 (inclusive). */
  void fill (Eigen::Vector3i lo, Eigen::Vector3i hi, pcl::CellLabel label)
  {
    for (int i = lo.x (); i <= hi.x (); ++i)
      for (int j = lo.y (); j <= hi.y (); ++j)
        for (int k = lo.z (); k <= hi.z (); ++k)
          set (i, j, k, label);
  }

  pcl::CellLabel label (const Eigen::Vector3i& c) const
  {
    const auto it = cells_.find (key (c.x (), c.y (), c.z ()));
    return it == cells_.end () ? pcl::CellLabel::FREE : it->second.label;
  }

  std::vector<Eigen::Vector3f> centres (pcl::CellLabel l) const
  {
    std::vector<Eigen::Vector3f> out;
    for (const auto& kv : cells_)
      if (kv.second.label == l)
        out.push_back ((kv.second.index.cast<float> () + Eigen::Vector3f::Constant (0.5f)) * res_);
    return out;
  }

  bool getCells (const Eigen::AlignedBox3f& region, float resolution, bool include_unknown,
                 std::vector<pcl::OccupancyCell>& cells) const override
  {
    if (std::abs (resolution - res_) > 1e-6f || region.isEmpty ())
      return false;
    for (const auto& kv : cells_)
    {
      const Eigen::Vector3f c = (kv.second.index.cast<float> () + Eigen::Vector3f::Constant (0.5f)) * res_;
      if (region.contains (c) && (include_unknown || kv.second.label != pcl::CellLabel::UNKNOWN))
        cells.push_back (kv.second);
    }
    return true;
  }

  pcl::CellLabel labelAt (const Eigen::Vector3f& p, float resolution) const override
  {
    return label ((p / res_).array ().floor ().cast<int> ());
  }

  Eigen::AlignedBox3f bounds () const override { return box_; }

  /** Distance from p to the nearest listed (non-free) cell, metres. */
  float distanceToNonFree (const Eigen::Vector3f& p) const
  {
    float best = std::numeric_limits<float>::infinity ();
    for (const auto& kv : cells_)
    {
      const Eigen::Vector3f lo = kv.second.index.cast<float> () * res_;
      const Eigen::Vector3f nearest = p.cwiseMax (lo).cwiseMin (lo + Eigen::Vector3f::Constant (res_));
      best = std::min (best, (nearest - p).norm ());
    }
    return best;
  }

private:
  float res_;
  std::unordered_map<std::int64_t, pcl::OccupancyCell> cells_;
  Eigen::AlignedBox3f box_;
};

/** Whether the camera at pose sees the cell holding point q: by the intrinsics' projection of
 * q, its depth within [dmin, dmax], and samples every res/500 along the segment from the camera
 * to q, none of which may fall into an occupied cell (nor an unknown one, if they occlude) but
 * q's own. A corner of a blocking cell that the segment crosses over less than res/500 would
 * be missed; the scenes here have no such near-grazing lines (the traversal and this agree
 * exactly below). */
bool
bruteForceSees (const std::function<pcl::CellLabel (const Eigen::Vector3i&)>& label_of, float res,
                const Eigen::Isometry3f& pose, const Eigen::Vector3f& q, float dmin, float dmax,
                const pcl::CameraIntrinsics& K, bool unknown_occludes)
{
  const Eigen::Vector3f c = pose.translation ();
  const Eigen::Vector3f p = pose.linear ().transpose () * (q - c);
  if (p.z () < dmin || p.z () > dmax)
    return false;
  const float u = K.fx * p.x () / p.z () + K.cx, v = K.fy * p.y () / p.z () + K.cy;
  if (u < -0.5f || v < -0.5f || u > K.width - 0.5f || v > K.height - 0.5f)
    return false;
  const Eigen::Vector3i dest = (q / res).array ().floor ().cast<int> ();
  const double length = (q - c).norm ();
  const int n = static_cast<int> (std::ceil (length / (res / 500.0)));
  Eigen::Vector3i last (std::numeric_limits<int>::min (), 0, 0);
  for (int s = 0; s <= n; ++s)
  {
    const Eigen::Vector3d x = c.cast<double> () + (q - c).cast<double> () * (static_cast<double> (s) / n);
    const Eigen::Vector3i cell = (x / res).array ().floor ().cast<int> ();
    if (cell == last)
      continue;
    last = cell;
    if (cell == dest)
      continue;
    const pcl::CellLabel l = label_of (cell);
    if (l == pcl::CellLabel::UNKNOWN ? unknown_occludes : l != pcl::CellLabel::FREE)
      return false;
  }
  return true;
}

std::size_t
bruteForceCount (const CellSetSource& source, float res, const Eigen::Isometry3f& pose,
                 const std::vector<Eigen::Vector3f>& cells, const pcl::NextBestViewPlanner& planner,
                 bool unknown_occludes)
{
  std::size_t n = 0;
  for (const auto& q : cells)
    n += bruteForceSees ([&] (const Eigen::Vector3i& c) { return source.label (c); }, res, pose, q,
                         planner.getMinDepth (), planner.getMaxDepth (), planner.getIntrinsics (),
                         unknown_occludes)
           ? 1
           : 0;
  return n;
}

constexpr float kRes = 0.02f;

/** A floor (z < 0), a wall at x ≈ −0.11 m (y ∈ [−0.3, 0.3), z ∈ [0, 0.4)) and behind it, seen
 * from the camera at (−1, 0, 0.3), a block of 2 × 6 × 6 unknown cells: x ∈ [−0.02, 0.02),
 * y ∈ [−0.06, 0.06), z ∈ [0, 0.12), centre (0, 0, 0.06). */
std::shared_ptr<CellSetSource>
wallScene ()
{
  auto source = std::make_shared<CellSetSource> (kRes);
  source->fill ({-20, -20, -1}, {20, 20, -1}, pcl::CellLabel::BACKGROUND);
  source->fill ({-6, -15, 0}, {-6, 14, 19}, pcl::CellLabel::BACKGROUND);
  source->fill ({-1, -3, 0}, {0, 2, 5}, pcl::CellLabel::UNKNOWN);
  return source;
}

const Eigen::Vector3f kTarget (0.f, 0.f, 0.06f);
const Eigen::Vector3f kCurrentCamera (-1.f, 0.f, 0.3f);

pcl::NextBestViewPlanner
wallPlanner (const std::shared_ptr<CellSetSource>& source)
{
  pcl::NextBestViewPlanner planner;
  planner.setOccupancySource (source);
  planner.setResolution (kRes);
  planner.setBlockingCells (source->centres (pcl::CellLabel::UNKNOWN));
  planner.setTargetCenter (kTarget);
  planner.setUpVector (Eigen::Vector3f::UnitZ ());
  planner.setCurrentCameraPositions ({kCurrentCamera});
  return planner;
}

} // namespace

TEST (NextBestViewPlanner, CameraPoseLooksAtTheTargetWithImageDownAlongMinusUp)
{
  const Eigen::Vector3f c (1.f, 2.f, 1.5f), t (0.f, 0.f, 0.5f), up (0.f, 0.f, 2.f);
  const Eigen::Isometry3f pose = pcl::NextBestViewPlanner::lookingAt (c, t, up);
  std::string why;
  EXPECT_TRUE (pcl::isRigidTransform (pose, 1e-4f, &why)) << why;
  EXPECT_TRUE (pose.translation ().isApprox (c));
  EXPECT_GT (pose.linear ().col (2).dot ((t - c).normalized ()), 0.9999f); // z forward
  EXPECT_LT (pose.linear ().col (1).dot (up), 0.f);                        // y down
  EXPECT_NEAR (pose.linear ().col (0).dot (up), 0.f, 1e-5f);               // x level
  // The target projects to the principal point.
  const Eigen::Vector3f in_camera = pose.inverse () * t;
  EXPECT_NEAR (in_camera.x (), 0.f, 1e-5f);
  EXPECT_NEAR (in_camera.y (), 0.f, 1e-5f);
  // Straight down, or without an up vector: still a rigid pose looking at the target.
  for (const Eigen::Vector3f& u : {Eigen::Vector3f (0.f, 0.f, 1.f), Eigen::Vector3f::Zero ().eval ()})
  {
    const Eigen::Isometry3f down = pcl::NextBestViewPlanner::lookingAt (t + Eigen::Vector3f (0, 0, 1), t, u);
    EXPECT_TRUE (pcl::isRigidTransform (down, 1e-4f, &why)) << why;
    EXPECT_GT (down.linear ().col (2).dot (-Eigen::Vector3f::UnitZ ()), 0.9999f);
  }
}

TEST (NextBestViewPlanner, ChoosesTheViewBehindTheWallThatSeesTheUnknownBlock)
{
  const auto source = wallScene ();
  const auto cells = source->centres (pcl::CellLabel::UNKNOWN);
  ASSERT_EQ (cells.size (), 72u);
  pcl::NextBestViewPlanner planner = wallPlanner (source);
  pcl::NextBestViewResult result;
  ASSERT_TRUE (planner.compute (result)) << planner.getLastError ();
  EXPECT_TRUE (planner.getLastError ().empty ());
  ASSERT_TRUE (result.found) << result.reason;
  EXPECT_TRUE (result.reason.empty ());
  EXPECT_EQ (result.num_blocking_cells, 72u);
  EXPECT_EQ (result.num_candidates, 600u);

  // The current camera sees nothing: the wall hides the block.
  ASSERT_EQ (result.current_views.size (), 1u);
  EXPECT_EQ (result.current_views[0].observed, 0u);
  EXPECT_EQ (bruteForceCount (*source, kRes, result.current_views[0].camera_to_map, cells, planner, true),
             0u);

  // Unknown cells occlude: a view sees one face of the block; the largest face the wall does
  // not hide is the +x face, 6 × 6 cells, seen from behind the block (x dominant).
  const Eigen::Isometry3f& pose = result.best.camera_to_map;
  const Eigen::Vector3f dir = (pose.translation () - kTarget).normalized ();
  std::printf ("best view at (%.3f, %.3f, %.3f), radius %.2f m, sees %zu of 72 cells (share %.2f)\n",
               pose.translation ().x (), pose.translation ().y (), pose.translation ().z (),
               result.best.radius, result.best.observed, result.best.observed_share);
  EXPECT_GT (dir.x (), std::abs (dir.y ()));
  EXPECT_GT (dir.x (), std::abs (dir.z ()));
  EXPECT_GE (result.best.observed, 36u);
  EXPECT_EQ (result.best.observed, bruteForceCount (*source, kRes, pose, cells, planner, true));
  EXPECT_FLOAT_EQ (result.best.observed_share, result.best.observed / 72.f);
  EXPECT_EQ (result.best_observed_cells.size (), result.best.observed);
  for (const std::size_t i : result.best_observed_cells)
    EXPECT_GE (cells[i].x (), 0.f) << "a cell of the +x face";
  const float distance = (pose.translation () - kTarget).norm ();
  EXPECT_GE (distance, planner.getMinDepth ());
  EXPECT_LE (distance, planner.getMaxDepth ());
  EXPECT_EQ (source->labelAt (pose.translation (), kRes), pcl::CellLabel::FREE);
  EXPECT_GT (pose.linear ().col (2).dot ((kTarget - pose.translation ()).normalized ()), 0.9999f);
  // Ties in the count go to the view farthest from the current camera.
  EXPECT_GT (result.best.separation, 0.75f * kPi);

  // The ranking: best first, top-k long, each count as the dense sampling finds it.
  ASSERT_EQ (result.ranked.size (), 5u);
  EXPECT_EQ (result.ranked.front ().observed, result.best.observed);
  for (std::size_t i = 0; i < result.ranked.size (); ++i)
  {
    if (i > 0)
    {
      EXPECT_LE (result.ranked[i].observed, result.ranked[i - 1].observed);
    }
    EXPECT_EQ (result.ranked[i].observed,
               bruteForceCount (*source, kRes, result.ranked[i].camera_to_map, cells, planner, true))
      << "candidate " << i;
    EXPECT_GE (result.ranked[i].elevation, 0.f);
  }
}

TEST (NextBestViewPlanner, TransparentUnknownSpaceSeesTheWholeBlockFromBehind)
{
  const auto source = wallScene ();
  const auto cells = source->centres (pcl::CellLabel::UNKNOWN);
  pcl::NextBestViewPlanner planner = wallPlanner (source);
  planner.setUnknownVisibility (pcl::UnknownVisibility::TRANSPARENT);
  pcl::NextBestViewResult result;
  ASSERT_TRUE (planner.compute (result)) << planner.getLastError ();
  ASSERT_TRUE (result.found) << result.reason;
  // Nothing but the wall (in front, from the current camera) and the floor (below) can hide
  // the block: a view from behind it sees every cell.
  EXPECT_EQ (result.best.observed, 72u);
  EXPECT_FLOAT_EQ (result.best.observed_share, 1.f);
  EXPECT_GT (result.best.camera_to_map.translation ().x (), 0.f);
  EXPECT_EQ (bruteForceCount (*source, kRes, result.best.camera_to_map, cells, planner, false), 72u);
  EXPECT_EQ (result.current_views[0].observed, 0u);
  EXPECT_EQ (bruteForceCount (*source, kRes, result.current_views[0].camera_to_map, cells, planner, false),
             0u);
  // The same blocking cells given as grid cells.
  std::vector<pcl::OccupancyCell> listed;
  ASSERT_TRUE (source->getCells (source->bounds (), kRes, true, listed));
  listed.erase (std::remove_if (listed.begin (), listed.end (),
                                [] (const pcl::OccupancyCell& c)
                                { return c.label != pcl::CellLabel::UNKNOWN; }),
                listed.end ());
  planner.setBlockingCells (listed, kRes);
  pcl::NextBestViewResult again;
  ASSERT_TRUE (planner.compute (again)) << planner.getLastError ();
  EXPECT_EQ (again.num_blocking_cells, 72u);
  EXPECT_EQ (again.best.observed, 72u);
  EXPECT_TRUE (again.best.camera_to_map.isApprox (result.best.camera_to_map));
}

TEST (NextBestViewPlanner, ConeFieldOfViewAndMinimumSeparation)
{
  const auto source = wallScene ();
  pcl::NextBestViewPlanner planner = wallPlanner (source);
  planner.setFieldOfViewHalfAngle (0.5f);
  // No view within 100° of the current camera: only views from behind the wall remain.
  planner.setMinViewSeparation (100.f * kPi / 180.f);
  pcl::NextBestViewResult result;
  ASSERT_TRUE (planner.compute (result)) << planner.getLastError ();
  ASSERT_TRUE (result.found) << result.reason;
  EXPECT_GT (result.rejected_separation, 0u);
  EXPECT_EQ (result.num_admissible + result.rejected_separation + result.rejected_occupied
               + result.rejected_unknown,
             result.num_candidates);
  for (const auto& c : result.ranked)
    EXPECT_GE (c.separation, 100.f * kPi / 180.f - 1e-4f);
  EXPECT_GE (result.best.observed, 36u);
}

TEST (NextBestViewPlanner, EnclosedTargetIsObservedByNoView)
{
  auto source = std::make_shared<CellSetSource> (kRes);
  source->fill ({-3, -5, -2}, {2, 4, 7}, pcl::CellLabel::OTHER_OBJECT); // a closed box ...
  source->fill ({-1, -3, 0}, {0, 2, 5}, pcl::CellLabel::UNKNOWN);       // ... with unknown inside
  const auto cells = source->centres (pcl::CellLabel::UNKNOWN);
  ASSERT_EQ (cells.size (), 72u);
  for (const auto visibility : {pcl::UnknownVisibility::OCCLUDES, pcl::UnknownVisibility::TRANSPARENT})
  {
    pcl::NextBestViewPlanner planner;
    planner.setOccupancySource (source);
    planner.setResolution (kRes);
    planner.setBlockingCells (cells);
    planner.setTargetCenter (kTarget);
    planner.setUnknownVisibility (visibility);
    pcl::NextBestViewResult result;
    ASSERT_TRUE (planner.compute (result)) << planner.getLastError ();
    EXPECT_FALSE (result.found);
    EXPECT_EQ (result.best.observed, 0u);
    EXPECT_TRUE (result.best_observed_cells.empty ());
    EXPECT_NE (result.reason.find ("observes any of the 72 blocking cells"), std::string::npos)
      << result.reason;
    EXPECT_NE (result.reason.find ("cross an occupied cell"), std::string::npos) << result.reason;
    ASSERT_FALSE (result.ranked.empty ());
    for (const auto& c : result.ranked)
      EXPECT_EQ (c.observed, 0u);
    // No up vector: directions over the whole sphere.
    EXPECT_EQ (result.num_admissible, result.num_candidates);
    EXPECT_EQ (bruteForceCount (*source, kRes, result.ranked.front ().camera_to_map, cells, planner,
                                visibility == pcl::UnknownVisibility::OCCLUDES),
               0u);
  }
}

TEST (NextBestViewPlanner, EmptySourceHidesNothing)
{
  // A source that knows nothing: all space counts as empty, every candidate is admissible and
  // the best one sees every cell its cone holds (the 4 × 4 × 4 cells fit a 10° cone at 0.67 m).
  auto source = std::make_shared<CellSetSource> (kRes);
  std::vector<Eigen::Vector3f> cells;
  for (int i = -2; i < 2; ++i)
    for (int j = -2; j < 2; ++j)
      for (int k = -2; k < 2; ++k)
        cells.push_back (Eigen::Vector3f (i + 0.5f, j + 0.5f, k + 0.5f) * kRes);
  pcl::NextBestViewPlanner planner;
  planner.setOccupancySource (source);
  planner.setResolution (kRes);
  planner.setBlockingCells (cells);
  planner.setFieldOfViewHalfAngle (10.f * kPi / 180.f);
  planner.setUnknownVisibility (pcl::UnknownVisibility::TRANSPARENT);
  pcl::NextBestViewResult result;
  ASSERT_TRUE (planner.compute (result)) << planner.getLastError ();
  ASSERT_TRUE (result.found) << result.reason;
  EXPECT_EQ (result.num_admissible, result.num_candidates);
  EXPECT_EQ (result.best.observed, 64u);
  EXPECT_NEAR (result.best.radius, 0.5f + 0.5f / 3.f, 1e-5f); // ties go to the nearest sphere
  EXPECT_TRUE (result.current_views.empty ());
  EXPECT_FLOAT_EQ (result.best.separation, kPi);
}

TEST (NextBestViewPlanner, NoCameraInOccupiedOrUnknownSpace)
{
  // A slab z ∈ [0, 0.5) m over x, y ∈ [−2, 2) m with the blocking cells on top of it: every
  // candidate below z = 0.5 m is inside it (elevations from −90°).
  const float res = 0.05f;
  for (const auto label : {pcl::CellLabel::BACKGROUND, pcl::CellLabel::UNKNOWN})
  {
    auto source = std::make_shared<CellSetSource> (res);
    source->fill ({-40, -40, 0}, {39, 39, 9}, label);
    std::vector<Eigen::Vector3f> blocking;
    for (int i = -1; i <= 0; ++i)
      for (int j = -1; j <= 0; ++j)
      {
        source->set (i, j, 10, pcl::CellLabel::UNKNOWN);
        blocking.push_back (Eigen::Vector3f (i + 0.5f, j + 0.5f, 10.5f) * res);
      }
    pcl::NextBestViewPlanner planner;
    planner.setOccupancySource (source);
    planner.setResolution (res);
    planner.setBlockingCells (blocking);
    planner.setTargetCenter (Eigen::Vector3f (0.f, 0.f, 0.5f));
    planner.setUpVector (Eigen::Vector3f::UnitZ ());
    planner.setMinElevation (-0.5f * kPi);
    planner.setTopK (1000);
    pcl::NextBestViewResult result;
    ASSERT_TRUE (planner.compute (result)) << planner.getLastError ();
    ASSERT_TRUE (result.found) << result.reason;
    if (label == pcl::CellLabel::BACKGROUND)
    {
      EXPECT_GT (result.rejected_occupied, 0u);
      EXPECT_EQ (result.rejected_unknown, 0u);
    }
    else
    {
      EXPECT_EQ (result.rejected_occupied, 0u);
      EXPECT_GT (result.rejected_unknown, 0u);
    }
    EXPECT_EQ (result.ranked.size (), result.num_admissible);
    for (const auto& c : result.ranked)
    {
      const Eigen::Vector3f p = c.camera_to_map.translation ();
      EXPECT_EQ (source->labelAt (p, res), pcl::CellLabel::FREE) << p.transpose ();
    }
    // The top face of the 2 × 2 blocking cells is open to views from above.
    EXPECT_EQ (result.best.observed, 4u);
    EXPECT_GT (result.best.camera_to_map.translation ().z (), 0.5f);
  }
}

TEST (NextBestViewPlanner, ClearanceKeepsCamerasAwayFromObstacles)
{
  const auto source = wallScene ();
  pcl::NextBestViewPlanner planner = wallPlanner (source);
  // Candidates whose 0.6 m ball holds a wall, floor or block cell are rejected (the spheres'
  // radii are 0.67, 1.0 and 1.33 m: many are nearer than that to the floor or the wall).
  planner.setCameraClearance (0.6f);
  planner.setTopK (1000);
  pcl::NextBestViewResult result;
  ASSERT_TRUE (planner.compute (result)) << planner.getLastError ();
  EXPECT_GT (result.rejected_occupied, 0u);
  EXPECT_GT (result.num_admissible, 0u);
  EXPECT_EQ (result.ranked.size (), result.num_admissible);
  for (const auto& c : result.ranked)
    EXPECT_GT (source->distanceToNonFree (c.camera_to_map.translation ()), 0.6f - 1e-4f);
}

TEST (NextBestViewPlanner, BadInputIsNamed)
{
  const auto source = wallScene ();
  auto expect_error = [] (pcl::NextBestViewPlanner planner, const std::string& words)
  {
    pcl::NextBestViewResult result;
    EXPECT_FALSE (planner.compute (result));
    EXPECT_NE (planner.getLastError ().find (words), std::string::npos)
      << "expected '" << words << "' in: " << planner.getLastError ();
  };
  const float nan = std::numeric_limits<float>::quiet_NaN ();
  {
    pcl::NextBestViewPlanner p = wallPlanner (source);
    p.setOccupancySource (nullptr);
    expect_error (p, "no occupancy source");
  }
  {
    pcl::NextBestViewPlanner p = wallPlanner (source);
    p.setBlockingCells ({});
    expect_error (p, "no blocking cells");
  }
  {
    pcl::NextBestViewPlanner p = wallPlanner (source);
    auto cells = source->centres (pcl::CellLabel::UNKNOWN);
    cells[3].y () = nan;
    p.setBlockingCells (cells);
    expect_error (p, "blocking cell 3");
  }
  {
    pcl::NextBestViewPlanner p = wallPlanner (source);
    p.setTargetCenter (Eigen::Vector3f (0.f, nan, 0.f));
    expect_error (p, "target centre");
  }
  for (const auto& range : {std::pair<float, float> (1.5f, 0.5f), {1.f, 1.f}, {0.f, 1.f}, {0.5f, nan}})
  {
    pcl::NextBestViewPlanner p = wallPlanner (source);
    p.setSensorRange (range.first, range.second);
    expect_error (p, "sensor range");
  }
  for (const float r : {0.f, -0.01f, nan})
  {
    pcl::NextBestViewPlanner p = wallPlanner (source);
    p.setResolution (r);
    expect_error (p, "resolution");
  }
  for (const float a : {-0.1f, 0.5f * kPi, nan})
  {
    pcl::NextBestViewPlanner p = wallPlanner (source);
    p.setFieldOfViewHalfAngle (a);
    expect_error (p, "half-angle");
  }
  {
    pcl::NextBestViewPlanner p = wallPlanner (source);
    p.setIntrinsics (pcl::CameraIntrinsics ());
    expect_error (p, "intrinsics");
  }
  {
    pcl::NextBestViewPlanner p = wallPlanner (source);
    p.setUpVector (Eigen::Vector3f (0.f, 0.f, nan));
    expect_error (p, "up vector");
  }
  {
    pcl::NextBestViewPlanner p = wallPlanner (source);
    p.setMinElevation (2.f);
    expect_error (p, "minimum elevation");
  }
  {
    pcl::NextBestViewPlanner p = wallPlanner (source);
    p.setCurrentCameraPositions ({Eigen::Vector3f (nan, 0.f, 0.f)});
    expect_error (p, "current camera position 0");
  }
  {
    pcl::NextBestViewPlanner p = wallPlanner (source);
    p.setNumRadii (0);
    expect_error (p, "radii");
  }
  {
    pcl::NextBestViewPlanner p = wallPlanner (source);
    p.setNumDirections (0);
    expect_error (p, "directions");
  }
  {
    pcl::NextBestViewPlanner p = wallPlanner (source);
    p.setTopK (0);
    expect_error (p, "top-k");
  }
  {
    pcl::NextBestViewPlanner p = wallPlanner (source);
    p.setCameraClearance (-1.f);
    expect_error (p, "clearance");
  }
  {
    pcl::NextBestViewPlanner p = wallPlanner (source);
    p.setMaxGridCells (1000);
    expect_error (p, "more than the limit");
  }
  {
    // A source query that fails (this double refuses another resolution) is reported.
    pcl::NextBestViewPlanner p = wallPlanner (source);
    p.setResolution (0.03f);
    expect_error (p, "could not list the cells");
  }
  // After a failure, a good run clears the error.
  pcl::NextBestViewPlanner p = wallPlanner (source);
  p.setTopK (0);
  pcl::NextBestViewResult result;
  EXPECT_FALSE (p.compute (result));
  p.setTopK (3);
  EXPECT_TRUE (p.compute (result));
  EXPECT_TRUE (p.getLastError ().empty ());
}

// ------------------------------------------------------------------ the fused simulator shelf

TEST (NextBestViewPlanner, FusedSimulatorShelfGetsAViewThatSeesMoreUnknownCells)
{
  pcl::SimulatorFrameSource source; // the default shelf scene, three robot camera views
  ASSERT_TRUE (source.open ()) << source.getLastError ();
  const auto scene = source.getScene ();
  ASSERT_TRUE (scene);
  const float res = 0.01f; // the pipeline's defaults: background TSDF and collision map at 1 cm
  pcl::MultiTSDFMapParameters map;
  map.background.voxel_size = res;
  map.background.truncation_distance = 4.f * res;
  map.background.max_depth = 3.f;
  map.instance = map.background;
  map.instance.voxel_size = 0.005f;
  map.instance.truncation_distance = 0.02f;
  map.label_mode = pcl::InstanceLabelMode::CONSISTENT_IDS;
  pcl::LabelledSceneModel model (map);
  std::vector<Eigen::Vector3f> cameras;
  pcl::SensorFrame frame;
  while (source.next (frame))
    if (model.integrate (frame.cloud, frame.intrinsics, frame.camera_to_map))
      cameras.push_back (frame.camera_to_map.translation ());
  ASSERT_EQ (cameras.size (), 3u);
  model.setUpVector (Eigen::Vector3f::UnitZ ());
  pcl::SceneObjects found;
  ASSERT_TRUE (model.findObjects (found)) << model.getLastError ();
  const pcl::PipelineObject* target = nullptr;
  for (const auto& o : found.objects)
    if (o.id == scene->target_id)
      target = &o;
  ASSERT_TRUE (target) << "the designated target " << scene->target_id << " is not an object of the map";
  pcl::OccupancySource::ConstPtr occupancy;
  ASSERT_TRUE (model.getOccupancySource (*target, occupancy)) << model.getLastError ();

  // The unknown cells about the target, where the palm of a posture goes (reach ~0.1 m).
  Eigen::AlignedBox3f box = target->bounds;
  box.min () -= Eigen::Vector3f::Constant (0.1f);
  box.max () += Eigen::Vector3f::Constant (0.1f);
  std::vector<pcl::OccupancyCell> cells;
  ASSERT_TRUE (occupancy->getCells (box, res, true, cells));
  std::vector<Eigen::Vector3f> unknown;
  for (const auto& c : cells)
    if (c.label == pcl::CellLabel::UNKNOWN)
      unknown.push_back ((c.index.cast<float> () + Eigen::Vector3f::Constant (0.5f)) * res);
  std::printf ("%zu cells about the target, %zu of them unknown\n", cells.size (), unknown.size ());
  ASSERT_GT (unknown.size (), 100u) << "three views leave unknown space about the target";

  const Eigen::Vector3f centre = scene->object (scene->target_id)->primitive.center;
  for (const auto visibility : {pcl::UnknownVisibility::TRANSPARENT, pcl::UnknownVisibility::OCCLUDES})
  {
    pcl::NextBestViewPlanner planner;
    planner.setOccupancySource (occupancy);
    planner.setResolution (res);
    planner.setBlockingCells (unknown);
    planner.setTargetCenter (centre);
    planner.setUpVector (Eigen::Vector3f::UnitZ ());
    planner.setCurrentCameraPositions (cameras);
    planner.setUnknownVisibility (visibility);
    pcl::NextBestViewResult result;
    const auto start = std::chrono::steady_clock::now ();
    ASSERT_TRUE (planner.compute (result)) << planner.getLastError ();
    std::printf (
      "planned in %.0f ms\n",
      std::chrono::duration<double, std::milli> (std::chrono::steady_clock::now () - start).count ());
    if (visibility == pcl::UnknownVisibility::OCCLUDES && !result.found)
    {
      // The TSDF maps certify free space per 8³-voxel block only, so after three views nearly
      // all the space about the target reads unknown and hides every blocking cell from every
      // view: an answer, not a failure, and the reason says so.
      std::printf ("unknown occludes: no view (%s)\n", result.reason.c_str ());
      EXPECT_GT (result.sights.occluded_unknown, 0u);
      EXPECT_NE (result.reason.find ("unknown space hides them"), std::string::npos) << result.reason;
      continue;
    }
    ASSERT_TRUE (result.found) << result.reason;
    const Eigen::Vector3f p = result.best.camera_to_map.translation ();
    std::size_t current_best = 0;
    for (const auto& c : result.current_views)
      current_best = std::max (current_best, c.observed);
    std::printf (
      "%s: best view at (%.2f, %.2f, %.2f), %.2f m from the target, sees %zu of %zu cells (%.1f %%); "
      "the current cameras see at most %zu; %zu of %zu candidates admissible (%zu in occupied, %zu in "
      "unknown space)\n",
      visibility == pcl::UnknownVisibility::OCCLUDES ? "unknown occludes" : "unknown transparent", p.x (),
      p.y (), p.z (), (p - centre).norm (), result.best.observed, result.num_blocking_cells,
      100.f * result.best.observed_share, current_best, result.num_admissible, result.num_candidates,
      result.rejected_occupied, result.rejected_unknown);
    EXPECT_GE ((p - centre).norm (), planner.getMinDepth ());
    EXPECT_LE ((p - centre).norm (), planner.getMaxDepth ());
    const pcl::CellLabel at = occupancy->labelAt (p, res);
    EXPECT_TRUE (at == pcl::CellLabel::FREE
                 || (at == pcl::CellLabel::UNKNOWN && !occupancy->bounds ().contains (p)))
      << "the camera is in a " << pcl::cellLabelName (at) << " cell";
    EXPECT_GE (p.z (), centre.z ()) << "no view from below the target";
    EXPECT_GT (result.best.observed, current_best);

    // Every 50th blocking cell, by dense sampling of the line of sight with the source's own
    // labelAt() (unknown cells outside the bounds do not occlude), against the planner's verdict.
    const bool occludes = visibility == pcl::UnknownVisibility::OCCLUDES;
    const Eigen::AlignedBox3f bounds = occupancy->bounds ();
    auto label_of = [&] (const Eigen::Vector3i& c)
    {
      const Eigen::Vector3f centre_of_cell = (c.cast<float> () + Eigen::Vector3f::Constant (0.5f)) * res;
      const pcl::CellLabel l = occupancy->labelAt (centre_of_cell, res);
      return l == pcl::CellLabel::UNKNOWN && !bounds.contains (centre_of_cell) ? pcl::CellLabel::FREE : l;
    };
    std::vector<char> planner_sees (unknown.size (), 0);
    for (const std::size_t i : result.best_observed_cells)
      planner_sees[i] = 1;
    std::size_t checked = 0, agree = 0;
    for (std::size_t i = 0; i < unknown.size (); i += 50, ++checked)
      agree += bruteForceSees (label_of, res, result.best.camera_to_map, unknown[i], planner.getMinDepth (),
                               planner.getMaxDepth (), planner.getIntrinsics (), occludes)
                   == (planner_sees[i] != 0)
                 ? 1
                 : 0;
    std::printf ("dense sampling agrees on %zu of %zu cells\n", agree, checked);
    EXPECT_EQ (agree, checked);
  }
}
