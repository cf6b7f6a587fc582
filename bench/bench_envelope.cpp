// Envelope extraction (paper Sec. III-C + III-D) on a cluttered shelf scene, at 10 mm and
// 5 mm, for the paper's 15 × 100 × 7 cylinder primitive and the velvet_fingers gripper. The
// paper's figures to beat: ~20–40 ms at 10 mm, ~200 ms at 5 mm on one 3.5 GHz core.
//
// Peers in the same run:
// - extract_*: GraspEnvelopeEstimation with the precomputed collision map (the scene cloud is
//   voxelized once, as a map would be; extract_with_voxelization_* redoes it every time).
// - extract_fcl_*: the brute-force baseline a user would otherwise write: FCL collision
//   queries of the gripper boxes against fcl::OcTree's of the scene at the same resolution
//   (one of the target, one of everything else), kFclOpenings + 1 openings over [0, q_open],
//   the same rules as ours (docs/architecture.md): q_min = the widest opening at which a
//   finger touches the target, q_max = the narrowest at which one touches anything else, a
//   palm hit invalidates, target contact required; valid when q_min < q_max (the benchmark
//   scenes are unorganized clouds without a viewpoint, so there is no unknown space for
//   either side). The fair baseline (FairFclBaseline) asks the target first, prunes with
//   boxes enclosing a finger over a range of openings (the whole sweep first) and stops at the
//   first hit; extract_fcl_naive_* (every opening, both trees) is kept for its query count.
//   Then the same box search (GraspEnvelopeFitting, top 5) as the fast path. The octrees are
//   built once, outside the timed loop, like the fast path's voxelization. Counters
//   fcl_cpu_ms, ours_cpu_ms and fcl_over_ours: thread CPU time per extraction of the baseline
//   and of ours (top 5, median of 15), interleaved in the same iterations.
//
// Counters: valid (valid samples), quality (Q of the best envelope), and for the FCL baseline
// fcl_queries (box–octree collide calls per extraction) and fast_valid_not_fcl (samples the
// fast path keeps that the baseline rejects), split by the baseline's reason: palm, no
// contact, empty opening interval. The map is conservative for collisions (palm, interval),
// but its contact test is grown by the same margin, so it also accepts contacts up to ~√3·R
// beyond the finger (see pcl::grasp_envelope::reference::sampleStatesExhaustive's contact margin).
#include <pcl_grasp_envelope/envelope/collision_map.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_estimation.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_fitting.h>
#include <pcl_grasp_envelope/envelope/point_cloud_occupancy_source.h>
#include <pcl_grasp_envelope/segmentation/target_primitive_fitting.h>

#include <pcl/ModelCoefficients.h>
#include <pcl/PointIndices.h>
#include <pcl/io/pcd_io.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/segmentation/sac_segmentation.h>

#include <benchmark/benchmark.h>

#include <filesystem>
#include <string>
#include <support/cluttered_scene.h>

#ifdef PCL_GE_HAVE_FCL
#include <fcl/fcl.h>
#include <fcl/geometry/octree/octree.h>
#include <octomap/octomap.h>
#endif

#include <ctime>
#include <map>
#include <memory>
#include <set>

