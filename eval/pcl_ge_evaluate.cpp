// pcl_ge_evaluate: the evaluation of the grasp envelopes in the simulator (the paper's
// Sec. IV-A setting and beyond), one CSV row per extraction.
//
//   pcl_ge_evaluate --out DIR [--scenes N] [--kinds a,b,...] [--resolutions 0.005,0.01]
//                   [--sweeps on|off] [--handheld on|off] [--cache DIR] [--frames N] [--shard i/n]
//                   [--contact-inset M]
//   pcl_ge_evaluate --out DIR --mosd DATA_DIR [--resolutions R]   (every labelled mOSD object)
//   pcl_ge_evaluate --out DIR --sequences DATA_DIR   (7-Scenes, the PCD grabber sequence, arc2017)
//
// Per scene the simulator renders the frames; they are fused into a semantic map
// (LabelledSceneModel), the target's primitive is fitted (a sphere on the plush toys' heads, a
// cylinder on the others), the collision map comes from a CollisionMapCache and the top five
// envelopes from GraspEnvelopeEstimation on the paper's 15 × 100 × 7 grid. Against the true
// meshes every listed posture is checked by the test oracle (precision, contact), Q is
// recomputed on an occupancy of the true meshes (recall), and the representative posture of the
// best envelope and a uniformly random valid sample are executed geometrically (success), also
// with the target displaced. Writes DIR/extractions.csv and DIR/violations.csv (with --mosd
// DIR/real_mosd.csv, with --sequences DIR/real_sequences.csv). Exit 0 when
// every run completed (whatever it measured), 1 on a failed run setup, 2 on bad options.
#include <pcl_grasp_envelope/envelope/grasp_envelope_estimation.h>
#include <pcl_grasp_envelope/envelope/point_cloud_occupancy_source.h>
#include <pcl_grasp_envelope/pipeline/collision_map_cache.h>
#include <pcl_grasp_envelope/pipeline/labelled_scene_model.h>
#include <pcl_grasp_envelope/segmentation/target_primitive_fitting.h>
#include <pcl_grasp_envelope/simulation/scene_simulator.h>

#include <pcl/console/print.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "evaluation_geometry.h"
#include "real_data.h"

namespace fs = std::filesystem;

