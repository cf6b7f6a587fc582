#include <pcl_grasp_envelope/common/error.h>
#include <pcl_grasp_envelope/envelope/gripper_model.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "gripper_json.h"
#include "json_number.h"

namespace
{

constexpr float kPi = 3.14159265358979323846f;
// Beyond this a "gripper" is not one in metres (and its solids overflow the map sizes).
constexpr float kMaxSize = 10.f;

// Sets the message and returns false: the parsers below report nothing themselves.
bool
setMessage (std::string& message, const std::string& text)
{
  message = text;
  return false;
}

// Reads a gripper file without logging (load() and loadPresetOrFile() log once).
bool
readGripperFile (const std::string& path, pcl::GripperModel& gripper, std::string& message)
{
  if (std::filesystem::is_directory (path))
    return setMessage (message, path + " is a directory, not a gripper JSON file");
  std::ifstream in (path);
  if (!in)
    return setMessage (message, "cannot read gripper file " + path);
  std::stringstream text;
  text << in.rdbuf ();
  std::string reason;
  if (!pcl::grasp_envelope::detail::parseGripperJson (text.str (), gripper, reason))
    return setMessage (message, path + ": " + reason);
  return true;
}

bool
rigidFinite (const Eigen::Isometry3f& t)
{
  return t.matrix ().allFinite ()
         && (t.linear () * t.linear ().transpose () - Eigen::Matrix3f::Identity ()).cwiseAbs ().maxCoeff ()
              < 1e-4f
         && t.linear ().determinant () > 0.f;
}

bool
finitePositive (float v)
{
  return std::isfinite (v) && v > 0.f;
}

// Merges sorted-by-lo intervals that touch or overlap.
void
mergeIntervals (std::vector<pcl::OpeningInterval>& v)
{
  std::sort (v.begin (), v.end (),
             [] (const pcl::OpeningInterval& a, const pcl::OpeningInterval& b) { return a.lo < b.lo; });
  std::size_t out = 0;
  for (std::size_t i = 0; i < v.size (); ++i)
  {
    if (out > 0 && v[i].lo <= v[out - 1].hi)
      v[out - 1].hi = std::max (v[out - 1].hi, v[i].hi);
    else
      v[out++] = v[i];
  }
  v.resize (out);
}

using pcl::grasp_envelope::detail::shortestDecimal;

// [x, y, z, qx, qy, qz, qw] with qw ≥ 0.
nlohmann::ordered_json
poseJson (const Eigen::Isometry3f& t)
{
  Eigen::Quaternionf q (t.linear ());
  q.normalize ();
  if (q.w () < 0.f)
    q.coeffs () = -q.coeffs ();
  const Eigen::Vector3f p = t.translation ();
  return {shortestDecimal (p.x ()), shortestDecimal (p.y ()), shortestDecimal (p.z ()),
          shortestDecimal (q.x ()), shortestDecimal (q.y ()), shortestDecimal (q.z ()),
          shortestDecimal (q.w ())};
}

// Reads [x, y, z, qx, qy, qz, qw] (quaternion norm within [0.9, 1.1], normalized).
bool
poseFromJson (const nlohmann::json& j, Eigen::Isometry3f& t)
{
  if (!j.is_array () || j.size () != 7)
    return false;
  float v[7];
  for (int i = 0; i < 7; ++i)
  {
    if (!j[i].is_number ())
      return false;
    v[i] = j[i].get<float> ();
    if (!std::isfinite (v[i]))
      return false;
  }
  Eigen::Quaternionf q (v[6], v[3], v[4], v[5]);
  const float n = q.norm ();
  if (!(n >= 0.9f && n <= 1.1f))
    return false;
  q.normalize ();
  t = Eigen::Isometry3f::Identity ();
  t.linear () = q.toRotationMatrix ();
  t.translation () = Eigen::Vector3f (v[0], v[1], v[2]);
  return true;
}

} // namespace

