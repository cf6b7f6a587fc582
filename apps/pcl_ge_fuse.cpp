// pcl_ge_fuse: fuses a recorded depth sequence (organized PCD files or 16-bit depth PNGs) with
// its camera poses, or with poses tracked against the volume, into a block-sparse TSDF volume,
// and writes the volume and its mesh (and the trajectory).
#include <pcl_grasp_envelope/common/atomic_file.h>
#include <pcl_grasp_envelope/common/memory_budget.h>
#include <pcl_grasp_envelope/io/depth_image.h>
#include <pcl_grasp_envelope/io/frame_sequence.h>
#include <pcl_grasp_envelope/io/pose_io.h>
#include <pcl_grasp_envelope/tsdf/sparse_tsdf_volume.h>
#include <pcl_grasp_envelope/tsdf/surface_distance.h>
#include <pcl_grasp_envelope/tsdf/tsdf_mesher.h>
#include <pcl_grasp_envelope/tsdf/tsdf_tracker.h>

#include <pcl/common/transforms.h>
#include <pcl/console/print.h>
#include <pcl/exceptions.h>

#include <boost/program_options.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <unistd.h>

#include "common/interrupt.h"
#include "common/program_options.h"

namespace po = boost::program_options;

namespace
{

using Clock = std::chrono::steady_clock;

double
msSince (Clock::time_point t0)
{
  return std::chrono::duration<double, std::milli> (Clock::now () - t0).count ();
}

// One line on stderr, redrawn in place on a terminal, printed every 10 % otherwise.
class ProgressBar
{
public:
  ProgressBar (std::size_t total, bool enabled) : total_ (total), enabled_ (enabled), tty_ (::isatty (2)) {}

  void update (std::size_t done, double ms_per_frame, std::size_t blocks)
  {
    if (!enabled_ || total_ == 0)
      return;
    const int percent = static_cast<int> (100 * done / total_);
    if (!tty_ && percent / 10 == last_percent_ / 10 && done != total_)
      return;
    if (tty_ && percent == last_percent_ && done != total_ && done % 10 != 0)
      return;
    last_percent_ = percent;
    constexpr int kWidth = 30;
    const int filled = static_cast<int> (kWidth * done / total_);
    std::ostringstream line;
    line << "[" << std::string (filled, '#') << std::string (kWidth - filled, ' ') << "] " << done << "/"
         << total_ << " frames, " << std::fixed << std::setprecision (1) << ms_per_frame << " ms/frame, "
         << blocks << " blocks";
    std::cerr << (tty_ ? "\r" : "") << line.str () << (tty_ && done != total_ ? "" : "\n") << std::flush;
  }

private:
  std::size_t total_;
  bool enabled_;
  bool tty_;
  int last_percent_ = -1;
};

int
fail (const std::string& message)
{
  std::cerr << "pcl_ge_fuse: " << message << "\n";
  return 1;
}

} // namespace

