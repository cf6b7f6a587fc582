#include <pcl_grasp_envelope/tsdf/instance_label_renderer.h>
#include <pcl_grasp_envelope/tsdf/segment_association.h>

#include <algorithm>
#include <cmath>
#include <tuple>

std::size_t
pcl::collectFrameSegments (const ProjectiveFrame& frame, std::uint32_t background_label,
                           FrameSegments& segments)
{
  segments.clear ();
  const std::size_t n = frame.numPixels ();
  const bool have_carve = !frame.carve_only.empty ();
  std::size_t valid = 0;
  for (std::size_t i = 0; i < n; ++i)
  {
    if (!(frame.depth[i] > 0.f))
      continue;
    ++valid;
    const std::uint32_t label = frame.labels[i];
    if (label != background_label && !(have_carve && frame.carve_only[i]))
      segments[label].push_back (static_cast<int> (i));
  }
  return valid;
}

pcl::FrameAssociation
pcl::associateSegments (const MultiTSDFMap& map, const ProjectiveFrame& frame, const FrameSegments& segments,
                        InstanceLabelRenderer& renderer)
{
  const MultiTSDFMapParameters& p = map.getParameters ();
  FrameAssociation a;
  const bool consistent = p.label_mode == InstanceLabelMode::CONSISTENT_IDS;
  std::vector<std::uint32_t> unmatched;
  if (consistent)
  {
    for (const auto& entry : segments)
    {
      const std::uint32_t label = entry.first;
      if (label != 0 && map.hasInstance (label))
        a.segment_to_instance[label] = label;
      else
        unmatched.push_back (label);
    }
  }
  else
  {
    // Overlap with the label image the current maps raycast into the view.
    std::vector<std::uint32_t> rendered;
    std::vector<float> rendered_depth;
    if (map.numInstances () > 0)
      renderer.render (map, frame.intrinsics, frame.camera_to_map, rendered, &rendered_depth);
    std::map<std::uint32_t, std::size_t> rendered_area;
    for (const std::uint32_t r : rendered)
      if (r != 0)
        ++rendered_area[r];
    std::vector<std::tuple<float, std::uint32_t, std::uint32_t>> candidates; // IoU, segment, instance
    for (const auto& [label, pixels] : segments)
    {
      std::map<std::uint32_t, std::size_t> overlap;
      if (!rendered.empty ())
        for (const int i : pixels)
        {
          const std::uint32_t r = rendered[i];
          if (r != 0 && std::abs (rendered_depth[i] - frame.depth[i]) <= p.association_depth_tolerance)
            ++overlap[r];
        }
      for (const auto& [instance, common] : overlap)
      {
        const float iou = static_cast<float> (common)
                          / static_cast<float> (pixels.size () + rendered_area[instance] - common);
        if (iou >= p.min_association_iou)
          candidates.emplace_back (iou, label, instance);
      }
    }
    // Greedy one-to-one matching, best overlaps first.
    std::sort (candidates.begin (), candidates.end (),
               [] (const auto& x, const auto& y) { return std::get<0> (x) > std::get<0> (y); });
    std::map<std::uint32_t, bool> instance_taken;
    for (const auto& [iou, label, instance] : candidates)
      if (!a.segment_to_instance.count (label) && !instance_taken[instance])
      {
        a.segment_to_instance[label] = instance;
        a.segment_iou[label] = iou;
        instance_taken[instance] = true;
      }
    for (const auto& entry : segments)
      if (!a.segment_to_instance.count (entry.first))
        unmatched.push_back (entry.first);
  }
  std::uint32_t next_id = map.getNextInstanceId ();
  for (const std::uint32_t label : unmatched)
  {
    if (segments.at (label).size () < p.min_segment_pixels || (consistent && label == 0))
    {
      a.ignored_segments.push_back (label);
      continue;
    }
    const std::uint32_t id = consistent ? label : next_id++;
    a.segment_to_instance[label] = id;
    a.new_instances.push_back (id);
  }
  return a;
}
