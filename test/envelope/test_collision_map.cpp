// CollisionMapPrecompute / CollisionMap: conservative footprints, file IO and validation.
#include <pcl_grasp_envelope/envelope/collision_map.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <random>

namespace
{

// A small grid keeps the suite fast; the symmetry machinery is the same as the paper's grid.
pcl::GraspEnvelopePrimitive
smallCylinder ()
{
  return pcl::GraspEnvelopePrimitive::cylinder (0.1f, 0.3f, 5, 36, -0.1f, 0.1f, 3);
}

pcl::GraspEnvelopePrimitive
smallSphere ()
{
  return pcl::GraspEnvelopePrimitive::sphere (0.1f, 0.3f, 4, 24, 0.f, 1.5f, 3);
}

const pcl::CollisionMap&
cachedMap (bool sphere, float res)
{
  static std::map<std::pair<bool, float>, pcl::CollisionMap> cache;
  auto it = cache.find ({sphere, res});
  if (it == cache.end ())
  {
    pcl::CollisionMapPrecompute pre;
    pre.setGripper (pcl::GripperModel::velvetFingers ());
    pre.setPrimitive (sphere ? smallSphere () : smallCylinder ());
    pre.setResolution (res);
    pcl::CollisionMap map;
    EXPECT_TRUE (pre.compute (map));
    it = cache.emplace (std::make_pair (sphere, res), std::move (map)).first;
  }
  return it->second;
}

// Whether the map lists sample (posture, j) as a palm hit / its finger hull at point p.
void
mapHits (const pcl::CollisionMap& map, const Eigen::Vector3f& p, int posture, int j, bool& palm,
         int& finger_lo, int& finger_hi)
{
  palm = false;
  finger_lo = 256;
  finger_hi = -1;
  std::uint32_t key;
  int t;
  if (!map.lookup (p, key, t))
    return;
  const int n = map.getStepCount ();
  auto [pb, pe] = map.palmRuns (key);
  for (auto r = pb; r != pe; ++r)
    if (r->posture == posture)
    {
      const int j0 = ((t - r->s_end) % n + n) % n;
      if (((j - j0) % n + n) % n < r->length)
        palm = true;
    }
  auto [fb, fe] = map.fingerRuns (key);
  for (auto r = fb; r != fe; ++r)
    if (r->posture == posture)
    {
      const int j0 = ((t - r->s_end) % n + n) % n;
      const int i = ((j - j0) % n + n) % n;
      if (i < r->length)
      {
        finger_lo = std::min<int> (finger_lo, map.getOpeningLo ()[r->data + i]);
        finger_hi = std::max<int> (finger_hi, map.getOpeningHi ()[r->data + i]);
      }
    }
}

void
checkConservative (bool sphere, float res, unsigned seed)
{
  const pcl::CollisionMap& map = cachedMap (sphere, res);
  ASSERT_FALSE (map.empty ());
  const pcl::GraspEnvelopePrimitive prim = sphere ? smallSphere () : smallCylinder ();
  const pcl::GripperModel& g = map.getGripper ();
  const auto dims = prim.getDimensions ();
  std::mt19937 rng (seed);
  std::uniform_int_distribution<int> ui (0, dims[0] - 1), uj (0, dims[1] - 1), uk (0, dims[2] - 1);
  std::uniform_real_distribution<float> uq (0.f, g.getOpeningMax ());
  std::uniform_real_distribution<float> u01 (-1.f, 1.f);
  int palm_checked = 0, finger_checked = 0;
  for (int n = 0; n < 4000; ++n)
  {
    const pcl::GraspEnvelopePrimitive::Index idx{ui (rng), uj (rng), uk (rng)};
    const Eigen::Isometry3f pose = prim.samplePose (idx);
    const int posture = idx[0] * dims[2] + idx[2];
    // A point in a solid, then a point within half a cell diagonal of it: the map must list
    // the sample in the bin of the cell centre.
    const bool palm_case = n % 2 == 0;
    const float q = uq (rng);
    const pcl::OrientedBox box = palm_case ? g.palmBox () : g.fingerBox (n % 4 == 1 ? 1 : -1, q);
    const Eigen::Vector3f local (u01 (rng), u01 (rng), u01 (rng));
    const Eigen::Vector3f in_solid = pose * (box.center + box.axes * local.cwiseProduct (box.half_extents));
    Eigen::Vector3f off (u01 (rng), u01 (rng), u01 (rng));
    off = off.normalized () * (0.5f * std::sqrt (3.f) * res) * std::abs (u01 (rng));
    const Eigen::Vector3f cell_centre = in_solid + off;
    bool palm;
    int lo, hi;
    mapHits (map, cell_centre, posture, idx[1], palm, lo, hi);
    if (palm_case)
    {
      ASSERT_TRUE (palm) << "seed " << seed << " n " << n << " sample " << idx[0] << "," << idx[1] << ","
                         << idx[2];
      ++palm_checked;
    }
    else
    {
      const int level = static_cast<int> (q / g.getOpeningMax () * 255.f);
      ASSERT_TRUE (lo <= level + 1 && hi >= level - 1 && hi >= 0)
        << "seed " << seed << " n " << n << " q " << q << " level " << level << " map [" << lo << "," << hi
        << "]";
      ++finger_checked;
    }
  }
  EXPECT_GT (palm_checked, 1000);
  EXPECT_GT (finger_checked, 1000);
}

// The converse of checkConservative: whatever the map lists at a point's bin has a reason.
// A point p of a bin lies within half the bin's diagonal (≤ √3/2·R) of the bin centre, and
// the map lists a solid when it comes within getMargin() of the centre; so every palm entry
// listed at p must have p within margin + √3/2·R of the palm box, and every finger interval
// must lie within the finger-cover hull of p at that margin (one quantization level of
// slack). Bounds how loose the rasterization is, not only that it is conservative.
void
checkTight (bool sphere, float res, unsigned seed, bool parallel_jaw = false)
{
  const pcl::CollisionMap* map_ptr = &cachedMap (sphere, res);
  pcl::CollisionMap jaw_map;
  if (parallel_jaw)
  {
    pcl::CollisionMapPrecompute pre;
    pre.setGripper (pcl::GripperModel::parallelJaw ());
    pre.setPrimitive (sphere ? smallSphere () : smallCylinder ());
    pre.setResolution (res);
    ASSERT_TRUE (pre.compute (jaw_map));
    map_ptr = &jaw_map;
  }
  const pcl::CollisionMap& map = *map_ptr;
  const pcl::GraspEnvelopePrimitive prim = sphere ? smallSphere () : smallCylinder ();
  const pcl::GripperModel& g = map.getGripper ();
  const auto dims = prim.getDimensions ();
  const int n = map.getStepCount ();
  const float slack = map.getMargin () + 0.5f * std::sqrt (3.f) * res + 1e-5f;
  const float level = g.getOpeningMax () / pcl::CollisionMap::kOpeningLevels;
  std::mt19937 rng (seed);
  const float reach = map.getReachRadius ();
  const Eigen::Vector2f heights = map.getReachHeights ();
  std::uniform_real_distribution<float> ux (-reach, reach), uz (heights[0], heights[1]);
  std::size_t palm_checked = 0, finger_checked = 0;
  std::vector<pcl::OpeningInterval> unused;
  for (int trial = 0; trial < 3000; ++trial)
  {
    const Eigen::Vector3f p (ux (rng), ux (rng), uz (rng));
    std::uint32_t key;
    int t;
    if (!map.lookup (p, key, t))
      continue;
    auto [pb, pe] = map.palmRuns (key);
    for (auto r = pb; r != pe; ++r)
      for (int i = 0; i < r->length; ++i)
      {
        const int j = ((t - r->s_end + i) % n + n) % n;
        const pcl::GraspEnvelopePrimitive::Index idx{r->posture / dims[2], j, r->posture % dims[2]};
        const Eigen::Vector3f local = prim.samplePose (idx).inverse () * p;
        ASSERT_TRUE (g.palmContains (local, slack))
          << "seed " << seed << " trial " << trial << " sample " << idx[0] << "," << idx[1] << "," << idx[2];
        ++palm_checked;
      }
    auto [fb, fe] = map.fingerRuns (key);
    for (auto r = fb; r != fe; ++r)
      for (int i = 0; i < r->length; ++i)
      {
        const int j = ((t - r->s_end + i) % n + n) % n;
        const pcl::GraspEnvelopePrimitive::Index idx{r->posture / dims[2], j, r->posture % dims[2]};
        const Eigen::Vector3f local = prim.samplePose (idx).inverse () * p;
        pcl::OpeningInterval hull;
        ASSERT_TRUE (g.fingerCoverHull (local, slack, hull))
          << "seed " << seed << " trial " << trial << ": finger entry where no finger comes near";
        const float lo = map.openingOfLevel (map.getOpeningLo ()[r->data + i]);
        const float hi = map.openingOfLevel (map.getOpeningHi ()[r->data + i]);
        EXPECT_LE (lo, hi);
        ASSERT_GE (lo, hull.lo - level - 1e-5f) << "seed " << seed << " trial " << trial;
        ASSERT_LE (hi, hull.hi + level + 1e-5f) << "seed " << seed << " trial " << trial;
        ++finger_checked;
      }
  }
  EXPECT_GT (palm_checked, 100u);
  EXPECT_GT (finger_checked, 100u);
}

std::string
tempPath (const std::string& name)
{
  return (std::filesystem::temp_directory_path () / name).string ();
}

} // namespace

