#include <pcl_grasp_envelope/envelope/grasp_envelope_estimation.h>
#include <pcl_grasp_envelope/envelope/impl/grasp_envelope_estimation.hpp>

#include <pcl/point_types.h>

#include <algorithm>
#include <cstring>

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

// Sec. III-C. Per slice posture the state lives in rows of 2·n1 entries: a run that starts at
// sample j0 < n1 and spans ≤ n1 samples never wraps inside the row, and the two halves are
// folded (j and j + n1 are the same sample) at the end.
//
// Two phases. Contact comes only from target cells, so they go first; afterwards a posture row
// in which no sample has contact without a palm hit cannot become valid, and the other cells
// skip its runs (the states of such invalid samples are then partial: their q bounds are not
// tightened further). Valid samples get exactly the state a single pass would give.
void
pcl::grasp_envelope::detail::collisionPass (const CollisionMap& map,
                                            const Eigen::Isometry3f& primitive_in_map,
                                            const std::vector<FlaggedCell>& cells, bool palm_unknown_occupied,
                                            bool fingers_unknown_occupied,
                                            std::vector<GraspSampleState>& states, CollisionPassStats* stats)
{
  const int n1 = map.getStepCount ();
  const int postures = map.getPostureCount ();
  const std::size_t row = 2 * static_cast<std::size_t> (n1);
  std::vector<std::uint8_t> palm (postures * row, 0), qlo (postures * row, 0),
    qhi (postures * row, CollisionMap::kOpeningLevels), contact (postures * row, 0);
  std::vector<std::uint8_t> live (postures, 1);
  const Eigen::Isometry3f to_primitive = primitive_in_map.inverse ();
  const float res = map.getResolution ();
  const std::uint8_t* open_lo = map.getOpeningLo ();
  const std::uint8_t* open_hi = map.getOpeningHi ();
  CollisionPassStats st;
  st.cells = cells.size ();

  auto apply = [&] (const FlaggedCell& cell)
  {
    const Eigen::Vector3f centre = (cell.index.cast<float> ().array () + 0.5f) * res;
    std::uint32_t key;
    int t;
    if (!map.lookup (to_primitive * centre, key, t))
      return;
    ++st.cells_in_reach;
    const bool unknown = (cell.flags & CELL_UNKNOWN) != 0;
    const bool target = (cell.flags & CELL_TARGET) != 0;
    const bool obstacle = (cell.flags & CELL_OBSTACLE) != 0 || (unknown && fingers_unknown_occupied);
    const bool palm_hit = target || (cell.flags & CELL_OBSTACLE) != 0 || (unknown && palm_unknown_occupied);
    st.target_cells += target ? 1 : 0;
    if (palm_hit)
    {
      const auto [b, e] = map.palmRuns (key);
      for (auto r = b; r != e; ++r)
      {
        if (!live[r->posture])
          continue;
        ++st.runs_visited;
        int j0 = t - r->s_end;
        if (j0 < 0)
          j0 += n1;
        std::memset (palm.data () + r->posture * row + j0, 1, r->length);
      }
    }
    if (!target && !obstacle)
      return;
    const auto [b, e] = map.fingerRuns (key);
    for (auto r = b; r != e; ++r)
    {
      if (!live[r->posture])
        continue;
      ++st.runs_visited;
      int j0 = t - r->s_end;
      if (j0 < 0)
        j0 += n1;
      const std::size_t at = r->posture * row + j0;
      const std::uint8_t* lo = open_lo + r->data;
      const std::uint8_t* hi = open_hi + r->data;
      const int len = r->length;
      if (target)
      {
        std::uint8_t* ql = qlo.data () + at;
        std::uint8_t* ct = contact.data () + at;
        for (int i = 0; i < len; ++i)
        {
          ql[i] = std::max (ql[i], hi[i]);
          ct[i] = 1;
        }
      }
      if (obstacle)
      {
        std::uint8_t* qh = qhi.data () + at;
        for (int i = 0; i < len; ++i)
          qh[i] = std::min (qh[i], lo[i]);
      }
    }
  };

  for (const auto& cell : cells)
    if (cell.flags & CELL_TARGET)
      apply (cell);
  for (int p = 0; p < postures; ++p)
  {
    const std::uint8_t* pa = palm.data () + p * row;
    const std::uint8_t* ct = contact.data () + p * row;
    bool any = false;
    for (int j = 0; j < n1 && !any; ++j)
      any = (ct[j] | ct[j + n1]) != 0 && (pa[j] | pa[j + n1]) == 0;
    live[p] = any ? 1 : 0;
  }
  for (const auto& cell : cells)
    if (!(cell.flags & CELL_TARGET))
      apply (cell);

  const auto dims = map.getPrimitive ().getDimensions ();
  const float q_open = map.getGripper ().getOpeningMax ();
  states.assign (map.getPrimitive ().size (), GraspSampleState (q_open));
  for (int i = 0; i < dims[0]; ++i)
    for (int k = 0; k < dims[2]; ++k)
    {
      const std::size_t base = static_cast<std::size_t> (i * dims[2] + k) * row;
      for (int j = 0; j < n1; ++j)
      {
        const std::size_t a = base + j, b = base + j + n1;
        GraspSampleState& s = states[(static_cast<std::size_t> (i) * n1 + j) * dims[2] + k];
        s.palm_collision = (palm[a] | palm[b]) != 0;
        s.target_contact = (contact[a] | contact[b]) != 0;
        s.q_min = map.openingOfLevel (std::max (qlo[a], qlo[b]));
        s.q_max = map.openingOfLevel (std::min (qhi[a], qhi[b]));
      }
    }
  if (stats)
    *stats = st;
}

#define PCL_GE_INSTANTIATE_ESTIMATION(T) template class pcl::GraspEnvelopeEstimation<T>;
PCL_GE_INSTANTIATE_ESTIMATION (pcl::PointXYZ)
PCL_GE_INSTANTIATE_ESTIMATION (pcl::PointXYZRGB)
PCL_GE_INSTANTIATE_ESTIMATION (pcl::PointXYZRGBA)
PCL_GE_INSTANTIATE_ESTIMATION (pcl::PointXYZRGBL)
PCL_GE_INSTANTIATE_ESTIMATION (pcl::PointXYZL)
