// The programs on hostile conditions and inputs: a full disk (a file-size limit), outputs that
// would overwrite inputs, crafted files, absurd options. Each program must fail with a message
// naming the problem and a non-zero exit, never crash, and leave its old outputs untouched.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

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

std::string
slurp (const fs::path& p)
{
  std::ifstream f (p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf ();
  return s.str ();
}

void
spit (const fs::path& p, const std::string& text)
{
  std::ofstream f (p, std::ios::binary);
  f << text;
}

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
  r.out = slurp (out);
  r.err = slurp (err);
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
      files[fs::relative (e.path (), dir).string ()] = slurp (e.path ());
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
  spit (p, text);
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
  const std::string before = slurp (map);
  ASSERT_GT (before.size (), 100000u);
  const ProgramRun r = run (
    "pcl_ge_precompute", "--resolution 0.01 --primitive sphere " + kSmallGrid + " -o " + map.string (), 64);
  expectFailure (r, "keep.gecm");
  EXPECT_NE (r.err.find ("failed"), std::string::npos) << r.err;
  EXPECT_EQ (slurp (map), before) << "the old map must survive a failed write";
  for (const auto& e : fs::directory_iterator (scratch ()))
    EXPECT_EQ (e.path ().filename ().string ().find (".keep.gecm"), std::string::npos)
      << "temporary left: " << e.path ();
}

TEST (ProgramRobustness, ExtractOnAFullDiskKeepsTheOldEnvelopeFile)
{
  const fs::path scene = writeScene ("table_top.pcd", tableTop ());
  const fs::path out = scratch () / "keep.json";
  spit (out, "{\"the\": \"old envelopes\"}\n");
  const ProgramRun r = run ("pcl_ge_extract",
                            scene.string () + " --map " + smallMap ().string ()
                              + " --target-label 2 --label-divisor 10 --axis 0 0 1 -o " + out.string (),
                            1);
  expectFailure (r, "cannot write");
  EXPECT_EQ (slurp (out), "{\"the\": \"old envelopes\"}\n");
}

TEST (ProgramRobustness, FuseOnAFullDiskKeepsTheOldVolumeAndMeshPair)
{
  const fs::path sim = simulatedScene ();
  const std::string prefix = (scratch () / "fz").string ();
  spit (prefix + ".tsdf", "old volume");
  spit (prefix + ".ply", "old mesh");
  const ProgramRun r = run (
    "pcl_ge_fuse",
    "--pcd-dir " + sim.string () + " --poses " + (sim / "poses.txt").string () + " -q -o " + prefix, 200);
  expectFailure (r, "untouched");
  EXPECT_EQ (slurp (prefix + ".tsdf"), "old volume");
  EXPECT_EQ (slurp (prefix + ".ply"), "old mesh");
}

TEST (ProgramRobustness, SimulateOnAFullDiskLeavesTheFolderAsItWas)
{
  const fs::path dir = scratch () / "sim_full";
  fs::create_directories (dir);
  spit (dir / "poses.txt", "old poses\n");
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
  spit (dir / "envelope.json", "old envelopes");
  spit (dir / "mesh.ply", "old mesh");
  spit (dir / "screenshot.png", "old screenshot");
  const auto before = snapshot (dir);
  const ProgramRun r = run ("pcl_ge_pipeline", "--objects 3 --no-screenshot -q --out " + dir.string (), 100);
  expectFailure (r, "untouched");
  EXPECT_EQ (snapshot (dir), before);
  // Without the limit the set is replaced, and the stale screenshot removed (--no-screenshot).
  const ProgramRun ok = run ("pcl_ge_pipeline", "--objects 3 --no-screenshot -q --out " + dir.string ());
  ASSERT_EQ (ok.code, 0) << ok.err;
  EXPECT_NE (slurp (dir / "envelope.json"), "old envelopes");
  EXPECT_GT (fs::file_size (dir / "mesh.ply"), 1000u);
  EXPECT_FALSE (fs::exists (dir / "screenshot.png")) << "a screenshot of the old run would be stale";
}
