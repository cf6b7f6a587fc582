#include <pcl_grasp_envelope/common/pose_utils.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_primitive.h>

#include <pcl/exceptions.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace
{

// A grid beyond this (2^24 postures, 1600 times the paper's) is a mistake or an attack: its
// per-sample arrays alone would take gigabytes.
constexpr double kMaxGridSamples = 16777216.0;

constexpr double kTwoPi = 2.0 * M_PI;
// Tolerance on "the wrap axis spans 2π": float rounding of 2π and of user input.
constexpr float kWrapRangeTolerance = 1e-4f;
// Positions closer than this to the primitive's z axis (m) take their angle from the gripper's
// y axis: float rounding of a map transform leaves ~1e-7 m of noise on a pose at the pole.
constexpr float kOnAxisDistance = 1e-4f;

int
positiveModulo (int i, int n)
{
  const int m = i % n;
  return m < 0 ? m + n : m;
}

} // namespace

float
pcl::GraspEnvelopeAxis::value (int i) const
{
  if (wrap && samples > 0)
    i = positiveModulo (i, samples);
  // Computed in double so that value(i) is the same however the step is rounded.
  if (wrap)
    return static_cast<float> (min + static_cast<double> (i) * (static_cast<double> (max) - min) / samples);
  if (samples <= 1)
    return min;
  return static_cast<float> (min
                             + static_cast<double> (i) * (static_cast<double> (max) - min) / (samples - 1));
}

int
pcl::GraspEnvelopeAxis::nearestIndex (float v) const
{
  if (samples <= 1)
    return 0;
  const double s
    = wrap ? (static_cast<double> (max) - min) / samples : (static_cast<double> (max) - min) / (samples - 1);
  if (!(s > 0.0))
    return 0;
  const double t = (static_cast<double> (v) - min) / s;
  // Ties go to the lower index: ceil(t − 0.5).
  const long long r = static_cast<long long> (std::ceil (t - 0.5));
  if (wrap)
  {
    long long m = r % samples;
    if (m < 0)
      m += samples;
    return static_cast<int> (m);
  }
  return static_cast<int> (std::clamp<long long> (r, 0, samples - 1));
}

bool
pcl::GraspEnvelopeAxis::isValid (std::string* error) const
{
  std::ostringstream reason;
  if (samples < 1)
    reason << "axis '" << name << "' has " << samples << " samples (needs at least 1)";
  else if (!std::isfinite (min) || !std::isfinite (max))
    reason << "axis '" << name << "' has a non-finite range [" << min << ", " << max << "]";
  else if (min > max)
    reason << "axis '" << name << "' has min " << min << " > max " << max;
  else if (wrap && !(min < max))
    reason << "wrap axis '" << name << "' needs min < max (got [" << min << ", " << max << "])";
  if (reason.tellp () == 0)
    return true;
  if (error)
    *error = reason.str ();
  return false;
}

pcl::GraspEnvelopePrimitive::GraspEnvelopePrimitive (PrimitiveShape type) : type_ (type)
{
  if (type == PrimitiveShape::CYLINDER)
    axes_ = {GraspEnvelopeAxis ("d", 0.1f, 0.3f, 15, false),
             GraspEnvelopeAxis ("alpha", 0.f, static_cast<float> (kTwoPi), 100, true),
             GraspEnvelopeAxis ("h", -0.1f, 0.1f, 7, false)};
  else
    axes_ = {GraspEnvelopeAxis ("r", 0.1f, 0.3f, 15, false),
             GraspEnvelopeAxis ("phi", 0.f, static_cast<float> (kTwoPi), 100, true),
             GraspEnvelopeAxis ("theta", 0.f, static_cast<float> (M_PI / 2.0), 7, false)};
}

pcl::GraspEnvelopePrimitive
pcl::GraspEnvelopePrimitive::cylinder (float d_min, float d_max, int d_samples, int alpha_samples,
                                       float h_min, float h_max, int h_samples)
{
  GraspEnvelopePrimitive p (PrimitiveShape::CYLINDER);
  p.setAxis (0, GraspEnvelopeAxis ("d", d_min, d_max, d_samples, false));
  p.setAxis (1, GraspEnvelopeAxis ("alpha", 0.f, static_cast<float> (kTwoPi), alpha_samples, true));
  p.setAxis (2, GraspEnvelopeAxis ("h", h_min, h_max, h_samples, false));
  return p;
}

pcl::GraspEnvelopePrimitive
pcl::GraspEnvelopePrimitive::sphere (float r_min, float r_max, int r_samples, int phi_samples,
                                     float theta_min, float theta_max, int theta_samples)
{
  GraspEnvelopePrimitive p (PrimitiveShape::SPHERE);
  p.setAxis (0, GraspEnvelopeAxis ("r", r_min, r_max, r_samples, false));
  p.setAxis (1, GraspEnvelopeAxis ("phi", 0.f, static_cast<float> (kTwoPi), phi_samples, true));
  p.setAxis (2, GraspEnvelopeAxis ("theta", theta_min, theta_max, theta_samples, false));
  return p;
}

