#pragma once

#include <pcl_grasp_envelope/common/primitive_shape.h>

#include <pcl/pcl_base.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Geometry>

#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>

namespace pcl
{

/** \brief A cylinder or sphere fitted to (or set by hand for) a target object: the primitive
 * pose that GraspEnvelopeEstimation centres its sample grid on.
 *
 * The pose follows docs/architecture.md: origin at the object centre, z along the cylinder axis (up for
 * the sphere), in the frame of the input points (the map frame, metres).
 */
struct TargetPrimitive
{
  PrimitiveShape shape = PrimitiveShape::CYLINDER;         ///< cylinder or sphere
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity (); ///< primitive to map
  float radius = 0.f;                                      ///< metres
  float height = 0.f;          ///< extent along the axis (cylinder) or 2·radius (sphere), metres
  float rms_residual = 0.f;    ///< RMS point-to-surface distance over the inliers, metres
  float inlier_fraction = 0.f; ///< inliers / finite points used
  float cylinder_cost
    = 0.f; ///< truncated mean squared residual (MSAC cost) of the cylinder fit, m²; 0 if not fitted
  float sphere_cost = 0.f;     ///< the same for the sphere fit, m²; 0 if not fitted
  std::size_t num_points = 0;  ///< finite points used
  std::size_t num_inliers = 0; ///< points within the distance threshold of the chosen shape
  bool manual = false;         ///< set by hand (setManualPrimitive), not fitted

