// Fusion of real sequences (../shared/data) and the pcl_ge_fuse program: frames and poses
// through FrameSequence, SparseTSDFVolume + TSDFMesher, NearestVertexDistance vs brute force, and
// the program's outputs and bad-input errors.
#include <pcl_grasp_envelope/io/depth_image.h>
#include <pcl_grasp_envelope/io/frame_sequence.h>
#include <pcl_grasp_envelope/io/pose_io.h>
#include <pcl_grasp_envelope/tsdf/sparse_tsdf_volume.h>
#include <pcl_grasp_envelope/tsdf/surface_distance.h>
#include <pcl_grasp_envelope/tsdf/tsdf_mesher.h>

#include <pcl/common/transforms.h>
#include <pcl/io/ply_io.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "support/test_data_path.h"

namespace fs = std::filesystem;

namespace
{

const pcl::CameraIntrinsics kKinect7Scenes (585.f, 585.f, 320.f, 240.f, 640, 480);

fs::path
scratch (const std::string& name)
{
  const fs::path dir = fs::path (PCL_GE_BINARY_DIR) / "test_scratch" / "tsdf_fusion" / name;
  fs::remove_all (dir);
  fs::create_directories (dir);
  return dir;
}

struct RunResult
{
  int status = -1;
  std::string output; // stdout and stderr
};

RunResult
runFuse (const std::string& args, const fs::path& work)
{
  const fs::path log = work / "log.txt";
  const std::string command
    = std::string (PCL_GE_BINARY_DIR) + "/bin/pcl_ge_fuse " + args + " > " + log.string () + " 2>&1";
  RunResult r;
  const int raw = std::system (command.c_str ());
  r.status = WIFEXITED (raw) ? WEXITSTATUS (raw) : -1;
  std::ifstream in (log);
  std::stringstream ss;
  ss << in.rdbuf ();
  r.output = ss.str ();
  return r;
}

struct FusionResult
{
  pcl::SparseTSDFVolume::Ptr volume;
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3i> triangles;
  float median_distance = NAN;
  std::size_t points = 0;
};

// Fuses the frames of an open sequence and measures the input points' distance to the mesh.
FusionResult
fuseAndMeasure (pcl::FrameSequence& seq, float voxel, bool identity_poses = false)
{
  FusionResult r;
  pcl::SparseTSDFVolume::Parameters p;
  p.voxel_size = voxel;
  p.truncation_distance = 4 * voxel;
  r.volume.reset (new pcl::SparseTSDFVolume (p));
  std::vector<pcl::PointCloud<pcl::PointXYZ>> clouds;
  pcl::SensorFrame f;
  for (std::size_t i = 0; i < seq.size (); ++i)
  {
    EXPECT_TRUE (seq.readFrame (i, f)) << seq.getLastError ();
    r.volume->setInputCloud<pcl::PointXYZRGBL> (f.cloud);
    r.volume->setIntrinsics (f.intrinsics);
    const Eigen::Isometry3f pose = identity_poses ? Eigen::Isometry3f::Identity () : f.camera_to_map;
    r.volume->setSensorPose (pose);
    EXPECT_TRUE (r.volume->integrate ()) << f.source_path;
    pcl::PointCloud<pcl::PointXYZ> pts;
    for (std::uint32_t v = 0; v < f.cloud->height; v += 4)
      for (std::uint32_t u = 0; u < f.cloud->width; u += 4)
      {
        const auto& q = f.cloud->at (u, v);
        if (std::isfinite (q.z) && q.z >= p.min_depth && q.z <= p.max_depth)
          pts.push_back (pcl::PointXYZ (q.x, q.y, q.z));
      }
    pcl::transformPointCloud (pts, pts, pose.matrix ());
    clouds.push_back (pts);
  }
  pcl::TSDFMesher mesher;
  mesher.setInputVolume (r.volume);
  mesher.update ();
  mesher.getWeldedMesh (r.vertices, r.triangles);
  pcl::NearestVertexDistance nearest;
  nearest.setVertices (r.vertices);
  std::vector<float> d;
  for (const auto& c : clouds)
    nearest.compute (c, d);
  r.points = d.size ();
  r.median_distance = pcl::medianOf (d);
  return r;
}

} // namespace

