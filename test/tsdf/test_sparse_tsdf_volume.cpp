// SparseTSDFVolume: parameters, bad input, integration, queries, occupancy, memory budget, files.
#include <pcl_grasp_envelope/tsdf/sparse_tsdf_volume.h>

#include <pcl/exceptions.h>
#include <pcl/point_types.h>

#include <boost/crc.hpp>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <tuple>
#include <unistd.h>

#include "support/tsdf_scenes.h"

using pcl_ge_test::AnalyticScene;

namespace
{

pcl::SparseTSDFVolume::Parameters
params (float voxel, float trunc_voxels = 4.f, int threads = 0)
{
  pcl::SparseTSDFVolume::Parameters p;
  p.num_threads = threads;
  p.voxel_size = voxel;
  p.truncation_distance = trunc_voxels * voxel;
  return p;
}

// Fuses `scene` seen from `poses` with the small camera.
void
fuse (pcl::SparseTSDFVolume& volume, const AnalyticScene& scene, const std::vector<Eigen::Isometry3f>& poses)
{
  const pcl::CameraIntrinsics k = pcl_ge_test::smallCamera ();
  volume.setIntrinsics (k);
  for (const auto& pose : poses)
  {
    volume.setInputCloud<pcl::PointXYZ> (pcl_ge_test::renderScene (scene, k, pose));
    volume.setSensorPose (pose);
    ASSERT_TRUE (volume.integrate ());
  }
}

// A floor plane seen from three poses above it.
std::vector<Eigen::Isometry3f>
planePoses ()
{
  return {pcl_ge_test::lookAt ({0.3f, 0.f, 1.0f}, {0.f, 0.f, 0.f}),
          pcl_ge_test::lookAt ({-0.2f, 0.3f, 0.9f}, {0.f, 0.f, 0.f}),
          pcl_ge_test::lookAt ({0.f, -0.3f, 1.1f}, {0.05f, 0.f, 0.f})};
}

std::string
tempPath (const std::string& name)
{
  return (std::filesystem::temp_directory_path ()
          / ("pcl_ge_tsdf_" + std::to_string (::getpid ()) + "_" + name))
    .string ();
}

bool
sameVoxels (const pcl::SparseTSDFVolume& a, const pcl::SparseTSDFVolume& b)
{
  if (a.numBlocks () != b.numBlocks ())
    return false;
  for (const auto& idx : a.getBlockIndices ())
  {
    const pcl::TSDFBlock* ba = a.findBlock (idx);
    const pcl::TSDFBlock* bb = b.findBlock (idx);
    if (!bb)
      return false;
    for (int i = 0; i < pcl::TSDFBlock::kVoxels; ++i)
      if (ba->sdf[i] != bb->sdf[i] || ba->weight[i] != bb->weight[i])
        return false;
    if (ba->rgb != bb->rgb || ba->evidence != bb->evidence || ba->free != bb->free)
      return false;
  }
  return true;
}

} // namespace

TEST (SparseTSDFVolume, RejectsBadParameters)
{
  auto p = params (0.01f);
  p.voxel_size = 0.f;
  EXPECT_THROW (pcl::SparseTSDFVolume v (p), pcl::BadArgumentException);
  p.voxel_size = -0.01f;
  EXPECT_THROW (pcl::SparseTSDFVolume v (p), pcl::BadArgumentException);
  p = params (0.01f);
  p.truncation_distance = 0.005f; // below one voxel
  EXPECT_THROW (pcl::SparseTSDFVolume v (p), pcl::BadArgumentException);
  p = params (0.01f);
  p.max_depth = p.min_depth;
  EXPECT_THROW (pcl::SparseTSDFVolume v (p), pcl::BadArgumentException);
  EXPECT_NO_THROW (pcl::SparseTSDFVolume v (params (0.01f, 1.f)));
  // The weight cap must fit the 8-bit weight codes.
  p = params (0.01f);
  p.max_weight = pcl::TSDFBlock::kMaxWeight + 1.f;
  EXPECT_THROW (pcl::SparseTSDFVolume v (p), pcl::BadArgumentException);
  p.max_weight = pcl::TSDFBlock::kMaxWeight;
  EXPECT_NO_THROW (pcl::SparseTSDFVolume v (p));
}

