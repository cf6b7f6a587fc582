#pragma once

#include <pcl_grasp_envelope/common/error.h>
#include <pcl_grasp_envelope/common/pose_utils.h>
#include <pcl_grasp_envelope/segmentation/target_primitive_fitting.h>

#include <pcl/common/pca.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

template <typename PointT>
void
pcl::TargetPrimitiveFitting<PointT>::setManualPrimitive (const TargetPrimitive& primitive)
{
  manual_ = primitive;
  manual_.manual = true;
  has_manual_ = true;
}

template <typename PointT>
bool
pcl::TargetPrimitiveFitting<PointT>::fail (const std::string& message)
{
  return grasp_envelope::reportError ("pcl::TargetPrimitiveFitting::compute", message, &last_error_);
}

template <typename PointT>
bool
pcl::TargetPrimitiveFitting<PointT>::compute (TargetPrimitive& primitive)
{
  last_error_.clear ();
  if (has_manual_)
  {
    if (!isRigidTransform (manual_.pose))
      return fail ("manual primitive pose is not a rigid transform");
    if (!(std::isfinite (manual_.radius) && manual_.radius > 0.f))
      return fail ("manual primitive radius must be positive and finite");
    if (manual_.shape == PrimitiveShape::CYLINDER
        && !(std::isfinite (manual_.height) && manual_.height > 0.f))
      return fail ("manual cylinder height must be positive and finite");
    primitive = manual_;
    if (primitive.shape == PrimitiveShape::SPHERE)
      primitive.height = 2.f * primitive.radius;
    return true;
  }
  if (!input_)
    return fail ("no input cloud (call setInputCloud first)");
  if (!(up_.allFinite () && up_.norm () > 1e-6f))
    return fail ("up vector must be finite and non-zero");
  if (!(distance_threshold_ > 0.f) || !(min_radius_ >= 0.f && max_radius_ > min_radius_))
    return fail ("distance threshold must be positive and radius limits ordered");
  if (!pcl::PCLBase<PointT>::initCompute ())
    return fail ("invalid indices for the input cloud");

  pcl::PointCloud<pcl::PointXYZ> points;
  points.reserve (indices_->size ());
  for (const auto index : *indices_)
  {
    const PointT& p = (*input_)[index];
    if (std::isfinite (p.x) && std::isfinite (p.y) && std::isfinite (p.z))
      points.push_back (pcl::PointXYZ (p.x, p.y, p.z));
  }
  pcl::PCLBase<PointT>::deinitCompute ();
  if (points.size () < std::max<std::size_t> (min_points_, 4))
  {
    std::ostringstream message;
    message << "too few finite points to fit a target primitive: " << points.size () << " (need at least "
            << std::max<std::size_t> (min_points_, 4) << ")";
    return fail (message.str ());
  }

  const Eigen::Vector3f up = up_.normalized ();
  grasp_envelope::detail::ShapeFit cylinder, sphere;
  std::string reasons;
  if (shape_choice_ != ShapeChoice::SPHERE)
  {
    std::vector<Eigen::Vector3f> axes;
    if (axis_source_ == AxisSource::UP_VECTOR || axis_source_ == AxisSource::AUTOMATIC)
      axes.push_back (up);
    if (axis_source_ == AxisSource::NORMALS)
    {
      Eigen::Vector3f axis;
      if (!grasp_envelope::detail::axisFromNormals (points, 15, axis))
        return fail ("could not estimate the cylinder axis from the surface normals");
      axes.push_back (axis);
    }
    else if (axis_source_ == AxisSource::PCA || axis_source_ == AxisSource::AUTOMATIC)
    {
      pcl::PCA<pcl::PointXYZ> pca;
      pca.setInputCloud (points.makeShared ());
      axes.push_back (pca.getEigenVectors ().col (0));
    }
    for (Eigen::Vector3f axis : axes)
    {
      if (axis.dot (up) < 0.f)
        axis = -axis;
      const auto fit = grasp_envelope::detail::fitCylinderWithAxis (points, axis, distance_threshold_,
                                                                    min_radius_, max_radius_, max_iterations_,
                                                                    has_support_ ? &support_ : nullptr);
      // With a support plane, an axis whose cylinder stands or lies on it beats one whose
      // cylinder floats above it (a disc hovering over a lying object fits a flat strip
      // well); otherwise, and between two alike, the lower cost.
      const float touch = std::max (2.f * distance_threshold_, 0.01f);
      const bool fit_touches = fit.ok && std::abs (fit.gap_to_support) <= touch;
      const bool kept_touches = cylinder.ok && std::abs (cylinder.gap_to_support) <= touch;
      if (fit.ok
          && (!cylinder.ok || (fit_touches && !kept_touches)
              || (fit_touches == kept_touches && fit.cost < cylinder.cost)))
        cylinder = fit;
      else if (!fit.ok && !cylinder.ok)
        cylinder.error = fit.error;
    }
    if (!cylinder.ok)
      reasons += "cylinder: " + cylinder.error + "; ";
  }
  if (shape_choice_ != ShapeChoice::CYLINDER)
  {
    sphere = grasp_envelope::detail::fitSphere (points, distance_threshold_, min_radius_, max_radius_,
                                                max_iterations_);
    if (!sphere.ok)
      reasons += "sphere: " + sphere.error + "; ";
  }
  if (!cylinder.ok && !sphere.ok)
    return fail ("no primitive fits the points (" + reasons.substr (0, reasons.size () - 2) + ")");

  const bool take_sphere = sphere.ok && (!cylinder.ok || sphere.cost < cylinder.cost);
  const grasp_envelope::detail::ShapeFit& best = take_sphere ? sphere : cylinder;
  primitive = TargetPrimitive ();
  primitive.shape = take_sphere ? PrimitiveShape::SPHERE : PrimitiveShape::CYLINDER;
  primitive.pose = makePrimitivePose (best.center, take_sphere ? up : best.axis);
  primitive.radius = best.radius;
  primitive.height = best.height;
  primitive.rms_residual = best.rms_inliers;
  primitive.num_points = points.size ();
  primitive.num_inliers = best.num_inliers;
  primitive.inlier_fraction = static_cast<float> (best.num_inliers) / points.size ();
  primitive.cylinder_cost = cylinder.ok ? cylinder.cost : 0.f;
  primitive.sphere_cost = sphere.ok ? sphere.cost : 0.f;
  primitive.manual = false;
  return true;
}
