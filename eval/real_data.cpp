#include "real_data.h"

#include <pcl_grasp_envelope/envelope/grasp_envelope_estimation.h>
#include <pcl_grasp_envelope/io/frame_source.h>
#include <pcl_grasp_envelope/pipeline/collision_map_cache.h>
#include <pcl_grasp_envelope/pipeline/grasp_envelope_pipeline.h>
#include <pcl_grasp_envelope/segmentation/target_primitive_fitting.h>
#include <pcl_grasp_envelope/segmentation/unlabelled_instance_segmentation.h>

#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iomanip>
#include <iostream>
#include <set>
#include <sstream>

#include "evaluation_geometry.h"
#include "support/instance_matching.h"

namespace fs = std::filesystem;

namespace pcl_ge_eval
{

namespace
{

double
msSince (std::chrono::steady_clock::time_point t)
{
  return std::chrono::duration<double, std::milli> (std::chrono::steady_clock::now () - t).count ();
}

} // namespace

bool
evaluateMosd (const std::string& data_dir, float resolution, const std::string& cache_dir,
              const std::string& csv_path)
{
  const fs::path dir = fs::path (data_dir) / "mosd_tabletop";
  std::vector<std::string> scenes;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator (dir, ec))
    if (e.path ().extension () == ".pcd")
      scenes.push_back (e.path ().stem ().string ());
  if (ec || scenes.empty ())
  {
    std::cerr << "pcl_ge_evaluate: no mOSD scenes in " << dir << "\n";
    return false;
  }
  std::sort (scenes.begin (), scenes.end ());
  std::ofstream csv (csv_path);
  if (!csv)
  {
    std::cerr << "pcl_ge_evaluate: cannot write " << csv_path << "\n";
    return false;
  }
  csv << "scene,object,points,shape,radius,rms,status,t_fit,t_map,t_envelopes,q,envelopes,valid,postures,"
         "palm_hits,finger_hits,contact,scene_objects,scene_matched,scene_segments,t_segment\n";
  const pcl::GripperModel gripper = pcl::GripperModel::velvetFingers ();
  const auto g = oracleGripper (gripper);
  for (const auto& name : scenes)
  {
    auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZRGBL>> ();
    if (pcl::io::loadPCDFile ((dir / (name + ".pcd")).string (), *cloud) != 0)
    {
      std::cerr << "pcl_ge_evaluate: cannot read " << name << ".pcd\n";
      return false;
    }
    // segmentation figures of the scene
    auto t = std::chrono::steady_clock::now ();
    pcl::UnlabelledInstanceSegmentation<pcl::PointXYZRGBL> segmentation;
    segmentation.setInputCloud (cloud);
    segmentation.setClusterSizeLimits (300, 1000000);
    pcl::InstanceSegmentation found;
    std::vector<std::vector<int>> segments;
    if (segmentation.segment (found))
      for (const auto& c : found.clusters)
        segments.push_back (c.indices);
    const double t_segment = msSince (t);
    const auto truth = pcl_ge_test::mosdObjects (*cloud, 500);
    const std::size_t matched = pcl_ge_test::matchByIoU (truth, segments, 0.5);

    // the table's normal towards the camera: the up vector
    std::set<std::uint32_t> objects;
    Eigen::Vector3f up = Eigen::Vector3f::Zero ();
    if (pcl_ge_test::mosdTableUp (*cloud, up, objects) < 100)
      continue;
    // every observed point, for the oracle
    TruthCloud observed;
    for (const auto& p : *cloud)
      if (std::isfinite (p.x))
      {
        observed.points.push_back (p.getVector3fMap ());
        observed.normals.push_back (Eigen::Vector3f::Zero ());
        observed.ids.push_back (p.label / 10);
      }
    const TruthIndex index (observed, 0.02f);
    for (const std::uint32_t id : objects)
    {
      auto target = std::make_shared<pcl::PointCloud<pcl::PointXYZ>> ();
      for (const auto& p : *cloud)
        if (std::isfinite (p.x) && p.label / 10 == id)
          target->push_back (pcl::PointXYZ (p.x, p.y, p.z));
      csv << name << ',' << id << ',' << target->size () << ',';
      const auto tail = [&] () {
        csv << ',' << truth.size () << ',' << matched << ',' << segments.size () << ',' << t_segment << '\n';
      };
      if (target->size () < 50)
      {
        csv << ",,,\"too few points\",,,,,,,,,,,";
        tail ();
        continue;
      }
      t = std::chrono::steady_clock::now ();
      pcl::TargetPrimitiveFitting<pcl::PointXYZ> fit;
      fit.setInputCloud (target);
      fit.setUpVector (up);
      pcl::TargetPrimitive prim;
      const bool fitted = fit.compute (prim);
      const double t_fit = msSince (t);
      if (!fitted)
      {
        csv << ",,,\"no primitive fits\"," << t_fit << ",,,,,,,,,,";
        tail ();
        continue;
      }
      csv << pcl::primitiveShapeName (prim.shape) << ',' << prim.radius << ',' << prim.rms_residual << ',';
      pcl::GraspEnvelopePrimitive grid (prim.shape);
      grid.setPose (prim.pose);
      t = std::chrono::steady_clock::now ();
      pcl::CollisionMapCache cache (cache_dir);
      pcl::CollisionMapCache::Entry entry;
      if (!cache.obtain (gripper, grid, resolution, entry))
      {
        csv << "\"collision map failed\"," << t_fit << ",,,,,,,,,";
        tail ();
        continue;
      }
      const double t_map = msSince (t);
      pcl::GraspEnvelopeEstimation<pcl::PointXYZRGBL> est;
      est.setInputCloud (cloud);
      est.setTargetLabel (id, 10);
      est.setPrimitive (grid);
      est.setCollisionMap (entry.map);
      est.setGripper (gripper);
      est.setMaxEnvelopes (5);
      est.setTargetShape (prim.shape, prim.pose, prim.radius, prim.height);
      std::vector<pcl::GraspEnvelope> envelopes;
      t = std::chrono::steady_clock::now ();
      const bool ok = est.compute (envelopes);
      const double t_env = msSince (t);
      std::size_t postures = 0, palm = 0, fingers = 0, contact = 0;
      for (const auto& env : envelopes)
        for (std::size_t n = 0; n < env.memberCount (); ++n)
        {
          // contact within 1 mm of an observed target point (the points are the only truth)
          const auto v = checkTruthPosture (g, index, id, env.memberPose (n), env.q_min, env.q_max, 0.001f);
          ++postures;
          palm += v.palm_points > 0;
          fingers += v.finger_points > 0;
          contact += v.contact;
        }
      csv << (ok ? "ok" : "\"estimation failed\"") << ',' << t_fit << ',' << t_map << ',' << t_env << ','
          << (envelopes.empty () ? 0 : envelopes.front ().quality) << ',' << envelopes.size () << ','
          << est.getValidCount () << ',' << postures << ',' << palm << ',' << fingers << ',' << contact;
      tail ();
      csv.flush ();
    }
  }
  return true;
}

} // namespace pcl_ge_eval