// The 8-bit weight and 16-bit distance codes of TSDFBlock, against their documented grids.
TEST (TSDFBlock, WeightAndDistanceCodes)
{
  using B = pcl::TSDFBlock;
  // Integer weights (ordinary updates) are exact up to the cap, as are multiples of 1/64 below 1.
  for (int w = 1; w <= static_cast<int> (B::kMaxWeight); ++w)
    EXPECT_EQ (B::decodeWeight (B::encodeWeight (static_cast<float> (w))), static_cast<float> (w)) << w;
  for (int k = 1; k < 64; ++k)
    EXPECT_EQ (B::decodeWeight (B::encodeWeight (k / 64.f)), k / 64.f) << k;
  // A positive weight never rounds to "unobserved"; others round to the nearest code.
  EXPECT_EQ (B::encodeWeight (0.001f), 1);
  EXPECT_EQ (B::decodeWeight (B::encodeWeight (0.01f)), 1.f / 64.f);
  EXPECT_EQ (B::decodeWeight (B::encodeWeight (2.4f)), 2.f);
  EXPECT_EQ (B::decodeWeight (B::encodeWeight (2.5f)), 3.f);
  EXPECT_EQ (B::decodeWeight (0), 0.f);
  EXPECT_EQ (B::decodeWeight (255), B::kMaxWeight);
  // Distances: ±truncation are the extreme codes, and any distance in between comes back
  // within half a code (truncation / 65534), plus the float rounding of d / unit near 32767
  // (an ulp there is 1/256 of a code): 0.51 codes.
  const float trunc = 0.02f, unit = trunc / B::kDistanceCodeMax, inv = B::kDistanceCodeMax / trunc;
  EXPECT_EQ (B::encodeDistance (trunc, inv), B::kDistanceCodeMax);
  EXPECT_EQ (B::encodeDistance (-trunc, inv), -B::kDistanceCodeMax);
  EXPECT_EQ (B::encodeDistance (2.f * trunc, inv), B::kDistanceCodeMax) << "clamped";
  EXPECT_EQ (B::encodeDistance (0.f, inv), 0);
  std::mt19937 rng (3);
  std::uniform_real_distribution<float> d (-trunc, trunc);
  for (int i = 0; i < 10000; ++i)
  {
    const float x = d (rng);
    EXPECT_LE (std::abs (static_cast<float> (B::encodeDistance (x, inv)) * unit - x), 0.51f * unit) << x;
  }
}

TEST (SparseTSDFVolume, RejectsBadInputAndStaysUnchanged)
{
  pcl::SparseTSDFVolume volume (params (0.02f));
  const pcl::CameraIntrinsics k = pcl_ge_test::smallCamera ();
  const AnalyticScene plane = pcl_ge_test::planeScene (2.f, 0.f);
  const Eigen::Isometry3f pose = planePoses ()[0];
  auto cloud = pcl_ge_test::renderScene (plane, k, pose);

  // Every rejection says why (getLastError(), the same words as the log).
  auto rejected = [] (pcl::SparseTSDFVolume& v, const std::string& reason)
  {
    EXPECT_FALSE (v.integrate ());
    EXPECT_NE (v.getLastError ().find (reason), std::string::npos) << v.getLastError ();
  };
  rejected (volume, "no input");

  // Unorganized cloud.
  pcl::PointCloud<pcl::PointXYZ>::Ptr flat (new pcl::PointCloud<pcl::PointXYZ> (*cloud));
  flat->width = static_cast<std::uint32_t> (flat->size ());
  flat->height = 1;
  volume.setInputCloud<pcl::PointXYZ> (flat);
  volume.setSensorPose (pose);
  rejected (volume, "not organized");

  // Intrinsics that do not match the image size.
  volume.setIntrinsics (pcl::CameraIntrinsics (140.f, 140.f, 79.5f, 59.5f, 320, 240));
  volume.setInputCloud<pcl::PointXYZ> (cloud);
  rejected (volume, "intrinsics are for 320 × 240");

  // Non-rigid pose.
  volume.setIntrinsics (k);
  Eigen::Isometry3f scaled = pose;
  scaled.linear () *= 1.1f;
  volume.setSensorPose (scaled);
  rejected (volume, "not rigid");

  // All-NaN frame.
  pcl::PointCloud<pcl::PointXYZ>::Ptr nan_cloud (new pcl::PointCloud<pcl::PointXYZ> (k.width, k.height));
  for (auto& p : *nan_cloud)
    p.x = p.y = p.z = std::numeric_limits<float>::quiet_NaN ();
  volume.setSensorPose (pose);
  volume.setInputCloud<pcl::PointXYZ> (nan_cloud);
  rejected (volume, "no valid depth");

  // A carve-only mask of the wrong size.
  volume.setInputCloud<pcl::PointXYZ> (cloud);
  volume.setInputCarveOnlyMask (std::vector<std::uint8_t> (10, 1));
  rejected (volume, "carve-only mask has 10 entries");
  volume.setInputCarveOnlyMask ({});

  // A depth image without intrinsics; a null image.
  pcl::SparseTSDFVolume fresh (params (0.02f));
  std::vector<std::uint16_t> depth (static_cast<std::size_t> (k.width) * k.height, 1000);
  fresh.setInputDepthImage (depth.data (), k.width, k.height, 1000.f);
  rejected (fresh, "needs intrinsics");
  fresh.setIntrinsics (k);
  fresh.setInputDepthImage (static_cast<const std::uint16_t*> (nullptr), k.width, k.height, 1000.f);
  rejected (fresh, "null");
  fresh.setInputDepthImage (depth.data (), k.width, k.height, 0.f);
  rejected (fresh, "depth scale");

  EXPECT_EQ (volume.numBlocks (), 0u);
  EXPECT_EQ (volume.modificationCount (), 0u);
  EXPECT_EQ (fresh.numBlocks (), 0u);

  // And a good frame afterwards works, and clears the error.
  volume.setInputCloud<pcl::PointXYZ> (cloud);
  EXPECT_TRUE (volume.integrate ());
  EXPECT_TRUE (volume.getLastError ().empty ()) << volume.getLastError ();
  EXPECT_GT (volume.numBlocks (), 0u);
}

