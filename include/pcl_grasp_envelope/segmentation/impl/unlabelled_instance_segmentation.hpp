#pragma once

#include <pcl_grasp_envelope/common/error.h>
#include <pcl_grasp_envelope/segmentation/unlabelled_instance_segmentation.h>

#include <pcl/features/integral_image_normal.h>
#include <pcl/filters/extract_indices.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>
#include <pcl/segmentation/lccp_segmentation.h>
#include <pcl/segmentation/organized_multi_plane_segmentation.h>
#include <pcl/segmentation/sac_segmentation.h>
#include <pcl/segmentation/supervoxel_clustering.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

template <typename PointT>
bool
pcl::UnlabelledInstanceSegmentation<PointT>::fail (const std::string& message)
{
  return grasp_envelope::reportError ("pcl::UnlabelledInstanceSegmentation::segment", message, &last_error_);
}

template <typename PointT>
void
pcl::UnlabelledInstanceSegmentation<PointT>::orientPlane (Eigen::Vector4f& c) const
{
  c /= c.head<3> ().norm ();
  const bool use_up = up_.norm () > 1e-6f;
  const bool flip = use_up ? c.head<3> ().dot (up_) < 0.f : c.head<3> ().dot (viewpoint_) + c[3] < 0.f;
  if (flip)
    c = -c;
}

template <typename PointT>
bool
pcl::UnlabelledInstanceSegmentation<PointT>::segment (InstanceSegmentation& result)
{
  result = InstanceSegmentation ();
  last_error_.clear ();
  if (!input_)
    return fail ("no input cloud (call setInputCloud first)");
  if (!(plane_threshold_ > 0.f) || !(cluster_tolerance_ > 0.f) || max_planes_ < 0
      || !(min_plane_fraction_ >= 0.f && min_plane_fraction_ <= 1.f) || !up_.allFinite ())
    return fail ("plane threshold and cluster tolerance must be positive, the plane count and "
                 "fraction in range, the up vector finite");
  if (method_ == ClusterMethod::LOCALLY_CONVEX
      && !(voxel_resolution_ > 0.f && seed_resolution_ > voxel_resolution_ && concavity_tolerance_ >= 0.f))
    return fail ("the supervoxel resolution must be positive, the seed resolution larger than it and the "
                 "concavity tolerance non-negative");
  if (normals_ && normals_->size () != input_->size ())
    return fail ("the input normals (" + std::to_string (normals_->size ())
                 + ") do not match the input cloud's points (" + std::to_string (input_->size ()) + ")");
  if (!pcl::PCLBase<PointT>::initCompute ())
    return fail ("invalid indices for the input cloud");

  // Work on the finite points; remaining holds indices into the input cloud.
  pcl::IndicesPtr remaining (new pcl::Indices);
  remaining->reserve (indices_->size ());
  for (const auto i : *indices_)
  {
    const PointT& p = (*input_)[i];
    if (std::isfinite (p.x) && std::isfinite (p.y) && std::isfinite (p.z))
      remaining->push_back (i);
  }
  pcl::PCLBase<PointT>::deinitCompute ();
  if (remaining->empty ())
    return fail ("the input cloud has no finite point");

  if (input_->isOrganized () && input_->width >= 16 && input_->height >= 16)
    removeOrganizedPlanes (remaining, remaining->size (), result);
  else
    removeSacPlanes (remaining, result);

  if (background_ && !background_->empty ())
  {
    std::vector<char> is_background (input_->size (), 0);
    for (const auto i : *background_)
      if (i >= 0 && static_cast<std::size_t> (i) < input_->size ())
        is_background[i] = 1;
    pcl::IndicesPtr rest (new pcl::Indices);
    for (const auto i : *remaining)
      if (!is_background[i])
        rest->push_back (i);
    remaining = rest;
  }
  if (remaining->empty ())
    return true;
  if (method_ == ClusterMethod::EUCLIDEAN)
    clusterEuclidean (remaining, result.clusters);
  else
    clusterLocallyConvex (*remaining, result.clusters);
  std::sort (result.clusters.begin (), result.clusters.end (),
             [] (const pcl::PointIndices& a, const pcl::PointIndices& b)
             { return a.indices.size () > b.indices.size (); });
  return true;
}

