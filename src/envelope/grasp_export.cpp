#include <pcl_grasp_envelope/common/atomic_file.h>
#include <pcl_grasp_envelope/common/error.h>
#include <pcl_grasp_envelope/envelope/grasp_export.h>

#include <pcl/exceptions.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <numeric>
#include <sstream>

#include "json_number.h"

namespace
{

constexpr double kTwoPi = 2.0 * M_PI;

using pcl::grasp_envelope::detail::shortestDecimal;

// The shortest decimal that reads back as the same float, "-0" written as "0".
std::string
yamlNumber (float v)
{
  if (v == 0.f)
    return "0";
  char buf[32];
  for (int digits = 6; digits <= 9; ++digits)
  {
    std::snprintf (buf, sizeof (buf), "%.*g", digits, v);
    if (std::strtof (buf, nullptr) == v)
      break;
  }
  return buf;
}

// A rotation from its columns.
Eigen::Isometry3f
rotationFromColumns (const Eigen::Vector3f& x, const Eigen::Vector3f& y, const Eigen::Vector3f& z)
{
  Eigen::Isometry3f t = Eigen::Isometry3f::Identity ();
  t.linear ().col (0) = x;
  t.linear ().col (1) = y;
  t.linear ().col (2) = z;
  return t;
}

// Angular width of the box along axis 1 ((extent − 1) steps; 2π for a whole ring) and its first angle.
double
angularWidth (const pcl::GraspEnvelope& e)
{
  const pcl::GraspEnvelopeAxis& axis = e.primitive.getAxis (1);
  if (axis.wrap && e.index_box.extent[1] >= axis.samples)
    return kTwoPi;
  return (e.index_box.extent[1] - 1) * static_cast<double> (axis.step ());
}

nlohmann::ordered_json
matrixJson (const Eigen::Isometry3f& t)
{
  nlohmann::ordered_json rows = nlohmann::ordered_json::array ();
  for (int r = 0; r < 4; ++r)
  {
    nlohmann::ordered_json row = nlohmann::ordered_json::array ();
    for (int c = 0; c < 4; ++c)
      row.push_back (shortestDecimal (t.matrix () (r, c)));
    rows.push_back (row);
  }
  return rows;
}

// Arrays of numbers on one line: "[\n  1.0,\n  2.0\n]" → "[1.0, 2.0]" (matrices stay readable).
std::string
collapseNumberArrays (const std::string& text)
{
  std::string out;
  out.reserve (text.size ());
  for (std::size_t i = 0; i < text.size (); ++i)
  {
    if (text[i] == '[')
    {
      const std::size_t end = text.find_first_of ("[]{}\"", i + 1);
      if (end != std::string::npos && text[end] == ']')
      {
        std::string inner;
        bool space = false;
        for (std::size_t k = i + 1; k < end; ++k)
        {
          const char c = text[k];
          if (c == ' ' || c == '\n')
            space = !inner.empty ();
          else
          {
            if (space && inner.back () == ',')
              inner += ' ';
            space = false;
            inner += c;
          }
        }
        out += "[" + inner + "]";
        i = end;
        continue;
      }
    }
    out += text[i];
  }
  return out;
}

} // namespace

Eigen::Isometry3f
pcl::TaskSpaceRegion::displacement (const Eigen::Matrix<float, 6, 1>& d)
{
  Eigen::Isometry3f t = Eigen::Isometry3f::Identity ();
  t.linear () = (Eigen::AngleAxisf (d[5], Eigen::Vector3f::UnitZ ())
                 * Eigen::AngleAxisf (d[4], Eigen::Vector3f::UnitY ())
                 * Eigen::AngleAxisf (d[3], Eigen::Vector3f::UnitX ()))
                  .toRotationMatrix ();
  t.translation () = d.head<3> ();
  return t;
}

bool
pcl::TaskSpaceRegion::inBounds (const Eigen::Matrix<float, 6, 1>& d, float tolerance) const
{
  for (int i = 0; i < 6; ++i)
    if (!(d[i] >= Bw[i][0] - tolerance && d[i] <= Bw[i][1] + tolerance))
      return false;
  return true;
}

Eigen::Isometry3f
pcl::TaskSpaceRegionChain::pose (const std::vector<Eigen::Matrix<float, 6, 1>>& d) const
{
  if (d.size () != regions.size ())
    throw pcl::BadArgumentException ("TaskSpaceRegionChain: " + std::to_string (d.size ())
                                       + " displacements for a chain of " + std::to_string (regions.size ()),
                                     __FILE__, "pose", __LINE__);
  Eigen::Isometry3f t = Eigen::Isometry3f::Identity ();
  for (std::size_t i = 0; i < regions.size (); ++i)
    t = t * regions[i].pose (d[i]);
  return t;
}

