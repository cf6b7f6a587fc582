#include "support/program_run.h"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <sys/wait.h>
#include <unistd.h>

#include "support/file_bytes.h"

namespace fs = std::filesystem;

namespace
{

// Runs \a cmd through the shell; its exit code (−1 when it did not exit) and what it wrote to
// the files \a out and \a err.
pcl_ge_test::ProgramRun
runShell (const std::string& cmd, const fs::path& out, const fs::path& err)
{
  const int status = std::system (cmd.c_str ());
  pcl_ge_test::ProgramRun r;
  r.code = WIFEXITED (status) ? WEXITSTATUS (status) : -1;
  r.out = pcl_ge_test::readText (out.string ());
  r.err = pcl_ge_test::readText (err.string ());
  return r;
}

} // namespace

std::string
pcl_ge_test::readText (const std::string& path)
{
  return readBytes (path);
}

std::string
pcl_ge_test::processScratch (const std::string& suite)
{
  const fs::path dir
    = fs::path (PCL_GE_BINARY_DIR) / "test_scratch" / (suite + "_" + std::to_string (::getpid ()));
  fs::create_directories (dir);
  return dir.string ();
}

pcl_ge_test::ProgramRun
pcl_ge_test::runProgramInterrupted (const std::string& suite, const std::string& program,
                                    const std::string& args, double after_seconds, int signal,
                                    int timeout_seconds)
{
  static std::map<std::string, int> counters;
  const fs::path dir = processScratch (suite);
  const int n = ++counters[suite];
  const fs::path out = dir / ("interrupted" + std::to_string (n) + ".out");
  const fs::path err = dir / ("interrupted" + std::to_string (n) + ".err");
  // --preserve-status: timeout exits with the program's status, not 124; --foreground: the
  // signal goes to the program once (without it timeout also signals its own process group,
  // and the program sees a second signal, which ends it at once without its message)
  const std::string cmd = "timeout --foreground --preserve-status -s " + std::to_string (signal) + " -k "
                          + std::to_string (timeout_seconds) + " " + std::to_string (after_seconds) + " "
                          + PCL_GE_BINARY_DIR + "/bin/" + program + " " + args + " > " + out.string ()
                          + " 2> " + err.string ();
  // a program ended by the signal itself also gives 128 + the signal here: tell them apart by
  // what the program printed
  return runShell (cmd, out, err);
}

pcl_ge_test::ProgramRun
pcl_ge_test::runProgram (const std::string& suite, const std::string& program, const std::string& args,
                         int timeout_seconds)
{
  static std::map<std::string, int> counters;
  const fs::path dir
    = fs::path (PCL_GE_BINARY_DIR) / "test_scratch" / (suite + "_" + std::to_string (::getpid ()));
  fs::create_directories (dir);
  const int n = ++counters[suite];
  const fs::path out = dir / ("run" + std::to_string (n) + ".out");
  const fs::path err = dir / ("run" + std::to_string (n) + ".err");
  const std::string cmd = "timeout " + std::to_string (timeout_seconds) + " " + PCL_GE_BINARY_DIR + "/bin/"
                          + program + " " + args + " > " + out.string () + " 2> " + err.string ();
  return runShell (cmd, out, err);
}
