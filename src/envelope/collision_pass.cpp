// The collision pass (paper Sec. III-C), in named steps:
//
// 1. Broad phase through the collision map's grown footprints (a solid is listed for a cell
//    when it comes within √3·R of the bin holding the cell's centre): target cells first, as
//    contact candidates only come from them; then the other cells, skipping the runs of samples
//    that have no grown contact (they cannot become valid; their states stay partial).
// 2. Narrow phase for every sample with grown contact: the cells its footprints list, tested
//    exactly — the palm box against each cell's real cube (or the finer cells it holds,
//    OccupancySource::getSubCells()) by separating axes, the finger sweep against each cube's
//    circumscribed sphere — so that palm hits and opening bounds come from the cells, not from
//    the grown footprints.
// 3. Exact contact: a remaining candidate keeps its contact only when a finger box, shrunk by
//    the contact inset, sweeps one of the target's surface points.
// 4. The unknown cells that block samples which would be valid if unknown space were free.
//
// Occupied and unknown cells are kept apart throughout (palm bits 1 and 2, two q_max bounds),
// so that a sample blocked only by unknown space says so.
#include <pcl_grasp_envelope/common/cell_key.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_estimation.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "collision_pass_rows.h"
#include "exact_cell_tests.h"

namespace pcl
{
namespace grasp_envelope
{
namespace detail
{
namespace
{

constexpr std::uint32_t kNoKey = std::numeric_limits<std::uint32_t>::max ();

// A necessary condition for GripperModel::fingerCoverIntervals (p, margin) > 0, cheap enough to
// reject most (sample, point) pairs of the exact contact test before the exact test: the point
// must lie in the x slab of the fingers, within reach of a finger base, and (away from the base)
// within the angular range the finger rectangle sweeps. Never rejects a covered point.
struct FingerSweepBound
{
  float half_width, base, along, across, phi_lo, phi_hi, margin;

  FingerSweepBound (const GripperModel& g, float m) :
    half_width (0.5f * g.getFingerWidth () + m), base (g.getFingerBaseOffset ()),
    along (g.getFingerLength () + m), across (0.5f * g.getFingerThickness () + m),
    phi_lo (-g.getFingerParallelOpening ()), phi_hi (g.getOpeningMax () - g.getFingerParallelOpening ()),
    margin (m)
  {
  }

  bool mayCover (const Eigen::Vector3f& p) const
  {
    if (!(std::abs (p.x ()) <= half_width))
      return false;
    const float reach2 = along * along + across * across;
    for (const float side : {1.f, -1.f})
    {
      const float vy = side * p.y () - base, vz = p.z ();
      const float rho2 = vy * vy + vz * vz;
      if (rho2 > reach2 * 1.0001f)
        continue;
      // Behind the base only within the margin: then the angle says nothing.
      if (rho2 <= (margin * margin + across * across) * 1.0001f)
        return true;
      const float rho = std::sqrt (rho2);
      const float dmax = std::asin (std::min (1.f, across / rho)) + 1e-4f;
      const float beta = std::atan2 (vy, vz);
      for (const float turn : {0.f, 6.2831853f, -6.2831853f})
        if (beta + turn >= phi_lo - dmax && beta + turn <= phi_hi + dmax)
          return true;
    }
    return false;
  }
};

// What the narrow phase learns about one sample: palm bits (1 occupied, 2 unknown) and the exact
// opening bounds, radians.
struct ExactSample
{
  std::uint8_t palm = 0;
  float qlo = 0.f, qhi = 0.f, qhi_unknown = 0.f;
};

// One cube the narrow phase tests: map-frame centre, half edge and CellFlags.
struct Cube
{
  Eigen::Vector3f centre;
  float half;
  std::uint8_t flags;
  bool coarse; // a whole coarse cell (its finger test is refined over its children)
};

class Pass
{
public:
  Pass (const CollisionMap& map, const Eigen::Isometry3f& primitive_in_map,
        const std::vector<FlaggedCell>& cells, const CollisionPassPolicy& policy) :
    map_ (map),
    cells_ (cells), policy_ (policy), n1_ (map.getStepCount ()), postures_ (map.getPostureCount ()),
    row_ (2 * static_cast<std::size_t> (map.getStepCount ())),
    rows_ (static_cast<std::size_t> (map.getPostureCount ()) * row_), live_ (postures_, 1),
    to_primitive_ (primitive_in_map.inverse ()), res_ (map.getResolution ()),
    q_open_ (map.getGripper ().getOpeningMax ()), cell_key_ (cells.size (), kNoKey),
    cell_step_ (cells.size (), 0), poses_ (map.getPrimitive (), static_cast<std::size_t> (postures_) * n1_)
  {
    stats_.cells = cells.size ();
  }

