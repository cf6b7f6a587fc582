#include <pcl_grasp_envelope/envelope/grasp_envelope.h>

#include <pcl/exceptions.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace
{

constexpr double kTwoPi = 2.0 * M_PI;

// a reduced into [0, 2π).
double
wrapTwoPi (double a)
{
  a = std::fmod (a, kTwoPi);
  if (a < 0.0)
    a += kTwoPi;
  if (a >= kTwoPi)
    a -= kTwoPi;
  return a;
}

float
angleBetween (const Eigen::Vector3f& a, const Eigen::Vector3f& b)
{
  return std::atan2 (a.cross (b).norm (), a.dot (b));
}

// Angular width (rad) of the box along the angular axis 1: (extent − 1) steps; the whole
// circle for a full ring.
double
angularWidth (const pcl::GraspEnvelopeAxis& axis, int extent, bool* full_ring)
{
  *full_ring = axis.wrap && extent >= axis.samples;
  if (*full_ring)
    return kTwoPi;
  const double step
    = axis.wrap ? (static_cast<double> (axis.max) - axis.min) / axis.samples
                : (axis.samples > 1 ? (static_cast<double> (axis.max) - axis.min) / (axis.samples - 1) : 0.0);
  return (extent - 1) * step;
}

pcl::CartesianConstraint
plane (const Eigen::Vector3f& normal, float offset)
{
  pcl::CartesianConstraint c;
  c.type = pcl::CartesianConstraint::Type::PLANE;
  c.direction = normal;
  c.upper = offset;
  return c;
}

} // namespace

const char*
pcl::CartesianConstraint::typeName (Type type)
{
  switch (type)
  {
  case Type::PLANE:
    return "plane";
  case Type::DISTANCE_TO_AXIS:
    return "distance_to_axis";
  case Type::DISTANCE_TO_POINT:
    return "distance_to_point";
  case Type::POLAR_ANGLE:
    return "polar_angle";
  case Type::ANGULAR_SECTOR:
    return "angular_sector";
  case Type::APPROACH_CONE:
    return "approach_cone";
  }
  return "unknown";
}

bool
pcl::CartesianConstraint::typeFromName (const std::string& name, Type& type)
{
  for (Type t : {Type::PLANE, Type::DISTANCE_TO_AXIS, Type::DISTANCE_TO_POINT, Type::POLAR_ANGLE,
                 Type::ANGULAR_SECTOR, Type::APPROACH_CONE})
    if (name == typeName (t))
    {
      type = t;
      return true;
    }
  return false;
}

float
pcl::CartesianConstraint::violation (const Eigen::Isometry3f& g) const
{
  const Eigen::Vector3f p = g.translation ();
  switch (type)
  {
  case Type::PLANE:
    return direction.dot (p) - upper;
  case Type::DISTANCE_TO_AXIS:
  {
    const Eigen::Vector3f v = p - point;
    const float dist = (v - v.dot (direction) * direction).norm ();
    return std::max (lower - dist, dist - upper);
  }
  case Type::DISTANCE_TO_POINT:
  {
    const float dist = (p - point).norm ();
    return std::max (lower - dist, dist - upper);
  }
  case Type::POLAR_ANGLE:
  {
    const Eigen::Vector3f v = p - point;
    const float angle = v.squaredNorm () > 0.f ? angleBetween (v, direction) : 0.f;
    return std::max (lower - angle, angle - upper);
  }
  case Type::ANGULAR_SECTOR:
  {
    const Eigen::Vector3f v = p - point;
    const Eigen::Vector3f side = direction.cross (reference);
    const float a = v.dot (reference), b = v.dot (side);
    const double rho = std::hypot (a, b);
    if (rho == 0.0)
      return 0.f; // on the axis: in every sector, as for the two planes of a narrow sector
    // In metres, like the planes of a narrow sector: the distance to the nearer bounding
    // half-plane (ρ·sin Δ, or ρ beyond a right angle), so that rounding near the axis, where
    // the angle is meaningless, gives a violation near 0.
    auto distance = [rho] (double delta) { return delta >= M_PI / 2.0 ? rho : rho * std::sin (delta); };
    const double offset = wrapTwoPi (std::atan2 (b, a) - static_cast<double> (lower));
    const double width = static_cast<double> (upper) - lower;
    if (offset <= width)
      return static_cast<float> (-distance (std::min (offset, width - offset)));
    return static_cast<float> (distance (std::min (offset - width, kTwoPi - offset)));
  }
  case Type::APPROACH_CONE:
    return angleBetween (g.linear ().col (2), direction) - upper;
  }
  return 0.f;
}