std::vector<Eigen::Vector3f>
pcl::OrientedBox::corners () const
{
  std::vector<Eigen::Vector3f> c;
  c.reserve (8);
  for (int i = 0; i < 8; ++i)
  {
    const Eigen::Vector3f s ((i & 1) ? 1.f : -1.f, (i & 2) ? 1.f : -1.f, (i & 4) ? 1.f : -1.f);
    c.push_back (center + axes * s.cwiseProduct (half_extents));
  }
  return c;
}

pcl::GripperModel::GripperModel () : GripperModel (velvetFingers ()) {}

pcl::GripperModel::GripperModel (const std::string& name, const Eigen::Vector3f& palm_center,
                                 const Eigen::Vector3f& palm_size, float finger_base_offset,
                                 float finger_length, float finger_width, float finger_thickness,
                                 float opening_max) :
  name_ (name),
  palm_center_ (palm_center), palm_size_ (palm_size), finger_base_offset_ (finger_base_offset),
  finger_length_ (finger_length), finger_width_ (finger_width), finger_thickness_ (finger_thickness),
  opening_max_ (opening_max)
{
}

pcl::GripperModel
pcl::GripperModel::velvetFingers ()
{
  GripperModel g ("velvet_fingers", {0.f, 0.f, -0.04f}, {0.09f, 0.09f, 0.08f}, 0.035f, 0.11f, 0.04f, 0.025f,
                  1.0f);
  g.tcp_ = Eigen::Translation3f (0.f, 0.f, 0.055f) * Eigen::Isometry3f::Identity ();
  return g;
}

pcl::GripperModel
pcl::GripperModel::parallelJaw ()
{
  // See the header: b = δ = half of one jaw's 42.5 mm travel, L = √(δ² + pad length²),
  // t = 2·(δ + pad thickness / 2), q_open = 2·asin(δ / L).
  const float delta = 0.02125f;
  const float pad_length = 0.04f;
  const float pad_thickness = 0.008f;
  const float length = std::sqrt (delta * delta + pad_length * pad_length);
  GripperModel g ("parallel_jaw", {0.f, 0.f, -0.055f}, {0.075f, 0.15f, 0.11f}, delta, length, 0.025f,
                  2.f * (delta + 0.5f * pad_thickness), 2.f * std::asin (delta / length));
  g.kinematics_ = Kinematics::PARALLEL_JAW;
  g.tcp_ = Eigen::Translation3f (0.f, 0.f, 0.5f * pad_length) * Eigen::Isometry3f::Identity ();
  return g;
}

const char*
pcl::GripperModel::kinematicsName (Kinematics kinematics)
{
  return kinematics == Kinematics::PARALLEL_JAW ? "parallel_jaw" : "rotating_fingers";
}

Eigen::Isometry3f
pcl::GripperModel::getFlangePose () const
{
  if (has_flange_)
    return flange_;
  Eigen::Isometry3f f = Eigen::Isometry3f::Identity ();
  f.translation () = palm_center_ - Eigen::Vector3f (0.f, 0.f, 0.5f * palm_size_.z ());
  return f;
}

float
pcl::GripperModel::openingWidth (float q) const
{
  // ≥ 0: at q = 0 the tips meet on the axis (rounding would give −1e-8).
  return std::max (0.f,
                   2.f * (finger_base_offset_ + finger_length_ * std::sin (q - getFingerParallelOpening ())));
}

bool
pcl::GripperModel::openingForWidth (float width, float& q) const
{
  // The width grows with q up to q0 + π/2 (fingers lateral); beyond it the smaller angle is meant.
  const float q_top = std::min (opening_max_, getFingerParallelOpening () + 0.5f * kPi);
  const float w0 = openingWidth (0.f), w1 = openingWidth (q_top);
  if (!std::isfinite (width) || width < w0 - 1e-7f || width > w1 + 1e-7f)
    return false;
  const float s = std::clamp ((0.5f * width - finger_base_offset_) / finger_length_, -1.f, 1.f);
  q = std::clamp (std::asin (s) + getFingerParallelOpening (), 0.f, q_top);
  return true;
}

