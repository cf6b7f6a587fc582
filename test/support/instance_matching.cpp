#include "support/instance_matching.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>
#include <unordered_set>

std::map<std::uint32_t, std::vector<int>>
pcl_ge_test::mosdObjects (const pcl::PointCloud<pcl::PointXYZRGBL>& cloud, std::size_t min_points)
{
  std::map<std::uint32_t, std::vector<int>> objects;
  for (std::size_t i = 0; i < cloud.size (); ++i)
  {
    const auto& p = cloud[i];
    if (!std::isfinite (p.x) || !std::isfinite (p.y) || !std::isfinite (p.z))
      continue;
    const std::uint32_t id = p.label / 10;
    if (id >= 2)
      objects[id].push_back (static_cast<int> (i));
  }
  for (auto it = objects.begin (); it != objects.end ();)
    it = it->second.size () < min_points ? objects.erase (it) : std::next (it);
  return objects;
}

std::size_t
pcl_ge_test::matchByIoU (const std::map<std::uint32_t, std::vector<int>>& truth,
                         const std::vector<std::vector<int>>& segments, double min_iou, std::string* report)
{
  std::vector<std::unordered_set<int>> sets;
  for (const auto& s : segments)
    sets.emplace_back (s.begin (), s.end ());
  std::set<std::size_t> taken;
  std::size_t matched = 0;
  std::ostringstream out;
  for (const auto& [id, points] : truth)
  {
    double best = 0.0;
    std::size_t best_segment = segments.size ();
    for (std::size_t s = 0; s < sets.size (); ++s)
    {
      std::size_t common = 0;
      for (int i : points)
        common += sets[s].count (i);
      const double iou = static_cast<double> (common) / (points.size () + sets[s].size () - common);
      if (iou > best)
        best = iou, best_segment = s;
    }
    const bool ok = best >= min_iou && best_segment < segments.size () && taken.insert (best_segment).second;
    matched += ok;
    out << "object " << id << " (" << points.size () << " points): best IoU " << best
        << (ok ? "" : " NOT MATCHED") << "\n";
  }
  out << segments.size () << " segments, " << truth.size () << " objects\n";
  if (report)
    *report = out.str ();
  return matched;
}
