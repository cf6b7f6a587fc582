#pragma once

#include <pcl_grasp_envelope/common/primitive_shape.h>

#include <Eigen/Geometry>

#include <array>
#include <cmath>
#include <cstddef>
#include <memory>
#include <string>

namespace pcl
{

/** \brief One axis of a primitive's regular sample grid S (paper Sec. III-B).
 *
 * Index i has value min + i·(max − min)/(n − 1), or min + i·(max − min)/n on a wrap axis
 * (where max is the same angle as min, so it is never sampled). Units: metres for d / r,
 * radians for the angles.
 */
struct GraspEnvelopeAxis
{
  std::string name;  ///< "d", "alpha", "h" (cylinder) or "r", "phi", "theta" (sphere)
  float min = 0.f;   ///< first sample value
  float max = 0.f;   ///< last sample value, or the wrap-around end (excluded) on a wrap axis
  int samples = 0;   ///< number of samples n ≥ 1
  bool wrap = false; ///< the axis is periodic: index n − 1 neighbours index 0

  /** \brief An unnamed axis without samples (not valid). */
  GraspEnvelopeAxis () = default;

  /** \brief An axis from its fields (see the members); check it with isValid(). */
  GraspEnvelopeAxis (std::string name_, float min_, float max_, int samples_, bool wrap_) :
    name (std::move (name_)), min (min_), max (max_), samples (samples_), wrap (wrap_)
  {
  }

  /** \brief Spacing between neighbouring samples; 0 for a non-wrap axis with one sample. */
  float step () const
  {
    if (wrap)
      return samples > 0 ? (max - min) / static_cast<float> (samples) : 0.f;
    return samples > 1 ? (max - min) / static_cast<float> (samples - 1) : 0.f;
  }

  /** \brief Value of sample \a i (any integer; on a wrap axis it is first reduced modulo n). */
  float value (int i) const;

  /** \brief Index of the sample nearest to \a v: clamped to [0, n) on a plain axis, taken
   * modulo the period (max − min) on a wrap axis. Ties go to the lower index. */
  int nearestIndex (float v) const;

  /** \brief True when \a v lies in the axis' closed sample range [min, max] grown by
   * \a tolerance (plain axis), or always (wrap axis). */
  bool covers (float v, float tolerance = 0.f) const
  {
    return wrap || (v >= min - tolerance && v <= max + tolerance);
  }

  /** \brief True when the axis is usable: samples ≥ 1, min and max finite, min ≤ max (min < max
   * on a wrap axis). A check: nothing is logged.
   * \param[out] error receives what is wrong when not null */
  bool isValid (std::string* error = nullptr) const;

  /** \brief Same name, range, sample count and wrap flag (exact float comparison). */
  bool operator== (const GraspEnvelopeAxis& o) const
  {
    return name == o.name && min == o.min && max == o.max && samples == o.samples && wrap == o.wrap;
  }
  /** \brief Not operator==. */
  bool operator!= (const GraspEnvelopeAxis& o) const { return !(*this == o); }
};

/** \brief A grasp envelope primitive (paper Sec. III-A/B): a cylindrical shell (d, α, h) or a
 * spherical shell (r, φ, θ) of gripper postures, sampled on a regular 3-D grid S.
 *
 * Grid axes, in index order (axis 0 varies slowest in the linear index):
 * - cylinder: 0 = d (distance to the axis, m), 1 = α (angle about the primitive's z, rad,
 *   wraps), 2 = h (height along the primitive's z, m);
 * - sphere: 0 = r (distance to the centre, m), 1 = φ (azimuth about the primitive's z, rad,
 *   wraps), 2 = θ (inclination from the primitive's z, rad).
 * The sphere's grid therefore lists its parameters (r, θ, φ) as (r, φ, θ), so that in both
 * primitives axis 1 is the angular axis of rotational symmetry and the default grid is
 * 15 × 100 × 7 = 10 500 samples. Parameter vectors (Eigen::Vector3f) are in grid-axis order.
 *
 * Sample poses (docs/architecture.md, "Conventions"), gripper frame in the primitive frame:
 * gripper z is the approach axis, y the closing axis, x = y × z.
 * - cylinder (d, α, h): r̂ = (cos α, sin α, 0), position d·r̂ + (0, 0, h), z = −r̂,
 *   y = (−sin α, cos α, 0), hence x = (0, 0, 1);
 * - sphere (r, φ, θ): n̂ = (sin θ cos φ, sin θ sin φ, cos θ), position r·n̂, z = −n̂,
 *   y = (−sin φ, cos φ, 0), x = y × z.
 * A sample's map pose is the primitive pose (setPose) times its primitive-frame pose.
 *
 * Defaults (the paper's Sec. IV-A grids): d / r in [0.1, 0.3] m with 15 samples, α / φ over
 * [0, 2π) with 100 samples and wrap-around; cylinder h in [−0.1, 0.1] m with 7 samples;
 * sphere θ in [0, π/2] with 7 samples (from straight above to horizontal: the hemisphere
 * a gripper can reach above a support surface; configurable).
 *
 * Invalid configuration (an axis with 0 samples, min > max, non-finite values, a wrap flag on
 * an axis other than the angular one, a non-rigid pose) throws pcl::BadArgumentException
 * with a message naming the axis and the problem.
 */
class GraspEnvelopePrimitive
{
public:
  using Ptr = std::shared_ptr<GraspEnvelopePrimitive>;            ///< shared pointer
  using ConstPtr = std::shared_ptr<const GraspEnvelopePrimitive>; ///< shared pointer to const

