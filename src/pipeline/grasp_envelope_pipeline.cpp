#include <pcl_grasp_envelope/common/error.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_estimation.h>
#include <pcl_grasp_envelope/envelope/point_cloud_occupancy_source.h>
#include <pcl_grasp_envelope/envelope/sample_grid.h>
#include <pcl_grasp_envelope/pipeline/collision_map_cache.h>
#include <pcl_grasp_envelope/pipeline/grasp_envelope_pipeline.h>
#include <pcl_grasp_envelope/pipeline/labelled_scene_model.h>
#include <pcl_grasp_envelope/pipeline/unlabelled_scene_model.h>

#include <pcl/console/print.h>
#include <pcl/exceptions.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>

#include "depth_view_occupancy.h"

namespace
{

using Clock = std::chrono::steady_clock;

double
millisecondsSince (Clock::time_point start)
{
  return std::chrono::duration<double, std::milli> (Clock::now () - start).count ();
}

std::string
objectIdList (const std::vector<pcl::PipelineObject>& objects)
{
  std::ostringstream s;
  for (std::size_t i = 0; i < objects.size (); ++i)
    s << (i ? ", " : "") << objects[i].id;
  return s.str ();
}

} // namespace

// --------------------------------------------------------------------------- result helpers

const pcl::PipelineObject*
pcl::GraspEnvelopePipelineResult::object (std::uint32_t id) const
{
  for (const auto& o : objects)
    if (o.id == id)
      return &o;
  return nullptr;
}

double
pcl::GraspEnvelopePipelineResult::totalMs () const
{
  double total = 0.0;
  for (const auto& s : stages)
    total += s.ms;
  return total;
}

int
pcl::objectNearestViewingAxes (const std::vector<PipelineObject>& objects,
                               const std::vector<Eigen::Isometry3f>& camera_poses)
{
  int best = -1;
  double best_cost = std::numeric_limits<double>::infinity ();
  for (std::size_t i = 0; i < objects.size (); ++i)
  {
    double sum = 0.0;
    int n = 0;
    for (const auto& pose : camera_poses)
    {
      const Eigen::Vector3f eye = pose.translation ();
      const Eigen::Vector3f axis = pose.linear ().col (2).normalized ();
      const Eigen::Vector3f d = objects[i].centroid - eye;
      const float along = d.dot (axis);
      if (!(along > 0.f))
        continue;
      sum += (d - along * axis).norm ();
      ++n;
    }
    // Objects behind every camera rank last, by distance to the first camera.
    const double cost = n > 0
                          ? sum / n
                          : 1e6
                              + (camera_poses.empty ()
                                   ? objects[i].centroid.norm ()
                                   : (objects[i].centroid - camera_poses.front ().translation ()).norm ());
    if (cost < best_cost)
    {
      best_cost = cost;
      best = static_cast<int> (i);
    }
  }
  return best;
}

// ------------------------------------------------------------------------------ the pipeline

/** What the steps of one compute() hand each other. */
struct pcl::GraspEnvelopePipeline::Run
{
  FrameSource& source;
  GraspEnvelopePipelineResult& result;
  SceneModel::Ptr model;
  const PipelineObject* target = nullptr; ///< into result.objects
  CollisionMap::ConstPtr collision_map;
  Eigen::Vector4f support_plane = Eigen::Vector4f::Zero (); ///< map frame; zero when unknown
  std::vector<int> cameras; ///< camera numbers of the fused frames (SensorFrame::camera), ascending
  /** Map-frame correction per camera number, from the view alignment (empty: none). */
  std::vector<std::pair<int, Eigen::Isometry3f>> corrections;
  /** Every fused frame's camera pose and intrinsics (what could have seen a cell). */
  std::vector<TargetMarkingOccupancySource::ObservingView> views;
  /** The fused frames kept as depth images (OccupancyModel::DEPTH_VIEWS). */
  grasp_envelope::detail::DepthViewKeeper depth_views;

  Eigen::Isometry3f correction (int camera) const
  {
    for (const auto& c : corrections)
      if (c.first == camera)
        return c.second;
    return Eigen::Isometry3f::Identity ();
  }

  void stage (const char* name, Clock::time_point start)
  {
    result.stages.push_back ({name, millisecondsSince (start)});
  }
};

