// The programs on hostile conditions and inputs: a full disk (a file-size limit), outputs that
// would overwrite inputs, crafted files, absurd options. Each program must fail with a message
// naming the problem and a non-zero exit, never crash, and leave its old outputs untouched.
#include <pcl_grasp_envelope/envelope/collision_map.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_set.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <tuple>
#include <unistd.h>
#include <vector>

#include "support/file_bytes.h"
#include "support/test_data_path.h"

namespace fs = std::filesystem;

namespace
{

const std::string kBin = std::string (PCL_GE_BINARY_DIR) + "/bin/";

fs::path
scratch ()
{
  static const fs::path dir
    = pcl_ge_test::scratchDirectory ("program_robustness", "run_" + std::to_string (::getpid ()));
  return dir;
}

struct ProgramRun
{
  int code = -1;
  std::string err;
  std::string out;
};

// Runs a program with a time limit and, when \a file_kib > 0, a file-size limit of that many KiB
// (ulimit -f: the stand-in for a full disk; the programs ignore SIGXFSZ, so writes fail).
ProgramRun
run (const std::string& program, const std::string& args, int file_kib = 0)
{
  static int counter = 0;
  const fs::path out = scratch () / ("run" + std::to_string (++counter) + ".out");
  const fs::path err = scratch () / ("run" + std::to_string (counter) + ".err");
  std::string cmd
    = "timeout 120 " + kBin + program + " " + args + " > " + out.string () + " 2> " + err.string ();
  if (file_kib > 0)
    cmd = "ulimit -f " + std::to_string (file_kib) + "; " + cmd;
  const int status = std::system (("bash -c '" + cmd + "'").c_str ());
  ProgramRun r;
  r.code = WIFEXITED (status) ? WEXITSTATUS (status) : -1;
  r.out = pcl_ge_test::readBytes (out);
  r.err = pcl_ge_test::readBytes (err);
  return r;
}

void
expectFailure (const ProgramRun& r, const std::string& needle)
{
  EXPECT_NE (r.code, 0) << r.err;
  EXPECT_NE (r.code, -1) << "crashed or timed out: " << r.err;
  EXPECT_LT (r.code, 124) << "killed by a signal or timed out: " << r.err;
  EXPECT_NE (r.err.find (needle), std::string::npos)
    << "message should mention '" << needle << "': " << r.err;
}

// Every regular file under \a dir with its bytes (to prove a folder untouched).
std::map<std::string, std::string>
snapshot (const fs::path& dir)
{
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator (dir))
    if (e.is_regular_file ())
      files[fs::relative (e.path (), dir).string ()] = pcl_ge_test::readBytes (e.path ());
  return files;
}

const std::string kSmallGrid = "--radial-samples 5 --angular-samples 40 --height-samples 4";

// A small collision map, and a three-view simulated scene (frames, poses, meshes).
const fs::path&
smallMap ()
{
  static const fs::path m = []
  {
    const fs::path p = scratch () / "small.gecm";
    const ProgramRun r = run ("pcl_ge_precompute", "--resolution 0.01 " + kSmallGrid + " -o " + p.string ());
    EXPECT_EQ (r.code, 0) << r.err;
    return p;
  }();
  return m;
}

const fs::path&
simulatedScene ()
{
  static const fs::path d = []
  {
    const fs::path p = scratch () / "sim";
    const ProgramRun r = run ("pcl_ge_simulate", "--objects 3 -q -o " + p.string ());
    EXPECT_EQ (r.code, 0) << r.err;
    return p;
  }();
  return d;
}

// A labelled ASCII PCD of the given "x y z label" lines (TYPE of the label field given).
fs::path
writeScene (const std::string& name, const std::vector<std::string>& lines,
            const std::string& label_type = "U", const std::string& xyz_type = "F 4")
{
  const std::string t = xyz_type.substr (0, 1), s = xyz_type.substr (2);
  std::string text = "VERSION .7\nFIELDS x y z label\nSIZE " + s + " " + s + " " + s + " 4\nTYPE " + t + " "
                     + t + " " + t + " " + label_type + "\nCOUNT 1 1 1 1\nWIDTH "
                     + std::to_string (lines.size ()) + "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS "
                     + std::to_string (lines.size ()) + "\nDATA ascii\n";
  for (const auto& l : lines)
    text += l + "\n";
  const fs::path p = scratch () / name;
  pcl_ge_test::writeBytes (p, text);
  return p;
}

