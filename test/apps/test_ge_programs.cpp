// pcl_ge_precompute and pcl_ge_extract as processes: a real mOSD scan end to end, and bad
// inputs (non-zero exit and a message naming the problem; empty results with a reason).
#include <pcl_grasp_envelope/envelope/grasp_envelope_set.h>

#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

#include "support/gripper_oracle.h"
#include "support/program_run.h"
#include "support/test_data_path.h"

namespace fs = std::filesystem;

namespace
{

const std::string kBin = std::string (PCL_GE_BINARY_DIR) + "/bin/";
const std::string kScan = "mosd_tabletop/learn33.pcd";

fs::path
scratch ()
{
  return pcl_ge_test::processScratch ("ge_programs");
}

using pcl_ge_test::ProgramRun;

// Runs build/bin/<program> with a 120 s limit (no input may hang it).
ProgramRun
run (const std::string& program, const std::string& args)
{
  return pcl_ge_test::runProgram ("ge_programs", program, args, 120);
}

// A small grid keeps the precomputation fast; the programs take any grid.
const std::string kSmallGrid = "--radial-samples 5 --angular-samples 40 --height-samples 4";

const fs::path&
cylinderMap ()
{
  static const fs::path p = []
  {
    const fs::path m = scratch () / "cylinder_10mm.gecm";
    const ProgramRun r = run ("pcl_ge_precompute",
                              "--primitive cylinder --resolution 0.01 " + kSmallGrid + " -o " + m.string ());
    EXPECT_EQ (r.code, 0) << r.err;
    return m;
  }();
  return p;
}

// The paper's 15 × 100 × 7 grid: with real contact and unknown space occupied (the defaults) the
// small grid above leaves no valid sample on the mOSD objects.
const fs::path&
paperCylinderMap ()
{
  static const fs::path p = []
  {
    const fs::path m = scratch () / "cylinder_paper_10mm.gecm";
    const ProgramRun r
      = run ("pcl_ge_precompute", "--primitive cylinder --resolution 0.01 -o " + m.string ());
    EXPECT_EQ (r.code, 0) << r.err;
    return m;
  }();
  return p;
}

nlohmann::json
readJson (const fs::path& p)
{
  std::ifstream f (p);
  return nlohmann::json::parse (f);
}

void
expectFailure (const ProgramRun& r, const std::string& needle)
{
  EXPECT_NE (r.code, 0) << r.err;
  EXPECT_NE (r.code, -1) << "crashed or timed out: " << r.err;
  EXPECT_NE (r.err.find (needle), std::string::npos)
    << "message should mention '" << needle << "': " << r.err;
}

} // namespace

TEST (GraspEnvelopePrograms, Help)
{
  for (const char* p : {"pcl_ge_precompute", "pcl_ge_extract"})
  {
    const ProgramRun r = run (p, "--help");
    EXPECT_EQ (r.code, 0) << p;
    EXPECT_NE (r.out.find ("--resolution"), std::string::npos) << p << ": " << r.out;
  }
}

TEST (GraspEnvelopePrograms, PrecomputeWritesAMapWithProgress)
{
  const fs::path m = scratch () / "sphere_10mm.gecm";
  const ProgramRun r
    = run ("pcl_ge_precompute", "--primitive sphere --resolution 0.01 " + kSmallGrid + " -o " + m.string ());
  ASSERT_EQ (r.code, 0) << r.err;
  EXPECT_TRUE (fs::exists (m));
  EXPECT_GT (fs::file_size (m), 1000u);
  EXPECT_NE (r.err.find ("posture"), std::string::npos) << "progress on stderr: " << r.err;
}

TEST (GraspEnvelopePrograms, PrecomputeBadInput)
{
  const std::string o = " -o " + (scratch () / "bad.gecm").string ();
  expectFailure (run ("pcl_ge_precompute", "--resolution 0" + o), "resolution");
  expectFailure (run ("pcl_ge_precompute", "--resolution -0.01" + o), "resolution");
  expectFailure (run ("pcl_ge_precompute", "--radial-samples 0" + o),
                 "--radial-samples must be an integer in [1, ");
  expectFailure (run ("pcl_ge_precompute", "--angular-samples 0" + o),
                 "--angular-samples must be an integer in [1, ");
  expectFailure (run ("pcl_ge_precompute", "--primitive cone" + o), "cylinder or sphere");
  expectFailure (run ("pcl_ge_precompute", "--gripper no_such_gripper_file.json" + o),
                 "no_such_gripper_file");
  expectFailure (run ("pcl_ge_precompute", "--resolution 0.01"), "-o");
  expectFailure (run ("pcl_ge_precompute", "--resolution abc" + o), "resolution");
}

