#include <pcl_grasp_envelope/common/atomic_file.h>
#include <pcl_grasp_envelope/common/error.h>
#include <pcl_grasp_envelope/common/pose_utils.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_set.h>

#include <pcl/exceptions.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "gripper_json.h"
#include "json_number.h"

namespace
{

using ojson = nlohmann::ordered_json;
using json = nlohmann::json;
using Index = pcl::GraspEnvelopePrimitive::Index;

using pcl::grasp_envelope::detail::shortestDecimal;

ojson
vec (const Eigen::Vector3f& v)
{
  return ojson::array ({shortestDecimal (v.x ()), shortestDecimal (v.y ()), shortestDecimal (v.z ())});
}

ojson
pose (const Eigen::Isometry3f& p)
{
  ojson a = ojson::array ();
  for (float x : pcl::poseToVector (p))
    a.push_back (shortestDecimal (x));
  return a;
}

ojson
index (const Index& i)
{
  return ojson::array ({i[0], i[1], i[2]});
}

ojson
constraintJson (const pcl::CartesianConstraint& c)
{
  using T = pcl::CartesianConstraint::Type;
  ojson j;
  j["type"] = pcl::CartesianConstraint::typeName (c.type);
  j["applies_to"] = c.type == T::APPROACH_CONE ? "approach_axis" : "position";
  switch (c.type)
  {
  case T::PLANE:
    j["normal"] = vec (c.direction);
    j["offset"] = shortestDecimal (c.upper);
    break;
  case T::DISTANCE_TO_AXIS:
    j["point"] = vec (c.point);
    j["direction"] = vec (c.direction);
    j["min"] = shortestDecimal (c.lower);
    j["max"] = shortestDecimal (c.upper);
    break;
  case T::DISTANCE_TO_POINT:
    j["point"] = vec (c.point);
    j["min"] = shortestDecimal (c.lower);
    j["max"] = shortestDecimal (c.upper);
    break;
  case T::POLAR_ANGLE:
    j["point"] = vec (c.point);
    j["axis"] = vec (c.direction);
    j["min"] = shortestDecimal (c.lower);
    j["max"] = shortestDecimal (c.upper);
    break;
  case T::ANGULAR_SECTOR:
    j["point"] = vec (c.point);
    j["axis"] = vec (c.direction);
    j["reference"] = vec (c.reference);
    j["min"] = shortestDecimal (c.lower);
    j["max"] = shortestDecimal (c.upper);
    break;
  case T::APPROACH_CONE:
    j["axis"] = vec (c.direction);
    j["half_angle"] = shortestDecimal (c.upper);
    break;
  }
  return j;
}

// ------------------------------------------------------------------------------- reading

// Field readers: each returns false and sets the message, naming the field by its path.
class Reader
{
public:
  std::string message;

  bool fail (const std::string& m)
  {
    message = m;
    return false;
  }

  bool object (const json& parent, const char* key, const std::string& where, const json*& out)
  {
    if (!parent.is_object () || !parent.contains (key) || !parent[key].is_object ())
      return fail ("\"" + where + key + "\" is missing or not an object");
    out = &parent[key];
    return true;
  }

  bool array (const json& parent, const char* key, const std::string& where, const json*& out)
  {
    if (!parent.is_object () || !parent.contains (key) || !parent[key].is_array ())
      return fail ("\"" + where + key + "\" is missing or not an array");
    out = &parent[key];
    return true;
  }

  bool number (const json& parent, const char* key, const std::string& where, double& out)
  {
    if (!parent.is_object () || !parent.contains (key) || !parent[key].is_number ())
      return fail ("\"" + where + key + "\" is missing or not a number");
    out = parent[key].get<double> ();
    if (!std::isfinite (out))
      return fail ("\"" + where + key + "\" is not finite");
    return true;
  }

  bool number (const json& parent, const char* key, const std::string& where, float& out)
  {
    double d;
    if (!number (parent, key, where, d))
      return false;
    out = static_cast<float> (d);
    return true;
  }

  bool integer (const json& parent, const char* key, const std::string& where, long long& out)
  {
    if (!parent.is_object () || !parent.contains (key) || !parent[key].is_number_integer ())
      return fail ("\"" + where + key + "\" is missing or not an integer");
    out = parent[key].get<long long> ();
    return true;
  }