std::vector<std::string>
pcl::GripperModel::presetNames ()
{
  return {"velvet_fingers", "parallel_jaw"};
}

bool
pcl::GripperModel::fromPreset (const std::string& name, GripperModel& gripper)
{
  if (name == "velvet_fingers")
    gripper = velvetFingers ();
  else if (name == "parallel_jaw")
    gripper = parallelJaw ();
  else
    return false;
  return true;
}

bool
pcl::GripperModel::loadPresetOrFile (const std::string& name_or_path)
{
  GripperModel g;
  if (fromPreset (name_or_path, g))
  {
    *this = g;
    return true;
  }
  std::string message;
  std::ifstream probe (name_or_path);
  if (!probe)
  {
    std::string names;
    for (const auto& n : presetNames ())
      names += (names.empty () ? "" : ", ") + n;
    message
      = "'" + name_or_path + "' is neither a gripper preset (" + names + ") nor a readable gripper JSON file";
  }
  else if (readGripperFile (name_or_path, g, message))
  {
    *this = g;
    return true;
  }
  return grasp_envelope::reportError ("pcl::GripperModel::loadPresetOrFile", message, &last_error_);
}

bool
pcl::GripperModel::isValid (std::string* error) const
{
  std::ostringstream r;
  if (!palm_center_.allFinite ())
    r << "palm center is not finite";
  else if (!(finitePositive (palm_size_.x ()) && finitePositive (palm_size_.y ())
             && finitePositive (palm_size_.z ())))
    r << "palm size must be positive and finite (" << palm_size_.transpose () << ")";
  else if (!finitePositive (finger_length_))
    r << "finger length must be positive and finite (" << finger_length_ << ")";
  else if (!finitePositive (finger_width_))
    r << "finger width must be positive and finite (" << finger_width_ << ")";
  else if (!finitePositive (finger_thickness_))
    r << "finger thickness must be positive and finite (" << finger_thickness_ << ")";
  else if (!(std::isfinite (finger_base_offset_) && finger_base_offset_ >= 0.f
             && finger_base_offset_ < finger_length_))
    r << "finger base offset b must satisfy 0 <= b < length (b " << finger_base_offset_ << ", length "
      << finger_length_ << ")";
  else if (!(std::isfinite (opening_max_) && opening_max_ > 0.f && opening_max_ <= kPi))
    r << "q_open must be in (0, pi] (" << opening_max_ << ")";
  else if (!(palm_size_.maxCoeff () <= kMaxSize && palm_center_.cwiseAbs ().maxCoeff () <= kMaxSize
             && std::max ({finger_length_, finger_width_, finger_thickness_}) <= kMaxSize))
    r << "a gripper dimension exceeds " << kMaxSize << " m (palm size " << palm_size_.transpose ()
      << ", palm center " << palm_center_.transpose () << ", finger " << finger_length_ << " x "
      << finger_width_ << " x " << finger_thickness_ << "): not a gripper in metres";
  else if (!rigidFinite (tcp_))
    r << "the tcp pose must be a rigid transform with a finite translation";
  else if (!rigidFinite (getFlangePose ()))
    r << "the flange pose must be a rigid transform with a finite translation";
  else if (flange_name_.empty ())
    r << "the flange name must not be empty";
  if (r.tellp () == 0)
    return true;
  if (error)
    *error = r.str ();
  return false;
}

float
pcl::GripperModel::getFingerParallelOpening () const
{
  return std::asin (std::clamp (finger_base_offset_ / finger_length_, 0.f, 1.f));
}