template <typename PointT>
void
pcl::UnlabelledInstanceSegmentation<PointT>::removeSacPlanes (pcl::IndicesPtr& remaining,
                                                              InstanceSegmentation& result)
{
  const bool use_up = up_.norm () > 1e-6f;
  for (int plane = 0; plane < max_planes_ && remaining->size () >= 3; ++plane)
  {
    pcl::SACSegmentation<PointT> sac;
    sac.setOptimizeCoefficients (true);
    sac.setMethodType (pcl::SAC_RANSAC);
    sac.setMaxIterations (1000);
    sac.setDistanceThreshold (plane_threshold_);
    if (use_up)
    {
      sac.setModelType (pcl::SACMODEL_PERPENDICULAR_PLANE);
      sac.setAxis (up_.normalized ());
      sac.setEpsAngle (eps_angle_);
    }
    else
      sac.setModelType (pcl::SACMODEL_PLANE);
    sac.setInputCloud (input_);
    sac.setIndices (remaining);
    pcl::PointIndices inliers;
    pcl::ModelCoefficients coefficients;
    sac.segment (inliers, coefficients);
    if (coefficients.values.size () != 4 || inliers.indices.size () < min_plane_fraction_ * remaining->size ()
        || inliers.indices.empty ())
      break;
    Eigen::Vector4f c (coefficients.values[0], coefficients.values[1], coefficients.values[2],
                       coefficients.values[3]);
    orientPlane (c);

    std::vector<char> removed (input_->size (), 0);
    for (const auto i : inliers.indices)
      removed[i] = 1;
    if (plane == 0 && remove_below_)
      for (const auto i : *remaining)
        if (c.head<3> ().dot ((*input_)[i].getVector3fMap ()) + c[3] < 0.f)
          removed[i] = 1;
    pcl::IndicesPtr rest (new pcl::Indices);
    rest->reserve (remaining->size ());
    for (const auto i : *remaining)
      if (!removed[i])
        rest->push_back (i);
    remaining = rest;
    result.planes.push_back (c);
    result.plane_inliers.push_back (inliers);
  }
}

template <typename PointT>
void
pcl::UnlabelledInstanceSegmentation<PointT>::removeOrganizedPlanes (pcl::IndicesPtr& remaining,
                                                                    std::size_t num_finite,
                                                                    InstanceSegmentation& result)
{
  if (max_planes_ == 0)
    return;
  pcl::PointCloud<pcl::Normal>::Ptr normals (new pcl::PointCloud<pcl::Normal>);
  pcl::IntegralImageNormalEstimation<PointT, pcl::Normal> estimation;
  estimation.setNormalEstimationMethod (estimation.COVARIANCE_MATRIX);
  estimation.setMaxDepthChangeFactor (0.02f);
  estimation.setNormalSmoothingSize (10.f);
  estimation.setViewPoint (viewpoint_.x (), viewpoint_.y (), viewpoint_.z ());
  estimation.setInputCloud (input_);
  estimation.compute (*normals);

  pcl::OrganizedMultiPlaneSegmentation<PointT, pcl::Normal, pcl::Label> planes;
  planes.setMinInliers (static_cast<unsigned> (std::max<std::size_t> (
    100, static_cast<std::size_t> (min_plane_fraction_ * static_cast<float> (num_finite)))));
  planes.setAngularThreshold (3.f * static_cast<float> (M_PI) / 180.f);
  planes.setDistanceThreshold (2.f * plane_threshold_);
  planes.setInputNormals (normals);
  planes.setInputCloud (input_);
  std::vector<pcl::PlanarRegion<PointT>, Eigen::aligned_allocator<pcl::PlanarRegion<PointT>>> regions;
  std::vector<pcl::ModelCoefficients> coefficients;
  std::vector<pcl::PointIndices> inliers, label_indices, boundaries;
  pcl::PointCloud<pcl::Label>::Ptr labels (new pcl::PointCloud<pcl::Label>);
  planes.segmentAndRefine (regions, coefficients, inliers, labels, label_indices, boundaries);

  // Largest qualifying regions first.
  std::vector<std::size_t> order (inliers.size ());
  for (std::size_t i = 0; i < order.size (); ++i)
    order[i] = i;
  std::sort (order.begin (), order.end (),
             [&] (std::size_t a, std::size_t b)
             { return inliers[a].indices.size () > inliers[b].indices.size (); });
  const bool use_up = up_.norm () > 1e-6f;
  const float cos_eps = std::cos (eps_angle_);
  std::vector<char> removed (input_->size (), 0);
  for (const std::size_t r : order)
  {
    if (static_cast<int> (result.planes.size ()) >= max_planes_)
      break;
    if (coefficients[r].values.size () != 4)
      continue;
    Eigen::Vector4f c (coefficients[r].values[0], coefficients[r].values[1], coefficients[r].values[2],
                       coefficients[r].values[3]);
    if (!c.allFinite () || !(c.head<3> ().norm () > 0.f))
      continue;
    orientPlane (c);
    if (use_up && c.head<3> ().dot (up_.normalized ()) < cos_eps)
      continue;
    // Every point near the plane whose normal is parallel to it (the support seen between
    // the objects; not the region itself, whose loose distance bound takes in the objects'
    // feet); points very close to it whatever their normal (the noisy rim of the support);
    // and, for the first plane, optionally all below it.
    const bool below = result.planes.empty () && remove_below_;
    for (const auto i : *remaining)
    {
      const float s = c.head<3> ().dot ((*input_)[i].getVector3fMap ()) + c[3];
      const Eigen::Vector3f n = (*normals)[i].getNormalVector3fMap ();
      if (below && s < 0.f)
        removed[i] = 1;
      else if (std::abs (s) <= 0.5f * plane_threshold_)
        removed[i] = 1;
      else if (std::abs (s) <= plane_threshold_
               && (!n.allFinite () || std::abs (n.dot (c.head<3> ())) > 0.9f))
        removed[i] = 1;
    }
    result.planes.push_back (c);
    result.plane_inliers.push_back (inliers[r]);
  }
  pcl::IndicesPtr rest (new pcl::Indices);
  rest->reserve (remaining->size ());
  for (const auto i : *remaining)
    if (!removed[i])
      rest->push_back (i);
  remaining = rest;
}

