#include "collision_pass_rows.h"

#include <algorithm>

bool
pcl::grasp_envelope::detail::RowMask::any (std::size_t p, std::size_t x, std::size_t n) const
{
  const std::uint64_t* w = bits_.data () + p * words_;
  const std::size_t last = (x + n - 1) >> 6;
  std::uint64_t lo_mask = ~std::uint64_t (0) << (x & 63);
  const std::size_t end_bit = (x + n) & 63;
  for (std::size_t a = x >> 6; a <= last; ++a, lo_mask = ~std::uint64_t (0))
  {
    std::uint64_t m = lo_mask;
    if (a == last && end_bit != 0)
      m &= (std::uint64_t (1) << end_bit) - 1;
    if (w[a] & m)
      return true;
  }
  return false;
}

std::size_t
pcl::grasp_envelope::detail::applyCellRules (
  std::uint8_t flags, bool palm_unknown_occupied, bool fingers_unknown_occupied,
  std::pair<const CollisionMap::PalmRun*, const CollisionMap::PalmRun*> palm_runs,
  std::pair<const CollisionMap::FingerRun*, const CollisionMap::FingerRun*> finger_runs, int t, int n1,
  std::size_t row, const std::vector<std::uint8_t>& live, const std::uint8_t* open_lo,
  const std::uint8_t* open_hi, SampleRows& rows, const RowMask* alive)
{
  const bool unknown = (flags & CELL_UNKNOWN) != 0;
  const bool target = (flags & CELL_TARGET) != 0;
  const bool obstacle = (flags & CELL_OBSTACLE) != 0;
  const bool unknown_fingers = unknown && fingers_unknown_occupied && !obstacle;
  const std::uint8_t palm_bit = (target || obstacle) ? 1 : ((unknown && palm_unknown_occupied) ? 2 : 0);
  std::size_t visited = 0;
  const auto first = [&] (const auto& r) { return r.posture * row + runStart (r, t, n1); };
  const auto dead = [&] (const auto& r)
  { return !live[r.posture] || (alive && !alive->any (r.posture, runStart (r, t, n1), r.length)); };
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