std::string
pcl::GripperModel::toJson (int indent) const
{
  nlohmann::ordered_json j;
  j["name"] = name_;
  j["palm"] = {{"center",
                {shortestDecimal (palm_center_.x ()), shortestDecimal (palm_center_.y ()),
                 shortestDecimal (palm_center_.z ())}},
               {"size",
                {shortestDecimal (palm_size_.x ()), shortestDecimal (palm_size_.y ()),
                 shortestDecimal (palm_size_.z ())}}};
  j["finger"] = {{"base", {0.0, shortestDecimal (finger_base_offset_), 0.0}},
                 {"length", shortestDecimal (finger_length_)},
                 {"width", shortestDecimal (finger_width_)},
                 {"thickness", shortestDecimal (finger_thickness_)}};
  j["q_open"] = shortestDecimal (opening_max_);
  j["kinematics"] = kinematicsName (kinematics_);
  j["tcp"] = poseJson (tcp_);
  if (has_flange_)
    j["flange"] = {{"name", flange_name_}, {"pose", poseJson (flange_)}};
  return j.dump (indent);
}

bool
pcl::grasp_envelope::detail::parseGripperJson (const std::string& text, GripperModel& gripper,
                                               std::string& message)
{
  nlohmann::json j;
  try
  {
    j = nlohmann::json::parse (text);
  }
  catch (const nlohmann::json::exception& e)
  {
    return setMessage (message, std::string ("gripper JSON does not parse: ") + e.what ());
  }
  auto number = [&] (const nlohmann::json& obj, const char* key, float& out, const char* where)
  {
    if (!obj.is_object () || !obj.contains (key) || !obj[key].is_number ())
      return setMessage (message,
                         std::string ("gripper JSON: missing or non-numeric \"") + where + key + "\"");
    out = obj[key].get<float> ();
    return true;
  };
  auto vec3 = [&] (const nlohmann::json& obj, const char* key, Eigen::Vector3f& out, const char* where)
  {
    if (!obj.is_object () || !obj.contains (key) || !obj[key].is_array () || obj[key].size () != 3)
      return setMessage (message,
                         std::string ("gripper JSON: \"") + where + key + "\" must be an array of 3 numbers");
    for (int i = 0; i < 3; ++i)
    {
      if (!obj[key][i].is_number ())
        return setMessage (message, std::string ("gripper JSON: \"") + where + key
                                      + "\" must be an array of 3 numbers");
      out[i] = obj[key][i].get<float> ();
    }
    return true;
  };
  if (!j.is_object ())
    return setMessage (message, "gripper JSON must be an object");
  const std::string name
    = (j.contains ("name") && j["name"].is_string ()) ? j["name"].get<std::string> () : "custom";
  if (!j.contains ("palm") || !j.contains ("finger"))
    return setMessage (message, "gripper JSON needs \"palm\" and \"finger\" objects");
  Eigen::Vector3f palm_center, palm_size, base;
  float length, width, thickness, q_open;
  if (!vec3 (j["palm"], "center", palm_center, "palm.") || !vec3 (j["palm"], "size", palm_size, "palm.")
      || !vec3 (j["finger"], "base", base, "finger.") || !number (j["finger"], "length", length, "finger.")
      || !number (j["finger"], "width", width, "finger.")
      || !number (j["finger"], "thickness", thickness, "finger.") || !number (j, "q_open", q_open, ""))
    return false;
  if (base.x () != 0.f || base.z () != 0.f)
    return setMessage (message,
                       "gripper JSON: finger.base must be [0, b, 0] (fingers mounted on the y axis)");
  GripperModel g (name, palm_center, palm_size, base.y (), length, width, thickness, q_open);
  if (j.contains ("kinematics"))
  {
    const auto& k = j["kinematics"];
    if (k == "rotating_fingers")
      g.setKinematics (GripperModel::Kinematics::ROTATING_FINGERS);
    else if (k == "parallel_jaw")
      g.setKinematics (GripperModel::Kinematics::PARALLEL_JAW);
    else
      return setMessage (message,
                         "gripper JSON: \"kinematics\" must be \"rotating_fingers\" or \"parallel_jaw\"");
  }
  if (j.contains ("tcp"))
  {
    Eigen::Isometry3f tcp;
    if (!poseFromJson (j["tcp"], tcp))
      return setMessage (message, "gripper JSON: \"tcp\" must be a pose [x, y, z, qx, qy, qz, qw] (finite, "
                                  "unit quaternion)");
    g.setTcpPose (tcp);
  }
  if (j.contains ("flange"))
  {
    const auto& f = j["flange"];
    Eigen::Isometry3f pose;
    if (!f.is_object () || !f.contains ("name") || !f["name"].is_string () || !f.contains ("pose")
        || !poseFromJson (f["pose"], pose))
      return setMessage (message, "gripper JSON: \"flange\" must be {\"name\": string, \"pose\": [x, y, z, "
                                  "qx, qy, qz, qw]}");
    g.setFlange (f["name"].get<std::string> (), pose);
  }
  std::string reason;
  if (!g.isValid (&reason))
    return setMessage (message, "gripper JSON: " + reason);
  gripper = g;
  return true;
}

