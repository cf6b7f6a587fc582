// pcl_ge_pipeline: the end-to-end job. Frames (simulator by default, a PCD or depth-image
// directory, or a live OpenNI2 sensor) are fused into TSDF maps, the target object is chosen and
// its primitive fitted, the grasp envelopes are extracted, and envelope.json, mesh.ply and
// screenshot.png are written into --out DIR with a summary table on stdout.
#include <pcl_grasp_envelope/common/atomic_file.h>
#include <pcl_grasp_envelope/common/config.h>
#include <pcl_grasp_envelope/io/depth_image.h>
#include <pcl_grasp_envelope/io/frame_source.h>
#include <pcl_grasp_envelope/io/pose_io.h>
#if PCL_GE_HAVE_OPENNI2
#include <pcl_grasp_envelope/io/openni2_frame_source.h>
#endif
#include <pcl_grasp_envelope/envelope/grasp_envelope_set.h>
#include <pcl_grasp_envelope/pipeline/grasp_envelope_pipeline.h>
#include <pcl_grasp_envelope/simulation/simulator_frame_source.h>
#include <pcl_grasp_envelope/tsdf/tsdf_mesher.h>
#if PCL_GE_HAVE_VISUALIZATION
#include <pcl_grasp_envelope/visualization/grasp_envelope_visualizer.h>
#endif

#include <pcl/console/print.h>
#include <pcl/conversions.h>
#include <pcl/point_types.h>

#include <boost/program_options.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <unistd.h>

#include "common/interrupt.h"
#include "common/program_options.h"

namespace po = boost::program_options;
namespace fs = std::filesystem;

#ifndef PCL_GE_CACHE_DIR
#define PCL_GE_CACHE_DIR ""
#endif

namespace
{

constexpr const char* kProgram = "pcl_ge_pipeline";

int
error (const std::string& message, int code = 1)
{
  std::cerr << kProgram << ": " << message << "\n";
  return code;
}

/** A one-line progress bar on stderr, redrawn in place. */
class ProgressBar
{
public:
  explicit ProgressBar (bool enabled) : enabled_ (enabled), tty_ (isatty (STDERR_FILENO) != 0) {}

  void update (std::size_t done, std::size_t total)
  {
    if (!enabled_)
      return;
    // Off a terminal, only the last state is worth a line.
    if (!tty_ && (total == 0 || done < total))
      return;
    const int width = 30;
    std::ostringstream s;
    s << "\rfusing frames [";
    const int filled = total ? static_cast<int> (width * done / total) : width;
    for (int i = 0; i < width; ++i)
      s << (i < filled ? '#' : '.');
    s << "] " << done;
    if (total)
      s << "/" << total;
    std::cerr << s.str () << (total && done >= total ? "\n" : "") << std::flush;
    finished_ = total && done >= total;
  }