  /** \brief Grid index (i, j, k) along axes 0, 1, 2. */
  using Index = std::array<int, 3>;

  /** \brief Number of grid axes. */
  static constexpr int kDimensions = 3;

  /** \brief The paper's default grid of the given type, posed at the map origin. */
  explicit GraspEnvelopePrimitive (PrimitiveShape type = PrimitiveShape::CYLINDER);

  /** \brief Cylindrical shell: \a d_samples distances in [d_min, d_max] m, \a alpha_samples
   * angles over [0, 2π) with wrap, \a h_samples heights in [h_min, h_max] m. */
  static GraspEnvelopePrimitive cylinder (float d_min = 0.1f, float d_max = 0.3f, int d_samples = 15,
                                          int alpha_samples = 100, float h_min = -0.1f, float h_max = 0.1f,
                                          int h_samples = 7);

  /** \brief Spherical shell: \a r_samples radii in [r_min, r_max] m, \a phi_samples azimuths
   * over [0, 2π) with wrap, \a theta_samples inclinations in [theta_min, theta_max] rad
   * (0 = along the primitive's +z). */
  static GraspEnvelopePrimitive sphere (float r_min = 0.1f, float r_max = 0.3f, int r_samples = 15,
                                        int phi_samples = 100, float theta_min = 0.f,
                                        float theta_max = static_cast<float> (M_PI / 2.0),
                                        int theta_samples = 7);

  /** \brief Cylinder or sphere. */
  PrimitiveShape getType () const { return type_; }

  /** \brief "cylinder" or "sphere". */
  std::string getTypeName () const { return primitiveShapeName (type_); }

  /** \brief Expected name of grid axis \a dim for \a type ("d", "alpha", "h" / "r", "phi", "theta"). */
  static const char* axisName (PrimitiveShape type, int dim);

  /** \brief Replaces grid axis \a dim (0, 1 or 2). An empty name is filled in; another name
   * than axisName(type, dim), 0 samples, min > max, non-finite values, a wrap flag on axis 0
   * or 2, a wrap axis whose range is not 2π, or (sphere) θ outside [0, π] or a negative
   * distance throw pcl::BadArgumentException. */
  void setAxis (int dim, const GraspEnvelopeAxis& axis);

  /** \brief Grid axis \a dim (0, 1 or 2; throws pcl::BadArgumentException otherwise). */
  const GraspEnvelopeAxis& getAxis (int dim) const;

  /** \brief The three grid axes, in index order. */
  const std::array<GraspEnvelopeAxis, 3>& getAxes () const { return axes_; }

  /** \brief Samples per axis, e.g. {15, 100, 7}. */
  Index getDimensions () const { return {axes_[0].samples, axes_[1].samples, axes_[2].samples}; }

  /** \brief Wrap flag per axis. */
  std::array<bool, 3> getWrap () const { return {axes_[0].wrap, axes_[1].wrap, axes_[2].wrap}; }

  /** \brief Number of samples |S| = n0 · n1 · n2. */
  std::size_t size () const
  {
    return static_cast<std::size_t> (axes_[0].samples) * static_cast<std::size_t> (axes_[1].samples)
           * static_cast<std::size_t> (axes_[2].samples);
  }

  /** \brief True when 0 ≤ index[a] < n_a on every axis. */
  bool isInside (const Index& index) const;

  /** \brief Linear index of (i, j, k): (i·n1 + j)·n2 + k — axis 0 slowest, axis 2 fastest.
   * Throws pcl::BadArgumentException when the index is outside the grid. */
  std::size_t linearIndex (const Index& index) const;

  /** \brief Inverse of linearIndex (throws pcl::BadArgumentException when ≥ size()). */
  Index gridIndex (std::size_t linear) const;