pcl::TaskSpaceRegionChain
pcl::taskSpaceRegionChain (const GraspEnvelope& e)
{
  TaskSpaceRegionChain chain;
  chain.envelope_rank = e.rank;
  chain.quality = e.quality;
  chain.q_min = e.q_min;
  chain.q_max = e.q_max;
  const auto& b = e.parameter_bounds;
  const double width = angularWidth (e);
  const double middle = static_cast<double> (b[1][0]) + 0.5 * width;
  TaskSpaceRegion turn, place;
  turn.T0_w
    = e.primitive.getPose () * Eigen::AngleAxisf (static_cast<float> (middle), Eigen::Vector3f::UnitZ ());
  turn.Bw[5] = {static_cast<float> (-0.5 * width), static_cast<float> (0.5 * width)};
  if (e.primitive.getType () == PrimitiveShape::CYLINDER)
  {
    // sample (d, α, h) = Rz(α) · Trans(d, 0, h) · E0, E0 the orientation at α = 0: z = −x̂, y = ŷ, x = ẑ
    place.Bw[0] = b[0];
    place.Bw[2] = b[2];
    place.Tw_e = rotationFromColumns (Eigen::Vector3f::UnitZ (), Eigen::Vector3f::UnitY (),
                                      -Eigen::Vector3f::UnitX ());
  }
  else
  {
    // sample (r, φ, θ) = Rz(φ) · Ry(θ) · Trans(0, 0, r) · Epole: z = −ẑ, y = ŷ, x = y × z = −x̂
    turn.Bw[4] = b[2];
    place.Bw[2] = b[0];
    place.Tw_e = rotationFromColumns (-Eigen::Vector3f::UnitX (), Eigen::Vector3f::UnitY (),
                                      -Eigen::Vector3f::UnitZ ());
  }
  chain.regions = {turn, place};
  return chain;
}

std::string
pcl::taskSpaceRegionsJson (const std::vector<GraspEnvelope>& envelopes, const GripperModel& gripper,
                           int indent)
{
  nlohmann::ordered_json j;
  j["format"] = "pcl_grasp_envelope_tsr/1";
  j["frame"] = "map";
  j["rotation"] = "T(d) = translation (x, y, z), rotation Rz(yaw) * Ry(pitch) * Rx(roll)";
  j["composition"]
    = "pose = prod_i T0_w[i] * T(d_i) * Tw_e[i], d_i within Bw[i]; the first T0_w in the map frame";
  j["end_effector"] = "gripper";
  j["gripper"] = gripper.getName ();
  j["tcp_in_gripper"] = matrixJson (gripper.getTcpPose ());
  j["flange"] = {{"name", gripper.getFlangeName ()}, {"in_gripper", matrixJson (gripper.getFlangePose ())}};
  nlohmann::ordered_json chains = nlohmann::ordered_json::array ();
  for (const auto& e : envelopes)
  {
    const TaskSpaceRegionChain c = taskSpaceRegionChain (e);
    nlohmann::ordered_json jc;
    jc["envelope_rank"] = c.envelope_rank;
    jc["quality"] = c.quality;
    jc["primitive"] = e.primitive.getTypeName ();
    jc["opening"] = {{"q_min", shortestDecimal (c.q_min)},
                     {"q_max", shortestDecimal (c.q_max)},
                     {"width_min", shortestDecimal (gripper.openingWidth (c.q_min))},
                     {"width_max", shortestDecimal (gripper.openingWidth (c.q_max))}};
    nlohmann::ordered_json regions = nlohmann::ordered_json::array ();
    for (const auto& r : c.regions)
    {
      nlohmann::ordered_json bw = nlohmann::ordered_json::array ();
      for (const auto& row : r.Bw)
        bw.push_back ({shortestDecimal (row[0]), shortestDecimal (row[1])});
      regions.push_back ({{"T0_w", matrixJson (r.T0_w)}, {"Tw_e", matrixJson (r.Tw_e)}, {"Bw", bw}});
    }
    jc["tsrs"] = regions;
    chains.push_back (jc);
  }
  j["chains"] = chains;
  return (indent >= 0 ? collapseNumberArrays (j.dump (indent)) : j.dump (indent)) + "\n";
}

