#include <pcl_grasp_envelope/segmentation/impl/target_primitive_fitting.hpp>
#include <pcl_grasp_envelope/segmentation/target_primitive_fitting.h>

#include <pcl/features/normal_3d.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/ransac.h>
#include <pcl/sample_consensus/sac_model_circle.h>
#include <pcl/sample_consensus/sac_model_sphere.h>
#include <pcl/search/kdtree.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <vector>

Eigen::Isometry3f
pcl::makePrimitivePose (const Eigen::Vector3f& center, const Eigen::Vector3f& axis)
{
  const Eigen::Vector3f z = axis.normalized ();
  Eigen::Vector3f x = Eigen::Vector3f::UnitX ();
  if (std::abs (x.dot (z)) > 0.9f)
    x = Eigen::Vector3f::UnitY ();
  x = (x - x.dot (z) * z).normalized ();
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity ();
  pose.linear ().col (0) = x;
  pose.linear ().col (1) = z.cross (x);
  pose.linear ().col (2) = z;
  pose.translation () = center;
  return pose;
}

bool
pcl::shapeForClass (const std::string& class_name, PrimitiveShape& shape)
{
  std::string name = class_name;
  std::transform (name.begin (), name.end (), name.begin (),
                  [] (unsigned char c) { return static_cast<char> (std::tolower (c)); });
  for (const char* c : {"can", "bottle", "mug", "cup", "jar", "cylinder"})
    if (name == c)
    {
      shape = PrimitiveShape::CYLINDER;
      return true;
    }
  for (const char* s : {"ball", "sphere", "orange", "apple"})
    if (name == s)
    {
      shape = PrimitiveShape::SPHERE;
      return true;
    }
  return false;
}