  void close ()
  {
    if (enabled_ && tty_ && !finished_)
      std::cerr << "\n";
  }

private:
  bool enabled_;
  bool tty_;
  bool finished_ = false;
};

/** The options to look at after the pipeline failed in \a step: the library's messages name
 * settings, never this program's flags. */
std::string
flagHint (pcl::GraspEnvelopePipeline::Step step, const pcl::GraspEnvelopePipelineParameters& parameters,
          const pcl::GraspEnvelopePipelineResult& result, bool depth_dir_without_intrinsics)
{
  using Step = pcl::GraspEnvelopePipeline::Step;
  switch (step)
  {
  case Step::CHECK_PARAMETERS:
    return "; check --resolution, --envelopes and --gripper";
  case Step::ALIGN_VIEWS:
    return "; the cameras' poses disagree more than --align-views can correct (or the views share too "
           "little); check the camera poses, or run without --align-views";
  case Step::OPEN_SOURCE:
    return depth_dir_without_intrinsics
             ? "; --depth-dir frames take their intrinsics from X.intrinsics.txt or camera-N.intrinsics.txt "
               "beside them, else from --intrinsics FX FY CX CY [WIDTH HEIGHT]"
             : "";
  case Step::FUSE:
    return result.num_frames > 0 ? "; check --max-depth (and --intrinsics, --depth-scale for --depth-dir)"
                                 : "";
  case Step::CHOOSE_TARGET:
    if (parameters.target_selection == pcl::TargetSelection::LABEL)
      return result.labelled ? "; pass one of them to --target-label"
                             : "; use --target-near x y z instead of --target-label";
    if (parameters.target_selection == pcl::TargetSelection::NEAR_POINT)
      return "; --target-near takes map-frame coordinates in metres";
    return "";
  case Step::OBTAIN_COLLISION_MAP:
    return "; check --gripper and --resolution";
  default:
    return "";
  }
}

std::string
formatBounds (const std::array<float, 2>& b, int precision = 3)
{
  std::ostringstream s;
  s << std::fixed << std::setprecision (precision) << b[0] << " .. " << b[1];
  return s.str ();
}

void
printSummary (const pcl::FrameSource& source, const pcl::GraspEnvelopePipelineResult& r, double total_ms,
              bool unknown_occupied, bool fitted_grid, float contact_inset)
{
  std::cout << std::fixed;
  std::cout << "source      " << source.describe () << ": " << r.num_frames << " frames"
            << (r.labelled ? ", instance labels (semantic multi-map)" : ", no labels (one TSDF + clusters)")
            << (r.tracked     ? ", camera tracked"
                : r.has_poses ? ""
                              : ", no poses (static camera)")
            << "\n";
  if (r.tracked)
    std::cout << "tracking    " << r.num_frames - r.lost_frames.size () << " of " << r.num_frames
              << " frames tracked, " << r.lost_frames.size () << " lost (not fused)\n";
  if (r.views_aligned)
    for (std::size_t v = 1; v < r.view_alignment.views.size (); ++v)
    {
      const auto& a = r.view_alignment.views[v];
      const Eigen::Vector3f t = a.correction.translation ();
      std::cout << "alignment   view " << v;
      if (v < r.view_cameras.size () && r.view_cameras[v] >= 0)
        std::cout << " (camera " << r.view_cameras[v] << ")";
      std::cout << std::setprecision (4) << " moved by (" << t.x () << ", " << t.y () << ", " << t.z ()
                << ") m, turned " << std::setprecision (2)
                << Eigen::AngleAxisf (a.correction.linear ()).angle () * 180.f / static_cast<float> (M_PI)
                << " deg; median NN to the views before " << std::setprecision (4) << a.median_before
                << " -> " << a.median_after << " m, " << a.correspondences << " pairs ("
                << std::setprecision (0) << 100.f * a.overlap << " %), RMS " << std::setprecision (4) << a.rms
                << " m\n";
    }
  std::cout << "objects     " << r.objects.size () << "; target " << r.target_id << ": "
            << pcl::primitiveShapeName (r.target.shape) << std::setprecision (3) << " r " << r.target.radius
            << " m";
  if (r.target.shape == pcl::PrimitiveShape::CYLINDER)
    std::cout << ", h " << r.target.height << " m";
  const Eigen::Vector3f c = r.target.center ();
  std::cout << " at (" << c.x () << ", " << c.y () << ", " << c.z () << ")\n";
  std::cout << "samples     " << r.primitive.size () << " (" << r.primitive.getDimensions ()[0] << " x "
            << r.primitive.getDimensions ()[1] << " x " << r.primitive.getDimensions ()[2] << "; "
            << r.primitive.getAxis (0).name << " " << r.primitive.getAxis (0).min << "-"
            << r.primitive.getAxis (0).max << " m"
            << (fitted_grid ? ", fitted to the target" : ", the paper's grid") << "), valid "
            << r.valid_samples << "; collision map: " << r.collision_map_origin << "\n";
  std::cout << "unknown     never-observed space is "
            << (unknown_occupied ? "occupied for the palm and the fingers (conservative default)"
                                 : "FREE (--unknown-free: OPTIMISTIC, space the sensor never saw counts as "
                                   "empty; postures may collide with hidden objects)")
            << "\n";
  if (r.depth_views > 0)
  {
    const auto& st = r.depth_view_statistics;
    std::cout << "occupancy   " << r.depth_views << " depth views: " << st.points
              << " measured points near the "
              << "target, " << st.discounted << " seen through by other views (not obstacles); target bound "
              << std::setprecision (1) << 1000.f * st.target_bound << " mm (" << st.target_uncertain
              << " points and " << st.unknown_as_target
              << " unknown fine cells within it count as the target)\n";
  }
  else
    std::cout << "occupancy   the fused map's cells\n";
  std::cout << "contact     a target point certifies contact " << std::setprecision (1)
            << 1000.f * contact_inset << " mm or more inside a closing finger\n\n";

  const auto& axes = r.primitive.getAxes ();
  std::cout << std::left << std::setw (6) << "rank" << std::setw (7) << "Q" << std::setw (18) << "q [rad]";
  for (const auto& a : axes)
    std::cout << std::setw (20)
              << (a.name + (a.name == "alpha" || a.name == "phi" || a.name == "theta" ? " [rad]" : " [m]"));
  std::cout << "\n";
  for (const auto& e : r.envelopes)
  {
    std::cout << std::setw (6) << e.rank << std::setw (7) << e.quality << std::setw (18)
              << formatBounds ({e.q_min, e.q_max}, 2);
    for (int a = 0; a < 3; ++a)
      std::cout << std::setw (20) << formatBounds (e.parameter_bounds[a]);
    std::cout << "\n";
  }
  if (r.envelopes.empty ())
    std::cout << "(no envelope: " << r.reason << ")\n";
  if (r.diagnosis.available && r.reason.find (r.diagnosis.summary ()) == std::string::npos
      && r.envelopes.size () < 2)
    std::cout << "diagnosis   " << r.diagnosis.summary () << "\n";
  if (r.next_view_planned)
  {
    const auto& v = r.next_view;
    if (v.found)
    {
      const Eigen::Vector3f p = v.best.camera_to_map.translation ();
      std::cout << "next view   camera at (" << std::setprecision (3) << p.x () << ", " << p.y () << ", "
                << p.z () << ") looking at the target from " << v.best.radius << " m sees " << v.best.observed
                << " of " << v.num_blocking_cells << " blocking unknown cells (" << std::setprecision (0)
                << 100.f * v.best.observed_share << " %"
                << (r.next_view_unknown_occludes ? "" : ", looking through unknown space")
                << "); pose in envelope.json \"next_best_view\"\n";
    }
    else
      std::cout << "next view   none found: " << v.reason << "\n";
  }
  std::cout << "\n" << std::right << "stage times [ms]:";
  for (const auto& s : r.stages)
    std::cout << "  " << s.name << " " << std::setprecision (1) << s.ms;
  std::cout << "\n  (estimation: collision pass " << std::setprecision (2) << r.collision_ms
            << ", box search " << r.box_search_ms << ")   total " << std::setprecision (1) << total_ms
            << " ms\n";
}

} // namespace

