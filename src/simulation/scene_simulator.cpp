#include <pcl_grasp_envelope/common/error.h>
#include <pcl_grasp_envelope/simulation/scene_simulator.h>
#include <pcl_grasp_envelope/simulation/simulated_object_placement.h>
#include <pcl_grasp_envelope/simulation/simulated_scene_layout.h>
#include <pcl_grasp_envelope/simulation/simulated_scene_renderer.h>

#include <cmath>

bool
pcl::SceneSimulator::fail (const char* where, const std::string& message)
{
  return grasp_envelope::reportError (where, message, &last_error_);
}

bool
pcl::SceneSimulator::keepError (const std::string& message)
{
  // Found and logged by the part that failed (placement, renderer).
  last_error_ = message;
  return false;
}

bool
pcl::SceneSimulator::validate (const char* where)
{
  std::string why;
  if (num_objects_ < 1 || num_objects_ > kMaxObjects)
    return fail (where, "the number of objects must be in [1, " + std::to_string (kMaxObjects) + "], got "
                          + std::to_string (num_objects_));
  if (camera_mode_ == SimulatedCameraMode::HANDHELD && (num_frames_ < 1 || num_frames_ > 10000))
    return fail (where,
                 "the number of hand-held frames must be in [1, 10000], got " + std::to_string (num_frames_));
  if (!intrinsics_.isValid (&why))
    return fail (where, "invalid intrinsics: " + why);
  if (static_cast<std::size_t> (intrinsics_.width) * intrinsics_.height > 16u * 1024u * 1024u)
    return fail (where, "the image size " + std::to_string (intrinsics_.width) + " x "
                          + std::to_string (intrinsics_.height) + " is too large (at most 16 Mpixel)");
  const DepthNoiseModel& m = noise_model_;
  if (!(m.min_range >= 0.f) || !(m.max_range > m.min_range) || !std::isfinite (m.max_range))
    return fail (where, "the noise model's range must satisfy 0 <= min_range < max_range < infinity");
  if (!(m.baseline > 0.f) || m.subpixel_steps < 1)
    return fail (where, "the noise model's baseline and subpixel steps must be positive");
  for (float p : {m.edge_dropout, m.random_dropout})
    if (!(p >= 0.f && p <= 1.f))
      return fail (where, "dropout probabilities must be in [0, 1]");
  return true;
}

bool
pcl::SceneSimulator::layout (const char* where, SimulatedScene& scene)
{
  if (!validate (where))
    return false;
  scene = SimulatedScene ();
  scene.kind = kind_;
  scene.seed = seed_;
  scene.intrinsics = intrinsics_;
  scene.noise = noise_;
  scene.noise_model = noise_model_;
  const SimulatedSceneLayout::ConstPtr furniture = SimulatedSceneLayout::create (kind_);
  furniture->build (scene);
  SimulatedObjectPlacement placement;
  placement.setSeed (seed_);
  placement.setNumObjects (num_objects_);
  placement.setTargetKind (target_kind_);
  if (!placement.place (*furniture, scene))
    return keepError (placement.getLastError ());
  return true;
}

bool
pcl::SceneSimulator::generateLayout (SimulatedScene& scene)
{
  last_error_.clear ();
  return layout ("pcl::SceneSimulator::generateLayout", scene);
}

std::vector<Eigen::Isometry3f>
pcl::SceneSimulator::cameraPoses (const SimulatedScene& scene) const
{
  if (camera_mode_ == SimulatedCameraMode::ROBOT)
    return SimulatedRobotCameraPath ().generate (scene);
  SimulatedHandheldCameraPath path;
  path.setSeed (seed_);
  path.setNumFrames (num_frames_);
  return path.generate (scene);
}

bool
pcl::SceneSimulator::renderFrame (const SimulatedScene& scene, const Eigen::Isometry3f& camera_to_map,
                                  std::size_t frame_index, pcl::PointCloud<pcl::PointXYZRGBL>& cloud)
{
  last_error_.clear ();
  SimulatedSceneRenderer renderer;
  renderer.setInputScene (scene);
  if (!renderer.render (camera_to_map, frame_index, cloud))
    return keepError (renderer.getLastError ());
  return true;
}

bool
pcl::SceneSimulator::compute (SimulatedScene& scene)
{
  last_error_.clear ();
  if (!layout ("pcl::SceneSimulator::compute", scene))
    return false;
  SimulatedSceneRenderer renderer;
  renderer.setInputScene (scene);
  const auto poses = cameraPoses (scene);
  for (std::size_t i = 0; i < poses.size (); ++i)
  {
    SimulatedFrame frame;
    frame.cloud.reset (new pcl::PointCloud<pcl::PointXYZRGBL>);
    frame.camera_to_map = poses[i];
    frame.timestamp = static_cast<double> (i) / 30.0;
    if (!renderer.render (poses[i], i, *frame.cloud))
      return keepError (renderer.getLastError ());
    scene.frames.push_back (std::move (frame));
  }
  return true;
}
