// pcl_ge_simulate: renders a simulated warehouse scene (shelf or table with the paper's objects)
// as Xtion-like organized clouds, and writes frames, poses and ground truth.
#include <pcl_grasp_envelope/common/atomic_file.h>
#include <pcl_grasp_envelope/simulation/scene_simulator.h>

#include <pcl/console/print.h>

#include <boost/program_options.hpp>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <unistd.h>

#include "common/program_options.h"

namespace po = boost::program_options;

int
main (int argc, char** argv)
{
  std::string scene_kind = "shelf", cameras = "robot", out_dir, target_kind = "bottle";
  std::uint64_t seed = 1;
  int objects = 5, frames = 30;
  po::options_description opts (
    "pcl_ge_simulate -o DIR [options]: simulated shelf/table scene seen by an Xtion-like sensor.\n"
    "Writes DIR/frame-NNNNNN.pcd (organized PointXYZRGBL, label = instance id), DIR/poses.txt (TUM,\n"
    "camera-to-map), DIR/scene_mesh.ply, DIR/object-<id>.ply and DIR/ground_truth.json.\nOptions");
  opts.add_options () ("help,h", "this help") ("output,o", po::value (&out_dir),
                                               "output directory (created if needed)") (
    "scene", po::value (&scene_kind)->default_value (scene_kind), "scene kind: shelf | table") (
    "seed", po::value (&seed)->default_value (seed), "random seed of layout, camera shake and noise") (
    "objects", po::value (&objects)->default_value (objects), "number of objects incl. the target (1-12)") (
    "target-kind", po::value (&target_kind)->default_value (target_kind),
    "kind of the target: bottle | mug | box | ball | plush_toy | brick_stack | pig_toy") (
    "cameras", po::value (&cameras)->default_value (cameras),
    "robot (three observation poses) | handheld (an arc of --frames frames)") (
    "frames", po::value (&frames)->default_value (frames),
    "number of hand-held frames") ("no-noise", "render clean depth (range limits only)") (
    "depth-png", "also write DIR/depth/frame-NNNNNN.depth.png (mm) + .pose.txt (7-Scenes layout)") (
    "quiet,q", "print nothing but errors");
  po::variables_map vm;
  if (!pcl::grasp_envelope::apps::parseCommandLine ("pcl_ge_simulate", argc, argv, opts, vm))
    return pcl::grasp_envelope::apps::kUsageError;
  if (vm.count ("help"))
  {
    std::cout << opts << "\n";
    return 0;
  }
  if (out_dir.empty ())
  {
    std::cerr << "pcl_ge_simulate: an output directory is required (-o DIR)\n";
    return 2;
  }
  pcl::grasp_envelope::apps::OptionChecks check ("pcl_ge_simulate");
  check.integerRange ("objects", objects, 1, pcl::SceneSimulator::kMaxObjects);
  check.integerAtLeast ("frames", frames, 1);
  if (!check.ok ())
    return check.fail ();
  pcl::SceneSimulator sim;
  if (scene_kind == "shelf")
    sim.setSceneKind (pcl::SimulatedSceneKind::SHELF);
  else if (scene_kind == "table")
    sim.setSceneKind (pcl::SimulatedSceneKind::TABLE);
  else
  {
    std::cerr << "pcl_ge_simulate: unknown scene kind '" << scene_kind << "' (shelf or table)\n";
    return 2;
  }
  if (cameras == "robot")
    sim.setCameraMode (pcl::SimulatedCameraMode::ROBOT);
  else if (cameras == "handheld")
    sim.setCameraMode (pcl::SimulatedCameraMode::HANDHELD);
  else
  {
    std::cerr << "pcl_ge_simulate: unknown camera mode '" << cameras << "' (robot or handheld)\n";
    return 2;
  }
  pcl::SimulatedObjectKind kind;
  if (!pcl::objectKindFromString (target_kind, kind))
  {
    std::cerr << "pcl_ge_simulate: unknown target kind '" << target_kind << "'\n";
    return 2;
  }
  sim.setTargetKind (kind);
  sim.setSeed (seed);
  sim.setNumObjects (objects);
  sim.setNumFrames (frames);
  sim.setNoise (!vm.count ("no-noise"));
  const bool quiet = vm.count ("quiet") > 0;

  // The library reports through PCL_ERROR; print the reason once, here.
  pcl::console::setVerbosityLevel (pcl::console::L_ALWAYS);
  const auto t0 = std::chrono::steady_clock::now ();
  pcl::SimulatedScene scene;
  if (!sim.compute (scene))
  {
    std::cerr << "pcl_ge_simulate: " << sim.getLastError () << "\n";
    return 1;
  }
  const auto t1 = std::chrono::steady_clock::now ();
  // Written into a scratch folder inside DIR, then moved into DIR as one set: a failed write
  // (full disk) leaves DIR as it was.
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories (out_dir, ec);
  if (ec || !fs::is_directory (out_dir))
  {
    std::cerr << "pcl_ge_simulate: cannot create the output directory " << out_dir
              << (ec ? ": " + ec.message () : "") << "\n";
    return 1;
  }
  const fs::path scratch = fs::path (out_dir) / (".pcl_ge_simulate.tmp" + std::to_string (::getpid ()));
  struct ScratchRemover
  {
    fs::path dir;
    ~ScratchRemover ()
    {
      std::error_code e;
      fs::remove_all (dir, e);
    }
  } remover{scratch};
  pcl::SimulatedSceneWriter writer;
  writer.setWriteDepthImages (vm.count ("depth-png") > 0);
  bool written = false;
  std::string write_error;
  try
  {
    written = writer.write (scene, scratch.string ());
    write_error = writer.getLastError ();
  }
  catch (const std::exception& e)
  {
    write_error = e.what ();
  }
  pcl::grasp_envelope::AtomicOutputSet outputs;
  if (written)
    for (auto it = fs::recursive_directory_iterator (scratch, ec);
         !ec && it != fs::recursive_directory_iterator (); it.increment (ec))
    {
      const fs::path target = fs::path (out_dir) / fs::relative (it->path (), scratch);
      if (it->is_directory ())
        fs::create_directories (target, ec);
      else
        outputs.adopt (target.string (), it->path ().string ());
    }
  if (!written || ec || !outputs.commit (&write_error))
  {
    std::cerr << "pcl_ge_simulate: writing the scene to " << out_dir
              << " failed: " << (ec ? ec.message () : write_error) << "; " << out_dir << " is as it was\n";
    return 1;
  }
  const auto t2 = std::chrono::steady_clock::now ();
  if (quiet)
    return 0;
  std::cout << scene_kind << " scene, seed " << seed << ", " << scene.objects.size () << " objects, "
            << scene.frames.size () << " frames (" << cameras << ")\n";
  std::cout << std::left << std::setw (4) << "id" << std::setw (13) << "kind" << std::setw (28)
            << "centre (m)" << std::setw (10) << "primitive"
            << "size (m)\n";
  for (const auto& o : scene.objects)
  {
    std::ostringstream c, s;
    c << std::fixed << std::setprecision (3) << o.primitive.center.x () << " " << o.primitive.center.y ()
      << " " << o.primitive.center.z ();
    s << std::fixed << std::setprecision (3) << "r " << o.primitive.radius;
    if (o.primitive.type == pcl::PrimitiveShape::CYLINDER)
      s << " h " << o.primitive.height;
    std::cout << std::setw (4) << o.id << std::setw (13) << pcl::simulatedObjectKindName (o.kind)
              << std::setw (28) << c.str () << std::setw (10)
              << (o.primitive.type == pcl::PrimitiveShape::CYLINDER ? "cylinder" : "sphere") << s.str ()
              << (o.id == scene.target_id ? "   <- target" : "") << "\n";
  }
  std::size_t valid = 0, total = 0;
  for (const auto& f : scene.frames)
    for (const auto& p : *f.cloud)
    {
      ++total;
      valid += std::isfinite (p.z) ? 1 : 0;
    }
  std::cout << std::fixed << std::setprecision (1) << "valid pixels "
            << 100.0 * valid / std::max<std::size_t> (total, 1) << "%, render "
            << std::chrono::duration<double, std::milli> (t1 - t0).count () << " ms, write "
            << std::chrono::duration<double, std::milli> (t2 - t1).count () << " ms -> " << out_dir << "\n";
  return 0;
}