namespace
{

constexpr unsigned kSceneSeed = 7;
constexpr int kClutter = 6;

struct Fixture
{
  pcl_ge_test::ClutteredScene scene;
  pcl::GraspEnvelopePrimitive primitive;
  pcl::CollisionMap::ConstPtr map;
  std::vector<pcl::GraspSampleState> fast_states; // of the fast path, for the comparison
};

// One fixture per resolution (mm), built on first use: scene, posed primitive, map.
Fixture&
fixture (int mm)
{
  static std::map<int, std::unique_ptr<Fixture>> cache;
  auto& f = cache[mm];
  if (!f)
  {
    f = std::make_unique<Fixture> ();
    f->scene = pcl_ge_test::makeClutteredShelf (kSceneSeed, kClutter);
    f->primitive = pcl::GraspEnvelopePrimitive::cylinder ();
    f->primitive.setPose (f->scene.primitive_pose);
    pcl::CollisionMapPrecompute pre;
    pre.setGripper (pcl::GripperModel::velvetFingers ());
    pre.setPrimitive (pcl::GraspEnvelopePrimitive::cylinder ());
    pre.setResolution (mm * 1e-3f);
    auto map = std::make_shared<pcl::CollisionMap> ();
    if (!pre.compute (*map))
      return *f;
    f->map = map;
  }
  return *f;
}

void
extract (benchmark::State& state, int mm, bool revoxelize)
{
  Fixture& f = fixture (mm);
  if (!f.map)
  {
    state.SkipWithError ("collision map precompute failed");
    return;
  }
  pcl::GraspEnvelopeEstimation<pcl::PointXYZL> est;
  est.setInputCloud (f.scene.cloud);
  est.setIndices (f.scene.target_indices);
  est.setPrimitive (f.primitive);
  est.setCollisionMap (f.map);
  std::vector<pcl::GraspEnvelope> envelopes;
  double collision_ms = 0.0, box_ms = 0.0, voxel_ms = 0.0;
  for (auto _ : state)
  {
    if (revoxelize)
      est.setInputCloud (f.scene.cloud);
    if (!est.compute (envelopes))
    {
      state.SkipWithError (est.getLastError ().c_str ());
      return;
    }
    benchmark::DoNotOptimize (envelopes.data ());
    collision_ms += est.getTiming ().collision_ms + est.getTiming ().cells_ms;
    box_ms += est.getTiming ().box_search_ms;
    voxel_ms += est.getTiming ().voxelization_ms;
  }
  const double n = static_cast<double> (state.iterations ());
  state.counters["valid"] = static_cast<double> (est.getValidCount ());
  state.counters["quality"] = envelopes.empty () ? 0.0 : static_cast<double> (envelopes[0].quality);
  state.counters["collision_ms"] = collision_ms / n;
  state.counters["box_search_ms"] = box_ms / n;
  state.counters["voxelization_ms"] = voxel_ms / n;
  state.counters["cells_in_reach"] = static_cast<double> (est.getTiming ().pass.cells_in_reach);
  f.fast_states = est.getSampleStates ();
}

void
BM_extract (benchmark::State& state, int mm)
{
  extract (state, mm, false);
}

void
BM_extract_with_voxelization (benchmark::State& state, int mm)
{
  extract (state, mm, true);
}

#ifdef PCL_GE_HAVE_FCL

constexpr int kFclOpenings = 16; // openings checked per finger, 0 and q_open included

using Box = fcl::Boxf;
using Object = fcl::CollisionObjectf;

std::shared_ptr<fcl::OcTreef>
octreeOf (const pcl::PointCloud<pcl::PointXYZL>& cloud, const std::vector<std::uint8_t>& pick,
          float resolution)
{
  auto tree = std::make_shared<octomap::OcTree> (resolution);
  for (std::size_t i = 0; i < cloud.size (); ++i)
  {
    const auto& p = cloud[i];
    if (pick[i] && std::isfinite (p.x) && std::isfinite (p.y) && std::isfinite (p.z))
      tree->updateNode (octomap::point3d (p.x, p.y, p.z), true);
  }
  tree->updateInnerOccupancy ();
  return std::make_shared<fcl::OcTreef> (std::shared_ptr<const octomap::OcTree> (tree));
}

fcl::Transform3f
transformOf (const Eigen::Isometry3f& gripper_in_map, const pcl::OrientedBox& box)
{
  fcl::Transform3f t = fcl::Transform3f::Identity ();
  t.linear () = gripper_in_map.linear () * box.axes;
  t.translation () = gripper_in_map * box.center;
  return t;
}

bool
collides (Object& box, const Object& tree)
{
  fcl::CollisionRequestf request; // one contact is enough
  fcl::CollisionResultf result;
  fcl::collide (&box, &tree, request, result);
  return result.isCollision ();
}

// The naive per-sample baseline (kept for the query count it needs): the palm against both
// trees, then both fingers at every opening against both trees.
void
fclSampleStatesNaive (const pcl::GraspEnvelopePrimitive& primitive, const pcl::GripperModel& gripper,
                      const Object& target, const Object& others, std::vector<pcl::GraspSampleState>& states,
                      std::size_t& queries)
{
  const float q_open = gripper.getOpeningMax ();
  const pcl::OrientedBox palm = gripper.palmBox ();
  auto palm_shape = std::make_shared<Box> (2.f * palm.half_extents);
  const pcl::OrientedBox finger0 = gripper.fingerBox (1, 0.f);
  auto finger_shape = std::make_shared<Box> (2.f * finger0.half_extents);
  Object palm_object (palm_shape), finger_object (finger_shape);
  states.assign (primitive.size (), pcl::GraspSampleState (q_open));
  queries = 0;
  for (std::size_t l = 0; l < primitive.size (); ++l)
  {
    pcl::GraspSampleState& s = states[l];
    const Eigen::Isometry3f pose = primitive.sampleMapPose (primitive.gridIndex (l));
    palm_object.setTransform (transformOf (pose, palm));
    palm_object.computeAABB ();
    queries += 2;
    if (collides (palm_object, target) || collides (palm_object, others))
    {
      s.palm_collision = true;
      continue;
    }
    for (int level = 0; level <= kFclOpenings; ++level)
    {
      const float q = q_open * level / kFclOpenings;
      bool hits_target = false, hits_other = false;
      for (int side : {1, -1})
      {
        finger_object.setTransform (transformOf (pose, gripper.fingerBox (side, q)));
        finger_object.computeAABB ();
        queries += 2;
        hits_target = hits_target || collides (finger_object, target);
        hits_other = hits_other || collides (finger_object, others);
      }
      if (hits_target)
      {
        s.target_contact = true;
        s.q_min = std::max (s.q_min, q);
      }
      if (hits_other)
        s.q_max = std::min (s.q_max, q);
    }
  }
}

// The fair baseline: the best brute force we could write with the same rules and the same
// discretized openings (the results equal fclSampleStatesNaive's for every valid sample).
// - Target first: a posture without target contact is rejected before anything else is asked.
// - Hierarchical sweep tests: for each finger, a box enclosing the finger at every checked
//   opening of a range [a, b] (the gripper-frame bounding box of their corners) is tested
//   first; only when it hits is the range split, and a single opening is tested with the
//   finger box itself. The root range [0, q_open] is the whole-sweep pre-test.
// - Stop at the first hit: q_min needs only the widest opening touching the target (searched
//   from q_open down; the second finger only above the first's), q_max only the narrowest
//   opening touching an obstacle (searched from 0 up; the second finger only below the
//   first's), the palm stops at the first tree it hits, and a posture whose q_max cannot
//   exceed q_min is not searched further.
class FairFclBaseline
{
public:
  FairFclBaseline (const pcl::GripperModel& gripper) : gripper_ (gripper)
  {
    q_open_ = gripper.getOpeningMax ();
    palm_ = gripper.palmBox ();
    palm_object_ = std::make_unique<Object> (std::make_shared<Box> (2.f * palm_.half_extents));
    const int n = kFclOpenings + 1;
    for (int side = 0; side < 2; ++side)
    {
      range_box_[side].resize (n * n);
      range_object_[side].resize (n * n);
      for (int a = 0; a < n; ++a)
        for (int b = a; b < n; ++b)
        {
          pcl::OrientedBox box;
          if (a == b)
            box = gripper.fingerBox (side == 0 ? 1 : -1, levelOpening (a));
          else
          {
            Eigen::AlignedBox3f bounds;
            for (int level = a; level <= b; ++level)
              for (const auto& c : gripper.fingerBox (side == 0 ? 1 : -1, levelOpening (level)).corners ())
                bounds.extend (c);
            box.center = bounds.center ();
            box.axes = Eigen::Matrix3f::Identity ();
            box.half_extents = 0.5f * bounds.sizes ();
          }
          range_box_[side][a * n + b] = box;
          range_object_[side][a * n + b]
            = std::make_unique<Object> (std::make_shared<Box> (2.f * box.half_extents));
        }
    }
  }

