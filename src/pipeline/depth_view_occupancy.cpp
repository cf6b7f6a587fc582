#include "depth_view_occupancy.h"

#include <pcl/conversions.h>
#include <pcl/point_types.h>

#include <cmath>
#include <limits>

void
pcl::grasp_envelope::detail::DepthViewKeeper::offer (const SensorFrame& frame,
                                                     const Eigen::Isometry3f& camera_to_map, bool labels)
{
  const std::size_t number = offered_++;
  if (number % stride_ != 0 || !frame.cloud)
    return;
  DepthView v;
  v.intrinsics = frame.intrinsics;
  v.camera_to_map = camera_to_map;
  const auto& cloud = *frame.cloud;
  v.depth.resize (cloud.size ());
  for (std::size_t i = 0; i < cloud.size (); ++i)
    v.depth[i] = std::isfinite (cloud[i].z) ? cloud[i].z : std::numeric_limits<float>::quiet_NaN ();
  if (labels)
  {
    v.labels.resize (cloud.size ());
    for (std::size_t i = 0; i < cloud.size (); ++i)
      v.labels[i] = cloud[i].label;
  }
  views_.push_back (std::move (v));
  order_.push_back (number);
  if (views_.size () <= max_)
    return;
  // Too many: keep every second one (the stride doubles).
  stride_ *= 2;
  std::vector<DepthView> kept;
  std::vector<std::size_t> kept_order;
  for (std::size_t i = 0; i < views_.size (); ++i)
    if (order_[i] % stride_ == 0)
    {
      kept.push_back (std::move (views_[i]));
      kept_order.push_back (order_[i]);
    }
  views_ = std::move (kept);
  order_ = std::move (kept_order);
}

namespace
{

// The fused surface outside every object: the mesh vertices labelled 0.
std::vector<Eigen::Vector3f>
backgroundSurface (const pcl::PolygonMesh* mesh)
{
  std::vector<Eigen::Vector3f> points;
  if (!mesh)
    return points;
  bool has_label = false;
  for (const auto& f : mesh->cloud.fields)
    has_label = has_label || f.name == "label";
  if (!has_label)
    return points;
  pcl::PointCloud<pcl::PointXYZL> vertices;
  pcl::fromPCLPointCloud2 (mesh->cloud, vertices);
  for (const auto& v : vertices)
    if (v.label == 0 && std::isfinite (v.x))
      points.push_back (v.getVector3fMap ());
  return points;
}

} // namespace

bool
pcl::grasp_envelope::detail::makeDepthViewOccupancy (const DepthViewScene& scene,
                                                     const DepthViewOccupancyParameters& parameters,
                                                     const Eigen::AlignedBox3f& region, float resolution,
                                                     int subdivision,
                                                     DepthViewOccupancySource::Ptr& occupancy,
                                                     std::string& error)
{
  auto source = std::make_shared<DepthViewOccupancySource> ();
  if (!source->setParameters (parameters))
    return error = source->getLastError (), false;
  for (const DepthView& v : scene.views)
    if (!source->addView (v))
      return error = source->getLastError (), false;
  std::vector<LabelledSurface> surfaces;
  for (const PipelineObject& o : scene.objects)
  {
    LabelledSurface s;
    s.id = o.id;
    if (o.surface)
      for (const auto& p : *o.surface)
        s.points.push_back (p.getVector3fMap ());
    surfaces.push_back (std::move (s));
  }
  surfaces.push_back ({0, backgroundSurface (scene.mesh)});
  std::vector<Eigen::Vector3f> target;
  if (scene.target.surface)
    for (const auto& p : *scene.target.surface)
      target.push_back (p.getVector3fMap ());
  source->setTarget (scene.target.id, target);
  source->setSurfaces (surfaces);
  if (scene.solid)
    source->setTargetSolid (scene.solid->shape, scene.solid->pose, scene.solid->radius, scene.solid->height);
  if (scene.support_plane.head<3> ().norm () > 0.f)
    source->setSupportPlane (scene.support_plane, resolution);
  if (!source->prepare (region, resolution, subdivision))
    return error = source->getLastError (), false;
  occupancy = source;
  return true;
}