bool
pcl::GraspEnvelopePipeline::fail (Step step, const std::string& message)
{
  failed_step_ = step;
  return grasp_envelope::reportError ("pcl::GraspEnvelopePipeline::compute", message, &last_error_);
}

bool
pcl::GraspEnvelopePipeline::compute (FrameSource& source, GraspEnvelopePipelineResult& result)
{
  last_error_.clear ();
  failed_step_ = Step::NONE;
  result = GraspEnvelopePipelineResult ();
  Run run{source,  result,
          nullptr, nullptr,
          nullptr, Eigen::Vector4f::Zero (),
          {},      {},
          {},      grasp_envelope::detail::DepthViewKeeper (parameters_.max_depth_views)};
  const auto not_cancelled = [this] (Step step)
  { return !grasp_envelope::cancelRequested (cancel_) || fail (step, grasp_envelope::kCancelledMessage); };
  return checkParameters () && openSource (run) && fuse (run) && mesh (run) && findObjects (run)
         && chooseTarget (run) && fitPrimitive (run) && not_cancelled (Step::OBTAIN_COLLISION_MAP)
         && obtainCollisionMap (run) && not_cancelled (Step::EXTRACT_ENVELOPES) && extractEnvelopes (run);
}

bool
pcl::GraspEnvelopePipeline::checkParameters ()
{
  const Parameters& P = parameters_;
  std::string error;
  if (!(P.resolution > 0.f) || !(P.object_voxel_size > 0.f))
    return fail (Step::CHECK_PARAMETERS, "the resolution and the object voxel size must be positive");
  if (!P.gripper.isValid (&error))
    return fail (Step::CHECK_PARAMETERS, "invalid gripper: " + error);
  if (P.max_envelopes == 0)
    return fail (Step::CHECK_PARAMETERS, "the number of envelopes must be at least 1");
  if (!(std::isfinite (P.contact_inset) && P.contact_inset >= 0.f))
    return fail (Step::CHECK_PARAMETERS, "the contact inset must be finite and non-negative (got "
                                           + std::to_string (P.contact_inset) + ")");
  const float finger_limit = P.gripper.maxContactInset ();
  if (P.contact_inset >= finger_limit)
    return fail (Step::CHECK_PARAMETERS,
                 "the contact inset (" + std::to_string (P.contact_inset)
                   + " m) must be below half the gripper's smallest finger dimension ("
                   + std::to_string (finger_limit) + " m)");
  return true;
}

bool
pcl::GraspEnvelopePipeline::openSource (Run& run)
{
  const auto start = Clock::now ();
  if (!run.source.open ())
    return fail (Step::OPEN_SOURCE, run.source.getLastError ());
  run.stage ("open source", start);
  run.result.labelled = parameters_.use_instance_labels && run.source.hasInstanceLabels ();
  run.result.has_poses = run.source.hasPoses ();
  if (!run.result.has_poses)
    PCL_WARN (
      "[pcl::GraspEnvelopePipeline::compute] %s has no camera poses: taking the camera as static (map "
      "frame = camera frame)\n",
      run.source.describe ().c_str ());
  return true;
}