std::string
pcl::moveitGraspsYaml (const std::vector<GraspEnvelope>& envelopes, const GripperModel& gripper,
                       const MoveItGraspOptions& o)
{
  const bool jaw = gripper.getKinematics () == GripperModel::Kinematics::PARALLEL_JAW;
  const Eigen::Isometry3f flange = gripper.getFlangePose ();
  // gripper +z in the flange frame
  const Eigen::Vector3f approach = flange.linear ().transpose () * Eigen::Vector3f::UnitZ ();
  auto vec = [] (const Eigen::Vector3f& v)
  {
    return "{x: " + yamlNumber (v.x ()) + ", y: " + yamlNumber (v.y ()) + ", z: " + yamlNumber (v.z ()) + "}";
  };
  std::ostringstream y;
  y << "# MoveIt-style grasp list (moveit_msgs/Grasp fields) written by pcl_grasp_envelope\n";
  y << "# grasp_pose: the flange frame '" << gripper.getFlangeName () << "' in '" << o.frame_id
    << "'; postures: opening " << (jaw ? "jaw width, metres" : "angle, radians") << "\n";
  y << "format: pcl_grasp_envelope_moveit_grasps/1\n";
  y << "gripper: " << gripper.getName () << "\n";
  y << "end_effector_link: " << gripper.getFlangeName () << "\n";
  y << "opening_unit: " << (jaw ? "metre" : "radian") << "\n";
  y << "grasps:\n";
  if (envelopes.empty ())
    y << "  []\n";
  for (const auto& e : envelopes)
  {
    // members, most central first: grid-cell distance from the box centre (wrap-aware)
    const auto dims = e.primitive.getDimensions ();
    const auto centre = e.representativeIndex ();
    std::vector<std::size_t> order (e.memberCount ());
    std::iota (order.begin (), order.end (), 0);
    std::vector<int> dist (order.size ());
    for (std::size_t n = 0; n < order.size (); ++n)
    {
      const auto idx = e.memberIndex (n);
      int d = 0;
      for (int a = 0; a < 3; ++a)
      {
        int diff = std::abs (idx[a] - centre[a]);
        if (e.primitive.getAxis (a).wrap)
          diff = std::min (diff, dims[a] - diff);
        d += diff * diff;
      }
      dist[n] = d;
    }
    std::stable_sort (order.begin (), order.end (),
                      [&] (std::size_t a, std::size_t b) { return dist[a] < dist[b]; });
    if (o.max_per_envelope > 0 && order.size () > o.max_per_envelope)
      order.resize (o.max_per_envelope);
    const float open = jaw ? gripper.openingWidth (0.5f * (e.q_min + e.q_max)) : 0.5f * (e.q_min + e.q_max);
    const float closed = jaw ? gripper.openingWidth (0.f) : 0.f;
    for (const std::size_t n : order)
    {
      const Grasp g = e.grasp (n, gripper, o.standoff);
      Eigen::Quaternionf q (g.flange.linear ());
      q.normalize ();
      if (q.w () < 0.f)
        q.coeffs () = -q.coeffs ();
      const auto idx = g.index;
      y << "  - id: envelope" << e.rank << "_" << idx[0] << "_" << idx[1] << "_" << idx[2] << "\n";
      y << "    grasp_pose:\n      header: {frame_id: " << o.frame_id << "}\n      pose:\n";
      y << "        position: " << vec (g.flange.translation ()) << "\n";
      y << "        orientation: {x: " << yamlNumber (q.x ()) << ", y: " << yamlNumber (q.y ())
        << ", z: " << yamlNumber (q.z ()) << ", w: " << yamlNumber (q.w ()) << "}\n";
      y << "    grasp_quality: " << e.quality << "\n";
      y << "    pre_grasp_approach:\n      direction:\n        header: {frame_id: "
        << gripper.getFlangeName () << "}\n        vector: " << vec (approach) << "\n";
      y << "      desired_distance: " << yamlNumber (o.standoff)
        << "\n      min_distance: " << yamlNumber (o.min_approach) << "\n";
      y << "    post_grasp_retreat:\n      direction:\n        header: {frame_id: "
        << gripper.getFlangeName () << "}\n        vector: " << vec (-approach) << "\n";
      y << "      desired_distance: " << yamlNumber (o.retreat)
        << "\n      min_distance: " << yamlNumber (o.min_retreat) << "\n";
      y << "    pre_grasp_posture:\n      joint_names: [" << o.joint_name
        << "]\n      points:\n        - positions: [" << yamlNumber (open) << "]\n";
      y << "    grasp_posture:\n      joint_names: [" << o.joint_name
        << "]\n      points:\n        - positions: [" << yamlNumber (closed) << "]\n";
      y << "    max_contact_force: 0\n";
    }
  }
  return y.str ();
}

bool
pcl::saveGraspExport (const std::string& path, const std::string& text, std::string* error)
{
  // Through a temporary file: a failed write leaves an existing file as it was.
  std::string why;
  if (!grasp_envelope::writeFileAtomically (path, text, &why))
    return grasp_envelope::reportError ("pcl::saveGraspExport", "cannot write " + path + ": " + why, error);
  return true;
}
