// pcl_ge_gripper: validates a gripper (preset or JSON file), prints its description and renders
// it as an SVG figure drawn from the model itself (docs/gripper.md): the palm box, the fingers at
// three openings, the gripper frame, the tool-centre point and the flange frame.
#include <pcl_grasp_envelope/envelope/gripper_model.h>

#include <boost/program_options.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "common/program_options.h"

namespace po = boost::program_options;

namespace
{

const char* const kProgram = "pcl_ge_gripper";

// Figure layout: metres → pixels. The side view (y right, z up) shows the finger rotation plane,
// the front view (x right, z up) the finger width. Both views share the scale.
constexpr double kScale = 2000.0; // pixels per metre (1 mm = 2 px)
constexpr double kMargin = 40.0;  // pixels

struct View
{
  double origin_x = 0.0, origin_y = 0.0; // pixel position of the gripper origin
  int horizontal_axis = 1;               // 0: x, 1: y
  double px (const Eigen::Vector3f& p) const { return origin_x + kScale * p[horizontal_axis]; }
  double py (const Eigen::Vector3f& p) const { return origin_y - kScale * p.z (); }
};

std::string
num (double v)
{
  char buf[32];
  std::snprintf (buf, sizeof (buf), "%.3f", v);
  return buf;
}

std::string
mm (double metres)
{
  char buf[32];
  std::snprintf (buf, sizeof (buf), "%.1f", metres * 1000.0);
  return buf;
}

// A box's outline in a view: the convex hull of its corners projected (the boxes here have an
// axis along the view's normal, so the projection is a rectangle whose corners are 4 of the 8).
std::vector<Eigen::Vector3f>
outline (const pcl::OrientedBox& box, const View& view)
{
  // the box axis closest to the viewing direction is dropped
  const int normal_axis = view.horizontal_axis == 1 ? 0 : 1;
  int drop = 0;
  for (int a = 1; a < 3; ++a)
    if (std::abs (box.axes (normal_axis, a)) > std::abs (box.axes (normal_axis, drop)))
      drop = a;
  const int a1 = (drop + 1) % 3, a2 = (drop + 2) % 3;
  std::vector<Eigen::Vector3f> c;
  for (const auto& s :
       {Eigen::Vector2f (-1, -1), Eigen::Vector2f (1, -1), Eigen::Vector2f (1, 1), Eigen::Vector2f (-1, 1)})
    c.push_back (box.center + box.axes.col (a1) * (s.x () * box.half_extents[a1])
                 + box.axes.col (a2) * (s.y () * box.half_extents[a2]));
  return c;
}

std::string
polygon (const std::vector<Eigen::Vector3f>& corners, const View& view, const std::string& attributes)
{
  std::ostringstream s;
  s << "<polygon " << attributes << " points=\"";
  for (std::size_t i = 0; i < corners.size (); ++i)
    s << (i ? " " : "") << num (view.px (corners[i])) << "," << num (view.py (corners[i]));
  s << "\"/>\n";
  return s.str ();
}

std::string
arrow (const Eigen::Vector3f& from, const Eigen::Vector3f& to, const View& view, const std::string& cls,
       const std::string& color, const std::string& label)
{
  std::ostringstream s;
  s << "<line class=\"" << cls << "\" x1=\"" << num (view.px (from)) << "\" y1=\"" << num (view.py (from))
    << "\" x2=\"" << num (view.px (to)) << "\" y2=\"" << num (view.py (to)) << "\" stroke=\"" << color
    << "\" stroke-width=\"2\" marker-end=\"url(#arrow)\"/>\n";
  if (!label.empty ())
    s << "<text x=\"" << num (view.px (to) + 4) << "\" y=\"" << num (view.py (to) - 4) << "\" fill=\""
      << color << "\" font-size=\"12\">" << label << "</text>\n";
  return s.str ();
}

// A frame's two in-view axes (20 mm long) and a label.
std::string
frameGlyph (const Eigen::Isometry3f& f, const View& view, const std::string& cls, const std::string& name)
{
  const float len = 0.02f;
  const Eigen::Vector3f o = f.translation ();
  std::ostringstream s;
  s << "<g class=\"" << cls << "\" data-x=\"" << f.translation ().x () << "\" data-y=\""
    << f.translation ().y () << "\" data-z=\"" << f.translation ().z () << "\">\n";
  s << "<circle cx=\"" << num (view.px (o)) << "\" cy=\"" << num (view.py (o))
    << "\" r=\"4\" fill=\"none\" stroke=\"black\"/>\n";
  const char* colors[3] = {"#d62728", "#2ca02c", "#1f77b4"};
  const char* names[3] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a)
  {
    const Eigen::Vector3f tip = o + len * f.linear ().col (a);
    // an axis along the viewing direction shows as a dot, skip it
    if (std::hypot (view.px (tip) - view.px (o), view.py (tip) - view.py (o)) < 3.0)
      continue;
    s << arrow (o, tip, view, cls + "-axis", colors[a], names[a]);
  }
  s << "<text x=\"" << num (view.px (o) + 8) << "\" y=\"" << num (view.py (o) + 14) << "\" font-size=\"12\">"
    << name << "</text>\n</g>\n";
  return s.str ();
}

