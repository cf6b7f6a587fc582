#include <pcl_grasp_envelope/common/cell_key.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_estimation.h>
#include <pcl_grasp_envelope/envelope/impl/grasp_envelope_estimation.hpp>

#include <pcl/point_types.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

Eigen::AlignedBox3f
pcl::grasp_envelope::detail::reachRegion (const CollisionMap& map, const Eigen::Isometry3f& primitive_in_map)
{
  const float r = map.getReachRadius ();
  const Eigen::Vector2f z = map.getReachHeights ();
  Eigen::AlignedBox3f box;
  for (int i = 0; i < 8; ++i)
    box.extend (primitive_in_map
                * Eigen::Vector3f ((i & 1) ? r : -r, (i & 2) ? r : -r, (i & 4) ? z[1] : z[0]));
  return box;
}

namespace
{

// A necessary condition for GripperModel::fingerCoverIntervals (p, margin) > 0, cheap enough to
// reject most (sample, point) pairs of the exact contact test before the exact test: the point
// must lie in the x slab of the fingers, within reach of a finger base, and (away from the base)
// within the angular range the finger rectangle sweeps. Never rejects a covered point.
struct FingerSweepBound
{
  float half_width, base, along, across, phi_lo, phi_hi;

  FingerSweepBound (const pcl::GripperModel& g, float margin)
  {
    half_width = 0.5f * g.getFingerWidth () + margin;
    base = g.getFingerBaseOffset ();
    along = g.getFingerLength () + margin;
    across = 0.5f * g.getFingerThickness () + margin;
    const float q0 = g.getFingerParallelOpening ();
    phi_lo = -q0;
    phi_hi = g.getOpeningMax () - q0;
    margin_ = margin;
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
      if (rho2 <= (margin_ * margin_ + across * across) * 1.0001f)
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

private:
  float margin_ = 0.f;
};

/** Per-posture rows of 2·n1 entries (see collisionPass()) that the collision table's rules
 * write into: palm bits (1 occupied, 2 unknown), the q_min and q_max levels (occupied and
 * unknown apart) and the grown-contact flag. */
struct SampleRows
{
  std::vector<std::uint8_t> palm, qlo, qhi, qhi_unknown, contact;

  explicit SampleRows (std::size_t total) :
    palm (total, 0), qlo (total, 0), qhi (total, pcl::CollisionMap::kOpeningLevels),
    qhi_unknown (total, pcl::CollisionMap::kOpeningLevels), contact (total, 0)
  {
  }
};

/** One bit per entry of the per-posture rows of 2·n1 entries (see collisionPass()): a run of
 * a cell is skipped when none of the entries it covers is marked. */
class RowMask
{
public:
  RowMask (std::size_t postures, std::size_t row) : words_ ((row + 63) / 64), bits_ (postures * words_, 0) {}

  /** Marks entry \a x of posture \a p. */
  void set (std::size_t p, std::size_t x) { bits_[p * words_ + (x >> 6)] |= std::uint64_t (1) << (x & 63); }