std::array<std::array<float, 2>, 3>
pcl::GraspEnvelope::parameterBounds (const GraspEnvelopePrimitive& primitive, const IndexBox& box)
{
  std::array<std::array<float, 2>, 3> bounds;
  for (int a = 0; a < 3; ++a)
  {
    const GraspEnvelopeAxis& axis = primitive.getAxis (a);
    if (axis.wrap && box.extent[a] >= axis.samples)
      bounds[a] = {axis.min, axis.max};
    else
      bounds[a] = {axis.value (box.lo[a]), axis.value ((box.lo[a] + box.extent[a] - 1) % axis.samples)};
  }
  return bounds;
}

std::vector<pcl::CartesianConstraint>
pcl::GraspEnvelope::cartesianConstraints (const GraspEnvelopePrimitive& primitive, const IndexBox& box)
{
  const auto bounds = parameterBounds (primitive, box);
  const Eigen::Isometry3f& pose = primitive.getPose ();
  const Eigen::Vector3f centre = pose.translation ();
  const Eigen::Matrix3f r = pose.linear ();
  const Eigen::Vector3f axis_z = r.col (2);
  const bool cylinder = primitive.getType () == PrimitiveShape::CYLINDER;
  std::vector<CartesianConstraint> out;

  // Radial bounds (Sec. III-A: the gripper lies between two coaxial cylinders / concentric spheres).
  CartesianConstraint radial;
  radial.type
    = cylinder ? CartesianConstraint::Type::DISTANCE_TO_AXIS : CartesianConstraint::Type::DISTANCE_TO_POINT;
  radial.point = centre;
  radial.direction = axis_z;
  radial.lower = bounds[0][0];
  radial.upper = bounds[0][1];
  out.push_back (radial);

  // Height planes (cylinder) or inclination bounds (sphere).
  if (cylinder)
  {
    out.push_back (plane (axis_z, axis_z.dot (centre) + bounds[2][1]));
    out.push_back (plane (-axis_z, -(axis_z.dot (centre) + bounds[2][0])));
  }
  else
  {
    CartesianConstraint polar;
    polar.type = CartesianConstraint::Type::POLAR_ANGLE;
    polar.point = centre;
    polar.direction = axis_z;
    polar.lower = bounds[2][0];
    polar.upper = bounds[2][1];
    out.push_back (polar);
  }

  // Angular sector about the primitive's z axis.
  bool full_ring = false;
  const double width = angularWidth (primitive.getAxis (1), box.extent[1], &full_ring);
  const double lo = bounds[1][0];
  auto radialAt = [&] (double a)
  {
    return Eigen::Vector3f (
      r * Eigen::Vector3f (static_cast<float> (std::cos (a)), static_cast<float> (std::sin (a)), 0.f));
  };
  auto tangentAt = [&] (double a)
  {
    return Eigen::Vector3f (
      r * Eigen::Vector3f (static_cast<float> (-std::sin (a)), static_cast<float> (std::cos (a)), 0.f));
  };
  if (!full_ring)
  {
    if (width <= M_PI + 1e-6)
    {
      const Eigen::Vector3f t_lo = tangentAt (lo), t_hi = tangentAt (lo + width);
      out.push_back (plane (-t_lo, -t_lo.dot (centre))); // angle ≥ lower
      out.push_back (plane (t_hi, t_hi.dot (centre)));   // angle ≤ upper
    }
    else
    {
      CartesianConstraint sector;
      sector.type = CartesianConstraint::Type::ANGULAR_SECTOR;
      sector.point = centre;
      sector.direction = axis_z;
      sector.reference = r.col (0);
      sector.lower = static_cast<float> (lo);
      sector.upper = static_cast<float> (lo + width);
      out.push_back (sector);
    }
  }

  // Approach cone: a cone around the middle approach direction containing every approach axis
  // of the box.
  CartesianConstraint cone;
  cone.type = CartesianConstraint::Type::APPROACH_CONE;
  if (cylinder)
  {
    if (full_ring)
      return out; // every horizontal direction: no cone narrower than π/2 + … helps
    cone.direction = -radialAt (lo + width / 2.0);
    cone.upper = static_cast<float> (width / 2.0);
  }
  else if (full_ring)
  {
    // Approach −n̂ makes the angle θ with −z.
    cone.direction = -axis_z;
    cone.upper = bounds[2][1];
  }
  else
  {
    const double t0 = bounds[2][0], t1 = bounds[2][1];
    auto approach = [&] (double theta, double phi)
    {
      const Eigen::Vector3f n (static_cast<float> (std::sin (theta) * std::cos (phi)),
                               static_cast<float> (std::sin (theta) * std::sin (phi)),
                               static_cast<float> (std::cos (theta)));
      return Eigen::Vector3f (-(r * n));
    };
    cone.direction = approach ((t0 + t1) / 2.0, lo + width / 2.0).normalized ();
    // Maximum over a 33 × 33 grid of the parameter rectangle, plus the largest great-circle
    // distance from any point of the rectangle to its nearest grid point (≤ (Δθ + Δφ) / 64):
    // an outer bound on the exact half-angle.
    constexpr int kGrid = 32;
    float half_angle = 0.f;
    for (int i = 0; i <= kGrid; ++i)
      for (int j = 0; j <= kGrid; ++j)
        half_angle
          = std::max (half_angle, angleBetween (approach (t0 + (t1 - t0) * i / kGrid, lo + width * j / kGrid),
                                                cone.direction));
    half_angle += static_cast<float> (((t1 - t0) + width) / (2.0 * kGrid)) + 1e-6f;
    cone.upper = std::min (half_angle, static_cast<float> (M_PI));
  }
  out.push_back (cone);
  return out;
}