template <typename PointT>
void
pcl::UnlabelledInstanceSegmentation<PointT>::clusterEuclidean (const pcl::IndicesPtr& points,
                                                               std::vector<pcl::PointIndices>& clusters) const
{
  auto tree = std::make_shared<pcl::search::KdTree<PointT>> ();
  tree->setInputCloud (input_, points);
  pcl::EuclideanClusterExtraction<PointT> clustering;
  clustering.setClusterTolerance (cluster_tolerance_);
  clustering.setMinClusterSize (
    static_cast<pcl::uindex_t> (std::min<std::size_t> (min_cluster_size_, 0x7fffffff)));
  clustering.setMaxClusterSize (
    static_cast<pcl::uindex_t> (std::min<std::size_t> (max_cluster_size_, 0x7fffffff)));
  clustering.setSearchMethod (tree);
  clustering.setInputCloud (input_);
  clustering.setIndices (points);
  clustering.extract (clusters);
}

template <typename PointT>
void
pcl::UnlabelledInstanceSegmentation<PointT>::clusterLocallyConvex (
  const pcl::Indices& points, std::vector<pcl::PointIndices>& clusters) const
{
  using Voxel = pcl::PointXYZ;
  pcl::PointCloud<Voxel>::Ptr cloud (new pcl::PointCloud<Voxel>);
  cloud->resize (points.size ());
  for (std::size_t i = 0; i < points.size (); ++i)
    (*cloud)[i].getVector3fMap () = (*input_)[points[i]].getVector3fMap ();

  pcl::SupervoxelClustering<Voxel> supervoxels (voxel_resolution_, seed_resolution_);
  // A camera-frame sensor cloud: voxels grow with depth as the pixel footprint does.
  supervoxels.setUseSingleCameraTransform (input_->isOrganized () && viewpoint_.norm () <= 1e-6f);
  supervoxels.setInputCloud (cloud);
  supervoxels.setColorImportance (0.f);
  supervoxels.setSpatialImportance (1.f);
  supervoxels.setNormalImportance (4.f);
  std::map<std::uint32_t, typename pcl::Supervoxel<Voxel>::Ptr> voxels;
  supervoxels.extract (voxels);
  if (voxels.empty ())
    return;
  std::multimap<std::uint32_t, std::uint32_t> adjacency;
  supervoxels.getSupervoxelAdjacency (adjacency);
  pcl::PointCloud<pcl::PointXYZL>::Ptr labelled = supervoxels.getLabeledCloud ();

  // PCL faces every supervoxel normal towards the origin; the convexity test needs them
  // towards the free side: the given normals', else the viewpoint's.
  std::map<std::uint32_t, Eigen::Vector3f> facing;
  for (std::size_t i = 0; i < labelled->size () && i < points.size (); ++i)
  {
    const std::uint32_t label = (*labelled)[i].label;
    if (label == 0)
      continue;
    const Eigen::Vector3f p = (*input_)[points[i]].getVector3fMap ();
    Eigen::Vector3f n = normals_ ? Eigen::Vector3f ((*normals_)[points[i]].getNormalVector3fMap ())
                                 : Eigen::Vector3f (viewpoint_ - p);
    if (!n.allFinite () || !(n.norm () > 0.f))
      continue;
    auto it = facing.emplace (label, Eigen::Vector3f::Zero ()).first;
    it->second += n.normalized ();
  }
  for (auto& entry : voxels)
  {
    const auto it = facing.find (entry.first);
    pcl::Normal& n = entry.second->normal_;
    if (it != facing.end () && n.getNormalVector3fMap ().dot (it->second) < 0.f)
    {
      n.normal_x = -n.normal_x;
      n.normal_y = -n.normal_y;
      n.normal_z = -n.normal_z;
    }
  }

  pcl::LCCPSegmentation<Voxel> lccp;
  lccp.setConcavityToleranceThreshold (concavity_tolerance_ * 180.f / static_cast<float> (M_PI));
  lccp.setSanityCheck (true);
  lccp.setSmoothnessCheck (true, voxel_resolution_, seed_resolution_, 0.1f);
  lccp.setKFactor (0);
  lccp.setMinSegmentSize (min_segment_supervoxels_);
  lccp.setInputSupervoxels (voxels, adjacency);
  lccp.segment ();
  lccp.relabelCloud (*labelled);

  // The labelled cloud follows the input order (points the octree dropped get label 0).
  std::map<std::uint32_t, pcl::PointIndices> segments;
  for (std::size_t i = 0; i < labelled->size () && i < points.size (); ++i)
    if ((*labelled)[i].label != 0)
      segments[(*labelled)[i].label].indices.push_back (points[i]);
  for (auto& entry : segments)
    if (entry.second.indices.size () >= min_cluster_size_
        && entry.second.indices.size () <= max_cluster_size_)
      clusters.push_back (std::move (entry.second));
}