namespace
{

using Clock = std::chrono::steady_clock;

double
msSince (Clock::time_point t)
{
  return std::chrono::duration<double, std::milli> (Clock::now () - t).count ();
}

/** CPU time of the process (all its threads), milliseconds. */
double
cpuMs ()
{
  timespec ts{};
  clock_gettime (CLOCK_PROCESS_CPUTIME_ID, &ts);
  return 1e3 * static_cast<double> (ts.tv_sec) + 1e-6 * static_cast<double> (ts.tv_nsec);
}

/** One extraction's settings. */
struct Case
{
  std::string set = "main"; // main grid or the name of a sweep
  pcl::SimulatedObjectKind kind = pcl::SimulatedObjectKind::BOTTLE;
  pcl::SimulatedSceneKind scene = pcl::SimulatedSceneKind::SHELF;
  std::uint64_t seed = 1;
  float resolution = 0.01f;
  bool handheld = false;
  int views = 3;                // robot views used (1–3); hand-held: frames
  std::string noise = "xtion";  // none, xtion, coarse
  float pose_sigma_t = 0.f;     // kinematic pose error, metres (per axis)
  float pose_sigma_r = 0.f;     // radians (per axis)
  bool unknown_occupied = true; // conservative unknown-space rule
  float contact_inset = pcl::GraspEnvelopeEstimation<pcl::PointXYZ>::kDefaultContactInset; // metres
};

/** What one extraction measured. */
struct Row
{
  std::string status = "ok";
  double t_render = 0, t_fuse = 0, t_objects = 0, t_fit = 0, t_map = 0, t_cells = 0, t_collision = 0,
         t_box = 0, t_envelopes = 0;
  // the evaluation's own work: sampling the true meshes near the postures and checking them,
  // the true-geometry reference (recall), the success tests
  double t_truth = 0, t_recall = 0, t_success = 0;
  // CPU milliseconds (all threads) of: simulating, fusing, objects and primitive, collision map,
  // envelopes, truth check, recall reference, success tests
  double cpu[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  std::size_t q = 0, q_truth = 0, envelopes = 0, valid = 0, valid_truth = 0;
  std::size_t postures = 0, palm_hits = 0, finger_hits = 0, contact = 0, obstacle_first = 0;
  float fit_radius = 0.f, fit_error = 0.f;
  // success: [representative, random] × displacement (0, 2, 5, 10 mm), fraction of directions
  double success[2][4] = {{-1, -1, -1, -1}, {-1, -1, -1, -1}};
  std::string rep_failure, rand_failure;
  float rep_cone_deg = -1.f, rand_cone_deg = -1.f;
};

const char*
sceneName (pcl::SimulatedSceneKind k)
{
  return k == pcl::SimulatedSceneKind::SHELF ? "shelf" : "table";
}

bool
isPlush (pcl::SimulatedObjectKind k)
{
  return k == pcl::SimulatedObjectKind::PLUSH_TOY || k == pcl::SimulatedObjectKind::PIG_TOY;
}

/** The true head of a plush toy (map frame): the teddy's is its top, the pig's its front
 * (−y of the object frame). Used only to pick the fused points the sphere is fitted to, as an
 * operator picks the head. */
bool
inHeadRegion (const pcl::SimulatedObject& o, const Eigen::Vector3f& p)
{
  const Eigen::Vector3f q = o.pose.inverse () * p;
  const Eigen::Vector3f half = 0.5f * o.size;
  if (o.kind == pcl::SimulatedObjectKind::PLUSH_TOY)
    return q.z () > half.z () - 0.42f * o.size.z () && std::abs (q.x ()) < 0.5f * o.size.x () * 0.75f;
  return q.y () < -half.y () + 0.45f * o.size.y () && q.z () > -half.z () + 0.35f * o.size.z ();
}

std::vector<Eigen::Isometry3f>
perturb (const std::vector<Eigen::Isometry3f>& poses, float sigma_t, float sigma_r, std::uint64_t seed)
{
  std::mt19937_64 rng (seed * 7919 + 13);
  std::normal_distribution<float> n (0.f, 1.f);
  std::vector<Eigen::Isometry3f> out;
  for (const auto& p : poses)
  {
    Eigen::Isometry3f d = Eigen::Isometry3f::Identity ();
    const Eigen::Vector3f w (sigma_r * n (rng), sigma_r * n (rng), sigma_r * n (rng));
    if (w.norm () > 0.f)
      d.linear () = Eigen::AngleAxisf (w.norm (), w.normalized ()).toRotationMatrix ();
    d.translation () = Eigen::Vector3f (sigma_t * n (rng), sigma_t * n (rng), sigma_t * n (rng));
    // error about the camera's own position (a kinematic error seen at the camera)
    Eigen::Isometry3f q = p;
    q.linear () = d.linear () * p.linear ();
    q.translation () = p.translation () + d.translation ();
    out.push_back (q);
  }
  return out;
}

struct Violation
{
  std::string what;
};

/** Runs one extraction; rows and violations are appended by the caller. */
Row
runCase (const Case& c, const std::string& cache_dir, int handheld_frames,
         std::vector<std::string>& violations)
{
  Row row;
  const auto fail = [&] (const std::string& s)
  {
    row.status = s;
    return row;
  };
  // ---------------------------------------------------------------- simulate
  auto t = Clock::now ();
  double c0 = cpuMs ();
  const auto cpuStage = [&] (int i)
  {
    const double now = cpuMs ();
    row.cpu[i] += now - c0;
    c0 = now;
  };
  pcl::SceneSimulator sim;
  sim.setSceneKind (c.scene);
  sim.setSeed (c.seed);
  sim.setNumObjects (6);
  sim.setTargetKind (c.kind);
  sim.setCameraMode (c.handheld ? pcl::SimulatedCameraMode::HANDHELD : pcl::SimulatedCameraMode::ROBOT);
  sim.setNumFrames (handheld_frames);
  sim.setNoise (c.noise != "none");
  if (c.noise == "coarse")
  {
    pcl::DepthNoiseModel m;
    m.subpixel_steps = 2;     // 4× the disparity step of an Xtion
    m.random_dropout = 0.02f; // 10× the dropout
    sim.setNoiseModel (m);
  }
  pcl::SimulatedScene scene;
  if (!sim.compute (scene))
    return fail ("simulation failed: " + sim.getLastError ());
  row.t_render = msSince (t);
  cpuStage (0);
  const pcl::SimulatedObject* target = scene.object (scene.target_id);
  if (!target)
    return fail ("no target");

  // ---------------------------------------------------------------- fuse
  std::vector<pcl::SimulatedFrame> frames = scene.frames;
  if (!c.handheld && c.views < static_cast<int> (frames.size ()))
    frames.resize (c.views);
  std::vector<Eigen::Isometry3f> poses;
  for (const auto& f : frames)
    poses.push_back (f.camera_to_map);
  if (c.pose_sigma_t > 0.f || c.pose_sigma_r > 0.f)
    poses = perturb (poses, c.pose_sigma_t, c.pose_sigma_r, c.seed);
  pcl::MultiTSDFMapParameters mp;
  mp.background.voxel_size = c.resolution;
  mp.background.truncation_distance = 4.f * c.resolution;
  mp.background.max_depth = 3.f;
  mp.instance = mp.background;
  mp.label_mode = pcl::InstanceLabelMode::CONSISTENT_IDS;
  pcl::LabelledSceneModel model (mp);
  model.setUpVector (Eigen::Vector3f::UnitZ ());
  t = Clock::now ();
  // Every fused view, for the target's shadow (as the pipeline gives it).
  std::vector<pcl::TargetMarkingOccupancySource::ObservingView> views;
  for (std::size_t i = 0; i < frames.size (); ++i)
    if (model.integrate (frames[i].cloud, scene.intrinsics, poses[i]))
      views.push_back ({poses[i], scene.intrinsics});
  row.t_fuse = msSince (t);
  cpuStage (1);

  // ---------------------------------------------------------------- objects, target, primitive
  t = Clock::now ();
  pcl::SceneObjects found;
  if (!model.findObjects (found))
    return fail ("findObjects failed: " + model.getLastError ());
  const pcl::PipelineObject* object = nullptr;
  for (const auto& o : found.objects)
    if (o.id == scene.target_id)
      object = &o;
  row.t_objects = msSince (t);
  if (!object)
    return fail ("target not in the map");
  t = Clock::now ();
  pcl::TargetPrimitiveFitting<pcl::PointXYZ> fitting;
  pcl::PointCloud<pcl::PointXYZ>::Ptr fit_points (new pcl::PointCloud<pcl::PointXYZ>);
  if (isPlush (c.kind))
  {
    for (const auto& p : *object->surface)
      if (inHeadRegion (*target, p.getVector3fMap ()))
        fit_points->push_back (p);
    fitting.setShape (pcl::TargetPrimitiveFitting<pcl::PointXYZ>::ShapeChoice::SPHERE);
  }
  else
  {
    *fit_points = *object->surface;
    fitting.setShape (pcl::TargetPrimitiveFitting<pcl::PointXYZ>::ShapeChoice::CYLINDER);
  }
  fitting.setInputCloud (fit_points);
  fitting.setUpVector (Eigen::Vector3f::UnitZ ());
  fitting.setAxisSource (pcl::TargetPrimitiveFitting<pcl::PointXYZ>::AxisSource::AUTOMATIC);
  fitting.setDistanceThreshold (std::max (0.005f, 0.5f * c.resolution));
  Eigen::Vector4f below = Eigen::Vector4f::Zero ();
  if (found.support_plane.head<3> ().norm () > 0.f)
    fitting.setSupportPlane (found.support_plane);
  else if (model.findSupportBelow (*object, Eigen::Vector3f::UnitZ (), below))
    fitting.setSupportPlane (below); // as the pipeline does on labelled maps
  pcl::TargetPrimitive prim;
  if (!fitting.compute (prim))
    return fail ("primitive fit failed: " + fitting.getLastError ());
  row.t_fit = msSince (t);
  cpuStage (2);
  row.fit_radius = prim.radius;
  row.fit_error = (prim.center () - target->primitive.center).norm ();
  pcl::GraspEnvelopePrimitive primitive (prim.shape);
  primitive.setPose (prim.pose);

  // ---------------------------------------------------------------- collision map, envelopes
  const pcl::GripperModel gripper = pcl::GripperModel::velvetFingers ();
  t = Clock::now ();
  pcl::CollisionMapCache cache (cache_dir);
  pcl::CollisionMapCache::Entry entry;
  if (!cache.obtain (gripper, primitive, c.resolution, entry))
    return fail ("collision map: " + cache.getLastError ());
  row.t_map = msSince (t);
  cpuStage (3);
  pcl::OccupancySource::ConstPtr occupancy;
  if (!model.getOccupancySource (*object, occupancy))
    return fail ("occupancy: " + model.getLastError ());
  auto marking = std::make_shared<pcl::TargetMarkingOccupancySource> (occupancy);
  marking->setTargetSolid (prim.shape, prim.pose, prim.radius, prim.height, 0.5f * c.resolution,
                           Eigen::Vector3f::UnitZ (), c.resolution);
  marking->setObservingViews (views);
  pcl::GraspEnvelopeEstimation<pcl::PointXYZ> estimation;
  estimation.setOccupancySource (marking);
  estimation.setPrimitive (primitive);
  estimation.setCollisionMap (entry.map);
  estimation.setGripper (gripper);
  estimation.setMaxEnvelopes (5);
  estimation.setUnknownPolicy (c.unknown_occupied, c.unknown_occupied);
  if (!estimation.setContactInset (c.contact_inset))
    return fail ("estimation: " + estimation.getLastError ());
  estimation.setTargetShape (prim.shape, prim.pose, prim.radius, prim.height);
  std::vector<pcl::GraspEnvelope> envelopes;
  t = Clock::now ();
  if (!estimation.compute (envelopes))
    return fail ("estimation: " + estimation.getLastError ());
  row.t_envelopes = msSince (t);
  cpuStage (4);
  row.t_cells = estimation.getTiming ().cells_ms;
  row.t_collision = estimation.getTiming ().collision_ms;
  row.t_box = estimation.getTiming ().box_search_ms;
  row.envelopes = envelopes.size ();
  row.q = envelopes.empty () ? 0 : envelopes.front ().quality;
  row.valid = estimation.getValidCount ();
  const std::vector<pcl::GraspSampleState> states = estimation.getSampleStates ();

  // ---------------------------------------------------------------- the truth near the postures
  t = Clock::now ();
  const auto g = pcl_ge_eval::oracleGripper (gripper);
  const float reach = g.palm_size.norm () + g.palm_center.norm () + g.finger_base + g.finger_length
                      + g.finger_width + g.finger_thickness + 0.01f;
  // the representative posture and a uniformly random valid sample, for the success test
  std::vector<std::size_t> valid;
  for (std::size_t i = 0; i < states.size (); ++i)
    if (states[i].valid ())
      valid.push_back (i);
  Eigen::Isometry3f rep_pose = Eigen::Isometry3f::Identity (), rand_pose = Eigen::Isometry3f::Identity ();
  float rep_q = 0.f, rand_q = 0.f;
  if (!envelopes.empty ())
  {
    const auto rep = envelopes.front ().representativeGrasp (gripper, 0.1f);
    rep_pose = rep.pose, rep_q = rep.opening ();
    if (!valid.empty ())
    {
      std::mt19937_64 rng (c.seed * 31 + 7);
      const std::size_t k = valid[std::uniform_int_distribution<std::size_t> (0, valid.size () - 1) (rng)];
      rand_pose = primitive.sampleMapPose (primitive.gridIndex (k));
      rand_q = 0.5f * (states[k].q_min + states[k].q_max);
    }
  }
  Eigen::AlignedBox3f region (prim.center (), prim.center ());
  for (const auto& env : envelopes)
    for (std::size_t n = 0; n < env.memberCount (); ++n)
      region.extend (env.memberPose (n).translation ());
  for (const auto* pose : {&rep_pose, &rand_pose})
    if (!envelopes.empty ())
      region.extend (*pose * Eigen::Vector3f (0.f, 0.f, -0.1f)).extend (pose->translation ());
  region.min ().array () -= reach + 0.012f;
  region.max ().array () += reach + 0.012f;
  const pcl_ge_eval::TruthCloud truth = pcl_ge_eval::sampleScene (scene, 0.002f, 0.004f, region);
  const pcl_ge_eval::TruthIndex index (truth, 0.02f);

  // precision and contact of every listed posture
  std::ostringstream where_s;
  where_s << simulatedObjectKindName (c.kind) << ',' << sceneName (c.scene) << ',' << c.seed << ','
          << c.resolution << ',' << c.set << ',' << (c.handheld ? "handheld" : "robot");
  const std::string where = where_s.str ();
  std::vector<Eigen::Vector3f> true_target, fused_target;
  for (const auto& env : envelopes)
    for (std::size_t n = 0; n < env.memberCount (); ++n)
    {
      const Eigen::Isometry3f pose = env.memberPose (n);
      const auto v
        = pcl_ge_eval::checkTruthPosture (g, index, scene.target_id, pose, env.q_min, env.q_max, 0.005f);
      ++row.postures;
      row.palm_hits += v.palm_points > 0;
      row.finger_hits += v.finger_points > 0;
      row.contact += v.contact;
      row.obstacle_first += v.met_obstacle_first;
      // the first 20 failing postures of a case, with a diagnosis (the counts cover all)
      if ((!v.collisionFree () || !v.contact) && violations.size () < 20)
      {
        const auto idx = env.memberIndex (n);
        // how far the closing fingers stay from the true target and from its fused surface
        if (true_target.empty ())
        {
          for (std::size_t i = 0; i < truth.size (); ++i)
            if (truth.ids[i] == scene.target_id)
              true_target.push_back (truth.points[i]);
          for (const auto& p : *object->surface)
            fused_target.push_back (p.getVector3fMap ());
        }
        const float q_mid = 0.5f * (env.q_min + env.q_max);
        const float gap_true = pcl_ge_eval::closingGap (g, pose, q_mid, true_target);
        const float gap_fused = pcl_ge_eval::closingGap (g, pose, q_mid, fused_target);
        std::ostringstream s;
        s << where << ',' << env.rank << ',' << idx[0] << ' ' << idx[1] << ' ' << idx[2] << ',' << env.q_min
          << ' ' << env.q_max << ',' << v.palm_points << ',' << v.finger_points << ','
          << (v.contact              ? "contact"
              : v.met_obstacle_first ? "obstacle met first"
                                     : "closes on nothing")
          << ',' << gap_true << ',' << gap_fused;
        violations.push_back (s.str ());
      }
    }

  row.t_truth = msSince (t);
  cpuStage (5);
  // recall: Q on an occupancy of the true meshes, same primitive, map and rules
  t = Clock::now ();
  {
    pcl::PointCloud<pcl::PointXYZL>::Ptr cloud (new pcl::PointCloud<pcl::PointXYZL>);
    // every sample of the grid reaches at most 0.3 m + the gripper from the primitive's centre
    const float grid_reach = 0.3f + reach + c.resolution;
    const Eigen::AlignedBox3f grid_region (prim.center () - Eigen::Vector3f::Constant (grid_reach),
                                           prim.center () + Eigen::Vector3f::Constant (grid_reach));
    const pcl_ge_eval::TruthCloud dense
      = pcl_ge_eval::sampleScene (scene, 0.4f * c.resolution, 0.5f * c.resolution, grid_region);
    for (std::size_t i = 0; i < dense.size (); ++i)
    {
      pcl::PointXYZL p;
      p.getVector3fMap () = dense.points[i];
      p.label = dense.ids[i];
      cloud->push_back (p);
    }
    auto truth_source = std::make_shared<pcl::PointCloudOccupancySource<pcl::PointXYZL>> ();
    truth_source->setInputCloud (cloud);
    truth_source->setTargetLabel (scene.target_id);
    truth_source->prepare (c.resolution);
    pcl::GraspEnvelopeEstimation<pcl::PointXYZ> truth_estimation;
    truth_estimation.setOccupancySource (truth_source);
    truth_estimation.setPrimitive (primitive);
    truth_estimation.setCollisionMap (entry.map);
    truth_estimation.setGripper (gripper);
    truth_estimation.setMaxEnvelopes (1);
    truth_estimation.setUnknownPolicy (false, false); // the truth has no unknown space
    std::vector<pcl::GraspEnvelope> truth_envelopes;
    if (truth_estimation.compute (truth_envelopes) && !truth_envelopes.empty ())
      row.q_truth = truth_envelopes.front ().quality;
    row.valid_truth = truth_estimation.getValidCount ();
  }

  row.t_recall = msSince (t);
  cpuStage (6);
  // geometric success: representative of the best envelope, a random valid sample
  t = Clock::now ();
  if (!envelopes.empty ())
  {
    const float displacements[4] = {0.f, 0.002f, 0.005f, 0.01f};
    // only the samples the two executions can reach (graspSuccess looks within the gripper's
    // reach of the middle of the approach), with room for the largest displacement
    pcl_ge_eval::TruthCloud near;
    const Eigen::Vector3f mids[2]
      = {rep_pose * Eigen::Vector3f (0.f, 0.f, -0.05f), rand_pose * Eigen::Vector3f (0.f, 0.f, -0.05f)};
    const float keep = reach + 0.05f + 0.012f;
    for (std::size_t i = 0; i < truth.size (); ++i)
      if ((truth.points[i] - mids[0]).norm () <= keep
          || (!valid.empty () && (truth.points[i] - mids[1]).norm () <= keep))
      {
        near.points.push_back (truth.points[i]);
        near.normals.push_back (truth.normals[i]);
        near.ids.push_back (truth.ids[i]);
      }
    const pcl_ge_eval::TruthIndex near_index (near, 0.02f);
    for (int d = 0; d < 4; ++d)
    {
      const int directions = d == 0 ? 1 : 4;
      int ok[2] = {0, 0};
      for (int k = 0; k < directions; ++k)
      {
        const float a = 2.f * static_cast<float> (M_PI) * k / directions;
        const Eigen::Vector3f shift = displacements[d] * Eigen::Vector3f (std::cos (a), std::sin (a), 0.f);
        const auto vr
          = pcl_ge_eval::graspSuccess (g, near_index, scene.target_id, rep_pose, rep_q, 0.1f, 0.5f, shift);
        ok[0] += vr.success ();
        if (d == 0)
          row.rep_failure = vr.failure, row.rep_cone_deg = vr.cone_angle * 180.f / static_cast<float> (M_PI);
        if (!valid.empty ())
        {
          const auto vn = pcl_ge_eval::graspSuccess (g, near_index, scene.target_id, rand_pose, rand_q, 0.1f,
                                                     0.5f, shift);
          ok[1] += vn.success ();
          if (d == 0)
            row.rand_failure = vn.failure,
            row.rand_cone_deg = vn.cone_angle * 180.f / static_cast<float> (M_PI);
        }
      }
      row.success[0][d] = static_cast<double> (ok[0]) / directions;
      row.success[1][d] = valid.empty () ? -1.0 : static_cast<double> (ok[1]) / directions;
    }
  }
  row.t_success = msSince (t);
  cpuStage (7);
  return row;
}

std::vector<std::string>
split (const std::string& s, char sep)
{
  std::vector<std::string> out;
  std::stringstream ss (s);
  std::string item;
  while (std::getline (ss, item, sep))
    if (!item.empty ())
      out.push_back (item);
  return out;
}

int
usage (const std::string& message)
{
  if (!message.empty ())
    std::cerr << "pcl_ge_evaluate: " << message << "\n";
  std::cerr
    << "usage: pcl_ge_evaluate --out DIR [--scenes N (per scene kind, 1-5)] [--kinds bottle,mug,box,"
       "plush_toy,pig_toy] [--resolutions 0.005,0.01] [--sweeps on|off] [--handheld on|off] [--cache DIR] "
       "[--frames N (hand-held)] [--contact-inset M (default 0.003)]\n"
       "       pcl_ge_evaluate --out DIR --mosd DATA_DIR [--resolutions R] [--cache DIR]\n"
       "       pcl_ge_evaluate --out DIR --sequences DATA_DIR [--cache DIR]\n";
  return 2;
}

} // namespace

int
main (int argc, char** argv)
{
  std::string out_dir, cache_dir, mosd_dir, sequences_dir;
  int scenes = 5, handheld_frames = 15, shard = 0, shards = 1;
  bool sweeps = true, handheld = true;
  float contact_inset = pcl::GraspEnvelopeEstimation<pcl::PointXYZ>::kDefaultContactInset;
  std::vector<pcl::SimulatedObjectKind> kinds{
    pcl::SimulatedObjectKind::PLUSH_TOY, pcl::SimulatedObjectKind::PIG_TOY, pcl::SimulatedObjectKind::BOTTLE,
    pcl::SimulatedObjectKind::MUG, pcl::SimulatedObjectKind::BOX};
  std::vector<float> resolutions{0.005f, 0.01f}, handheld_resolutions{0.01f};
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h")
      return usage ("");
    if (i + 1 >= argc)
      return usage ("option " + a + " needs a value");
    const std::string v = argv[++i];
    try
    {
      if (a == "--out")
        out_dir = v;
      else if (a == "--cache")
        cache_dir = v;
      else if (a == "--mosd")
        mosd_dir = v;
      else if (a == "--sequences")
        sequences_dir = v;
      else if (a == "--scenes")
        scenes = std::stoi (v);
      else if (a == "--frames")
        handheld_frames = std::stoi (v);
      else if (a == "--contact-inset")
      {
        contact_inset = std::stof (v);
        const float limit = pcl::GripperModel::velvetFingers ().maxContactInset ();
        if (!(std::isfinite (contact_inset) && contact_inset >= 0.f && contact_inset < limit))
          return usage ("--contact-inset takes metres in [0, " + std::to_string (limit) + "), not '" + v
                        + "'");
      }
      else if (a == "--shard")
      {
        const auto parts = split (v, '/');
        if (parts.size () != 2)
          return usage ("--shard takes i/n, not '" + v + "'");
        shard = std::stoi (parts[0]), shards = std::stoi (parts[1]);
        if (shards < 1 || shard < 0 || shard >= shards)
          return usage ("--shard i/n needs 0 <= i < n");
      }
      else if (a == "--sweeps" || a == "--handheld")
      {
        if (v != "on" && v != "off")
          return usage (a + " takes on or off, not '" + v + "'");
        (a == "--sweeps" ? sweeps : handheld) = v == "on";
      }
      else if (a == "--kinds")
      {
        kinds.clear ();
        for (const auto& name : split (v, ','))
        {
          pcl::SimulatedObjectKind k;
          if (!pcl::objectKindFromString (name, k))
            return usage ("unknown object kind '" + name + "'");
          kinds.push_back (k);
        }
      }
      else if (a == "--resolutions" || a == "--handheld-resolutions")
      {
        auto& list = a == "--resolutions" ? resolutions : handheld_resolutions;
        list.clear ();
        for (const auto& r : split (v, ','))
          list.push_back (std::stof (r));
      }
      else
        return usage ("unknown option " + a);
    }
    catch (const std::exception&)
    {
      return usage ("cannot read the value '" + v + "' of " + a);
    }
  }
  if (out_dir.empty ())
    return usage ("--out is required");
  if (scenes < 1 || scenes > 5)
    return usage ("--scenes must be 1 … 5");
  if (handheld_frames < 2 || handheld_frames > 100)
    return usage ("--frames must be 2 … 100");
  if (kinds.empty () || resolutions.empty ())
    return usage ("--kinds and --resolutions need at least one value");
  for (const float r : resolutions)
    if (!(r >= 0.002f && r <= 0.05f))
      return usage ("resolutions must lie in [0.002, 0.05] m");
  std::error_code ec;
  fs::create_directories (out_dir, ec);
  pcl::console::setVerbosityLevel (pcl::console::L_ERROR);
  if (!sequences_dir.empty ())
    return pcl_ge_eval::evaluateSequences (sequences_dir, cache_dir, out_dir + "/real_sequences.csv") ? 0 : 1;
  if (!mosd_dir.empty ())
    return pcl_ge_eval::evaluateMosd (mosd_dir, resolutions.front (), cache_dir, out_dir + "/real_mosd.csv")
             ? 0
             : 1;

