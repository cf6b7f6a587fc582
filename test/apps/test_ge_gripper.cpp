// pcl_ge_gripper as a process: validation and the SVG figure, whose shapes are parsed back and
// compared with the gripper geometry computed here from the documented model (docs/gripper.md,
// docs/architecture.md "Gripper solids"), not with the library's boxes.
#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>

#include "support/program_run.h"

namespace fs = std::filesystem;

namespace
{

const std::string kBin = std::string (PCL_GE_BINARY_DIR) + "/bin/";

fs::path
scratch ()
{
  return pcl_ge_test::processScratch ("ge_gripper");
}

using pcl_ge_test::ProgramRun;

// Runs pcl_ge_gripper with a 60 s limit.
ProgramRun
run (const std::string& args)
{
  return pcl_ge_test::runProgram ("ge_gripper", "pcl_ge_gripper", args, 60);
}

// The documented model: palm box; +y finger base (0, b, 0), direction u = (0, sin(q − q0),
// cos(q − q0)), q0 = asin(b / L), [0, L] along u, [−t/2, t/2] along n = x × u, [−w/2, w/2] along
// x; the −y finger mirrored.
struct Model
{
  Eigen::Vector3f palm_center, palm_size;
  float b, L, w, t, q_open;
  Eigen::Vector3f tcp, flange;
};

// Corners (y, z) of a finger in the side view.
std::vector<Eigen::Vector2f>
sideFinger (const Model& m, float q, int side)
{
  const float phi = q - std::asin (m.b / m.L);
  const Eigen::Vector2f u (side * std::sin (phi), std::cos (phi));
  const Eigen::Vector2f n (-u.y (), u.x ()); // x × u restricted to (y, z)
  const Eigen::Vector2f base (side * m.b, 0.f);
  std::vector<Eigen::Vector2f> c;
  for (const float a : {0.f, m.L})
    for (const float s : {-0.5f * m.t, 0.5f * m.t})
      c.push_back (base + a * u + s * n);
  return c;
}

std::vector<Eigen::Vector2f>
rectangle (float h0, float h1, float z0, float z1)
{
  return {{h0, z0}, {h1, z0}, {h1, z1}, {h0, z1}};
}

struct Figure
{
  double scale = 0.0;
  Eigen::Vector2d side_origin, front_origin;
  std::string text;
};

Figure
parseFigure (const std::string& text)
{
  Figure f;
  f.text = text;
  std::smatch m;
  EXPECT_TRUE (std::regex_search (text, m, std::regex ("data-scale=\"([0-9.eE+-]+)\"")));
  f.scale = std::stod (m[1]);
  EXPECT_TRUE (std::regex_search (text, m, std::regex ("data-side-origin=\"([0-9.-]+) ([0-9.-]+)\"")));
  f.side_origin = {std::stod (m[1]), std::stod (m[2])};
  EXPECT_TRUE (std::regex_search (text, m, std::regex ("data-front-origin=\"([0-9.-]+) ([0-9.-]+)\"")));
  f.front_origin = {std::stod (m[1]), std::stod (m[2])};
  return f;
}

// Polygons of a class in a view, as model coordinates (horizontal, z) in metres, keyed by their
// remaining data attributes.
std::multimap<std::string, std::vector<Eigen::Vector2f>>
polygons (const Figure& f, const std::string& cls, const std::string& view)
{
  std::multimap<std::string, std::vector<Eigen::Vector2f>> out;
  const std::regex poly ("<polygon class=\"" + cls + "\" data-view=\"" + view
                         + "\"([^>]*)points=\"([^\"]*)\"");
  const Eigen::Vector2d o = view == "side" ? f.side_origin : f.front_origin;
  for (auto it = std::sregex_iterator (f.text.begin (), f.text.end (), poly); it != std::sregex_iterator ();
       ++it)
  {
    std::string key;
    std::smatch a;
    const std::string attrs = (*it)[1];
    if (std::regex_search (attrs, a, std::regex ("data-q=\"([^\"]*)\" data-side=\"([^\"]*)\"")))
      key = std::string (a[1]) + "/" + std::string (a[2]);
    std::vector<Eigen::Vector2f> pts;
    std::istringstream s ((*it)[2]);
    std::string pair;
    while (s >> pair)
    {
      const auto comma = pair.find (',');
      const double px = std::stod (pair.substr (0, comma)), py = std::stod (pair.substr (comma + 1));
      pts.emplace_back (static_cast<float> ((px - o.x ()) / f.scale),
                        static_cast<float> ((o.y () - py) / f.scale));
    }
    out.emplace (key, pts);
  }
  return out;
}

// Every expected corner has a drawn corner within tol and vice versa (same count).
void
expectSameCorners (const std::vector<Eigen::Vector2f>& drawn, const std::vector<Eigen::Vector2f>& expected,
                   const std::string& what)
{
  ASSERT_EQ (drawn.size (), expected.size ()) << what;
  const float tol = 2e-6f; // drawn to 0.001 px at 2000 px/m: 5e-7 m, plus float rounding
  for (const auto& e : expected)
  {
    float best = 1e9f;
    for (const auto& d : drawn)
      best = std::min (best, (d - e).norm ());
    EXPECT_LT (best, tol) << what << ": corner (" << e.transpose () << ") not drawn";
  }
}

void
checkFigure (const Model& m, const std::string& svg)
{
  ASSERT_NE (svg.find ("<svg"), std::string::npos);
  ASSERT_NE (svg.find ("</svg>"), std::string::npos);
  const Figure f = parseFigure (svg);
  ASSERT_GT (f.scale, 0.0);
  // palm, both views
  const auto side_palm = polygons (f, "palm", "side");
  ASSERT_EQ (side_palm.size (), 1u);
  const Eigen::Vector3f lo = m.palm_center - 0.5f * m.palm_size, hi = m.palm_center + 0.5f * m.palm_size;
  expectSameCorners (side_palm.begin ()->second, rectangle (lo.y (), hi.y (), lo.z (), hi.z ()), "side palm");
  const auto front_palm = polygons (f, "palm", "front");
  ASSERT_EQ (front_palm.size (), 1u);
  expectSameCorners (front_palm.begin ()->second, rectangle (lo.x (), hi.x (), lo.z (), hi.z ()),
                     "front palm");
  // fingers at three openings: closed, parallel, open
  const auto fingers = polygons (f, "finger", "side");
  EXPECT_EQ (fingers.size (), 6u);
  std::set<float> openings;
  for (const auto& [key, pts] : fingers)
  {
    const float q = std::stof (key.substr (0, key.find ('/')));
    const int side = std::stoi (key.substr (key.find ('/') + 1));
    openings.insert (q);
    expectSameCorners (pts, sideFinger (m, q, side), "finger " + key);
  }
  ASSERT_EQ (openings.size (), 3u);
  EXPECT_NEAR (*openings.begin (), 0.f, 1e-6f);
  EXPECT_NEAR (*openings.rbegin (), m.q_open, 1e-5f);
  EXPECT_NEAR (*std::next (openings.begin ()), std::asin (m.b / m.L), 1e-5f);
  const auto front_fingers = polygons (f, "finger", "front");
  ASSERT_EQ (front_fingers.size (), 2u);
  for (const auto& [key, pts] : front_fingers) // at q0 the fingers point along z
    expectSameCorners (pts, rectangle (-0.5f * m.w, 0.5f * m.w, 0.f, m.L), "front finger " + key);
  // TCP and flange: their circles in the side view sit at the configured points
  for (const auto& [cls, p] :
       {std::make_pair (std::string ("tcp"), m.tcp), std::make_pair (std::string ("flange"), m.flange)})
  {
    std::smatch g;
    ASSERT_TRUE (std::regex_search (
      svg, g, std::regex ("<g class=\"" + cls + "\"[^>]*>\\s*<circle cx=\"([0-9.-]+)\" cy=\"([0-9.-]+)\"")))
      << cls;
    const double y = (std::stod (g[1]) - f.side_origin.x ()) / f.scale,
                 z = (f.side_origin.y () - std::stod (g[2])) / f.scale;
    EXPECT_NEAR (y, p.y (), 2e-6) << cls;
    EXPECT_NEAR (z, p.z (), 2e-6) << cls;
  }
}

} // namespace