// ------------------------------------------------------------------- distance helper
TEST (NearestVertexDistance, EqualsBruteForce)
{
  std::mt19937 rng (42);
  std::uniform_real_distribution<float> u (-1.f, 1.f);
  std::vector<Eigen::Vector3f> vertices (500);
  for (auto& v : vertices)
    v = Eigen::Vector3f (u (rng), u (rng), u (rng));
  pcl::PointCloud<pcl::PointXYZ> points;
  for (int i = 0; i < 300; ++i)
    points.push_back (pcl::PointXYZ (1.5f * u (rng), 1.5f * u (rng), 1.5f * u (rng)));
  points.push_back (pcl::PointXYZ (NAN, 0.f, 0.f));
  pcl::NearestVertexDistance nearest;
  std::vector<float> d;
  EXPECT_FALSE (nearest.compute (points, d)) << "no vertices yet";
  nearest.setVertices (vertices);
  ASSERT_TRUE (nearest.compute (points, d));
  ASSERT_EQ (d.size (), 300u) << "the NaN point is skipped";
  for (std::size_t i = 0; i < d.size (); ++i)
  {
    float best = INFINITY;
    for (const auto& v : vertices)
      best = std::min (best, (v - points[i].getVector3fMap ()).norm ());
    EXPECT_NEAR (d[i], best, 1e-5f) << "seed 42, point " << i;
  }
  std::vector<float> odd = {3.f, 1.f, 2.f}, even = {4.f, 1.f, 3.f, 2.f}, none;
  EXPECT_EQ (pcl::medianOf (odd), 2.f);
  EXPECT_EQ (pcl::medianOf (even), 2.5f);
  EXPECT_TRUE (std::isnan (pcl::medianOf (none)));
}

// ------------------------------------------------------------------- real sequences
TEST (TSDFFusion, RedKitchenFusesIntoAPlausibleSurface)
{
  PCL_GE_REQUIRE_DATA ("7scenes_redkitchen/frames");
  pcl::FrameSequence seq;
  seq.setStride (5);
  seq.setMaxFrames (6); // 6 frames over 2.7 s of the sequence
  ASSERT_TRUE (
    seq.openDepthDirectory (pcl_ge_test::dataPath ("7scenes_redkitchen/frames"), kKinect7Scenes, 1000.f))
    << seq.getLastError ();
  ASSERT_EQ (seq.getPoseSource (), pcl::PoseSource::PER_FRAME_MATRIX);
  const FusionResult r = fuseAndMeasure (seq, 0.01f);
  RecordProperty ("vertices", std::to_string (r.vertices.size ()));
  RecordProperty ("median_mm", std::to_string (r.median_distance * 1000));
  std::cout << "7scenes_redkitchen, 6 frames at 10 mm: " << r.vertices.size ()
            << " vertices, median distance of " << r.points << " depth points to the nearest vertex "
            << r.median_distance * 1000 << " mm\n";
  EXPECT_GT (r.vertices.size (), 50000u);
  EXPECT_GT (r.points, 50000u);
  // Open3D's ScalableTSDFVolume gets 6.8 mm on 60 frames at 10 mm; a few frames fuse tighter.
  EXPECT_LT (r.median_distance, 0.0068f);
  // The kitchen fits in a few metres and memory follows the surface, not the box.
  const Eigen::AlignedBox3f b = r.volume->bounds ();
  EXPECT_LT ((b.max () - b.min ()).maxCoeff (), 10.f);
  const double box_voxels = (b.max () - b.min ()).prod () / 1e-6;
  EXPECT_LT (r.volume->numBlocks () * 512.0, 0.5 * box_voxels);
}