// A small table top: a 20 x 20 cm plane of label 1 and a 3 x 3 cm block of label 2 on it.
std::vector<std::string>
tableTop ()
{
  std::vector<std::string> lines;
  for (int i = -10; i <= 10; ++i)
    for (int j = -10; j <= 10; ++j)
      lines.push_back (std::to_string (i * 0.01) + " " + std::to_string (j * 0.01) + " 0 10");
  for (int i = -1; i <= 1; ++i)
    for (int j = -1; j <= 1; ++j)
      for (int k = 1; k <= 3; ++k)
        lines.push_back (std::to_string (i * 0.01) + " " + std::to_string (j * 0.01) + " "
                         + std::to_string (k * 0.01) + " 20");
  return lines;
}

} // namespace

// ---------------------------------------------------------------- full disk: nothing lost

TEST (ProgramRobustness, PrecomputeOnAFullDiskKeepsTheOldMap)
{
  const fs::path map = scratch () / "keep.gecm";
  fs::copy_file (smallMap (), map, fs::copy_options::overwrite_existing);
  const std::string before = pcl_ge_test::readBytes (map);
  ASSERT_GT (before.size (), 100000u);
  const ProgramRun r = run (
    "pcl_ge_precompute", "--resolution 0.01 --primitive sphere " + kSmallGrid + " -o " + map.string (), 64);
  expectFailure (r, "keep.gecm");
  EXPECT_NE (r.err.find ("failed"), std::string::npos) << r.err;
  EXPECT_EQ (pcl_ge_test::readBytes (map), before) << "the old map must survive a failed write";
  for (const auto& e : fs::directory_iterator (scratch ()))
    EXPECT_EQ (e.path ().filename ().string ().find (".keep.gecm"), std::string::npos)
      << "temporary left: " << e.path ();
}

TEST (ProgramRobustness, ExtractOnAFullDiskKeepsTheOldEnvelopeFile)
{
  const fs::path scene = writeScene ("table_top.pcd", tableTop ());
  const fs::path out = scratch () / "keep.json";
  pcl_ge_test::writeBytes (out, "{\"the\": \"old envelopes\"}\n");
  const ProgramRun r = run ("pcl_ge_extract",
                            scene.string () + " --map " + smallMap ().string ()
                              + " --target-label 2 --label-divisor 10 --axis 0 0 1 -o " + out.string (),
                            1);
  expectFailure (r, "cannot write");
  EXPECT_EQ (pcl_ge_test::readBytes (out), "{\"the\": \"old envelopes\"}\n");
}

TEST (ProgramRobustness, FuseOnAFullDiskKeepsTheOldVolumeAndMeshPair)
{
  const fs::path sim = simulatedScene ();
  const std::string prefix = (scratch () / "fz").string ();
  pcl_ge_test::writeBytes (prefix + ".tsdf", "old volume");
  pcl_ge_test::writeBytes (prefix + ".ply", "old mesh");
  const ProgramRun r = run (
    "pcl_ge_fuse",
    "--pcd-dir " + sim.string () + " --poses " + (sim / "poses.txt").string () + " -q -o " + prefix, 200);
  expectFailure (r, "untouched");
  EXPECT_EQ (pcl_ge_test::readBytes (prefix + ".tsdf"), "old volume");
  EXPECT_EQ (pcl_ge_test::readBytes (prefix + ".ply"), "old mesh");
}

TEST (ProgramRobustness, SimulateOnAFullDiskLeavesTheFolderAsItWas)
{
  const fs::path dir = scratch () / "sim_full";
  fs::create_directories (dir);
  pcl_ge_test::writeBytes (dir / "poses.txt", "old poses\n");
  const auto before = snapshot (dir);
  const ProgramRun r = run ("pcl_ge_simulate", "--objects 3 -q -o " + dir.string (), 300);
  expectFailure (r, "as it was");
  EXPECT_EQ (snapshot (dir), before);
  std::size_t entries = 0;
  for (const auto& e : fs::directory_iterator (dir))
    entries += 1 + 0 * e.is_regular_file ();
  EXPECT_EQ (entries, 1u) << "no scratch folder left";
}