TEST (SparseTSDFVolume, DistanceAndGradientOfAPlane)
{
  const float vs = 0.01f;
  pcl::SparseTSDFVolume volume (params (vs));
  fuse (volume, pcl_ge_test::planeScene (3.f, 0.f), planePoses ());
  std::mt19937 rng (7);
  std::uniform_real_distribution<float> xy (-0.15f, 0.15f), z (-0.02f, 0.03f);
  int checked = 0;
  for (int i = 0; i < 500; ++i)
  {
    const Eigen::Vector3f p (xy (rng), xy (rng), z (rng));
    float d;
    Eigen::Vector3f g;
    if (!volume.getDistanceAndGradient (p, d, g))
      continue;
    ++checked;
    // Cameras look down at the floor almost frontally: the projective distance is the
    // height above the floor (up to the obliquity of the rays).
    EXPECT_NEAR (d, p.z (), 0.15f * std::abs (p.z ()) + 0.25f * vs) << "seed 7, point " << p.transpose ();
    EXPECT_GT (g.normalized ().z (), 0.9f) << p.transpose ();
  }
  EXPECT_GT (checked, 300);
  float d;
  EXPECT_FALSE (volume.getDistance (Eigen::Vector3f (5.f, 5.f, 5.f), d))
    << "unobserved space has no distance";
}

TEST (SparseTSDFVolume, AllocatesOnlyTheTruncationBand)
{
  const float vs = 0.01f;
  pcl::SparseTSDFVolume volume (params (vs));
  fuse (volume, pcl_ge_test::planeScene (3.f, 0.f), planePoses ());
  const float bs = 8 * vs;
  for (const auto& b : volume.getBlockIndices ())
  {
    // Every block is within the band plus one block of the plane z = 0.
    const float z_lo = b.z () * bs, z_hi = z_lo + bs;
    EXPECT_LT (z_lo, volume.getTruncationDistance () + 1e-6f);
    EXPECT_GT (z_hi, -volume.getTruncationDistance () - 1e-6f);
  }
  EXPECT_GT (volume.numBlocks (), 10u);
}

TEST (SparseTSDFVolume, ResultDoesNotDependOnThreadCount)
{
  const AnalyticScene sphere = pcl_ge_test::sphereScene ({0.f, 0.f, 0.2f}, 0.15f);
  const auto poses = pcl_ge_test::posesAround (sphere.center, 0.8f, 0.3f, 4);
  pcl::SparseTSDFVolume one (params (0.01f, 4.f, 1));
  fuse (one, sphere, poses);
  pcl::SparseTSDFVolume many (params (0.01f, 4.f, 3));
  fuse (many, sphere, poses);
  EXPECT_TRUE (sameVoxels (one, many));
}

