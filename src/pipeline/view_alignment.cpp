#include <pcl_grasp_envelope/common/error.h>
#include <pcl_grasp_envelope/common/pose_utils.h>
#include <pcl_grasp_envelope/pipeline/view_alignment.h>

#include <pcl/common/transforms.h>
#include <pcl/features/normal_3d.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/registration/icp.h>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace
{

using PointN = pcl::PointNormal;
using CloudN = pcl::PointCloud<PointN>;

/** The view's finite points within \a max_depth, map frame, voxel-downsampled, with normals
 * (radius three voxels) facing the camera. */
CloudN::Ptr
downsampledView (const pcl::ViewAlignment::Cloud& cloud, const Eigen::Isometry3f& camera_to_map, float voxel,
                 float max_depth)
{
  pcl::PointCloud<pcl::PointXYZ>::Ptr points (new pcl::PointCloud<pcl::PointXYZ>);
  points->reserve (cloud.size ());
  for (const auto& p : cloud)
    if (std::isfinite (p.x) && std::isfinite (p.y) && std::isfinite (p.z) && p.z > 0.f && p.z <= max_depth)
    {
      pcl::PointXYZ q;
      q.getVector3fMap () = camera_to_map * p.getVector3fMap ();
      points->push_back (q);
    }
  pcl::PointCloud<pcl::PointXYZ>::Ptr down (new pcl::PointCloud<pcl::PointXYZ>);
  pcl::VoxelGrid<pcl::PointXYZ> grid;
  grid.setInputCloud (points);
  grid.setLeafSize (voxel, voxel, voxel);
  grid.filter (*down);

  pcl::PointCloud<pcl::Normal> normals;
  pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> estimation;
  estimation.setInputCloud (down);
  estimation.setRadiusSearch (3.f * voxel);
  const Eigen::Vector3f eye = camera_to_map.translation ();
  estimation.setViewPoint (eye.x (), eye.y (), eye.z ());
  estimation.compute (normals);

  CloudN::Ptr out (new CloudN);
  out->reserve (down->size ());
  for (std::size_t i = 0; i < down->size (); ++i)
  {
    const auto& n = normals[i];
    if (!std::isfinite (n.normal_x) || !std::isfinite (n.normal_y) || !std::isfinite (n.normal_z))
      continue; // isolated points: no plane to slide along
    PointN q;
    q.getVector3fMap () = (*down)[i].getVector3fMap ();
    q.getNormalVector3fMap () = n.getNormalVector3fMap ();
    q.curvature = n.curvature;
    out->push_back (q);
  }
  return out;
}

/** Nearest-neighbour distances of \a source (moved by \a t) to \a tree's points. */
std::vector<float>
nearestDistances (const CloudN& source, const Eigen::Isometry3f& t, const pcl::KdTreeFLANN<PointN>& tree)
{
  std::vector<float> d;
  d.reserve (source.size ());
  pcl::Indices k (1);
  std::vector<float> sq (1);
  for (const auto& p : source)
  {
    PointN q;
    q.getVector3fMap () = t * p.getVector3fMap ();
    if (tree.nearestKSearch (q, 1, k, sq) == 1)
      d.push_back (std::sqrt (sq[0]));
  }
  return d;
}

float
median (std::vector<float> v)
{
  if (v.empty ())
    return 0.f;
  const auto mid = v.begin () + static_cast<std::ptrdiff_t> (v.size () / 2);
  std::nth_element (v.begin (), mid, v.end ());
  return *mid;
}

} // namespace

void
pcl::ViewAlignment::addView (const Cloud::ConstPtr& cloud, const Eigen::Isometry3f& camera_to_map)
{
  views_.push_back (View{cloud, camera_to_map});
}

bool
pcl::ViewAlignment::fail (const std::string& message)
{
  return grasp_envelope::reportError ("pcl::ViewAlignment::compute", message, &last_error_);
}

