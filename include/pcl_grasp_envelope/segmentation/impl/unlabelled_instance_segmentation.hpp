#pragma once

#include <pcl_grasp_envelope/common/error.h>
#include <pcl_grasp_envelope/segmentation/unlabelled_instance_segmentation.h>

#include <pcl/filters/extract_indices.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>
#include <pcl/segmentation/sac_segmentation.h>

#include <algorithm>
#include <cmath>
#include <sstream>

template <typename PointT>
bool
pcl::UnlabelledInstanceSegmentation<PointT>::fail (const std::string& message)
{
  return grasp_envelope::reportError ("pcl::UnlabelledInstanceSegmentation::segment", message, &last_error_);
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
  if (!pcl::PCLBase<PointT>::initCompute ())
    return fail ("invalid indices for the input cloud");

  // Work on the finite points; remaining_ holds indices into the input cloud.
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
    c /= c.head<3> ().norm ();
    // Orient the normal to the free side: up, or towards the viewpoint.
    const bool flip = use_up ? c.head<3> ().dot (up_) < 0.f : c.head<3> ().dot (viewpoint_) + c[3] < 0.f;
    if (flip)
      c = -c;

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

  if (remaining->empty ())
    return true;
  auto tree = std::make_shared<pcl::search::KdTree<PointT>> ();
  tree->setInputCloud (input_, remaining);
  pcl::EuclideanClusterExtraction<PointT> clustering;
  clustering.setClusterTolerance (cluster_tolerance_);
  clustering.setMinClusterSize (
    static_cast<pcl::uindex_t> (std::min<std::size_t> (min_cluster_size_, 0x7fffffff)));
  clustering.setMaxClusterSize (
    static_cast<pcl::uindex_t> (std::min<std::size_t> (max_cluster_size_, 0x7fffffff)));
  clustering.setSearchMethod (tree);
  clustering.setInputCloud (input_);
  clustering.setIndices (remaining);
  clustering.extract (result.clusters); // sorted largest first by PCL
  return true;
}