  bool string (const json& parent, const char* key, const std::string& where, std::string& out)
  {
    if (!parent.is_object () || !parent.contains (key) || !parent[key].is_string ())
      return fail ("\"" + where + key + "\" is missing or not a string");
    out = parent[key].get<std::string> ();
    return true;
  }

  bool numbers (const json& parent, const char* key, const std::string& where, std::size_t n,
                std::vector<double>& out)
  {
    const json* a;
    if (!array (parent, key, where, a))
      return false;
    if (a->size () != n)
      return fail ("\"" + where + key + "\" must have " + std::to_string (n) + " numbers, not "
                   + std::to_string (a->size ()));
    out.clear ();
    for (const auto& x : *a)
    {
      if (!x.is_number () || !std::isfinite (x.get<double> ()))
        return fail ("\"" + where + key + "\" must hold finite numbers");
      out.push_back (x.get<double> ());
    }
    return true;
  }

  bool vector3 (const json& parent, const char* key, const std::string& where, Eigen::Vector3f& out)
  {
    std::vector<double> v;
    if (!numbers (parent, key, where, 3, v))
      return false;
    out = Eigen::Vector3f (static_cast<float> (v[0]), static_cast<float> (v[1]), static_cast<float> (v[2]));
    return true;
  }

  bool unit (const json& parent, const char* key, const std::string& where, Eigen::Vector3f& out)
  {
    if (!vector3 (parent, key, where, out))
      return false;
    const float norm = out.norm ();
    if (std::abs (norm - 1.f) > 1e-3f)
      return fail ("\"" + where + key + "\" must be a unit vector (norm " + std::to_string (norm) + ")");
    // Leave the written value alone when it is unit to float precision (exact round trips).
    if (std::abs (norm - 1.f) > 1e-6f)
      out /= norm;
    return true;
  }

  bool gridIndex (const json& parent, const char* key, const std::string& where, Index& out)
  {
    const json* a;
    if (!array (parent, key, where, a))
      return false;
    if (a->size () != 3)
      return fail ("\"" + where + key + "\" must have 3 integers");
    for (int i = 0; i < 3; ++i)
    {
      if (!(*a)[i].is_number_integer ())
        return fail ("\"" + where + key + "\" must have 3 integers");
      const long long v = (*a)[i].get<long long> ();
      if (v < 0 || v > (1 << 30))
        return fail ("\"" + where + key + "\" has an index out of range (" + std::to_string (v) + ")");
      out[i] = static_cast<int> (v);
    }
    return true;
  }