TEST (GraspEnvelopePrograms, ExtractOnARealScanByLabelIndicesAndPose)
{
  PCL_GE_REQUIRE_DATA (kScan);
  const std::string scan = pcl_ge_test::dataPath (kScan);
  const std::string map = paperCylinderMap ().string ();
  const fs::path by_label = scratch () / "learn33_label.json";
  const ProgramRun r
    = run ("pcl_ge_extract",
           scan + " --map " + map + " --target-label 2 --label-divisor 10 --top 3 -o " + by_label.string ());
  ASSERT_EQ (r.code, 0) << r.err;
  const auto j = readJson (by_label);
  pcl::GraspEnvelopeSet set;
  EXPECT_TRUE (set.load (by_label.string ())) << set.getLastError ();
  EXPECT_EQ (set.envelopes.size (), j["envelopes"].size ());
  EXPECT_EQ (j["format"], "pcl_grasp_envelope/1");
  EXPECT_EQ (j["primitive"]["type"], "cylinder");
  ASSERT_EQ (j["primitive"]["pose"].size (), 7u);
  ASSERT_FALSE (j["envelopes"].empty ()) << j.dump ();
  EXPECT_LE (j["envelopes"].size (), 3u);
  for (const auto& e : j["envelopes"])
  {
    EXPECT_EQ (e["quality"].get<std::size_t> (), e["samples"].size ());
    EXPECT_LT (e["q_min"].get<float> (), e["q_max"].get<float> ());
    for (const auto& s : e["samples"])
      EXPECT_EQ (s["pose"].size (), 7u);
  }
  // The axis is the table normal, towards the camera (at the origin, above the table).
  const auto pose = j["primitive"]["pose"];
  const Eigen::Quaternionf q (pose[6].get<float> (), pose[3].get<float> (), pose[4].get<float> (),
                              pose[5].get<float> ());
  const Eigen::Vector3f axis = q.toRotationMatrix ().col (2);
  const Eigen::Vector3f centre (pose[0].get<float> (), pose[1].get<float> (), pose[2].get<float> ());
  EXPECT_GT (axis.dot (-centre.normalized ()), 0.3f) << "axis should point to the sensor side";

  // The same target by indices, then the same primitive by pose: the same envelopes.
  pcl::PointCloud<pcl::PointXYZL> cloud;
  ASSERT_EQ (pcl::io::loadPCDFile (scan, cloud), 0);
  const fs::path indices = scratch () / "learn33_indices.txt";
  {
    std::ofstream f (indices);
    for (std::size_t i = 0; i < cloud.size (); ++i)
      if (cloud[i].label / 10 == 2)
        f << i << "\n";
  }
  const fs::path by_indices = scratch () / "learn33_indices.json";
  const ProgramRun ri = run ("pcl_ge_extract", scan + " --map " + map + " --target-indices "
                                                 + indices.string () + " --top 3 -o " + by_indices.string ());
  ASSERT_EQ (ri.code, 0) << ri.err;
  const auto ji = readJson (by_indices);
  ASSERT_EQ (ji["envelopes"].size (), j["envelopes"].size ());
  for (std::size_t e = 0; e < j["envelopes"].size (); ++e)
    EXPECT_EQ (ji["envelopes"][e]["index_box"], j["envelopes"][e]["index_box"]);

  std::string pose_args;
  for (const auto& v : pose)
    pose_args += " " + std::to_string (v.get<double> ());
  const fs::path by_pose = scratch () / "learn33_pose.json";
  const ProgramRun rp
    = run ("pcl_ge_extract", scan + " --map " + map + " --target-label 2 --label-divisor 10 --primitive-pose"
                               + pose_args + " --top 3 -o " + by_pose.string ());
  ASSERT_EQ (rp.code, 0) << rp.err;
  const auto jp = readJson (by_pose);
  ASSERT_FALSE (jp["envelopes"].empty ());
  EXPECT_EQ (jp["envelopes"][0]["quality"], j["envelopes"][0]["quality"]);
}