pcl::GraspEnvelope
pcl::GraspEnvelope::fromBox (const GraspEnvelopePrimitive& primitive, const IndexBox& box,
                             const std::vector<GraspSampleState>& states, int rank)
{
  const auto dims = primitive.getDimensions ();
  std::string reason;
  if (!box.isValid (dims, primitive.getWrap (), &reason))
    throw pcl::BadArgumentException ("GraspEnvelope: the index box " + box.toString ()
                                       + " does not fit the grid: " + reason,
                                     __FILE__, "fromBox", __LINE__);
  if (states.size () != primitive.size ())
    throw pcl::BadArgumentException ("GraspEnvelope: " + std::to_string (states.size ())
                                       + " sample states for a grid of " + std::to_string (primitive.size ())
                                       + " samples",
                                     __FILE__, "fromBox", __LINE__);
  GraspEnvelope e;
  e.rank = rank;
  e.primitive = primitive;
  e.index_box = box;
  e.q_min = -std::numeric_limits<float>::infinity ();
  e.q_max = std::numeric_limits<float>::infinity ();
  e.samples.reserve (box.volume ());
  for (int di = 0; di < box.extent[0]; ++di)
    for (int dj = 0; dj < box.extent[1]; ++dj)
      for (int dk = 0; dk < box.extent[2]; ++dk)
      {
        const GraspEnvelopePrimitive::Index index{(box.lo[0] + di) % dims[0], (box.lo[1] + dj) % dims[1],
                                                  (box.lo[2] + dk) % dims[2]};
        const GraspSampleState& s = states[primitive.linearIndex (index)];
        if (!s.valid ())
        {
          std::ostringstream m;
          m << "GraspEnvelope: sample (" << index[0] << ", " << index[1] << ", " << index[2]
            << ") of the box " << box.toString () << " is not valid";
          throw pcl::BadArgumentException (m.str (), __FILE__, "fromBox", __LINE__);
        }
        GraspEnvelopeMember member;
        member.index = index;
        member.pose = primitive.sampleMapPose (index);
        member.q_min = s.q_min;
        member.q_max = s.q_max;
        e.q_min = std::max (e.q_min, s.q_min);
        e.q_max = std::min (e.q_max, s.q_max);
        e.samples.push_back (member);
      }
  if (!(e.q_min < e.q_max))
  {
    std::ostringstream m;
    m << "GraspEnvelope: the samples of the box " << box.toString ()
      << " share no opening interval (intersection [" << e.q_min << ", " << e.q_max << "])";
    throw pcl::BadArgumentException (m.str (), __FILE__, "fromBox", __LINE__);
  }
  e.quality = e.samples.size ();
  e.parameter_bounds = parameterBounds (primitive, box);
  e.constraints = cartesianConstraints (primitive, box);
  return e;
}

