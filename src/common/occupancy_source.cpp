#include <pcl_grasp_envelope/common/error.h>
#include <pcl_grasp_envelope/common/occupancy_source.h>

#include <cmath>

const char*
pcl::cellLabelName (CellLabel label)
{
  switch (label)
  {
  case CellLabel::FREE:
    return "free";
  case CellLabel::UNKNOWN:
    return "unknown";
  case CellLabel::BACKGROUND:
    return "background";
  case CellLabel::OTHER_OBJECT:
    return "other";
  case CellLabel::TARGET:
    return "target";
  }
  return "invalid";
}

bool
pcl::OccupancySource::getSubCells (const std::vector<OccupancyCell>& coarse, float resolution,
                                   int subdivision, bool include_unknown, std::vector<OccupancyCell>& fine,
                                   std::vector<std::uint32_t>& begin) const
{
  fine.clear ();
  begin.assign (1, 0);
  if (!std::isfinite (resolution) || !(resolution > 0.f) || subdivision < 1)
    return grasp_envelope::reportError ("pcl::OccupancySource::getSubCells",
                                        "the resolution must be positive and the subdivision at least 1");
  const float fine_res = resolution / static_cast<float> (subdivision);
  const std::size_t all = static_cast<std::size_t> (subdivision) * subdivision * subdivision;
  std::vector<OccupancyCell> here;
  for (const OccupancyCell& c : coarse)
  {
    here.clear ();
    // The fine centres lie a quarter of a fine cell inside this box; its faces are far from them.
    const Eigen::Vector3f lo = c.index.cast<float> () * resolution;
    const Eigen::AlignedBox3f box (lo.array () + 0.25f * fine_res,
                                   lo.array () + resolution - 0.25f * fine_res);
    if (subdivision > 1 && !getCells (box, fine_res, include_unknown, here))
      return false;
    bool uniform = subdivision == 1 || here.size () == all;
    for (std::size_t i = 0; uniform && i < here.size (); ++i)
      uniform = here[i].label == c.label;
    if (!uniform)
      fine.insert (fine.end (), here.begin (), here.end ());
    begin.push_back (static_cast<std::uint32_t> (fine.size ()));
  }
  return true;
}