namespace
{

/** Distance of a point, given in the cylinder's frame as radial distance rho and axial
 * coordinate s, to the surface of the closed cylinder of radius r over [s0, s1]. */
float
distanceToClosedCylinder (float rho, float s, float r, float s0, float s1)
{
  const float dr = rho - r;                   // > 0 outside the mantle
  const float ds = std::max (s0 - s, s - s1); // > 0 beyond a cap
  if (dr <= 0.f && ds <= 0.f)                 // inside: nearest of mantle and caps
    return std::min (-dr, -ds);
  return std::sqrt (std::max (dr, 0.f) * std::max (dr, 0.f) + std::max (ds, 0.f) * std::max (ds, 0.f));
}

/** For a cylinder whose axis lies within 15° of the support plane: when the circle (centre
 * \a c, radius \a r in the plane normal to the axis, coordinates of \a projected) reaches
 * more than \a threshold below the support or above the highest point seen, replaces it by the circle resting
 * on the support: radius half the height of the points above the plane (their 98th percentile, so a few
 * outliers cannot lift it), centre that radius above the plane, and its position across the axis the one of
 * least truncated squared residual. Left unchanged when the axis is not horizontal, the circle stays above
 * the plane, or the resting radius is outside the limits. */
void
restOnSupport (const pcl::PointCloud<pcl::PointXYZ>& points, const pcl::PointCloud<pcl::PointXYZ>& projected,
               const Eigen::Isometry3f& frame, const Eigen::Vector4f& support, float threshold,
               float min_radius, float max_radius, Eigen::Vector2f& c, float& r)
{
  Eigen::Vector3f n = support.head<3> ();
  float d = support[3] / n.norm ();
  n.normalize ();
  const Eigen::Vector3f axis = frame.linear ().col (2);
  if (std::abs (n.dot (axis)) > std::sin (15.f * static_cast<float> (M_PI) / 180.f) || points.empty ())
    return;
  std::vector<float> height (points.size ());
  for (std::size_t i = 0; i < points.size (); ++i)
    height[i] = n.dot (points[i].getVector3fMap ()) + d;
  std::vector<float> sorted = height;
  std::sort (sorted.begin (), sorted.end ());
  if (sorted[sorted.size () / 2] < 0.f) // the normal points away from the object
  {
    n = -n, d = -d;
    for (float& h : height)
      h = -h;
  }
  // The normal in the plane normal to the axis: "up" of the circle's coordinates.
  const Eigen::Vector3f n_frame = frame.linear ().transpose () * n;
  const float n_norm = n_frame.head<2> ().norm ();
  if (!(n_norm > 0.5f))
    return;
  const Eigen::Vector2f up = n_frame.head<2> () / n_norm, across (-up.y (), up.x ());
  // Height above the plane of a circle centre: along `up`, the axial tilt (< 15°) neglected
  // with the axial coordinate of the points' mean.
  double axial_mean = 0.0;
  for (const auto& p : points)
    axial_mean += (frame.linear ().transpose () * p.getVector3fMap ()).z ();
  axial_mean /= points.size ();
  const float offset = n_frame.z () * static_cast<float> (axial_mean) + d;
  const auto height_of = [&] (const Eigen::Vector2f& q) { return n_norm * up.dot (q) + offset; };
  std::vector<float> above;
  for (const float h : height)
    if (h > 0.f)
      above.push_back (h);
  if (above.size () < 4)
    return;
  std::sort (above.begin (), above.end ());
  const float top = above[static_cast<std::size_t> (0.98 * (above.size () - 1))];
  // Consistent: the circle stays above the plane and does not rise above the highest point
  // seen (a camera above would have seen that part).
  if (height_of (c) - r >= -threshold && height_of (c) + r <= top + 2.f * threshold)
    return;
  const float resting = 0.5f * top;
  if (!(resting >= min_radius && resting <= max_radius))
    return;
  // Centre: `resting` above the plane; across the axis, midway between the 2nd and 98th
  // percentiles of the points (the part seen from above is symmetric about the top; a
  // residual fit would slide a small circle to one edge of a flat, noisy strip).
  const float a = (resting - offset) / n_norm;
  std::vector<float> spread;
  spread.reserve (projected.size ());
  for (const auto& q : projected)
    spread.push_back (across.dot (q.getVector3fMap ().head<2> ()));
  std::sort (spread.begin (), spread.end ());
  const float best = 0.5f
                     * (spread[static_cast<std::size_t> (0.02 * (spread.size () - 1))]
                        + spread[static_cast<std::size_t> (0.98 * (spread.size () - 1))]);
  c = a * up + best * across;
  r = resting;
}

/** The top of a standing cylinder from all of its object's points, not only the mantle's:
 * along \a direction (+1: towards larger axial coordinates, -1: smaller), the farthest axial
 * coordinate \a axial of the points within \a radius of the axis (\a rho) that the points reach
 * from \a end without a gap wider than \a max_gap, the highest 1 % of them (at least 2) dropped
 * as outliers. Only points the cylinder contains count, and only a connected run of them, so a
 * neighbour's points in the segment or a stray fragment above cannot stretch it. \return \a end
 * when no more than 2 points lie beyond it. */
float
topOfPoints (const std::vector<float>& axial, const std::vector<float>& rho, float radius, float end,
             float direction, float max_gap)
{
  std::vector<float> beyond;
  for (std::size_t i = 0; i < axial.size (); ++i)
    if (rho[i] <= radius && direction * axial[i] > direction * end)
      beyond.push_back (direction * axial[i]);
  std::sort (beyond.begin (), beyond.end ());
  float reached = direction * end;
  std::size_t run = 0;
  for (; run < beyond.size () && beyond[run] - reached <= max_gap; ++run)
    reached = beyond[run];
  const std::size_t drop = std::max<std::size_t> (2, run / 100);
  return run > drop ? direction * beyond[run - 1 - drop] : end;
}

} // namespace

