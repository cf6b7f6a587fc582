// Ctrl-C in the programs: SIGINT or SIGTERM stops the work at its next check, exit code 130,
// a message saying so, and no output or temporary file written (an existing output untouched).
#include <gtest/gtest.h>

#include <csignal>
#include <filesystem>
#include <fstream>

#include "support/file_bytes.h"
#include "support/program_run.h"

namespace fs = std::filesystem;

namespace
{

// Every file in dir.
std::vector<std::string>
filesIn (const fs::path& dir)
{
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator (dir))
    names.push_back (e.path ().filename ().string ());
  return names;
}

} // namespace

TEST (ProgramInterrupt, PrecomputeStopsOnSigintAndLeavesTheOldMap)
{
  for (int signal : {SIGINT, SIGTERM})
  {
    const fs::path dir
      = fs::path (pcl_ge_test::processScratch ("interrupt")) / ("precompute_" + std::to_string (signal));
    fs::remove_all (dir);
    fs::create_directories (dir);
    const fs::path out = dir / "map.cmap";
    pcl_ge_test::writeBytes (out, "the old map");
    // a fine map of the default grid, interrupted after one second (measured on 2 idle cores:
    // 0.004 m takes about 2.5 s with the threaded precompute, 0.0025 m about 4 times longer)
    const auto run = pcl_ge_test::runProgramInterrupted (
      "interrupt", "pcl_ge_precompute", "--resolution 0.0025 --memory-budget-mb 20000 -o " + out.string (),
      1.0, signal);
    EXPECT_EQ (run.code, 130) << run.err;
    EXPECT_NE (run.err.find ("interrupted; " + out.string () + " not written"), std::string::npos) << run.err;
    EXPECT_EQ (pcl_ge_test::readBytes (out), "the old map");
    EXPECT_EQ (filesIn (dir), std::vector<std::string>{"map.cmap"}); // no temporary left
  }
}