  bool rigidPose (const json& parent, const char* key, const std::string& where, Eigen::Isometry3f& out)
  {
    std::vector<double> v;
    if (!numbers (parent, key, where, 7, v))
      return false;
    std::array<float, 7> f;
    for (int i = 0; i < 7; ++i)
      f[i] = static_cast<float> (v[i]);
    std::string reason;
    if (!pcl::poseFromVector (f, out, &reason))
      return fail ("\"" + where + key + "\": " + reason);
    return true;
  }
};

bool
readConstraint (Reader& r, const json& j, const std::string& where, pcl::CartesianConstraint& c)
{
  using T = pcl::CartesianConstraint::Type;
  std::string type_name;
  if (!j.is_object ())
    return r.fail ("\"" + where + "\" is not an object");
  if (!r.string (j, "type", where, type_name))
    return false;
  if (!pcl::CartesianConstraint::typeFromName (type_name, c.type))
    return r.fail ("\"" + where + "type\" is unknown: \"" + type_name + "\"");
  switch (c.type)
  {
  case T::PLANE:
    return r.unit (j, "normal", where, c.direction) && r.number (j, "offset", where, c.upper);
  case T::DISTANCE_TO_AXIS:
    if (!r.vector3 (j, "point", where, c.point) || !r.unit (j, "direction", where, c.direction))
      return false;
    break;
  case T::DISTANCE_TO_POINT:
    if (!r.vector3 (j, "point", where, c.point))
      return false;
    break;
  case T::POLAR_ANGLE:
    if (!r.vector3 (j, "point", where, c.point) || !r.unit (j, "axis", where, c.direction))
      return false;
    break;
  case T::ANGULAR_SECTOR:
    if (!r.vector3 (j, "point", where, c.point) || !r.unit (j, "axis", where, c.direction)
        || !r.unit (j, "reference", where, c.reference))
      return false;
    break;
  case T::APPROACH_CONE:
    if (!r.unit (j, "axis", where, c.direction) || !r.number (j, "half_angle", where, c.upper))
      return false;
    if (c.upper < 0.f || c.upper > static_cast<float> (M_PI) + 1e-5f)
      return r.fail ("\"" + where + "half_angle\" must lie in [0, π]");
    return true;
  }
  if (!r.number (j, "min", where, c.lower) || !r.number (j, "max", where, c.upper))
    return false;
  if (c.lower > c.upper)
    return r.fail ("\"" + where + "\" has min > max");
  return true;
}

bool
readEnvelope (Reader& r, const json& j, const std::string& where,
              const pcl::GraspEnvelopePrimitive& primitive, float q_open, pcl::GraspEnvelope& e)
{
  if (!j.is_object ())
    return r.fail ("\"" + where + "\" is not an object");
  const auto dims = primitive.getDimensions ();
  const auto wrap = primitive.getWrap ();
  e.primitive = primitive;
  long long rank, quality;
  if (!r.integer (j, "rank", where, rank) || !r.integer (j, "quality", where, quality))
    return false;
  if (rank < 0 || quality < 0)
    return r.fail ("\"" + where + "rank\" and \"quality\" must be ≥ 0");
  e.rank = static_cast<int> (rank);
  e.quality = static_cast<std::size_t> (quality);

  // Index box: lo and hi, hi < lo meaning a crossing of a wrap border.
  const json* box_json;
  Index lo, hi;
  if (!r.object (j, "index_box", where, box_json) || !r.gridIndex (*box_json, "lo", where + "index_box.", lo)
      || !r.gridIndex (*box_json, "hi", where + "index_box.", hi))
    return false;
  for (int a = 0; a < 3; ++a)
  {
    const std::string axis = primitive.getAxis (a).name;
    if (lo[a] >= dims[a] || hi[a] >= dims[a])
      return r.fail ("\"" + where + "index_box\" lies outside the grid along '" + axis + "' ("
                     + std::to_string (dims[a]) + " samples)");
    if (hi[a] < lo[a] && !wrap[a])
      return r.fail ("\"" + where + "index_box\" has hi < lo along '" + axis + "', which does not wrap");
    e.index_box.lo[a] = lo[a];
    e.index_box.extent[a] = ((hi[a] - lo[a]) % dims[a] + dims[a]) % dims[a] + 1;
  }
  std::string reason;
  if (!e.index_box.isValid (dims, wrap, &reason))
    return r.fail ("\"" + where + "index_box\" is not a box of the grid: " + reason);
  if (e.quality > e.index_box.volume ())
    return r.fail ("\"" + where + "quality\" " + std::to_string (quality) + " exceeds the box volume "
                   + std::to_string (e.index_box.volume ()));

  // Bounds: must be those of the box.
  const json* bounds_json;
  if (!r.object (j, "bounds", where, bounds_json))
    return false;
  const auto expected = pcl::GraspEnvelope::parameterBounds (primitive, e.index_box);
  for (int a = 0; a < 3; ++a)
  {
    const std::string name = primitive.getAxis (a).name;
    std::vector<double> b;
    if (!r.numbers (*bounds_json, name.c_str (), where + "bounds.", 2, b))
      return false;
    for (int s = 0; s < 2; ++s)
      if (std::abs (b[s] - expected[a][s]) > 1e-5 * (1.0 + std::abs (expected[a][s])))
        return r.fail ("\"" + where + "bounds." + name + "\" [" + std::to_string (b[0]) + ", "
                       + std::to_string (b[1]) + "] does not match the index box (expected ["
                       + std::to_string (expected[a][0]) + ", " + std::to_string (expected[a][1]) + "])");
    e.parameter_bounds[a] = {static_cast<float> (b[0]), static_cast<float> (b[1])};
  }

  if (!r.number (j, "q_min", where, e.q_min) || !r.number (j, "q_max", where, e.q_max))
    return false;
  if (!(e.q_min < e.q_max))
    return r.fail ("\"" + where + "\" has q_min " + std::to_string (e.q_min) + " ≥ q_max "
                   + std::to_string (e.q_max));
  // Openings live in the gripper's [0, q_open] (a little slack for the decimal round trip).
  const float q_slack = 1e-5f * (1.f + q_open);
  if (e.q_min < -q_slack || e.q_max > q_open + q_slack)
    return r.fail ("\"" + where + "\" has [q_min, q_max] = [" + std::to_string (e.q_min) + ", "
                   + std::to_string (e.q_max)
                   + "] outside the gripper's openings [0, q_open = " + std::to_string (q_open) + "]");

  const json* constraints;
  if (!r.array (j, "constraints", where, constraints))
    return false;
  e.constraints.clear ();
  for (std::size_t n = 0; n < constraints->size (); ++n)
  {
    pcl::CartesianConstraint c;
    if (!readConstraint (r, (*constraints)[n], where + "constraints[" + std::to_string (n) + "].", c))
      return false;
    e.constraints.push_back (c);
  }

  const json* samples;
  if (!r.array (j, "samples", where, samples))
    return false;
  e.samples.clear ();
  if (!samples->empty () && samples->size () != e.quality)
    return r.fail ("\"" + where + "samples\" lists " + std::to_string (samples->size ())
                   + " samples, the quality is " + std::to_string (e.quality));
  std::set<Index> seen;
  for (std::size_t n = 0; n < samples->size (); ++n)
  {
    const std::string at = where + "samples[" + std::to_string (n) + "].";
    const json& s = (*samples)[n];
    pcl::GraspEnvelopeMember m;
    if (!s.is_object ())
      return r.fail ("\"" + at + "\" is not an object");
    if (!r.gridIndex (s, "index", at, m.index) || !r.rigidPose (s, "pose", at, m.pose)
        || !r.number (s, "q_min", at, m.q_min) || !r.number (s, "q_max", at, m.q_max))
      return false;
    if (!primitive.isInside (m.index) || !e.index_box.contains (m.index, dims))
      return r.fail ("\"" + at + "index\" is not inside the envelope's index box");
    if (!seen.insert (m.index).second)
      return r.fail ("\"" + at + "index\" is listed twice");
    const Eigen::Isometry3f expected_pose = primitive.sampleMapPose (m.index);
    const float position_error = (expected_pose.translation () - m.pose.translation ()).norm ();
    const float rotation_error
      = std::abs (Eigen::AngleAxisf (expected_pose.linear ().transpose () * m.pose.linear ()).angle ());
    if (position_error > 1e-4f || rotation_error > 1e-3f)
      return r.fail ("\"" + at + "pose\" is not the primitive's sample pose (off by "
                     + std::to_string (position_error) + " m, " + std::to_string (rotation_error) + " rad)");
    if (m.q_min < -q_slack || m.q_max > q_open + q_slack)
      return r.fail ("\"" + at + "\" has an opening interval outside the gripper's [0, q_open]");
    if (m.q_min > e.q_min || m.q_max < e.q_max)
      return r.fail ("\"" + at
                     + "\" has an opening interval that does not contain the envelope's [q_min, q_max]");
    e.samples.push_back (m);
  }
  return true;
}

} // namespace