pcl::grasp_envelope::detail::ShapeFit
pcl::grasp_envelope::detail::fitCylinderWithAxis (const pcl::PointCloud<pcl::PointXYZ>& points,
                                                  const Eigen::Vector3f& axis_in, float threshold,
                                                  float min_radius, float max_radius, int iterations,
                                                  const Eigen::Vector4f* support)
{
  ShapeFit fit;
  const Eigen::Vector3f axis = axis_in.normalized ();
  const Eigen::Isometry3f frame = makePrimitivePose (Eigen::Vector3f::Zero (), axis);
  const Eigen::Matrix3f to_frame = frame.linear ().transpose ();

  // Projection onto the plane normal to the axis (x, y) and the axial coordinate (z).
  pcl::PointCloud<pcl::PointXYZ>::Ptr projected (new pcl::PointCloud<pcl::PointXYZ>);
  projected->resize (points.size ());
  std::vector<float> axial (points.size ());
  for (std::size_t i = 0; i < points.size (); ++i)
  {
    const Eigen::Vector3f q = to_frame * points[i].getVector3fMap ();
    (*projected)[i] = pcl::PointXYZ (q.x (), q.y (), 0.f);
    axial[i] = q.z ();
  }

  auto model = std::make_shared<pcl::SampleConsensusModelCircle2D<pcl::PointXYZ>> (projected);
  model->setRadiusLimits (min_radius, max_radius);
  pcl::RandomSampleConsensus<pcl::PointXYZ> ransac (model, threshold);
  ransac.setMaxIterations (iterations);
  if (!ransac.computeModel ())
  {
    fit.error = "no circle within the radius limits in the plane normal to the axis";
    return fit;
  }
  pcl::Indices inliers;
  ransac.getInliers (inliers);
  Eigen::VectorXf coefficients, refined;
  ransac.getModelCoefficients (coefficients);
  model->optimizeModelCoefficients (inliers, coefficients, refined);
  // On a short arc (an occluded object) the refinement can run off along the arc's
  // ill-conditioned direction: keep the sample consensus circle then.
  const auto within = [&] (const Eigen::VectorXf& circle) {
    return circle.size () == 3 && circle.allFinite () && circle[2] >= min_radius && circle[2] <= max_radius;
  };
  if (!within (refined))
    refined = coefficients;
  if (!within (refined))
  {
    fit.error = "refined circle radius is outside the radius limits";
    return fit;
  }
  Eigen::Vector2f c (refined[0], refined[1]);
  float r = refined[2];
  // A cylinder lying on the support cannot reach below it, nor far above what was seen of it:
  // if the free circle does (a flat strip of the top is all that rose above the support
  // band), the cylinder rests on the plane instead, its diameter the object's height above it.
  if (support && support->head<3> ().norm () > 0.f)
    restOnSupport (points, *projected, frame, *support, threshold, min_radius, max_radius, c, r);

  // Height: the axial extent of the mantle inliers, taking the largest run without gaps so
  // that clutter above or below on the same circle cannot stretch it; an end where a cap is
  // visible is then set to the median height of the cap points, because the extreme of noisy
  // cap points overshoots by several sigma.
  std::vector<float> rho (points.size ());
  std::vector<float> mantle;
  for (std::size_t i = 0; i < points.size (); ++i)
  {
    rho[i] = ((*projected)[i].getVector3fMap ().head<2> () - c).norm ();
    if (std::abs (rho[i] - r) <= threshold)
      mantle.push_back (axial[i]);
  }
  if (mantle.size () < 3)
  {
    fit.error = "too few points on the fitted mantle";
    return fit;
  }
  std::sort (mantle.begin (), mantle.end ());
  const float max_gap = std::max (4.f * threshold, 0.02f);
  std::size_t best_begin = 0, best_end = 0;
  for (std::size_t begin = 0, i = 1; i <= mantle.size (); ++i)
    if (i == mantle.size () || mantle[i] - mantle[i - 1] > max_gap)
    {
      if (i - begin > best_end - best_begin)
        best_begin = begin, best_end = i;
      begin = i;
    }
  float s0 = mantle[best_begin], s1 = mantle[best_end - 1];
  std::vector<float> bottom_cap, top_cap;
  for (std::size_t i = 0; i < points.size (); ++i)
    if (rho[i] < r - threshold)
    {
      if (std::abs (axial[i] - s0) <= 2.f * threshold)
        bottom_cap.push_back (axial[i]);
      else if (std::abs (axial[i] - s1) <= 2.f * threshold)
        top_cap.push_back (axial[i]);
    }
  const auto median = [] (std::vector<float>& v)
  {
    std::nth_element (v.begin (), v.begin () + v.size () / 2, v.end ());
    return v[v.size () / 2];
  };
  constexpr std::size_t min_cap_points = 10;
  if (bottom_cap.size () >= min_cap_points)
    s0 = median (bottom_cap);
  if (top_cap.size () >= min_cap_points)
    s1 = median (top_cap);
  if (!(s1 > s0))
  {
    fit.error = "the points have no extent along the axis";
    return fit;
  }
  // A standing object (axis within 15° of the support's normal) spans from the support up to
  // its top: the mantle inliers miss a narrower neck, shoulder or lid above the body, and its
  // foot is often hidden by its neighbours.
  if (support && support->head<3> ().norm () > 0.f)
  {
    const Eigen::Vector3f n = support->head<3> ().normalized ();
    const float d = (*support)[3] / support->head<3> ().norm ();
    const float cos_axis = n.dot (axis);
    if (std::abs (cos_axis) > std::cos (15.f * static_cast<float> (M_PI) / 180.f))
    {
      const Eigen::Vector3f on_axis = frame.linear () * Eigen::Vector3f (c.x (), c.y (), 0.f);
      const float t = -(d + n.dot (on_axis)) / cos_axis; // axial coordinate of the plane
      // The support lies at or beyond one end of the points (within the inlier distance; either
      // sign of its normal): that end is the foot, the other the top. A plane through the
      // points leaves the extent as seen.
      const float direction = t <= s0 + threshold ? 1.f : (t >= s1 - threshold ? -1.f : 0.f);
      if (direction != 0.f)
      {
        float& foot = direction > 0.f ? s0 : s1;
        float& top = direction > 0.f ? s1 : s0;
        const float reach = topOfPoints (axial, rho, r + threshold, top, direction, max_gap);
        if (direction * (reach - top) > 2.f * threshold) // beyond a cap's noise band
          top = reach;
        // Down to the plane, unless the gap exceeds the height seen (the object then rests
        // on something else).
        if (std::abs (t - foot) <= s1 - s0)
          foot = t;
      }
    }
  }

  double cost = 0.0, sq_inliers = 0.0;
  for (std::size_t i = 0; i < points.size (); ++i)
  {
    const float d = distanceToClosedCylinder (rho[i], axial[i], r, s0, s1);
    cost += std::min (d * d, threshold * threshold);
    if (d <= threshold)
    {
      ++fit.num_inliers;
      sq_inliers += d * d;
    }
  }
  fit.ok = true;
  fit.axis = axis;
  fit.radius = r;
  fit.height = s1 - s0;
  fit.center = frame.linear () * Eigen::Vector3f (c.x (), c.y (), 0.5f * (s0 + s1));
  if (support && support->head<3> ().norm () > 0.f)
  {
    // Lowest point of the closed cylinder above the plane (either side of it).
    const Eigen::Vector3f n = support->head<3> ().normalized ();
    const float centre_height = n.dot (fit.center) + (*support)[3] / support->head<3> ().norm ();
    const float cos_axis = std::min (1.f, std::abs (n.dot (axis)));
    const float reach = 0.5f * fit.height * cos_axis + r * std::sqrt (1.f - cos_axis * cos_axis);
    fit.gap_to_support = std::abs (centre_height) - reach;
  }
  fit.cost = static_cast<float> (cost / points.size ());
  fit.rms_inliers = fit.num_inliers ? static_cast<float> (std::sqrt (sq_inliers / fit.num_inliers)) : 0.f;
  return fit;
}