TEST (ProgramRobustness, PipelineOnAFullDiskKeepsTheOldOutputSet)
{
  const fs::path dir = scratch () / "pipeline_full";
  fs::create_directories (dir);
  pcl_ge_test::writeBytes (dir / "envelope.json", "old envelopes");
  pcl_ge_test::writeBytes (dir / "mesh.ply", "old mesh");
  pcl_ge_test::writeBytes (dir / "screenshot.png", "old screenshot");
  const auto before = snapshot (dir);
  const ProgramRun r = run ("pcl_ge_pipeline", "--objects 3 --no-screenshot -q --out " + dir.string (), 100);
  expectFailure (r, "untouched");
  EXPECT_EQ (snapshot (dir), before);
  // Without the limit the set is replaced, and the stale screenshot removed (--no-screenshot).
  const ProgramRun ok = run ("pcl_ge_pipeline", "--objects 3 --no-screenshot -q --out " + dir.string ());
  ASSERT_EQ (ok.code, 0) << ok.err;
  EXPECT_NE (pcl_ge_test::readBytes (dir / "envelope.json"), "old envelopes");
  EXPECT_GT (fs::file_size (dir / "mesh.ply"), 1000u);
  EXPECT_FALSE (fs::exists (dir / "screenshot.png")) << "a screenshot of the old run would be stale";
}

// ---------------------------------------------------------------- silent wrong answers

namespace
{

std::string
extractArgs (const fs::path& scene, const std::string& rest)
{
  return scene.string () + " --map " + smallMap ().string () + " --axis 0 0 1 " + rest + " -o "
         + (scratch () / "x.json").string ();
}

} // namespace

TEST (ProgramRobustness, ExtractRefusesScenesItWouldMisread)
{
  std::vector<std::string> lines = tableTop ();
  const std::string label = "--target-label 2 --label-divisor 10";
  // A float label field, uint8 coordinates: PCL would read them as 0 (phantom points).
  expectFailure (run ("pcl_ge_extract", extractArgs (writeScene ("float_label.pcd", lines, "F"), label)),
                 "'label' is float32");
  std::vector<std::string> small;
  for (int i = 0; i < 5; ++i)
    small.push_back (std::to_string (i) + " 1 2 20");
  expectFailure (run ("pcl_ge_extract", extractArgs (writeScene ("uint8_xyz.pcd", small, "U", "U 1"), label)),
                 "'x' is uint8");
  // One labelled point at 1e30 would move the primitive to 1e27 m.
  lines.push_back ("1e30 0 0.02 20");
  expectFailure (run ("pcl_ge_extract", extractArgs (writeScene ("far_point.pcd", lines), label)),
                 "from the origin");
  lines.pop_back ();
  // A target label no point has: an error naming the labels present, not an empty result.
  expectFailure (run ("pcl_ge_extract", extractArgs (writeScene ("table_top.pcd", lines),
                                                     "--target-label 7 --label-divisor 10")),
                 "labels present: 1, 2");
  // Malformed ASCII data lines, which PCL's reader accepts.
  std::vector<std::string> bad = lines;
  bad[3] = "0.01 0 zz 10";
  expectFailure (run ("pcl_ge_extract", extractArgs (writeScene ("bad_token.pcd", bad), label)), "'zz'");
  bad[3] = "0.01 0";
  expectFailure (run ("pcl_ge_extract", extractArgs (writeScene ("short_line.pcd", bad), label)), "2 values");
  // All-NaN and empty scenes.
  expectFailure (
    run ("pcl_ge_extract", extractArgs (writeScene ("nan.pcd", {"nan nan nan 20", "nan nan nan 20"}), label)),
    "no finite points");
  expectFailure (run ("pcl_ge_extract", extractArgs (writeScene ("empty.pcd", {}), label)), "no points");
  // Empty and directory --target-indices.
  pcl_ge_test::writeBytes (scratch () / "empty_indices.txt", "\n");
  expectFailure (
    run ("pcl_ge_extract", extractArgs (writeScene ("table_top.pcd", lines),
                                        "--target-indices " + (scratch () / "empty_indices.txt").string ())),
    "lists no index");
  expectFailure (run ("pcl_ge_extract", extractArgs (writeScene ("table_top.pcd", lines),
                                                     "--target-indices " + scratch ().string ())),
                 "is a directory");
  // --label-divisor -1 would wrap to 4294967295 and make the whole scene the target.
  expectFailure (run ("pcl_ge_extract", extractArgs (writeScene ("table_top.pcd", lines),
                                                     "--target-label 2 --label-divisor -1")),
                 "--label-divisor");
  // The well-formed scene still works.
  const ProgramRun ok = run ("pcl_ge_extract", extractArgs (writeScene ("table_top.pcd", lines), label));
  EXPECT_EQ (ok.code, 0) << ok.err;
}

