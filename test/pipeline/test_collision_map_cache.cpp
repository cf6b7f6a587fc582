// CollisionMapCache: a compatible cached file is reused; a file under the same name that is
// for another gripper, grid or resolution, or that is damaged, is never used: the map is
// precomputed again and the file replaced.
#include <pcl_grasp_envelope/pipeline/collision_map_cache.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace
{

constexpr float kResolution = 0.02f;

/** A small grid, so that every precomputation takes milliseconds. */
pcl::GraspEnvelopePrimitive
smallCylinder ()
{
  return pcl::GraspEnvelopePrimitive::cylinder (0.1f, 0.2f, 5, 40, -0.03f, 0.03f, 3);
}

std::string
scratchDir (const std::string& name)
{
  const fs::path dir = fs::path (PCL_GE_BINARY_DIR) / "test_scratch" / "collision_map_cache" / name;
  fs::remove_all (dir);
  return dir.string ();
}

std::vector<std::string>
filesIn (const std::string& directory)
{
  std::vector<std::string> names;
  if (fs::is_directory (directory))
    for (const auto& e : fs::directory_iterator (directory))
      names.push_back (e.path ().filename ().string ());
  return names;
}

pcl::CollisionMap
precompute (const pcl::GripperModel& gripper, const pcl::GraspEnvelopePrimitive& primitive, float resolution)
{
  pcl::CollisionMapPrecompute pre;
  pre.setGripper (gripper);
  pre.setPrimitive (primitive);
  pre.setResolution (resolution);
  pcl::CollisionMap map;
  EXPECT_TRUE (pre.compute (map));
  return map;
}

/** Puts something under the name the cache files the velvet-fingers small-cylinder map at
 * kResolution, then checks that obtain() rejects it (the reason containing \a expected),
 * precomputes, and replaces the file with one a second cache then loads. */
void
expectReplaced (const std::string& name, const std::function<void (const std::string& path)>& plant,
                const std::string& expected)
{
  SCOPED_TRACE (name);
  const pcl::GripperModel gripper = pcl::GripperModel::velvetFingers ();
  const pcl::GraspEnvelopePrimitive grid = smallCylinder ();
  pcl::CollisionMapCache cache (scratchDir (name));
  const std::string path = cache.getPath (gripper, grid, kResolution);
  ASSERT_FALSE (path.empty ());
  fs::create_directories (cache.getDirectory ());
  plant (path);
  ASSERT_TRUE (fs::exists (path));

  pcl::CollisionMapCache::Entry entry;
  ASSERT_TRUE (cache.obtain (gripper, grid, kResolution, entry)) << cache.getLastError ();
  EXPECT_EQ (entry.origin, pcl::CollisionMapCache::Origin::PRECOMPUTED_AND_CACHED);
  EXPECT_EQ (entry.path, path);
  EXPECT_FALSE (entry.rejected.empty ()) << "a rejected file is reported";
  EXPECT_NE (entry.rejected.find (expected), std::string::npos) << "rejected: '" << entry.rejected << "'";
  ASSERT_TRUE (entry.map);
  std::string why;
  EXPECT_TRUE (entry.map->isCompatible (gripper, grid, kResolution, &why)) << why;

  // The file was replaced: it now loads for what was asked, and the next run uses it.
  pcl::CollisionMap back;
  EXPECT_TRUE (back.load (path, gripper, grid, kResolution)) << back.getLastError ();
  EXPECT_EQ (back.getEntryCount (), entry.map->getEntryCount ());
  pcl::CollisionMapCache again (cache.getDirectory ());
  pcl::CollisionMapCache::Entry reused;
  ASSERT_TRUE (again.obtain (gripper, grid, kResolution, reused)) << again.getLastError ();
  EXPECT_EQ (reused.origin, pcl::CollisionMapCache::Origin::CACHE_FILE);
  EXPECT_TRUE (reused.rejected.empty ()) << reused.rejected;
  EXPECT_EQ (filesIn (cache.getDirectory ()).size (), 1u) << "no temporary file is left behind";
}

} // namespace