  /** True when an entry in [x, x + n) of posture \a p is marked (n ≥ 1, x + n ≤ row). */
  bool any (std::size_t p, std::size_t x, std::size_t n) const
  {
    const std::uint64_t* w = bits_.data () + p * words_;
    std::size_t a = x >> 6;
    const std::size_t last = (x + n - 1) >> 6;
    std::uint64_t lo_mask = ~std::uint64_t (0) << (x & 63);
    const std::size_t end_bit = (x + n) & 63;
    for (; a <= last; ++a, lo_mask = ~std::uint64_t (0))
    {
      std::uint64_t m = lo_mask;
      if (a == last && end_bit != 0)
        m &= (std::uint64_t (1) << end_bit) - 1;
      if (w[a] & m)
        return true;
    }
    return false;
  }

private:
  std::size_t words_;
  std::vector<std::uint64_t> bits_;
};

/** Applies the collision table to one cell whose palm and finger runs (at ring step \a t) are
 * given, for the postures marked in \a live: palm hits, q_min (target) and q_max (obstacles,
 * unknown cells when the fingers treat them as occupied), and grown contact. Returns the runs
 * visited. */
template <typename PalmRange, typename FingerRange>
std::size_t
applyCellRules (std::uint8_t flags, bool palm_unknown_occupied, bool fingers_unknown_occupied,
                const PalmRange& palm_runs, const FingerRange& finger_runs, int t, int n1, std::size_t row,
                const std::vector<std::uint8_t>& live, const std::uint8_t* open_lo,
                const std::uint8_t* open_hi, SampleRows& rows, const RowMask* alive = nullptr)
{
  using pcl::grasp_envelope::detail::CELL_OBSTACLE;
  using pcl::grasp_envelope::detail::CELL_TARGET;
  using pcl::grasp_envelope::detail::CELL_UNKNOWN;
  const bool unknown = (flags & CELL_UNKNOWN) != 0;
  const bool target = (flags & CELL_TARGET) != 0;
  const bool obstacle = (flags & CELL_OBSTACLE) != 0;
  const bool unknown_fingers = unknown && fingers_unknown_occupied && !obstacle;
  const std::uint8_t palm_bit = (target || obstacle) ? 1 : ((unknown && palm_unknown_occupied) ? 2 : 0);
  std::size_t visited = 0;
  const auto first = [&] (const auto& r)
  {
    const int j0 = t - r.s_end;
    return r.posture * row + (j0 < 0 ? j0 + n1 : j0);
  };
  const auto dead = [&] (const auto& r)
  {
    if (!live[r.posture])
      return true;
    if (!alive)
      return false;
    const int j0 = t - r.s_end;
    return !alive->any (r.posture, j0 < 0 ? j0 + n1 : j0, r.length);
  };
  if (palm_bit)
    for (auto r = palm_runs.first; r != palm_runs.second; ++r)
    {
      if (dead (*r))
        continue;
      ++visited;
      std::uint8_t* pa = rows.palm.data () + first (*r);
      for (int i = 0; i < r->length; ++i)
        pa[i] |= palm_bit;
    }
  if (!target && !obstacle && !unknown_fingers)
    return visited;
  for (auto r = finger_runs.first; r != finger_runs.second; ++r)
  {
    if (dead (*r))
      continue;
    ++visited;
    const std::size_t at = first (*r);
    const std::uint8_t* lo = open_lo + r->data;
    const std::uint8_t* hi = open_hi + r->data;
    if (target)
    {
      std::uint8_t* ql = rows.qlo.data () + at;
      std::uint8_t* ct = rows.contact.data () + at;
      for (int i = 0; i < r->length; ++i)
      {
        ql[i] = std::max (ql[i], hi[i]);
        ct[i] = 1;
      }
    }
    if (obstacle || unknown_fingers)
    {
      std::uint8_t* qh = (obstacle ? rows.qhi.data () : rows.qhi_unknown.data ()) + at;
      for (int i = 0; i < r->length; ++i)
        qh[i] = std::min (qh[i], lo[i]);
    }
  }
  return visited;
}

/** Calls \a f (c, j) for every sample of run \a r of a cell at ring step \a t: j is the
 * sample's ring index, c = posture · n1 + j its index in per-(posture, ring) arrays. */
template <typename Run, typename F>
void
forRunSamples (const Run& r, int t, int n1, F&& f)
{
  int j0 = t - r.s_end;
  if (j0 < 0)
    j0 += n1;
  for (int i = 0; i < r.length; ++i)
  {
    int j = j0 + i;
    if (j >= n1)
      j -= n1;
    f (static_cast<std::size_t> (r.posture) * n1 + j, j);
  }
}

/** Primitive-to-gripper transforms of samples, computed on first use. */
class SamplePoseCache
{
public:
  SamplePoseCache (const pcl::GraspEnvelopePrimitive& grid, std::size_t size) :
    grid_ (grid), dims2_ (grid.getDimensions ()[2]), poses_ (size), have_ (size, 0)
  {
  }

