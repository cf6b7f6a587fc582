// Thread safety of the shared read-only data: several threads extracting envelopes for
// different targets from one const collision map and one read-only fused volume give what a
// serial run gives; a raycaster renders its mesh while another thread integrates into the
// volume it was built from. Meant to run under ThreadSanitizer too (scripts/sanitize.sh --thread).
#include <pcl_grasp_envelope/envelope/collision_map.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_estimation.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_set.h>
#include <pcl_grasp_envelope/envelope/point_cloud_occupancy_source.h>
#include <pcl_grasp_envelope/tsdf/sparse_tsdf_volume.h>
#include <pcl_grasp_envelope/tsdf/surface_raycaster.h>

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <thread>
#include <vector>

#include "support/tsdf_scenes.h"

namespace
{

struct Box
{
  Eigen::Vector3f center, size;
};

// Three boxes about 20 cm high standing on a floor, 25 cm apart.
const std::vector<Box>&
boxes ()
{
  static const std::vector<Box> b = {{{-0.25f, 0.f, 0.1f}, {0.06f, 0.06f, 0.2f}},
                                     {{0.f, 0.05f, 0.11f}, {0.05f, 0.07f, 0.22f}},
                                     {{0.25f, -0.03f, 0.1f}, {0.07f, 0.05f, 0.2f}}};
  return b;
}

// The union of the floor and the boxes, for renderScene().
pcl_ge_test::AnalyticScene
scene ()
{
  std::vector<pcl_ge_test::AnalyticScene> parts{pcl_ge_test::planeScene (1.2f, 0.f)};
  for (const Box& b : boxes ())
    parts.push_back (pcl_ge_test::boxScene (b.center, b.size));
  pcl_ge_test::AnalyticScene s;
  s.name = "boxes on a floor";
  for (const auto& p : parts)
  {
    const int base = static_cast<int> (s.vertices.size ());
    s.vertices.insert (s.vertices.end (), p.vertices.begin (), p.vertices.end ());
    for (const auto& t : p.triangles)
      s.triangles.push_back (t + Eigen::Vector3i::Constant (base));
  }
  s.distance = [parts] (const Eigen::Vector3f& q)
  {
    float d = std::numeric_limits<float>::infinity ();
    for (const auto& p : parts)
      d = std::min (d, p.distance (q));
    return d;
  };
  return s;
}

std::vector<Eigen::Isometry3f>
views ()
{
  return pcl_ge_test::posesAround (Eigen::Vector3f (0.f, 0.f, 0.05f), 0.7f, 0.5f, 4, 0.3f);
}

// The volume of the scene seen from views() (one integration thread: OpenMP's runtime is not
// instrumented for ThreadSanitizer).
pcl::SparseTSDFVolume::Ptr
fusedVolume ()
{
  pcl::SparseTSDFVolumeParameters p;
  p.voxel_size = 0.01f;
  p.truncation_distance = 0.04f;
  p.num_threads = 1;
  auto volume = std::make_shared<pcl::SparseTSDFVolume> (p);
  const auto s = scene ();
  const pcl::CameraIntrinsics k = pcl_ge_test::smallCamera ();
  volume->setIntrinsics (k);
  for (const auto& pose : views ())
  {
    volume->setInputCloud<pcl::PointXYZ> (pcl_ge_test::renderScene (s, k, pose));
    volume->setSensorPose (pose);
    EXPECT_TRUE (volume->integrate ()) << volume->getLastError ();
  }
  return volume;
}

// The target's cells: points 5 mm apart filling box b grown by 1.5 cm (the fused surface lies
// within a voxel or so of the true one; the floor below the box is left out).
std::vector<Eigen::Vector3f>
targetPoints (const Box& b)
{
  std::vector<Eigen::Vector3f> points;
  const float grow = 0.015f, step = 0.005f;
  const Eigen::Vector3f lo = b.center - 0.5f * b.size - Eigen::Vector3f (grow, grow, 0.f);
  const Eigen::Vector3f hi = b.center + 0.5f * b.size + Eigen::Vector3f::Constant (grow);
  for (float x = lo.x (); x <= hi.x (); x += step)
    for (float y = lo.y (); y <= hi.y (); y += step)
      for (float z = std::max (lo.z (), 0.015f); z <= hi.z (); z += step)
        points.push_back (Eigen::Vector3f (x, y, z));
  return points;
}

pcl::GraspEnvelopePrimitive
primitiveAt (const Box& b)
{
  pcl::GraspEnvelopePrimitive prim
    = pcl::GraspEnvelopePrimitive::cylinder (0.07f, 0.15f, 3, 24, -0.02f, 0.02f, 2);
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity ();
  pose.translation () = b.center + Eigen::Vector3f (0.f, 0.f, 0.04f); // palm clear of the floor
  prim.setPose (pose);
  return prim;
}

struct Extraction
{
  bool ok = false;
  std::string json;                          // the envelopes as the envelope file writes them
  std::vector<pcl::GraspSampleState> states; // every sample
};

// Target t's envelopes from the shared map and volume; only per-call objects are written.
Extraction
extract (const pcl::CollisionMap::ConstPtr& map, const pcl::SparseTSDFVolume::ConstPtr& volume, std::size_t t)
{
  auto marking = std::make_shared<pcl::TargetMarkingOccupancySource> (volume);
  marking->setTargetPoints (targetPoints (boxes ()[t]));
  pcl::GraspEnvelopeEstimation<pcl::PointXYZ> est;
  est.setOccupancySource (marking);
  est.setPrimitive (primitiveAt (boxes ()[t]));
  est.setCollisionMap (map);
  est.setMaxEnvelopes (3);
  Extraction e;
  pcl::GraspEnvelopeSet set;
  e.ok = est.compute (set.envelopes);
  set.primitive = primitiveAt (boxes ()[t]);
  set.gripper = map->getGripper ();
  set.map_resolution = map->getResolution ();
  e.json = set.toJson ();
  e.states = est.getSampleStates ();
  return e;
}

bool
sameStates (const std::vector<pcl::GraspSampleState>& a, const std::vector<pcl::GraspSampleState>& b)
{
  if (a.size () != b.size ())
    return false;
  for (std::size_t i = 0; i < a.size (); ++i)
    if (a[i].q_min != b[i].q_min || a[i].q_max != b[i].q_max || a[i].palm_collision != b[i].palm_collision
        || a[i].target_contact != b[i].target_contact || a[i].palm_unknown != b[i].palm_unknown
        || a[i].fingers_unknown != b[i].fingers_unknown || a[i].approach_blocked != b[i].approach_blocked)
      return false;
  return true;
}

} // namespace