  float levelOpening (int level) const { return q_open_ * level / kFclOpenings; }

  void compute (const pcl::GraspEnvelopePrimitive& primitive, const Object& target, const Object& others,
                std::vector<pcl::GraspSampleState>& states, std::size_t& queries)
  {
    states.assign (primitive.size (), pcl::GraspSampleState (q_open_));
    queries_ = 0;
    for (std::size_t l = 0; l < primitive.size (); ++l)
    {
      pcl::GraspSampleState& s = states[l];
      pose_ = primitive.sampleMapPose (primitive.gridIndex (l));
      // Target first: the widest checked opening at which a finger touches the target.
      int lo = highestHit (0, target, 0, kFclOpenings);
      if (lo < kFclOpenings)
        lo = std::max (lo, highestHit (1, target, lo + 1, kFclOpenings));
      if (lo < 0)
        continue; // no contact: invalid, whatever the palm and the obstacles
      s.target_contact = true;
      s.q_min = levelOpening (lo);
      if (hits (*palm_object_, palm_, target) || hits (*palm_object_, palm_, others))
      {
        s.palm_collision = true;
        continue;
      }
      // The narrowest checked opening at which a finger touches an obstacle.
      int hi = lowestHit (0, others, 0, kFclOpenings);
      if (hi >= 0 && hi <= lo)
      {
        s.q_max = levelOpening (hi); // empty interval whatever the other finger meets
        continue;
      }
      const int limit = hi < 0 ? kFclOpenings : hi - 1;
      if (limit >= 0)
      {
        const int other = lowestHit (1, others, 0, limit);
        if (other >= 0)
          hi = other;
      }
      if (hi >= 0)
        s.q_max = levelOpening (hi);
    }
    queries = queries_;
  }

private:
  bool hits (Object& object, const pcl::OrientedBox& box, const Object& tree)
  {
    object.setTransform (transformOf (pose_, box));
    object.computeAABB ();
    ++queries_;
    return collides (object, tree);
  }