TEST (SparseTSDFVolume, DepthImageEqualsOrganizedCloud)
{
  const pcl::CameraIntrinsics k = pcl_ge_test::smallCamera ();
  const AnalyticScene plane = pcl_ge_test::planeScene (3.f, 0.f);
  const Eigen::Isometry3f pose = planePoses ()[1];
  auto cloud = pcl_ge_test::renderScene (plane, k, pose);
  std::vector<std::uint16_t> mm (cloud->size ());
  pcl::PointCloud<pcl::PointXYZ>::Ptr rounded (new pcl::PointCloud<pcl::PointXYZ> (*cloud));
  for (std::size_t i = 0; i < cloud->size (); ++i)
  {
    const float z = (*cloud)[i].z;
    mm[i] = std::isfinite (z) ? static_cast<std::uint16_t> (std::lround (z * 1000.f)) : 0;
    // The same arithmetic as setInputDepthImage (units times the inverse scale).
    (*rounded)[i].z = mm[i] ? mm[i] * (1.f / 1000.f) : std::numeric_limits<float>::quiet_NaN ();
  }
  pcl::SparseTSDFVolume a (params (0.01f)), b (params (0.01f));
  a.setIntrinsics (k);
  a.setInputDepthImage (mm.data (), k.width, k.height, 1000.f);
  a.setSensorPose (pose);
  ASSERT_TRUE (a.integrate ());
  b.setIntrinsics (k);
  b.setInputCloud<pcl::PointXYZ> (rounded);
  b.setSensorPose (pose);
  ASSERT_TRUE (b.integrate ());
  EXPECT_TRUE (sameVoxels (a, b));
}

TEST (SparseTSDFVolume, EstimatesIntrinsicsFromTheCloud)
{
  const pcl::CameraIntrinsics k = pcl_ge_test::smallCamera ();
  const AnalyticScene plane = pcl_ge_test::planeScene (3.f, 0.f);
  const Eigen::Isometry3f pose = planePoses ()[0];
  pcl::SparseTSDFVolume given (params (0.01f)), estimated (params (0.01f));
  given.setIntrinsics (k);
  given.setInputCloud<pcl::PointXYZ> (pcl_ge_test::renderScene (plane, k, pose));
  given.setSensorPose (pose);
  ASSERT_TRUE (given.integrate ());
  estimated.setInputCloud<pcl::PointXYZ> (pcl_ge_test::renderScene (plane, k, pose));
  estimated.setSensorPose (pose);
  ASSERT_TRUE (estimated.integrate ());
  EXPECT_EQ (given.numBlocks (), estimated.numBlocks ());
}

TEST (SparseTSDFVolume, KeepsColor)
{
  auto p = params (0.01f);
  p.use_color = true;
  pcl::SparseTSDFVolume volume (p);
  const pcl::CameraIntrinsics k = pcl_ge_test::smallCamera ();
  const Eigen::Isometry3f pose = planePoses ()[0];
  auto xyz = pcl_ge_test::renderScene (pcl_ge_test::planeScene (3.f, 0.f), k, pose);
  pcl::PointCloud<pcl::PointXYZRGB>::Ptr cloud (new pcl::PointCloud<pcl::PointXYZRGB> (k.width, k.height));
  for (std::size_t i = 0; i < xyz->size (); ++i)
  {
    (*cloud)[i].getVector3fMap () = (*xyz)[i].getVector3fMap ();
    (*cloud)[i].r = 200;
    (*cloud)[i].g = 40;
    (*cloud)[i].b = 10;
  }
  volume.setIntrinsics (k);
  volume.setInputCloud<pcl::PointXYZRGB> (cloud);
  volume.setSensorPose (pose);
  ASSERT_TRUE (volume.integrate ());
  int seen = 0;
  for (const auto& idx : volume.getBlockIndices ())
  {
    const pcl::TSDFBlock* b = volume.findBlock (idx);
    // Colour is allocated with the first voxel update of a coloured frame.
    if (b->rgb.empty ())
    {
      for (int i = 0; i < pcl::TSDFBlock::kVoxels; ++i)
        EXPECT_FALSE (b->observed (i));
      continue;
    }
    ASSERT_EQ (b->rgb.size (), 3u * pcl::TSDFBlock::kVoxels);
    for (int i = 0; i < pcl::TSDFBlock::kVoxels; ++i)
      if (b->observed (i))
      {
        EXPECT_EQ (b->rgb[3 * i], 200);
        EXPECT_EQ (b->rgb[3 * i + 1], 40);
        EXPECT_EQ (b->rgb[3 * i + 2], 10);
        ++seen;
      }
  }
  EXPECT_GT (seen, 100);
}