bool
pcl::ViewAlignment::compute (ViewAlignmentResult& result)
{
  last_error_.clear ();
  result = ViewAlignmentResult ();
  const Parameters& P = parameters_;
  if (views_.size () < 2)
    return fail ("at least two views are needed to align them (" + std::to_string (views_.size ())
                 + " given)");
  if (!(P.voxel_size > 0.f) || P.max_correspondence_distances.empty () || P.iterations_per_round < 1
      || !(P.max_depth > 0.f))
    return fail ("invalid settings: the voxel size and the maximum depth must be positive, with at least one "
                 "correspondence distance and one iteration per round");
  for (const float d : P.max_correspondence_distances)
    if (!(d > 0.f))
      return fail ("invalid settings: correspondence distances must be positive");
  for (std::size_t v = 0; v < views_.size (); ++v)
  {
    if (!views_[v].cloud || views_[v].cloud->empty ())
      return fail ("view " + std::to_string (v) + " has no points");
    std::string why;
    if (!isRigidTransform (views_[v].camera_to_map, 1e-3f, &why))
      return fail ("the camera pose of view " + std::to_string (v) + " is not rigid: " + why);
  }

  const float last_distance = P.max_correspondence_distances.back ();
  CloudN::Ptr reference
    = downsampledView (*views_[0].cloud, views_[0].camera_to_map, P.voxel_size, P.max_depth);
  if (reference->size () < P.min_correspondences)
    return fail ("view 0 has only " + std::to_string (reference->size ()) + " points after downsampling to "
                 + std::to_string (P.voxel_size) + " m (at least " + std::to_string (P.min_correspondences)
                 + " are needed)");
  result.views.emplace_back ();
  result.views.back ().points = reference->size ();
  result.views.back ().correspondences = reference->size ();
  result.views.back ().overlap = 1.f;
  result.views.back ().converged = true;

  for (std::size_t v = 1; v < views_.size (); ++v)
  {
    CloudN::Ptr source
      = downsampledView (*views_[v].cloud, views_[v].camera_to_map, P.voxel_size, P.max_depth);
    ViewAlignmentResidual r;
    r.points = source->size ();
    pcl::KdTreeFLANN<PointN>::Ptr tree (new pcl::KdTreeFLANN<PointN>);
    tree->setInputCloud (reference);
    r.median_before = median (nearestDistances (*source, Eigen::Isometry3f::Identity (), *tree));

    // Coarse to fine: a wide first round pulls in the offset, the narrow ones keep only the
    // surfaces both views saw.
    Eigen::Matrix4f guess = Eigen::Matrix4f::Identity ();
    pcl::IterativeClosestPoint<PointN, PointN> point_icp;
    pcl::IterativeClosestPointWithNormals<PointN, PointN> plane_icp;
    pcl::IterativeClosestPoint<PointN, PointN>& icp
      = P.point_to_plane ? static_cast<pcl::IterativeClosestPoint<PointN, PointN>&> (plane_icp) : point_icp;
    icp.setInputSource (source);
    icp.setInputTarget (reference);
    icp.setTransformationEpsilon (1e-10);
    icp.setEuclideanFitnessEpsilon (1e-10);
    icp.setMaximumIterations (P.iterations_per_round);
    CloudN aligned;
    for (const float d : P.max_correspondence_distances)
    {
      icp.setMaxCorrespondenceDistance (d);
      icp.align (aligned, guess);
      guess = icp.getFinalTransformation ();
      r.converged = icp.hasConverged ();
    }
    r.correction = Eigen::Isometry3f (guess);
    const std::vector<float> after = nearestDistances (*source, r.correction, *tree);
    r.median_after = median (after);
    double sum = 0.0;
    for (const float d : after)
      if (d <= last_distance)
      {
        ++r.correspondences;
        sum += static_cast<double> (d) * d;
      }
    r.overlap = r.points ? static_cast<float> (r.correspondences) / static_cast<float> (r.points) : 0.f;
    r.rms = r.correspondences ? static_cast<float> (std::sqrt (sum / r.correspondences)) : 0.f;
    result.views.push_back (r);

    const float translation = r.correction.translation ().norm ();
    const float rotation = Eigen::AngleAxisf (r.correction.linear ()).angle ();
    std::ostringstream s;
    s << "view " << v << " cannot be aligned to the views before it: ";
    const std::size_t n = s.str ().size ();
    if (r.correspondences < P.min_correspondences)
      s << "only " << r.correspondences << " point pairs within " << last_distance << " m (at least "
        << P.min_correspondences << " needed)";
    else if (r.overlap < P.min_overlap)
      s << "only " << 100.f * r.overlap << " % of its " << r.points << " points have a partner within "
        << last_distance << " m (at least " << 100.f * P.min_overlap << " % needed)";
    else if (r.rms > P.max_rms)
      s << "the RMS residual of its " << r.correspondences << " point pairs is " << r.rms << " m (at most "
        << P.max_rms << " m accepted)";
    else if (!(translation <= P.max_translation) || !(rotation <= P.max_rotation))
      s << "the correction moves it by " << translation << " m and turns it by " << rotation
        << " rad (at most " << P.max_translation << " m and " << P.max_rotation << " rad accepted)";
    if (s.str ().size () > n)
    {
      s << "; median nearest-neighbour distance " << r.median_before << " m before, " << r.median_after
        << " m after";
      return fail (s.str ());
    }

    // The aligned view joins the reference for the views after it.
    CloudN moved;
    pcl::transformPointCloudWithNormals (*source, moved, r.correction.matrix ());
    *reference += moved;
    if (v + 1 < views_.size ())
    {
      CloudN::Ptr merged (new CloudN);
      pcl::VoxelGrid<PointN> grid;
      grid.setInputCloud (reference);
      grid.setLeafSize (P.voxel_size, P.voxel_size, P.voxel_size);
      grid.filter (*merged);
      reference = merged;
    }
  }
  return true;
}
