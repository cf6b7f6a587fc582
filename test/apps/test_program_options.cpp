// The programs' shared command-line layer (apps/common): negative numbers as option values,
// automatic refusals, the value checks; then every program as a process: negative components
// accepted, bad values refused with a message naming the option and a non-zero exit.
#include <pcl_grasp_envelope/io/depth_image.h>
#include <pcl_grasp_envelope/io/intrinsics_io.h>
#include <pcl_grasp_envelope/io/pose_io.h>

#include <pcl/conversions.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <support/test_data_path.h>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>

#include "common/program_options.h"

namespace po = boost::program_options;
namespace fs = std::filesystem;
namespace apps = pcl::grasp_envelope::apps;

namespace
{

// ------------------------------------------------------------------ in-process parsing

struct Options
{
  std::vector<float> near;
  float height_min = 0.f;
  std::size_t envelopes = 5;
  std::string out, scene;
  std::vector<std::string> words;
  int top = 1;
  po::options_description description;
  po::positional_options_description positional;
  po::variables_map vm;

  Options ()
  {
    description.add_options () ("help,h", "") ("target-near", po::value (&near)->multitoken (), "") (
      "height-min", po::value (&height_min), "") ("envelopes,n", po::value (&envelopes), "") (
      "out,o", po::value (&out), "") ("scene", po::value (&scene), "") (
      "intrinsics", po::value (&words)->multitoken (), "") ("top", po::value (&top), "") ("quiet,q", "");
    positional.add ("scene", 1);
  }

