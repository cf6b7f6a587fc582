#include <pcl_grasp_envelope/common/instance_palette.h>
#include <pcl_grasp_envelope/pipeline/labelled_scene_model.h>
#include <pcl_grasp_envelope/segmentation/unlabelled_instance_segmentation.h>

#include "scene_geometry.h"

pcl::LabelledSceneModel::LabelledSceneModel (const MultiTSDFMapParameters& parameters) :
  map_ (std::make_shared<MultiTSDFMap> (parameters))
{
}

bool
pcl::LabelledSceneModel::integrate (const Cloud::ConstPtr& cloud, const CameraIntrinsics& intrinsics,
                                    const Eigen::Isometry3f& camera_to_map)
{
  map_->setInputCloud<pcl::PointXYZRGBL> (cloud);
  map_->setIntrinsics (intrinsics);
  map_->setSensorPose (camera_to_map);
  if (map_->integrate ())
    return true;
  last_error_ = map_->getLastError ();
  return false;
}

void
pcl::LabelledSceneModel::getColoredMesh (pcl::PolygonMesh& mesh) const
{
  pcl::PointCloud<pcl::PointXYZRGBL> vertices;
  std::vector<pcl::Vertices> polygons;
  grasp_envelope::detail::appendVolumeMesh (map_->getBackgroundVolume (), 0, pcl::instanceColor (0), vertices,
                                            polygons);
  for (const std::uint32_t id : map_->getInstanceIds ())
    grasp_envelope::detail::appendVolumeMesh (map_->getInstance (id)->volume, id, pcl::instanceColor (id),
                                              vertices, polygons);
  grasp_envelope::detail::setMesh (vertices, std::move (polygons), mesh);
}

bool
pcl::LabelledSceneModel::findObjects (SceneObjects& found)
{
  last_error_.clear ();
  found = SceneObjects ();
  const std::vector<std::uint32_t> ids = map_->getInstanceIds ();
  for (const std::uint32_t id : ids)
  {
    pcl::PointCloud<pcl::PointXYZ>::Ptr surface (new pcl::PointCloud<pcl::PointXYZ>);
    if (!map_->getInstanceSurface (id, *surface) || surface->size () < min_object_points_)
      continue;
    found.objects.push_back (grasp_envelope::detail::makePipelineObject (id, surface));
  }
  if (found.objects.empty ())
    found.reason = ids.empty () ? "no labelled instance was fused (every labelled pixel is background)"
                                : "none of the " + std::to_string (ids.size ())
                                    + " labelled instances has a surface of at least "
                                    + std::to_string (min_object_points_) + " points";

  if (up_.norm () <= 1e-6f)
  {
    // The objects do not need the support; the up vector of a map without one does: the
    // largest plane of the background.
    pcl::PointCloud<pcl::PointXYZ>::Ptr background (new pcl::PointCloud<pcl::PointXYZ>);
    grasp_envelope::detail::extractSurfacePoints (map_->getBackground (), *background);
    UnlabelledInstanceSegmentation<pcl::PointXYZ> segmentation;
    segmentation.setInputCloud (background);
    InstanceSegmentation s;
    if (!background->empty () && segmentation.segment (s) && !s.planes.empty ())
    {
      found.has_support = true;
      found.support_normal = s.planes.front ().head<3> ().normalized ();
    }
  }
  return true;
}

bool
pcl::LabelledSceneModel::getOccupancySource (const PipelineObject& target,
                                             OccupancySource::ConstPtr& occupancy)
{
  last_error_.clear ();
  if (!map_->setTargetInstance (target.id))
    return fail ("pcl::LabelledSceneModel::getOccupancySource",
                 "the map has no instance " + std::to_string (target.id));
  occupancy = map_;
  return true;
}
