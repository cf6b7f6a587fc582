// pcl_ge_extract's planner exports and approach checking as a process: --tsr, --moveit-yaml and
// --check-approach on a synthetic shelf scene, and the errors of a map without approach
// footprints.
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

#include "support/cluttered_scene.h"
#include "support/program_run.h"

namespace fs = std::filesystem;

namespace
{

const std::string kBin = std::string (PCL_GE_BINARY_DIR) + "/bin/";
const std::string kSmallGrid = "--radial-samples 5 --angular-samples 40 --height-samples 4";

fs::path
scratch ()
{
  return pcl_ge_test::processScratch ("ge_exports");
}

using pcl_ge_test::ProgramRun;

// Runs build/bin/<program> with a 300 s limit (no input may hang it).
ProgramRun
run (const std::string& program, const std::string& args)
{
  return pcl_ge_test::runProgram ("ge_exports", program, args, 300);
}

std::size_t
occurrences (const std::string& text, const std::string& needle)
{
  std::size_t n = 0;
  for (std::size_t p = text.find (needle); p != std::string::npos; p = text.find (needle, p + 1))
    ++n;
  return n;
}

} // namespace

TEST (ExtractExports, TsrMoveItAndApproachCheck)
{
  const auto scene = pcl_ge_test::makeClutteredShelf (3, 3, 0.005f, false);
  const fs::path pcd = scratch () / "shelf.pcd";
  ASSERT_EQ (pcl::io::savePCDFileBinary (pcd.string (), *scene.cloud), 0);
  const Eigen::Vector3f c = scene.primitive_pose.translation ();
  const std::string pose = "--primitive-pose " + std::to_string (c.x ()) + " " + std::to_string (c.y ()) + " "
                           + std::to_string (c.z ()) + " 0 0 0 1";
  const fs::path plain_map = scratch () / "plain.gecm", approach_map = scratch () / "approach.gecm";
  ProgramRun r = run ("pcl_ge_precompute", "--resolution 0.01 " + kSmallGrid + " -o " + plain_map.string ());
  ASSERT_EQ (r.code, 0) << r.err;
  r = run ("pcl_ge_precompute",
           "--resolution 0.01 --approach-standoff 0.08 " + kSmallGrid + " -o " + approach_map.string ());
  ASSERT_EQ (r.code, 0) << r.err;

  const fs::path env = scratch () / "env.json", tsr = scratch () / "tsr.json",
                 yaml = scratch () / "grasps.yaml";
  const std::string common = pcd.string () + " --target-label 1 --top 3 " + pose;
  r = run ("pcl_ge_extract", common + " --map " + approach_map.string () + " -o " + env.string () + " --tsr "
                               + tsr.string () + " --moveit-yaml " + yaml.string ());
  ASSERT_EQ (r.code, 0) << r.err;
  const auto e = nlohmann::json::parse (pcl_ge_test::readText (fs::path (env).string ()));
  ASSERT_FALSE (e["envelopes"].empty ()) << r.err;
  const auto t = nlohmann::json::parse (pcl_ge_test::readText (fs::path (tsr).string ()));
  EXPECT_EQ (t["format"], "pcl_grasp_envelope_tsr/1");
  ASSERT_EQ (t["chains"].size (), e["envelopes"].size ());
  std::size_t members = 0;
  for (std::size_t n = 0; n < e["envelopes"].size (); ++n)
  {
    members += e["envelopes"][n]["quality"].get<std::size_t> ();
    EXPECT_EQ (t["chains"][n]["quality"], e["envelopes"][n]["quality"]);
    EXPECT_NEAR (t["chains"][n]["tsrs"][1]["Bw"][0][0].get<double> (),
                 e["envelopes"][n]["bounds"]["d"][0].get<double> (), 1e-6);
  }
  const std::string grasps = pcl_ge_test::readText (fs::path (yaml).string ());
  EXPECT_EQ (occurrences (grasps, "  - id: envelope"), members);
  EXPECT_EQ (occurrences (grasps, "desired_distance: 0.1\n"), 2 * members) << "the default stand-off";

  // with the approach check: fewer or as many postures, the removals counted
  const fs::path checked = scratch () / "checked.json", checked_yaml = scratch () / "checked.yaml";
  r = run ("pcl_ge_extract", common + " --map " + approach_map.string () + " -o " + checked.string ()
                               + " --check-approach --moveit-yaml " + checked_yaml.string ());
  ASSERT_EQ (r.code, 0) << r.err;
  EXPECT_NE (r.err.find ("approach check"), std::string::npos) << r.err;
  const auto c2 = nlohmann::json::parse (pcl_ge_test::readText (fs::path (checked).string ()));
  EXPECT_LE (c2["valid_samples"].get<std::size_t> (), e["valid_samples"].get<std::size_t> ());
  EXPECT_EQ (c2["valid_samples"].get<std::size_t> ()
               + c2["diagnosis"]["removed"]["approach_blocked"].get<std::size_t> (),
             e["valid_samples"].get<std::size_t> ());
  EXPECT_TRUE (c2["timing_ms"].contains ("approach"));
  EXPECT_NEAR (c2["approach_standoff"].get<double> (), 0.08, 1e-6);
  EXPECT_NE (pcl_ge_test::readText (fs::path (checked_yaml).string ()).find ("desired_distance: 0.08"),
             std::string::npos)
    << "with --check-approach the stand-off is the map's";

  // a map without approach footprints cannot check approaches
  r = run ("pcl_ge_extract",
           common + " --map " + plain_map.string () + " -o " + checked.string () + " --check-approach");
  EXPECT_EQ (r.code, 2);
  EXPECT_NE (r.err.find ("--approach-standoff"), std::string::npos) << r.err;
  // an export may not overwrite the output or an input
  r = run ("pcl_ge_extract",
           common + " --map " + plain_map.string () + " -o " + env.string () + " --tsr " + env.string ());
  EXPECT_EQ (r.code, 2) << r.err;
  r = run ("pcl_ge_extract", common + " --map " + plain_map.string () + " -o " + env.string ()
                               + " --moveit-yaml " + pcd.string ());
  EXPECT_EQ (r.code, 2) << r.err;
  // the envelope file and the exports are one set: when the last cannot be written (its path
  // is a directory), the envelope file keeps its old contents (written with the other map)
  const std::string before = pcl_ge_test::readText (env.string ());
  const fs::path blocked = scratch () / "blocked.yaml";
  fs::create_directories (blocked);
  r = run ("pcl_ge_extract", common + " --map " + plain_map.string () + " -o " + env.string ()
                               + " --moveit-yaml " + blocked.string ());
  EXPECT_NE (r.code, 0) << r.err;
  EXPECT_EQ (pcl_ge_test::readText (env.string ()), before) << r.err;
  r = run ("pcl_ge_precompute",
           "--approach-standoff -0.1 " + kSmallGrid + " -o " + (scratch () / "x.gecm").string ());
  EXPECT_EQ (r.code, 2);
  EXPECT_NE (r.err.find ("approach-standoff"), std::string::npos) << r.err;
}