const char*
pcl::GraspEnvelopePrimitive::axisName (PrimitiveShape type, int dim)
{
  static const char* const cylinder_names[3] = {"d", "alpha", "h"};
  static const char* const sphere_names[3] = {"r", "phi", "theta"};
  if (dim < 0 || dim > 2)
    throw pcl::BadArgumentException ("GraspEnvelopePrimitive: axis " + std::to_string (dim)
                                       + " does not exist (0, 1 or 2)",
                                     __FILE__, "axisName", __LINE__);
  return type == PrimitiveShape::CYLINDER ? cylinder_names[dim] : sphere_names[dim];
}

bool
pcl::GraspEnvelopePrimitive::isValidAxis (int dim, const GraspEnvelopeAxis& axis, std::string* error) const
{
  std::ostringstream s;
  if (dim < 0 || dim > 2)
    s << "axis " << dim << " does not exist (0, 1 or 2)";
  else
  {
    const std::string expected = axisName (type_, dim);
    std::string reason;
    if (axis.name != expected)
      s << "axis " << dim << " must be named '" << expected << "', not '" << axis.name << "'";
    else if (!axis.isValid (&reason))
      s << reason;
    else if (axis.wrap && dim != 1)
      s << "axis '" << expected << "' cannot wrap around (only the angular axis 1 can)";
    else if (axis.wrap
             && std::abs ((static_cast<double> (axis.max) - axis.min) - kTwoPi) > kWrapRangeTolerance)
      s << "wrap axis '" << expected << "' must span 2π (max − min = " << axis.max - axis.min << ")";
    else if (static_cast<double> (axis.samples) * axes_[(dim + 1) % 3].samples * axes_[(dim + 2) % 3].samples
             > kMaxGridSamples)
      s << "axis '" << expected << "' with " << axis.samples << " samples makes a grid of "
        << static_cast<double> (axis.samples) * axes_[(dim + 1) % 3].samples * axes_[(dim + 2) % 3].samples
        << " samples, more than " << kMaxGridSamples << " (each sample is a gripper posture to test)";
    else if (dim == 0 && axis.min < 0.f)
      s << "axis '" << expected << "' is a distance and cannot be negative (min " << axis.min << ")";
    else if (type_ == PrimitiveShape::SPHERE && dim == 2
             && (axis.min < 0.f || axis.max > static_cast<float> (M_PI) + 1e-6f))
      s << "inclination axis 'theta' must lie in [0, π] (got [" << axis.min << ", " << axis.max << "])";
  }
  if (s.tellp () == 0)
    return true;
  if (error)
    *error = "GraspEnvelopePrimitive (" + getTypeName () + "): " + s.str ();
  return false;
}

void
pcl::GraspEnvelopePrimitive::setAxis (int dim, const GraspEnvelopeAxis& axis)
{
  GraspEnvelopeAxis a = axis;
  if (dim >= 0 && dim <= 2 && a.name.empty ())
    a.name = axisName (type_, dim);
  std::string reason;
  if (!isValidAxis (dim, a, &reason))
    throw pcl::BadArgumentException (reason, __FILE__, "setAxis", __LINE__);
  axes_[dim] = a;
}

const pcl::GraspEnvelopeAxis&
pcl::GraspEnvelopePrimitive::getAxis (int dim) const
{
  if (dim < 0 || dim > 2)
    axisName (type_, dim); // throws
  return axes_[dim];
}

bool
pcl::GraspEnvelopePrimitive::isInside (const Index& index) const
{
  for (int a = 0; a < 3; ++a)
    if (index[a] < 0 || index[a] >= axes_[a].samples)
      return false;
  return true;
}

std::size_t
pcl::GraspEnvelopePrimitive::linearIndex (const Index& index) const
{
  if (!isInside (index))
  {
    std::ostringstream s;
    s << "GraspEnvelopePrimitive: index (" << index[0] << ", " << index[1] << ", " << index[2]
      << ") is outside the grid " << axes_[0].samples << " x " << axes_[1].samples << " x "
      << axes_[2].samples;
    throw pcl::BadArgumentException (s.str (), __FILE__, "linearIndex", __LINE__);
  }
  return (static_cast<std::size_t> (index[0]) * axes_[1].samples + index[1]) * axes_[2].samples + index[2];
}

pcl::GraspEnvelopePrimitive::Index
pcl::GraspEnvelopePrimitive::gridIndex (std::size_t linear) const
{
  if (linear >= size ())
    throw pcl::BadArgumentException ("GraspEnvelopePrimitive: linear index " + std::to_string (linear)
                                       + " is outside the grid of " + std::to_string (size ()) + " samples",
                                     __FILE__, "gridIndex", __LINE__);
  const std::size_t n2 = axes_[2].samples, n1 = axes_[1].samples;
  return {static_cast<int> (linear / (n1 * n2)), static_cast<int> ((linear / n2) % n1),
          static_cast<int> (linear % n2)};
}