TEST (CollisionMapCache, WithoutDirectoryPrecomputesAndKeepsNothing)
{
  pcl::CollisionMapCache cache;
  EXPECT_TRUE (cache.getPath (pcl::GripperModel::velvetFingers (), smallCylinder (), kResolution).empty ());
  pcl::CollisionMapCache::Entry entry;
  ASSERT_TRUE (cache.obtain (pcl::GripperModel::velvetFingers (), smallCylinder (), kResolution, entry))
    << cache.getLastError ();
  ASSERT_TRUE (entry.map);
  EXPECT_FALSE (entry.map->empty ());
  EXPECT_EQ (entry.origin, pcl::CollisionMapCache::Origin::PRECOMPUTED);
  EXPECT_TRUE (entry.path.empty ());
  EXPECT_EQ (entry.describe (), "precomputed");
  EXPECT_TRUE (cache.getLastError ().empty ());
}

TEST (CollisionMapCache, CompatibleFileIsReused)
{
  const pcl::GripperModel gripper = pcl::GripperModel::velvetFingers ();
  const pcl::GraspEnvelopePrimitive grid = smallCylinder ();
  const std::string dir = scratchDir ("reuse") + "/nested"; // created on the first write
  pcl::CollisionMapCache cache (dir);
  pcl::CollisionMapCache::Entry first;
  ASSERT_TRUE (cache.obtain (gripper, grid, kResolution, first)) << cache.getLastError ();
  EXPECT_EQ (first.origin, pcl::CollisionMapCache::Origin::PRECOMPUTED_AND_CACHED);
  EXPECT_EQ (first.path, cache.getPath (gripper, grid, kResolution));
  EXPECT_EQ (first.describe (), "precomputed, cached in " + first.path);
  EXPECT_TRUE (first.rejected.empty ());
  ASSERT_TRUE (fs::exists (first.path));
  EXPECT_EQ (filesIn (dir).size (), 1u) << "no temporary file is left behind";
  const auto written = fs::last_write_time (first.path);

  // Another cache on the same directory (another run), with the grid posed elsewhere: the
  // pose is not part of the map.
  pcl::GraspEnvelopePrimitive posed = grid;
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity ();
  pose.translation () = Eigen::Vector3f (0.3f, -0.2f, 0.8f);
  posed.setPose (pose);
  pcl::CollisionMapCache run (dir);
  EXPECT_EQ (run.getPath (gripper, posed, kResolution), first.path);
  pcl::CollisionMapCache::Entry second;
  ASSERT_TRUE (run.obtain (gripper, posed, kResolution, second)) << run.getLastError ();
  EXPECT_EQ (second.origin, pcl::CollisionMapCache::Origin::CACHE_FILE);
  EXPECT_EQ (second.path, first.path);
  EXPECT_EQ (second.describe (), "cache " + first.path);
  EXPECT_TRUE (second.rejected.empty ());
  ASSERT_TRUE (second.map);
  EXPECT_EQ (second.map->getEntryCount (), first.map->getEntryCount ());
  EXPECT_EQ (second.map->getKeyCount (), first.map->getKeyCount ());
  EXPECT_EQ (fs::last_write_time (first.path), written) << "a compatible file is not rewritten";
}

TEST (CollisionMapCache, DifferentGripperGridOrResolutionGetDifferentFiles)
{
  pcl::CollisionMapCache cache (scratchDir ("names"));
  const std::string path = cache.getPath (pcl::GripperModel::velvetFingers (), smallCylinder (), kResolution);
  EXPECT_NE (cache.getPath (pcl::GripperModel::parallelJaw (), smallCylinder (), kResolution), path);
  EXPECT_NE (cache.getPath (pcl::GripperModel::velvetFingers (),
                            pcl::GraspEnvelopePrimitive::cylinder (0.1f, 0.2f, 6, 40, -0.03f, 0.03f, 3),
                            kResolution),
             path);
  EXPECT_NE (cache.getPath (pcl::GripperModel::velvetFingers (), smallCylinder (), 0.03f), path);
}