TEST (ProgramRobustness, InspectRefusesAPngNamedPcd)
{
  const fs::path fake = scratch () / "image.pcd";
  fs::copy_file (fs::path (PCL_GE_SOURCE_DIR) / "docs" / "envelope.png", fake,
                 fs::copy_options::overwrite_existing);
  const ProgramRun r = run ("pcl_ge_inspect", fake.string ());
  EXPECT_NE (r.code, 0) << r.out;
  EXPECT_NE (r.out.find ("not a PCD file"), std::string::npos) << r.out;
}

// ---------------------------------------------------------------- crashes and absurd sizes

namespace
{

// The small map with one header value replaced and a valid CRC.
fs::path
craftedMap (const std::string& name, const std::string& key, const std::string& value)
{
  std::string data = pcl_ge_test::readBytes (smallMap ());
  std::uint32_t header_len = 0;
  std::memcpy (&header_len, data.data () + 12, 4);
  std::string header = data.substr (16, header_len);
  const std::string needle = "\"" + key + "\":";
  const std::size_t at = header.find (needle);
  EXPECT_NE (at, std::string::npos) << header;
  const std::size_t end = header.find_first_of (",}", at + needle.size ());
  header.replace (at + needle.size (), end - at - needle.size (), value);
  header_len = static_cast<std::uint32_t> (header.size ());
  std::string out = data.substr (0, 12);
  out.append (reinterpret_cast<const char*> (&header_len), 4);
  out += header;
  std::uint32_t old_len = 0;
  std::memcpy (&old_len, data.data () + 12, 4);
  out += data.substr (16 + old_len, data.size () - 16 - old_len - 4);
  const std::uint32_t c = pcl_ge_test::crc32 (out);
  out.append (reinterpret_cast<const char*> (&c), 4);
  const fs::path p = scratch () / name;
  pcl_ge_test::writeBytes (p, out);
  return p;
}

} // namespace

TEST (ProgramRobustness, CraftedCollisionMapsWithAValidCrcAreRefused)
{
  const fs::path scene = writeScene ("table_top.pcd", tableTop ());
  const std::string target
    = " --target-label 2 --label-divisor 10 --axis 0 0 1 -o " + (scratch () / "c.json").string ();
  for (const auto& [key, value, needle] :
       std::vector<std::tuple<std::string, std::string, std::string>>{{"resolution", "1e30", "resolution"},
                                                                      {"resolution", "1e-30", "resolution"},
                                                                      {"margin", "-1e30", "margin"},
                                                                      {"length", "1e30", "gripper"}})
  {
    const fs::path map = craftedMap (key + value + ".gecm", key, value);
    expectFailure (run ("pcl_ge_extract", scene.string () + " --map " + map.string () + target), needle);
  }
}