bool
pcl::GraspEnvelope::containsParameters (const Eigen::Vector3f& p, float tolerance) const
{
  for (int a = 0; a < 3; ++a)
  {
    const GraspEnvelopeAxis& axis = primitive.getAxis (a);
    const float lower = parameter_bounds[a][0], upper = parameter_bounds[a][1];
    if (!axis.wrap)
    {
      if (p[a] < lower - tolerance || p[a] > upper + tolerance)
        return false;
      continue;
    }
    bool full_ring = false;
    const double width = angularWidth (axis, index_box.extent[a], &full_ring);
    if (full_ring)
      continue;
    const double offset = wrapTwoPi (static_cast<double> (p[a]) - lower);
    if (offset > width + tolerance && offset < kTwoPi - tolerance)
      return false;
  }
  return true;
}

bool
pcl::GraspEnvelope::contains (const Eigen::Isometry3f& gripper_in_map, float q,
                              float orientation_tolerance) const
{
  if (!(q > q_min && q < q_max))
    return false;
  Eigen::Vector3f p;
  float error = 0.f;
  if (!primitive.parametersOfPose (primitive.getPose ().inverse () * gripper_in_map, p, &error))
    return false;
  return error <= orientation_tolerance && containsParameters (p);
}

bool
pcl::GraspEnvelope::satisfiesConstraints (const Eigen::Isometry3f& gripper_in_map, float tolerance) const
{
  for (const auto& c : constraints)
    if (!c.satisfiedBy (gripper_in_map, tolerance))
      return false;
  return true;
}

pcl::Grasp
pcl::Grasp::atPose (const Eigen::Isometry3f& gripper_in_map, float q_min_, float q_max_,
                    const GripperModel& gripper, float standoff_)
{
  Grasp g;
  g.pose = gripper_in_map;
  g.standoff = standoff_;
  g.pre_grasp = g.backedOff (standoff_);
  g.tcp = gripper_in_map * gripper.getTcpPose ();
  g.flange = gripper_in_map * gripper.getFlangePose ();
  g.flange_frame = gripper.getFlangeName ();
  g.q_min = q_min_;
  g.q_max = q_max_;
  g.width_min = gripper.openingWidth (q_min_);
  g.width_max = gripper.openingWidth (q_max_);
  g.width = gripper.openingWidth (g.opening ());
  g.parallel_jaw = gripper.getKinematics () == GripperModel::Kinematics::PARALLEL_JAW;
  return g;
}

Eigen::Isometry3f
pcl::Grasp::backedOff (float distance) const
{
  return pose * Eigen::Translation3f (0.f, 0.f, -distance);
}

std::size_t
pcl::GraspEnvelope::memberCount () const
{
  return samples.empty () ? index_box.volume () : samples.size ();
}

pcl::GraspEnvelopePrimitive::Index
pcl::GraspEnvelope::memberIndex (std::size_t n) const
{
  if (n >= memberCount ())
    throw pcl::BadArgumentException ("GraspEnvelope: member " + std::to_string (n) + " of "
                                       + std::to_string (memberCount ()),
                                     __FILE__, "memberIndex", __LINE__);
  if (!samples.empty ())
    return samples[n].index;
  const auto dims = primitive.getDimensions ();
  const std::size_t e2 = static_cast<std::size_t> (index_box.extent[2]);
  const std::size_t e1 = static_cast<std::size_t> (index_box.extent[1]);
  const int d2 = static_cast<int> (n % e2), d1 = static_cast<int> ((n / e2) % e1),
            d0 = static_cast<int> (n / (e1 * e2));
  return {(index_box.lo[0] + d0) % dims[0], (index_box.lo[1] + d1) % dims[1],
          (index_box.lo[2] + d2) % dims[2]};
}