bool
pcl::GraspEnvelopePipeline::fuse (Run& run)
{
  const Parameters& P = parameters_;
  GraspEnvelopePipelineResult& result = run.result;
  SparseTSDFVolumeParameters background;
  background.voxel_size = P.resolution;
  background.truncation_distance = 4.f * P.resolution;
  background.max_depth = P.max_depth;
  try
  {
    if (result.labelled)
    {
      MultiTSDFMapParameters map;
      map.background = background;
      map.instance = background;
      map.instance.voxel_size = P.object_voxel_size;
      map.instance.truncation_distance = 4.f * P.object_voxel_size;
      map.label_mode = InstanceLabelMode::CONSISTENT_IDS;
      run.model = std::make_shared<LabelledSceneModel> (map);
    }
    else
      run.model = std::make_shared<UnlabelledSceneModel> (background);
  }
  catch (const pcl::PCLException& e)
  {
    return fail (Step::FUSE, std::string ("invalid map settings: ") + e.detailedMessage ());
  }

  // Tracking against the model (the semantic map: background and instances together).
  std::unique_ptr<TSDFTracker> tracker;
  result.tracked = P.track_with_poses || P.refine_poses || (P.track_camera && !result.has_poses);
  if (result.tracked)
  {
    TSDFTrackerParameters tp = P.tracker;
    tp.max_depth = P.max_depth;
    try
    {
      tracker.reset (new TSDFTracker (tp));
    }
    catch (const pcl::PCLException& e)
    {
      return fail (Step::FUSE, std::string ("invalid tracker settings: ") + e.detailedMessage ());
    }
    if (const auto* labelled = dynamic_cast<const LabelledSceneModel*> (run.model.get ()))
      tracker->setInputMap (labelled->getMapPointer ());
    else
      tracker->setInputVolume (static_cast<const UnlabelledSceneModel&> (*run.model).getVolumePointer ());
  }
  double read_ms = 0.0, fuse_ms = 0.0, track_ms = 0.0;
  bool tracking_started = false;
  std::size_t fused = 0, skipped = 0;
  SensorFrame frame;
  std::string first_skip;
  std::vector<SensorFrame> pending; // with align_views: every frame, fused after the alignment
  const auto integrate = [&] (const SensorFrame& f)
  {
    Eigen::Isometry3f pose
      = run.correction (f.camera)
        * (f.has_pose && (!tracker || P.refine_poses) ? f.camera_to_map : Eigen::Isometry3f::Identity ());
    if (tracker && !tracking_started && f.has_pose && !P.refine_poses)
      // The first pose places the map: later ones are tracked.
      tracker->setInitialPose (run.correction (f.camera) * f.camera_to_map);
    tracking_started = true;
    if (tracker)
    {
      const auto track_start = Clock::now ();
      ProjectiveFrame depth;
      ProjectiveFrame::fromOrganizedCloud (*f.cloud, depth, ProjectiveFrame::DEPTH_ONLY);
      depth.intrinsics = f.intrinsics;
      TSDFTrackingResult r;
      const bool ok = P.refine_poses ? tracker->track (depth, pose, r) : tracker->track (depth, r);
      track_ms += millisecondsSince (track_start);
      if (!ok)
      {
        result.lost_frames.push_back (r);
        return;
      }
      pose = r.camera_to_map;
    }
    const auto fuse_start = Clock::now ();
    const bool ok = run.model->integrate (f.cloud, f.intrinsics, pose);
    fuse_ms += millisecondsSince (fuse_start);
    if (ok)
    {
      ++fused;
      run.views.push_back ({pose, f.intrinsics});
      if (P.occupancy_model == OccupancyModel::DEPTH_VIEWS)
        run.depth_views.offer (f, pose, result.labelled);
      result.camera_poses.push_back (pose);
      result.camera_timestamps.push_back (f.timestamp);
    }
    else
    {
      ++skipped;
      if (first_skip.empty ())
        first_skip = f.source_path + ": " + run.model->getLastError ();
    }
  };
  for (;;)
  {
    const auto read_start = Clock::now ();
    if (!run.source.next (frame))
    {
      if (!run.source.getLastError ().empty ())
        return fail (Step::FUSE, run.source.getLastError ());
      break;
    }
    read_ms += millisecondsSince (read_start);
    ++result.num_frames;
    if (frame.camera >= 0 && !std::binary_search (run.cameras.begin (), run.cameras.end (), frame.camera))
      run.cameras.insert (std::upper_bound (run.cameras.begin (), run.cameras.end (), frame.camera),
                          frame.camera);
    if (P.align_views)
    {
      pending.push_back (frame);
      frame = SensorFrame ();
    }
    else
      integrate (frame);
    if (progress_)
      progress_ (result.num_frames, run.source.size ());
    if (grasp_envelope::cancelRequested (cancel_))
      return fail (Step::FUSE, std::string (grasp_envelope::kCancelledMessage) + " after "
                                 + std::to_string (result.num_frames) + " frames");
  }
  if (P.align_views && !pending.empty ())
  {
    if (!alignViews (run, pending))
      return false;
    for (const auto& f : pending)
      integrate (f);
  }
  result.stages.push_back ({"read frames", read_ms});
  if (tracker)
    result.stages.push_back ({"track", track_ms});
  result.stages.push_back ({"fuse", fuse_ms});
  if (result.num_frames == 0)
    return fail (Step::FUSE, "no frames: " + run.source.describe () + " delivered none");
  if (first_skip.empty () && !result.lost_frames.empty ())
    first_skip = "frame " + std::to_string (result.lost_frames.front ().frame)
                 + " lost by tracking: " + result.lost_frames.front ().reason;
  if (fused == 0)
    return fail (Step::FUSE, "none of the " + std::to_string (result.num_frames) + " frames of "
                               + run.source.describe () + " could be fused (e.g. " + first_skip + ")");
  if (!result.lost_frames.empty ())
    PCL_WARN ("[pcl::GraspEnvelopePipeline::compute] tracking lost %zu of %zu frames (not fused)\n",
              result.lost_frames.size (), result.num_frames);
  if (skipped > 0)
    PCL_WARN ("[pcl::GraspEnvelopePipeline::compute] %zu of %zu frames could not be fused (first: %s)\n",
              skipped, result.num_frames, first_skip.c_str ());
  return P.background_source ? addBackground (run) : true;
}

