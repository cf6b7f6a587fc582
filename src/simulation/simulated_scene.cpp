#include <pcl_grasp_envelope/simulation/simulated_scene.h>
#include <pcl_grasp_envelope/simulation/simulated_scene_writer.h>

std::string
pcl::simulatedObjectKindName (SimulatedObjectKind kind)
{
  switch (kind)
  {
  case SimulatedObjectKind::BOTTLE:
    return "bottle";
  case SimulatedObjectKind::MUG:
    return "mug";
  case SimulatedObjectKind::BOX:
    return "box";
  case SimulatedObjectKind::BALL:
    return "ball";
  case SimulatedObjectKind::PLUSH_TOY:
    return "plush_toy";
  case SimulatedObjectKind::BRICK_STACK:
    return "brick_stack";
  case SimulatedObjectKind::PIG_TOY:
    return "pig_toy";
  }
  return "unknown";
}

bool
pcl::objectKindFromString (const std::string& name, SimulatedObjectKind& kind)
{
  for (auto k : {SimulatedObjectKind::BOTTLE, SimulatedObjectKind::MUG, SimulatedObjectKind::BOX,
                 SimulatedObjectKind::BALL, SimulatedObjectKind::PLUSH_TOY, SimulatedObjectKind::BRICK_STACK,
                 SimulatedObjectKind::PIG_TOY})
    if (simulatedObjectKindName (k) == name)
    {
      kind = k;
      return true;
    }
  return false;
}

pcl::PolygonMesh
pcl::SimulatedScene::toPolygonMesh () const
{
  std::vector<const IndexedTriangleMesh*> meshes;
  std::vector<std::array<std::uint8_t, 3>> colors;
  for (const auto& b : background)
  {
    meshes.push_back (&b.mesh);
    colors.push_back (b.color);
  }
  for (const auto& o : objects)
  {
    meshes.push_back (&o.mesh);
    colors.push_back (o.color);
  }
  return pcl::toPolygonMesh (meshes, colors);
}

std::string
pcl::SimulatedScene::groundTruthJSON (const std::vector<std::string>& frame_files) const
{
  return SimulatedSceneWriter::groundTruthJSON (*this, frame_files);
}

std::vector<pcl::SensorFrame>
pcl::toFrames (const SimulatedScene& scene)
{
  std::vector<SensorFrame> frames;
  for (std::size_t i = 0; i < scene.frames.size (); ++i)
  {
    SensorFrame f;
    f.cloud = scene.frames[i].cloud;
    f.has_pose = true;
    f.camera_to_map = scene.frames[i].camera_to_map;
    f.intrinsics = scene.intrinsics;
    f.timestamp = scene.frames[i].timestamp;
    f.source_path = "simulator:frame-" + std::to_string (i);
    f.index = f.file_index = i;
    frames.push_back (std::move (f));
  }
  return frames;
}