TEST (CollisionMapCache, FileForAnotherGripperIsRecomputedAndReplaced)
{
  expectReplaced (
    "other_gripper",
    [] (const std::string& path) {
      ASSERT_TRUE (precompute (pcl::GripperModel::parallelJaw (), smallCylinder (), kResolution).save (path));
    },
    "another gripper");
}

TEST (CollisionMapCache, FileForAnotherGridIsRecomputedAndReplaced)
{
  expectReplaced (
    "other_grid",
    [] (const std::string& path)
    {
      const auto other = pcl::GraspEnvelopePrimitive::cylinder (0.1f, 0.2f, 6, 40, -0.03f, 0.03f, 3);
      ASSERT_TRUE (precompute (pcl::GripperModel::velvetFingers (), other, kResolution).save (path));
    },
    "another primitive");
}

TEST (CollisionMapCache, FileForAnotherResolutionIsRecomputedAndReplaced)
{
  expectReplaced (
    "other_resolution",
    [] (const std::string& path)
    { ASSERT_TRUE (precompute (pcl::GripperModel::velvetFingers (), smallCylinder (), 0.03f).save (path)); },
    "another resolution");
}

TEST (CollisionMapCache, DamagedFilesAreRecomputedAndReplaced)
{
  const pcl::CollisionMap good
    = precompute (pcl::GripperModel::velvetFingers (), smallCylinder (), kResolution);
  expectReplaced (
    "not_a_map", [] (const std::string& path) { std::ofstream (path) << "this is not a collision map"; },
    "magic");
  expectReplaced (
    "truncated",
    [&good] (const std::string& path)
    {
      ASSERT_TRUE (good.save (path));
      fs::resize_file (path, fs::file_size (path) - 100);
    },
    "truncated");
  expectReplaced (
    "flipped_byte",
    [&good] (const std::string& path)
    {
      ASSERT_TRUE (good.save (path));
      const auto size = fs::file_size (path);
      std::fstream f (path, std::ios::in | std::ios::out | std::ios::binary);
      f.seekg (static_cast<std::streamoff> (size - 50));
      char c;
      f.read (&c, 1);
      c ^= 0x5a;
      f.seekp (static_cast<std::streamoff> (size - 50));
      f.write (&c, 1);
    },
    "corrupted");
  expectReplaced (
    "empty", [] (const std::string& path) { std::ofstream{path}; }, "");
}

TEST (CollisionMapCache, UnwritableDirectoryStillGivesTheMap)
{
  // The "directory" is a regular file: nothing can be created under it.
  const std::string blocker = scratchDir ("blocked");
  fs::create_directories (fs::path (blocker).parent_path ());
  std::ofstream (blocker) << "a file, not a directory";
  pcl::CollisionMapCache cache (blocker);
  pcl::CollisionMapCache::Entry entry;
  ASSERT_TRUE (cache.obtain (pcl::GripperModel::velvetFingers (), smallCylinder (), kResolution, entry))
    << cache.getLastError ();
  ASSERT_TRUE (entry.map);
  EXPECT_EQ (entry.origin, pcl::CollisionMapCache::Origin::PRECOMPUTED);
  EXPECT_TRUE (entry.path.empty ());
  EXPECT_TRUE (fs::is_regular_file (blocker));
  fs::remove (blocker);
}

TEST (CollisionMapCache, MapThatCannotBeBuiltIsAnError)
{
  pcl::CollisionMapCache cache (scratchDir ("bad_resolution"));
  pcl::CollisionMapCache::Entry entry;
  EXPECT_FALSE (cache.obtain (pcl::GripperModel::velvetFingers (), smallCylinder (), 0.f, entry));
  EXPECT_FALSE (entry.map);
  EXPECT_NE (cache.getLastError ().find ("cannot precompute"), std::string::npos) << cache.getLastError ();
  EXPECT_TRUE (filesIn (cache.getDirectory ()).empty ()) << "nothing is cached for a failure";
  // A later success clears the error.
  ASSERT_TRUE (cache.obtain (pcl::GripperModel::velvetFingers (), smallCylinder (), kResolution, entry));
  EXPECT_TRUE (cache.getLastError ().empty ());
}