// The projective update and the free-space test run 8 voxels at a time with AVX2 where the CPU
// has it; PCL_GE_TSDF_SCALAR=1 forces the scalar loops. Both must give the same bits.
TEST (TSDFFusion, VectorRowsEqualTheScalarLoopsBitForBit)
{
  PCL_GE_REQUIRE_DATA ("7scenes_redkitchen/frames");
  for (const bool depth_weighting : {false, true})
  {
    pcl::FrameSequence seq;
    seq.setStride (10);
    seq.setMaxFrames (3);
    ASSERT_TRUE (
      seq.openDepthDirectory (pcl_ge_test::dataPath ("7scenes_redkitchen/frames"), kKinect7Scenes, 1000.f))
      << seq.getLastError ();
    pcl::SparseTSDFVolume::Parameters p;
    p.voxel_size = 0.01f;
    p.truncation_distance = 0.04f;
    p.depth_weighting = depth_weighting;
    pcl::SparseTSDFVolume vector_volume (p), scalar_volume (p);
    pcl::SensorFrame f;
    for (std::size_t i = 0; i < seq.size (); ++i)
    {
      ASSERT_TRUE (seq.readFrame (i, f)) << seq.getLastError ();
      for (pcl::SparseTSDFVolume* v : {&vector_volume, &scalar_volume})
      {
        if (v == &scalar_volume)
          setenv ("PCL_GE_TSDF_SCALAR", "1", 1);
        v->setInputCloud<pcl::PointXYZRGBL> (f.cloud);
        v->setIntrinsics (f.intrinsics);
        v->setSensorPose (f.camera_to_map);
        EXPECT_TRUE (v->integrate ()) << f.source_path;
        unsetenv ("PCL_GE_TSDF_SCALAR");
      }
    }
    ASSERT_EQ (vector_volume.numBlocks (), scalar_volume.numBlocks ());
    ASSERT_EQ (vector_volume.numFreeBlocks (), scalar_volume.numFreeBlocks ());
    std::size_t differing = 0, observed = 0;
    for (const Eigen::Vector3i& b : vector_volume.getBlockIndices ())
    {
      const pcl::TSDFBlock* a = vector_volume.findBlock (b);
      const pcl::TSDFBlock* c = scalar_volume.findBlock (b);
      ASSERT_NE (c, nullptr) << "block " << b.transpose () << " only in the vector volume";
      EXPECT_EQ (a->free, c->free) << "free bits of block " << b.transpose ();
      EXPECT_EQ (a->evidence, c->evidence) << "evidence of block " << b.transpose ();
      for (int i = 0; i < pcl::TSDFBlock::kVoxels; ++i)
      {
        observed += a->observed (i);
        differing += a->sdf[i] != c->sdf[i] || a->weight[i] != c->weight[i];
      }
    }
    EXPECT_GT (observed, 100000u);
    EXPECT_EQ (differing, 0u) << "depth weighting " << depth_weighting;
    // Free space of unallocated blocks too: the same cells are listed (Free ones are not) with
    // the same labels.
    const Eigen::AlignedBox3f box = vector_volume.bounds ();
    std::vector<pcl::OccupancyCell> cells_a, cells_c;
    ASSERT_TRUE (vector_volume.getCells (box, 0.04f, true, cells_a));
    ASSERT_TRUE (scalar_volume.getCells (box, 0.04f, true, cells_c));
    ASSERT_EQ (cells_a.size (), cells_c.size ());
    auto byIndex = [] (const pcl::OccupancyCell& x, const pcl::OccupancyCell& y)
    {
      return std::lexicographical_compare (x.index.data (), x.index.data () + 3, y.index.data (),
                                           y.index.data () + 3);
    };
    std::sort (cells_a.begin (), cells_a.end (), byIndex);
    std::sort (cells_c.begin (), cells_c.end (), byIndex);
    std::size_t cell_diff = 0;
    for (std::size_t i = 0; i < cells_a.size (); ++i)
      cell_diff += cells_a[i].index != cells_c[i].index || cells_a[i].label != cells_c[i].label;
    EXPECT_EQ (cell_diff, 0u);
  }
}

TEST (TSDFFusion, GrabberSequenceFusesAtTheIdentity)
{
  // Three PCD frames of a near-static hand-held camera, no poses: fused at the identity.
  PCL_GE_REQUIRE_DATA ("pcl_test_clouds/grabber_sequence");
  pcl::FrameSequence seq;
  ASSERT_TRUE (seq.openPCDDirectory (pcl_ge_test::dataPath ("pcl_test_clouds/grabber_sequence")))
    << seq.getLastError ();
  ASSERT_EQ (seq.size (), 3u);
  EXPECT_FALSE (seq.hasPoses ());
  const FusionResult r = fuseAndMeasure (seq, 0.01f, true);
  std::cout << "grabber_sequence, 3 frames at 10 mm: " << r.vertices.size () << " vertices, median distance "
            << r.median_distance * 1000 << " mm\n";
  EXPECT_GT (r.vertices.size (), 20000u);
  EXPECT_LT (r.median_distance, 0.0068f);
}