int
main (int argc, char** argv)
{
  // Ctrl-C / SIGTERM from here on: the work stops at its next check, nothing is written
  pcl::grasp_envelope::apps::installInterruptHandlers ();
  std::string pcd_dir, depth_dir, tum_file, prefix, poses_out, tracking = "sdf";
  std::vector<float> intrinsics;
  float depth_scale = 1000.f, voxel = 0.01f, trunc = 0.f, max_depth = 4.f, min_depth = 0.1f, budget_mb = 0.f;
  std::size_t every = 1, max_frames = 0;
  int threads = 0, eval_step = 2;
  po::options_description opts (
    "pcl_ge_fuse (--pcd-dir DIR | --depth-dir DIR [--intrinsics FX FY CX CY] [--depth-scale S]) -o PREFIX "
    "[options]\n"
    "Fuses a recorded depth sequence into a block-sparse TSDF volume and writes PREFIX.tsdf (the volume,\n"
    "loadable with pcl::SparseTSDFVolume::load()) and PREFIX.ply (its marching-cubes mesh with normals).\n"
    "Frames: the organized *.pcd files of a directory, or its 16-bit depth PNGs (*.depth.png, else *.png),\n"
    "in name order. Poses (camera-to-map): a TUM file (--poses: `timestamp tx ty tz qx qy qz qw`, one line\n"
    "per frame file), else per-frame 4 x 4 matrices beside the frames (frame-N.depth.png + "
    "frame-N.pose.txt,\n"
    "the 7-Scenes layout), else camera-N.pose.txt of the frame's camera (NAME-N.depth.png); without\n"
    "poses the camera is tracked against the volume (the first frame at the identity), or with\n"
    "--static-camera every frame is fused at the identity. Frames tracking loses are reported and not\n"
    "fused. Intrinsics of depth frames: X.intrinsics.txt beside\n"
    "the frame (3 x 3 K), else camera-N.intrinsics.txt, else --intrinsics. background-N.depth.png files\n"
    "are not frames.\nOptions");
  opts.add_options () ("help,h", "this help") ("pcd-dir", po::value (&pcd_dir),
                                               "directory of organized PCD frames (camera frame, metres)") (
    "depth-dir", po::value (&depth_dir),
    "directory of 16-bit depth PNG frames") ("intrinsics", po::value (&intrinsics)->multitoken (),
                                             "FX FY CX CY of the depth camera, pixels (with "
                                             "--depth-dir: for frames without an intrinsics file; "
                                             "optional with --pcd-dir, where they are "
                                             "otherwise estimated from each cloud)") (
    "depth-scale", po::value (&depth_scale)->default_value (depth_scale),
    "depth units per metre of the PNGs (1000: millimetres, 5000: TUM)") (
    "poses", po::value (&tum_file), "TUM trajectory file, one camera-to-map pose per frame file") (
    "static-camera", "no poses: fuse every frame at the identity pose (a camera on a tripod)") (
    "track", "track the camera even where the sequence has poses (only the first frame's pose is used: it "
             "places the map)") (
    "refine-poses", "track the camera starting from each given pose (kinematic poses off by millimetres)") (
    "tracking", po::value (&tracking)->default_value (tracking),
    "tracking method: sdf (direct SDF alignment) or point-to-plane (ICP against the rendered model)") (
    "poses-out", po::value (&poses_out), "write the camera-to-map pose of every fused frame (TUM format)") (
    "output,o", po::value (&prefix), "output prefix: writes PREFIX.tsdf and PREFIX.ply") (
    "voxel", po::value (&voxel)->default_value (voxel), "voxel size, metres (> 0)") (
    "trunc", po::value (&trunc), "truncation distance, metres (≥ one voxel; default 4 voxels)") (
    "every", po::value (&every)->default_value (every), "use every K-th frame file (K ≥ 1)") (
    "max-frames", po::value (&max_frames)->default_value (max_frames), "fuse at most N frames (0: all)") (
    "min-depth", po::value (&min_depth)->default_value (min_depth), "ignore nearer depths, metres") (
    "max-depth", po::value (&max_depth)->default_value (max_depth),
    "ignore farther depths, metres") ("color", "keep color per voxel (PCD frames with rgb)") (
    "threads", po::value (&threads)->default_value (threads), "integration threads (0: OpenMP default)") (
    "memory-budget-mb", po::value (&budget_mb)->default_value (budget_mb),
    "stop with an error (writing nothing) when the volume would exceed this many MiB (0: the default budget, "
    "4096 or PCL_GE_MEMORY_BUDGET_MB)") (
    "evaluate",
    "after fusing, print the median distance of the fused depth points to the nearest mesh vertex") (
    "evaluate-step", po::value (&eval_step)->default_value (eval_step),
    "pixel step (in u and v) of the points used by --evaluate") ("quiet,q", "no progress bar");
  po::variables_map vm;
  if (!pcl::grasp_envelope::apps::parseCommandLine ("pcl_ge_fuse", argc, argv, opts, vm))
    return pcl::grasp_envelope::apps::kUsageError;
  if (vm.count ("help"))
  {
    std::cout << opts << "\n";
    return 0;
  }
  if (pcd_dir.empty () == depth_dir.empty ())
    return fail ("give exactly one of --pcd-dir DIR and --depth-dir DIR (see --help)");
  if (prefix.empty ())
    return fail ("an output prefix is required (-o PREFIX)");
  if (!intrinsics.empty () && intrinsics.size () != 4)
    return fail ("--intrinsics takes 4 numbers: FX FY CX CY (got " + std::to_string (intrinsics.size ())
                 + ")");
  pcl::grasp_envelope::apps::OptionChecks check ("pcl_ge_fuse");
  check.existingDirectory ("pcd-dir", pcd_dir);
  check.existingDirectory ("depth-dir", depth_dir);
  check.existingFile ("poses", tum_file);
  if (check.positive ("voxel", voxel))
    check.finiteRange ("voxel", voxel, 5e-4, 1.0);
  check.positive ("depth-scale", depth_scale);
  check.nonNegative ("min-depth", min_depth);
  check.positive ("max-depth", max_depth);
  if (check.ok () && !(max_depth > min_depth))
    check.error ("--max-depth (" + pcl::grasp_envelope::apps::formatValue (max_depth)
                 + " m) must exceed --min-depth (" + pcl::grasp_envelope::apps::formatValue (min_depth)
                 + " m)");
  check.nonNegative ("memory-budget-mb", budget_mb);
  check.integerRange ("threads", threads, 0, 1024);
  if (check.finite ("intrinsics", intrinsics) && intrinsics.size () == 4)
  {
    check.finiteRange ("intrinsics", intrinsics[0], 1.0, 1e6); // focal lengths, pixels
    check.finiteRange ("intrinsics", intrinsics[1], 1.0, 1e6);
  }
  for (const char* suffix : {".tsdf", ".ply"})
    check.outputDiffers ("output", prefix + suffix, {{"poses", tum_file}});
  if (!poses_out.empty ())
    check.outputDiffers ("poses-out", poses_out, {{"poses", tum_file}});
  if (check.ok () && tracking != "sdf" && tracking != "point-to-plane")
    check.error ("--tracking must be sdf or point-to-plane (got '" + tracking + "')");
  if (!check.ok ())
    return check.fail ();
  if (!vm.count ("trunc"))
    trunc = 4.f * voxel;
  if (!(trunc >= voxel))
    return fail ("the truncation distance (" + std::to_string (trunc) + " m) must be at least one voxel ("
                 + std::to_string (voxel) + " m)");
  if (every == 0)
    return fail ("--every must be at least 1");
  if (eval_step < 1)
    return fail ("--evaluate-step must be at least 1");
  if (vm.count ("static-camera") && !tum_file.empty ())
    return fail ("--static-camera and --poses exclude each other");
  if (vm.count ("static-camera") + vm.count ("refine-poses") + vm.count ("track") > 1)
    return fail ("--static-camera, --track and --refine-poses exclude each other");
  const bool quiet = vm.count ("quiet") != 0;
  pcl::console::setVerbosityLevel (quiet ? pcl::console::L_ERROR : pcl::console::L_WARN);

  // ------------------------------------------------------------------ the sequence
  pcl::FrameSequence sequence;
  sequence.setStride (every);
  sequence.setMaxFrames (max_frames);
  bool opened = false;
  if (!pcd_dir.empty ())
  {
    if (!intrinsics.empty ())
    {
      // The image size comes from the first cloud; FrameSequence checks every frame against it.
      pcl::FrameSequence probe;
      if (!probe.openPCDDirectory (pcd_dir))
        return fail (probe.getLastError ());
      pcl::SensorFrame first;
      if (!probe.readFrame (0, first))
        return fail (probe.getLastError ());
      sequence.setIntrinsics (pcl::CameraIntrinsics (intrinsics[0], intrinsics[1], intrinsics[2],
                                                     intrinsics[3], static_cast<int> (first.cloud->width),
                                                     static_cast<int> (first.cloud->height)));
    }
    opened = sequence.openPCDDirectory (pcd_dir, tum_file);
  }
  else if (intrinsics.empty ())
  {
    // Every frame needs its own intrinsics file (X.intrinsics.txt or camera-N.intrinsics.txt).
    opened = sequence.openDepthDirectory (depth_dir, depth_scale, tum_file);
    if (!opened)
      return fail (sequence.getLastError ()
                   + " (--depth-dir frames take their intrinsics from X.intrinsics.txt or "
                     "camera-N.intrinsics.txt beside them, else from --intrinsics FX FY CX CY)");
  }
  else
  {
    std::vector<std::string> files;
    std::string why;
    if (!pcl::listFilesWithSuffix (depth_dir, ".depth.png", files, &why))
      return fail (why);
    if (files.empty () && !pcl::listFilesWithSuffix (depth_dir, ".png", files, &why))
      return fail (why);
    if (files.empty ())
      return fail ("no frames: no *.depth.png or *.png files in " + depth_dir);
    pcl::RawDepthImage first;
    if (!pcl::readDepthPNG (files.front (), first, &why))
      return fail (why);
    const pcl::CameraIntrinsics k (intrinsics[0], intrinsics[1], intrinsics[2], intrinsics[3], first.width,
                                   first.height);
    // Intrinsics whose principal point lies outside the image belong to another image size.
    if (!(k.cx > 0.f && k.cx < k.width && k.cy > 0.f && k.cy < k.height))
      return fail ("the intrinsics' principal point (" + std::to_string (k.cx) + ", " + std::to_string (k.cy)
                   + ") lies outside the " + std::to_string (k.width) + " x " + std::to_string (k.height)
                   + " depth images of " + depth_dir + ": intrinsics for another image size?");
    opened = sequence.openDepthDirectory (depth_dir, k, depth_scale, tum_file);
  }
  if (!opened)
    return fail (sequence.getLastError ());
  if (!depth_dir.empty () && !intrinsics.empty ()
      && sequence.numFramesWithIntrinsicsFiles () == sequence.size ())
    std::cerr << "pcl_ge_fuse: warning: --intrinsics is not used: every frame has an intrinsics file "
                 "(X.intrinsics.txt or camera-N.intrinsics.txt), which takes precedence\n";
  if (!sequence.hasPoses () && vm.count ("refine-poses"))
    return fail (
      "--refine-poses needs poses: give --poses TUM_FILE or put frame-N.pose.txt beside the frames");
  const bool track = vm.count ("refine-poses") || vm.count ("track")
                     || (!sequence.hasPoses () && !vm.count ("static-camera"));
  if (sequence.size () == 0)
    return fail ("no frames left after --every / --max-frames");

  // ------------------------------------------------------------------ fusion
  pcl::SparseTSDFVolume::Parameters parameters;
  parameters.voxel_size = voxel;
  parameters.truncation_distance = trunc;
  parameters.min_depth = min_depth;
  parameters.max_depth = max_depth;
  parameters.use_color = vm.count ("color") != 0;
  parameters.num_threads = threads;
  parameters.memory_budget_bytes = budget_mb > 0.f ? static_cast<std::size_t> (budget_mb * 1024.0 * 1024.0)
                                                   : pcl::grasp_envelope::defaultMemoryBudgetBytes ();
  pcl::SparseTSDFVolume::Ptr volume;
  try
  {
    volume.reset (new pcl::SparseTSDFVolume (parameters));
  }
  catch (const pcl::PCLException& e)
  {
    return fail (e.detailedMessage ());
  }

  pcl::TSDFTracker::Parameters tracker_parameters;
  tracker_parameters.method
    = tracking == "sdf" ? pcl::TSDFTrackingMethod::SDF : pcl::TSDFTrackingMethod::POINT_TO_PLANE;
  tracker_parameters.min_depth = min_depth;
  tracker_parameters.max_depth = max_depth;
  tracker_parameters.num_threads = threads;
  pcl::TSDFTracker tracker (tracker_parameters);
  tracker.setInputVolume (volume);
  std::vector<pcl::StampedPose> trajectory;
  std::vector<std::size_t> fused_frames; // sequence position of each trajectory entry
  std::vector<std::size_t> lost_frames;
  std::vector<float> track_ms;

  const std::size_t n = sequence.size ();
  ProgressBar bar (n, !quiet);
  std::size_t fused = 0, skipped = 0;
  double integrate_ms = 0.0;
  std::vector<double> per_frame_ms;
  const auto t_start = Clock::now ();
  pcl::SensorFrame frame;
  namespace apps = pcl::grasp_envelope::apps;
  const auto interrupted_exit = [] (std::size_t frames)
  {
    std::cerr << "\npcl_ge_fuse: interrupted after " << frames << " frames; nothing written\n";
    return apps::kInterruptedExitCode;
  };
  for (std::size_t i = 0; i < n; ++i)
  {
    if (apps::interrupted ())
      return interrupted_exit (i);
    if (!sequence.readFrame (i, frame))
      return fail (sequence.getLastError ());
    Eigen::Isometry3f pose = frame.has_pose && (!vm.count ("track") || i == 0)
                               ? frame.camera_to_map
                               : Eigen::Isometry3f::Identity ();
    if (i == 0 && vm.count ("track"))
      tracker.setInitialPose (pose); // the first pose places the map
    if (track)
    {
      pcl::ProjectiveFrame depth;
      pcl::ProjectiveFrame::fromOrganizedCloud (*frame.cloud, depth, pcl::ProjectiveFrame::DEPTH_ONLY);
      depth.intrinsics = frame.intrinsics;
      pcl::TSDFTrackingResult result;
      const auto t_track = Clock::now ();
      const bool tracked
        = vm.count ("refine-poses") ? tracker.track (depth, pose, result) : tracker.track (depth, result);
      track_ms.push_back (static_cast<float> (msSince (t_track)));
      if (!tracked)
      {
        // The tracker has logged the loss with its frame number; the volume stays as it was.
        std::cerr << "pcl_ge_fuse: frame " << i << " (" << frame.source_path
                  << ") not fused: " << result.reason << "\n";
        lost_frames.push_back (i);
        bar.update (i + 1, fused ? integrate_ms / fused : 0.0, volume->numBlocks ());
        continue;
      }
      pose = result.camera_to_map;
    }
    volume->setInputCloud<pcl::PointXYZRGBL> (frame.cloud);
    volume->setIntrinsics (frame.intrinsics);
    volume->setSensorPose (pose);
    const auto t0 = Clock::now ();
    const bool ok = volume->integrate ();
    const double ms = msSince (t0);
    if (!ok)
    {
      // A frame without depth in range is skipped; anything else (the memory budget, out of
      // memory) ends the run unwritten. Either way the volume says why.
      std::size_t in_range = 0;
      for (const auto& p : frame.cloud->points)
        in_range += std::isfinite (p.z) && p.z >= min_depth && p.z <= max_depth;
      if (in_range > 0)
        return fail ("frame " + frame.source_path + " could not be fused" + " within the memory budget of "
                     + std::to_string (parameters.memory_budget_bytes / (1024 * 1024))
                     + " MiB (raise it with --memory-budget-mb or PCL_GE_MEMORY_BUDGET_MB)" + ": "
                     + volume->getLastError () + "; nothing written");
      std::cerr << "pcl_ge_fuse: skipped frame " << frame.source_path << ": " << volume->getLastError ()
                << "\n";
      ++skipped;
    }
    else
    {
      ++fused;
      integrate_ms += ms;
      per_frame_ms.push_back (ms);
      trajectory.push_back ({frame.timestamp, pose});
      fused_frames.push_back (i);
    }
    bar.update (i + 1, fused ? integrate_ms / fused : 0.0, volume->numBlocks ());
  }
  const double total_ms = msSince (t_start);
  if (apps::interrupted ())
    return interrupted_exit (n);
  if (fused == 0)
    return fail ("no frame could be fused (all " + std::to_string (skipped + lost_frames.size ())
                 + " were rejected)");

  pcl::TSDFMesher mesher;
  mesher.setInputVolume (volume);
  const auto t_mesh = Clock::now ();
  mesher.update ();
  pcl::PolygonMesh mesh;
  mesher.getMesh (mesh);
  const double mesh_ms = msSince (t_mesh);

  const std::string volume_path = prefix + ".tsdf", mesh_path = prefix + ".ply";
  // Both files or neither: a failed mesh write keeps the old pair.
  pcl::grasp_envelope::AtomicOutputSet outputs;
  if (!volume->save (outputs.add (volume_path)))
    return fail (volume->getLastError () + "; " + volume_path + " and " + mesh_path + " are untouched");
  std::string mesh_error;
  if (!pcl::saveMesh (outputs.add (mesh_path), mesh, &mesh_error))
    return fail (mesh_error + "; " + volume_path + " and " + mesh_path + " are untouched");
  if (apps::interrupted ()) // the temporaries go with `outputs`; the old pair stays
    return interrupted_exit (n);
  if (!outputs.commit (&mesh_error))
    return fail (mesh_error);
  std::string poses_error;
  if (!poses_out.empty () && !pcl::writeTUMPoses (poses_out, trajectory, &poses_error))
    return fail (poses_error);

  std::vector<float> median_frame (per_frame_ms.begin (), per_frame_ms.end ());
  std::cout << std::fixed << std::setprecision (2) << "fused " << fused << " of " << n << " frames ("
            << skipped << " skipped) in " << total_ms / 1000.0 << " s; integration median "
            << pcl::medianOf (median_frame) << " ms/frame\n";
  if (track)
  {
    std::cout << "tracking (" << tracking << (vm.count ("refine-poses") ? ", refining the given poses" : "")
              << "): " << n - lost_frames.size () << " of " << n << " frames tracked, " << lost_frames.size ()
              << " lost";
    for (std::size_t k = 0; k < lost_frames.size () && k < 20; ++k)
      std::cout << (k ? ", " : " (frames ") << lost_frames[k];
    std::cout << (lost_frames.empty ()       ? ""
                  : lost_frames.size () > 20 ? ", ...)"
                                             : ")")
              << "; median " << pcl::medianOf (track_ms) << " ms/frame\n";
  }
  if (!poses_out.empty ())
    std::cout << "trajectory: " << trajectory.size () << " poses -> " << poses_out << "\n";
  std::cout << "volume: " << volume->numBlocks () << " blocks, " << volume->numObservedVoxels ()
            << " observed voxels, " << volume->memoryUsage () / (1024.0 * 1024.0) << " MiB -> " << volume_path
            << "\n"
            << "mesh: " << mesh.cloud.width * mesh.cloud.height << " vertices, " << mesh.polygons.size ()
            << " triangles (" << mesh_ms << " ms) -> " << mesh_path << "\n";

  if (vm.count ("evaluate"))
  {
    std::vector<Eigen::Vector3f> vertices;
    std::vector<Eigen::Vector3i> triangles;
    mesher.getWeldedMesh (vertices, triangles);
    pcl::NearestVertexDistance nearest;
    nearest.setVertices (vertices);
    std::vector<float> distances;
    // The fused frames at the poses they were fused at (tracked or refined ones included).
    for (std::size_t k = 0; k < fused_frames.size (); ++k)
    {
      if (!sequence.readFrame (fused_frames[k], frame))
        return fail (sequence.getLastError ());
      const Eigen::Isometry3f& pose = trajectory[k].camera_to_map;
      pcl::PointCloud<pcl::PointXYZ> points;
      for (std::uint32_t v = 0; v < frame.cloud->height; v += eval_step)
        for (std::uint32_t u = 0; u < frame.cloud->width; u += eval_step)
        {
          const auto& p = frame.cloud->at (u, v);
          if (std::isfinite (p.z) && p.z >= min_depth && p.z <= max_depth)
            points.push_back (pcl::PointXYZ (p.x, p.y, p.z));
        }
      pcl::transformPointCloud (points, points, pose.matrix ());
      nearest.compute (points, distances);
    }
    const std::size_t count = distances.size ();
    std::cout << std::setprecision (2) << "evaluate: median distance of " << count
              << " depth points to the nearest mesh vertex " << pcl::medianOf (distances) * 1000.f << " mm\n";
  }
  return 0;
}