TEST (CollisionMap, CylinderFootprintsAreConservative10mm)
{
  checkConservative (false, 0.01f, 11);
}
TEST (CollisionMap, CylinderFootprintsAreConservative5mm)
{
  checkConservative (false, 0.005f, 12);
}
TEST (CollisionMap, SphereFootprintsAreConservative10mm)
{
  checkConservative (true, 0.01f, 13);
}

TEST (CollisionMap, SphereFootprintsAreConservative5mm)
{
  checkConservative (true, 0.005f, 14);
}

TEST (CollisionMap, CylinderEntriesHaveAReason10mm)
{
  checkTight (false, 0.01f, 21);
}
TEST (CollisionMap, CylinderEntriesHaveAReason5mm)
{
  checkTight (false, 0.005f, 22);
}
TEST (CollisionMap, SphereEntriesHaveAReason10mm)
{
  checkTight (true, 0.01f, 23);
}
TEST (CollisionMap, ParallelJawEntriesHaveAReason10mm)
{
  checkTight (false, 0.01f, 24, true);
}

// The symmetry layout's point (≤ 64 MB at 5 mm for the 10 500-sample grid): the
// tables list each slice posture once per polar bin its footprint covers, so their size does
// not grow with the number of angular samples, where a per-sample cell list grows with it.
TEST (CollisionMap, SizeDoesNotGrowWithAngularSamples)
{
  const pcl::CollisionMap& map = cachedMap (false, 0.01f);
  std::size_t palm_entries = 0;
  for (std::uint32_t key = 0; key < map.getKeyCount (); ++key)
  {
    auto [pb, pe] = map.palmRuns (key);
    for (auto r = pb; r != pe; ++r)
      palm_entries += r->length;
  }
  EXPECT_GT (palm_entries, 0u);
  EXPECT_LE (palm_entries, map.getEntryCount ());
  // Memory is the tables: about 6 bytes per palm run, 12 per finger run and 2 per finger step.
  EXPECT_LT (map.getMemoryBytes (), 16u * map.getEntryCount () + 64u * map.getKeyCount () + 4096u);
  // The same map for a grid with twice the angular samples: a per-sample list would double;
  // the slice holds the same postures over polar bins of about the same size (only their
  // rounding to whole bins per step changes).
  pcl::CollisionMapPrecompute pre;
  pre.setGripper (pcl::GripperModel::velvetFingers ());
  pre.setPrimitive (pcl::GraspEnvelopePrimitive::cylinder (0.1f, 0.3f, 5, 72, -0.1f, 0.1f, 3));
  pre.setResolution (0.01f);
  pcl::CollisionMap fine;
  ASSERT_TRUE (pre.compute (fine));
  const double ratio = static_cast<double> (fine.getEntryCount ()) / map.getEntryCount ();
  EXPECT_GT (ratio, 0.8);
  EXPECT_LT (ratio, 1.5);
}