  /** The transform of sample (posture, ring index j), stored at \a c. */
  const Eigen::Isometry3f& toGripper (std::size_t c, int posture, int j)
  {
    if (!have_[c])
    {
      poses_[c] = grid_.samplePose (pcl::GraspEnvelopePrimitive::Index{posture / dims2_, j, posture % dims2_})
                    .inverse ();
      have_[c] = 1;
    }
    return poses_[c];
  }

private:
  const pcl::GraspEnvelopePrimitive& grid_;
  int dims2_;
  std::vector<Eigen::Isometry3f> poses_;
  std::vector<std::uint8_t> have_;
};

} // namespace

// Sec. III-C. Per slice posture the state lives in rows of 2·n1 entries: a run that starts at
// sample j0 < n1 and spans ≤ n1 samples never wraps inside the row, and the two halves are
// folded (j and j + n1 are the same sample) at the end.
//
// Three phases. Contact needs target cells, so they go first; afterwards a posture row in which
// no sample has (grown) contact without a palm hit cannot become valid, and the other cells skip
// its runs (the states of such invalid samples are then partial: their q bounds are not
// tightened further). Valid samples get exactly the state a single pass would give. Last, the
// contact of every sample that is still a candidate is certified exactly against the target's
// surface points: the grown footprints list a finger for a point within √3·R of it, the exact
// test (GripperModel::fingerCoverHull) only for a point the finger box really sweeps.
//
// Occupied and unknown cells are kept apart (palm bits, q_max levels) so that a sample blocked
// only by unknown space says so (GraspSampleState::palm_unknown / fingers_unknown).
void
pcl::grasp_envelope::detail::collisionPass (
  const CollisionMap& map, const Eigen::Isometry3f& primitive_in_map, const std::vector<FlaggedCell>& cells,
  const std::vector<Eigen::Vector3f>& target_points, bool palm_unknown_occupied,
  bool fingers_unknown_occupied, float contact_inset, std::vector<GraspSampleState>& states,
  CollisionPassStats* stats, std::vector<std::size_t>* blocking_unknown)
{
  const int n1 = map.getStepCount ();
  const int postures = map.getPostureCount ();
  const std::size_t row = 2 * static_cast<std::size_t> (n1);
  const std::size_t total = static_cast<std::size_t> (postures) * row;
  // palm: bit 1 = occupied cell, bit 2 = unknown cell
  SampleRows rows (total);
  std::vector<std::uint8_t>&palm = rows.palm, &qlo = rows.qlo, &qhi = rows.qhi,
  &qhi_unknown = rows.qhi_unknown, &contact = rows.contact;
  std::vector<std::uint8_t> live (postures, 1);
  const Eigen::Isometry3f to_primitive = primitive_in_map.inverse ();
  const float res = map.getResolution ();
  const std::uint8_t* open_lo = map.getOpeningLo ();
  const std::uint8_t* open_hi = map.getOpeningHi ();
  CollisionPassStats st;
  st.cells = cells.size ();

  // Each cell is looked up once; the later passes reuse (key, t) (kNoKey: out of reach).
  constexpr std::uint32_t kNoKey = std::numeric_limits<std::uint32_t>::max ();
  std::vector<std::uint32_t> cell_key (cells.size (), kNoKey);
  std::vector<std::uint16_t> cell_step (cells.size (), 0);
  auto apply = [&] (std::size_t n, const RowMask* alive)
  {
    const FlaggedCell& cell = cells[n];
    const Eigen::Vector3f centre = (cell.index.cast<float> ().array () + 0.5f) * res;
    std::uint32_t key;
    int t;
    if (!map.lookup (to_primitive * centre, key, t))
      return;
    cell_key[n] = key;
    cell_step[n] = static_cast<std::uint16_t> (t);
    ++st.cells_in_reach;
    st.target_cells += (cell.flags & CELL_TARGET) ? 1 : 0;
    st.unknown_cells += (cell.flags & CELL_UNKNOWN) ? 1 : 0;
    st.runs_visited
      += applyCellRules (cell.flags, palm_unknown_occupied, fingers_unknown_occupied, map.palmRuns (key),
                         map.fingerRuns (key), t, n1, row, live, open_lo, open_hi, rows, alive);
  };

  for (std::size_t n = 0; n < cells.size (); ++n)
    if (cells[n].flags & CELL_TARGET)
      apply (n, nullptr);
  // Contact comes from target cells only, so after them a sample without (grown) contact can
  // never become valid: the other cells skip the runs that cover no such sample (their states
  // stay partial, as those of postures that are not live), and a posture without a sample that
  // has contact and a free palm is not live at all.
  RowMask alive (postures, row);
  for (int p = 0; p < postures; ++p)
  {
    const std::uint8_t* pa = palm.data () + p * row;
    const std::uint8_t* ct = contact.data () + p * row;
    bool any = false;
    for (int j = 0; j < n1; ++j)
      if ((ct[j] | ct[j + n1]) != 0)
      {
        alive.set (p, j);
        alive.set (p, j + n1);
        any = any || (pa[j] | pa[j + n1]) == 0;
      }
    live[p] = any ? 1 : 0;
  }
  for (std::size_t n = 0; n < cells.size (); ++n)
    if (!(cells[n].flags & CELL_TARGET))
      apply (n, &alive);

  const auto dims = map.getPrimitive ().getDimensions ();
  // Exact palm: the map's palm footprint lists a cell for every sample whose palm comes within
  // √3·R of the centre of the bin holding the cell's centre (the cell's half diagonal plus the
  // bin's). A sample that only the palm removes (grown contact, openings left) is checked again
  // against the cell itself: its palm collides only if the palm box grown by the cell's half
  // diagonal holds the cell's centre, which every point of the cell then lies within. Postures
  // that are not live keep the grown verdict (their other cells were skipped).
  {
    std::vector<std::uint8_t> recheck (static_cast<std::size_t> (postures) * n1, 0);
    std::vector<int> recheck_in (postures, 0);
    RowMask pending (postures, row); // the samples to recheck, both halves of the row
    for (int p = 0; p < postures; ++p)
    {
      if (!live[p])
        continue;
      const std::size_t base = static_cast<std::size_t> (p) * row;
      for (int j = 0; j < n1; ++j)
      {
        const std::size_t a = base + j, b = base + j + n1;
        if ((palm[a] | palm[b]) != 0 && (contact[a] | contact[b]) != 0
            && std::max (qlo[a], qlo[b]) < std::min (qhi[a], qhi[b]))
        {
          recheck[static_cast<std::size_t> (p) * n1 + j] = 1;
          pending.set (p, j);
          pending.set (p, j + n1);
          ++recheck_in[p];
          ++st.palm_rechecked;
        }
      }
    }
    if (st.palm_rechecked > 0)
    {
      const GraspEnvelopePrimitive& grid = map.getPrimitive ();
      const GripperModel& gripper = map.getGripper ();
      const OrientedBox palm_box = gripper.palmBox ();
      const float half_diagonal = 0.5f * std::sqrt (3.f) * res * 1.001f;
      std::vector<std::uint8_t> exact (recheck.size (), 0);
      SamplePoseCache poses (grid, recheck.size ());
      for (std::size_t n = 0; n < cells.size (); ++n)
      {
        const FlaggedCell& cell = cells[n];
        const bool unknown = (cell.flags & CELL_UNKNOWN) != 0;
        const bool solid = (cell.flags & (CELL_TARGET | CELL_OBSTACLE)) != 0;
        const std::uint8_t bit = solid ? 1 : ((unknown && palm_unknown_occupied) ? 2 : 0);
        if (!bit || cell_key[n] == kNoKey)
          continue;
        const Eigen::Vector3f centre
          = to_primitive * ((cell.index.cast<float> ().array () + 0.5f) * res).matrix ();
        const int t = cell_step[n];
        const auto [rb, re] = map.palmRuns (cell_key[n]);
        for (auto r = rb; r != re; ++r)
        {
          if (recheck_in[r->posture] == 0)
            continue;
          const int j0 = t - r->s_end;
          if (!pending.any (r->posture, j0 < 0 ? j0 + n1 : j0, r->length))
            continue;
          forRunSamples (*r, t, n1,
                         [&] (std::size_t c, int j)
                         {
                           if (!recheck[c] || (exact[c] & bit) || (exact[c] & 1))
                             return;
                           ++st.exact_palm_tests;
                           if (palm_box.contains (poses.toGripper (c, r->posture, j) * centre, half_diagonal))
                             exact[c] |= bit;
                         });
        }
      }
      for (std::size_t c = 0; c < recheck.size (); ++c)
        if (recheck[c])
        {
          const std::size_t p = c / n1, j = c % n1;
          palm[p * row + j] = exact[c];
          palm[p * row + j + n1] = 0;
          st.palm_freed += exact[c] == 0 ? 1 : 0;
        }
    }
  }
  const float q_open = map.getGripper ().getOpeningMax ();
  states.assign (map.getPrimitive ().size (), GraspSampleState (q_open));
  // Candidates for the exact contact test: (grown) contact, palm free, q_min < q_max.
  std::vector<std::uint8_t> candidate (static_cast<std::size_t> (postures) * n1, 0),
    lo_level (candidate.size (), 0);
  std::size_t candidates = 0;
  for (int i = 0; i < dims[0]; ++i)
    for (int k = 0; k < dims[2]; ++k)
    {
      const int p = i * dims[2] + k;
      const std::size_t base = static_cast<std::size_t> (p) * row;
      for (int j = 0; j < n1; ++j)
      {
        const std::size_t a = base + j, b = base + j + n1;
        GraspSampleState& s = states[(static_cast<std::size_t> (i) * n1 + j) * dims[2] + k];
        const std::uint8_t pb = palm[a] | palm[b];
        s.palm_collision = pb != 0;
        s.palm_unknown = pb == 2;
        s.target_contact = (contact[a] | contact[b]) != 0;
        const int lo = std::max (qlo[a], qlo[b]);
        const int hi_occ = std::min (qhi[a], qhi[b]);
        const int hi = std::min (hi_occ, static_cast<int> (std::min (qhi_unknown[a], qhi_unknown[b])));
        s.q_min = map.openingOfLevel (lo);
        s.q_max = map.openingOfLevel (hi);
        s.fingers_unknown = lo >= hi && lo < hi_occ;
        lo_level[static_cast<std::size_t> (p) * n1 + j] = static_cast<std::uint8_t> (lo);
        // valid but for unknown space: the exact contact test decides these too, so that the
        // diagnosis counts only samples that unknown space really blocks
        if (s.target_contact && !(pb & 1) && lo < hi_occ)
        {
          candidate[static_cast<std::size_t> (p) * n1 + j] = 1;
          ++candidates;
        }
      }
    }

  // Exact contact: a candidate keeps its contact only when a finger box, shrunk by the contact
  // inset, sweeps one of the target's surface points (at some opening; every such opening lies below q_min,
  // which the grown footprints bound from above, so closing from (q_min, q_max) meets the point).
  //
  // The points are grouped by scene cell and tested through the finger runs of their cell: a
  // finger that covers a point of a cell comes within √3·R of the centre of the bin holding the
  // cell's centre (the argument of the map's margin), so those runs list every sample that can
  // touch the point. Runs of postures without open candidates are skipped.
  std::vector<std::uint8_t> confirmed (candidate.size (), 0);
  std::vector<int> open_in (postures, 0);
  for (std::size_t c = 0; c < candidate.size (); ++c)
    open_in[c / n1] += candidate[c];
  std::size_t open = candidates;
  const GraspEnvelopePrimitive& grid = map.getPrimitive ();
  const GripperModel& gripper = map.getGripper ();
  SamplePoseCache poses (grid, candidate.size ());
  st.target_points = target_points.size ();
  std::vector<std::pair<std::uint64_t, std::uint32_t>> by_cell; // (cell key, point index)
  by_cell.reserve (target_points.size ());
  const float inv_res = 1.f / res;
  for (std::size_t n = 0; n < target_points.size () && open > 0; ++n)
  {
    const Eigen::Vector3i index = (target_points[n] * inv_res).array ().floor ().cast<int> ();
    if (cellKeyInRange (index))
      by_cell.emplace_back (packCellKey (index), static_cast<std::uint32_t> (n));
  }
  std::sort (by_cell.begin (), by_cell.end ());
  std::vector<Eigen::Vector3f> local; // the cell's points, primitive frame
  const FingerSweepBound cell_bound (gripper, 0.5f * std::sqrt (3.f) * res * 1.001f),
    point_bound (gripper, 0.f);
  OpeningInterval hull;
  for (std::size_t a = 0; a < by_cell.size () && open > 0;)
  {
    std::size_t b = a;
    while (b < by_cell.size () && by_cell[b].first == by_cell[a].first)
      ++b;
    const Eigen::Vector3i index = unpackCellKey (by_cell[a].first);
    const Eigen::Vector3f centre = (index.cast<float> ().array () + 0.5f) * res;
    std::uint32_t key;
    int t;
    if (map.lookup (to_primitive * centre, key, t))
    {
      local.clear ();
      const Eigen::Vector3f local_centre = to_primitive * centre;
      for (std::size_t m = a; m < b; ++m)
        local.push_back (to_primitive * target_points[by_cell[m].second]);
      const auto [rb, re] = map.fingerRuns (key);
      for (auto r = rb; r != re && open > 0; ++r)
      {
        if (!live[r->posture] || open_in[r->posture] == 0)
          continue;
        forRunSamples (*r, t, n1,
                       [&] (std::size_t c, int j)
                       {
                         if (!candidate[c] || confirmed[c])
                           return;
                         const Eigen::Isometry3f& to_gripper = poses.toGripper (c, r->posture, j);
                         // No point of the cell lies in the sweep when its centre is farther
                         // than the cell's half diagonal from it: one test rejects the cell.
                         if (!cell_bound.mayCover (to_gripper * local_centre))
                           return;
                         for (const Eigen::Vector3f& q : local)
                         {
                           const Eigen::Vector3f g = to_gripper * q;
                           if (!point_bound.mayCover (g))
                             continue;
                           ++st.exact_contact_tests;
                           if (gripper.fingerCoverHull (g, -contact_inset, hull))
                           {
                             confirmed[c] = 1;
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
  for (int i = 0; i < dims[0]; ++i)
    for (int k = 0; k < dims[2]; ++k)
    {
      const std::size_t p = static_cast<std::size_t> (i * dims[2] + k);
      for (int j = 0; j < n1; ++j)
        if (candidate[p * n1 + j] && !confirmed[p * n1 + j])
        {
          states[(static_cast<std::size_t> (i) * n1 + j) * dims[2] + k].target_contact = false;
          ++st.contacts_rejected;
        }
    }

  // Unknown cells that block a sample which would be valid if unknown space were free.
  if (blocking_unknown)
  {
    blocking_unknown->clear ();
    std::vector<std::uint8_t> blocked (candidate.size (), 0); // bit 1 palm, bit 2 fingers
    bool any = false;
    for (int i = 0; i < dims[0]; ++i)
      for (int k = 0; k < dims[2]; ++k)
      {
        const std::size_t p = static_cast<std::size_t> (i * dims[2] + k);
        for (int j = 0; j < n1; ++j)
        {
          const std::size_t c = p * n1 + j;
          if (!confirmed[c])
            continue;
          const GraspSampleState& s = states[(static_cast<std::size_t> (i) * n1 + j) * dims[2] + k];
          blocked[c] = (s.palm_unknown ? 1 : 0) | (s.fingers_unknown ? 2 : 0);
          any = any || blocked[c] != 0;
        }
      }
    for (std::size_t n = 0; any && n < cells.size (); ++n)
    {
      const FlaggedCell& cell = cells[n];
      if (!(cell.flags & CELL_UNKNOWN) || (cell.flags & (CELL_TARGET | CELL_OBSTACLE)))
        continue;
      if (cell_key[n] == kNoKey)
        continue;
      const std::uint32_t key = cell_key[n];
      const int t = cell_step[n];
      bool blocks = false;
      if (palm_unknown_occupied)
      {
        const auto [b, e] = map.palmRuns (key);
        for (auto r = b; r != e && !blocks; ++r)
        {
          int j0 = t - r->s_end;
          if (j0 < 0)
            j0 += n1;
          for (int i = 0; i < r->length && !blocks; ++i)
            blocks = (blocked[static_cast<std::size_t> (r->posture) * n1 + (j0 + i) % n1] & 1) != 0;
        }
      }
      if (fingers_unknown_occupied)
      {
        const auto [b, e] = map.fingerRuns (key);
        for (auto r = b; r != e && !blocks; ++r)
        {
          int j0 = t - r->s_end;
          if (j0 < 0)
            j0 += n1;
          for (int i = 0; i < r->length && !blocks; ++i)
          {
            const std::size_t c = static_cast<std::size_t> (r->posture) * n1 + (j0 + i) % n1;
            blocks = (blocked[c] & 2) != 0 && open_lo[r->data + i] <= lo_level[c];
          }
        }
      }
      if (blocks)
        blocking_unknown->push_back (n);
    }
  }
  if (stats)
    *stats = st;
}

// The approach check: the same rules as the final posture, through the approach footprints, for
// the samples the pass left valid. Rows of 2·n1 entries per posture as in collisionPass().
std::size_t
pcl::grasp_envelope::detail::approachPass (const CollisionMap& map, const Eigen::Isometry3f& primitive_in_map,
                                           const std::vector<FlaggedCell>& cells, bool palm_unknown_occupied,
                                           bool fingers_unknown_occupied,
                                           std::vector<GraspSampleState>& states)
{
  if (!map.hasApproach ())
    return 0;
  const int n1 = map.getStepCount ();
  const int postures = map.getPostureCount ();
  const auto dims = map.getPrimitive ().getDimensions ();
  const std::size_t row = 2 * static_cast<std::size_t> (n1);
  const std::size_t total = static_cast<std::size_t> (postures) * row;
  // the samples to check: valid after the pass (the cone is applied later)
  std::vector<std::uint8_t> live (postures, 0);
  std::size_t candidates = 0;
  for (int i = 0; i < dims[0]; ++i)
    for (int k = 0; k < dims[2]; ++k)
      for (int j = 0; j < n1; ++j)
        if (states[(static_cast<std::size_t> (i) * n1 + j) * dims[2] + k].valid ())
        {
          live[i * dims[2] + k] = 1;
          ++candidates;
        }
  if (candidates == 0)
    return 0;
  SampleRows rows (total);
  const std::vector<std::uint8_t>&palm = rows.palm, &qlo = rows.qlo, &qhi = rows.qhi,
        &qhi_unknown = rows.qhi_unknown;
  const Eigen::Isometry3f to_primitive = primitive_in_map.inverse ();
  const float res = map.getResolution ();
  const std::uint8_t* open_lo = map.getApproachOpeningLo ();
  const std::uint8_t* open_hi = map.getApproachOpeningHi ();
  for (const auto& cell : cells)
  {
    const Eigen::Vector3f centre = (cell.index.cast<float> ().array () + 0.5f) * res;
    std::uint32_t key;
    int t;
    if (map.lookup (to_primitive * centre, key, t))
      applyCellRules (cell.flags, palm_unknown_occupied, fingers_unknown_occupied, map.approachPalmRuns (key),
                      map.approachFingerRuns (key), t, n1, row, live, open_lo, open_hi, rows);
  }
  std::size_t blocked = 0;
  const float q_open = map.getGripper ().getOpeningMax ();
  for (int i = 0; i < dims[0]; ++i)
    for (int k = 0; k < dims[2]; ++k)
    {
      const std::size_t base = static_cast<std::size_t> (i * dims[2] + k) * row;
      for (int j = 0; j < n1; ++j)
      {
        GraspSampleState& s = states[(static_cast<std::size_t> (i) * n1 + j) * dims[2] + k];
        if (!s.valid ())
          continue;
        const std::size_t a = base + j, b = base + j + n1;
        const std::uint8_t pb = palm[a] | palm[b];
        // the pass's interval, in levels (its bounds are levels already)
        const int lo0 = static_cast<int> (std::lround (s.q_min / q_open * CollisionMap::kOpeningLevels));
        const int hi0 = static_cast<int> (std::lround (s.q_max / q_open * CollisionMap::kOpeningLevels));
        const int lo = std::max (lo0, static_cast<int> (std::max (qlo[a], qlo[b])));
        const int hi_occ = std::min (hi0, static_cast<int> (std::min (qhi[a], qhi[b])));
        const int hi = std::min (hi_occ, static_cast<int> (std::min (qhi_unknown[a], qhi_unknown[b])));
        if (pb != 0 || lo >= hi)
        {
          s.approach_blocked = true;
          s.approach_unknown = !(pb & 1) && lo < hi_occ;
          ++blocked;
        }
        else
        {
          s.q_min = map.openingOfLevel (lo);
          s.q_max = map.openingOfLevel (hi);
        }
      }
    }
  return blocked;
}

#define PCL_GE_INSTANTIATE_ESTIMATION(T) template class pcl::GraspEnvelopeEstimation<T>;
PCL_GE_INSTANTIATE_ESTIMATION (pcl::PointXYZ)
PCL_GE_INSTANTIATE_ESTIMATION (pcl::PointXYZRGB)
PCL_GE_INSTANTIATE_ESTIMATION (pcl::PointXYZRGBA)
PCL_GE_INSTANTIATE_ESTIMATION (pcl::PointXYZRGBL)
PCL_GE_INSTANTIATE_ESTIMATION (pcl::PointXYZL)