pcl::grasp_envelope::detail::ShapeFit
pcl::grasp_envelope::detail::fitSphere (const pcl::PointCloud<pcl::PointXYZ>& points, float threshold,
                                        float min_radius, float max_radius, int iterations)
{
  ShapeFit fit;
  auto cloud = points.makeShared ();
  auto model = std::make_shared<pcl::SampleConsensusModelSphere<pcl::PointXYZ>> (cloud);
  model->setRadiusLimits (min_radius, max_radius);
  pcl::RandomSampleConsensus<pcl::PointXYZ> ransac (model, threshold);
  ransac.setMaxIterations (iterations);
  if (!ransac.computeModel ())
  {
    fit.error = "no sphere within the radius limits";
    return fit;
  }
  pcl::Indices inliers;
  ransac.getInliers (inliers);
  Eigen::VectorXf coefficients, refined;
  ransac.getModelCoefficients (coefficients);
  model->optimizeModelCoefficients (inliers, coefficients, refined);
  if (refined.size () != 4 || !refined.allFinite ()
      || !(refined[3] >= min_radius && refined[3] <= max_radius))
  {
    fit.error = "refined sphere radius is outside the radius limits";
    return fit;
  }
  const Eigen::Vector3f c = refined.head<3> ();
  const float r = refined[3];
  double cost = 0.0, sq_inliers = 0.0;
  for (const auto& p : points)
  {
    const float d = std::abs ((p.getVector3fMap () - c).norm () - r);
    cost += std::min (d * d, threshold * threshold);
    if (d <= threshold)
    {
      ++fit.num_inliers;
      sq_inliers += d * d;
    }
  }
  fit.ok = true;
  fit.center = c;
  fit.radius = r;
  fit.height = 2.f * r;
  fit.cost = static_cast<float> (cost / points.size ());
  fit.rms_inliers = fit.num_inliers ? static_cast<float> (std::sqrt (sq_inliers / fit.num_inliers)) : 0.f;
  return fit;
}