Eigen::Vector3f
pcl::GraspEnvelopePrimitive::parameters (const Index& index) const
{
  return {axes_[0].value (index[0]), axes_[1].value (index[1]), axes_[2].value (index[2])};
}

Eigen::Isometry3f
pcl::GraspEnvelopePrimitive::poseAtParameters (const Eigen::Vector3f& p) const
{
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity ();
  const float angle = p[1];
  const float ca = std::cos (angle), sa = std::sin (angle);
  const Eigen::Vector3f y (-sa, ca, 0.f);
  Eigen::Vector3f z, position;
  if (type_ == PrimitiveShape::CYLINDER)
  {
    const Eigen::Vector3f radial (ca, sa, 0.f);
    position = p[0] * radial + Eigen::Vector3f (0.f, 0.f, p[2]);
    z = -radial;
  }
  else
  {
    const float st = std::sin (p[2]), ct = std::cos (p[2]);
    const Eigen::Vector3f normal (st * ca, st * sa, ct);
    position = p[0] * normal;
    z = -normal;
  }
  pose.linear ().col (0) = y.cross (z);
  pose.linear ().col (1) = y;
  pose.linear ().col (2) = z;
  pose.translation () = position;
  return pose;
}

void
pcl::GraspEnvelopePrimitive::setPose (const Eigen::Isometry3f& primitive_in_map)
{
  std::string reason;
  if (!isRigidTransform (primitive_in_map, 1e-3f, &reason))
    throw pcl::BadArgumentException ("GraspEnvelopePrimitive: the primitive pose is not rigid: " + reason,
                                     __FILE__, "setPose", __LINE__);
  pose_ = primitive_in_map;
}

bool
pcl::GraspEnvelopePrimitive::parametersOfPose (const Eigen::Isometry3f& g, Eigen::Vector3f& p,
                                               float* orientation_error) const
{
  const Eigen::Vector3f t = g.translation ();
  const Eigen::Vector3f y_axis = g.linear ().col (1);
  const float horizontal = std::hypot (t.x (), t.y ());
  // The angle of the position, or (within 0.1 mm of the z axis, where it is undefined or
  // dominated by rounding) of the gripper's y axis, which is (−sin a, cos a, 0) for every
  // posture of the family.
  double angle
    = horizontal > kOnAxisDistance ? std::atan2 (t.y (), t.x ()) : std::atan2 (-y_axis.x (), y_axis.y ());
  const double lo = axes_[1].min;
  angle = lo + std::fmod (std::fmod (angle - lo, kTwoPi) + kTwoPi, kTwoPi);
  if (angle >= lo + kTwoPi)
    angle -= kTwoPi;
  if (type_ == PrimitiveShape::CYLINDER)
  {
    if (horizontal <= 1e-9f)
      return false;
    p = Eigen::Vector3f (horizontal, static_cast<float> (angle), t.z ());
  }
  else
  {
    const float r = t.norm ();
    if (r <= 1e-9f)
      return false;
    p = Eigen::Vector3f (r, static_cast<float> (angle), std::atan2 (horizontal, t.z ()));
  }
  if (orientation_error)
  {
    const Eigen::Matrix3f expected = poseAtParameters (p).linear ();
    const Eigen::AngleAxisf delta (expected.transpose () * g.linear ());
    *orientation_error = std::abs (delta.angle ());
  }
  return true;
}

pcl::GraspEnvelopePrimitive::Index
pcl::GraspEnvelopePrimitive::nearestIndex (const Eigen::Vector3f& p) const
{
  return {axes_[0].nearestIndex (p[0]), axes_[1].nearestIndex (p[1]), axes_[2].nearestIndex (p[2])};
}

Eigen::Isometry3f
pcl::GraspEnvelopePrimitive::symmetryRotation (int steps) const
{
  Eigen::Isometry3f r = Eigen::Isometry3f::Identity ();
  // Computed from value differences so that it matches value(j + steps) − value(j) exactly on a
  // wrap axis (and the grid step on a plain one).
  const GraspEnvelopeAxis& a = axes_[1];
  const double angle = (!a.wrap && a.samples <= 1)
                         ? 0.0
                         : static_cast<double> (steps) * (static_cast<double> (a.max) - a.min)
                             / (a.wrap ? a.samples : a.samples - 1);
  r.linear () = Eigen::AngleAxisf (static_cast<float> (angle), Eigen::Vector3f::UnitZ ()).toRotationMatrix ();
  return r;
}

std::string
pcl::GraspEnvelopePrimitive::getParameterSignature () const
{
  std::ostringstream s;
  s << getTypeName ();
  char buffer[128];
  for (const auto& a : axes_)
  {
    std::snprintf (buffer, sizeof (buffer), ";%s:%.9g:%.9g:%d:%d", a.name.c_str (),
                   static_cast<double> (a.min), static_cast<double> (a.max), a.samples, a.wrap ? 1 : 0);
    s << buffer;
  }
  return s.str ();
}