TEST (CollisionMap, FarPointsAreOutsideTheReach)
{
  const pcl::CollisionMap& map = cachedMap (false, 0.01f);
  std::uint32_t key;
  int t;
  EXPECT_FALSE (map.lookup (Eigen::Vector3f (2.f, 0.f, 0.f), key, t));
  EXPECT_FALSE (map.lookup (Eigen::Vector3f (0.f, 0.f, 1.f), key, t));
  EXPECT_TRUE (map.lookup (Eigen::Vector3f (0.2f, 0.f, 0.f), key, t));
  EXPECT_LT (key, map.getKeyCount ());
}

TEST (CollisionMap, SaveLoadRoundTrip)
{
  const pcl::CollisionMap& map = cachedMap (false, 0.01f);
  const std::string path = tempPath ("pcl_ge_map_roundtrip.gecm");
  ASSERT_TRUE (map.save (path));
  pcl::CollisionMap back;
  ASSERT_TRUE (back.load (path, pcl::GripperModel::velvetFingers (), smallCylinder (), 0.01f))
    << back.getLastError ();
  EXPECT_TRUE (back.getLastError ().empty ());
  EXPECT_EQ (back.getEntryCount (), map.getEntryCount ());
  EXPECT_EQ (back.getMemoryBytes (), map.getMemoryBytes ());
  EXPECT_EQ (back.getKeyCount (), map.getKeyCount ());
  std::uint32_t k1, k2;
  int t1, t2;
  ASSERT_TRUE (map.lookup (Eigen::Vector3f (0.15f, 0.05f, 0.02f), k1, t1));
  ASSERT_TRUE (back.lookup (Eigen::Vector3f (0.15f, 0.05f, 0.02f), k2, t2));
  EXPECT_EQ (k1, k2);
  EXPECT_EQ (t1, t2);
  std::filesystem::remove (path);
}