std::string
renderSvg (const pcl::GripperModel& g)
{
  const float q0 = g.getFingerParallelOpening ();
  const std::vector<float> openings = {0.f, q0, g.getOpeningMax ()};
  const Eigen::AlignedBox3f bounds = g.boundingBox ();
  Eigen::AlignedBox3f all = bounds;
  all.extend (g.getTcpPose ().translation ());
  all.extend (g.getFlangePose ().translation ());
  all.min ().array () -= 0.01f;
  all.max ().array () += 0.01f;
  const double side_w = kScale * (all.max ().y () - all.min ().y ());
  const double front_w = kScale * (all.max ().x () - all.min ().x ());
  const double height = kScale * (all.max ().z () - all.min ().z ());
  View side, front;
  side.horizontal_axis = 1;
  side.origin_x = kMargin - kScale * all.min ().y ();
  side.origin_y = kMargin + 30.0 + kScale * all.max ().z ();
  front.horizontal_axis = 0;
  front.origin_x = kMargin + side_w + 2.0 * kMargin - kScale * all.min ().x ();
  front.origin_y = side.origin_y;
  const double width = side_w + front_w + 4.0 * kMargin;
  const double total_h = height + 2.0 * kMargin + 30.0 + 90.0;

  std::ostringstream s;
  s << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << num (width) << "\" height=\"" << num (total_h)
    << "\" viewBox=\"0 0 " << num (width) << " " << num (total_h) << "\" data-gripper=\"" << g.getName ()
    << "\" data-scale=\"" << kScale << "\" data-side-origin=\"" << num (side.origin_x) << " "
    << num (side.origin_y) << "\" data-front-origin=\"" << num (front.origin_x) << " " << num (front.origin_y)
    << "\">\n";
  s << "<!-- Drawn by pcl_ge_gripper from the gripper model. Pixels = origin + " << kScale
    << " px/m * (side view: y right, z up; front view: x right, z up); data-* attributes give the model "
       "values in metres and radians. -->\n";
  s << "<defs><marker id=\"arrow\" markerWidth=\"8\" markerHeight=\"8\" refX=\"6\" refY=\"3\" "
       "orient=\"auto\">"
       "<path d=\"M0,0 L6,3 L0,6 z\" fill=\"context-stroke\"/></marker></defs>\n";
  s << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  s << "<text x=\"" << kMargin << "\" y=\"24\" font-size=\"16\" font-weight=\"bold\">" << g.getName () << " ("
    << pcl::GripperModel::kinematicsName (g.getKinematics ()) << ")</text>\n";
  s << "<text x=\"" << num (side.origin_x - 60) << "\" y=\"" << num (kMargin + 20)
    << "\" font-size=\"13\">side view: y → , z ↑ (closing plane)</text>\n";
  s << "<text x=\"" << num (front.origin_x - 60) << "\" y=\"" << num (kMargin + 20)
    << "\" font-size=\"13\">front view: x → , z ↑</text>\n";

  const char* finger_colors[3] = {"#9467bd", "#ff7f0e", "#8c564b"};
  const char* opening_names[3] = {"closed", "parallel", "open"};
  for (const View* view : {&side, &front})
  {
    const std::string v = view == &side ? "side" : "front";
    s << polygon (outline (g.palmBox (), *view), *view,
                  "class=\"palm\" data-view=\"" + v
                    + "\" fill=\"#c7c7c7\" stroke=\"black\" stroke-width=\"1.5\"");
    for (std::size_t i = 0; i < openings.size (); ++i)
    {
      if (view == &front && i != 1)
        continue; // the front view shows the fingers once (their width does not depend on q)
      for (const int sd : {1, -1})
      {
        std::ostringstream attr;
        attr << "class=\"finger\" data-view=\"" << v << "\" data-q=\"" << openings[i] << "\" data-side=\""
             << sd << "\" fill=\"" << finger_colors[i] << "\" fill-opacity=\"0.25\" stroke=\""
             << finger_colors[i] << "\" stroke-width=\"1.5\"";
        s << polygon (outline (g.fingerBox (sd, openings[i]), *view), *view, attr.str ());
      }
    }
    s << frameGlyph (Eigen::Isometry3f::Identity (), *view, "gripper-frame", "gripper frame");
    s << frameGlyph (g.getTcpPose (), *view, "tcp", "TCP");
    s << frameGlyph (g.getFlangePose (), *view, "flange", g.getFlangeName ());
  }
  // legend and dimensions
  double y = total_h - 80.0;
  for (std::size_t i = 0; i < openings.size (); ++i, y += 16.0)
    s << "<text x=\"" << kMargin << "\" y=\"" << num (y) << "\" font-size=\"12\" fill=\"" << finger_colors[i]
      << "\">fingers " << opening_names[i] << ": q = " << num (openings[i]) << " rad, width "
      << mm (g.openingWidth (openings[i])) << " mm</text>\n";
  s << "<text x=\"" << kMargin << "\" y=\"" << num (y) << "\" font-size=\"12\">palm "
    << mm (g.getPalmSize ().x ()) << " × " << mm (g.getPalmSize ().y ()) << " × "
    << mm (g.getPalmSize ().z ()) << " mm; finger L " << mm (g.getFingerLength ()) << ", w "
    << mm (g.getFingerWidth ()) << ", t " << mm (g.getFingerThickness ()) << ", b "
    << mm (g.getFingerBaseOffset ()) << " mm; 1 mm = " << kScale / 1000.0 << " px</text>\n";
  s << "</svg>\n";
  return s.str ();
}

