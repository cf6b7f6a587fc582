// Running the project's programs from tests: one process with a time limit, its exit code and
// its captured output.
#pragma once

#include <string>

namespace pcl_ge_test
{

/** \brief What one program run gave. */
struct ProgramRun
{
  int code = -1;   ///< exit status; -1 when killed by a signal (the time limit included)
  std::string out; ///< standard output
  std::string err; ///< standard error
};

/** \brief Runs build/bin/<program> with \a args (a shell word list) under `timeout`, capturing
 * stdout and stderr through files in a per-process folder build/test_scratch/<suite>_<pid>
 * (ctest runs the tests of one file in parallel processes). No input may hang it: the time
 * limit turns a hang into code -1 or 124. */
ProgramRun runProgram (const std::string& suite, const std::string& program, const std::string& args,
                       int timeout_seconds = 120);

/** \brief runProgram() that sends \a signal (e.g. SIGINT) to the program \a after_seconds after
 * its start (then SIGKILL after \a timeout_seconds more); code is the program's own exit status
 * (-1 when the signal or SIGKILL ended it). */
ProgramRun runProgramInterrupted (const std::string& suite, const std::string& program,
                                  const std::string& args, double after_seconds, int signal,
                                  int timeout_seconds = 120);

/** \brief The per-process folder build/test_scratch/<suite>_<pid> (created on first use) that
 * runProgram() captures into, for a suite's other outputs too. */
std::string processScratch (const std::string& suite);

/** \brief The whole contents of a file (empty when it cannot be read). */
std::string readText (const std::string& path);

} // namespace pcl_ge_test