Eigen::Isometry3f
pcl::GraspEnvelope::memberPose (std::size_t n) const
{
  if (!samples.empty () && n < samples.size ())
    return samples[n].pose;
  return primitive.sampleMapPose (memberIndex (n));
}

long
pcl::GraspEnvelope::findMember (const GraspEnvelopePrimitive::Index& index) const
{
  const auto dims = primitive.getDimensions ();
  if (!primitive.isInside (index) || !index_box.contains (index, dims))
    return -1;
  if (samples.empty ())
  {
    long n = 0;
    for (int a = 0; a < 3; ++a)
    {
      int offset = (index[a] - index_box.lo[a]) % dims[a];
      if (offset < 0)
        offset += dims[a];
      n = n * index_box.extent[a] + offset;
    }
    return n;
  }
  for (std::size_t n = 0; n < samples.size (); ++n)
    if (samples[n].index == index)
      return static_cast<long> (n);
  return -1;
}

pcl::GraspEnvelopePrimitive::Index
pcl::GraspEnvelope::representativeIndex () const
{
  const auto dims = primitive.getDimensions ();
  GraspEnvelopePrimitive::Index c;
  for (int a = 0; a < 3; ++a)
    c[a] = dims[a] > 0 ? (index_box.lo[a] + (index_box.extent[a] - 1) / 2) % dims[a] : 0;
  return c;
}

float
pcl::GraspEnvelope::poseDistance (const Eigen::Isometry3f& a, const Eigen::Isometry3f& b,
                                  float metres_per_radian)
{
  const Eigen::AngleAxisf d (Eigen::Matrix3f (a.linear ().transpose () * b.linear ()));
  return (a.translation () - b.translation ()).norm () + metres_per_radian * std::abs (d.angle ());
}

std::size_t
pcl::GraspEnvelope::nearestMember (const Eigen::Isometry3f& gripper_in_map, float metres_per_radian) const
{
  const std::size_t n = memberCount ();
  if (n == 0 || !(metres_per_radian >= 0.f))
    throw pcl::BadArgumentException ("GraspEnvelope: nearestMember needs members and a weight >= 0", __FILE__,
                                     "nearestMember", __LINE__);
  std::size_t best = 0;
  float best_d = std::numeric_limits<float>::infinity ();
  for (std::size_t m = 0; m < n; ++m)
  {
    const float d = poseDistance (gripper_in_map, memberPose (m), metres_per_radian);
    if (d < best_d)
    {
      best_d = d;
      best = m;
    }
  }
  return best;
}

pcl::Grasp
pcl::GraspEnvelope::grasp (std::size_t n, const GripperModel& gripper, float standoff) const
{
  const auto index = memberIndex (n);
  Grasp g = Grasp::atPose (memberPose (n), q_min, q_max, gripper, standoff);
  g.index = index;
  g.parameters = primitive.parameters (index);
  g.envelope_rank = rank;
  return g;
}

pcl::Grasp
pcl::GraspEnvelope::representativeGrasp (const GripperModel& gripper, float standoff) const
{
  const long n = findMember (representativeIndex ());
  if (n < 0)
    throw pcl::BadArgumentException ("GraspEnvelope: the box centre is not a member (the envelope's members "
                                     "do not fill its box)",
                                     __FILE__, "representativeGrasp", __LINE__);
  return grasp (static_cast<std::size_t> (n), gripper, standoff);
}

pcl::Grasp
pcl::GraspEnvelope::nearestGrasp (const Eigen::Isometry3f& gripper_in_map, const GripperModel& gripper,
                                  float standoff, float metres_per_radian) const
{
  return grasp (nearestMember (gripper_in_map, metres_per_radian), gripper, standoff);
}

std::vector<pcl::Grasp>
pcl::GraspEnvelope::grasps (const GripperModel& gripper, float standoff) const
{
  std::vector<Grasp> out;
  out.reserve (memberCount ());
  for (std::size_t n = 0; n < memberCount (); ++n)
    out.push_back (grasp (n, gripper, standoff));
  return out;
}