// ------------------------------------------------------------------- pcl_ge_fuse
TEST (PclGeFuse, FusesRedKitchenAndWritesVolumeAndMesh)
{
  PCL_GE_REQUIRE_DATA ("7scenes_redkitchen/frames");
  const fs::path dir = scratch ("redkitchen");
  const std::string prefix = (dir / "kitchen").string ();
  const RunResult r
    = runFuse ("--depth-dir " + pcl_ge_test::dataPath ("7scenes_redkitchen/frames")
                 + " --intrinsics 585 585 320 240 --depth-scale 1000 --voxel 0.01 --trunc 0.04"
                   " --every 10 --max-frames 4 --evaluate -o "
                 + prefix,
               dir);
  ASSERT_EQ (r.status, 0) << r.output;
  EXPECT_NE (r.output.find ("fused 4 of 4 frames"), std::string::npos) << r.output;
  EXPECT_NE (r.output.find ("evaluate: median distance"), std::string::npos) << r.output;
  EXPECT_NE (r.output.find ("4/4 frames"), std::string::npos) << "progress bar: " << r.output;
  const pcl::SparseTSDFVolume::Ptr volume (new pcl::SparseTSDFVolume);
  ASSERT_TRUE (volume->load (prefix + ".tsdf")) << volume->getLastError ();
  EXPECT_FLOAT_EQ (volume->getVoxelSize (), 0.01f);
  EXPECT_FLOAT_EQ (volume->getTruncationDistance (), 0.04f);
  EXPECT_GT (volume->numBlocks (), 100u);
  pcl::PolygonMesh mesh;
  ASSERT_EQ (pcl::io::loadPLYFile (prefix + ".ply", mesh), 0);
  EXPECT_GT (mesh.polygons.size (), 10000u);
  // The saved volume meshes into the same surface as the one written.
  pcl::TSDFMesher mesher;
  mesher.setInputVolume (volume);
  mesher.update ();
  EXPECT_EQ (mesher.numTriangles (), mesh.polygons.size ());
}

TEST (PclGeFuse, FusesPCDFramesWithTUMPoses)
{
  PCL_GE_REQUIRE_DATA ("pcl_test_clouds/grabber_sequence");
  const fs::path dir = scratch ("pcd_tum");
  // A TUM file with one line per frame file (the hand-held camera barely moves: identity).
  {
    std::ofstream tum (dir / "poses.txt");
    tum << "# timestamp tx ty tz qx qy qz qw\n";
    for (int i = 0; i < 3; ++i)
      tum << i << " 0 0 0 0 0 0 1\n";
  }
  const std::string prefix = (dir / "laptop").string ();
  const RunResult r
    = runFuse ("--pcd-dir " + pcl_ge_test::dataPath ("pcl_test_clouds/grabber_sequence") + " --poses "
                 + (dir / "poses.txt").string () + " --voxel 0.02 --color -q -o " + prefix,
               dir);
  ASSERT_EQ (r.status, 0) << r.output;
  EXPECT_NE (r.output.find ("fused 3 of 3 frames"), std::string::npos) << r.output;
  EXPECT_EQ (r.output.find ("frames, "), std::string::npos) << "-q prints no progress: " << r.output;
  EXPECT_TRUE (fs::exists (prefix + ".tsdf"));
  EXPECT_TRUE (fs::exists (prefix + ".ply"));
  pcl::SparseTSDFVolume volume;
  ASSERT_TRUE (volume.load (prefix + ".tsdf")) << volume.getLastError ();
  EXPECT_TRUE (volume.getParameters ().use_color);
}