TEST (ProgramRobustness, AbsurdSizesAreRefusedBeforeAllocating)
{
  const std::string o = " -o " + (scratch () / "absurd.gecm").string ();
  expectFailure (run ("pcl_ge_precompute", "--resolution 100" + o), "--resolution must lie in");
  expectFailure (run ("pcl_ge_precompute", "--resolution 1e-6" + o), "--resolution must lie in");
  // 1e5 radial x 1e5 height samples: a grid of 1e12 postures, refused before any allocation.
  expectFailure (run ("pcl_ge_precompute", "--radial-samples 100000 --height-samples 100000" + o), "samples");
  expectFailure (run ("pcl_ge_precompute", "--gripper " + scratch ().string () + o), "is a directory");
  // A 1e30 m finger, and a 5 m finger at 1 mm: the gripper check and the memory estimate.
  pcl_ge_test::writeBytes (scratch () / "huge_finger.json",
                           "{\"finger\": {\"base\": [0.0, 0.035, 0.0], \"length\": 1e30, \"thickness\": "
                           "0.025, \"width\": 0.04}, \"name\": \"huge\", \"palm\": {\"center\": [0.0, 0.0, "
                           "-0.04], \"size\": [0.09, 0.09, 0.08]}, \"q_open\": 1.0}");
  expectFailure (run ("pcl_ge_precompute", "--gripper " + (scratch () / "huge_finger.json").string () + o),
                 "exceeds");
  pcl_ge_test::writeBytes (scratch () / "long_finger.json",
                           "{\"finger\": {\"base\": [0.0, 0.035, 0.0], \"length\": 5, \"thickness\": "
                           "0.025, \"width\": 0.04}, \"name\": \"long\", \"palm\": {\"center\": [0.0, 0.0, "
                           "-0.04], \"size\": [0.09, 0.09, 0.08]}, \"q_open\": 1.0}");
  expectFailure (run ("pcl_ge_precompute",
                      "--resolution 0.001 --gripper " + (scratch () / "long_finger.json").string () + o),
                 "memory budget");
  const fs::path sim = simulatedScene ();
  const std::string fuse = "--pcd-dir " + sim.string () + " --poses " + (sim / "poses.txt").string ()
                           + " -q -o " + (scratch () / "absurd").string ();
  expectFailure (run ("pcl_ge_fuse", fuse + " --voxel 1e-4"), "--voxel must lie in");
  expectFailure (run ("pcl_ge_fuse", fuse + " --threads 100000"), "--threads");
  expectFailure (run ("pcl_ge_fuse", fuse + " --threads -5"), "--threads");
  expectFailure (run ("pcl_ge_fuse", fuse + " --memory-budget-mb -5"), "--memory-budget-mb");
  expectFailure (
    run ("pcl_ge_pipeline", "--resolution 5 --no-screenshot --out " + (scratch () / "p").string ()),
    "--resolution must lie in");
  expectFailure (run ("pcl_ge_pipeline", "--stride 0 --no-screenshot --out " + (scratch () / "p").string ()),
                 "--stride");
  expectFailure (
    run ("pcl_ge_pipeline", "--up 1e30 1e30 1e30 --no-screenshot --out " + (scratch () / "p").string ()),
    "too long to normalise");
  // An axis whose norm overflows float: an option error, not an uncaught exception.
  expectFailure (run ("pcl_ge_extract", writeScene ("table_top.pcd", tableTop ()).string () + " --map "
                                          + smallMap ().string ()
                                          + " --target-label 2 --label-divisor 10 --axis 1e30 1e30 1e30 -o "
                                          + (scratch () / "a.json").string ()),
                 "too long to normalise");
  // The viewer on a 150-byte PLY whose header declares 2e9 vertices.
  pcl_ge_test::writeBytes (
    scratch () / "huge.ply",
    "ply\nformat binary_little_endian 1.0\nelement vertex 2000000000\nproperty float x\n"
    "property float y\nproperty float z\nend_header\n");
  if (fs::exists (kBin + "pcl_ge_viewer"))
    expectFailure (run ("pcl_ge_viewer", "--mesh " + (scratch () / "huge.ply").string () + " --screenshot "
                                           + (scratch () / "v.png").string ()),
                   "cut short");
}