bool
pcl::GraspEnvelopePipeline::alignViews (Run& run, std::vector<SensorFrame>& frames)
{
  const auto start = Clock::now ();
  GraspEnvelopePipelineResult& result = run.result;
  // One view per camera (its first frame); frames without a camera number are views of their own.
  ViewAlignment alignment;
  alignment.setParameters (parameters_.view_alignment);
  std::vector<int> view_cameras;
  std::vector<SensorFrame*> views;
  for (auto& f : frames)
    if (f.camera < 0
        || std::find (view_cameras.begin (), view_cameras.end (), f.camera) == view_cameras.end ())
    {
      view_cameras.push_back (f.camera);
      views.push_back (&f);
    }
  if (views.size () < 2)
  {
    PCL_WARN ("[pcl::GraspEnvelopePipeline::compute] one view only: nothing to align\n");
    return true;
  }
  if (std::count (view_cameras.begin (), view_cameras.end (), -1) > 0
      && std::count (view_cameras.begin (), view_cameras.end (), -1)
           != static_cast<long> (view_cameras.size ()))
    return fail (Step::ALIGN_VIEWS, "the frames mix camera-rig frames and frames of no camera; views can be "
                                    "aligned per camera or per frame, not both");
  for (const auto* f : views)
    alignment.addView (f->cloud, f->has_pose ? f->camera_to_map : Eigen::Isometry3f::Identity ());
  result.view_cameras = view_cameras;
  const bool ok = alignment.compute (result.view_alignment);
  run.stage ("align views", start);
  if (!ok)
    return fail (Step::ALIGN_VIEWS, alignment.getLastError ());
  result.views_aligned = true;
  if (view_cameras.front () >= 0)
    for (std::size_t v = 0; v < view_cameras.size (); ++v)
      run.corrections.emplace_back (view_cameras[v], result.view_alignment.views[v].correction);
  else
    // Frames of no camera: each frame is its own view and takes its correction itself.
    for (std::size_t v = 0; v < views.size (); ++v)
    {
      views[v]->camera_to_map
        = result.view_alignment.views[v].correction
          * (views[v]->has_pose ? views[v]->camera_to_map : Eigen::Isometry3f::Identity ());
      views[v]->has_pose = true;
    }
  return true;
}

bool
pcl::GraspEnvelopePipeline::addBackground (Run& run)
{
  FrameSource& background = *parameters_.background_source;
  auto model = std::dynamic_pointer_cast<UnlabelledSceneModel> (run.model);
  if (!model)
  {
    PCL_WARN ("[pcl::GraspEnvelopePipeline::compute] the empty-scene frames of %s are not used: the "
              "objects are the instances of the labelled frames\n",
              background.describe ().c_str ());
    return true;
  }
  const auto start = Clock::now ();
  if (!background.open ())
    return fail (Step::FUSE, "empty-scene frames: " + background.getLastError ());
  SensorFrame frame;
  const auto add = [&] (const SensorFrame& f)
  {
    const Eigen::Isometry3f pose
      = run.correction (f.camera) * (f.has_pose ? f.camera_to_map : Eigen::Isometry3f::Identity ());
    if (model->addBackgroundFrame (f.cloud, f.intrinsics, pose))
      return true;
    return fail (Step::FUSE, "empty-scene frame " + f.source_path + ": " + model->getLastError ());
  };
  // A camera rig keeps each camera's empty scene beside its frames (background-N): those, when
  // every fused camera has one; otherwise the source's frames are the empty scenes.
  bool rig = !run.cameras.empty ();
  for (const int c : run.cameras)
    rig = rig && background.hasBackground (c);
  if (rig)
  {
    for (const int c : run.cameras)
    {
      if (!background.readBackground (c, frame))
        return fail (Step::FUSE, "empty-scene frames: " + background.getLastError ());
      if (!add (frame))
        return false;
    }
  }
  else
  {
    while (background.next (frame))
      if (!add (frame))
        return false;
    if (!background.getLastError ().empty ())
      return fail (Step::FUSE, "empty-scene frames: " + background.getLastError ());
  }
  if (model->numBackgroundFrames () == 0)
    return fail (Step::FUSE, "no empty-scene frames: " + background.describe () + " delivered none");
  run.stage ("background", start);
  return true;
}