std::string
pcl::GraspEnvelopeSet::toJson (int indent, bool include_samples) const
{
  ojson j;
  j["format"] = kFormat;
  j["frame"] = "map";
  ojson axes = ojson::array ();
  for (const auto& a : primitive.getAxes ())
    axes.push_back ({{"name", a.name},
                     {"min", shortestDecimal (a.min)},
                     {"max", shortestDecimal (a.max)},
                     {"samples", a.samples},
                     {"wrap", a.wrap}});
  j["primitive"]
    = {{"type", primitive.getTypeName ()}, {"pose", pose (primitive.getPose ())}, {"axes", axes}};
  j["gripper"] = ojson::parse (gripper.toJson (-1));
  j["map_resolution"] = shortestDecimal (map_resolution);
  ojson list = ojson::array ();
  const auto dims = primitive.getDimensions ();
  for (const GraspEnvelope& e : envelopes)
  {
    ojson o;
    o["rank"] = e.rank;
    o["quality"] = e.quality;
    o["index_box"] = {{"lo", index (e.index_box.lo)}, {"hi", index (e.index_box.hi (dims))}};
    ojson bounds;
    for (int a = 0; a < 3; ++a)
      bounds[primitive.getAxis (a).name]
        = {shortestDecimal (e.parameter_bounds[a][0]), shortestDecimal (e.parameter_bounds[a][1])};
    o["bounds"] = bounds;
    o["q_min"] = shortestDecimal (e.q_min);
    o["q_max"] = shortestDecimal (e.q_max);
    ojson constraints = ojson::array ();
    for (const auto& c : e.constraints)
      constraints.push_back (constraintJson (c));
    o["constraints"] = constraints;
    ojson samples = ojson::array ();
    if (include_samples)
      for (const auto& m : e.samples)
        samples.push_back ({{"index", index (m.index)},
                            {"pose", pose (m.pose)},
                            {"q_min", shortestDecimal (m.q_min)},
                            {"q_max", shortestDecimal (m.q_max)}});
    o["samples"] = samples;
    list.push_back (o);
  }
  j["envelopes"] = list;
  j["timing_ms"]
    = {{"collision", timing_ms.collision}, {"box_search", timing_ms.box_search}, {"total", timing_ms.total}};
  if (!no_envelope_reason.empty ())
    j["reason"] = no_envelope_reason;
  if (diagnosis.available)
  {
    const GraspEnvelopeDiagnosis& d = diagnosis;
    ojson dj;
    dj["samples"] = d.samples;
    dj["valid"] = d.valid;
    dj["removed"] = {{"no_target_contact", d.no_target_contact},
                     {"palm_occupied", d.palm_occupied},
                     {"palm_unknown", d.palm_unknown},
                     {"fingers_blocked", d.fingers_blocked},
                     {"fingers_blocked_by_unknown", d.fingers_blocked_by_unknown},
                     {"outside_cone", d.outside_cone}};
    if (d.approach_checked)
    {
      dj["removed"]["approach_blocked"] = d.approach_blocked;
      dj["removed"]["approach_blocked_by_unknown"] = d.approach_blocked_by_unknown;
    }
    dj["dominant_rule"] = d.dominantRule ();
    dj["unknown_policy"] = {{"palm", d.palm_unknown_occupied ? "occupied" : "free"},
                            {"fingers", d.fingers_unknown_occupied ? "occupied" : "free"}};
    dj["contact_inset"] = d.contact_inset;
    dj["unknown_cells"] = d.unknown_cells;
    ojson b;
    b["cells"] = d.blocking_unknown_cells;
    if (d.blocking_unknown_cells > 0 && !d.blocking_unknown_bounds.isEmpty ())
    {
      b["min"] = vec (d.blocking_unknown_bounds.min ());
      b["max"] = vec (d.blocking_unknown_bounds.max ());
      b["centroid"] = vec (d.blocking_unknown_centroid);
    }
    ojson centres = ojson::array ();
    for (const auto& c : d.blocking_unknown_centres)
      centres.push_back (vec (c));
    b["centres"] = centres;
    dj["blocking_unknown"] = b;
    j["diagnosis"] = dj;
  }
  if (next_view.available)
  {
    ojson v;
    v["frame"] = "map";
    v["found"] = next_view.found;
    if (next_view.found)
    {
      v["pose"] = pose (next_view.camera_to_map);
      v["distance"] = shortestDecimal (next_view.distance);
    }
    v["observed_cells"] = next_view.observed_cells;
    v["blocking_cells"] = next_view.blocking_cells;
    v["unknown_visibility"] = next_view.unknown_occludes ? "occludes" : "transparent";
    if (!next_view.reason.empty ())
      v["reason"] = next_view.reason;
    j["next_best_view"] = v;
  }
  return j.dump (indent);
}