bool
pcl::grasp_envelope::detail::axisFromNormals (const pcl::PointCloud<pcl::PointXYZ>& points, int k,
                                              Eigen::Vector3f& axis)
{
  auto cloud = points.makeShared ();
  pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> estimation;
  estimation.setInputCloud (cloud);
  estimation.setSearchMethod (std::make_shared<pcl::search::KdTree<pcl::PointXYZ>> ());
  estimation.setKSearch (k);
  pcl::PointCloud<pcl::Normal> normals;
  estimation.compute (normals);

  // The mantle's normals are all orthogonal to the axis; cap normals are parallel to it.
  // Start from all normals, then drop those within 60° of the current axis estimate and
  // solve again, so a visible cap cannot pull the axis into the mantle plane.
  Eigen::Vector3f current = Eigen::Vector3f::Zero ();
  for (int round = 0; round < 3; ++round)
  {
    Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero ();
    std::size_t used = 0;
    for (const auto& n : normals)
    {
      const Eigen::Vector3f v = n.getNormalVector3fMap ();
      if (!v.allFinite ())
        continue;
      if (round > 0 && std::abs (v.dot (current)) > 0.5f)
        continue;
      scatter += (v.cast<double> () * v.cast<double> ().transpose ());
      ++used;
    }
    if (used < 3)
      return round > 0 ? (axis = current, true) : false;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver (scatter);
    current = solver.eigenvectors ().col (0).cast<float> ().normalized ();
  }
  axis = current;
  return true;
}

#define PCL_GE_INSTANTIATE_TARGET_FITTING(T) template class pcl::TargetPrimitiveFitting<T>;
PCL_GE_INSTANTIATE_TARGET_FITTING (pcl::PointXYZ)
PCL_GE_INSTANTIATE_TARGET_FITTING (pcl::PointXYZRGB)
PCL_GE_INSTANTIATE_TARGET_FITTING (pcl::PointXYZRGBA)
PCL_GE_INSTANTIATE_TARGET_FITTING (pcl::PointXYZRGBL)
PCL_GE_INSTANTIATE_TARGET_FITTING (pcl::PointXYZL)