bool
pcl::GraspEnvelopePipeline::mesh (Run& run)
{
  const auto start = Clock::now ();
  run.result.mesh.reset (new pcl::PolygonMesh);
  run.model->getColoredMesh (*run.result.mesh);
  run.stage ("mesh", start);
  return true;
}

bool
pcl::GraspEnvelopePipeline::findObjects (Run& run)
{
  const auto start = Clock::now ();
  GraspEnvelopePipelineResult& result = run.result;
  result.up = parameters_.up.normalized ();
  // Without poses the map frame is the first camera's: its up is the support's normal.
  run.model->setUpVector (result.has_poses ? result.up : Eigen::Vector3f::Zero ());
  SceneObjects found;
  if (!run.model->findObjects (found))
    return fail (Step::FIND_OBJECTS, run.model->getLastError ());
  if (!result.has_poses && found.has_support)
    result.up = found.support_normal;
  if (found.has_support)
    run.support_plane = found.support_plane;
  result.objects = std::move (found.objects);
  // The clusters are known only now: color the mesh by them.
  if (!run.model->isLabelled () && !result.objects.empty ())
    run.model->getColoredMesh (*result.mesh);
  if (result.objects.empty ())
    return fail (Step::FIND_OBJECTS, "no objects found in the fused map of " + run.source.describe () + " ("
                                       + found.reason + ")");
  run.stage ("objects", start);
  return true;
}

bool
pcl::GraspEnvelopePipeline::chooseTarget (Run& run)
{
  const auto start = Clock::now ();
  const Parameters& P = parameters_;
  const GraspEnvelopePipelineResult& result = run.result;
  const PipelineObject* target = nullptr;
  switch (P.target_selection)
  {
  case TargetSelection::LABEL:
    if (!run.model->isLabelled ())
      return fail (
        Step::CHOOSE_TARGET,
        "a target label needs a source with instance labels; " + run.source.describe ()
          + (run.source.hasInstanceLabels () ? " has them, but they are set to be ignored" : " has none")
          + " (its objects are clusters " + objectIdList (result.objects)
          + "; choose one by a point near it)");
    target = result.object (P.target_label);
    if (!target)
      return fail (Step::CHOOSE_TARGET, "target label " + std::to_string (P.target_label)
                                          + " not found; the map's objects are "
                                          + objectIdList (result.objects));
    break;
  case TargetSelection::NEAR_POINT:
  {
    float best = std::numeric_limits<float>::infinity ();
    for (const auto& o : result.objects)
      for (const auto& p : *o.surface)
      {
        const float d = (p.getVector3fMap () - P.target_point).norm ();
        if (d < best)
        {
          best = d;
          target = &o;
        }
      }
    // A point inside the object's bounds (its centre, say) names it too.
    if (!target || (best > P.target_search_radius && !target->bounds.contains (P.target_point)))
    {
      std::ostringstream s;
      s << "no object near (" << P.target_point.x () << ", " << P.target_point.y () << ", "
        << P.target_point.z () << "): the nearest object surface is " << best << " m away (search radius "
        << P.target_search_radius << " m)";
      return fail (Step::CHOOSE_TARGET, s.str ());
    }
    break;
  }
  case TargetSelection::SCENE_CENTRE:
  default:
  {
    const int i = objectNearestViewingAxes (result.objects, result.camera_poses);
    target = &result.objects[static_cast<std::size_t> (i)];
    break;
  }
  }
  run.target = target;
  run.result.target_id = target->id;
  run.stage ("target", start);
  return true;
}