  // Parses \a args; the message printed on failure goes to \a err.
  bool parse (const std::vector<std::string>& args, std::string* err = nullptr)
  {
    std::vector<std::string> storage = {"prog"};
    storage.insert (storage.end (), args.begin (), args.end ());
    std::vector<char*> argv;
    for (auto& s : storage)
      argv.push_back (s.data ());
    testing::internal::CaptureStderr ();
    const bool ok = apps::parseCommandLine ("prog", static_cast<int> (argv.size ()), argv.data (),
                                            description, vm, &positional);
    const std::string text = testing::internal::GetCapturedStderr ();
    if (err)
      *err = text;
    return ok;
  }
};

TEST (ProgramOptions, NegativeVectorComponentsAreValues)
{
  Options o;
  ASSERT_TRUE (o.parse ({"--target-near", "1.017", "0.191", "-0.2385", "-o", "x"}));
  EXPECT_EQ (o.near, (std::vector<float>{1.017f, 0.191f, -0.2385f}));
  EXPECT_EQ (o.out, "x"); // short options after the vector still work

  Options all_negative;
  ASSERT_TRUE (all_negative.parse ({"scene.pcd", "--target-near", "-1", "-2e-1", "-.5", "-q"}));
  EXPECT_EQ (all_negative.near, (std::vector<float>{-1.f, -0.2f, -0.5f}));
  EXPECT_EQ (all_negative.scene, "scene.pcd");
  EXPECT_EQ (all_negative.vm.count ("quiet"), 1u);

  Options adjacent;
  ASSERT_TRUE (adjacent.parse ({"--target-near=-1", "2", "-3"}));
  EXPECT_EQ (adjacent.near, (std::vector<float>{-1.f, 2.f, -3.f}));

  Options abbreviated; // boost's unambiguous prefixes keep working
  ASSERT_TRUE (abbreviated.parse ({"--target-n", "1", "-2", "3"}));
  EXPECT_EQ (abbreviated.near, (std::vector<float>{1.f, -2.f, 3.f}));

  Options words; // a vector of words takes negative numbers too
  ASSERT_TRUE (words.parse ({"--intrinsics", "585", "-585", "320", "240"}));
  EXPECT_EQ (words.words, (std::vector<std::string>{"585", "-585", "320", "240"}));
}

TEST (ProgramOptions, NegativeScalarsAreValues)
{
  Options o;
  ASSERT_TRUE (o.parse ({"--height-min", "-0.1", "-n", "3", "--top", "-3"}));
  EXPECT_FLOAT_EQ (o.height_min, -0.1f);
  EXPECT_EQ (o.envelopes, 3u);
  EXPECT_EQ (o.top, -3); // a signed option gets its value; the program's range check refuses it
  Options eq;
  ASSERT_TRUE (eq.parse ({"--height-min=-0.1"}));
  EXPECT_FLOAT_EQ (eq.height_min, -0.1f);
}

TEST (ProgramOptions, RefusalsNameTheOption)
{
  std::string err;
  // boost would wrap -1 round to 2^64 - 1 for an unsigned option.
  EXPECT_FALSE (Options ().parse ({"--envelopes", "-1"}, &err));
  EXPECT_NE (err.find ("--envelopes must be a non-negative integer (got -1)"), std::string::npos) << err;
  EXPECT_FALSE (Options ().parse ({"-n", "-1"}, &err));
  EXPECT_NE (err.find ("--envelopes"), std::string::npos) << err;
  EXPECT_FALSE (Options ().parse ({"--height-min", "nan"}, &err));
  EXPECT_NE (err.find ("--height-min must be a finite number (got nan)"), std::string::npos) << err;
  EXPECT_FALSE (Options ().parse ({"--target-near", "1", "inf", "-2"}, &err));
  EXPECT_NE (err.find ("--target-near must be a finite number"), std::string::npos) << err;
  EXPECT_FALSE (Options ().parse ({"--height-min", "abc"}, &err));
  EXPECT_NE (err.find ("--height-min"), std::string::npos) << err;
  EXPECT_FALSE (Options ().parse ({"--no-such-option"}, &err));
  EXPECT_NE (err.find ("unrecognised option '--no-such-option'"), std::string::npos) << err;
  EXPECT_NE (err.find ("prog: "), std::string::npos) << "the program is named: " << err;
}

TEST (ProgramOptions, NumberTokens)
{
  for (const char* yes : {"0", "-0.2385", "+3", "-1e-3", "1E5", ".5", "-.5", "12."})
    EXPECT_TRUE (apps::looksLikeNumber (yes)) << yes;
  for (const char* no : {"", "-", "-x", "--out", "-0x10", "inf", "-nan", "1.2.3", "3m", "-e5"})
    EXPECT_FALSE (apps::looksLikeNumber (no)) << no;
}

TEST (ProgramOptions, ChecksKeepTheFirstFailure)
{
  apps::OptionChecks check ("prog");
  EXPECT_TRUE (check.positive ("resolution", 0.01));
  EXPECT_TRUE (check.integerRange ("objects", 12, 1, 12));
  EXPECT_TRUE (check.ok ());
  EXPECT_FALSE (check.positive ("resolution", -0.01));
  EXPECT_FALSE (check.integerRange ("objects", 13, 1, 12));
  EXPECT_FALSE (check.ok ());
  EXPECT_EQ (check.message (), "--resolution must be a positive number (got -0.01)");
  testing::internal::CaptureStderr ();
  EXPECT_EQ (check.fail (), apps::kUsageError);
  EXPECT_EQ (testing::internal::GetCapturedStderr (),
             "prog: --resolution must be a positive number (got -0.01)\n");

  apps::OptionChecks range ("prog");
  range.integerRange ("objects", 13, 1, 12);
  EXPECT_EQ (range.message (), "--objects must be an integer in [1, 12] (got 13)");
  apps::OptionChecks at_least ("prog");
  at_least.integerAtLeast ("top", 0, 1);
  EXPECT_EQ (at_least.message (), "--top must be at least 1 (got 0)");
  apps::OptionChecks finite ("prog");
  finite.finiteRange ("cone-width", std::nan (""), 0.0, 7.0);
  EXPECT_NE (finite.message ().find ("finite"), std::string::npos);
  apps::OptionChecks count ("prog");
  count.count ("target-near", std::vector<float>{1.f, 2.f}, 3, "x y z");
  EXPECT_EQ (count.message (), "--target-near takes 3 numbers x y z (got 2)");
  apps::OptionChecks zero ("prog");
  zero.nonZeroVector ("axis", {0.f, 0.f, 0.f});
  EXPECT_EQ (zero.message (), "--axis must be a non-zero vector");
}

TEST (ProgramOptions, PathChecks)
{
  const fs::path dir = fs::path (PCL_GE_BINARY_DIR) / "test_scratch" / "program_options";
  fs::remove_all (dir);
  fs::create_directories (dir / "sub");
  const std::string file = (dir / "in.pcd").string ();
  std::ofstream (file) << "x";

  apps::OptionChecks ok ("prog");
  EXPECT_TRUE (ok.existingFile ("scene", file));
  EXPECT_TRUE (ok.existingDirectory ("pcd-dir", dir.string ()));
  EXPECT_TRUE (ok.existingFile ("poses", "")); // not given: not checked
  EXPECT_TRUE (ok.outputDiffers ("output", (dir / "out.json").string (), {{"scene", file}}));
  EXPECT_TRUE (ok.outputDiffers ("output", "-", {{"scene", "-"}})); // stdout
  EXPECT_TRUE (ok.ok ()) << ok.message ();

  apps::OptionChecks missing ("prog");
  missing.existingFile ("map", (dir / "missing.gecm").string ());
  EXPECT_NE (missing.message ().find ("--map: the file"), std::string::npos) << missing.message ();
  EXPECT_NE (missing.message ().find ("does not exist"), std::string::npos) << missing.message ();
  apps::OptionChecks directory ("prog");
  directory.existingFile ("map", dir.string ());
  EXPECT_NE (directory.message ().find ("is a directory, not a file"), std::string::npos)
    << directory.message ();
  apps::OptionChecks file_not_dir ("prog");
  file_not_dir.existingDirectory ("depth-dir", file);
  EXPECT_NE (file_not_dir.message ().find ("is a file, not a directory"), std::string::npos);

  // The same file under other names: "..", a symbolic link, a hard link; also when it does not exist yet.
  const std::string dotted = (dir / "sub" / ".." / "in.pcd").string ();
  fs::create_symlink (file, dir / "link.pcd");
  fs::create_hard_link (file, dir / "hard.pcd");
  for (const std::string& alias : {dotted, (dir / "link.pcd").string (), (dir / "hard.pcd").string ()})
  {
    apps::OptionChecks same ("prog");
    EXPECT_FALSE (same.outputDiffers ("output", alias, {{"map", "other.gecm"}, {"scene", file}})) << alias;
    EXPECT_NE (same.message ().find ("is the input --scene"), std::string::npos) << same.message ();
  }
  EXPECT_TRUE (apps::samePath ((dir / "sub" / ".." / "new.json").string (), (dir / "new.json").string ()));
  EXPECT_FALSE (apps::samePath ((dir / "a.json").string (), (dir / "b.json").string ()));
}

// ------------------------------------------------------------------ the programs

struct ProgramRun
{
  int code = -1;
  std::string output; // stdout and stderr
};

ProgramRun
run (const std::string& program, const std::string& args)
{
  ProgramRun r;
  const std::string command
    = "timeout 120 " + (fs::path (PCL_GE_BINARY_DIR) / "bin" / program).string () + " " + args + " 2>&1";
  FILE* pipe = popen (command.c_str (), "r");
  if (!pipe)
    return r;
  char buffer[4096];
  while (std::fgets (buffer, sizeof (buffer), pipe))
    r.output += buffer;
  const int status = pclose (pipe);
  r.code = WIFEXITED (status) ? WEXITSTATUS (status) : -1;
  return r;
}

bool
built (const std::string& program)
{
  return fs::exists (fs::path (PCL_GE_BINARY_DIR) / "bin" / program);
}

std::string
scratch (const std::string& name)
{
  const fs::path d = fs::path (PCL_GE_BINARY_DIR) / "test_scratch"
                     / ("program_options_" + std::to_string (::getpid ())) / name;
  fs::create_directories (d);
  return d.string ();
}

// A refusal: non-zero exit (not a crash), the message, and never boost's "unrecognised option" for
// a number.
void
expectRefusal (const std::string& program, const std::string& args, const std::string& needle)
{
  const ProgramRun r = run (program, args);
  EXPECT_GT (r.code, 0) << program << " " << args << "\n" << r.output;
  EXPECT_NE (r.output.find (needle), std::string::npos)
    << program << " " << args << ": expected '" << needle << "' in\n"
    << r.output;
  EXPECT_EQ (r.output.find ("unrecognised option '-"), std::string::npos) << r.output;
  EXPECT_EQ (r.output.find ("terminate called"), std::string::npos) << r.output;
}

#define PCL_GE_REQUIRE_BUILT(program)                                                                        \
  do                                                                                                         \
  {                                                                                                          \
    if (!built (program))                                                                                    \
      GTEST_SKIP () << "not built: " << program;                                                             \
  } while (0)

TEST (ProgramOptionsPrograms, PipelineTakesNegativeCoordinates)
{
  PCL_GE_REQUIRE_BUILT ("pcl_ge_pipeline");
  const std::string out = " --quiet --no-screenshot --out " + scratch ("pipeline");
  // Parsed: the run stops at the next check, the conflict of the two target options.
  expectRefusal ("pcl_ge_pipeline", "--target-near 1.017 0.191 -0.2385 --target-label 3" + out, "not both");
  expectRefusal ("pcl_ge_pipeline", "--target-near -1 -2 -3 --target-label 3" + out, "not both");
  expectRefusal ("pcl_ge_pipeline", "--target-near 1 -2" + out,
                 "--target-near takes 3 numbers x y z (got 2)");
  expectRefusal ("pcl_ge_pipeline", "--resolution -0.01" + out, "--resolution must be a positive number");
  expectRefusal ("pcl_ge_pipeline", "--envelopes -1" + out, "--envelopes must be a non-negative integer");
  expectRefusal ("pcl_ge_pipeline", "--envelopes 0" + out, "--envelopes must be at least 1");
  expectRefusal ("pcl_ge_pipeline", "--objects 13" + out, "--objects must be an integer in [1, 12]");
  expectRefusal ("pcl_ge_pipeline", "--max-depth nan" + out, "--max-depth must be a finite number");
  expectRefusal ("pcl_ge_pipeline", "--depth-scale 0" + out, "--depth-scale must be a positive number");
  expectRefusal ("pcl_ge_pipeline", "--stride 0" + out, "--stride must be at least 1");
  expectRefusal ("pcl_ge_pipeline", "--contact-inset -0.001" + out,
                 "--contact-inset must be zero or positive");
  expectRefusal ("pcl_ge_pipeline", "--contact-inset inf" + out, "--contact-inset must be a finite number");
  // Velvet Fingers: the thinnest finger dimension is the 25 mm thickness, so 12.5 mm is the limit.
  expectRefusal ("pcl_ge_pipeline", "--contact-inset 0.0125" + out,
                 "--contact-inset must be below half the smallest finger dimension of the gripper "
                 "velvet_fingers (0.012500 m");
  const std::string frames = scratch ("pipeline_frames");
  expectRefusal ("pcl_ge_pipeline", "--pcd-dir " + frames + " --quiet --no-screenshot --out " + frames,
                 "--out " + frames + " is the input --pcd-dir");
  expectRefusal ("pcl_ge_pipeline", "--poses " + frames + "/none.txt --pcd-dir " + frames + out,
                 "--poses: the file");
}

TEST (ProgramOptionsPrograms, ExtractTakesNegativeAxesAndRefusesBadValues)
{
  PCL_GE_REQUIRE_BUILT ("pcl_ge_extract");
  const std::string dir = scratch ("extract");
  const std::string scene = dir + "/scene.pcd", map = dir + "/map.gecm";
  std::ofstream (scene) << "not read: a check fails first\n";
  std::ofstream (map) << "not read either\n";
  const std::string base = scene + " --map " + map + " --target-label 2 -o " + dir + "/out.json";
  // Negative components are parsed; the zero vector is the refusal that proves it.
  expectRefusal ("pcl_ge_extract", base + " --axis -0 -0 -0", "--axis must be a non-zero vector");
  expectRefusal ("pcl_ge_extract", base + " --axis 0 0 -1 --cone -0.5 -1",
                 "--cone takes 3 numbers x y z (got 2)");
  expectRefusal ("pcl_ge_extract", base + " --primitive-pose 1.017 0.191 -0.2385 0 0 0", "(got 6)");
  expectRefusal ("pcl_ge_extract", base + " --top -2", "--top must be at least 1 (got -2)");
  expectRefusal ("pcl_ge_extract", base + " --label-divisor -10",
                 "--label-divisor must be a non-negative integer");
  expectRefusal ("pcl_ge_extract", base + " --cone-width -1", "--cone-width must lie in [0, ");
  expectRefusal ("pcl_ge_extract", base + " --resolution -0.01", "--resolution must be a positive number");
  expectRefusal ("pcl_ge_extract", base + " --contact-inset -1e-3",
                 "--contact-inset must be zero or positive");
  expectRefusal ("pcl_ge_extract", base + " --contact-inset nan", "--contact-inset must be a finite number");
  expectRefusal ("pcl_ge_extract", scene + " --map " + map + " --target-label 2 -o " + scene,
                 "is the input --scene");
  expectRefusal ("pcl_ge_extract",
                 scene + " --map " + map + " --target-label 2 -o " + dir + "/../extract/map.gecm",
                 "is the input --map");
  expectRefusal ("pcl_ge_extract", scene + " --map " + dir + " --target-label 2 -o x.json",
                 "--map: " + dir + " is a directory");
}

TEST (ProgramOptionsPrograms, PrecomputeTakesNegativeHeights)
{
  PCL_GE_REQUIRE_BUILT ("pcl_ge_precompute");
  const std::string map = scratch ("precompute") + "/negative.gecm";
  const ProgramRun r
    = run ("pcl_ge_precompute", "--height-min -0.05 --height-max 0.05 --radial-samples 3 "
                                "--angular-samples 20 --height-samples 2 --resolution 0.02 -o "
                                  + map);
  ASSERT_EQ (r.code, 0) << r.output;
  EXPECT_NE (r.output.find ("-0.05"), std::string::npos) << "the grid has the negative bound: " << r.output;
  expectRefusal ("pcl_ge_precompute", "--radial-samples -3 -o " + map,
                 "--radial-samples must be an integer in");
  expectRefusal ("pcl_ge_precompute", "--resolution -1e-2 -o " + map,
                 "--resolution must be a positive number");
  expectRefusal ("pcl_ge_precompute", "--theta-max inf -o " + map, "--theta-max must be a finite number");
}

TEST (ProgramOptionsPrograms, FuseSimulateInspectViewer)
{
  PCL_GE_REQUIRE_BUILT ("pcl_ge_fuse");
  const std::string dir = scratch ("fuse");
  // A negative principal point is parsed and then refused for what it is.
  expectRefusal ("pcl_ge_fuse", "--depth-dir " + dir + " --intrinsics 585 585 -320 240 -o " + dir + "/v",
                 "no frames");
  expectRefusal ("pcl_ge_fuse", "--depth-dir " + dir + " --voxel -0.01 -o " + dir + "/v",
                 "--voxel must be a positive number (got -0.01)");
  expectRefusal ("pcl_ge_fuse", "--depth-dir " + dir + " --min-depth 2 --max-depth 1 -o " + dir + "/v",
                 "--max-depth (1 m) must exceed --min-depth (2 m)");
  expectRefusal ("pcl_ge_fuse", "--depth-dir " + dir + "/missing -o " + dir + "/v",
                 "--depth-dir: the directory");
  expectRefusal ("pcl_ge_fuse", "--depth-dir " + dir + " --every -1 -o " + dir + "/v",
                 "--every must be a non-negative integer");

  PCL_GE_REQUIRE_BUILT ("pcl_ge_simulate");
  expectRefusal ("pcl_ge_simulate", "--objects -1 -o " + dir,
                 "--objects must be an integer in [1, 12] (got -1)");
  expectRefusal ("pcl_ge_simulate", "--seed -1 -o " + dir, "--seed must be a non-negative integer");
  expectRefusal ("pcl_ge_simulate", "--frames 0 -o " + dir, "--frames must be at least 1");

  PCL_GE_REQUIRE_BUILT ("pcl_ge_inspect");
  expectRefusal ("pcl_ge_inspect", dir + "/missing.pcd", "no such file or directory");

  if (!built ("pcl_ge_viewer"))
    GTEST_SKIP () << "pcl_ge_viewer not built (no visualization)";
  expectRefusal ("pcl_ge_viewer", "--envelope " + dir + "/e.json --sample 1 -2 3 --screenshot x.png",
                 "--sample must be at least 0 (got -2)");
  expectRefusal ("pcl_ge_viewer", "--envelope " + dir + "/missing.json --screenshot x.png",
                 "--envelope: the file");
}

// Frames of two sizes, each with its own intrinsics file, fused through pcl_ge_fuse (and so
// through ProjectiveFrame with each frame's intrinsics): a plane z = 1 + 0.5 x (map frame, metres)
// seen from the origin by a 64 x 48 camera and from (0.05, 0, 0) by a 128 x 96 one.
TEST (ProgramsWithIntrinsicsFiles, FuseMixesImageSizes)
{
  PCL_GE_REQUIRE_BUILT ("pcl_ge_fuse");
  const std::string dir = scratch ("fuse_sizes");
  const pcl::CameraIntrinsics k[2]
    = {{60.f, 60.f, 31.5f, 23.5f, 64, 48}, {120.f, 120.f, 63.5f, 47.5f, 128, 96}};
  const float camera_x[2] = {0.f, 0.05f};
  for (int i = 0; i < 2; ++i)
  {
    pcl::RawDepthImage image (k[i].width, k[i].height);
    for (int v = 0; v < image.height; ++v)
      for (int u = 0; u < image.width; ++u)
      {
        // The ray's x / z is a; the plane gives z = (1 + 0.5 camera_x) / (1 - 0.5 a).
        const float a = (u - k[i].cx) / k[i].fx;
        image.at (u, v)
          = static_cast<std::uint16_t> (std::lround (1000.f * (1.f + 0.5f * camera_x[i]) / (1.f - 0.5f * a)));
      }
    const std::string stem = dir + "/frame-" + std::to_string (i);
    ASSERT_TRUE (pcl::writeDepthPNG (stem + ".depth.png", image));
    ASSERT_TRUE (pcl::writeIntrinsicsMatrixFile (stem + ".intrinsics.txt", k[i]));
    Eigen::Isometry3f pose = Eigen::Isometry3f::Identity ();
    pose.translation ().x () = camera_x[i];
    ASSERT_TRUE (pcl::writePoseMatrixFile (stem + ".pose.txt", pose));
  }
  const ProgramRun r = run (
    "pcl_ge_fuse", "--depth-dir " + dir + " --voxel 0.01 --evaluate --evaluate-step 1 -q -o " + dir + "/v");
  ASSERT_EQ (r.code, 0) << r.output;
  EXPECT_NE (r.output.find ("fused 2 of 2 frames"), std::string::npos) << r.output;
  const auto at = r.output.find ("nearest mesh vertex ");
  ASSERT_NE (at, std::string::npos) << r.output;
  const float median_mm = std::stof (r.output.substr (at + 20));
  // Measured 3.8 mm (on a 1 cm mesh); bound 5 mm.
  EXPECT_LT (median_mm, 5.f) << r.output;
  // The mesh lies on the plane: median distance of its vertices to z = 1 + 0.5 x.
  pcl::PolygonMesh mesh;
  ASSERT_EQ (pcl::io::loadPLYFile (dir + "/v.ply", mesh), 0);
  pcl::PointCloud<pcl::PointXYZ> vertices;
  pcl::fromPCLPointCloud2 (mesh.cloud, vertices);
  ASSERT_GT (vertices.size (), 1000u);
  std::vector<float> off;
  for (const auto& p : vertices)
    off.push_back (std::abs (p.z - 1.f - 0.5f * p.x) / std::sqrt (1.25f));
  std::nth_element (off.begin (), off.begin () + off.size () / 2, off.end ());
  // Measured 0.85 mm; bound 2 mm.
  EXPECT_LT (off[off.size () / 2], 0.002f);

  // Without frame 1's file the single --intrinsics (frame 0's) cannot fit its 128 x 96 image.
  std::filesystem::remove (dir + "/frame-1.intrinsics.txt");
  expectRefusal ("pcl_ge_fuse", "--depth-dir " + dir + " --intrinsics 60 60 31.5 23.5 -q -o " + dir + "/v",
                 "is 128 x 96 but the intrinsics are for 64 x 48");
  // ... and without any, frame 1 has none.
  expectRefusal ("pcl_ge_fuse", "--depth-dir " + dir + " -q -o " + dir + "/v",
                 "frame-1.depth.png has no intrinsics");
}

// The two-camera picking bin end to end: per-camera intrinsics and poses from the camera files,
// 0.1 mm depth units, a target point with a negative coordinate. Which object the pipeline picks
// and whether it finds envelopes is not checked here (the target choice is the pipeline's).
TEST (ProgramsWithIntrinsicsFiles, PipelineRunsOnTheTwoCameraBin)
{
  PCL_GE_REQUIRE_BUILT ("pcl_ge_pipeline");
  PCL_GE_REQUIRE_DATA ("arc2017_bin_two_views");
  const std::string out = scratch ("pipeline_bin");
  const ProgramRun r
    = run ("pcl_ge_pipeline", "--depth-dir " + pcl_ge_test::dataPath ("arc2017_bin_two_views")
                                + " --depth-scale 10000 --target-near 1.017 0.191 -0.2385"
                                  " --no-screenshot --out "
                                + out);
  ASSERT_EQ (r.code, 0) << r.output;
  EXPECT_NE (r.output.find ("2 frames, no labels"), std::string::npos) << r.output;
  EXPECT_TRUE (fs::exists (out + "/envelope.json"));
  EXPECT_GT (fs::file_size (out + "/mesh.ply"), 10000u) << r.output;
  // Without the depth scale the depths read ten times too far (7.8 m), beyond --max-depth.
  const ProgramRun mm
    = run ("pcl_ge_pipeline", "--depth-dir " + pcl_ge_test::dataPath ("arc2017_bin_two_views")
                                + " --target-near 1.017 0.191 -0.2385 --quiet --no-screenshot --out " + out);
  EXPECT_GT (mm.code, 0) << mm.output;
}

} // namespace