TEST (PclGeFuse, HelpAndBadInputGiveClearErrors)
{
  const fs::path dir = scratch ("bad");
  const RunResult help = runFuse ("--help", dir);
  EXPECT_EQ (help.status, 0);
  EXPECT_NE (help.output.find ("--depth-dir"), std::string::npos);
  EXPECT_NE (help.output.find ("--every"), std::string::npos);

  // A tiny depth sequence: 2 frames of a wall at 1 m, 64 × 48.
  const fs::path frames = dir / "frames";
  fs::create_directories (frames);
  for (int i = 0; i < 2; ++i)
  {
    pcl::RawDepthImage image (64, 48, 1000);
    char name[64];
    std::snprintf (name, sizeof name, "frame-%06d", i);
    ASSERT_TRUE (pcl::writeDepthPNG ((frames / (std::string (name) + ".depth.png")).string (), image));
    ASSERT_TRUE (pcl::writePoseMatrixFile ((frames / (std::string (name) + ".pose.txt")).string (),
                                           Eigen::Isometry3f (Eigen::Translation3f (0.01f * i, 0.f, 0.f))));
  }
  const std::string good
    = "--depth-dir " + frames.string () + " --intrinsics 60 60 32 24 -o " + (dir / "out").string ();
  const RunResult ok = runFuse (good, dir);
  ASSERT_EQ (ok.status, 0) << ok.output;

  struct Case
  {
    std::string args, expect;
  };
  const std::vector<Case> cases = {
    {"-o x", "exactly one of --pcd-dir"},
    {"--depth-dir " + frames.string () + " -o x", "has no intrinsics"},
    {"--depth-dir " + frames.string () + " --intrinsics 60 60 32 -o x", "4 numbers"},
    {"--depth-dir " + frames.string () + " --intrinsics 60 60 32 24", "output prefix"},
    {good + " --voxel 0", "--voxel must be a positive number"},
    {good + " --voxel -0.01", "--voxel must be a positive number"},
    {good + " --voxel 0.01 --trunc 0.005", "at least one voxel"},
    {good + " --every 0", "--every"},
    {"--depth-dir " + (dir / "missing").string () + " --intrinsics 60 60 32 24 -o x", "missing"},
    // Intrinsics of a 640 × 480 camera for 64 × 48 images.
    {"--depth-dir " + frames.string () + " --intrinsics 525 525 319.5 239.5 -o x", "another image size"},
    {"--depth-dir " + frames.string () + " --intrinsics 60 60 32 24 --poses " + (dir / "none.txt").string ()
       + " -o x",
     "none.txt"},
  };
  for (const auto& c : cases)
  {
    const RunResult r = runFuse (c.args, dir);
    EXPECT_NE (r.status, 0) << c.args;
    EXPECT_NE (r.output.find (c.expect), std::string::npos) << c.args << "\n" << r.output;
  }

  // A non-rigid pose file: the sequence is refused, nothing is written.
  {
    std::ofstream bad (frames / "frame-000001.pose.txt");
    bad << "2 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n";
  }
  const std::string prefix2 = (dir / "nonrigid").string ();
  RunResult r = runFuse ("--depth-dir " + frames.string () + " --intrinsics 60 60 32 24 -o " + prefix2, dir);
  EXPECT_NE (r.status, 0);
  EXPECT_NE (r.output.find ("rigid"), std::string::npos) << r.output;
  EXPECT_FALSE (fs::exists (prefix2 + ".tsdf"));

  // Frames without any depth: all rejected, a clear error, nothing written.
  for (int i = 0; i < 2; ++i)
  {
    char name[64];
    std::snprintf (name, sizeof name, "frame-%06d", i);
    ASSERT_TRUE (pcl::writeDepthPNG ((frames / (std::string (name) + ".depth.png")).string (),
                                     pcl::RawDepthImage (64, 48, 0)));
    ASSERT_TRUE (pcl::writePoseMatrixFile ((frames / (std::string (name) + ".pose.txt")).string (),
                                           Eigen::Isometry3f::Identity ()));
  }
  const std::string prefix3 = (dir / "empty").string ();
  r = runFuse ("--depth-dir " + frames.string () + " --intrinsics 60 60 32 24 -o " + prefix3, dir);
  EXPECT_NE (r.status, 0);
  EXPECT_NE (r.output.find ("no frame could be fused"), std::string::npos) << r.output;
  EXPECT_FALSE (fs::exists (prefix3 + ".tsdf"));

  // PCD frames without poses are tracked (--static-camera fuses them at the identity instead);
  // --refine-poses needs poses.
  if (fs::exists (pcl_ge_test::dataPath ("pcl_test_clouds/grabber_sequence")))
  {
    r = runFuse ("--pcd-dir " + pcl_ge_test::dataPath ("pcl_test_clouds/grabber_sequence") + " -q -o "
                   + (dir / "p").string (),
                 dir);
    EXPECT_EQ (r.status, 0) << r.output;
    EXPECT_NE (r.output.find ("3 of 3 frames tracked"), std::string::npos) << r.output;
    r = runFuse ("--pcd-dir " + pcl_ge_test::dataPath ("pcl_test_clouds/grabber_sequence")
                   + " --refine-poses -o " + (dir / "p").string (),
                 dir);
    EXPECT_NE (r.status, 0);
    EXPECT_NE (r.output.find ("--refine-poses needs poses"), std::string::npos) << r.output;
  }

  // A memory budget too small for one frame: a clear error, nothing written.
  for (int i = 0; i < 2; ++i)
  {
    char name[64];
    std::snprintf (name, sizeof name, "frame-%06d", i);
    ASSERT_TRUE (pcl::writeDepthPNG ((frames / (std::string (name) + ".depth.png")).string (),
                                     pcl::RawDepthImage (64, 48, 1000)));
  }
  const std::string prefix4 = (dir / "budget").string ();
  r = runFuse ("--depth-dir " + frames.string ()
                 + " --intrinsics 60 60 32 24 --voxel 0.002 --memory-budget-mb 0.01 -o " + prefix4,
               dir);
  EXPECT_NE (r.status, 0);
  EXPECT_NE (r.output.find ("memory budget"), std::string::npos) << r.output;
  EXPECT_FALSE (fs::exists (prefix4 + ".tsdf"));
}