bool
pcl::GraspEnvelopePipeline::fitPrimitive (Run& run)
{
  const auto start = Clock::now ();
  GraspEnvelopePipelineResult& result = run.result;
  TargetPrimitiveFitting<pcl::PointXYZ> fitting;
  fitting.setInputCloud (run.target->surface);
  fitting.setUpVector (result.up);
  // Objects stand on the support or lie on it: the axis along up or along the object.
  fitting.setAxisSource (TargetPrimitiveFitting<pcl::PointXYZ>::AxisSource::AUTOMATIC);
  fitting.setDistanceThreshold (std::max (0.005f, 0.5f * parameters_.object_voxel_size));
  Eigen::Vector4f below = Eigen::Vector4f::Zero ();
  if (run.support_plane.head<3> ().norm () > 0.f)
    fitting.setSupportPlane (run.support_plane);
  else if (run.model->findSupportBelow (*run.target, result.up, below))
  {
    fitting.setSupportPlane (below); // the labelled map: the background under the target
    run.support_plane = below;
  }
  if (!fitting.compute (result.target))
    return fail (Step::FIT_PRIMITIVE, "cannot fit a primitive to object " + std::to_string (run.target->id)
                                        + ": " + fitting.getLastError ());
  const PrimitiveShape shape
    = result.target.shape == PrimitiveShape::SPHERE ? PrimitiveShape::SPHERE : PrimitiveShape::CYLINDER;
  result.primitive = parameters_.fit_sample_grid ? fitSampleGrid (shape, result.target.radius,
                                                                  result.target.height, parameters_.gripper)
                                                 : GraspEnvelopePrimitive (shape);
  result.primitive.setPose (result.target.pose);
  run.stage ("fit primitive", start);
  return true;
}

bool
pcl::GraspEnvelopePipeline::obtainCollisionMap (Run& run)
{
  const auto start = Clock::now ();
  CollisionMapCache cache (parameters_.cache_directory);
  CollisionMapCache::Entry entry;
  if (!cache.obtain (parameters_.gripper, run.result.primitive, parameters_.resolution, entry))
    return fail (Step::OBTAIN_COLLISION_MAP, cache.getLastError ());
  run.collision_map = entry.map;
  run.result.collision_map_origin = entry.describe ();
  run.stage ("collision map", start);
  return true;
}

// The scene as the collision pass reads it: the depth views with the sensor model, or the fused
// maps' cells; then the target's solid. Occupied cells inside the fitted solid are the target's
// own (its rim, handle or a noisy border that the segment's points missed), not obstacles on
// it; the support under it stays an obstacle. Unknown cells inside it that the views saw behind
// the target's surface are its hidden side (the estimation asks for that shadow).
bool
pcl::GraspEnvelopePipeline::sceneOccupancy (Run& run, OccupancySource::ConstPtr& occupancy,
                                            OccupancySource::ConstPtr& map_occupancy)
{
  const Parameters& P = parameters_;
  GraspEnvelopePipelineResult& result = run.result;
  const bool from_views
    = P.occupancy_model == OccupancyModel::DEPTH_VIEWS && !run.depth_views.views ().empty ();
  if (from_views)
  {
    DepthViewOccupancyParameters vp;
    vp.noise = P.sensor_noise;
    vp.max_depth = P.max_depth;
    const grasp_envelope::detail::DepthViewScene scene{
      run.depth_views.views (), result.objects,    *run.target,
      result.mesh.get (),       run.support_plane, &result.target};
    DepthViewOccupancySource::Ptr views;
    std::string error;
    if (!grasp_envelope::detail::makeDepthViewOccupancy (
          scene, vp, grasp_envelope::detail::reachRegion (*run.collision_map, result.primitive.getPose ()),
          P.resolution, grasp_envelope::detail::subCellSubdivision (P.resolution), views, error))
      return fail (Step::EXTRACT_ENVELOPES, "the depth views' occupancy failed: " + error);
    result.depth_views = run.depth_views.views ().size ();
    result.depth_view_statistics = views->getStatistics ();
    occupancy = views;
  }
  OccupancySource::ConstPtr map;
  if (!run.model->getOccupancySource (*run.target, map))
    return fail (Step::EXTRACT_ENVELOPES, run.model->getLastError ());
  const auto mark = [&] (const OccupancySource::ConstPtr& base, bool with_views)
  {
    auto marking = std::make_shared<TargetMarkingOccupancySource> (base);
    marking->setTargetSolid (result.target.shape, result.target.pose, result.target.radius,
                             result.target.height, 0.5f * P.resolution, result.up, P.resolution);
    if (with_views)
      marking->setObservingViews (run.views);
    return marking;
  };
  map_occupancy = mark (map, true);
  // The depth views know each pixel's label: their own shadow is exact.
  occupancy = from_views ? OccupancySource::ConstPtr (mark (occupancy, false)) : map_occupancy;
  return true;
}