namespace pcl_ge_eval
{

namespace
{

/** One real sequence of the evaluation: how the pipeline reads it and is set up, and which
 * frames the postures are checked against. */
struct RealSequence
{
  std::string name;                                     ///< as in the report
  std::string target;                                   ///< how the target is chosen, for the report
  std::function<pcl::FrameSource::Ptr ()> source;       ///< the frames the pipeline fuses
  std::function<pcl::FrameSource::Ptr ()> check_source; ///< every frame whose points are checked
  pcl::GraspEnvelopePipelineParameters parameters;
  int pixel_step = 1; ///< every n-th pixel in u and v of the checked frames
  /** \brief After this run, add a run for every other mug-sized standing cylinder on the same
   * support (the other mugs on the table). */
  bool discover_mugs = false;
};

/** Centres of the other objects of \a r that are standing mug-sized cylinders (radius 3–6 cm,
 * height 6–13 cm) within 1 m of the target and level with it (centres within 4 cm along up). */
std::vector<Eigen::Vector3f>
otherMugs (const pcl::GraspEnvelopePipelineResult& r)
{
  std::vector<Eigen::Vector3f> out;
  const Eigen::Vector3f at = r.target.center ();
  for (const auto& o : r.objects)
  {
    if (o.id == r.target_id || !o.surface || o.surface->size () < 30)
      continue;
    pcl::TargetPrimitiveFitting<pcl::PointXYZ> fit;
    fit.setInputCloud (o.surface);
    fit.setUpVector (r.up);
    fit.setShape (pcl::TargetPrimitiveFitting<pcl::PointXYZ>::ShapeChoice::CYLINDER);
    pcl::TargetPrimitive p;
    if (!fit.compute (p))
      continue;
    const Eigen::Vector3f c = p.center ();
    if (p.radius >= 0.03f && p.radius <= 0.06f && p.height >= 0.06f && p.height <= 0.13f
        && (c - at).norm () < 1.f && std::abs ((c - at).dot (r.up)) < 0.04f)
      out.push_back (c);
  }
  return out;
}

const char*
stepName (pcl::GraspEnvelopePipeline::Step s)
{
  using S = pcl::GraspEnvelopePipeline::Step;
  switch (s)
  {
  case S::NONE:
    return "none";
  case S::CHECK_PARAMETERS:
    return "check parameters";
  case S::OPEN_SOURCE:
    return "open source";
  case S::ALIGN_VIEWS:
    return "align views";
  case S::FUSE:
    return "fuse";
  case S::MESH:
    return "mesh";
  case S::FIND_OBJECTS:
    return "find objects";
  case S::CHOOSE_TARGET:
    return "choose target";
  case S::FIT_PRIMITIVE:
    return "fit primitive";
  case S::OBTAIN_COLLISION_MAP:
    return "collision map";
  case S::EXTRACT_ENVELOPES:
    return "envelopes";
  }
  return "?";
}

std::string
quoted (std::string s)
{
  std::replace (s.begin (), s.end (), '"', '\'');
  std::replace (s.begin (), s.end (), '\n', ' ');
  return '"' + s + '"';
}

/** What the oracle finds for the postures of one pipeline run against every checked frame. */
struct SequenceCheck
{
  std::size_t frames = 0, points = 0, target_points = 0, postures = 0, palm = 0, fingers = 0, contact = 0;
  std::string error;
};

SequenceCheck
checkAgainstAllFrames (const RealSequence& seq, const pcl::GraspEnvelopePipelineResult& r)
{
  SequenceCheck c;
  const pcl::PipelineObject* target = r.object (r.target_id);
  if (!target)
  {
    c.error = "no target";
    return c;
  }
  const float resolution = seq.parameters.resolution;
  const Eigen::Vector3f centre = r.target.center ();
  const float region = 0.4f; // points within this of the target's centre (the gripper's reach and more)
  // the fused frames' poses as the pipeline used them (aligned or tracked), by timestamp
  std::vector<std::pair<double, Eigen::Isometry3f>> fused;
  for (std::size_t i = 0; i < r.camera_poses.size () && i < r.camera_timestamps.size (); ++i)
    fused.emplace_back (r.camera_timestamps[i], r.camera_poses[i]);
  const bool own_poses_valid = r.has_poses && !r.views_aligned && !r.tracked;
  // the target's fused surface: observed points within one cell of it are the target's
  TruthCloud surface;
  for (const auto& p : *target->surface)
  {
    surface.points.push_back (p.getVector3fMap ());
    surface.normals.push_back (Eigen::Vector3f::Zero ());
    surface.ids.push_back (1);
  }
  const TruthIndex surface_index (surface, 0.02f);
  TruthCloud observed;
  pcl::FrameSource::Ptr source = seq.check_source ();
  if (!source->open ())
  {
    c.error = source->getLastError ();
    return c;
  }
  pcl::SensorFrame f;
  std::vector<int> near;
  while (source->next (f))
  {
    Eigen::Isometry3f pose = f.camera_to_map;
    bool placed = own_poses_valid && f.has_pose;
    for (const auto& [t, p] : fused)
      if (t == f.timestamp)
        pose = p, placed = true;
    if (!placed)
      continue; // a frame the pipeline placed by tracking or alignment but did not fuse
    ++c.frames;
    const auto& cloud = *f.cloud;
    const std::size_t width = std::max<std::size_t> (cloud.width, 1);
    for (std::size_t i = 0; i < cloud.size (); ++i)
    {
      const std::size_t u = i % width, v = i / width;
      if (u % seq.pixel_step || v % seq.pixel_step || !std::isfinite (cloud[i].z))
        continue;
      const Eigen::Vector3f p = pose * cloud[i].getVector3fMap ();
      if ((p - centre).norm () > region)
        continue;
      surface_index.radius (p, resolution, near);
      observed.points.push_back (p);
      observed.normals.push_back (Eigen::Vector3f::Zero ());
      observed.ids.push_back (near.empty () ? 0 : 1);
      c.target_points += !near.empty ();
    }
  }
  if (!source->getLastError ().empty ())
  {
    c.error = source->getLastError ();
    return c;
  }
  c.points = observed.size ();
  const TruthIndex index (observed, 0.02f);
  const auto g = oracleGripper (seq.parameters.gripper);
  for (const auto& e : r.envelopes)
    for (const auto& m : e.samples)
    {
      // contact within 5 mm of an observed target point: distant frames' poses disagree by
      // a few millimetres
      const auto v = checkTruthPosture (g, index, 1, m.pose, e.q_min, e.q_max, 0.005f);
      ++c.postures;
      c.palm += v.palm_points > 0;
      c.fingers += v.finger_points > 0;
      c.contact += v.contact;
    }
  return c;
}

} // namespace

bool
evaluateSequences (const std::string& data_dir, const std::string& cache_dir, const std::string& csv_path)
{
  const fs::path data (data_dir);
  std::vector<RealSequence> sequences;
  // 7-Scenes RedKitchen: five frames (files 0, 3, ..., 12 of the kept every-third frames) fuse
  // the map; the postures are checked against the points of every kept frame.
  const fs::path kitchen = data / "7scenes_redkitchen" / "frames";
  if (fs::exists (kitchen))
  {
    const pcl::CameraIntrinsics k (585.f, 585.f, 320.f, 240.f, 640, 480); // camera-intrinsics.txt
    const Eigen::Vector3f gravity (-8.874603550000000410e-03f, 9.044256210000000129e-01f,
                                   4.265391829999999884e-01f); // gravity-direction.txt
    // the mugs on the table: the centres of the cylinders the pipeline fits on these frames
    const std::vector<std::pair<std::string, Eigen::Vector3f>> mugs
      = {{"mug at (-0.71, -0.14, 1.95)", Eigen::Vector3f (-0.711f, -0.137f, 1.953f)}};
    for (const auto& [label, at] : mugs)
    {
      RealSequence s;
      s.name = "7-Scenes RedKitchen";
      s.target = label;
      const std::string dir = kitchen.string ();
      s.source = [dir, k] () { return pcl::SequenceFrameSource::depthDirectory (dir, k, 1000.f, "", 5, 3); };
      s.check_source = [dir, k] () { return pcl::SequenceFrameSource::depthDirectory (dir, k, 1000.f); };
      s.pixel_step = 2;
      s.parameters.use_instance_labels = false;
      s.parameters.up = -gravity.normalized ();
      s.parameters.target_selection = pcl::TargetSelection::NEAR_POINT;
      s.parameters.target_point = at;
      s.discover_mugs = true;
      sequences.push_back (s);
    }
  }
  // PCL's grabber sequence: three hand-held frames without poses (tracked), the target the
  // object nearest the viewing axis.
  const fs::path grabber = data / "pcl_test_clouds" / "grabber_sequence";
  if (fs::exists (grabber))
  {
    RealSequence s;
    s.name = "PCL grabber sequence";
    s.target = "the object nearest the viewing axis";
    const std::string dir = grabber.string ();
    s.source = [dir] () { return pcl::SequenceFrameSource::pcdDirectory (dir); };
    s.check_source = s.source;
    sequences.push_back (s);
  }
  // The arc2017 picking bin: two fixed cameras (their own intrinsics), views aligned, the
  // empty-bin frames as background, the flashlight at 3 mm with the grid fitted to it.
  const fs::path bin = data / "arc2017_bin_two_views";
  if (fs::exists (bin))
  {
    RealSequence s;
    s.name = "arc2017 bin, two cameras";
    s.target = "the flashlight near (1.017, 0.191, -0.239)";
    const std::string dir = bin.string ();
    s.source = [dir] () { return pcl::SequenceFrameSource::depthDirectory (dir, 10000.f); };
    s.check_source = s.source;
    s.parameters.resolution = 0.003f;
    s.parameters.fit_sample_grid = true;
    s.parameters.align_views = true;
    s.parameters.background_source = pcl::SequenceFrameSource::depthDirectory (dir, 10000.f);
    s.parameters.target_selection = pcl::TargetSelection::NEAR_POINT;
    s.parameters.target_point = Eigen::Vector3f (1.017f, 0.191f, -0.2385f);
    sequences.push_back (s);
  }
  if (sequences.empty ())
  {
    std::cerr << "pcl_ge_evaluate: no real sequence (7scenes_redkitchen, pcl_test_clouds/grabber_sequence, "
                 "arc2017_bin_two_views) in "
              << data_dir << "\n";
    return false;
  }
  std::ofstream csv (csv_path);
  if (!csv)
  {
    std::cerr << "pcl_ge_evaluate: cannot write " << csv_path << "\n";
    return false;
  }
  csv << "sequence,target,resolution,frames,status,failed_step,shape,radius,height,q,envelopes,valid,reason,"
         "diagnosis,objects,stages,total_ms,frames_checked,points_checked,target_points,postures,palm_hits,"
         "finger_hits,"
         "contact\n";
  for (std::size_t n = 0; n < sequences.size (); ++n)
  {
    RealSequence s = sequences[n];
    s.parameters.cache_directory = cache_dir;
    s.parameters.propose_next_view = false;
    pcl::GraspEnvelopePipeline pipeline;
    pipeline.setParameters (s.parameters);
    pcl::FrameSource::Ptr source = s.source ();
    pcl::GraspEnvelopePipelineResult r;
    const bool ok = pipeline.compute (*source, r);
    std::ostringstream stages;
    for (const auto& st : r.stages)
      stages << (stages.tellp () > 0 ? ";" : "") << st.name << '=' << std::fixed << std::setprecision (1)
             << st.ms;
    csv << quoted (s.name) << ',' << quoted (s.target) << ',' << s.parameters.resolution << ','
        << r.num_frames << ',' << (ok ? "ok" : quoted ("failed: " + pipeline.getLastError ())) << ','
        << (ok ? "" : stepName (pipeline.getFailedStep ())) << ',';
    const bool fitted = ok || pipeline.getFailedStep () > pcl::GraspEnvelopePipeline::Step::FIT_PRIMITIVE;
    if (fitted)
      csv << pcl::primitiveShapeName (r.target.shape) << ',' << r.target.radius << ',' << r.target.height;
    else
      csv << ",,";
    csv << ',' << (r.envelopes.empty () ? 0 : r.envelopes.front ().quality) << ',' << r.envelopes.size ()
        << ',' << r.valid_samples << ',' << quoted (r.reason) << ','
        << quoted (r.diagnosis.available ? r.diagnosis.summary () : "") << ',' << r.objects.size () << ','
        << quoted (stages.str ()) << ',' << std::fixed << std::setprecision (1) << r.totalMs ()
        << std::defaultfloat;
    SequenceCheck c;
    if (ok && !r.envelopes.empty ()) // nothing to check otherwise: spare reading every frame
      c = checkAgainstAllFrames (s, r);
    csv << ',' << c.frames << ',' << c.points << ',' << c.target_points << ',' << c.postures << ',' << c.palm
        << ',' << c.fingers << ',' << c.contact << '\n';
    csv.flush ();
    if (!c.error.empty ())
      std::cerr << "pcl_ge_evaluate: " << s.name << ": the check failed: " << c.error << "\n";
    if (ok && s.discover_mugs)
      for (const Eigen::Vector3f& at : otherMugs (r))
      {
        RealSequence other = s;
        other.discover_mugs = false;
        std::ostringstream label;
        label << std::fixed << std::setprecision (2) << "mug at (" << at.x () << ", " << at.y () << ", "
              << at.z () << ")";
        other.target = label.str ();
        other.parameters.target_point = at;
        sequences.push_back (other);
      }
  }
  return true;
}

} // namespace pcl_ge_eval