TEST (GripperProgram, PresetFiguresMatchTheModel)
{
  const fs::path svg = scratch () / "velvet.svg";
  ProgramRun r = run ("--preset velvet_fingers --svg " + svg.string ());
  ASSERT_EQ (r.code, 0) << r.err;
  EXPECT_NE (r.out.find ("is valid"), std::string::npos) << r.out;
  checkFigure ({{0.f, 0.f, -0.04f},
                {0.09f, 0.09f, 0.08f},
                0.035f,
                0.11f,
                0.04f,
                0.025f,
                1.f,
                {0.f, 0.f, 0.055f},
                {0.f, 0.f, -0.08f}},
               pcl_ge_test::readText (fs::path (svg).string ()));

  const fs::path jaw = scratch () / "jaw.svg";
  r = run ("--preset parallel_jaw --svg " + jaw.string ());
  ASSERT_EQ (r.code, 0) << r.err;
  EXPECT_NE (r.out.find ("0.085"), std::string::npos) << "the 85 mm stroke is printed: " << r.out;
  const float b = 0.02125f, L = std::sqrt (b * b + 0.04f * 0.04f);
  checkFigure ({{0.f, 0.f, -0.055f},
                {0.075f, 0.15f, 0.11f},
                b,
                L,
                0.025f,
                2.f * (b + 0.004f),
                2.f * std::asin (b / L),
                {0.f, 0.f, 0.02f},
                {0.f, 0.f, -0.11f}},
               pcl_ge_test::readText (fs::path (jaw).string ()));
}