  void broadPhase ();
  void narrowPhase (const SubCellProvider& sub_cells);
  void writeStates (std::vector<GraspSampleState>& states);
  void certifyContact (const std::vector<Eigen::Vector3f>& target_points,
                       std::vector<GraspSampleState>& states);
  void listBlockingUnknown (const std::vector<GraspSampleState>& states, std::vector<std::size_t>& blocking);
  const CollisionPassStats& stats () const { return stats_; }

private:
  std::size_t samples () const { return static_cast<std::size_t> (postures_) * n1_; }
  Eigen::Vector3f cellCentre (const Eigen::Vector3i& index) const
  {
    return (index.cast<float> ().array () + 0.5f) * res_;
  }
  std::size_t stateIndex (std::size_t c) const
  {
    const int dims2 = map_.getPrimitive ().getDimensions ()[2];
    const std::size_t p = c / n1_, j = c % n1_;
    return ((p / dims2) * n1_ + j) * dims2 + p % dims2;
  }
  bool lookupCell (std::size_t n);
  void applyCells (bool targets, const RowMask* alive);
  void markLivePostures (RowMask& alive);
  void markCandidates ();
  std::vector<std::size_t> cellsTouchingCandidates () const;
  void cubesOf (std::size_t n, const SubCells& sub, std::size_t slot, std::vector<Cube>& cubes) const;
  void testCell (std::size_t n, const std::vector<Cube>& cubes);
  void testPalm (std::size_t c, const Cube& whole, const std::vector<Cube>& cubes, SampleSolidTests& tests);
  void testFingers (std::size_t c, const Cube& whole, const std::vector<Cube>& cubes,
                    SampleSolidTests& tests);
  bool unknownBlocks (std::size_t n, const std::vector<std::uint8_t>& blocked, SampleSolidTests& tests);
  const Eigen::Isometry3f& toGripper (std::size_t c) { return poses_.toGripper (c, c / n1_, c % n1_); }

