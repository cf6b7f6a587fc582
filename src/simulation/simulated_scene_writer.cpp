#include <pcl_grasp_envelope/common/error.h>
#include <pcl_grasp_envelope/common/pose_utils.h>
#include <pcl_grasp_envelope/io/depth_image.h>
#include <pcl_grasp_envelope/io/pose_io.h>
#include <pcl_grasp_envelope/simulation/simulated_scene_writer.h>

#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

namespace fs = std::filesystem;

bool
pcl::SimulatedSceneWriter::fail (const std::string& message)
{
  return grasp_envelope::reportError ("pcl::SimulatedSceneWriter::write", message, &last_error_);
}

bool
pcl::SimulatedSceneWriter::keepError (const std::string& message)
{
  // Found and logged by the file writer that failed.
  last_error_ = message;
  return false;
}

bool
pcl::SimulatedSceneWriter::write (const SimulatedScene& scene, const std::string& directory)
{
  last_error_.clear ();
  std::error_code ec;
  fs::create_directories (directory, ec);
  if (ec || !fs::is_directory (directory))
    return fail ("cannot create the output directory " + directory + (ec ? ": " + ec.message () : ""));
  if (depth_images_)
  {
    fs::create_directories (fs::path (directory) / "depth", ec);
    if (ec)
      return fail ("cannot create " + (fs::path (directory) / "depth").string () + ": " + ec.message ());
  }
  std::vector<std::string> files;
  std::vector<StampedPose> poses;
  std::string reason;
  for (std::size_t i = 0; i < scene.frames.size (); ++i)
  {
    char stem[32];
    std::snprintf (stem, sizeof (stem), "frame-%06zu", i);
    const std::string name = std::string (stem) + ".pcd";
    const std::string path = (fs::path (directory) / name).string ();
    if (pcl::io::savePCDFileBinaryCompressed (path, *scene.frames[i].cloud) != 0)
      return fail ("cannot write " + path);
    files.push_back (name);
    poses.push_back ({scene.frames[i].timestamp, scene.frames[i].camera_to_map});
    if (depth_images_)
    {
      const fs::path base = fs::path (directory) / "depth" / stem;
      RawDepthImage image;
      if (!cloudToDepthImage (*scene.frames[i].cloud, 1000.f, image, &reason)
          || !writeDepthPNG (base.string () + ".depth.png", image, &reason)
          || !writePoseMatrixFile (base.string () + ".pose.txt", scene.frames[i].camera_to_map, &reason))
        return keepError (reason);
    }
  }
  if (!writeTUMPoses ((fs::path (directory) / "poses.txt").string (), poses, &reason))
    return keepError (reason);
  const std::string mesh_path = (fs::path (directory) / "scene_mesh.ply").string ();
  if (pcl::io::savePLYFileBinary (mesh_path, scene.toPolygonMesh ()) != 0)
    return fail ("cannot write " + mesh_path);
  for (const auto& o : scene.objects)
  {
    const std::string path = (fs::path (directory) / ("object-" + std::to_string (o.id) + ".ply")).string ();
    if (pcl::io::savePLYFileBinary (path, pcl::toPolygonMesh ({&o.mesh}, {o.color})) != 0)
      return fail ("cannot write " + path);
  }
  const std::string json_path = (fs::path (directory) / "ground_truth.json").string ();
  std::ofstream out (json_path);
  if (!out)
    return fail ("cannot write " + json_path);
  out << groundTruthJSON (scene, files) << "\n";
  out.close ();
  if (!out)
    return fail ("write error on " + json_path);
  return true;
}

std::string
pcl::SimulatedSceneWriter::groundTruthJSON (const SimulatedScene& scene,
                                            const std::vector<std::string>& frame_files)
{
  using nlohmann::json;
  // Micrometre / micro-radian precision is plenty and keeps the file readable.
  auto num
    = [] (float x) { return std::round (static_cast<double> (x) * 1e6) / 1e6 + 0.0; }; // + 0.0: no "-0"
  auto vec = [num] (const Eigen::Vector3f& v) {
    return json::array ({num (v.x ()), num (v.y ()), num (v.z ())});
  };
  auto pose = [num] (const Eigen::Isometry3f& p)
  {
    json a = json::array ();
    for (float x : pcl::poseToVector (p))
      a.push_back (num (x));
    return a;
  };
  const CameraIntrinsics& intrinsics = scene.intrinsics;
  const DepthNoiseModel& noise_model = scene.noise_model;
  json j;
  j["format"] = "pcl_grasp_envelope/simulated_scene/1";
  j["frame"] = "map";
  j["scene"] = scene.kind == SimulatedSceneKind::SHELF ? "shelf" : "table";
  j["seed"] = scene.seed;
  j["target_id"] = scene.target_id;
  j["support"] = {{"height", scene.support_height},
                  {"min", {scene.support_min.x (), scene.support_min.y ()}},
                  {"max", {scene.support_max.x (), scene.support_max.y ()}}};
  j["intrinsics"] = {{"fx", intrinsics.fx}, {"fy", intrinsics.fy},       {"cx", intrinsics.cx},
                     {"cy", intrinsics.cy}, {"width", intrinsics.width}, {"height", intrinsics.height}};
  j["noise"] = {{"enabled", scene.noise},
                {"model", "Nguyen2012 axial + disparity quantization + edge/grazing dropouts"},
                {"min_range", noise_model.min_range},
                {"max_range", noise_model.max_range},
                {"baseline", noise_model.baseline},
                {"subpixel_steps", noise_model.subpixel_steps},
                {"edge_dropout", noise_model.edge_dropout},
                {"random_dropout", noise_model.random_dropout}};
  json objs = json::array ();
  for (const auto& o : scene.objects)
  {
    json prim;
    prim["type"] = o.primitive.type == PrimitiveShape::CYLINDER ? "cylinder" : "sphere";
    prim["center"] = vec (o.primitive.center);
    prim["radius"] = num (o.primitive.radius);
    if (o.primitive.type == PrimitiveShape::CYLINDER)
    {
      prim["axis"] = vec (o.primitive.axis);
      prim["height"] = num (o.primitive.height);
    }
    objs.push_back ({{"id", o.id},
                     {"kind", simulatedObjectKindName (o.kind)},
                     {"pose", pose (o.pose)},
                     {"size", vec (o.size)},
                     {"footprint_radius", num (o.footprint_radius)},
                     {"color", {o.color[0], o.color[1], o.color[2]}},
                     {"primitive", prim},
                     {"mesh", "object-" + std::to_string (o.id) + ".ply"},
                     {"num_triangles", o.mesh.triangles.size ()}});
  }
  j["objects"] = objs;
  json frames_json = json::array ();
  for (std::size_t i = 0; i < scene.frames.size (); ++i)
  {
    json f = {{"index", i},
              {"timestamp", scene.frames[i].timestamp},
              {"camera_to_map", pose (scene.frames[i].camera_to_map)}};
    if (i < frame_files.size ())
      f["file"] = frame_files[i];
    frames_json.push_back (f);
  }
  j["frames"] = frames_json;
  return j.dump (2);
}

bool
pcl::writeSimulatedScene (const SimulatedScene& scene, const std::string& directory, std::string* error)
{
  SimulatedSceneWriter writer;
  if (writer.write (scene, directory))
    return true;
  if (error)
    *error = writer.getLastError ();
  return false;
}
