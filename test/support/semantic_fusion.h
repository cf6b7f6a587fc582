#pragma once
// The semantic shelf fused into a MultiTSDFMap from front views, and its checks against the
// scene's true objects: shared by the map's own tests and the envelope tests on the map.

#include <pcl_grasp_envelope/tsdf/multi_tsdf_map.h>

#include <gtest/gtest.h>

#include <cstdio>
#include <map>
#include <memory>
#include <set>
#include <string>

#include "support/semantic_scenes.h"

namespace pcl_ge_test
{

inline constexpr float kFine = 0.005f;

inline const pcl::CameraIntrinsics kCamera = pcl::CameraIntrinsics::primeSenseDefault ();

/** The shelf scene fused from 4 front views, labels either as rendered (consistent) or
 * replaced per frame by scrambled segment ids. */
inline pcl::MultiTSDFMap::Ptr
fuseShelf (pcl::InstanceLabelMode mode, std::map<std::uint32_t, std::uint32_t>* first_frame_ids = nullptr)
{
  const auto scene = shelfScene ();
  pcl::MultiTSDFMap::Parameters p;
  p.label_mode = mode;
  auto map = std::make_shared<pcl::MultiTSDFMap> (p);
  const auto views = frontViews (4);
  for (std::size_t f = 0; f < views.size (); ++f)
  {
    auto cloud = renderLabelled (scene, kCamera, views[f], 0.001f, static_cast<unsigned> (f + 1));
    if (mode == pcl::InstanceLabelMode::PER_FRAME_SEGMENTS)
      for (auto& pt : *cloud)
        if (pt.label != 0)
          pt.label = 100 + ((pt.label * 7 + f * 3) % 11); // ids that mean nothing across frames
    std::map<std::uint32_t, std::string> classes;
    for (const auto& o : scene.objects)
      if (o.label != 0)
      {
        const std::uint32_t seg
          = mode == pcl::InstanceLabelMode::PER_FRAME_SEGMENTS ? 100 + ((o.label * 7 + f * 3) % 11) : o.label;
        classes[seg] = o.kind == SceneObject::Kind::Sphere     ? "ball"
                       : o.kind == SceneObject::Kind::Cylinder ? "can"
                                                               : "box";
        if (f == 0 && first_frame_ids)
          (*first_frame_ids)[o.label] = seg;
      }
    map->setInputCloud<pcl::PointXYZL> (cloud);
    map->setIntrinsics (kCamera);
    map->setSensorPose (views[f]);
    map->setSegmentClasses (classes);
    EXPECT_TRUE (map->integrate ()) << "frame " << f;
  }
  return map;
}

/** fuseShelf with explicit instance parameters (thread count). */
inline pcl::MultiTSDFMap::Ptr
fuseShelfWith (const pcl::MultiTSDFMap::Parameters& p)
{
  const auto scene = shelfScene ();
  auto map = std::make_shared<pcl::MultiTSDFMap> (p);
  const auto views = frontViews (4);
  for (std::size_t f = 0; f < views.size (); ++f)
  {
    map->setInputCloud<pcl::PointXYZL> (
      renderLabelled (scene, kCamera, views[f], 0.001f, static_cast<unsigned> (f + 1)));
    map->setIntrinsics (kCamera);
    map->setSensorPose (views[f]);
    EXPECT_TRUE (map->integrate ());
  }
  return map;
}

/** Instance id → true scene label, by majority of its surface points' nearest objects;
 * \a purity gets the fraction of surface points (all instances) on their true object. */
inline std::map<std::uint32_t, std::uint32_t>
trueLabels (const pcl::MultiTSDFMap& map, const SemanticScene& scene, double& purity)
{
  std::map<std::uint32_t, std::uint32_t> truth;
  std::size_t total = 0, right = 0;
  for (const std::uint32_t id : map.getInstanceIds ())
  {
    pcl::PointCloud<pcl::PointXYZ> surface;
    EXPECT_TRUE (map.getInstanceSurface (id, surface));
    std::map<std::uint32_t, std::size_t> votes;
    for (const auto& p : surface)
      ++votes[scene.objects[scene.nearest (p.getVector3fMap ())].label];
    std::uint32_t best = 0;
    std::size_t most = 0;
    for (const auto& [label, n] : votes)
      if (n > most)
        best = label, most = n;
    truth[id] = best;
    total += surface.size ();
    right += most;
  }
  purity = total ? static_cast<double> (right) / total : 0.0;
  return truth;
}

inline void
expectOneInstancePerObject (const pcl::MultiTSDFMap& map)
{
  const auto scene = shelfScene ();
  ASSERT_EQ (map.numInstances (), 4u);
  double purity = 0.0;
  const auto truth = trueLabels (map, scene, purity);
  std::set<std::uint32_t> objects;
  for (const auto& entry : truth)
    objects.insert (entry.second);
  EXPECT_EQ (objects, (std::set<std::uint32_t>{1, 2, 3, 4}));
  EXPECT_GE (purity, 0.95) << "surface points on their true object";
  std::printf ("surface points on their true object: %.2f %%\n", 100.0 * purity);
}

} // namespace pcl_ge_test
