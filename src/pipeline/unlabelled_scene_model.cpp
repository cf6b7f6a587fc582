#include <pcl_grasp_envelope/common/instance_palette.h>
#include <pcl_grasp_envelope/common/pose_utils.h>
#include <pcl_grasp_envelope/envelope/point_cloud_occupancy_source.h>
#include <pcl_grasp_envelope/pipeline/unlabelled_scene_model.h>
#include <pcl_grasp_envelope/tsdf/multi_tsdf_map.h>
#include <pcl_grasp_envelope/tsdf/tsdf_mesher.h>

#include <pcl/common/io.h>
#include <pcl/conversions.h>
#include <pcl/kdtree/kdtree_flann.h>

#include <cmath>
#include <limits>

#include "scene_geometry.h"

pcl::UnlabelledSceneModel::UnlabelledSceneModel (const SparseTSDFVolumeParameters& parameters) :
  volume_ (std::make_shared<SparseTSDFVolume> (parameters))
{
  const float v = parameters.voxel_size;
  segmentation_.setRemoveBelowFirstPlane (true);
  segmentation_.setPlaneDistanceThreshold (1.5f * v);
  segmentation_.setClusterTolerance (2.f * v);
  segmentation_.setSupervoxelResolution (v, 4.f * v);
  segmentation_.setClusterSizeLimits (30, std::numeric_limits<std::size_t>::max () >> 1);
  frame_segmentation_.setRemoveBelowFirstPlane (true);
  frame_segmentation_.setClusterSizeLimits (300, std::numeric_limits<std::size_t>::max () >> 1);
}

bool
pcl::UnlabelledSceneModel::integrate (const Cloud::ConstPtr& cloud, const CameraIntrinsics& intrinsics,
                                      const Eigen::Isometry3f& camera_to_map)
{
  volume_->setInputCloud<pcl::PointXYZRGBL> (cloud);
  volume_->setIntrinsics (intrinsics);
  volume_->setSensorPose (camera_to_map);
  if (!volume_->integrate ())
  {
    last_error_ = volume_->getLastError ();
    return false;
  }
  // Only a single frame is segmented as a frame; keep it until a second one arrives.
  if (++fused_frames_ == 1 && cloud->isOrganized ())
    first_frame_ = View{cloud, camera_to_map, intrinsics};
  else
    first_frame_ = View{nullptr, Eigen::Isometry3f::Identity (), CameraIntrinsics ()};
  return true;
}

bool
pcl::UnlabelledSceneModel::addBackgroundFrame (const Cloud::ConstPtr& cloud,
                                               const CameraIntrinsics& intrinsics,
                                               const Eigen::Isometry3f& camera_to_map)
{
  last_error_.clear ();
  constexpr const char* where = "pcl::UnlabelledSceneModel::addBackgroundFrame";
  if (!cloud || !cloud->isOrganized () || cloud->empty ())
    return fail (where, "the empty-scene frame is not an organized cloud");
  if (!(intrinsics.fx > 0.f && intrinsics.fy > 0.f) || intrinsics.width != static_cast<int> (cloud->width)
      || intrinsics.height != static_cast<int> (cloud->height))
    return fail (where, "the empty-scene frame's intrinsics do not match its image size ("
                          + std::to_string (cloud->width) + " x " + std::to_string (cloud->height) + ")");
  if (!isRigidTransform (camera_to_map))
    return fail (where, "the empty-scene frame's camera pose is not a rigid transform");
  backgrounds_.push_back (View{cloud, camera_to_map, intrinsics});
  background_tree_.reset ();
  return true;
}

bool
pcl::UnlabelledSceneModel::isBackground (const Eigen::Vector3f& p) const
{
  // Near a point an empty-scene frame measured. In 3-D rather than along the frame's ray: the
  // fused surface extends a little beyond depth edges, where the ray meets another surface.
  if (!background_tree_)
  {
    pcl::PointCloud<pcl::PointXYZ>::Ptr points (new pcl::PointCloud<pcl::PointXYZ>);
    for (const auto& view : backgrounds_)
      for (const auto& q : *view.cloud)
        if (std::isfinite (q.x) && std::isfinite (q.y) && std::isfinite (q.z))
        {
          pcl::PointXYZ m;
          m.getVector3fMap () = view.camera_to_map * q.getVector3fMap ();
          points->push_back (m);
        }
    if (points->empty ())
      return false;
    background_tree_ = std::make_shared<pcl::KdTreeFLANN<pcl::PointXYZ>> ();
    background_tree_->setInputCloud (points);
  }
  pcl::PointXYZ q;
  q.getVector3fMap () = p;
  pcl::Indices k (1);
  std::vector<float> d (1);
  return background_tree_->nearestKSearch (q, 1, k, d) == 1
         && d[0] <= background_tolerance_ * background_tolerance_;
}

void
pcl::UnlabelledSceneModel::getColoredMesh (pcl::PolygonMesh& mesh) const
{
  pcl::PointCloud<pcl::PointXYZRGBL> vertices;
  std::vector<pcl::Vertices> polygons;
  grasp_envelope::detail::appendVolumeMesh (volume_, 0, pcl::instanceColor (0), vertices, polygons);
  if (!labelled_points_.empty () && !vertices.empty ())
  {
    // A vertex takes the id of the nearest object point within two voxels.
    pcl::KdTreeFLANN<pcl::PointXYZL> tree;
    tree.setInputCloud (labelled_points_.makeShared ());
    const float reach = 2.f * volume_->getParameters ().voxel_size;
    pcl::Indices k (1);
    std::vector<float> d (1);
    for (auto& v : vertices)
    {
      pcl::PointXYZL q;
      q.getVector3fMap () = v.getVector3fMap ();
      if (tree.nearestKSearch (q, 1, k, d) == 1 && d[0] <= reach * reach)
      {
        v.label = labelled_points_[k[0]].label;
        const auto rgb = pcl::instanceColor (v.label);
        v.r = rgb[0];
        v.g = rgb[1];
        v.b = rgb[2];
      }
    }
  }
  grasp_envelope::detail::setMesh (vertices, std::move (polygons), mesh);
}

