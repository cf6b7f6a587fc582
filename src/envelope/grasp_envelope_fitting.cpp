#include <pcl_grasp_envelope/common/error.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_fitting.h>
#include <pcl_grasp_envelope/envelope/max_volume_box.h>

#include <pcl/exceptions.h>

#include <algorithm>
#include <limits>
#include <numeric>
#include <sstream>

namespace
{

using Index = pcl::GraspEnvelopePrimitive::Index;

// The box's members as a sub-grid of its own (dims = extent; a whole ring keeps its wrap),
// in the sub-grid's linear order (axis 0 slowest).
struct SubGrid
{
  std::array<int, 3> dims;
  std::array<bool, 3> wrap;
  std::vector<const pcl::GraspSampleState*> members;
};

SubGrid
subGrid (const pcl::GraspEnvelopePrimitive& primitive, const std::vector<pcl::GraspSampleState>& states,
         const pcl::IndexBox& box, const char* caller)
{
  if (states.size () != primitive.size ())
    throw pcl::BadArgumentException ("GraspEnvelopeFitting: " + std::to_string (states.size ())
                                       + " sample states for a grid of " + std::to_string (primitive.size ())
                                       + " samples",
                                     __FILE__, caller, __LINE__);
  const auto dims = primitive.getDimensions ();
  const auto wrap = primitive.getWrap ();
  std::string reason;
  if (!box.isValid (dims, wrap, &reason))
    throw pcl::BadArgumentException ("GraspEnvelopeFitting: the box " + box.toString ()
                                       + " does not fit the grid: " + reason,
                                     __FILE__, caller, __LINE__);
  SubGrid g;
  g.dims = box.extent;
  for (int a = 0; a < 3; ++a)
    g.wrap[a] = wrap[a] && box.extent[a] == dims[a];
  g.members.reserve (box.volume ());
  for (int i = 0; i < box.extent[0]; ++i)
    for (int j = 0; j < box.extent[1]; ++j)
      for (int k = 0; k < box.extent[2]; ++k)
      {
        const Index idx{(box.lo[0] + i) % dims[0], (box.lo[1] + j) % dims[1], (box.lo[2] + k) % dims[2]};
        const pcl::GraspSampleState& s = states[primitive.linearIndex (idx)];
        if (!s.valid ())
          throw pcl::BadArgumentException ("GraspEnvelopeFitting: the box " + box.toString ()
                                             + " has an invalid sample",
                                           __FILE__, caller, __LINE__);
        g.members.push_back (&s);
      }
  return g;
}

// A box of the sub-grid back in the primitive's grid.
pcl::IndexBox
toGrid (const pcl::IndexBox& sub, const pcl::IndexBox& box, const std::array<int, 3>& dims)
{
  pcl::IndexBox out;
  for (int a = 0; a < 3; ++a)
  {
    out.extent[a] = sub.extent[a];
    out.lo[a] = out.extent[a] == dims[a] ? 0 : (box.lo[a] + sub.lo[a]) % dims[a];
  }
  return out;
}

bool
sharesOpening (const SubGrid& g, const pcl::IndexBox& sub)
{
  float lo = -std::numeric_limits<float>::infinity (), hi = std::numeric_limits<float>::infinity ();
  for (int i = 0; i < sub.extent[0]; ++i)
    for (int j = 0; j < sub.extent[1]; ++j)
      for (int k = 0; k < sub.extent[2]; ++k)
      {
        const std::size_t l
          = (static_cast<std::size_t> ((sub.lo[0] + i) % g.dims[0]) * g.dims[1] + (sub.lo[1] + j) % g.dims[1])
              * g.dims[2]
            + (sub.lo[2] + k) % g.dims[2];
        lo = std::max (lo, g.members[l]->q_min);
        hi = std::min (hi, g.members[l]->q_max);
      }
  return lo < hi;
}

} // namespace

pcl::IndexBox
pcl::GraspEnvelopeFitting::shrinkToCommonOpening (const GraspEnvelopePrimitive& primitive,
                                                  const std::vector<GraspSampleState>& states,
                                                  const IndexBox& box)
{
  const SubGrid g = subGrid (primitive, states, box, "shrinkToCommonOpening");
  IndexBox whole;
  whole.extent = g.dims;
  if (sharesOpening (g, whole))
    return box;

  // Candidate openings: one inside each gap between consecutive distinct interval ends. A
  // member is valid at the midpoint q* of (e_i, e_i+1) iff q_min ≤ e_i and q_max ≥ e_i+1, so
  // the member count is #(q_min ≤ e_i) − #(q_max ≤ e_i).
  std::vector<double> ends, q_mins, q_maxs;
  for (const GraspSampleState* s : g.members)
  {
    ends.push_back (s->q_min);
    ends.push_back (s->q_max);
    q_mins.push_back (s->q_min);
    q_maxs.push_back (s->q_max);
  }
  std::sort (ends.begin (), ends.end ());
  ends.erase (std::unique (ends.begin (), ends.end ()), ends.end ());
  std::sort (q_mins.begin (), q_mins.end ());
  std::sort (q_maxs.begin (), q_maxs.end ());
  struct Candidate
  {
    double q;
    std::size_t count;
  };
  std::vector<Candidate> candidates;
  for (std::size_t i = 0; i + 1 < ends.size (); ++i)
  {
    const std::size_t opened = std::upper_bound (q_mins.begin (), q_mins.end (), ends[i]) - q_mins.begin ();
    const std::size_t closed = std::upper_bound (q_maxs.begin (), q_maxs.end (), ends[i]) - q_maxs.begin ();
    if (opened > closed)
      candidates.push_back ({0.5 * (ends[i] + ends[i + 1]), opened - closed});
  }
  std::stable_sort (candidates.begin (), candidates.end (),
                    [] (const Candidate& a, const Candidate& b) { return a.count > b.count; });

  MaxVolumeBox search (g.dims, g.wrap);
  std::vector<std::uint8_t> mask (g.members.size ());
  bool found = false;
  IndexBox best;
  for (const Candidate& c : candidates)
  {
    if (found && c.count < best.volume ())
      break; // no box of members valid at this or any later q* can beat the best
    for (std::size_t l = 0; l < mask.size (); ++l)
      mask[l] = g.members[l]->q_min < c.q && c.q < g.members[l]->q_max;
    search.setInputMask (mask);
    IndexBox sub;
    if (search.compute (sub) && (!found || sub.rankedBefore (best)))
    {
      best = sub;
      found = true;
    }
  }
  // Every valid member alone shares its own interval, so a box was found.
  return toGrid (best, box, primitive.getDimensions ());
}