TEST (SparseTSDFVolume, MemoryBudgetRejectsTheFrameAndLeavesTheMapUnchanged)
{
  const AnalyticScene plane = pcl_ge_test::planeScene (3.f, 0.f);
  pcl::SparseTSDFVolume volume (params (0.01f));
  fuse (volume, plane, {planePoses ()[0]});
  const std::size_t blocks = volume.numBlocks ();
  const std::uint64_t count = volume.modificationCount ();
  pcl::SparseTSDFVolume copy (params (0.01f));
  fuse (copy, plane, {planePoses ()[0]});
  // A budget just above the current use: the next view's new blocks do not fit.
  volume.setMemoryBudget (volume.memoryUsage () + 1000);
  const pcl::CameraIntrinsics k = pcl_ge_test::smallCamera ();
  const Eigen::Isometry3f far_pose = pcl_ge_test::lookAt ({2.f, 2.f, 1.f}, {1.5f, 1.5f, 0.f});
  volume.setInputCloud<pcl::PointXYZ> (pcl_ge_test::renderScene (plane, k, far_pose));
  volume.setSensorPose (far_pose);
  EXPECT_FALSE (volume.integrate ());
  EXPECT_NE (volume.getLastError ().find ("memory budget"), std::string::npos) << volume.getLastError ();
  EXPECT_EQ (volume.numBlocks (), blocks);
  EXPECT_EQ (volume.modificationCount (), count);
  EXPECT_TRUE (sameVoxels (volume, copy));
  volume.setMemoryBudget (0);
  EXPECT_TRUE (volume.integrate ());
  EXPECT_GT (volume.numBlocks (), blocks);
}

TEST (SparseTSDFVolume, SaveLoadRoundTrip)
{
  auto p = params (0.01f);
  p.use_color = true;
  pcl::SparseTSDFVolume volume (p);
  fuse (volume, pcl_ge_test::sphereScene ({0.f, 0.f, 0.2f}, 0.15f),
        pcl_ge_test::posesAround ({0.f, 0.f, 0.2f}, 0.8f, 0.3f, 3));
  const std::string path = tempPath ("roundtrip.tsdf");
  ASSERT_TRUE (volume.save (path));
  EXPECT_FALSE (std::filesystem::exists (path + ".tmp"));
  // Loading replaces the parameters too (a default volume: 1 cm voxels, no color).
  pcl::SparseTSDFVolume loaded (params (0.02f));
  ASSERT_TRUE (loaded.load (path)) << loaded.getLastError ();
  EXPECT_TRUE (loaded.getLastError ().empty ());
  EXPECT_TRUE (sameVoxels (volume, loaded));
  EXPECT_EQ (loaded.numFreeBlocks (), volume.numFreeBlocks ());
  EXPECT_EQ (loaded.getParameters ().use_color, true);
  EXPECT_FLOAT_EQ (loaded.getVoxelSize (), 0.01f);
  EXPECT_GT (loaded.modificationCount (), volume.modificationCount ()) << "a load counts as a modification";

  // Loading into a volume with contents replaces them, and restamps every block so that
  // meshers of the old contents see the change.
  pcl::SparseTSDFVolume used (params (0.01f));
  fuse (used, pcl_ge_test::planeScene (3.f, 0.f), {planePoses ()[0]});
  const std::uint64_t before = used.modificationCount ();
  ASSERT_TRUE (used.load (path)) << used.getLastError ();
  EXPECT_TRUE (sameVoxels (volume, used));
  EXPECT_GT (used.modificationCount (), before);
  for (const auto& idx : used.getBlockIndices ())
    EXPECT_EQ (used.findBlock (idx)->stamp, used.modificationCount ());
  std::filesystem::remove (path);
}

TEST (SparseTSDFVolume, LoadRejectsCorruptTruncatedAndForeignFiles)
{
  pcl::SparseTSDFVolume volume (params (0.02f));
  fuse (volume, pcl_ge_test::planeScene (3.f, 0.f), {planePoses ()[0]});
  const std::string path = tempPath ("corrupt.tsdf");
  ASSERT_TRUE (volume.save (path));
  std::string bytes;
  {
    std::ifstream in (path, std::ios::binary);
    bytes.assign (std::istreambuf_iterator<char> (in), {});
  }
  auto write = [&] (const std::string& data)
  {
    std::ofstream out (path, std::ios::binary | std::ios::trunc);
    out.write (data.data (), static_cast<std::streamsize> (data.size ()));
  };
  // A failed load says why and leaves the volume as it was.
  pcl::SparseTSDFVolume target (params (0.01f));
  fuse (target, pcl_ge_test::planeScene (3.f, 0.f), {planePoses ()[1]});
  pcl::SparseTSDFVolume copy (params (0.01f));
  fuse (copy, pcl_ge_test::planeScene (3.f, 0.f), {planePoses ()[1]});
  const std::uint64_t count = target.modificationCount ();
  auto expectRejected = [&] (const std::string& expected_reason)
  {
    EXPECT_FALSE (target.load (path));
    const std::string& error = target.getLastError ();
    EXPECT_NE (error.find (path), std::string::npos) << error;
    EXPECT_NE (error.find (expected_reason), std::string::npos) << error;
    EXPECT_TRUE (sameVoxels (target, copy));
    EXPECT_FLOAT_EQ (target.getVoxelSize (), 0.01f);
    EXPECT_EQ (target.modificationCount (), count);
  };
  // Truncated.
  write (bytes.substr (0, bytes.size () / 2));
  expectRejected ("truncated");
  // One flipped bit in the voxel data.
  std::string flipped = bytes;
  flipped[bytes.size () / 2] ^= 0x10;
  write (flipped);
  expectRejected ("checksum");
  // Wrong version.
  std::string version = bytes;
  version[8] = 99;
  write (version);
  expectRejected ("version");
  // Not a volume at all, empty, missing.
  write ("ply\nformat ascii 1.0\n");
  expectRejected ("bad magic");
  write ("");
  expectRejected ("");
  std::filesystem::remove (path);
  expectRejected ("cannot read");
  // And the original file still loads.
  write (bytes);
  EXPECT_TRUE (target.load (path)) << target.getLastError ();
  EXPECT_TRUE (target.getLastError ().empty ());
  EXPECT_TRUE (sameVoxels (target, volume));
  std::filesystem::remove (path);
}