TEST (GripperProgram, CustomFileWithTcpAndFlange)
{
  const fs::path file = scratch () / "hand.json";
  std::ofstream (file)
    << R"({"name": "hand", "palm": {"center": [0.01, 0.0, -0.03], "size": [0.06, 0.1, 0.06]},
    "finger": {"base": [0, 0.02, 0], "length": 0.08, "width": 0.02, "thickness": 0.015}, "q_open": 0.9,
    "kinematics": "rotating_fingers", "tcp": [0, 0.005, 0.07, 0, 0, 0, 1],
    "flange": {"name": "tool0", "pose": [0.01, 0, -0.06, 0, 0, 0.7071068, 0.7071068]}})";
  const fs::path svg = scratch () / "hand.svg", json = scratch () / "hand_out.json";
  const ProgramRun r
    = run ("--gripper " + file.string () + " --svg " + svg.string () + " --json " + json.string ());
  ASSERT_EQ (r.code, 0) << r.err;
  EXPECT_NE (r.out.find ("tool0"), std::string::npos) << r.out;
  checkFigure ({{0.01f, 0.f, -0.03f},
                {0.06f, 0.1f, 0.06f},
                0.02f,
                0.08f,
                0.02f,
                0.015f,
                0.9f,
                {0.f, 0.005f, 0.07f},
                {0.01f, 0.f, -0.06f}},
               pcl_ge_test::readText (fs::path (svg).string ()));
  EXPECT_NE (pcl_ge_test::readText (fs::path (json).string ()).find ("\"tool0\""), std::string::npos);
}

TEST (GripperProgram, BadInput)
{
  ProgramRun r = run ("");
  EXPECT_EQ (r.code, 2);
  EXPECT_NE (r.err.find ("--gripper"), std::string::npos) << r.err;
  r = run ("--preset wheels");
  EXPECT_EQ (r.code, 2);
  EXPECT_NE (r.err.find ("wheels"), std::string::npos) << r.err;
  r = run ("--gripper /nonexistent/hand.json");
  EXPECT_NE (r.code, 0);
  EXPECT_NE (r.err.find ("hand.json"), std::string::npos) << r.err;
  const fs::path bad = scratch () / "bad.json";
  std::ofstream (bad) << R"({"palm": {"center": [0, 0, 0], "size": [0.1, -0.1, 0.1]},
    "finger": {"base": [0, 0.02, 0], "length": 0.08, "width": 0.02, "thickness": 0.015}, "q_open": 0.9})";
  r = run ("--gripper " + bad.string () + " --svg " + (scratch () / "bad.svg").string ());
  EXPECT_EQ (r.code, 1);
  EXPECT_NE (r.err.find ("palm size"), std::string::npos) << r.err;
  EXPECT_FALSE (fs::exists (scratch () / "bad.svg"));
  r = run ("--gripper " + bad.string () + " --svg " + bad.string ());
  EXPECT_EQ (r.code, 2) << "the output must not overwrite the input: " << r.err;
}