namespace
{

// The optional "diagnosis" object: every key optional (absent: 0 / empty), present ones checked.
bool
readDiagnosis (Reader& r, const json& j, pcl::GraspEnvelopeDiagnosis& d)
{
  if (!j.is_object ())
    return r.fail ("\"diagnosis\" is not an object");
  d = pcl::GraspEnvelopeDiagnosis ();
  d.available = true;
  auto count = [&] (const json& parent, const char* key, const std::string& where, std::size_t& out)
  {
    if (!parent.contains (key))
      return true;
    long long v;
    if (!r.integer (parent, key, where, v))
      return false;
    if (v < 0)
      return r.fail ("\"" + where + key + "\" is negative");
    out = static_cast<std::size_t> (v);
    return true;
  };
  if (!count (j, "samples", "diagnosis.", d.samples) || !count (j, "valid", "diagnosis.", d.valid)
      || !count (j, "unknown_cells", "diagnosis.", d.unknown_cells))
    return false;
  if (j.contains ("removed"))
  {
    const json* rm;
    if (!r.object (j, "removed", "diagnosis.", rm))
      return false;
    const std::string w = "diagnosis.removed.";
    if (!count (*rm, "no_target_contact", w, d.no_target_contact)
        || !count (*rm, "palm_occupied", w, d.palm_occupied)
        || !count (*rm, "palm_unknown", w, d.palm_unknown)
        || !count (*rm, "fingers_blocked", w, d.fingers_blocked)
        || !count (*rm, "fingers_blocked_by_unknown", w, d.fingers_blocked_by_unknown)
        || !count (*rm, "outside_cone", w, d.outside_cone))
      return false;
    d.approach_checked = rm->contains ("approach_blocked");
    if (!count (*rm, "approach_blocked", w, d.approach_blocked)
        || !count (*rm, "approach_blocked_by_unknown", w, d.approach_blocked_by_unknown))
      return false;
  }
  if (j.contains ("unknown_policy"))
  {
    const json* up;
    if (!r.object (j, "unknown_policy", "diagnosis.", up))
      return false;
    for (const char* key : {"palm", "fingers"})
      if (up->contains (key))
      {
        std::string v;
        if (!r.string (*up, key, "diagnosis.unknown_policy.", v))
          return false;
        if (v != "occupied" && v != "free")
          return r.fail ("\"diagnosis.unknown_policy." + std::string (key) + "\" is \"" + v
                         + "\", expected \"occupied\" or \"free\"");
        (std::string (key) == "palm" ? d.palm_unknown_occupied : d.fingers_unknown_occupied)
          = v == "occupied";
      }
  }
  if (j.contains ("contact_inset"))
  {
    if (!r.number (j, "contact_inset", "diagnosis.", d.contact_inset))
      return false;
    if (!(d.contact_inset >= 0.f))
      return r.fail ("\"diagnosis.contact_inset\" must be ≥ 0 metres");
  }
  if (j.contains ("blocking_unknown"))
  {
    const json* b;
    if (!r.object (j, "blocking_unknown", "diagnosis.", b))
      return false;
    const std::string w = "diagnosis.blocking_unknown.";
    if (!count (*b, "cells", w, d.blocking_unknown_cells))
      return false;
    if (b->contains ("min") && b->contains ("max"))
    {
      Eigen::Vector3f lo, hi;
      if (!r.vector3 (*b, "min", w, lo) || !r.vector3 (*b, "max", w, hi))
        return false;
      d.blocking_unknown_bounds = Eigen::AlignedBox3f (lo, hi);
    }
    if (b->contains ("centroid") && !r.vector3 (*b, "centroid", w, d.blocking_unknown_centroid))
      return false;
    if (b->contains ("centres"))
    {
      const json* list;
      if (!r.array (*b, "centres", w, list))
        return false;
      for (std::size_t n = 0; n < list->size (); ++n)
      {
        const json& c = (*list)[n];
        if (!c.is_array () || c.size () != 3 || !c[0].is_number () || !c[1].is_number ()
            || !c[2].is_number ())
          return r.fail ("\"" + w + "centres[" + std::to_string (n) + "]\" is not 3 numbers");
        d.blocking_unknown_centres.emplace_back (c[0].get<float> (), c[1].get<float> (), c[2].get<float> ());
      }
    }
  }
  return true;
}

// The optional "next_best_view" object: "found" required, a rigid "pose" when found.
bool
readProposedView (Reader& r, const json& j, pcl::ProposedView& v)
{
  if (!j.is_object ())
    return r.fail ("\"next_best_view\" is not an object");
  v = pcl::ProposedView ();
  v.available = true;
  if (!j.contains ("found") || !j["found"].is_boolean ())
    return r.fail ("\"next_best_view.found\" must be true or false");
  v.found = j["found"].get<bool> ();
  if (v.found)
  {
    if (!r.rigidPose (j, "pose", "next_best_view.", v.camera_to_map)
        || !r.number (j, "distance", "next_best_view.", v.distance))
      return false;
  }
  for (const char* key : {"observed_cells", "blocking_cells"})
    if (j.contains (key))
    {
      long long n;
      if (!r.integer (j, key, "next_best_view.", n))
        return false;
      if (n < 0)
        return r.fail ("\"next_best_view." + std::string (key) + "\" is negative");
      (std::string (key) == "observed_cells" ? v.observed_cells : v.blocking_cells)
        = static_cast<std::size_t> (n);
    }
  if (j.contains ("unknown_visibility"))
  {
    std::string u;
    if (!r.string (j, "unknown_visibility", "next_best_view.", u))
      return false;
    if (u != "occludes" && u != "transparent")
      return r.fail ("\"next_best_view.unknown_visibility\" is \"" + u
                     + "\", expected \"occludes\" or \"transparent\"");
    v.unknown_occludes = u == "occludes";
  }
  if (j.contains ("reason") && !r.string (j, "reason", "next_best_view.", v.reason))
    return false;
  return true;
}

// Parses and validates a document into the fresh set \a set without logging; false with the
// reason (naming the field) in \a message.
bool
parseEnvelopeSet (const std::string& text, pcl::GraspEnvelopeSet& set, std::string& message)
{
  Reader r;
  auto failed = [&]
  {
    message = "envelope JSON: " + r.message;
    return false;
  };
  json j;
  try
  {
    j = json::parse (text);
  }
  catch (const json::exception& e)
  {
    r.message = std::string ("does not parse: ") + e.what ();
    return failed ();
  }
  if (!j.is_object ())
    return r.fail ("the document is not an object"), failed ();
  std::string format, frame;
  if (!r.string (j, "format", "", format))
    return failed ();
  if (format != pcl::GraspEnvelopeSet::kFormat)
    return r.fail ("\"format\" is \"" + format + "\", expected \"" + pcl::GraspEnvelopeSet::kFormat + "\""),
           failed ();
  if (!r.string (j, "frame", "", frame))
    return failed ();
  if (frame != "map")
    return r.fail ("\"frame\" is \"" + frame + "\", expected \"map\""), failed ();

  // Primitive.
  const json* prim;
  std::string type_name;
  if (!r.object (j, "primitive", "", prim) || !r.string (*prim, "type", "primitive.", type_name))
    return failed ();
  pcl::PrimitiveShape type;
  if (!pcl::parsePrimitiveShape (type_name, type))
    return r.fail ("\"primitive.type\" is \"" + type_name + "\", expected \"cylinder\" or \"sphere\""),
           failed ();
  set.primitive = pcl::GraspEnvelopePrimitive (type);
  const json* axes;
  if (!r.array (*prim, "axes", "primitive.", axes))
    return failed ();
  if (axes->size () != 3)
    return r.fail ("\"primitive.axes\" must list 3 axes"), failed ();
  for (int a = 0; a < 3; ++a)
  {
    const std::string at = "primitive.axes[" + std::to_string (a) + "].";
    const json& x = (*axes)[a];
    pcl::GraspEnvelopeAxis axis;
    long long samples;
    if (!r.string (x, "name", at, axis.name) || !r.number (x, "min", at, axis.min)
        || !r.number (x, "max", at, axis.max) || !r.integer (x, "samples", at, samples))
      return failed ();
    if (!x.contains ("wrap") || !x["wrap"].is_boolean ())
      return r.fail ("\"" + at + "wrap\" is missing or not a boolean"), failed ();
    axis.wrap = x["wrap"].get<bool> ();
    if (samples < 0 || samples > (1 << 24))
      return r.fail ("\"" + at + "samples\" is out of range (" + std::to_string (samples) + ")"), failed ();
    axis.samples = static_cast<int> (samples);
    std::string reason;
    if (!set.primitive.isValidAxis (a, axis, &reason))
      return r.fail ("\"" + at + "\": " + reason), failed ();
    set.primitive.setAxis (a, axis);
  }
  Eigen::Isometry3f primitive_pose;
  if (!r.rigidPose (*prim, "pose", "primitive.", primitive_pose))
    return failed ();
  set.primitive.setPose (primitive_pose);

  // Gripper.
  const json* gripper;
  if (!r.object (j, "gripper", "", gripper))
    return failed ();
  std::string reason;
  if (!pcl::grasp_envelope::detail::parseGripperJson (gripper->dump (), set.gripper, reason))
    return r.fail ("\"gripper\": " + reason), failed ();

  if (!r.number (j, "map_resolution", "", set.map_resolution))
    return failed ();
  if (set.map_resolution < 0.f)
    return r.fail ("\"map_resolution\" is negative"), failed ();
  if (!(set.map_resolution <= 1.f))
    return r.fail ("\"map_resolution\" " + std::to_string (set.map_resolution)
                   + " m is beyond 1 m (or not finite): not a collision-map cell"),
           failed ();

  const json* list;
  if (!r.array (j, "envelopes", "", list))
    return failed ();
  for (std::size_t n = 0; n < list->size (); ++n)
  {
    pcl::GraspEnvelope e;
    const std::string where = "envelopes[" + std::to_string (n) + "].";
    if (!readEnvelope (r, (*list)[n], where, set.primitive, set.gripper.getOpeningMax (), e))
      return failed ();
    if (e.rank != static_cast<int> (n))
      return r.fail ("\"" + where + "rank\" is " + std::to_string (e.rank) + ", expected "
                     + std::to_string (n) + " (envelopes are listed best first, ranked 0, 1, …)"),
             failed ();
    set.envelopes.push_back (std::move (e));
  }

  const json* timing;
  if (!r.object (j, "timing_ms", "", timing)
      || !r.number (*timing, "collision", "timing_ms.", set.timing_ms.collision)
      || !r.number (*timing, "box_search", "timing_ms.", set.timing_ms.box_search)
      || !r.number (*timing, "total", "timing_ms.", set.timing_ms.total))
    return failed ();
  if (set.timing_ms.collision < 0 || set.timing_ms.box_search < 0 || set.timing_ms.total < 0)
    return r.fail ("\"timing_ms\" has a negative time"), failed ();
  if (j.contains ("reason"))
  {
    if (!r.string (j, "reason", "", set.no_envelope_reason))
      return failed ();
  }
  if (j.contains ("diagnosis") && !readDiagnosis (r, j["diagnosis"], set.diagnosis))
    return failed ();
  if (j.contains ("next_best_view") && !readProposedView (r, j["next_best_view"], set.next_view))
    return failed ();
  return true;
}

} // namespace