  const CollisionMap& map_;
  const std::vector<FlaggedCell>& cells_;
  CollisionPassPolicy policy_;
  int n1_, postures_;
  std::size_t row_;
  SampleRows rows_;
  std::vector<std::uint8_t> live_;
  Eigen::Isometry3f to_primitive_;
  float res_, q_open_;
  std::vector<std::uint32_t> cell_key_;
  std::vector<std::uint16_t> cell_step_;
  SamplePoseCache poses_;
  CollisionPassStats stats_;
  // narrow phase, per sample c = posture · n1 + j
  std::vector<std::uint8_t> candidate_;
  std::vector<ExactSample> exact_;
  std::vector<int> candidates_in_;        // per posture
  std::vector<std::uint8_t> contact_try_; // after writeStates(): candidates of the exact contact test
  std::vector<std::uint8_t> confirmed_;   // after certifyContact()
};

bool
Pass::lookupCell (std::size_t n)
{
  std::uint32_t key;
  int t;
  if (!map_.lookup (to_primitive_ * cellCentre (cells_[n].index), key, t))
    return false;
  cell_key_[n] = key;
  cell_step_[n] = static_cast<std::uint16_t> (t);
  ++stats_.cells_in_reach;
  stats_.target_cells += (cells_[n].flags & CELL_TARGET) ? 1 : 0;
  stats_.unknown_cells += (cells_[n].flags & CELL_UNKNOWN) ? 1 : 0;
  return true;
}

void
Pass::applyCells (bool targets, const RowMask* alive)
{
  for (std::size_t n = 0; n < cells_.size (); ++n)
  {
    if (((cells_[n].flags & CELL_TARGET) != 0) != targets || !lookupCell (n))
      continue;
    const std::uint32_t key = cell_key_[n];
    stats_.runs_visited
      += applyCellRules (cells_[n].flags, policy_.palm_unknown_occupied, policy_.fingers_unknown_occupied,
                         map_.palmRuns (key), map_.fingerRuns (key), cell_step_[n], n1_, row_, live_,
                         map_.getOpeningLo (), map_.getOpeningHi (), rows_, alive);
  }
}

// After the target cells, a sample without (grown) contact can never become valid: the other
// cells skip the runs that cover no such sample, and a posture without such a sample is not live
// at all. (The grown palm does not decide here: the narrow phase may free it.)
void
Pass::markLivePostures (RowMask& alive)
{
  for (int p = 0; p < postures_; ++p)
  {
    const std::uint8_t* ct = rows_.contact.data () + p * row_;
    bool any = false;
    for (int j = 0; j < n1_; ++j)
      if ((ct[j] | ct[j + n1_]) != 0)
      {
        alive.set (p, j);
        alive.set (p, j + n1_);
        any = true;
      }
    live_[p] = any ? 1 : 0;
  }
}

void
Pass::broadPhase ()
{
  applyCells (true, nullptr);
  RowMask alive (postures_, row_);
  markLivePostures (alive);
  applyCells (false, &alive);
}

// The narrow phase's samples: those with grown contact.
void
Pass::markCandidates ()
{
  candidate_.assign (samples (), 0);
  candidates_in_.assign (postures_, 0);
  exact_.assign (samples (), ExactSample{0, 0.f, q_open_, q_open_});
  for (int p = 0; p < postures_; ++p)
  {
    if (!live_[p])
      continue;
    const std::size_t base = static_cast<std::size_t> (p) * row_;
    for (int j = 0; j < n1_; ++j)
      if ((rows_.contact[base + j] | rows_.contact[base + j + n1_]) != 0)
      {
        candidate_[static_cast<std::size_t> (p) * n1_ + j] = 1;
        ++candidates_in_[p];
        ++stats_.exact_candidates;
      }
  }
}

std::vector<std::size_t>
Pass::cellsTouchingCandidates () const
{
  std::vector<std::size_t> needed;
  const auto touches = [&] (const auto& runs, int t)
  {
    for (auto r = runs.first; r != runs.second; ++r)
    {
      if (candidates_in_[r->posture] == 0)
        continue;
      bool hit = false;
      forRunSamples (*r, t, n1_, [&] (std::size_t c, int) { hit = hit || candidate_[c] != 0; });
      if (hit)
        return true;
    }
    return false;
  };
  for (std::size_t n = 0; n < cells_.size (); ++n)
  {
    if (cell_key_[n] == kNoKey)
      continue;
    const bool unknown_only = (cells_[n].flags & (CELL_TARGET | CELL_OBSTACLE)) == 0;
    if (unknown_only && !policy_.palm_unknown_occupied && !policy_.fingers_unknown_occupied)
      continue;
    if (touches (map_.palmRuns (cell_key_[n]), cell_step_[n])
        || touches (map_.fingerRuns (cell_key_[n]), cell_step_[n]))
      needed.push_back (n);
  }
  return needed;
}

// The cubes that stand for cell n: its fine cells when it has any, else the cell itself.
void
Pass::cubesOf (std::size_t n, const SubCells& sub, std::size_t slot, std::vector<Cube>& cubes) const
{
  cubes.clear ();
  const std::uint32_t b = slot < sub.begin.size () - 1 ? sub.begin[slot] : 0;
  const std::uint32_t e = slot < sub.begin.size () - 1 ? sub.begin[slot + 1] : 0;
  if (b == e)
  {
    cubes.push_back ({cellCentre (cells_[n].index), 0.5f * res_, cells_[n].flags, true});
    return;
  }
  const float fine = res_ / static_cast<float> (sub.subdivision);
  for (std::uint32_t i = b; i < e; ++i)
    cubes.push_back (
      {(sub.cells[i].index.cast<float> ().array () + 0.5f) * fine, 0.5f * fine, sub.cells[i].flags, false});
}

// The cell's cubes against one sample's palm: the cell's own cube first (when it holds finer
// ones), which rejects them all at once when the palm misses it.
void
Pass::testPalm (std::size_t c, const Cube& whole, const std::vector<Cube>& cubes, SampleSolidTests& tests)
{
  ExactSample& s = exact_[c];
  if (!whole.coarse || cubes.size () > 1 || !cubes.front ().coarse)
  {
    ++stats_.exact_box_tests;
    if (!tests.palmHits (whole.centre, whole.half))
      return;
  }
  for (const Cube& q : cubes)
  {
    const bool solid = (q.flags & (CELL_TARGET | CELL_OBSTACLE)) != 0;
    if (s.palm & 1)
      return;
    if (!solid && (!policy_.palm_unknown_occupied || (s.palm & 2)))
      continue;
    ++stats_.exact_box_tests;
    if (tests.palmHits (q.centre, q.half))
      s.palm |= solid ? 1 : 2;
  }
}

// The cell's cubes against one sample's fingers. With finer cubes, the cell's own hull first:
// no finger reaching the cell rejects them all, and a cube can only move a bound the cell's hull
// can (an obstacle's opening at least the cell's lowest, a target's at most its highest).
void
Pass::testFingers (std::size_t c, const Cube& whole, const std::vector<Cube>& cubes, SampleSolidTests& tests)
{
  ExactSample& s = exact_[c];
  OpeningInterval hull, cell{0.f, q_open_};
  const bool split = cubes.size () > 1 || !cubes.front ().coarse;
  if (split)
  {
    ++stats_.exact_box_tests;
    if (!tests.fingerHull (whole.centre, whole.half, cell))
      return;
  }
  for (const Cube& q : cubes)
  {
    const bool target = (q.flags & CELL_TARGET) != 0, obstacle = (q.flags & CELL_OBSTACLE) != 0;
    const bool unknown = !target && !obstacle && policy_.fingers_unknown_occupied;
    if (s.palm & 1)
      return;
    if (!target && !obstacle && !unknown)
      continue;
    if (split && !(target && cell.hi > s.qlo) && !(obstacle && cell.lo < s.qhi)
        && !(unknown && cell.lo < s.qhi_unknown))
      continue;
    ++stats_.exact_box_tests;
    if (!(q.coarse ? tests.fingerHullRefined (q.centre, q.half, hull)
                   : tests.fingerHull (q.centre, q.half, hull)))
      continue;
    if (target)
      s.qlo = std::max (s.qlo, hull.hi);
    if (obstacle)
      s.qhi = std::min (s.qhi, hull.lo);
    if (unknown)
      s.qhi_unknown = std::min (s.qhi_unknown, hull.lo);
  }
}

void
Pass::testCell (std::size_t n, const std::vector<Cube>& cubes)
{
  const std::uint32_t key = cell_key_[n];
  const int t = cell_step_[n];
  const Eigen::Isometry3f& to_primitive = to_primitive_;
  SampleSolidTests tests (map_.getGripper ());
  const auto forCandidates = [&] (const auto& runs, auto&& test)
  {
    for (auto r = runs.first; r != runs.second; ++r)
    {
      if (candidates_in_[r->posture] == 0)
        continue;
      forRunSamples (*r, t, n1_,
                     [&] (std::size_t c, int)
                     {
                       if (!candidate_[c] || (exact_[c].palm & 1))
                         return;
                       tests.setSample (toGripper (c) * to_primitive);
                       test (c);
                     });
    }
  };
  const Cube whole{cellCentre (cells_[n].index), 0.5f * res_, cells_[n].flags, true};
  forCandidates (map_.palmRuns (key), [&] (std::size_t c) { testPalm (c, whole, cubes, tests); });
  forCandidates (map_.fingerRuns (key), [&] (std::size_t c) { testFingers (c, whole, cubes, tests); });
}

void
Pass::narrowPhase (const SubCellProvider& sub_cells)
{
  markCandidates ();
  if (stats_.exact_candidates == 0)
    return;
  const std::vector<std::size_t> needed = cellsTouchingCandidates ();
  SubCells sub;
  sub.begin.assign (1, 0);
  if (sub_cells)
    sub_cells (needed, sub);
  if (sub.begin.size () != needed.size () + 1)
    sub.begin.assign (needed.size () + 1, 0); // no detail: every cell is its own cube
  stats_.exact_cells = needed.size ();
  stats_.sub_cells = sub.cells.size ();
  std::vector<Cube> cubes;
  // Target cells, then obstacles, then unknown cells: a palm hit found early saves the rest.
  for (const std::uint8_t order : {CELL_TARGET, CELL_OBSTACLE, CELL_UNKNOWN})
    for (std::size_t i = 0; i < needed.size (); ++i)
    {
      const std::size_t n = needed[i];
      const std::uint8_t f = cells_[n].flags;
      const std::uint8_t first
        = (f & CELL_TARGET) ? CELL_TARGET : ((f & CELL_OBSTACLE) ? CELL_OBSTACLE : CELL_UNKNOWN);
      if (first != order)
        continue;
      cubesOf (n, sub, i, cubes);
      testCell (n, cubes);
    }
}

void
Pass::writeStates (std::vector<GraspSampleState>& states)
{
  states.assign (map_.getPrimitive ().size (), GraspSampleState (q_open_));
  contact_try_.assign (samples (), 0);
  for (std::size_t c = 0; c < samples (); ++c)
  {
    const std::size_t a = (c / n1_) * row_ + c % n1_, b = a + n1_;
    GraspSampleState& s = states[stateIndex (c)];
    s.target_contact = (rows_.contact[a] | rows_.contact[b]) != 0;
    std::uint8_t palm;
    float lo, hi_occ, hi_unknown;
    if (!candidate_.empty () && candidate_[c])
    {
      const ExactSample& e = exact_[c];
      palm = e.palm;
      lo = e.qlo;
      hi_occ = e.qhi;
      hi_unknown = e.qhi_unknown;
      const bool grown_palm = ((rows_.palm[a] | rows_.palm[b]) & 1) != 0;
      stats_.palm_freed += grown_palm && !(palm & 1) ? 1 : 0;
    }
    else
    {
      palm = rows_.palm[a] | rows_.palm[b];
      lo = map_.openingOfLevel (std::max (rows_.qlo[a], rows_.qlo[b]));
      hi_occ = map_.openingOfLevel (std::min (rows_.qhi[a], rows_.qhi[b]));
      hi_unknown = map_.openingOfLevel (std::min (rows_.qhi_unknown[a], rows_.qhi_unknown[b]));
    }
    const float hi = std::min (hi_occ, hi_unknown);
    s.palm_collision = palm != 0;
    s.palm_unknown = palm == 2;
    s.q_min = lo;
    s.q_max = hi;
    s.fingers_unknown = lo >= hi && lo < hi_occ;
    // valid but for unknown space: the exact contact test decides these too, so that the
    // diagnosis counts only samples that unknown space really blocks
    contact_try_[c] = s.target_contact && !(palm & 1) && lo < hi_occ;
  }
}

// A candidate keeps its contact only when a finger box, shrunk by the contact inset, sweeps one
// of the target's surface points (at some opening; every such opening lies below q_min, so
// closing from (q_min, q_max) meets the point). The points are grouped by scene cell and tested
// through the finger runs of their cell, which list every sample that can touch them.
void
Pass::certifyContact (const std::vector<Eigen::Vector3f>& target_points,
                      std::vector<GraspSampleState>& states)
{
  confirmed_.assign (samples (), 0);
  std::vector<int> open_in (postures_, 0);
  std::size_t open = 0;
  for (std::size_t c = 0; c < samples (); ++c)
  {
    open_in[c / n1_] += contact_try_[c];
    open += contact_try_[c];
  }
  const GripperModel& gripper = map_.getGripper ();
  stats_.target_points = target_points.size ();
  std::vector<std::pair<std::uint64_t, std::uint32_t>> by_cell; // (cell key, point index)
  by_cell.reserve (target_points.size ());
  const float inv_res = 1.f / res_;
  for (std::size_t n = 0; n < target_points.size () && open > 0; ++n)
  {
    const Eigen::Vector3i index = (target_points[n] * inv_res).array ().floor ().cast<int> ();
    if (cellKeyInRange (index))
      by_cell.emplace_back (packCellKey (index), static_cast<std::uint32_t> (n));
  }
  std::sort (by_cell.begin (), by_cell.end ());
  std::vector<Eigen::Vector3f> local; // the cell's points, primitive frame
  const FingerSweepBound cell_bound (gripper, 0.5f * std::sqrt (3.f) * res_ * 1.001f),
    point_bound (gripper, 0.f);
  OpeningInterval hull;
  for (std::size_t a = 0; a < by_cell.size () && open > 0;)
  {
    std::size_t b = a;
    while (b < by_cell.size () && by_cell[b].first == by_cell[a].first)
      ++b;
    const Eigen::Vector3f local_centre = to_primitive_ * cellCentre (unpackCellKey (by_cell[a].first));
    std::uint32_t key;
    int t;
    if (map_.lookup (local_centre, key, t))
    {
      local.clear ();
      for (std::size_t m = a; m < b; ++m)
        local.push_back (to_primitive_ * target_points[by_cell[m].second]);
      const auto [rb, re] = map_.fingerRuns (key);
      for (auto r = rb; r != re && open > 0; ++r)
      {
        if (open_in[r->posture] == 0)
          continue;
        forRunSamples (*r, t, n1_,
                       [&] (std::size_t c, int)
                       {
                         if (!contact_try_[c] || confirmed_[c])
                           return;
                         const Eigen::Isometry3f& to_gripper = toGripper (c);
                         // No point of the cell lies in the sweep when its centre is farther
                         // than the cell's half diagonal from it: one test rejects the cell.
                         if (!cell_bound.mayCover (to_gripper * local_centre))
                           return;
                         for (const Eigen::Vector3f& q : local)
                         {
                           const Eigen::Vector3f g = to_gripper * q;
                           if (!point_bound.mayCover (g))
                             continue;
                           ++stats_.exact_contact_tests;
                           if (gripper.fingerCoverHull (g, -policy_.contact_inset, hull))
                           {
                             confirmed_[c] = 1;
                             --open;
                             --open_in[r->posture];
                             return;
                           }
                         }
                       });
      }
    }
    a = b;
  }
  for (std::size_t c = 0; c < samples (); ++c)
    if (contact_try_[c] && !confirmed_[c])
    {
      states[stateIndex (c)].target_contact = false;
      ++stats_.contacts_rejected;
    }
}

// Whether unknown cell n (tested as its own cube) hits a sample of \a blocked (bit 1: blocked by
// unknown palm cells, bit 2: by unknown cells below q_min): an unknown cube in its palm, or one
// that a finger sweeps at an opening no larger than the sample's q_min.
bool
Pass::unknownBlocks (std::size_t n, const std::vector<std::uint8_t>& blocked, SampleSolidTests& tests)
{
  const std::uint32_t key = cell_key_[n];
  const int t = cell_step_[n];
  const Eigen::Vector3f centre = cellCentre (cells_[n].index);
  bool blocks = false;
  OpeningInterval hull;
  if (policy_.palm_unknown_occupied)
    for (auto [r, e] = map_.palmRuns (key); r != e && !blocks; ++r)
      forRunSamples (*r, t, n1_,
                     [&] (std::size_t c, int)
                     {
                       if (blocks || !(blocked[c] & 1))
                         return;
                       tests.setSample (toGripper (c) * to_primitive_);
                       blocks = tests.palmHits (centre, 0.5f * res_);
                     });
  if (policy_.fingers_unknown_occupied)
    for (auto [r, e] = map_.fingerRuns (key); r != e && !blocks; ++r)
      forRunSamples (*r, t, n1_,
                     [&] (std::size_t c, int)
                     {
                       if (blocks || !(blocked[c] & 2))
                         return;
                       tests.setSample (toGripper (c) * to_primitive_);
                       blocks
                         = tests.fingerHullRefined (centre, 0.5f * res_, hull) && hull.lo <= exact_[c].qlo;
                     });
  return blocks;
}

void
Pass::listBlockingUnknown (const std::vector<GraspSampleState>& states, std::vector<std::size_t>& blocking)
{
  blocking.clear ();
  std::vector<std::uint8_t> blocked (samples (), 0);
  bool any = false;
  for (std::size_t c = 0; c < samples (); ++c)
  {
    if (!confirmed_[c])
      continue;
    const GraspSampleState& s = states[stateIndex (c)];
    blocked[c] = (s.palm_unknown ? 1 : 0) | (s.fingers_unknown ? 2 : 0);
    any = any || blocked[c] != 0;
  }
  if (!any)
    return;
  SampleSolidTests tests (map_.getGripper ());
  for (std::size_t n = 0; n < cells_.size (); ++n)
    if (cells_[n].flags == CELL_UNKNOWN && cell_key_[n] != kNoKey && unknownBlocks (n, blocked, tests))
      blocking.push_back (n);
}

} // namespace

void
collisionPass (const CollisionMap& map, const Eigen::Isometry3f& primitive_in_map,
               const std::vector<FlaggedCell>& cells, const std::vector<Eigen::Vector3f>& target_points,
               const CollisionPassPolicy& policy, const SubCellProvider& sub_cells,
               std::vector<GraspSampleState>& states, CollisionPassStats* stats,
               std::vector<std::size_t>* blocking_unknown)
{
  Pass pass (map, primitive_in_map, cells, policy);
  pass.broadPhase ();
  pass.narrowPhase (sub_cells);
  pass.writeStates (states);
  pass.certifyContact (target_points, states);
  if (blocking_unknown)
    pass.listBlockingUnknown (states, *blocking_unknown);
  if (stats)
    *stats = pass.stats ();
}

} // namespace detail
} // namespace grasp_envelope
} // namespace pcl