bool
pcl::UnlabelledSceneModel::findObjects (SceneObjects& found)
{
  last_error_.clear ();
  found = SceneObjects ();
  labelled_points_.clear ();
  const bool ok = segment_single_frame_ && first_frame_.cloud ? segmentFrame (found) : segmentSurface (found);
  if (!ok)
    return false;
  for (const auto& o : found.objects)
    for (const auto& p : *o.surface)
    {
      pcl::PointXYZL q;
      q.getVector3fMap () = p.getVector3fMap ();
      q.label = o.id;
      labelled_points_.push_back (q);
    }
  if (found.objects.empty ())
    found.reason = std::string ("no object is left ")
                   + (found.has_support ? "above the support plane" : "(no support plane was found either)")
                   + (backgrounds_.empty () ? "" : " that differs from the empty-scene frames");
  return true;
}

bool
pcl::UnlabelledSceneModel::segmentFrame (SceneObjects& found)
{
  const Cloud::ConstPtr& frame = first_frame_.cloud;
  const Eigen::Isometry3f& pose = first_frame_.camera_to_map;
  frame_segmentation_.setInputCloud (frame);
  frame_segmentation_.setUpVector (pose.linear ().transpose () * up_);
  pcl::IndicesPtr background (new pcl::Indices);
  if (!backgrounds_.empty ())
    for (std::size_t i = 0; i < frame->size (); ++i)
    {
      const auto& p = (*frame)[i];
      if (std::isfinite (p.z) && isBackground (pose * p.getVector3fMap ()))
        background->push_back (static_cast<pcl::index_t> (i));
    }
  frame_segmentation_.setBackgroundIndices (background);
  InstanceSegmentation s;
  if (!frame_segmentation_.segment (s))
    return fail ("pcl::UnlabelledSceneModel::findObjects",
                 "segmentation of the frame failed: " + frame_segmentation_.getLastError ());
  if (!s.planes.empty ())
  {
    found.has_support = true;
    const Eigen::Vector3f n = pose.linear () * s.planes.front ().head<3> ();
    found.support_normal = n.normalized ();
    found.support_plane << n, s.planes.front ()[3] - n.dot (pose.translation ());
  }
  for (std::size_t c = 0; c < s.clusters.size (); ++c)
  {
    pcl::PointCloud<pcl::PointXYZ>::Ptr points (new pcl::PointCloud<pcl::PointXYZ>);
    points->reserve (s.clusters[c].indices.size ());
    for (const auto i : s.clusters[c].indices)
    {
      pcl::PointXYZ q;
      q.getVector3fMap () = pose * (*frame)[i].getVector3fMap ();
      points->push_back (q);
    }
    found.objects.push_back (
      grasp_envelope::detail::makePipelineObject (static_cast<std::uint32_t> (c + 1), points));
  }
  return true;
}

bool
pcl::UnlabelledSceneModel::segmentSurface (SceneObjects& found)
{
  constexpr const char* where = "pcl::UnlabelledSceneModel::findObjects";
  // The mesh's vertices: their normals face free space, which the convexity test of the
  // segmentation needs on the far side of objects seen from several sides.
  pcl::PointCloud<pcl::PointXYZ>::Ptr surface (new pcl::PointCloud<pcl::PointXYZ>);
  pcl::PointCloud<pcl::Normal>::Ptr normals (new pcl::PointCloud<pcl::Normal>);
  {
    TSDFMesher mesher;
    mesher.setInputVolume (volume_);
    mesher.update ();
    pcl::PointCloud<pcl::PointXYZRGBNormal> vertices;
    mesher.getSurfaceCloud (vertices);
    surface->reserve (vertices.size ());
    normals->reserve (vertices.size ());
    for (const auto& v : vertices)
    {
      surface->push_back (pcl::PointXYZ (v.x, v.y, v.z));
      normals->push_back (pcl::Normal (v.normal_x, v.normal_y, v.normal_z));
    }
  }
  if (surface->empty ())
    return fail (where, "the fused map has no surface");
  segmentation_.setInputCloud (surface);
  segmentation_.setInputNormals (normals);
  segmentation_.setUpVector (up_);
  pcl::IndicesPtr background (new pcl::Indices);
  if (!backgrounds_.empty ())
    for (std::size_t i = 0; i < surface->size (); ++i)
      if (isBackground ((*surface)[i].getVector3fMap ()))
        background->push_back (static_cast<pcl::index_t> (i));
  segmentation_.setBackgroundIndices (background);
  InstanceSegmentation s;
  if (!segmentation_.segment (s))
    return fail (where, "segmentation of the fused surface failed: " + segmentation_.getLastError ());
  if (!s.planes.empty ())
  {
    found.has_support = true;
    found.support_normal = s.planes.front ().head<3> ().normalized ();
    found.support_plane = s.planes.front ();
  }
  for (std::size_t c = 0; c < s.clusters.size (); ++c)
  {
    pcl::PointCloud<pcl::PointXYZ>::Ptr points (new pcl::PointCloud<pcl::PointXYZ>);
    pcl::copyPointCloud (*surface, s.clusters[c], *points);
    found.objects.push_back (
      grasp_envelope::detail::makePipelineObject (static_cast<std::uint32_t> (c + 1), points));
  }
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