TEST (ProgramRobustness, EnvelopeFileWithAnAbsurdMapResolutionIsRefused)
{
  pcl::GraspEnvelopeSet set;
  set.map_resolution = 0.01f;
  nlohmann::json j = nlohmann::json::parse (set.toJson ());
  pcl::GraspEnvelopeSet read;
  ASSERT_TRUE (read.fromJson (j.dump ())) << read.getLastError ();
  j["map_resolution"] = 1e300;
  EXPECT_FALSE (read.fromJson (j.dump ()));
  EXPECT_NE (read.getLastError ().find ("map_resolution"), std::string::npos) << read.getLastError ();
  j["map_resolution"] = 5.0;
  EXPECT_FALSE (read.fromJson (j.dump ()));
}

TEST (ProgramRobustness, FuseRefusesAbsurdIntrinsics)
{
  const fs::path dir = scratch () / "depth_intrinsics";
  fs::create_directories (dir);
  const std::string base = "--depth-dir " + dir.string () + " --static-camera -q -o " + (dir / "v").string ();
  expectFailure (run ("pcl_ge_fuse", base + " --intrinsics 1e-30 1e-30 320 240"),
                 "--intrinsics must lie in [1, 1e+06]");
}

TEST (ProgramRobustness, OutputsNamingAnInputAreRefusedAndTheInputSurvives)
{
  const fs::path sim = simulatedScene ();
  const fs::path mesh = scratch () / "input_mesh.ply";
  fs::copy_file (sim / "scene_mesh.ply", mesh, fs::copy_options::overwrite_existing);
  const std::string before = pcl_ge_test::readBytes (mesh);
  if (fs::exists (kBin + "pcl_ge_viewer"))
  {
    expectFailure (run ("pcl_ge_viewer", "--mesh " + mesh.string () + " --screenshot " + mesh.string ()),
                   "is the input --mesh");
    // The same file through "..": still the input.
    expectFailure (run ("pcl_ge_viewer", "--mesh " + mesh.string () + " --screenshot " + scratch ().string ()
                                           + "/../" + scratch ().filename ().string () + "/input_mesh.ply"),
                   "is the input --mesh");
    EXPECT_EQ (pcl_ge_test::readBytes (mesh), before);
  }
  // pcl_ge_fuse whose PREFIX.ply would be its --poses file.
  const fs::path poses = scratch () / "trajectory.ply";
  fs::copy_file (sim / "poses.txt", poses, fs::copy_options::overwrite_existing);
  expectFailure (run ("pcl_ge_fuse", "--pcd-dir " + sim.string () + " --poses " + poses.string () + " -q -o "
                                       + (scratch () / "trajectory").string ()),
                 "is the input --poses");
}

TEST (ProgramRobustness, CollisionMapLookupOfFarPointsIsSafe)
{
  pcl::CollisionMap map;
  ASSERT_TRUE (map.load (smallMap ().string ())) << map.getLastError ();
  std::uint32_t key = 0;
  int t = 0;
  EXPECT_TRUE (map.lookup (Eigen::Vector3f (0.05f, 0.02f, 0.f), key, t));
  // Beyond int's range once divided by the resolution: must not wrap to a negative ring.
  for (const float far : {1e12f, 1e30f, -1e30f, std::numeric_limits<float>::max ()})
  {
    EXPECT_FALSE (map.lookup (Eigen::Vector3f (far, 0.f, 0.f), key, t)) << far;
    EXPECT_FALSE (map.lookup (Eigen::Vector3f (0.f, 0.f, far), key, t)) << far;
  }
  EXPECT_FALSE (map.lookup (Eigen::Vector3f (std::nanf (""), 0.f, 0.f), key, t));
}

TEST (ProgramRobustness, LoadersGivenADirectoryNameIt)
{
  pcl::CollisionMap map;
  EXPECT_FALSE (map.load (scratch ().string ()));
  EXPECT_NE (map.getLastError ().find ("is a directory"), std::string::npos) << map.getLastError ();
  pcl::GraspEnvelopeSet set;
  EXPECT_FALSE (set.load (scratch ().string ()));
  EXPECT_NE (set.getLastError ().find ("is a directory"), std::string::npos) << set.getLastError ();
  pcl::GripperModel gripper;
  EXPECT_FALSE (gripper.loadPresetOrFile (scratch ().string ()));
  EXPECT_NE (gripper.getLastError ().find ("is a directory"), std::string::npos) << gripper.getLastError ();
}