  const std::string suffix = shards > 1 ? "." + std::to_string (shard) : "";
  std::ofstream csv (out_dir + "/extractions" + suffix + ".csv");
  if (!csv)
  {
    std::cerr << "pcl_ge_evaluate: cannot write " << out_dir << "/extractions.csv\n";
    return 1;
  }
  std::vector<Case> cases;
  for (const auto kind : kinds)
    for (const auto sk : {pcl::SimulatedSceneKind::SHELF, pcl::SimulatedSceneKind::TABLE})
      for (int s = 0; s < scenes; ++s)
        for (const float r : resolutions)
          for (const bool hh : {false, true})
          {
            if (hh
                && (!handheld
                    || std::find (handheld_resolutions.begin (), handheld_resolutions.end (), r)
                         == handheld_resolutions.end ()))
              continue;
            Case c;
            c.kind = kind, c.scene = sk, c.seed = 101 + s, c.resolution = r, c.handheld = hh;
            c.views = hh ? handheld_frames : 3;
            c.contact_inset = contact_inset;
            cases.push_back (c);
          }
  if (sweeps)
    // one shelf and one table scene per kind at 10 mm, robot views, each setting changed alone
    for (const auto kind : kinds)
      for (const auto sk : {pcl::SimulatedSceneKind::SHELF, pcl::SimulatedSceneKind::TABLE})
      {
        Case base;
        base.kind = kind, base.scene = sk, base.seed = 101, base.resolution = 0.01f;
        base.contact_inset = contact_inset;
        for (const int v : {1, 2})
        {
          Case c = base;
          c.set = "views", c.views = v;
          cases.push_back (c);
        }
        for (const char* n : {"none", "coarse"})
        {
          Case c = base;
          c.set = "noise", c.noise = n;
          cases.push_back (c);
        }
        for (const float e : {0.002f, 0.005f, 0.01f})
        {
          Case c = base;
          c.set = "pose_error", c.pose_sigma_t = e, c.pose_sigma_r = e * 0.2f; // 2 mm ↔ 0.4 mrad …
          cases.push_back (c);
          // The same poses with the contact inset raised by σ (at most 12 mm, below half the
          // 25 mm finger): fingers must overlap the fused surface by more than it is displaced.
          c.set = "pose_error_inset";
          c.contact_inset = std::min (contact_inset + e, 0.012f);
          cases.push_back (c);
        }
        Case c = base;
        c.set = "unknown_free", c.unknown_occupied = false;
        cases.push_back (c);
      }