bool
pcl::GraspEnvelopePipeline::extractEnvelopes (Run& run)
{
  const auto start = Clock::now ();
  const Parameters& P = parameters_;
  GraspEnvelopePipelineResult& result = run.result;
  OccupancySource::ConstPtr occupancy, map_occupancy;
  if (!sceneOccupancy (run, occupancy, map_occupancy))
    return false;
  GraspEnvelopeEstimation<pcl::PointXYZ> estimation;
  estimation.setOccupancySource (occupancy);
  estimation.setPrimitive (result.primitive);
  estimation.setCollisionMap (run.collision_map);
  estimation.setGripper (P.gripper);
  estimation.setMaxEnvelopes (P.max_envelopes);
  estimation.setUnknownPolicy (P.palm_unknown_occupied, P.fingers_unknown_occupied);
  if (!estimation.setContactInset (P.contact_inset))
    return fail (Step::EXTRACT_ENVELOPES, estimation.getLastError ());
  // The fitted solid stands for the target's hidden side where the source can tell its shadow.
  estimation.setTargetShape (result.target.shape, result.target.pose, result.target.radius,
                             result.target.height);
  if (!estimation.compute (result.envelopes))
    return fail (Step::EXTRACT_ENVELOPES, "grasp envelope estimation failed: " + estimation.getLastError ());
  result.valid_samples = estimation.getValidCount ();
  result.sample_states = estimation.getSampleStates ();
  result.occupancy_ms = estimation.getTiming ().cells_ms;
  result.collision_ms = estimation.getTiming ().collision_ms;
  result.cells_in_reach = estimation.getTiming ().pass.cells_in_reach;
  result.target_cells = estimation.getTiming ().pass.target_cells;
  result.box_search_ms = estimation.getTiming ().box_search_ms;
  if (result.envelopes.size () < P.max_envelopes)
    result.reason = estimation.getNoEnvelopeReason ();
  result.diagnosis = estimation.getDiagnosis ();
  run.stage ("envelopes", start);
  if (P.propose_next_view && result.envelopes.size () < P.max_envelopes
      && !result.diagnosis.blocking_unknown_centres.empty ())
    proposeNextView (map_occupancy, result); // the fused map covers the whole scene the planner walks
  return true;
}

void
pcl::GraspEnvelopePipeline::proposeNextView (const OccupancySource::ConstPtr& occupancy,
                                             GraspEnvelopePipelineResult& result) const
{
  const auto start = Clock::now ();
  const Parameters& P = parameters_;
  NextBestViewPlanner planner;
  planner.setOccupancySource (occupancy);
  planner.setResolution (P.resolution);
  planner.setBlockingCells (result.diagnosis.blocking_unknown_centres);
  planner.setTargetCenter (result.target.center ());
  planner.setSensorRange (P.next_view_min_range, P.next_view_max_range);
  planner.setUpVector (result.up);
  std::vector<Eigen::Vector3f> cameras;
  for (const auto& pose : result.camera_poses)
    cameras.push_back (pose.translation ());
  planner.setCurrentCameraPositions (cameras);
  // First a view whose lines of sight cross only observed free space (certain to see the
  // cells); failing that, the usual information-gain model, in which unknown space may be
  // looked through and only occupied cells hide (after one view almost everything between a
  // new viewpoint and the target's far side is unknown).
  planner.setUnknownVisibility (UnknownVisibility::OCCLUDES);
  result.next_view = NextBestViewResult ();
  result.next_view_planned = planner.compute (result.next_view);
  result.next_view_unknown_occludes = true;
  if (result.next_view_planned && !result.next_view.found && result.next_view.sights.occluded_unknown > 0)
  {
    planner.setUnknownVisibility (UnknownVisibility::TRANSPARENT);
    result.next_view = NextBestViewResult ();
    result.next_view_planned = planner.compute (result.next_view);
    result.next_view_unknown_occludes = false;
  }
  if (!result.next_view_planned)
    PCL_WARN ("[pcl::GraspEnvelopePipeline] no next view proposed: %s\n", planner.getLastError ().c_str ());
  result.stages.push_back ({"next view", millisecondsSince (start)});
}