// Version 2 files (float distance and weight per voxel, colour in every block) still load,
// converted to the nearest codes: a file written in that layout from a volume's decoded
// voxels loads back into the same codes.
TEST (SparseTSDFVolume, LoadsVersion2FilesIntoTheCodes)
{
  auto p = params (0.01f);
  p.use_color = true;
  p.track_free_space = false; // no free blocks: the file is the header and the blocks
  pcl::SparseTSDFVolume volume (p);
  fuse (volume, pcl_ge_test::planeScene (3.f, 0.f), planePoses ());
  ASSERT_EQ (volume.numFreeBlocks (), 0u);
  std::string bytes;
  auto put
    = [&bytes] (const void* data, std::size_t n) { bytes.append (static_cast<const char*> (data), n); };
  const std::uint32_t version = 2;
  put ("PCLGTSDF", 8);
  put (&version, 4);
  for (float f : {p.voxel_size, p.truncation_distance, p.max_weight, p.min_depth, p.max_depth})
    put (&f, 4);
  const std::uint8_t flags[4] = {1, 0, 0, 1};
  put (flags, 4);
  const std::uint64_t counts[3] = {volume.modificationCount (), volume.numBlocks (), 0};
  put (counts, sizeof (counts));
  for (const auto& idx : volume.getBlockIndices ())
  {
    const pcl::TSDFBlock* b = volume.findBlock (idx);
    put (idx.data (), 12);
    put (&b->stamp, 8);
    for (int i = 0; i < pcl::TSDFBlock::kVoxels; ++i)
    {
      const pcl::TSDFVoxel v = b->voxel (i);
      put (&v.sdf, 4);
      put (&v.weight, 4);
    }
    const std::vector<std::uint8_t> rgb = b->rgb.empty () ? std::vector<std::uint8_t> (3 * 512, 0) : b->rgb;
    put (rgb.data (), rgb.size ());
    put (b->evidence.data (), 64);
    put (b->free.data (), 64);
  }
  boost::crc_32_type crc;
  crc.process_bytes (bytes.data (), bytes.size ());
  const std::uint32_t checksum = crc.checksum ();
  put (&checksum, 4);
  const std::string path = tempPath ("v2.tsdf");
  {
    std::ofstream out (path, std::ios::binary);
    out << bytes;
  }
  pcl::SparseTSDFVolume loaded;
  ASSERT_TRUE (loaded.load (path)) << loaded.getLastError ();
  ASSERT_EQ (loaded.numBlocks (), volume.numBlocks ());
  for (const auto& idx : volume.getBlockIndices ())
  {
    const pcl::TSDFBlock* a = volume.findBlock (idx);
    const pcl::TSDFBlock* b = loaded.findBlock (idx);
    ASSERT_NE (b, nullptr);
    EXPECT_EQ (a->sdf, b->sdf);
    EXPECT_EQ (a->weight, b->weight);
    EXPECT_EQ (a->evidence, b->evidence);
    if (!a->rgb.empty ())
      EXPECT_EQ (a->rgb, b->rgb);
  }
  // A weight cap the codes cannot hold is refused with the reason.
  const float big = 1000.f;
  std::memcpy (&bytes[8 + 4 + 8], &big, 4);
  boost::crc_32_type crc2;
  crc2.process_bytes (bytes.data (), bytes.size () - 4);
  const std::uint32_t checksum2 = crc2.checksum ();
  std::memcpy (&bytes[bytes.size () - 4], &checksum2, 4);
  {
    std::ofstream out (path, std::ios::binary | std::ios::trunc);
    out << bytes;
  }
  EXPECT_FALSE (loaded.load (path));
  EXPECT_NE (loaded.getLastError ().find ("max_weight"), std::string::npos) << loaded.getLastError ();
  std::filesystem::remove (path);
}