  bool rangeHits (int side, const Object& tree, int a, int b)
  {
    const int n = kFclOpenings + 1;
    return hits (*range_object_[side][a * n + b], range_box_[side][a * n + b], tree);
  }

  // Highest level in [a, b] at which finger `side` hits the tree, −1 when none.
  int highestHit (int side, const Object& tree, int a, int b)
  {
    if (a > b || !rangeHits (side, tree, a, b))
      return -1;
    if (a == b)
      return a;
    const int m = (a + b) / 2;
    const int r = highestHit (side, tree, m + 1, b);
    return r >= 0 ? r : highestHit (side, tree, a, m);
  }

  // Lowest level in [a, b] at which finger `side` hits the tree, −1 when none.
  int lowestHit (int side, const Object& tree, int a, int b)
  {
    if (a > b || !rangeHits (side, tree, a, b))
      return -1;
    if (a == b)
      return a;
    const int m = (a + b) / 2;
    const int r = lowestHit (side, tree, a, m);
    return r >= 0 ? r : lowestHit (side, tree, m + 1, b);
  }

  const pcl::GripperModel& gripper_;
  float q_open_ = 0.f;
  pcl::OrientedBox palm_;
  std::unique_ptr<Object> palm_object_;
  std::array<std::vector<pcl::OrientedBox>, 2> range_box_;
  std::array<std::vector<std::unique_ptr<Object>>, 2> range_object_;
  Eigen::Isometry3f pose_ = Eigen::Isometry3f::Identity ();
  std::size_t queries_ = 0;
};

double
threadCpuMs ()
{
  timespec t;
  clock_gettime (CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

// Ours in the same run as the baseline, for the ratio: CPU time of this thread per extraction
// (top-5 envelopes, the scene voxelized once), median of kOursRuns.
constexpr int kOursRuns = 15;

double
oursCpuMs (Fixture& f, std::size_t top)
{
  pcl::GraspEnvelopeEstimation<pcl::PointXYZL> est;
  est.setInputCloud (f.scene.cloud);
  est.setIndices (f.scene.target_indices);
  est.setPrimitive (f.primitive);
  est.setCollisionMap (f.map);
  est.setMaxEnvelopes (top);
  std::vector<pcl::GraspEnvelope> envelopes;
  est.compute (envelopes); // voxelizes
  std::vector<double> ms;
  for (int r = 0; r < kOursRuns; ++r)
  {
    const double t0 = threadCpuMs ();
    est.compute (envelopes);
    ms.push_back (threadCpuMs () - t0);
    benchmark::DoNotOptimize (envelopes.data ());
  }
  std::nth_element (ms.begin (), ms.begin () + kOursRuns / 2, ms.end ());
  return ms[kOursRuns / 2];
}

void
BM_extract_fcl (benchmark::State& state, int mm, bool fair)
{
  Fixture& f = fixture (mm);
  if (!f.map)
  {
    state.SkipWithError ("collision map precompute failed");
    return;
  }
  const pcl::GripperModel gripper = pcl::GripperModel::velvetFingers ();
  const auto& cloud = *f.scene.cloud;
  std::vector<std::uint8_t> is_target (cloud.size (), 0), is_other (cloud.size (), 1);
  for (int i : f.scene.target_indices)
  {
    is_target[i] = 1;
    is_other[i] = 0;
  }
  const float res = mm * 1e-3f;
  const Object target (octreeOf (cloud, is_target, res)), others (octreeOf (cloud, is_other, res));
  FairFclBaseline baseline (gripper);
  std::vector<pcl::GraspSampleState> states;
  std::vector<pcl::GraspEnvelope> envelopes;
  std::size_t queries = 0;
  double fcl_cpu = 0.0, ours_cpu = 0.0;
  for (auto _ : state)
  {
    const double t0 = threadCpuMs ();
    if (fair)
      baseline.compute (f.primitive, target, others, states, queries);
    else
      fclSampleStatesNaive (f.primitive, gripper, target, others, states, queries);
    pcl::GraspEnvelopeFitting fitting;
    fitting.setPrimitive (f.primitive);
    fitting.setSampleStates (states);
    fitting.setMaxEnvelopes (5);
    fitting.compute (envelopes);
    benchmark::DoNotOptimize (envelopes.data ());
    fcl_cpu += threadCpuMs () - t0;
    state.PauseTiming ();
    ours_cpu += oursCpuMs (f, 5);
    state.ResumeTiming ();
  }
  const double n = static_cast<double> (state.iterations ());
  // CPU time of this thread per extraction (top 5), the baseline and ours interleaved in the
  // same iterations, and their ratio.
  state.counters["fcl_cpu_ms"] = fcl_cpu / n;
  state.counters["ours_cpu_ms"] = ours_cpu / n;
  state.counters["fcl_over_ours"] = ours_cpu > 0.0 ? fcl_cpu / ours_cpu : 0.0;
  std::size_t valid = 0, fast_not_fcl = 0, by_palm = 0, by_contact = 0, by_interval = 0;
  for (std::size_t l = 0; l < states.size (); ++l)
  {
    const pcl::GraspSampleState& s = states[l];
    valid += s.valid ();
    if (l < f.fast_states.size () && f.fast_states[l].valid () && !s.valid ())
    {
      ++fast_not_fcl;
      if (s.palm_collision)
        ++by_palm;
      else if (!s.target_contact)
        ++by_contact;
      else
        ++by_interval;
    }
  }
  state.counters["valid"] = static_cast<double> (valid);
  state.counters["quality"] = envelopes.empty () ? 0.0 : static_cast<double> (envelopes[0].quality);
  state.counters["fcl_queries"] = static_cast<double> (queries);
  if (!f.fast_states.empty ())
  {
    state.counters["fast_valid_not_fcl"] = static_cast<double> (fast_not_fcl);
    // Why the baseline rejects them: its palm hits a voxel, its fingers at the checked
    // openings never touch a target voxel (the map's contact test is grown by its margin,
    // so it finds contact up to ~√3·R farther out), or its opening interval is empty.
    state.counters["not_fcl_palm"] = static_cast<double> (by_palm);
    state.counters["not_fcl_no_contact"] = static_cast<double> (by_contact);
    state.counters["not_fcl_interval"] = static_cast<double> (by_interval);
  }
}

void
BM_extract_fcl_naive (benchmark::State& state, int mm, bool fair)
{
  BM_extract_fcl (state, mm, fair);
}

#endif

} // namespace

// The fast path first: the FCL runs compare their valid samples with its states.
BENCHMARK_CAPTURE (BM_extract, 10mm, 10)->Unit (benchmark::kMillisecond);
BENCHMARK_CAPTURE (BM_extract, 5mm, 5)->Unit (benchmark::kMillisecond);
BENCHMARK_CAPTURE (BM_extract_with_voxelization, 10mm, 10)->Unit (benchmark::kMillisecond);
BENCHMARK_CAPTURE (BM_extract_with_voxelization, 5mm, 5)->Unit (benchmark::kMillisecond);
#ifdef PCL_GE_HAVE_FCL
// Seconds per extraction: a few iterations are enough.
BENCHMARK_CAPTURE (BM_extract_fcl, 10mm, 10, true)->Unit (benchmark::kMillisecond)->Iterations (1);
BENCHMARK_CAPTURE (BM_extract_fcl, 5mm, 5, true)->Unit (benchmark::kMillisecond)->Iterations (1);
// The naive baseline (every opening, both trees): for its query count.
BENCHMARK_CAPTURE (BM_extract_fcl_naive, 10mm, 10, false)->Unit (benchmark::kMillisecond)->Iterations (1);
BENCHMARK_CAPTURE (BM_extract_fcl_naive, 5mm, 5, false)->Unit (benchmark::kMillisecond)->Iterations (1);
#endif

// ---------------------------------------------------------------------------------------
// Extraction from an occupancy source (the scene voxelized once at the map resolution, as a
// map would be) + primitive pose + loaded map -> envelopes, one thread, on a cluttered shelf
// (seed 7, 8 objects) and on a real mOSD scan (learn33, object 2); the voxelization on its own
// as BM_extract_voxelization_*.
namespace scenes
{

using Cloud = pcl::PointCloud<pcl::PointXYZL>;

// The paper's grid (15 x 100 x 7 cylinder) for the velvet_fingers gripper; built once per resolution.
pcl::CollisionMap::ConstPtr
paperMap (float resolution)
{
  static std::map<float, pcl::CollisionMap::ConstPtr> maps;
  auto& m = maps[resolution];
  if (!m)
  {
    pcl::CollisionMapPrecompute pre;
    pre.setGripper (pcl::GripperModel::velvetFingers ());
    pre.setPrimitive (pcl::GraspEnvelopePrimitive::cylinder ());
    pre.setResolution (resolution);
    auto map = std::make_shared<pcl::CollisionMap> ();
    if (!pre.compute (*map))
      return nullptr;
    m = map;
  }
  return m;
}

struct Scene
{
  Cloud::ConstPtr cloud;
  std::uint32_t label = 0;
  std::uint32_t divisor = 1;
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity ();
  std::string error;
};

const Scene&
shelfScene ()
{
  static const Scene scene = []
  {
    Scene s;
    const auto shelf = pcl_ge_test::makeClutteredShelf (7, 8);
    s.cloud = shelf.cloud;
    s.label = pcl_ge_test::kTarget;
    s.pose = shelf.primitive_pose;
    return s;
  }();
  return scene;
}

// mOSD learn33 (cans, bowls, mugs): object 2 (labels 20..29) as the target; primitive at its
// centroid, axis along the table normal (towards the camera side), as pcl_ge_extract does.
const Scene&
scanScene ()
{
  static const Scene scene = []
  {
    Scene s;
    const std::string path = std::string (PCL_GE_TEST_DATA) + "/mosd_tabletop/learn33.pcd";
    auto cloud = std::make_shared<Cloud> ();
    if (!std::filesystem::exists (path) || pcl::io::loadPCDFile (path, *cloud) < 0)
    {
      s.error = "cannot read " + path;
      return s;
    }
    s.cloud = cloud;
    s.label = 2;
    s.divisor = 10;
    auto finite = std::make_shared<Cloud> ();
    Eigen::Vector3d sum = Eigen::Vector3d::Zero ();
    std::size_t n = 0;
    for (const auto& p : *cloud)
      if (std::isfinite (p.x))
      {
        finite->push_back (p);
        if (p.label / 10 == 2)
        {
          sum += p.getVector3fMap ().cast<double> ();
          ++n;
        }
      }
    pcl::SACSegmentation<pcl::PointXYZL> seg;
    seg.setModelType (pcl::SACMODEL_PLANE);
    seg.setMethodType (pcl::SAC_RANSAC);
    seg.setDistanceThreshold (0.01);
    seg.setOptimizeCoefficients (true);
    seg.setInputCloud (finite);
    pcl::ModelCoefficients coeff;
    pcl::PointIndices inliers;
    seg.segment (inliers, coeff);
    if (n == 0 || coeff.values.size () != 4)
    {
      s.error = "no target or no plane in " + path;
      return s;
    }
    Eigen::Vector3f normal (coeff.values[0], coeff.values[1], coeff.values[2]);
    if (coeff.values[3] < 0.f) // camera at the origin on the positive side
      normal = -normal;
    s.pose = pcl::makePrimitivePose ((sum / double (n)).cast<float> (), normal.normalized ());
    return s;
  }();
  return scene;
}

void
extract (benchmark::State& state, const Scene& scene, float resolution)
{
  if (!scene.error.empty ())
  {
    state.SkipWithError (scene.error.c_str ());
    return;
  }
  const auto map = paperMap (resolution);
  if (!map)
  {
    state.SkipWithError ("collision map precomputation failed");
    return;
  }
  auto source = std::make_shared<pcl::PointCloudOccupancySource<pcl::PointXYZL>> ();
  source->setInputCloud (scene.cloud);
  source->setTargetLabel (scene.label, scene.divisor);
  if (!source->prepare (resolution))
  {
    state.SkipWithError ("voxelization failed");
    return;
  }
  pcl::GraspEnvelopePrimitive primitive = map->getPrimitive ();
  primitive.setPose (scene.pose);
  pcl::GraspEnvelopeEstimation<pcl::PointXYZL> est;
  est.setOccupancySource (source);
  est.setPrimitive (primitive);
  est.setCollisionMap (map);
  est.setMaxEnvelopes (3);
  std::vector<pcl::GraspEnvelope> envelopes;
  double collision = 0.0, box = 0.0, cells = 0.0;
  for (auto _ : state)
  {
    if (!est.compute (envelopes))
    {
      state.SkipWithError (est.getLastError ().c_str ());
      return;
    }
    benchmark::DoNotOptimize (envelopes.data ());
    collision += est.getTiming ().collision_ms;
    box += est.getTiming ().box_search_ms;
    cells += est.getTiming ().cells_ms;
  }
  const double it = static_cast<double> (state.iterations ());
  state.counters["cells_ms"] = cells / it;
  state.counters["collision_ms"] = collision / it;
  state.counters["box_search_ms"] = box / it;
  state.counters["cells_in_reach"] = static_cast<double> (est.getTiming ().pass.cells_in_reach);
  state.counters["runs_visited"] = static_cast<double> (est.getTiming ().pass.runs_visited);
  state.counters["valid"] = static_cast<double> (est.getValidCount ());
  state.counters["best_Q"] = envelopes.empty () ? 0.0 : static_cast<double> (envelopes.front ().quality);
}

void
voxelize (benchmark::State& state, const Scene& scene, float resolution)
{
  if (!scene.error.empty ())
  {
    state.SkipWithError (scene.error.c_str ());
    return;
  }
  pcl::PointCloudOccupancySource<pcl::PointXYZL> source;
  source.setInputCloud (scene.cloud);
  source.setTargetLabel (scene.label, scene.divisor);
  for (auto _ : state)
  {
    if (!source.prepare (resolution))
    {
      state.SkipWithError ("voxelization failed");
      return;
    }
    benchmark::DoNotOptimize (source.getCachedCellCount ());
  }
  state.counters["points"] = static_cast<double> (scene.cloud->size ());
  state.counters["cells"] = static_cast<double> (source.getCachedCellCount ());
}

void
BM_extract_shelf_10mm (benchmark::State& s)
{
  extract (s, shelfScene (), 0.01f);
}
void
BM_extract_shelf_5mm (benchmark::State& s)
{
  extract (s, shelfScene (), 0.005f);
}
void
BM_extract_mosd_learn33_10mm (benchmark::State& s)
{
  extract (s, scanScene (), 0.01f);
}
void
BM_extract_mosd_learn33_5mm (benchmark::State& s)
{
  extract (s, scanScene (), 0.005f);
}
void
BM_extract_voxelization_shelf_10mm (benchmark::State& s)
{
  voxelize (s, shelfScene (), 0.01f);
}
void
BM_extract_voxelization_shelf_5mm (benchmark::State& s)
{
  voxelize (s, shelfScene (), 0.005f);
}
void
BM_extract_voxelization_mosd_learn33_10mm (benchmark::State& s)
{
  voxelize (s, scanScene (), 0.01f);
}
void
BM_extract_voxelization_mosd_learn33_5mm (benchmark::State& s)
{
  voxelize (s, scanScene (), 0.005f);
}

} // namespace scenes

BENCHMARK (scenes::BM_extract_shelf_10mm)->Unit (benchmark::kMillisecond);
BENCHMARK (scenes::BM_extract_shelf_5mm)->Unit (benchmark::kMillisecond);
BENCHMARK (scenes::BM_extract_mosd_learn33_10mm)->Unit (benchmark::kMillisecond);
BENCHMARK (scenes::BM_extract_mosd_learn33_5mm)->Unit (benchmark::kMillisecond);
BENCHMARK (scenes::BM_extract_voxelization_shelf_10mm)->Unit (benchmark::kMillisecond);
BENCHMARK (scenes::BM_extract_voxelization_shelf_5mm)->Unit (benchmark::kMillisecond);
BENCHMARK (scenes::BM_extract_voxelization_mosd_learn33_10mm)->Unit (benchmark::kMillisecond);
BENCHMARK (scenes::BM_extract_voxelization_mosd_learn33_5mm)->Unit (benchmark::kMillisecond);

BENCHMARK_MAIN ();