  /** \brief Parameter values of a sample, in grid-axis order (cylinder (d, α, h), sphere
   * (r, φ, θ)); metres and radians. */
  Eigen::Vector3f parameters (const Index& index) const;

  /** \brief Gripper pose in the primitive frame at continuous parameters \a p (grid-axis order;
   * values need not lie on the grid). */
  Eigen::Isometry3f poseAtParameters (const Eigen::Vector3f& p) const;

  /** \brief Gripper pose of sample \a index in the primitive frame. */
  Eigen::Isometry3f samplePose (const Index& index) const { return poseAtParameters (parameters (index)); }

  /** \brief Gripper pose of sample \a linear in the primitive frame. */
  Eigen::Isometry3f samplePose (std::size_t linear) const { return samplePose (gridIndex (linear)); }

  /** \brief Gripper pose of sample \a index in the map frame: getPose() · samplePose(index). */
  Eigen::Isometry3f sampleMapPose (const Index& index) const { return pose_ * samplePose (index); }

  /** \brief Sets the primitive's pose in the map frame (origin at the object centre, z along
   * the object axis / up). Throws pcl::BadArgumentException when it is not rigid. */
  void setPose (const Eigen::Isometry3f& primitive_in_map);

  /** \brief The primitive's pose in the map frame. */
  const Eigen::Isometry3f& getPose () const { return pose_; }

  /** \brief Continuous parameters (grid-axis order) of a gripper pose given in the primitive
   * frame: the position determines d / r, h / θ and the angle; where the position lies within
   * 0.1 mm of the primitive's z axis (angle undefined) the angle is taken from the gripper's
   * y axis. The angle is reduced into [min, min + 2π) of the angular axis.
   * \param[in] gripper_in_primitive the gripper pose, primitive frame
   * \param[out] p the parameters, grid-axis order (metres, radians)
   * \param[out] orientation_error if given, the rotation angle (rad) between the pose and the
   * primitive's pose at those parameters: 0 for a posture of the primitive's family
   * \return false when the position is at the centre / on the axis such that no parameters
   * exist (d or r below 1e-9 m) */
  bool parametersOfPose (const Eigen::Isometry3f& gripper_in_primitive, Eigen::Vector3f& p,
                         float* orientation_error = nullptr) const;

  /** \brief Grid index of the sample nearest to parameters \a p (per axis; clamped on plain
   * axes, modulo on the wrap axis). */
  Index nearestIndex (const Eigen::Vector3f& p) const;

  /** \brief The axis of rotational symmetry: 1 (α for the cylinder, φ for the sphere). The
   * sample at (i, j + s, k) is the sample at (i, j, k) rotated by symmetryRotation(s). */
  int getSymmetryAxis () const { return 1; }

  /** \brief Angle of one step along the symmetry axis (rad): 2π / n1 by default. */
  float getSymmetryStep () const { return axes_[1].step (); }

  /** \brief True when the symmetry axis wraps around the full circle, so index shifts are
   * taken modulo n1 (otherwise shifts past the ends leave the grid). */
  bool hasFullRotationalSymmetry () const { return axes_[1].wrap; }

  /** \brief Rotation about the primitive's z axis by \a steps symmetry steps, in the primitive
   * frame: samplePose(i, j + steps, k) = symmetryRotation(steps) · samplePose(i, j, k). */
  Eigen::Isometry3f symmetryRotation (int steps = 1) const;

  /** \brief A string that identifies the grid (type and every axis, values printed to 9
   * significant digits), e.g. "cylinder;d:0.1:0.3:15:0;alpha:0:6.28318548:100:1;h:...".
   * Stored in collision maps to reject a map built for another primitive. The pose is not
   * part of it. */
  std::string getParameterSignature () const;

  /** \brief Same type and axes (the pose is ignored). */
  bool sameGrid (const GraspEnvelopePrimitive& other) const
  {
    return type_ == other.type_ && axes_ == other.axes_;
  }

  /** \brief The checks of setAxis() without throwing; nothing is logged. The name must be
   * axisName(type, dim) here (no filling in).
   * \param[in] dim the grid axis, 0, 1 or 2
   * \param[in] axis the candidate
   * \param[out] error receives what is wrong when not null */
  bool isValidAxis (int dim, const GraspEnvelopeAxis& axis, std::string* error = nullptr) const;

private:
  PrimitiveShape type_;
  std::array<GraspEnvelopeAxis, 3> axes_;
  Eigen::Isometry3f pose_ = Eigen::Isometry3f::Identity ();
};

} // namespace pcl
