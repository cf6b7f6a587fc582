// pcl_ge_pipeline as a program: the default run's outputs (envelope JSON, mesh, a screenshot
// that is not blank — rendered under Xvfb in CI), the README's PCD example, and bad input.
#include <pcl_grasp_envelope/envelope/grasp_envelope_set.h>
#include <pcl_grasp_envelope/visualization/grasp_envelope_visualizer.h>

#include <pcl/io/ply_io.h>

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <string>
#include <support/test_data_path.h>
#include <sys/wait.h>
#include <vtkImageData.h>
#include <vtkPNGReader.h>
#include <vtkSmartPointer.h>

namespace fs = std::filesystem;

namespace
{

int
run (const std::string& command, std::string& output)
{
  output.clear ();
  FILE* pipe = popen ((command + " 2>&1").c_str (), "r");
  if (!pipe)
    return -1;
  char buffer[4096];
  while (std::fgets (buffer, sizeof (buffer), pipe))
    output += buffer;
  const int status = pclose (pipe);
  return WIFEXITED (status) ? WEXITSTATUS (status) : -1;
}

std::string
pipelineProgram ()
{
  return (fs::path (PCL_GE_BINARY_DIR) / "bin" / "pcl_ge_pipeline").string ();
}

std::string
outputDir (const std::string& name)
{
  const fs::path dir = fs::path (PCL_GE_BINARY_DIR) / "test_output" / "pipeline" / name;
  fs::remove_all (dir);
  return dir.string ();
}

/** Variance over all channels of a PNG; false when it cannot be read. */
bool
pngVariance (const std::string& path, double& variance, int& width)
{
  auto reader = vtkSmartPointer<vtkPNGReader>::New ();
  if (!reader->CanReadFile (path.c_str ()))
    return false;
  reader->SetFileName (path.c_str ());
  reader->Update ();
  vtkImageData* image = reader->GetOutput ();
  int dims[3];
  image->GetDimensions (dims);
  width = dims[0];
  const int channels = image->GetNumberOfScalarComponents ();
  const auto* px = static_cast<const unsigned char*> (image->GetScalarPointer ());
  const std::size_t n = static_cast<std::size_t> (dims[0]) * dims[1] * channels;
  double sum = 0.0, sum2 = 0.0;
  for (std::size_t i = 0; i < n; ++i)
  {
    sum += px[i];
    sum2 += static_cast<double> (px[i]) * px[i];
  }
  const double mean = sum / n;
  variance = sum2 / n - mean * mean;
  return true;
}

#define PCL_GE_REQUIRE_PROGRAM()                                                                             \
  do                                                                                                         \
  {                                                                                                          \
    if (!fs::exists (pipelineProgram ()))                                                                    \
      GTEST_SKIP () << "not built: " << pipelineProgram ();                                                  \
  } while (0)

} // namespace

TEST (PipelineProgram, DefaultRunWritesEnvelopeMeshAndScreenshot)
{
  PCL_GE_REQUIRE_PROGRAM ();
  std::string why;
  const bool display = pcl::GraspEnvelopeVisualizer::isDisplayAvailable (&why);
  const std::string dir = outputDir ("default");
  std::string out;
  ASSERT_EQ (run (pipelineProgram () + " --out " + dir + (display ? "" : " --no-screenshot"), out), 0) << out;
  // The summary names the envelopes and the stages.
  EXPECT_NE (out.find ("rank"), std::string::npos) << out;
  EXPECT_NE (out.find ("stage times"), std::string::npos) << out;

  pcl::GraspEnvelopeSet set;
  ASSERT_TRUE (set.load (dir + "/envelope.json")) << set.getLastError ();
  ASSERT_FALSE (set.envelopes.empty ());
  EXPECT_GT (set.envelopes.front ().quality, 0u);
  EXPECT_FLOAT_EQ (set.map_resolution, 0.01f);

  pcl::PolygonMesh mesh;
  ASSERT_GE (pcl::io::loadPLYFile (dir + "/mesh.ply", mesh), 0);
  EXPECT_GT (mesh.polygons.size (), 1000u);

  if (!display)
    GTEST_SKIP () << "no X server for the screenshot: " << why;
  double variance = 0.0;
  int width = 0;
  ASSERT_TRUE (pngVariance (dir + "/screenshot.png", variance, width));
  EXPECT_GT (width, 100);
  EXPECT_GT (variance, 200.0) << "the screenshot looks blank";
}

TEST (PipelineProgram, RealPCDSequenceRunsEndToEnd)
{
  PCL_GE_REQUIRE_PROGRAM ();
  PCL_GE_REQUIRE_DATA ("pcl_test_clouds/grabber_sequence");
  const std::string dir = outputDir ("pcd");
  std::string out;
  ASSERT_EQ (run (pipelineProgram () + " --quiet --no-screenshot --pcd-dir "
                    + pcl_ge_test::dataPath ("pcl_test_clouds/grabber_sequence") + " --out " + dir,
                  out),
             0)
    << out;
  EXPECT_TRUE (fs::exists (dir + "/envelope.json"));
  EXPECT_TRUE (fs::exists (dir + "/mesh.ply"));
  pcl::GraspEnvelopeSet set;
  EXPECT_TRUE (set.load (dir + "/envelope.json")) << set.getLastError ();
}

TEST (PipelineProgram, BadInputGivesAClearErrorAndNonZeroExit)
{
  PCL_GE_REQUIRE_PROGRAM ();
  const std::string dir = outputDir ("bad");
  const std::string missing = (fs::path (PCL_GE_BINARY_DIR) / "no_such_frames_dir").string ();
  const std::string empty = outputDir ("empty_frames");
  fs::create_directories (empty);
  struct Case
  {
    std::string args, expected;
  };
  const Case cases[] = {
    {"--pcd-dir " + missing, missing},
    {"--depth-dir " + missing + " --intrinsics 585 585 320 240 640 480", missing},
    {"--pcd-dir " + empty, "no frames"},
    {"--depth-dir " + empty, "--intrinsics"},
    {"--openni2 '#9'", "OpenNI2"},
    {"--target-label 42", "target label 42 not found"},
    {"--target-near 9 9 9", "no object near"},
    {"--target-near 1 2", "--target-near takes 3 numbers"},
    {"--pcd-dir a --depth-dir b", "one source"},
    {"--envelopes 0", "at least 1"},
    {"--no-such-option", "unrecognised"},
    {"--gripper no_such_gripper", "gripper"},
  };
  for (const auto& c : cases)
  {
    std::string out;
    const int code = run (pipelineProgram () + " --quiet --no-screenshot --out " + dir + " " + c.args, out);
    EXPECT_NE (code, 0) << c.args << "\n" << out;
    EXPECT_NE (out.find (c.expected), std::string::npos) << c.args << ": expected '" << c.expected << "' in\n"
                                                         << out;
    EXPECT_EQ (out.find ("terminate called"), std::string::npos) << out;
  }
  std::string out;
  EXPECT_EQ (run (pipelineProgram () + " --help", out), 0);
  EXPECT_NE (out.find ("--pcd-dir"), std::string::npos);
}