TEST (SparseTSDFVolume, FailedSaveLeavesTheOldFileIntact)
{
  pcl::SparseTSDFVolume volume (params (0.02f));
  fuse (volume, pcl_ge_test::planeScene (3.f, 0.f), {planePoses ()[0]});
  const std::string dir = tempPath ("dir");
  std::filesystem::create_directories (dir);
  const std::string path = dir + "/map.tsdf";
  ASSERT_TRUE (volume.save (path));
  const auto size = std::filesystem::file_size (path);
  // A directory where the temporary file must go: the save fails before touching `path`.
  std::filesystem::create_directories (path + ".tmp");
  pcl::SparseTSDFVolume bigger (params (0.02f));
  fuse (bigger, pcl_ge_test::planeScene (3.f, 0.f), planePoses ());
  EXPECT_FALSE (bigger.save (path));
  EXPECT_NE (bigger.getLastError ().find (path + ".tmp"), std::string::npos) << bigger.getLastError ();
  EXPECT_EQ (std::filesystem::file_size (path), size);
  pcl::SparseTSDFVolume reread;
  EXPECT_TRUE (reread.load (path)) << reread.getLastError ();
  EXPECT_TRUE (sameVoxels (reread, volume));
  std::filesystem::remove_all (dir);
}

// ------------------------------------------------------------------------- occupancy
TEST (TSDFOccupancy, LabelsSurfaceFreeAndUnknownSpace)
{
  const float vs = 0.01f;
  pcl::SparseTSDFVolume volume (params (vs));
  fuse (volume, pcl_ge_test::planeScene (3.f, 0.f), planePoses ());
  // At the floor: occupied.
  EXPECT_EQ (volume.labelAt ({0.f, 0.f, 0.001f}, vs), pcl::CellLabel::BACKGROUND);
  // Just in front of it, inside the band: free.
  EXPECT_EQ (volume.labelAt ({0.f, 0.f, 0.025f}, vs), pcl::CellLabel::FREE);
  // Far in front, outside the band: free thanks to free-space tracking.
  EXPECT_EQ (volume.labelAt ({0.f, 0.f, 0.4f}, vs), pcl::CellLabel::FREE);
  // Behind the floor beyond the band, and far away: never observed.
  EXPECT_EQ (volume.labelAt ({0.f, 0.f, -0.2f}, vs), pcl::CellLabel::UNKNOWN);
  EXPECT_EQ (volume.labelAt ({9.f, 9.f, 9.f}, vs), pcl::CellLabel::UNKNOWN);
  EXPECT_GT (volume.numFreeBlocks (), 0u);

  auto p = params (vs);
  p.track_free_space = false;
  pcl::SparseTSDFVolume untracked (p);
  fuse (untracked, pcl_ge_test::planeScene (3.f, 0.f), planePoses ());
  EXPECT_EQ (untracked.labelAt ({0.f, 0.f, 0.4f}, vs), pcl::CellLabel::UNKNOWN);
  EXPECT_EQ (untracked.numFreeBlocks (), 0u);
}

