// The approach check: the same rules as the final posture, through the approach footprints, for
// the samples the collision pass left valid (rows of 2·n1 entries per posture, see
// collision_pass_rows.h).
#include <pcl_grasp_envelope/envelope/grasp_envelope_estimation.h>

#include <algorithm>
#include <cmath>

#include "collision_pass_rows.h"

namespace
{

// The valid samples' postures, and their number.
std::size_t
markValidPostures (const pcl::CollisionMap& map, const std::vector<pcl::GraspSampleState>& states,
                   std::vector<std::uint8_t>& live)
{
  const auto dims = map.getPrimitive ().getDimensions ();
  const int n1 = map.getStepCount ();
  live.assign (map.getPostureCount (), 0);
  std::size_t candidates = 0;
  for (int i = 0; i < dims[0]; ++i)
    for (int k = 0; k < dims[2]; ++k)
      for (int j = 0; j < n1; ++j)
        if (states[(static_cast<std::size_t> (i) * n1 + j) * dims[2] + k].valid ())
        {
          live[i * dims[2] + k] = 1;
          ++candidates;
        }
  return candidates;
}

// Merges the approach rows into one valid sample's state; returns true when the approach is blocked.
bool
mergeApproach (const pcl::CollisionMap& map, const pcl::grasp_envelope::detail::SampleRows& rows,
               std::size_t a, std::size_t b, pcl::GraspSampleState& s)
{
  const float q_open = map.getGripper ().getOpeningMax ();
  const float levels = static_cast<float> (pcl::CollisionMap::kOpeningLevels);
  const std::uint8_t pb = rows.palm[a] | rows.palm[b];
  // The pass's interval in levels, rounded inwards (its bounds may lie between levels).
  const int lo0 = static_cast<int> (std::ceil (s.q_min / q_open * levels - 1e-4f));
  const int hi0 = static_cast<int> (std::floor (s.q_max / q_open * levels + 1e-4f));
  const int lo = std::max (lo0, static_cast<int> (std::max (rows.qlo[a], rows.qlo[b])));
  const int hi_occ = std::min (hi0, static_cast<int> (std::min (rows.qhi[a], rows.qhi[b])));
  const int hi = std::min (hi_occ, static_cast<int> (std::min (rows.qhi_unknown[a], rows.qhi_unknown[b])));
  if (pb != 0 || lo >= hi)
  {
    s.approach_blocked = true;
    s.approach_unknown = !(pb & 1) && lo < hi_occ;
    return true;
  }
  // Only tighten: the pass's exact bounds stay where the approach adds nothing.
  s.q_min = std::max (s.q_min, map.openingOfLevel (lo));
  s.q_max = std::min (s.q_max, map.openingOfLevel (hi));
  return false;
}

} // namespace

std::size_t
pcl::grasp_envelope::detail::approachPass (const CollisionMap& map, const Eigen::Isometry3f& primitive_in_map,
                                           const std::vector<FlaggedCell>& cells, bool palm_unknown_occupied,
                                           bool fingers_unknown_occupied,
                                           std::vector<GraspSampleState>& states)
{
  if (!map.hasApproach ())
    return 0;
  const int n1 = map.getStepCount ();
  const auto dims = map.getPrimitive ().getDimensions ();
  const std::size_t row = 2 * static_cast<std::size_t> (n1);
  std::vector<std::uint8_t> live;
  if (markValidPostures (map, states, live) == 0)
    return 0;
  SampleRows rows (static_cast<std::size_t> (map.getPostureCount ()) * row);
  const Eigen::Isometry3f to_primitive = primitive_in_map.inverse ();
  const float res = map.getResolution ();
  for (const auto& cell : cells)
  {
    const Eigen::Vector3f centre = (cell.index.cast<float> ().array () + 0.5f) * res;
    std::uint32_t key;
    int t;
    if (map.lookup (to_primitive * centre, key, t))
      applyCellRules (cell.flags, palm_unknown_occupied, fingers_unknown_occupied, map.approachPalmRuns (key),
                      map.approachFingerRuns (key), t, n1, row, live, map.getApproachOpeningLo (),
                      map.getApproachOpeningHi (), rows);
  }
  std::size_t blocked = 0;
  for (int i = 0; i < dims[0]; ++i)
    for (int k = 0; k < dims[2]; ++k)
    {
      const std::size_t base = static_cast<std::size_t> (i * dims[2] + k) * row;
      for (int j = 0; j < n1; ++j)
      {
        GraspSampleState& s = states[(static_cast<std::size_t> (i) * n1 + j) * dims[2] + k];
        if (s.valid ())
          blocked += mergeApproach (map, rows, base + j, base + j + n1, s) ? 1 : 0;
      }
    }
  return blocked;
}