// --contact-inset reaches the estimation: the file records it, a deeper inset never adds valid
// samples (the shrunk finger boxes are nested), and every listed posture's closing fingers meet a
// label-2 point that deep inside them before any other point (the oracle, with its fingers shrunk
// by the inset), its palm and fingers at mid opening holding no scene point.
TEST (GraspEnvelopePrograms, ExtractContactInset)
{
  PCL_GE_REQUIRE_DATA (kScan);
  const std::string scan = pcl_ge_test::dataPath (kScan);
  const std::string map = paperCylinderMap ().string ();
  pcl::PointCloud<pcl::PointXYZL> cloud;
  ASSERT_EQ (pcl::io::loadPCDFile (scan, cloud), 0);
  std::vector<Eigen::Vector3f> points;
  std::vector<std::uint8_t> is_target;
  for (const auto& p : cloud)
    if (std::isfinite (p.x) && std::isfinite (p.y) && std::isfinite (p.z))
    {
      points.push_back (p.getVector3fMap ());
      is_target.push_back (p.label / 10 == 2);
    }
  std::size_t last_valid = std::numeric_limits<std::size_t>::max (), first_valid = 0;
  for (const double inset : {0.0, 0.003, 0.006, 0.012})
  {
    const fs::path out = scratch () / ("learn33_inset_" + std::to_string (inset) + ".json");
    const ProgramRun r
      = run ("pcl_ge_extract", scan + " --map " + map
                                 + " --target-label 2 --label-divisor 10 --top 3 --contact-inset "
                                 + std::to_string (inset) + " -o " + out.string ());
    ASSERT_EQ (r.code, 0) << r.err;
    const auto j = readJson (out);
    EXPECT_NEAR (j["diagnosis"]["contact_inset"].get<double> (), inset, 1e-7);
    const std::size_t valid = j["diagnosis"]["valid"].get<std::size_t> ();
    EXPECT_LE (valid, last_valid) << "inset " << inset;
    if (inset == 0.0)
      first_valid = valid;
    last_valid = valid;
    const auto g = pcl_ge_test::OracleGripper::fromJsonText (j["gripper"].dump ());
    pcl::GraspEnvelopeSet set;
    ASSERT_TRUE (set.load (out.string ())) << set.getLastError ();
    for (const auto& e : set.envelopes)
      for (std::size_t n = 0; n < e.memberCount (); ++n)
      {
        const auto v = pcl_ge_test::checkPosture (g, e.memberPose (n), e.q_min, e.q_max, points, is_target,
                                                  -static_cast<float> (inset));
        EXPECT_TRUE (v.collisionFree ()) << "inset " << inset << ", envelope " << e.rank << ", member " << n;
        EXPECT_TRUE (v.contact) << "inset " << inset << ", envelope " << e.rank << ", member " << n;
      }
  }
  // Measured: 28, 28, 18 and 13 valid samples. Half the 25 mm finger thickness leaves 0.5 mm
  // at 12 mm, so some samples must go.
  EXPECT_LT (last_valid, first_valid);
  // The default is the library's.
  const fs::path plain = scratch () / "learn33_inset_default.json";
  ASSERT_EQ (run ("pcl_ge_extract",
                  scan + " --map " + map + " --target-label 2 --label-divisor 10 -o " + plain.string ())
               .code,
             0);
  EXPECT_NEAR (readJson (plain)["diagnosis"]["contact_inset"].get<double> (), 0.003, 1e-7);
  // The map's gripper bounds it: half of Velvet Fingers' 25 mm thickness.
  const ProgramRun bad
    = run ("pcl_ge_extract", scan + " --map " + map
                               + " --target-label 2 --label-divisor 10 --contact-inset 0.0125 -o "
                               + (scratch () / "never.json").string ());
  EXPECT_EQ (bad.code, 2);
  EXPECT_NE (bad.err.find ("--contact-inset must be below half the smallest finger dimension"),
             std::string::npos)
    << bad.err;
  EXPECT_FALSE (fs::exists (scratch () / "never.json"));
}

TEST (GraspEnvelopePrograms, ExtractEmptyResultsCarryAReason)
{
  PCL_GE_REQUIRE_DATA (kScan);
  const std::string scan = pcl_ge_test::dataPath (kScan);
  const std::string map = cylinderMap ().string ();
  // A label no point has, and a scene without a finite point (even with a pose): errors naming
  // the problem, not an empty result (which would read as "the target cannot be grasped").
  const fs::path none = scratch () / "none.json";
  ProgramRun r = run ("pcl_ge_extract",
                      scan + " --map " + map + " --target-label 99 --label-divisor 10 -o " + none.string ());
  expectFailure (r, "has the target label 99");
  const fs::path empty_pcd = scratch () / "empty.pcd";
  {
    pcl::PointCloud<pcl::PointXYZL> empty;
    pcl::PointXYZL p;
    p.x = p.y = p.z = std::numeric_limits<float>::quiet_NaN ();
    empty.push_back (p); // PCL writes no file for 0 points; one NaN point is an empty scene
    pcl::io::savePCDFileASCII (empty_pcd.string (), empty);
  }
  r = run ("pcl_ge_extract",
           empty_pcd.string () + " --map " + map + " --primitive-pose 0 0 0.5 0 0 0 1 -o " + none.string ());
  expectFailure (r, "no finite points");
  nlohmann::json j;
  // The primitive far from the target: no sample touches it.
  r = run ("pcl_ge_extract", scan + " --map " + map
                               + " --target-label 2 --label-divisor 10 --primitive-pose 5 5 5 0 0 0 1 -o "
                               + none.string ());
  ASSERT_EQ (r.code, 0) << r.err;
  j = readJson (none);
  EXPECT_TRUE (j["envelopes"].empty ());
  EXPECT_FALSE (j["reason"].get<std::string> ().empty ());
}

