// AtomicOutputSet and checkWrittenFile: outputs complete or untouched, files cut short by a
// file-size limit (the stand-in for a full disk) refused, and the memory budget check.
#include <pcl_grasp_envelope/common/atomic_file.h>
#include <pcl_grasp_envelope/common/memory_budget.h>

#include <gtest/gtest.h>

#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include "support/file_bytes.h"
#include "support/test_data_path.h"

namespace fs = std::filesystem;
using pcl::grasp_envelope::AtomicOutputSet;
using pcl::grasp_envelope::checkWrittenFile;
using pcl::grasp_envelope::writeFileAtomically;

namespace
{

// Files in \a dir besides the given ones (temporaries left behind).
std::size_t
countFiles (const fs::path& dir)
{
  std::size_t n = 0;
  for (const auto& e : fs::directory_iterator (dir))
    n += e.is_regular_file ();
  return n;
}

// A binary PLY of \a vertices float xyz vertices and one triangle.
std::string
binaryPly (int vertices)
{
  std::string s = "ply\nformat binary_little_endian 1.0\nelement vertex " + std::to_string (vertices)
                  + "\nproperty float x\nproperty float y\nproperty float z\nelement face 1\n"
                    "property list uchar int vertex_indices\nend_header\n";
  s.append (static_cast<std::size_t> (vertices) * 12, '\0');
  s.push_back (3);
  s.append (12, '\0');
  return s;
}

// Runs \a body in a child process whose files may not grow beyond \a limit bytes (SIGXFSZ
// ignored, so writes fail with EFBIG as on a full disk); the child's exit code.
template <typename F>
int
inChildWithFileSizeLimit (rlim_t limit, F body)
{
  const pid_t pid = ::fork ();
  if (pid == 0)
  {
    std::signal (SIGXFSZ, SIG_IGN);
    struct rlimit rl = {limit, limit};
    ::setrlimit (RLIMIT_FSIZE, &rl);
    ::_exit (body () ? 0 : 1);
  }
  int status = 0;
  ::waitpid (pid, &status, 0);
  return WIFEXITED (status) ? WEXITSTATUS (status) : -1;
}

} // namespace

TEST (AtomicOutputSet, WritesAndReplacesAllOutputs)
{
  const fs::path dir = fs::path (pcl_ge_test::scratchDirectory ("atomic_file", "atomic_replace"));
  pcl_ge_test::writeBytes (dir / "a.json", "old a");
  AtomicOutputSet set;
  std::string error;
  ASSERT_TRUE (set.write ((dir / "a.json").string (), "new a", &error)) << error;
  ASSERT_TRUE (set.write ((dir / "b.txt").string (), "new b", &error)) << error;
  EXPECT_EQ (pcl_ge_test::readBytes (dir / "a.json"), "old a") << "nothing changes before commit";
  ASSERT_TRUE (set.commit (&error)) << error;
  EXPECT_EQ (pcl_ge_test::readBytes (dir / "a.json"), "new a");
  EXPECT_EQ (pcl_ge_test::readBytes (dir / "b.txt"), "new b");
  EXPECT_EQ (countFiles (dir), 2u) << "no temporary or backup left";
}

TEST (AtomicOutputSet, IncompleteMemberLeavesEveryOldOutputUntouched)
{
  const fs::path dir = fs::path (pcl_ge_test::scratchDirectory ("atomic_file", "atomic_incomplete"));
  pcl_ge_test::writeBytes (dir / "envelope.json", "old json");
  pcl_ge_test::writeBytes (dir / "mesh.ply", binaryPly (4));
  const std::string old_mesh = pcl_ge_test::readBytes (dir / "mesh.ply");
  AtomicOutputSet set;
  std::string error;
  ASSERT_TRUE (set.write ((dir / "envelope.json").string (), "new json", &error));
  // The mesh writer "succeeded" but the disk filled: the file ends inside the vertex list.
  const std::string cut = binaryPly (100).substr (0, 300);
  pcl_ge_test::writeBytes (set.add ((dir / "mesh.ply").string ()), cut);
  EXPECT_FALSE (set.commit (&error));
  EXPECT_NE (error.find ("mesh.ply"), std::string::npos) << error;
  EXPECT_NE (error.find ("cut short"), std::string::npos) << error;
  EXPECT_EQ (pcl_ge_test::readBytes (dir / "envelope.json"), "old json");
  EXPECT_EQ (pcl_ge_test::readBytes (dir / "mesh.ply"), old_mesh);
  EXPECT_EQ (countFiles (dir), 2u) << "the temporaries are removed";
}