pcl::IndexBox
pcl::grasp_envelope::reference::shrinkToCommonOpeningExhaustive (const GraspEnvelopePrimitive& primitive,
                                                                 const std::vector<GraspSampleState>& states,
                                                                 const IndexBox& box)
{
  const SubGrid g = subGrid (primitive, states, box, "shrinkToCommonOpeningExhaustive");
  bool found = false;
  IndexBox best;
  IndexBox sub;
  auto max_extent
    = [&] (int a, int lo) { return g.wrap[a] ? (lo == 0 ? g.dims[a] : g.dims[a] - 1) : g.dims[a] - lo; };
  for (sub.lo[0] = 0; sub.lo[0] < g.dims[0]; ++sub.lo[0])
    for (sub.lo[1] = 0; sub.lo[1] < g.dims[1]; ++sub.lo[1])
      for (sub.lo[2] = 0; sub.lo[2] < g.dims[2]; ++sub.lo[2])
        for (sub.extent[0] = 1; sub.extent[0] <= max_extent (0, sub.lo[0]); ++sub.extent[0])
          for (sub.extent[1] = 1; sub.extent[1] <= max_extent (1, sub.lo[1]); ++sub.extent[1])
            for (sub.extent[2] = 1; sub.extent[2] <= max_extent (2, sub.lo[2]); ++sub.extent[2])
              if ((!found || sub.rankedBefore (best)) && sharesOpening (g, sub))
              {
                best = sub;
                found = true;
              }
  if (found && best.extent == g.dims)
    return box;
  return toGrid (best, box, primitive.getDimensions ());
}

bool
pcl::GraspEnvelopeFitting::compute (std::vector<GraspEnvelope>& envelopes)
{
  envelopes.clear ();
  last_error_.clear ();
  shortfall_reason_.clear ();
  valid_count_ = 0;
  const std::vector<GraspSampleState>& states = shared_states_ ? *shared_states_ : states_;
  if (states.size () != primitive_.size ())
    return grasp_envelope::reportError (
      "pcl::GraspEnvelopeFitting::compute",
      "the sample states do not match the primitive: " + std::to_string (states.size ()) + " states for a "
        + primitive_.getTypeName () + " grid of " + std::to_string (primitive_.size ()) + " samples",
      &last_error_);
  std::vector<std::uint8_t> mask (states.size ());
  std::size_t palm = 0, no_contact = 0, no_opening = 0;
  for (std::size_t l = 0; l < states.size (); ++l)
  {
    const GraspSampleState& s = states[l];
    mask[l] = s.valid ();
    valid_count_ += mask[l];
    if (s.palm_collision)
      ++palm;
    else if (!s.target_contact)
      ++no_contact;
    else if (!(s.q_min < s.q_max))
      ++no_opening;
  }
  if (max_envelopes_ == 0)
  {
    shortfall_reason_ = "no envelopes were requested (setMaxEnvelopes (0))";
    return true;
  }
  if (valid_count_ == 0)
  {
    std::ostringstream s;
    s << "no valid sample among " << states.size () << ": " << palm << " with a palm collision, "
      << no_contact << " without target contact, " << no_opening << " with q_min >= q_max";
    shortfall_reason_ = s.str ();
    return true;
  }
  MaxVolumeBox search (primitive_.getDimensions (), primitive_.getWrap ());
  const auto dims = primitive_.getDimensions ();
  while (envelopes.size () < max_envelopes_)
  {
    search.setInputMask (mask);
    IndexBox box;
    if (!search.compute (box))
    {
      shortfall_reason_
        = "the valid samples ran out after " + std::to_string (envelopes.size ()) + " envelopes";
      break;
    }
    box = shrinkToCommonOpening (primitive_, states, box);
    envelopes.push_back (
      GraspEnvelope::fromBox (primitive_, box, states, static_cast<int> (envelopes.size ())));
    for (int i = 0; i < box.extent[0]; ++i)
      for (int j = 0; j < box.extent[1]; ++j)
        for (int k = 0; k < box.extent[2]; ++k)
          mask[primitive_.linearIndex (
            {(box.lo[0] + i) % dims[0], (box.lo[1] + j) % dims[1], (box.lo[2] + k) % dims[2]})]
            = 0;
  }
  return true;
}
