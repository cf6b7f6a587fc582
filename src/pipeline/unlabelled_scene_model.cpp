#include <pcl_grasp_envelope/common/instance_palette.h>
#include <pcl_grasp_envelope/envelope/point_cloud_occupancy_source.h>
#include <pcl_grasp_envelope/pipeline/unlabelled_scene_model.h>
#include <pcl_grasp_envelope/tsdf/multi_tsdf_map.h>

#include <pcl/common/io.h>

#include <limits>

#include "scene_geometry.h"

pcl::UnlabelledSceneModel::UnlabelledSceneModel (const SparseTSDFVolumeParameters& parameters) :
  volume_ (std::make_shared<SparseTSDFVolume> (parameters))
{
  const float v = parameters.voxel_size;
  segmentation_.setRemoveBelowFirstPlane (true);
  segmentation_.setPlaneDistanceThreshold (1.5f * v);
  segmentation_.setClusterTolerance (2.f * v);
  segmentation_.setClusterSizeLimits (30, std::numeric_limits<std::size_t>::max () >> 1);
}

bool
pcl::UnlabelledSceneModel::integrate (const Cloud::ConstPtr& cloud, const CameraIntrinsics& intrinsics,
                                      const Eigen::Isometry3f& camera_to_map)
{
  volume_->setInputCloud<pcl::PointXYZRGBL> (cloud);
  volume_->setIntrinsics (intrinsics);
  volume_->setSensorPose (camera_to_map);
  if (volume_->integrate ())
    return true;
  last_error_ = volume_->getLastError ();
  return false;
}

void
pcl::UnlabelledSceneModel::getColoredMesh (pcl::PolygonMesh& mesh) const
{
  pcl::PointCloud<pcl::PointXYZRGBL> vertices;
  std::vector<pcl::Vertices> polygons;
  grasp_envelope::detail::appendVolumeMesh (volume_, 0, pcl::instanceColor (0), vertices, polygons);
  grasp_envelope::detail::setMesh (vertices, std::move (polygons), mesh);
}

bool
pcl::UnlabelledSceneModel::findObjects (SceneObjects& found)
{
  constexpr const char* where = "pcl::UnlabelledSceneModel::findObjects";
  last_error_.clear ();
  found = SceneObjects ();
  pcl::PointCloud<pcl::PointXYZ>::Ptr surface (new pcl::PointCloud<pcl::PointXYZ>);
  grasp_envelope::detail::extractSurfacePoints (*volume_, *surface);
  if (surface->empty ())
    return fail (where, "the fused map has no surface");
  segmentation_.setInputCloud (surface);
  segmentation_.setUpVector (up_);
  InstanceSegmentation s;
  if (!segmentation_.segment (s))
    return fail (where, "segmentation of the fused surface failed: " + segmentation_.getLastError ());
  if (!s.planes.empty ())
  {
    found.has_support = true;
    found.support_normal = s.planes.front ().head<3> ().normalized ();
  }
  for (std::size_t c = 0; c < s.clusters.size (); ++c)
  {
    pcl::PointCloud<pcl::PointXYZ>::Ptr points (new pcl::PointCloud<pcl::PointXYZ>);
    pcl::copyPointCloud (*surface, s.clusters[c], *points);
    found.objects.push_back (
      grasp_envelope::detail::makePipelineObject (static_cast<std::uint32_t> (c + 1), points));
  }
  if (found.objects.empty ())
    found.reason = std::string ("no cluster of surface points is left ")
                   + (found.has_support ? "above the support plane" : "(no support plane was found either)");
  return true;
}

bool
pcl::UnlabelledSceneModel::getOccupancySource (const PipelineObject& target,
                                               OccupancySource::ConstPtr& occupancy)
{
  last_error_.clear ();
  if (!target.surface || target.surface->empty ())
    return fail ("pcl::UnlabelledSceneModel::getOccupancySource",
                 "object " + std::to_string (target.id) + " has no surface points to mark as the target");
  auto marking = std::make_shared<TargetMarkingOccupancySource> (volume_);
  std::vector<Eigen::Vector3f> points;
  points.reserve (target.surface->size ());
  for (const auto& p : *target.surface)
    points.push_back (p.getVector3fMap ());
  marking->setTargetPoints (points);
  occupancy = marking;
  return true;
}