int
main (int argc, char** argv)
{
  // Ctrl-C / SIGTERM from here on: the work stops at its next check, nothing is written
  pcl::grasp_envelope::apps::installInterruptHandlers ();
  const auto t_start = std::chrono::steady_clock::now ();
  std::string out_dir = "out", pcd_dir, depth_dir, poses, openni2_uri, gripper_name = "velvet_fingers";
  std::vector<std::string> intrinsics_words;
  std::string scene_kind = "shelf", cameras = "robot", target_kind = "bottle", cache_dir = PCL_GE_CACHE_DIR;
  float depth_scale = 1000.f, resolution = 0.01f, max_depth = 3.f;
  float contact_inset = pcl::GraspEnvelopePipelineParameters ().contact_inset;
  std::size_t envelopes = 5, max_frames = 0, stride = 1, openni2_frames = 10;
  std::uint64_t seed = 1;
  int objects = 5, frames = 30;
  std::uint32_t target_label = 0;
  std::vector<float> target_near, up;
  std::string background_dir, poses_out, tracking = "sdf", occupancy = "views", sensor = "structured_light";

  po::options_description sources ("Sources (one of them; the simulator when none is given)");
  sources.add_options () ("openni2", po::value (&openni2_uri)->implicit_value (""),
                          "live OpenNI2 sensor (Asus Xtion); optional device URI or #N") (
    "openni2-frames", po::value (&openni2_frames)->default_value (openni2_frames),
    "frames to grab from the sensor") ("pcd-dir", po::value (&pcd_dir),
                                       "directory of organized PCD frames (x y z [rgb] [label])") (
    "depth-dir", po::value (&depth_dir),
    "directory of 16-bit depth PNGs; intrinsics from X.intrinsics.txt or camera-N.intrinsics.txt beside "
    "the frames, else --intrinsics") (
    "poses", po::value (&poses),
    "TUM trajectory (timestamp tx ty tz qx qy qz qw, camera-to-map), one line per frame") (
    "intrinsics", po::value (&intrinsics_words)->multitoken (),
    "FX FY CX CY [WIDTH HEIGHT] of the depth camera, pixels (as pcl_ge_fuse), or 'primesense'") (
    "depth-scale", po::value (&depth_scale)->default_value (depth_scale),
    "depth units per metre (1000: mm, 5000: TUM)") ("max-frames", po::value (&max_frames)->default_value (0),
                                                    "use at most this many frames (0: all)") (
    "stride", po::value (&stride)->default_value (1), "use every k-th frame of a directory") (
    "scene", po::value (&scene_kind)->default_value (scene_kind),
    "simulator: shelf | table") ("seed", po::value (&seed)->default_value (seed), "simulator: random seed") (
    "objects", po::value (&objects)->default_value (objects), "simulator: objects incl. the target (1-12)") (
    "target-kind", po::value (&target_kind)->default_value (target_kind),
    "simulator: bottle | mug | box | ball | plush_toy | brick_stack | pig_toy") (
    "cameras", po::value (&cameras)->default_value (cameras), "simulator: robot (3 views) | handheld") (
    "frames", po::value (&frames)->default_value (frames), "simulator: hand-held frames");
  po::options_description track ("Camera tracking (sources without poses are tracked against the map)");
  track.add_options () ("static-camera",
                        "sources without poses: fuse every frame at the identity, no tracking") (
    "track", "track the camera even when the source has poses (only the first frame's places the map)") (
    "refine-poses", "track the camera starting from each pose of the source (kinematic poses off by mm)") (
    "tracking", po::value (&tracking)->default_value (tracking),
    "tracking method: sdf (direct SDF alignment) or point-to-plane (ICP against the rendered map)") (
    "poses-out", po::value (&poses_out), "write the camera-to-map pose of every fused frame (TUM format)");
  po::options_description job ("Target, envelopes and output");
  job.add_options () ("help,h",
                      "this help") ("out,o", po::value (&out_dir)->default_value (out_dir),
                                    "output directory (created): envelope.json, mesh.ply, screenshot.png") (
    "target-label", po::value (&target_label), "target: the instance with this label (labelled sources)") (
    "target-near", po::value (&target_near)->multitoken (),
    "target: the object within 5 cm of the point x y z (map frame, m)") (
    "up", po::value (&up)->multitoken ()->composing (),
    "up direction x y z of the map frame (default 0 0 1; e.g. minus the gravity direction of a "
    "sequence)") ("background-dir", po::value (&background_dir),
                  "empty-scene frames (same kind, intrinsics, depth scale and --poses as the frames): "
                  "what they measured is not an object (sources without labels)") (
    "envelopes,n", po::value (&envelopes)->default_value (envelopes),
    "top-N envelopes to extract") ("resolution", po::value (&resolution)->default_value (resolution),
                                   "collision map / background TSDF cell, m") (
    "max-depth", po::value (&max_depth)->default_value (max_depth),
    "ignore depth beyond this, m") ("gripper", po::value (&gripper_name)->default_value (gripper_name),
                                    "gripper preset (velvet_fingers, parallel_jaw) or JSON file") (
    "cache-dir", po::value (&cache_dir)->default_value (cache_dir),
    "collision-map cache directory ('' to precompute each run)") (
    "unknown-free", "optimistic rule: never-observed space counts as free for the palm and the fingers "
                    "(by default it blocks both; the summary line 'unknown' says which rule ran)") (
    "unknown-occupied", "the default: never-observed space blocks the palm and the fingers") (
    "occupancy", po::value (&occupancy)->default_value (occupancy),
    "what the collision pass reads: views (the fused frames' depth images with the sensor model) or "
    "map (the fused TSDF's cells)") (
    "sensor", po::value (&sensor)->default_value (sensor),
    "depth noise model of the views: structured_light (Xtion, Kinect v1), active_stereo (RealSense "
    "D400) or constant") (
    "contact-inset", po::value (&contact_inset)->default_value (contact_inset, "0.003"),
    "a target point certifies contact only this deep inside a closing finger, m (raise it when poses "
    "or depth are less certain; below half the finger's smallest dimension)") (
    "align-views", "align the cameras' views to each other before fusing (ICP on the frames, first camera "
                   "fixed; for rigs whose calibrations disagree; fails when the alignment is poor)") (
    "ignore-labels", "treat the frames as unlabelled: objects by segmentation, not by their labels") (
    "fit-grid", "size the sample grid to the target and the gripper's reach (by default the paper's "
                "0.1-0.3 m distances and +-0.1 m heights; needed for short fingers and small objects)") (
    "no-screenshot", "do not render screenshot.png (no X server needed)") (
    "quiet,q", "no progress bar and no summary (errors only)");
  po::options_description all;
  all.add (sources).add (track).add (job);

  po::variables_map vm;
  if (!pcl::grasp_envelope::apps::parseCommandLine (kProgram, argc, argv, all, vm))
    return pcl::grasp_envelope::apps::kUsageError;
  if (vm.count ("help"))
  {
    std::cout
      << kProgram << " [SOURCE] [options]: fuse frames, choose the target, fit its primitive, extract\n"
      << "the top-N grasp envelopes; writes DIR/envelope.json, DIR/mesh.ply and DIR/screenshot.png.\n\n"
      << all << "\nExamples:\n  " << kProgram << " --out out\n  " << kProgram
      << " --pcd-dir ../shared/data/pcl_test_clouds/grabber_sequence --out out_pcd\n  " << kProgram
      << " --depth-dir frames/ --intrinsics 585 585 320 240 --depth-scale 1000 --poses poses.txt --out "
         "out_depth\n";
    return 0;
  }
  const bool quiet = vm.count ("quiet") > 0;
  const int n_sources
    = (vm.count ("openni2") ? 1 : 0) + (vm.count ("pcd-dir") ? 1 : 0) + (vm.count ("depth-dir") ? 1 : 0);
  if (n_sources > 1)
    return error ("give one source: --openni2, --pcd-dir or --depth-dir", 2);
  if (vm.count ("target-label") && vm.count ("target-near"))
    return error ("give --target-label or --target-near, not both", 2);
  if (vm.count ("up") && up.size () != 3)
    return error ("--up takes three numbers x y z, not all zero", 2);
  if (vm.count ("background-dir") && !vm.count ("pcd-dir") && !vm.count ("depth-dir"))
    return error ("--background-dir applies to --pcd-dir and --depth-dir", 2);
  pcl::grasp_envelope::apps::OptionChecks check (kProgram);
  if (vm.count ("target-near"))
    check.count ("target-near", target_near, 3, "x y z");
  if (vm.count ("up"))
    check.nonZeroVector ("up", up);
  check.existingDirectory ("pcd-dir", pcd_dir);
  check.existingDirectory ("background-dir", background_dir);
  check.existingDirectory ("depth-dir", depth_dir);
  check.existingFile ("poses", poses);
  check.positive ("depth-scale", depth_scale);
  if (check.positive ("resolution", resolution))
    check.finiteRange ("resolution", resolution, 1e-3, 0.1); // cells beyond 10 cm: coarser than the gripper
  check.positive ("max-depth", max_depth);
  check.nonNegative ("contact-inset", contact_inset);
  check.integerAtLeast ("envelopes", static_cast<long long> (envelopes), 1);
  check.integerAtLeast ("stride", static_cast<long long> (stride), 1);
  check.integerAtLeast ("openni2-frames", static_cast<long long> (openni2_frames), 1);
  check.integerRange ("objects", objects, 1, pcl::SceneSimulator::kMaxObjects);
  check.integerAtLeast ("frames", frames, 1);
  check.outputDiffers (
    "out", out_dir,
    {{"pcd-dir", pcd_dir}, {"depth-dir", depth_dir}, {"poses", poses}, {"background-dir", background_dir}});
  if (!poses_out.empty ())
    check.outputDiffers ("poses-out", poses_out, {{"poses", poses}});
  if (!check.ok ())
    return check.fail ();
  if (!vm.count ("depth-dir") && vm.count ("intrinsics"))
    return error ("--intrinsics applies to --depth-dir only", 2);
  if (vm.count ("poses") && !vm.count ("pcd-dir") && !vm.count ("depth-dir"))
    return error ("--poses applies to --pcd-dir and --depth-dir", 2);
  if (out_dir.empty ())
    return error ("--out must name a directory", 2);

  pcl::GraspEnvelopePipelineParameters parameters;
  std::string why;
  if (!parameters.gripper.loadPresetOrFile (gripper_name))
    return error ("gripper: " + parameters.gripper.getLastError (), 2);
  parameters.resolution = resolution;
  parameters.max_depth = max_depth;
  {
    const pcl::GripperModel& g = parameters.gripper;
    const float limit = g.maxContactInset ();
    if (std::isfinite (contact_inset) && contact_inset >= limit)
      return error ("--contact-inset must be below half the smallest finger dimension of the gripper "
                      + g.getName () + " (" + std::to_string (limit) + " m; got "
                      + std::to_string (contact_inset) + ")",
                    2);
  }
  parameters.contact_inset = contact_inset;
  parameters.max_envelopes = envelopes;
  parameters.cache_directory = cache_dir;
  if (vm.count ("unknown-free") && vm.count ("unknown-occupied"))
    return error ("--unknown-free and --unknown-occupied contradict each other", 2);
  if (vm.count ("unknown-free"))
    parameters.palm_unknown_occupied = parameters.fingers_unknown_occupied = false;
  if (occupancy != "views" && occupancy != "map")
    return error ("--occupancy must be views or map (got '" + occupancy + "')", 2);
  parameters.occupancy_model
    = occupancy == "views" ? pcl::OccupancyModel::DEPTH_VIEWS : pcl::OccupancyModel::FUSED_MAP;
  if (!pcl::DepthSensorNoise::parseModel (sensor, parameters.sensor_noise.model))
    return error ("--sensor must be structured_light, active_stereo or constant (got '" + sensor + "')", 2);
  if (vm.count ("ignore-labels"))
    parameters.use_instance_labels = false;
  if (vm.count ("align-views"))
    parameters.align_views = true;
  if (vm.count ("fit-grid"))
    parameters.fit_sample_grid = true;
  if (vm.count ("static-camera") + vm.count ("track") + vm.count ("refine-poses") > 1)
    return error ("--static-camera, --track and --refine-poses exclude each other", 2);
  if (tracking != "sdf" && tracking != "point-to-plane")
    return error ("--tracking must be sdf or point-to-plane (got '" + tracking + "')", 2);
  parameters.track_camera = !vm.count ("static-camera");
  parameters.track_with_poses = vm.count ("track") != 0;
  parameters.refine_poses = vm.count ("refine-poses") != 0;
  parameters.tracker.method
    = tracking == "sdf" ? pcl::TSDFTrackingMethod::SDF : pcl::TSDFTrackingMethod::POINT_TO_PLANE;
  if (vm.count ("up"))
    parameters.up = Eigen::Vector3f (up[0], up[1], up[2]).normalized ();
  if (vm.count ("target-label"))
  {
    parameters.target_selection = pcl::TargetSelection::LABEL;
    parameters.target_label = target_label;
  }
  else if (vm.count ("target-near"))
  {
    parameters.target_selection = pcl::TargetSelection::NEAR_POINT;
    parameters.target_point = Eigen::Vector3f (target_near[0], target_near[1], target_near[2]);
  }

  // ------------------------------------------------------------------------ source
  pcl::FrameSource::Ptr source;
  if (vm.count ("openni2"))
  {
#if PCL_GE_HAVE_OPENNI2
    source = std::make_shared<pcl::OpenNI2Source> (openni2_uri, openni2_frames);
#else
    return error ("--openni2: this build has no OpenNI2 support (PCL was built without OpenNI2)", 2);
#endif
  }
  else if (vm.count ("pcd-dir"))
  {
    source = pcl::SequenceFrameSource::pcdDirectory (pcd_dir, poses, max_frames, stride);
    if (vm.count ("background-dir"))
      parameters.background_source = pcl::SequenceFrameSource::pcdDirectory (background_dir, poses, 0, 1);
  }
  else if (vm.count ("depth-dir") && intrinsics_words.empty ())
  {
    // Every frame needs its own intrinsics file (X.intrinsics.txt or camera-N.intrinsics.txt).
    source = pcl::SequenceFrameSource::depthDirectory (depth_dir, depth_scale, poses, max_frames, stride);
    if (vm.count ("background-dir"))
      parameters.background_source
        = pcl::SequenceFrameSource::depthDirectory (background_dir, depth_scale, poses, 0, 1);
  }
  else if (vm.count ("depth-dir"))
  {
    std::string text;
    for (const auto& w : intrinsics_words)
      text += (text.empty () ? "" : " ") + w;
    if (intrinsics_words.size () == 4)
    {
      // Image size from the first frame, as pcl_ge_fuse does.
      std::vector<std::string> files;
      if (!pcl::listFilesWithSuffix (depth_dir, ".depth.png", files, &why))
        return error (why);
      if (files.empty () && !pcl::listFilesWithSuffix (depth_dir, ".png", files, &why))
        return error (why);
      if (files.empty ())
        return error ("no frames: no *.depth.png or *.png files in " + depth_dir);
      pcl::RawDepthImage first;
      if (!pcl::readDepthPNG (files.front (), first, &why))
        return error (why);
      text += " " + std::to_string (first.width) + " " + std::to_string (first.height);
    }
    pcl::CameraIntrinsics k;
    if (!pcl::parseIntrinsics (text, k, &why))
      return error (why, 2);
    if (!(k.fx >= 1.f && k.fx <= 1e6f && k.fy >= 1.f && k.fy <= 1e6f))
      return error ("--intrinsics: the focal lengths must lie in [1, 1e6] pixels (got "
                      + pcl::grasp_envelope::apps::formatValue (k.fx) + ", "
                      + pcl::grasp_envelope::apps::formatValue (k.fy) + ")",
                    2);
    source = pcl::SequenceFrameSource::depthDirectory (depth_dir, k, depth_scale, poses, max_frames, stride);
    if (vm.count ("background-dir"))
      parameters.background_source
        = pcl::SequenceFrameSource::depthDirectory (background_dir, k, depth_scale, poses, 0, 1);
  }
  else
  {
    auto sim = std::make_shared<pcl::SimulatorFrameSource> ();
    pcl::SceneSimulator& s = sim->getSimulator ();
    if (scene_kind == "shelf")
      s.setSceneKind (pcl::SimulatedSceneKind::SHELF);
    else if (scene_kind == "table")
      s.setSceneKind (pcl::SimulatedSceneKind::TABLE);
    else
      return error ("unknown --scene '" + scene_kind + "' (shelf or table)", 2);
    if (cameras == "robot")
      s.setCameraMode (pcl::SimulatedCameraMode::ROBOT);
    else if (cameras == "handheld")
      s.setCameraMode (pcl::SimulatedCameraMode::HANDHELD);
    else
      return error ("unknown --cameras '" + cameras + "' (robot or handheld)", 2);
    pcl::SimulatedObjectKind kind;
    if (!pcl::objectKindFromString (target_kind, kind))
      return error ("unknown --target-kind '" + target_kind + "'", 2);
    s.setTargetKind (kind);
    s.setSeed (seed);
    s.setNumObjects (objects);
    s.setNumFrames (frames);
    source = sim;
  }

  // Library messages are for the reasons returned here; warnings stay visible unless --quiet.
  pcl::console::setVerbosityLevel (quiet ? pcl::console::L_ALWAYS : pcl::console::L_WARN);
  pcl::GraspEnvelopePipeline pipeline;
  pipeline.setParameters (parameters);
  ProgressBar bar (!quiet);
  pipeline.setProgressCallback ([&bar] (std::size_t done, std::size_t total) { bar.update (done, total); });
  pcl::GraspEnvelopePipelineResult result;
  namespace apps = pcl::grasp_envelope::apps;
  pipeline.setCancelCallback (apps::interruptCallback ());
  const bool ok = pipeline.compute (*source, result);
  bar.close ();
  if (apps::interrupted ()) // before any output: the run's output set stays as it was
  {
    std::cerr << kProgram << ": interrupted; nothing written\n";
    return apps::kInterruptedExitCode;
  }
  for (const auto& lost : result.lost_frames)
    std::cerr << kProgram << ": frame " << lost.frame << " not fused: tracking lost it ("
              << pcl::trackingStatusName (lost.status) << "): " << lost.reason << "\n";
  if (!poses_out.empty () && !result.camera_poses.empty ())
  {
    std::vector<pcl::StampedPose> trajectory;
    for (std::size_t i = 0; i < result.camera_poses.size (); ++i)
      trajectory.push_back ({result.camera_timestamps[i], result.camera_poses[i]});
    std::string poses_error;
    if (!pcl::writeTUMPoses (poses_out, trajectory, &poses_error))
      return error (poses_error);
  }
  if (!ok)
    return error (pipeline.getLastError ()
                  + flagHint (pipeline.getFailedStep (), parameters, result,
                              vm.count ("depth-dir") && intrinsics_words.empty ()));

  // ------------------------------------------------------------------------ output
  auto t = std::chrono::steady_clock::now ();
  std::error_code ec;
  fs::create_directories (out_dir, ec);
  if (ec || !fs::is_directory (out_dir))
    return error ("cannot create the output directory " + out_dir + (ec ? ": " + ec.message () : ""));
  const std::string envelope_path = (fs::path (out_dir) / "envelope.json").string ();
  const std::string mesh_path = (fs::path (out_dir) / "mesh.ply").string ();
  const std::string screenshot_path = (fs::path (out_dir) / "screenshot.png").string ();

  pcl::GraspEnvelopeSet set;
  set.primitive = result.primitive;
  set.gripper = parameters.gripper;
  set.map_resolution = parameters.resolution;
  set.envelopes = result.envelopes;
  set.timing_ms.collision = result.collision_ms;
  set.timing_ms.box_search = result.box_search_ms;
  set.timing_ms.total = result.totalMs ();
  set.no_envelope_reason = result.reason;
  set.diagnosis = result.diagnosis;
  if (result.next_view_planned)
  {
    const pcl::NextBestViewResult& v = result.next_view;
    set.next_view.available = true;
    set.next_view.found = v.found;
    set.next_view.camera_to_map = v.best.camera_to_map;
    set.next_view.distance = v.best.radius;
    set.next_view.observed_cells = v.found ? v.best.observed : 0;
    set.next_view.blocking_cells = v.num_blocking_cells;
    set.next_view.unknown_occludes = result.next_view_unknown_occludes;
    set.next_view.reason = v.reason;
  }
  // The three files are one set: all new, or (on any failure) the old ones untouched.
  pcl::grasp_envelope::AtomicOutputSet outputs;
  if (!outputs.write (envelope_path, set.toJson (2, true) + "\n", &why))
    return error ("cannot write " + envelope_path + ": " + why);
  {
    // PLY has no "label" property: the file keeps positions and the instance colors.
    pcl::PolygonMesh file_mesh;
    pcl::PointCloud<pcl::PointXYZRGB> vertices;
    pcl::fromPCLPointCloud2 (result.mesh->cloud, vertices);
    pcl::toPCLPointCloud2 (vertices, file_mesh.cloud);
    file_mesh.polygons = result.mesh->polygons;
    if (!pcl::saveMesh (outputs.add (mesh_path), file_mesh, &why))
      return error ("cannot write " + mesh_path + ": " + why + "; the outputs in " + out_dir
                    + " are untouched");
  }
  result.stages.push_back (
    {"write", std::chrono::duration<double, std::milli> (std::chrono::steady_clock::now () - t).count ()});

  bool screenshot_written = false;
  if (!vm.count ("no-screenshot"))
  {
    t = std::chrono::steady_clock::now ();
#if PCL_GE_HAVE_VISUALIZATION
    if (!pcl::GraspEnvelopeVisualizer::isDisplayAvailable (&why))
      return error ("cannot render " + screenshot_path + ": " + why
                    + " (run under xvfb-run -a, or pass --no-screenshot); the outputs in " + out_dir
                    + " are untouched");
    pcl::GraspEnvelopeVisualizer viewer;
    viewer.setSceneMesh (result.mesh);
    viewer.setPrimitive (result.primitive);
    viewer.setGripper (parameters.gripper);
    viewer.setMapResolution (parameters.resolution);
    if (!viewer.setEnvelopes (result.envelopes) || !viewer.renderToFile (outputs.add (screenshot_path)))
      return error ("cannot render " + screenshot_path + "; the outputs in " + out_dir + " are untouched");
    screenshot_written = true;
#else
    return error ("this build has no viewer library (PCL visualization not found): pass --no-screenshot");
#endif
    result.stages.push_back (
      {"screenshot",
       std::chrono::duration<double, std::milli> (std::chrono::steady_clock::now () - t).count ()});
  }

  else
    outputs.removeOnCommit (screenshot_path); // an old screenshot would not show these envelopes
  if (!outputs.commit (&why))
    return error (why);

  if (!quiet)
  {
    printSummary (
      *source, result,
      std::chrono::duration<double, std::milli> (std::chrono::steady_clock::now () - t_start).count (),
      parameters.palm_unknown_occupied, parameters.fit_sample_grid, parameters.contact_inset);
    std::cout << "wrote " << envelope_path << ", " << mesh_path
              << (screenshot_written ? ", " + screenshot_path : "") << "\n";
  }
  return 0;
}
