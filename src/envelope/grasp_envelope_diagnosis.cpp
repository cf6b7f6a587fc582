#include <pcl_grasp_envelope/envelope/grasp_envelope_diagnosis.h>

#include <sstream>
#include <utility>

std::string
pcl::GraspEnvelopeDiagnosis::dominantRule () const
{
  if (!available)
    return "";
  const std::pair<const char*, std::size_t> rules[]
    = {{"no_target_contact", no_target_contact}, {"palm_occupied", palm_occupied},
       {"palm_unknown", palm_unknown},           {"fingers_blocked", fingers_blocked},
       {"approach_blocked", approach_blocked},   {"outside_cone", outside_cone}};
  const char* best = "";
  std::size_t most = 0;
  for (const auto& r : rules)
    if (r.second > most)
    {
      most = r.second;
      best = r.first;
    }
  return best;
}

std::string
pcl::GraspEnvelopeDiagnosis::summary () const
{
  if (!available)
    return "no diagnosis";
  std::ostringstream s;
  s << valid << " of " << samples << " samples valid; removed: " << no_target_contact
    << " without target contact, " << palm_occupied << " palm in occupied cells, " << palm_unknown
    << " palm in unknown cells, " << fingers_blocked << " fingers blocked before the target ("
    << fingers_blocked_by_unknown << " by unknown cells), ";
  if (approach_checked)
    s << approach_blocked << " approach blocked (" << approach_blocked_by_unknown << " by unknown cells), ";
  s << outside_cone << " outside the approach cone";
  if (blocking_unknown_cells > 0)
  {
    const Eigen::Vector3f& c = blocking_unknown_centroid;
    s << "; " << blocking_unknown_cells << " blocking unknown cells around (" << c.x () << ", " << c.y ()
      << ", " << c.z () << ")";
  }
  return s.str ();
}