  csv
    << "set,kind,scene,seed,resolution,mode,views,noise,pose_sigma_t,pose_sigma_r,unknown_rule,status,"
       "t_render,t_fuse,t_objects,t_fit,t_map,t_cells,t_collision,t_box,t_envelopes,q,q_truth,envelopes,"
       "valid,"
       "valid_truth,postures,palm_hits,finger_hits,contact,obstacle_first,fit_radius,fit_centre_error,"
       "rep_s0,rep_s2,rep_s5,rep_s10,rand_s0,rand_s2,rand_s5,rand_s10,rep_failure,rand_failure,rep_cone_deg,"
       "rand_cone_deg,t_truth,t_recall,t_success,cpu_s,wall_s,cpu_render,cpu_fuse,cpu_fit,cpu_map,cpu_"
       "envelopes,"
       "cpu_truth,cpu_recall,cpu_success,contact_inset\n";
  std::ofstream vio (out_dir + "/violations" + suffix + ".csv");
  vio << "kind,scene,seed,resolution,set,mode,envelope,index,opening,palm,fingers,closing,gap_true_target,"
         "gap_fused_target\n";
  std::size_t done = 0;
  const auto start = Clock::now ();
  std::vector<Case> mine;
  for (std::size_t i = 0; i < cases.size (); ++i)
    if (static_cast<int> (i % shards) == shard)
      mine.push_back (cases[i]);
  for (const auto& c : mine)
  {
    std::vector<std::string> violations;
    const std::clock_t cpu_start = std::clock ();
    const auto wall_start = Clock::now ();
    const Row r = runCase (c, cache_dir, handheld_frames, violations);
    // CPU seconds of the whole case (all threads of this process) and its wall time
    const double cpu_s = static_cast<double> (std::clock () - cpu_start) / CLOCKS_PER_SEC;
    const double wall_s = msSince (wall_start) / 1000.0;
    for (const auto& v : violations)
      vio << v << '\n';
    vio.flush ();
    csv << c.set << ',' << pcl::simulatedObjectKindName (c.kind) << ',' << sceneName (c.scene) << ','
        << c.seed << ',' << c.resolution << ',' << (c.handheld ? "handheld" : "robot") << ',' << c.views
        << ',' << c.noise << ',' << c.pose_sigma_t << ',' << c.pose_sigma_r << ','
        << (c.unknown_occupied ? "occupied" : "free") << ',' << '"' << r.status << '"' << std::fixed
        << std::setprecision (2) << ',' << r.t_render << ',' << r.t_fuse << ',' << r.t_objects << ','
        << r.t_fit << ',' << r.t_map << ',' << r.t_cells << ',' << r.t_collision << ',' << r.t_box << ','
        << r.t_envelopes << std::defaultfloat << ',' << r.q << ',' << r.q_truth << ',' << r.envelopes << ','
        << r.valid << ',' << r.valid_truth << ',' << r.postures << ',' << r.palm_hits << ',' << r.finger_hits
        << ',' << r.contact << ',' << r.obstacle_first << ',' << r.fit_radius << ',' << r.fit_error;
    for (int k = 0; k < 2; ++k)
      for (int d = 0; d < 4; ++d)
        csv << ',' << r.success[k][d];
    csv << ',' << '"' << r.rep_failure << '"' << ',' << '"' << r.rand_failure << '"' << ',' << r.rep_cone_deg
        << ',' << r.rand_cone_deg << std::fixed << std::setprecision (2) << ',' << r.t_truth << ','
        << r.t_recall << ',' << r.t_success << ',' << cpu_s << ',' << wall_s;
    for (const double x : r.cpu)
      csv << ',' << x;
    csv << std::defaultfloat << ',' << c.contact_inset << '\n';
    csv.flush ();
    ++done;
    std::cerr << "\r[" << done << "/" << mine.size () << "] " << std::fixed << std::setprecision (0)
              << msSince (start) / 1000.0 << " s" << std::defaultfloat << std::flush;
  }
  std::cerr << "\n";
  return 0;
}