TEST (AtomicOutputSet, RemoveOnCommitAndDiscard)
{
  const fs::path dir = fs::path (pcl_ge_test::scratchDirectory ("atomic_file", "atomic_remove"));
  pcl_ge_test::writeBytes (dir / "screenshot.png", "stale");
  {
    AtomicOutputSet set;
    ASSERT_TRUE (set.write ((dir / "envelope.json").string (), "{}"));
    set.removeOnCommit ((dir / "screenshot.png").string ());
    // destroyed without commit: nothing changes, temporaries removed
  }
  EXPECT_TRUE (fs::exists (dir / "screenshot.png"));
  EXPECT_FALSE (fs::exists (dir / "envelope.json"));
  EXPECT_EQ (countFiles (dir), 1u);
  AtomicOutputSet set;
  ASSERT_TRUE (set.write ((dir / "envelope.json").string (), "{}"));
  set.removeOnCommit ((dir / "screenshot.png").string ());
  ASSERT_TRUE (set.commit ());
  EXPECT_FALSE (fs::exists (dir / "screenshot.png"));
}

TEST (AtomicOutputSet, FileSizeLimitIsAWriteErrorAndTheOldFileSurvives)
{
  const fs::path dir = fs::path (pcl_ge_test::scratchDirectory ("atomic_file", "atomic_fsize"));
  const fs::path out = dir / "map.gecm";
  pcl_ge_test::writeBytes (out, "the good old map");
  const int code = inChildWithFileSizeLimit (1024,
                                             [&]
                                             {
                                               std::string error;
                                               const bool ok = writeFileAtomically (
                                                 out.string (), std::string (10000, 'x'), &error);
                                               return !ok && error.find ("failed after") != std::string::npos;
                                             });
  EXPECT_EQ (code, 0) << "the write must fail with a message";
  EXPECT_EQ (pcl_ge_test::readBytes (out), "the good old map");
  EXPECT_EQ (countFiles (dir), 1u);
}

TEST (CheckWrittenFile, RecognisesCompleteAndCutFiles)
{
  const fs::path dir = fs::path (pcl_ge_test::scratchDirectory ("atomic_file", "atomic_check"));
  std::string error;
  pcl_ge_test::writeBytes (dir / "ok.ply", binaryPly (10));
  EXPECT_TRUE (checkWrittenFile ((dir / "ok.ply").string (), &error)) << error;
  const std::string full = binaryPly (10);
  pcl_ge_test::writeBytes (dir / "cut.ply", full.substr (0, full.size () - 1));
  EXPECT_FALSE (checkWrittenFile ((dir / "cut.ply").string (), &error));
  // A header declaring 2e9 vertices in a 150-byte file.
  pcl_ge_test::writeBytes (
    dir / "huge.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 2000000000\nproperty float x\n"
                      "property float y\nproperty float z\nend_header\n");
  EXPECT_FALSE (checkWrittenFile ((dir / "huge.ply").string (), &error));
  const std::string pcd_header = "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 3\n"
                                 "HEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\nDATA ";
  pcl_ge_test::writeBytes (dir / "ok.pcd", pcd_header + "binary\n" + std::string (36, '\0'));
  EXPECT_TRUE (checkWrittenFile ((dir / "ok.pcd").string (), &error)) << error;
  pcl_ge_test::writeBytes (dir / "cut.pcd", pcd_header + "binary\n" + std::string (35, '\0'));
  EXPECT_FALSE (checkWrittenFile ((dir / "cut.pcd").string (), &error));
  pcl_ge_test::writeBytes (dir / "ascii.pcd", pcd_header + "ascii\n1 2 3\n4 5 6\n");
  EXPECT_FALSE (checkWrittenFile ((dir / "ascii.pcd").string (), &error));
  const std::string png_start ("\x89PNG\r\n\x1a\n", 8);
  const std::string iend ("\0\0\0\0IEND\xae\x42\x60\x82", 12);
  pcl_ge_test::writeBytes (dir / "ok.png", png_start + std::string (40, 'd') + iend);
  EXPECT_TRUE (checkWrittenFile ((dir / "ok.png").string (), &error)) << error;
  pcl_ge_test::writeBytes (dir / "cut.png", png_start + std::string (40, 'd'));
  EXPECT_FALSE (checkWrittenFile ((dir / "cut.png").string (), &error));
  EXPECT_NE (error.find ("IEND"), std::string::npos) << error;
  EXPECT_FALSE (checkWrittenFile ((dir / "missing.json").string (), &error));
}

TEST (MemoryBudget, EstimateOverTheBudgetNamesItAndHowToRaiseIt)
{
  std::string error;
  EXPECT_TRUE (
    pcl::grasp_envelope::checkMemoryEstimate (1e6, 2 << 20, "a small thing", "--memory-budget-mb"));
  EXPECT_FALSE (pcl::grasp_envelope::checkMemoryEstimate (7.2e9, 0, "the 60000 x 60000 depth image",
                                                          "--memory-budget-mb", &error));
  EXPECT_NE (error.find ("4096 MiB"), std::string::npos) << error;
  EXPECT_NE (error.find ("--memory-budget-mb"), std::string::npos) << error;
  EXPECT_FALSE (pcl::grasp_envelope::checkMemoryEstimate (1.0 / 0.0, 0, "x", "", &error));
}