void
printPose (std::ostream& out, const char* what, const Eigen::Isometry3f& t)
{
  const Eigen::Quaternionf q (t.linear ());
  out << what << " [" << t.translation ().x () << ", " << t.translation ().y () << ", "
      << t.translation ().z () << "] m, quaternion (x y z w) [" << q.x () << ", " << q.y () << ", " << q.z ()
      << ", " << q.w () << "]\n";
}

} // namespace

int
main (int argc, char** argv)
{
  std::string gripper_path, preset, svg_path, json_path;
  bool list = false;
  po::options_description opts (
    "pcl_ge_gripper: validate a gripper, print its description, draw it\n"
    "usage: pcl_ge_gripper (--gripper FILE | --preset NAME) [--svg OUT.svg] [--json OUT.json]\nOptions");
  opts.add_options () ("help,h", "this help") ("gripper", po::value (&gripper_path),
                                               "gripper JSON file to check") (
    "preset", po::value (&preset), "a preset instead (velvet_fingers, parallel_jaw)") (
    "svg", po::value (&svg_path), "write the figure (SVG) here") (
    "json", po::value (&json_path),
    "write the gripper JSON (defaults filled in; the flange only when set) here") (
    "list-presets", po::bool_switch (&list), "print the preset names and exit");
  po::variables_map vm;
  if (!pcl::grasp_envelope::apps::parseCommandLine (kProgram, argc, argv, opts, vm))
    return pcl::grasp_envelope::apps::kUsageError;
  if (vm.count ("help"))
  {
    std::cout << opts << "\n";
    return 0;
  }
  if (list)
  {
    for (const auto& n : pcl::GripperModel::presetNames ())
      std::cout << n << "\n";
    return 0;
  }
  if (gripper_path.empty () == preset.empty ())
  {
    std::cerr << kProgram << ": give exactly one of --gripper FILE and --preset NAME (see --help)\n";
    return pcl::grasp_envelope::apps::kUsageError;
  }
  pcl::grasp_envelope::apps::OptionChecks check (kProgram);
  if (!gripper_path.empty ())
  {
    check.existingFile ("gripper", gripper_path);
    for (const auto& out :
         {std::make_pair (std::string ("svg"), svg_path), std::make_pair (std::string ("json"), json_path)})
      if (!out.second.empty ())
        check.outputDiffers (out.first, out.second, {{"gripper", gripper_path}});
  }
  if (!check.ok ())
    return check.fail ();

  pcl::GripperModel g;
  if (!preset.empty ())
  {
    if (!pcl::GripperModel::fromPreset (preset, g))
    {
      std::string names;
      for (const auto& n : pcl::GripperModel::presetNames ())
        names += (names.empty () ? "" : ", ") + n;
      std::cerr << kProgram << ": --preset: no preset called '" << preset << "' (presets: " << names << ")\n";
      return pcl::grasp_envelope::apps::kUsageError;
    }
  }
  else if (!g.load (gripper_path))
  {
    std::cerr << kProgram << ": invalid gripper: " << g.getLastError () << "\n";
    return 1;
  }
  std::string why;
  if (!g.isValid (&why))
  {
    std::cerr << kProgram << ": invalid gripper: " << why << "\n";
    return 1;
  }

  std::cout << "gripper '" << g.getName () << "' is valid ("
            << pcl::GripperModel::kinematicsName (g.getKinematics ()) << ")\n";
  std::cout << "palm: centre [" << g.getPalmCenter ().transpose () << "] m, size ["
            << g.getPalmSize ().transpose () << "] m\n";
  std::cout << "fingers: base b " << g.getFingerBaseOffset () << " m, length " << g.getFingerLength ()
            << " m, width " << g.getFingerWidth () << " m, thickness " << g.getFingerThickness () << " m\n";
  std::cout << "openings: q in [0, " << g.getOpeningMax ()
            << "] rad, parallel at q0 = " << g.getFingerParallelOpening () << " rad; width "
            << g.openingWidth (0.f) << " / " << g.openingWidth (g.getFingerParallelOpening ()) << " / "
            << g.openingWidth (g.getOpeningMax ()) << " m (closed / parallel / open)\n";
  printPose (std::cout, "TCP (gripper frame):", g.getTcpPose ());
  printPose (std::cout, ("flange '" + g.getFlangeName () + "' (gripper frame):").c_str (),
             g.getFlangePose ());

  if (!svg_path.empty ())
  {
    std::ofstream f (svg_path);
    if (!(f << renderSvg (g)))
    {
      std::cerr << kProgram << ": cannot write " << svg_path << "\n";
      return 1;
    }
    std::cout << "figure written to " << svg_path << "\n";
  }
  if (!json_path.empty () && !g.save (json_path, &why))
  {
    std::cerr << kProgram << ": " << why << "\n";
    return 1;
  }
  return 0;
}