TEST (CollisionMapPrecompute, MapDoesNotDependOnTheThreadCount)
{
  // The postures are rasterized in parallel and sorted into runs afterwards: 1, 2 and 3
  // workers (3 does not divide the posture count) must give byte-identical files.
  const auto dims = smallCylinder ().getDimensions ();
  const int postures = dims[0] * dims[2];
  std::string first;
  for (const int threads : {1, 2, 3})
  {
    pcl::CollisionMapPrecompute pre;
    pre.setGripper (pcl::GripperModel::velvetFingers ());
    pre.setPrimitive (smallCylinder ());
    pre.setResolution (0.01f);
    pre.setNumberOfThreads (threads);
    int calls = 0, last = 0;
    bool counts_up = true;
    pre.setProgressCallback (
      [&] (int done, int total)
      {
        ++calls;
        counts_up = counts_up && done == last + 1 && total == postures;
        last = done;
      });
    pcl::CollisionMap map;
    ASSERT_TRUE (pre.compute (map)) << pre.getLastError ();
    EXPECT_EQ (calls, postures) << threads << " threads";
    EXPECT_TRUE (counts_up) << threads << " threads";
    const std::string path = tempPath ("pcl_ge_map_threads.gecm");
    ASSERT_TRUE (map.save (path));
    std::ifstream f (path, std::ios::binary);
    const std::string bytes ((std::istreambuf_iterator<char> (f)), std::istreambuf_iterator<char> ());
    std::filesystem::remove (path);
    ASSERT_FALSE (bytes.empty ());
    if (first.empty ())
      first = bytes;
    else
      EXPECT_TRUE (bytes == first) << threads << " threads give another map than 1 thread";
  }
}

TEST (CollisionMap, LoadNamesTheMismatch)
{
  const pcl::CollisionMap& map = cachedMap (false, 0.01f);
  const std::string path = tempPath ("pcl_ge_map_mismatch.gecm");
  ASSERT_TRUE (map.save (path));
  pcl::CollisionMap back;
  EXPECT_FALSE (back.load (path, pcl::GripperModel::parallelJaw (), smallCylinder (), 0.01f));
  EXPECT_NE (back.getLastError ().find ("gripper"), std::string::npos) << back.getLastError ();
  EXPECT_TRUE (back.empty ()) << "a rejected file leaves the map as it was";
  EXPECT_FALSE (back.load (path, pcl::GripperModel::velvetFingers (), smallSphere (), 0.01f));
  EXPECT_NE (back.getLastError ().find ("primitive"), std::string::npos) << back.getLastError ();
  EXPECT_FALSE (back.load (path, pcl::GripperModel::velvetFingers (), smallCylinder (), 0.005f));
  EXPECT_NE (back.getLastError ().find ("resolution"), std::string::npos) << back.getLastError ();
  EXPECT_TRUE (back.empty ());

  // Truncated.
  const auto size = std::filesystem::file_size (path);
  std::filesystem::resize_file (path, size - 100);
  EXPECT_FALSE (back.load (path));
  EXPECT_NE (back.getLastError ().find ("truncated"), std::string::npos) << back.getLastError ();
  // Corrupted: one flipped byte in the tables.
  ASSERT_TRUE (map.save (path));
  {
    std::fstream f (path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp (static_cast<std::streamoff> (size - 50));
    char c;
    f.read (&c, 1);
    c ^= 0x5a;
    f.seekp (static_cast<std::streamoff> (size - 50));
    f.write (&c, 1);
  }
  EXPECT_FALSE (back.load (path));
  EXPECT_NE (back.getLastError ().find ("corrupted"), std::string::npos) << back.getLastError ();
  // Not a map at all.
  {
    std::ofstream f (path);
    f << "this is not a collision map, just some text";
  }
  EXPECT_FALSE (back.load (path));
  EXPECT_NE (back.getLastError ().find ("magic"), std::string::npos) << back.getLastError ();
  EXPECT_FALSE (back.load (tempPath ("no_such_map.gecm")));
  EXPECT_FALSE (back.getLastError ().empty ());
  EXPECT_TRUE (back.empty ());
  std::filesystem::remove (path);
}

TEST (CollisionMapPrecompute, RejectsBadResolution)
{
  pcl::CollisionMapPrecompute pre;
  pre.setPrimitive (smallCylinder ());
  pcl::CollisionMap map;
  for (float r : {0.f, -0.01f, std::nanf ("")})
  {
    pre.setResolution (r);
    EXPECT_FALSE (pre.compute (map));
  }
  EXPECT_TRUE (map.empty ());
}