TEST (ConcurrentExtraction, ThreadsSharingOneMapAndOneVolumeMatchTheSerialRun)
{
  pcl::CollisionMapPrecompute pre;
  pre.setGripper (pcl::GripperModel::velvetFingers ());
  pre.setPrimitive (primitiveAt (boxes ()[0]));
  pre.setResolution (0.01f);
  auto built = std::make_shared<pcl::CollisionMap> ();
  ASSERT_TRUE (pre.compute (*built)) << pre.getLastError ();
  const pcl::CollisionMap::ConstPtr map = built;
  const pcl::SparseTSDFVolume::ConstPtr volume = fusedVolume ();
  ASSERT_GT (volume->numBlocks (), 0u);

  std::vector<Extraction> serial;
  std::size_t valid = 0, envelopes = 0;
  for (std::size_t t = 0; t < boxes ().size (); ++t)
  {
    serial.push_back (extract (map, volume, t));
    ASSERT_TRUE (serial.back ().ok) << "target " << t;
    for (const auto& s : serial.back ().states)
      valid += s.valid () ? 1 : 0;
    envelopes += serial.back ().json.find ("\"index_box\"") != std::string::npos ? 1 : 0;
  }
  // not a vacuous comparison: the targets have valid samples and envelopes
  ASSERT_GT (valid, 0u);
  ASSERT_GT (envelopes, 0u);

  // every target twice, all at once: six threads on the same map and volume
  const std::size_t jobs = 2 * boxes ().size ();
  std::vector<Extraction> parallel (jobs);
  std::vector<std::thread> threads;
  for (std::size_t j = 0; j < jobs; ++j)
    threads.emplace_back ([&, j] { parallel[j] = extract (map, volume, j % boxes ().size ()); });
  for (auto& th : threads)
    th.join ();
  for (std::size_t j = 0; j < jobs; ++j)
  {
    const Extraction& want = serial[j % boxes ().size ()];
    EXPECT_TRUE (parallel[j].ok) << "job " << j;
    EXPECT_EQ (parallel[j].json, want.json) << "job " << j;
    EXPECT_TRUE (sameStates (parallel[j].states, want.states)) << "job " << j;
  }
}

// SurfaceRaycaster::render() reads only the raycaster's own copy of the mesh (made by
// update()), so it may run while another thread integrates into the volume; update() itself
// reads the volume and is called between integrations.
TEST (ConcurrentExtraction, RenderingRunsWhileAnotherThreadIntegrates)
{
  const pcl::SparseTSDFVolume::Ptr volume = fusedVolume ();
  pcl::SurfaceRaycaster raycaster;
  raycaster.setInputVolume (volume);
  ASSERT_GT (raycaster.update (), 0u);
  const pcl::CameraIntrinsics k = pcl_ge_test::smallCamera ();
  const Eigen::Isometry3f eye = views ()[1];
  pcl::PointCloud<pcl::PointNormal> before;
  raycaster.render (k, eye, before);

  const auto s = scene ();
  const auto more = pcl_ge_test::posesAround (Eigen::Vector3f (0.f, 0.f, 0.05f), 0.6f, 0.6f, 3, 1.1f);
  std::atomic<bool> integrating{true};
  bool integrated = true;
  std::thread writer (
    [&]
    {
      for (const auto& pose : more)
      {
        volume->setInputCloud<pcl::PointXYZ> (pcl_ge_test::renderScene (s, k, pose));
        volume->setSensorPose (pose);
        integrated = volume->integrate () && integrated;
      }
      integrating = false;
    });
  int renders = 0;
  bool same = true;
  do
  {
    pcl::PointCloud<pcl::PointNormal> image;
    raycaster.render (k, eye, image);
    for (std::size_t i = 0; i < image.size () && same; ++i)
    {
      const float a = image[i].z, b = before[i].z;
      same = (std::isnan (a) && std::isnan (b)) || a == b;
    }
    ++renders;
  } while (integrating);
  writer.join ();
  EXPECT_TRUE (integrated);
  EXPECT_GE (renders, 1);
  // the mesh changes only at update(): every render during the integration saw the same surface
  EXPECT_TRUE (same);
  EXPECT_GT (raycaster.update (), 0u);
}