bool
pcl::GraspEnvelopeSet::fromJson (const std::string& text)
{
  GraspEnvelopeSet set;
  std::string message;
  if (!parseEnvelopeSet (text, set, message))
    return grasp_envelope::reportError ("pcl::GraspEnvelopeSet::fromJson", message, &last_error_);
  *this = std::move (set);
  return true;
}

bool
pcl::GraspEnvelopeSet::save (const std::string& path, int indent, bool include_samples,
                             std::string* error) const
{
  // Through a temporary beside the file: a failed write (full disk) leaves the old file.
  std::string why;
  if (!grasp_envelope::writeFileAtomically (path, toJson (indent, include_samples) + "\n", &why))
    return grasp_envelope::reportError ("pcl::GraspEnvelopeSet::save", "cannot write " + path + ": " + why,
                                        error);
  return true;
}

bool
pcl::GraspEnvelopeSet::load (const std::string& path)
{
  if (std::filesystem::is_directory (path))
    return grasp_envelope::reportError ("pcl::GraspEnvelopeSet::load",
                                        path + " is a directory, not an envelope file", &last_error_);
  std::ifstream file (path);
  if (!file)
    return grasp_envelope::reportError ("pcl::GraspEnvelopeSet::load", "cannot read envelope file " + path,
                                        &last_error_);
  std::stringstream text;
  text << file.rdbuf ();
  GraspEnvelopeSet set;
  std::string message;
  if (!parseEnvelopeSet (text.str (), set, message))
    return grasp_envelope::reportError ("pcl::GraspEnvelopeSet::load", path + ": " + message, &last_error_);
  *this = std::move (set);
  return true;
}