bool
pcl::GripperModel::fromJson (const std::string& text)
{
  std::string message;
  GripperModel g;
  if (!grasp_envelope::detail::parseGripperJson (text, g, message))
    return grasp_envelope::reportError ("pcl::GripperModel::fromJson", message, &last_error_);
  *this = g;
  return true;
}

bool
pcl::GripperModel::save (const std::string& path, std::string* error) const
{
  std::ofstream out (path);
  if (out)
    out << toJson (2) << "\n";
  if (!out)
    return grasp_envelope::reportError ("pcl::GripperModel::save", "cannot write " + path, error);
  return true;
}

bool
pcl::GripperModel::load (const std::string& path)
{
  std::string message;
  GripperModel g;
  if (!readGripperFile (path, g, message))
    return grasp_envelope::reportError ("pcl::GripperModel::load", message, &last_error_);
  *this = g;
  return true;
}

std::string
pcl::GripperModel::signature () const
{
  char buf[512];
  std::snprintf (buf, sizeof (buf),
                 "palm_center=%.9g,%.9g,%.9g;palm_size=%.9g,%.9g,%.9g;finger_b=%.9g;"
                 "finger_L=%.9g;finger_w=%.9g;finger_t=%.9g;q_open=%.9g",
                 palm_center_.x (), palm_center_.y (), palm_center_.z (), palm_size_.x (), palm_size_.y (),
                 palm_size_.z (), finger_base_offset_, finger_length_, finger_width_, finger_thickness_,
                 opening_max_);
  return buf;
}

std::uint64_t
pcl::GripperModel::parameterHash () const
{
  std::uint64_t h = 1469598103934665603ull;
  for (const char c : signature ())
  {
    h ^= static_cast<unsigned char> (c);
    h *= 1099511628211ull;
  }
  return h;
}

pcl::OrientedBox
pcl::GripperModel::palmBox () const
{
  OrientedBox b;
  b.center = palm_center_;
  b.half_extents = 0.5f * palm_size_;
  return b;
}

pcl::OrientedBox
pcl::GripperModel::fingerBox (int side, float q) const
{
  const float s = side >= 0 ? 1.f : -1.f;
  const float phi = q - getFingerParallelOpening ();
  const Eigen::Vector3f u (0.f, s * std::sin (phi), std::cos (phi));
  const Eigen::Vector3f x = Eigen::Vector3f::UnitX ();
  OrientedBox b;
  b.axes.col (0) = x;
  b.axes.col (1) = u;
  b.axes.col (2) = x.cross (u);
  b.center = Eigen::Vector3f (0.f, s * finger_base_offset_, 0.f) + 0.5f * finger_length_ * u;
  b.half_extents = Eigen::Vector3f (0.5f * finger_width_, 0.5f * finger_length_, 0.5f * finger_thickness_);
  return b;
}

