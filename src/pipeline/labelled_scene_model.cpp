#include <pcl_grasp_envelope/common/instance_palette.h>
#include <pcl_grasp_envelope/pipeline/labelled_scene_model.h>
#include <pcl_grasp_envelope/segmentation/unlabelled_instance_segmentation.h>

#include <pcl/ModelCoefficients.h>
#include <pcl/common/centroid.h>
#include <pcl/common/eigen.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/segmentation/sac_segmentation.h>

#include <algorithm>
#include <cmath>
#include <limits>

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

bool
pcl::LabelledSceneModel::findSupportBelow (const PipelineObject& object, const Eigen::Vector3f& up,
                                           Eigen::Vector4f& plane) const
{
  if (!object.surface || object.surface->empty () || !(up.norm () > 0.f) || !up.allFinite ())
    return false;
  const Eigen::Vector3f n = up.normalized ();
  float foot = std::numeric_limits<float>::infinity ();
  Eigen::Vector3f lowest = Eigen::Vector3f::Zero ();
  for (const auto& p : *object.surface)
  {
    const float h = n.dot (p.getVector3fMap ()); // NaN for a non-finite point
    if (std::isfinite (h) && h < foot)
    {
      foot = h;
      lowest = p.getVector3fMap ();
    }
  }
  if (!std::isfinite (foot) || object.bounds.isEmpty ())
    return false;
  constexpr float kAround = 0.08f, kBelow = 0.08f, kAbove = 0.02f;
  const Eigen::AlignedBox3f region (object.bounds.min ().array () - kAround,
                                    object.bounds.max ().array () + kAround);
  std::vector<Eigen::Vector3f> cells;
  map_->getBackground ().getEvidencePoints (region, cells);
  pcl::PointCloud<pcl::PointXYZ>::Ptr near (new pcl::PointCloud<pcl::PointXYZ>);
  for (const auto& c : cells)
  {
    const float h = n.dot (c);
    if (h >= foot - kBelow && h <= foot + kAbove)
      near->push_back (pcl::PointXYZ (c.x (), c.y (), c.z ()));
  }
  constexpr std::size_t kMinCells = 30;
  if (near->size () < kMinCells)
    return false;
  pcl::SACSegmentation<pcl::PointXYZ> sac;
  sac.setModelType (pcl::SACMODEL_PERPENDICULAR_PLANE);
  sac.setMethodType (pcl::SAC_RANSAC);
  sac.setAxis (n);
  sac.setEpsAngle (15.f * static_cast<float> (M_PI) / 180.f);
  // Evidence cells stand for points within half a cell of their centres.
  sac.setDistanceThreshold (std::max (0.005f, map_->getBackground ().getParameters ().voxel_size));
  sac.setMaxIterations (200);
  sac.setInputCloud (near);
  pcl::PointIndices inliers;
  pcl::ModelCoefficients coefficients;
  sac.segment (inliers, coefficients);
  if (inliers.indices.size () < kMinCells || coefficients.values.size () != 4)
    return false;
  Eigen::Vector4f p (coefficients.values[0], coefficients.values[1], coefficients.values[2],
                     coefficients.values[3]);
  const float norm = p.head<3> ().norm ();
  if (!(norm > 0.f) || !p.allFinite ())
    return false;
  p /= norm;
  if (p.head<3> ().dot (n) < 0.f)
    p = -p;
  // The inlier cells themselves must lie on a plane within 15° of up: a steeper surface (a
  // board tilted by more) also leaves a strip of cells within the threshold of some plane at
  // the angle limit, which is not its plane.
  Eigen::Matrix3f covariance;
  Eigen::Vector4f centroid;
  pcl::computeMeanAndCovarianceMatrix (*near, inliers, covariance, centroid);
  float smallest = 0.f;
  Eigen::Vector3f inlier_normal;
  pcl::eigen33 (covariance, smallest, inlier_normal);
  if (std::abs (inlier_normal.dot (n)) < std::cos (15.f * static_cast<float> (M_PI) / 180.f))
    return false;
  // The object's lowest point lies above the plane, or at most kAbove under it (noise).
  if (p.head<3> ().dot (lowest) + p[3] < -kAbove)
    return false;
  plane = p;
  return true;
}