TEST (TSDFOccupancy, GetCellsAgreesWithLabelAt)
{
  const AnalyticScene box = pcl_ge_test::boxScene ({0.f, 0.f, 0.1f}, {0.2f, 0.3f, 0.2f});
  pcl::SparseTSDFVolume volume (params (0.01f));
  fuse (volume, box, pcl_ge_test::posesAround (box.center, 0.7f, 0.4f, 3));
  const unsigned seed = 11;
  std::mt19937 rng (seed);
  std::uniform_real_distribution<float> res_dist (0.004f, 0.03f), off (-0.05f, 0.05f);
  for (int trial = 0; trial < 6; ++trial)
  {
    const float res = trial == 0 ? 0.01f : res_dist (rng);
    const Eigen::Vector3f lo (-0.2f + off (rng), -0.25f + off (rng), -0.05f + off (rng));
    const Eigen::AlignedBox3f region (lo, lo + Eigen::Vector3f (0.35f, 0.45f, 0.3f));
    std::vector<pcl::OccupancyCell> cells;
    ASSERT_TRUE (volume.getCells (region, res, true, cells));
    std::map<std::tuple<int, int, int>, pcl::CellLabel> by_index;
    for (const auto& c : cells)
    {
      EXPECT_TRUE (
        by_index.emplace (std::make_tuple (c.index.x (), c.index.y (), c.index.z ()), c.label).second)
        << "a cell appears twice (seed " << seed << ", trial " << trial << ")";
      EXPECT_NE (c.label, pcl::CellLabel::FREE);
    }
    int occupied = 0;
    // Every cell of the region: labelAt agrees with getCells (absent = Free).
    const Eigen::Vector3i c0 ((region.min () / res).array ().floor ().cast<int> ());
    const Eigen::Vector3i c1 ((region.max () / res).array ().floor ().cast<int> ());
    for (int z = c0.z (); z <= c1.z (); ++z)
      for (int y = c0.y (); y <= c1.y (); ++y)
        for (int x = c0.x (); x <= c1.x (); ++x)
        {
          const Eigen::Vector3f centre = (Eigen::Vector3f (x, y, z) + Eigen::Vector3f::Constant (0.5f)) * res;
          if (!region.contains (centre))
            continue;
          auto it = by_index.find (std::make_tuple (x, y, z));
          const pcl::CellLabel expected = it == by_index.end () ? pcl::CellLabel::FREE : it->second;
          ASSERT_EQ (volume.labelAt (centre, res), expected)
            << "cell " << x << " " << y << " " << z << " res " << res << " seed " << seed << " trial "
            << trial;
          occupied += expected == pcl::CellLabel::BACKGROUND;
        }
    EXPECT_GT (occupied, 0) << "trial " << trial;
    // Without unknown cells only the occupied ones remain.
    std::vector<pcl::OccupancyCell> occ;
    ASSERT_TRUE (volume.getCells (region, res, false, occ));
    EXPECT_EQ (static_cast<int> (occ.size ()), occupied);
  }
  std::vector<pcl::OccupancyCell> cells;
  EXPECT_FALSE (volume.getCells (Eigen::AlignedBox3f (), 0.01f, true, cells));
  EXPECT_FALSE (volume.getCells (Eigen::AlignedBox3f (Eigen::Vector3f::Zero (), Eigen::Vector3f::Ones ()),
                                 0.f, true, cells));
}

TEST (TSDFOccupancy, SurfaceCellsAreOccupiedAtCoarserResolution)
{
  // Conservative for collision checks: every cell the true surface passes through is
  // occupied (checked at the box's face centres at 2 cm cells over 1 cm voxels).
  const AnalyticScene box = pcl_ge_test::boxScene ({0.f, 0.f, 0.1f}, {0.2f, 0.3f, 0.2f});
  pcl::SparseTSDFVolume volume (params (0.01f));
  fuse (volume, box, pcl_ge_test::posesAround (box.center, 0.7f, 0.5f, 4));
  for (const Eigen::Vector3f& p : {Eigen::Vector3f (0.1f, 0.f, 0.1f), Eigen::Vector3f (-0.1f, 0.05f, 0.1f),
                                   Eigen::Vector3f (0.f, 0.15f, 0.12f), Eigen::Vector3f (0.02f, 0.f, 0.2f)})
    EXPECT_EQ (volume.labelAt (p, 0.02f), pcl::CellLabel::BACKGROUND) << p.transpose ();
}

TEST (SparseTSDFVolume, DenseExportMatchesVoxels)
{
  pcl::SparseTSDFVolume volume (params (0.01f));
  fuse (volume, pcl_ge_test::planeScene (3.f, 0.f), {planePoses ()[0]});
  pcl::TSDFDenseGrid grid;
  const Eigen::AlignedBox3f region (Eigen::Vector3f (-0.1f, -0.1f, -0.05f),
                                    Eigen::Vector3f (0.1f, 0.1f, 0.05f));
  ASSERT_TRUE (volume.exportDenseRegion (region, grid));
  EXPECT_EQ (grid.size, Eigen::Vector3i (20, 20, 10));
  for (int z = 0; z < grid.size.z (); ++z)
    for (int y = 0; y < grid.size.y (); ++y)
      for (int x = 0; x < grid.size.x (); ++x)
      {
        pcl::TSDFVoxel v;
        const Eigen::Vector3i g = grid.origin_voxel + Eigen::Vector3i (x, y, z);
        const std::size_t i = x + grid.size.x () * (y + grid.size.y () * static_cast<std::size_t> (z));
        if (volume.getVoxel (g, v))
        {
          EXPECT_EQ (grid.sdf[i], v.sdf);
          EXPECT_EQ (grid.weight[i], v.weight);
        }
        else
          EXPECT_EQ (grid.weight[i], 0.f);
      }
  EXPECT_FALSE (volume.exportDenseRegion (region, grid, 100)) << "over the voxel limit";
}