std::size_t
pcl::GripperModel::fingerCoverIntervals (const Eigen::Vector3f& p, float margin,
                                         std::vector<OpeningInterval>& intervals) const
{
  intervals.clear ();
  // A negative margin shrinks the box; a box shrunk to nothing covers nothing.
  if (!std::isfinite (margin) || -margin >= maxContactInset ())
    return 0;
  if (!p.allFinite () || std::abs (p.x ()) > 0.5f * finger_width_ + margin)
    return 0;
  const float q0 = getFingerParallelOpening ();
  const double along_lo = -margin, along_hi = finger_length_ + margin;
  const double across = 0.5 * finger_thickness_ + margin;
  const double two_pi = 2.0 * kPi;
  for (const int side : {1, -1})
  {
    // Mirroring y maps the −y finger onto the +y finger at the same opening.
    const double vy = side * p.y () - finger_base_offset_;
    const double vz = p.z ();
    const double rho = std::sqrt (vy * vy + vz * vz);
    // In the finger's rotation plane (y, z) the point is v = ρ (sin β, cos β); at finger angle
    // φ = q − q0 its coordinates along u and across it are ρ cos(β − φ) and ρ sin(β − φ).
    // The set of Δ = β − φ where the point is inside the rectangle [along_lo, along_hi] ×
    // [−across, across] follows from the circle's crossings of the four edges.
    std::vector<std::pair<double, double>> delta_set;
    if (rho < 1e-9)
    {
      if (along_lo <= 0.0)
        delta_set.emplace_back (-kPi, kPi); // the base itself is inside at every angle
    }
    else
    {
      std::vector<double> cuts = {-kPi, kPi};
      for (const double c : {along_lo, along_hi})
        if (std::abs (c) <= rho)
        {
          const double a = std::acos (c / rho);
          cuts.push_back (a);
          cuts.push_back (-a);
        }
      if (across <= rho)
      {
        const double a = std::asin (across / rho);
        for (const double v : {a, -a, kPi - a, -kPi + a})
          cuts.push_back (v);
      }
      std::sort (cuts.begin (), cuts.end ());
      for (std::size_t i = 0; i + 1 < cuts.size (); ++i)
      {
        if (cuts[i + 1] - cuts[i] <= 0.0)
          continue;
        const double mid = 0.5 * (cuts[i] + cuts[i + 1]);
        const double a = rho * std::cos (mid), c = rho * std::sin (mid);
        if (a >= along_lo && a <= along_hi && std::abs (c) <= across)
        {
          if (!delta_set.empty () && delta_set.back ().second >= cuts[i])
            delta_set.back ().second = cuts[i + 1];
          else
            delta_set.emplace_back (cuts[i], cuts[i + 1]);
        }
      }
    }
    const double beta = std::atan2 (vy, vz);
    for (const auto& d : delta_set)
    {
      // q = β − Δ + q0, modulo 2π.
      const double qlo = beta - d.second + q0, qhi = beta - d.first + q0;
      for (int k = -2; k <= 2; ++k)
      {
        const double lo = std::max (qlo + k * two_pi, 0.0);
        const double hi = std::min (qhi + k * two_pi, static_cast<double> (opening_max_));
        if (lo <= hi)
          intervals.push_back ({static_cast<float> (lo), static_cast<float> (hi)});
      }
    }
  }
  mergeIntervals (intervals);
  return intervals.size ();
}

bool
pcl::GripperModel::fingerCoverHull (const Eigen::Vector3f& p, float margin, OpeningInterval& hull) const
{
  thread_local std::vector<OpeningInterval> tmp;
  if (fingerCoverIntervals (p, margin, tmp) == 0)
    return false;
  hull.lo = tmp.front ().lo;
  hull.hi = tmp.back ().hi;
  return true;
}