TEST (GraspEnvelopePrograms, ExtractBadInput)
{
  PCL_GE_REQUIRE_DATA (kScan);
  const std::string scan = pcl_ge_test::dataPath (kScan);
  const std::string map = cylinderMap ().string ();
  const std::string o = " -o " + (scratch () / "bad.json").string ();
  const std::string label = " --target-label 2 --label-divisor 10";

  // Maps: missing, truncated, corrupted, built for another primitive / gripper / resolution.
  expectFailure (
    run ("pcl_ge_extract", scan + " --map " + (scratch () / "missing.gecm").string () + label + o),
    "missing.gecm");
  const auto bytes = [&]
  {
    std::ifstream f (map, std::ios::binary);
    return std::string ((std::istreambuf_iterator<char> (f)), std::istreambuf_iterator<char> ());
  }();
  const fs::path truncated = scratch () / "truncated.gecm", corrupted = scratch () / "corrupted.gecm";
  std::ofstream (truncated, std::ios::binary) << bytes.substr (0, bytes.size () / 2);
  {
    std::string c = bytes;
    c[c.size () / 2] = static_cast<char> (c[c.size () / 2] ^ 0x5a);
    std::ofstream (corrupted, std::ios::binary) << c;
  }
  expectFailure (run ("pcl_ge_extract", scan + " --map " + truncated.string () + label + o), "truncated");
  expectFailure (run ("pcl_ge_extract", scan + " --map " + corrupted.string () + label + o), "corrupt");
  expectFailure (run ("pcl_ge_extract", scan + " --map " + map + " --primitive sphere" + label + o),
                 "sphere");
  expectFailure (run ("pcl_ge_extract", scan + " --map " + map + " --gripper parallel_jaw" + label + o),
                 "gripper");
  expectFailure (run ("pcl_ge_extract", scan + " --map " + map + " --resolution 0.005" + label + o),
                 "resolution");
  expectFailure (run ("pcl_ge_extract", scan + " --map " + map + " --resolution 0" + label + o),
                 "resolution");
  expectFailure (run ("pcl_ge_extract", scan + " --map " + scan + label + o), "not a collision map");

  // Targets and poses.
  const fs::path indices = scratch () / "out_of_range.txt";
  std::ofstream (indices) << "1 2 3\n307200\n";
  expectFailure (
    run ("pcl_ge_extract", scan + " --map " + map + " --target-indices " + indices.string () + o),
    "out of range");
  const fs::path not_indices = scratch () / "not_indices.txt";
  std::ofstream (not_indices) << "1 2 x3\n";
  expectFailure (
    run ("pcl_ge_extract", scan + " --map " + map + " --target-indices " + not_indices.string () + o), "x3");
  expectFailure (
    run ("pcl_ge_extract", scan + " --map " + map + label + " --primitive-pose 0 0 1 0 0 0 2" + o),
    "quaternion");
  expectFailure (run ("pcl_ge_extract", scan + " --map " + map + label + " --primitive-pose 0 0 1 0 0 0" + o),
                 "7 numbers");
  expectFailure (
    run ("pcl_ge_extract", scan + " --map " + map + label + " --primitive-pose 0 0 nan 0 0 0 1" + o),
    "finite");
  expectFailure (run ("pcl_ge_extract", scan + " --map " + map + label + " --top 0" + o), "--top");
  expectFailure (run ("pcl_ge_extract", scan + " --map " + map + o), "no target");
  expectFailure (run ("pcl_ge_extract", scan + label + o), "--map");

  // Scenes: missing, not a PCD, no label field for --target-label.
  expectFailure (run ("pcl_ge_extract", (scratch () / "missing.pcd").string () + " --map " + map + label + o),
                 "missing.pcd");
  const fs::path garbage = scratch () / "garbage.pcd";
  std::ofstream (garbage) << "this is not a point cloud\n";
  expectFailure (run ("pcl_ge_extract", garbage.string () + " --map " + map + label + o), "garbage.pcd");
  const fs::path xyz = scratch () / "xyz.pcd";
  {
    pcl::PointCloud<pcl::PointXYZ> c;
    c.push_back ({0.f, 0.f, 1.f});
    pcl::io::savePCDFileASCII (xyz.string (), c);
  }
  expectFailure (run ("pcl_ge_extract", xyz.string () + " --map " + map + label + o), "label");
}