  /** \brief Centre of the primitive, map frame. */
  Eigen::Vector3f center () const { return pose.translation (); }
  /** \brief Unit axis (z of the pose), map frame. */
  Eigen::Vector3f axis () const { return pose.linear ().col (2); }
};

/** \brief Builds a primitive pose with origin \a center and z along \a axis (normalized); x is
 * the map x (or y, when x is nearly parallel to the axis) made orthogonal to the axis.
 * \param[in] center origin of the primitive, map frame, metres
 * \param[in] axis z direction of the primitive (any length but zero), map frame */
Eigen::Isometry3f makePrimitivePose (const Eigen::Vector3f& center, const Eigen::Vector3f& axis);

/** \brief The shape usually right for an object class name ("can", "bottle", "mug", "cup",
 * "jar", "cylinder" → cylinder; "ball", "sphere", "orange", "apple" → sphere), case
 * insensitive.
 * \param[in] class_name the class of an object instance, e.g. "Can"
 * \param[out] shape the shape for that class; untouched when false is returned
 * \return false when the class says nothing (fit both, choose by residual); not an error. */
bool shapeForClass (const std::string& class_name, PrimitiveShape& shape);

/** \brief Fits a cylinder or a sphere to the surface points of one object instance: the target primitive of
 * the grasp envelope (paper Sec. III-A, where the pose was set by hand).
 *
 * Cylinder: the axis is taken from a prior (default: the map's up vector, right for objects
 * standing on a support), from the surface normals (the axis is the direction most
 * orthogonal to all normals: smallest eigenvector of Σ n nᵀ) or from pcl::PCA (largest
 * principal direction, for elongated objects). The points are projected onto the plane
 * normal to the axis and a circle is fitted there with pcl::SampleConsensusModelCircle2D
 * (RANSAC, then Levenberg–Marquardt refinement on the inliers). A circle fit in the
 * projection plane is preferred to PCL's 3-D cylinder model because a single-sided view
 * shows at most half the mantle: the 3-D model must find 5 parameters from noisy normals and
 * drifts in axis direction and radius together, while with the axis fixed the 2-D circle is
 * well conditioned even on a 90° arc. The height and the centre along the axis come from the
 * extent of the mantle inliers along the axis; with a support plane, a standing cylinder spans
 * from the plane to the object's top instead (setSupportPlane()).
 *
 * Sphere: pcl::SampleConsensusModelSphere (RANSAC, then refinement on the inliers); the
 * pose has z along the up vector.
 *
 * Automatic choice: both are fitted and the one with the lower truncated mean squared
 * residual over all points (MSAC cost, residuals capped at the distance threshold, so a few
 * outliers cannot decide) wins; setShape() forces one, e.g. from the instance's class.
 *
 * A manual pose and size (setManualPrimitive) bypasses fitting, as in the paper.
 *
 * \code
 * pcl::TargetPrimitiveFitting<pcl::PointXYZ> fitting;
 * fitting.setInputCloud (object_surface); // map frame
 * fitting.setUpVector (Eigen::Vector3f::UnitZ ());
 * pcl::TargetPrimitive primitive;
 * if (!fitting.compute (primitive))
 *   std::cerr << fitting.getLastError () << "\n";
 * \endcode
 *
 * Precompiled for pcl::PointXYZ, pcl::PointXYZRGB, pcl::PointXYZRGBA, pcl::PointXYZRGBL and
 * pcl::PointXYZL (define PCL_NO_PRECOMPILE to instantiate it for other point types).
 */
template <typename PointT> class TargetPrimitiveFitting : public pcl::PCLBase<PointT>
{
public:
  using Ptr = std::shared_ptr<TargetPrimitiveFitting<PointT>>;            ///< shared pointer
  using ConstPtr = std::shared_ptr<const TargetPrimitiveFitting<PointT>>; ///< shared pointer to const
  using PointCloud = pcl::PointCloud<PointT>;                             ///< the input cloud type

  /** \brief Where the cylinder axis comes from. */
  enum class AxisSource : std::uint8_t
  {
    UP_VECTOR = 0, ///< the up vector (objects standing on a horizontal support)
    NORMALS = 1,   ///< least-squares direction orthogonal to the surface normals
    PCA = 2,       ///< largest principal direction of the points (elongated objects)
    AUTOMATIC = 3  ///< the up vector and the principal direction both tried, lower cost kept
                   ///< (objects standing or lying); with a support plane, a cylinder that
                   ///< stands or lies on it is preferred to one floating above it
  };

  /** \brief Which shapes to fit. */
  enum class ShapeChoice : std::uint8_t
  {
    AUTOMATIC = 0, ///< fit both, keep the lower residual
    CYLINDER = 1,  ///< fit the cylinder only
    SPHERE = 2     ///< fit the sphere only
  };

  /** \brief A fitting with the defaults below (up +z, axis from the up vector, automatic shape). */
  TargetPrimitiveFitting () = default;

  /** \brief Up direction of the map frame (unit after normalization); default +z. */
  void setUpVector (const Eigen::Vector3f& up) { up_ = up; }
  /** \brief Up direction of the map frame, as set. */
  const Eigen::Vector3f& getUpVector () const { return up_; }

  /** \brief The plane the object stands on, [a, b, c, d] with a·x + b·y + c·z + d = 0 in the
   * frame of the input points (e.g. InstanceSegmentation::planes.front()), its normal of
   * either sign. When set and the cylinder's axis is within 15° of its normal, the cylinder's
   * height is the object's extent above the support, not only the mantle inliers': it reaches
   * down to the plane (the foot of an object is often hidden by its neighbours; not when the
   * gap exceeds the height seen: the object then rests on something else) and up to the top
   * of all the input points it contains (within its radius plus the distance threshold,
   * connected to the body by gaps of at most 2 cm or four thresholds, the highest 1 % and
   * at least 2 dropped as outliers), so a bottle's neck and cap or a lid count. Give it the
   * target's own points only: the fitted solid is taken to be the target. When the axis lies within 15°
   * of the plane and the fitted circle would reach below it or above the highest point (only a flat strip of
   * a lying object rose above the support band), the cylinder rests on the plane instead: diameter the
   * object's height above it, axis that radius above it. \param[in] plane the support plane (normal of any
   * length but zero) */
  void setSupportPlane (const Eigen::Vector4f& plane)
  {
    support_ = plane;
    has_support_ = true;
  }
  /** \brief Forgets the support plane: the height comes from the points alone (the default). */
  void clearSupportPlane () { has_support_ = false; }
  /** \brief True when a support plane is set. */
  bool hasSupportPlane () const { return has_support_; }

  /** \brief Source of the cylinder axis; default AxisSource::UP_VECTOR. */
  void setAxisSource (AxisSource source) { axis_source_ = source; }
  /** \brief Source of the cylinder axis. */
  AxisSource getAxisSource () const { return axis_source_; }

  /** \brief Forces a shape (e.g. from the class label) or lets the residual decide. */
  void setShape (ShapeChoice choice) { shape_choice_ = choice; }
  /** \brief The shapes fitted. */
  ShapeChoice getShape () const { return shape_choice_; }

  /** \brief Inlier distance of the RANSAC fits, metres (default 0.005: one fine voxel). */
  void setDistanceThreshold (float metres) { distance_threshold_ = metres; }
  /** \brief Inlier distance of the RANSAC fits, metres. */
  float getDistanceThreshold () const { return distance_threshold_; }

  /** \brief Accepted radius range, metres (default [0.005, 0.25]: graspable objects; a larger
   * sphere would pass for the flat top of a wide can).
   * \param[in] min_radius smallest radius accepted, metres (≥ 0)
   * \param[in] max_radius largest radius accepted, metres (> min_radius) */
  void setRadiusLimits (float min_radius, float max_radius)
  {
    min_radius_ = min_radius;
    max_radius_ = max_radius;
  }

  /** \brief Fewest finite points a fit accepts (default 30). */
  void setMinPoints (std::size_t n) { min_points_ = n; }
  /** \brief Fewest finite points a fit accepts. */
  std::size_t getMinPoints () const { return min_points_; }

  /** \brief RANSAC iterations (default 500). PCL's sample consensus uses a fixed seed, so
   * results are reproducible. */
  void setMaxIterations (int iterations) { max_iterations_ = iterations; }

  /** \brief Uses \a primitive (pose in the map frame, sizes in metres) instead of fitting. */
  void setManualPrimitive (const TargetPrimitive& primitive);
  /** \brief Back to fitting. */
  void clearManualPrimitive () { has_manual_ = false; }
  /** \brief True while a manual primitive replaces fitting. */
  bool hasManualPrimitive () const { return has_manual_; }

  /** \brief Fits the primitive to the input points (setInputCloud / setIndices; non-finite
   * points are skipped).
   * \param[out] primitive the fitted (or manual) primitive, in the frame of the input points
   * \return false, with a PCL_ERROR and getLastError() naming the problem, when there is no
   * input, too few finite points, no fit within the radius limits, or a manual primitive with
   * a non-rigid pose or non-positive size. */
  bool compute (TargetPrimitive& primitive);

  /** \brief Why the last compute() failed (empty after a success). */
  const std::string& getLastError () const { return last_error_; }

protected:
  using pcl::PCLBase<PointT>::input_;
  using pcl::PCLBase<PointT>::indices_;

  /** \brief Reports \a message (reportError) and keeps it for getLastError(); returns false. */
  bool fail (const std::string& message);

  Eigen::Vector3f up_ = Eigen::Vector3f::UnitZ ();     ///< up direction of the map frame
  AxisSource axis_source_ = AxisSource::UP_VECTOR;     ///< where the cylinder axis comes from
  ShapeChoice shape_choice_ = ShapeChoice::AUTOMATIC;  ///< which shapes are fitted
  float distance_threshold_ = 0.005f;                  ///< RANSAC inlier distance, metres
  float min_radius_ = 0.005f;                          ///< smallest accepted radius, metres
  float max_radius_ = 0.25f;                           ///< largest accepted radius, metres
  std::size_t min_points_ = 30;                        ///< fewest finite points a fit accepts
  int max_iterations_ = 500;                           ///< RANSAC iterations
  bool has_manual_ = false;                            ///< manual_ replaces fitting
  bool has_support_ = false;                           ///< support_ bounds the cylinder from below
  Eigen::Vector4f support_ = Eigen::Vector4f::Zero (); ///< the support plane, frame of the points
  TargetPrimitive manual_;                             ///< the manual primitive
  std::string last_error_;                             ///< why the last compute() failed
};

namespace grasp_envelope
{
namespace detail
{

/** \brief Result of one shape fit on bare points (no PCL_ERROR; \a error on failure). */
struct ShapeFit
{
  bool ok = false;                                   ///< the fit succeeded
  Eigen::Vector3f center = Eigen::Vector3f::Zero (); ///< centre of the shape, frame of the points
  Eigen::Vector3f axis = Eigen::Vector3f::UnitZ ();  ///< cylinder axis (unit)
  float radius = 0.f;                                ///< metres
  float height = 0.f;          ///< cylinder: extent along the axis; sphere: 2·radius, metres
  float cost = 0.f;            ///< MSAC cost over all points, m²
  float rms_inliers = 0.f;     ///< RMS residual of the inliers, metres
  std::size_t num_inliers = 0; ///< points within the threshold
  /// cylinder with a support plane: distance of its lowest point above the plane (negative:
  /// through it), metres; infinite without a support plane
  float gap_to_support = std::numeric_limits<float>::infinity ();
  std::string error; ///< why the fit failed (empty when ok)
};

/** \brief Circle fit in the plane normal to \a axis, then height from the inliers (from
 * \a support to the points' top when given, see TargetPrimitiveFitting::setSupportPlane()).
 * \param[in] points the surface points
 * \param[in] axis the cylinder axis (normalized here)
 * \param[in] threshold inlier distance, metres
 * \param[in] min_radius smallest accepted radius, metres
 * \param[in] max_radius largest accepted radius, metres
 * \param[in] iterations RANSAC iterations
 * \param[in] support the support plane, or null */
ShapeFit fitCylinderWithAxis (const pcl::PointCloud<pcl::PointXYZ>& points, const Eigen::Vector3f& axis,
                              float threshold, float min_radius, float max_radius, int iterations,
                              const Eigen::Vector4f* support = nullptr);

/** \brief Sphere fit (RANSAC + refinement).
 * \param[in] points the surface points
 * \param[in] threshold inlier distance, metres
 * \param[in] min_radius smallest accepted radius, metres
 * \param[in] max_radius largest accepted radius, metres
 * \param[in] iterations RANSAC iterations */
ShapeFit fitSphere (const pcl::PointCloud<pcl::PointXYZ>& points, float threshold, float min_radius,
                    float max_radius, int iterations);

/** \brief Axis orthogonal to the normals: smallest eigenvector of Σ n nᵀ over the points'
 * normals (estimated from \a k neighbours); false when too few normals are finite. */
bool axisFromNormals (const pcl::PointCloud<pcl::PointXYZ>& points, int k, Eigen::Vector3f& axis);

} // namespace detail
} // namespace grasp_envelope

} // namespace pcl

#ifdef PCL_NO_PRECOMPILE
#include <pcl_grasp_envelope/segmentation/impl/target_primitive_fitting.hpp>
#endif