// The finger at angle φ = q − q0 covers a point at distance ρ and angle β from its base (in the
// finger's y–z plane) when Δ = β − φ satisfies ρ cos Δ ∈ [A0, A1] and |ρ sin Δ| ≤ C: |Δ| in
// [acos(A1/ρ), acos(A0/ρ)] and, within it, |Δ| ≤ asin(C/ρ) or |Δ| ≥ π − asin(C/ρ). Each of the
// (up to two) ranges of |Δ| gives two ranges of q, clipped to [0, q_open] modulo 2π.
bool
pcl::GripperModel::fingerCoverHullBound (const Eigen::Vector3f& p, float margin, OpeningInterval& hull) const
{
  constexpr double kPiD = 3.14159265358979323846;
  if (!p.allFinite () || !(margin >= 0.f) || std::abs (p.x ()) > 0.5f * finger_width_ + margin)
    return false;
  const double A0 = -margin, A1 = finger_length_ + margin, C = 0.5 * finger_thickness_ + margin;
  const double q0 = getFingerParallelOpening (), q_open = opening_max_, two_pi = 2.0 * kPiD;
  double lo = std::numeric_limits<double>::infinity (), hi = -lo;
  const auto add = [&] (double q_a, double q_b)
  {
    for (int k = -1; k <= 1; ++k)
    {
      const double a = std::max (q_a + k * two_pi, 0.0), b = std::min (q_b + k * two_pi, q_open);
      if (a <= b)
      {
        lo = std::min (lo, a);
        hi = std::max (hi, b);
      }
    }
  };
  for (const int side : {1, -1})
  {
    const double vy = side * p.y () - finger_base_offset_, vz = p.z ();
    const double rho = std::sqrt (vy * vy + vz * vz);
    if (rho < 1e-9)
    {
      add (0.0, q_open); // at the base: covered at every opening (A0 ≤ 0 ≤ A1)
      continue;
    }
    if (A1 / rho < -1.0 || A0 / rho > 1.0)
      continue;
    const double d_min = A1 / rho >= 1.0 ? 0.0 : std::acos (A1 / rho);
    const double d_max = A0 / rho <= -1.0 ? kPiD : std::acos (A0 / rho);
    const double e = C / rho >= 1.0 ? 0.5 * kPiD : std::asin (C / rho);
    const double beta = std::atan2 (vy, vz);
    const double ranges[2][2] = {{d_min, std::min (d_max, e)}, {std::max (d_min, kPiD - e), d_max}};
    for (const auto& r : ranges)
      if (r[0] <= r[1])
      {
        add (beta - r[1] + q0, beta - r[0] + q0); // Δ ∈ [r0, r1]
        add (beta + r[0] + q0, beta + r[1] + q0); // Δ ∈ [−r1, −r0]
      }
  }
  if (!(lo <= hi))
    return false;
  hull.lo = static_cast<float> (std::max (0.0, lo - 1e-5));
  hull.hi = static_cast<float> (std::min (q_open, hi + 1e-5));
  return true;
}

Eigen::AlignedBox3f
pcl::GripperModel::boundingBox (float margin) const
{
  Eigen::AlignedBox3f box;
  for (const auto& c : palmBox ().corners ())
    box.extend (c);
  // Finger corners move on circles about the base; sampling q and growing by the largest
  // chord-to-arc gap (the sagitta) bounds the sweep.
  const int steps = 64;
  const float corner_radius
    = std::sqrt (finger_length_ * finger_length_ + 0.25f * finger_thickness_ * finger_thickness_);
  const float sagitta = corner_radius * (1.f - std::cos (0.5f * opening_max_ / steps));
  for (int side : {1, -1})
    for (int i = 0; i <= steps; ++i)
      for (const auto& c : fingerBox (side, opening_max_ * i / steps).corners ())
        box.extend (c);
  box.min ().array () -= margin + sagitta;
  box.max ().array () += margin + sagitta;
  return box;
}
