// pcl_ge_precompute: builds the collision map of a grasp envelope primitive for a gripper
// (paper Sec. III-B) and writes it to a binary file for pcl_ge_extract.
#include <pcl_grasp_envelope/envelope/collision_map.h>

#include <pcl/exceptions.h>

#include <boost/program_options.hpp>

#include <chrono>
#include <filesystem>
#include <iostream>

#include "common/interrupt.h"
#include "common/program_options.h"

namespace po = boost::program_options;

int
main (int argc, char** argv)
{
  // Ctrl-C / SIGTERM from here on: the work stops at its next check, nothing is written
  pcl::grasp_envelope::apps::installInterruptHandlers ();
  std::string gripper_name = "velvet_fingers", primitive_name = "cylinder", output;
  float resolution = 0.01f, radial_min = 0.1f, radial_max = 0.3f, height_min = -0.1f, height_max = 0.1f;
  float theta_min = 0.f, theta_max = static_cast<float> (M_PI / 2.0), approach_standoff = 0.f;
  int radial_samples = 15, angular_samples = 100, height_samples = 7;
  double budget_mb = 0.0;
  po::options_description opts ("pcl_ge_precompute: collision map of a grasp envelope primitive\nOptions");
  opts.add_options () ("help,h",
                       "this help") ("gripper", po::value (&gripper_name)->default_value (gripper_name),
                                     "gripper preset (velvet_fingers, parallel_jaw) or gripper JSON file") (
    "primitive", po::value (&primitive_name)->default_value (primitive_name),
    "cylinder | sphere") ("resolution", po::value (&resolution)->default_value (resolution),
                          "cell size R in metres (e.g. 0.01 or 0.005)") (
    "radial-samples", po::value (&radial_samples)->default_value (radial_samples),
    "samples of d (cylinder) or r (sphere)") (
    "radial-min", po::value (&radial_min)->default_value (radial_min), "smallest d / r, metres") (
    "radial-max", po::value (&radial_max)->default_value (radial_max), "largest d / r, metres") (
    "angular-samples", po::value (&angular_samples)->default_value (angular_samples),
    "samples of alpha / phi over [0, 2 pi)") ("height-samples",
                                              po::value (&height_samples)->default_value (height_samples),
                                              "samples of h (cylinder) or theta (sphere)") (
    "height-min", po::value (&height_min)->default_value (height_min), "cylinder: lowest h, metres") (
    "height-max", po::value (&height_max)->default_value (height_max), "cylinder: highest h, metres") (
    "theta-min", po::value (&theta_min)->default_value (theta_min), "sphere: smallest inclination, radians") (
    "theta-max", po::value (&theta_max)->default_value (theta_max), "sphere: largest inclination, radians") (
    "memory-budget-mb", po::value (&budget_mb)->default_value (budget_mb),
    "memory the precomputation may use, MiB (0: the default budget, 4096 or PCL_GE_MEMORY_BUDGET_MB)") (
    "output,o", po::value (&output), "collision map file to write (required)") (
    "approach-standoff", po::value (&approach_standoff)->default_value (approach_standoff),
    "also store approach footprints: palm and fingers swept back along -z by this many metres, for "
    "pcl_ge_extract --check-approach (0: none)");
  po::variables_map vm;
  if (!pcl::grasp_envelope::apps::parseCommandLine ("pcl_ge_precompute", argc, argv, opts, vm))
    return pcl::grasp_envelope::apps::kUsageError;
  if (vm.count ("help"))
  {
    std::cout << opts << "\n";
    return 0;
  }
  if (output.empty ())
  {
    std::cerr << "pcl_ge_precompute: -o FILE is required\n";
    return 2;
  }
  pcl::grasp_envelope::apps::OptionChecks check ("pcl_ge_precompute");
  // Cells beyond 10 cm are coarser than the gripper itself.
  if (check.positive ("resolution", resolution))
    check.finiteRange ("resolution", resolution, 1e-4, 0.1);
  check.finiteRange ("memory-budget-mb", budget_mb, 0.0, 1e9);
  check.nonNegative ("approach-standoff", approach_standoff);
  check.integerRange ("radial-samples", radial_samples, 1, 100000);
  check.integerRange ("angular-samples", angular_samples, 1, 100000);
  check.integerRange ("height-samples", height_samples, 1, 100000);
  if (std::filesystem::is_regular_file (gripper_name))
    check.outputDiffers ("output", output, {{"gripper", gripper_name}});
  if (!check.ok ())
    return check.fail ();
  pcl::GripperModel gripper;
  if (!gripper.loadPresetOrFile (gripper_name))
  {
    std::cerr << "pcl_ge_precompute: " << gripper.getLastError () << "\n";
    return 1;
  }
  if (!(resolution > 0.f) || !std::isfinite (resolution))
  {
    std::cerr << "pcl_ge_precompute: --resolution must be positive (got " << resolution << ")\n";
    return 1;
  }
  pcl::GraspEnvelopePrimitive primitive;
  try
  {
    if (radial_samples <= 0 || angular_samples <= 0 || height_samples <= 0)
      throw pcl::BadArgumentException (
        "grid sizes must be positive (radial " + std::to_string (radial_samples) + ", angular "
          + std::to_string (angular_samples) + ", height " + std::to_string (height_samples) + ")",
        __FILE__, "main", __LINE__);
    if (primitive_name == "cylinder")
      primitive = pcl::GraspEnvelopePrimitive::cylinder (
        radial_min, radial_max, radial_samples, angular_samples, height_min, height_max, height_samples);
    else if (primitive_name == "sphere")
      primitive = pcl::GraspEnvelopePrimitive::sphere (radial_min, radial_max, radial_samples,
                                                       angular_samples, theta_min, theta_max, height_samples);
    else
    {
      std::cerr << "pcl_ge_precompute: --primitive must be cylinder or sphere (got " << primitive_name
                << ")\n";
      return 1;
    }
  }
  catch (const pcl::PCLException& e)
  {
    std::cerr << "pcl_ge_precompute: " << e.detailedMessage () << "\n";
    return 1;
  }

  pcl::CollisionMapPrecompute pre;
  pre.setGripper (gripper);
  pre.setPrimitive (primitive);
  pre.setResolution (resolution);
  pre.setApproachStandoff (approach_standoff);
  pre.setMemoryBudget (static_cast<std::size_t> (budget_mb * 1024.0 * 1024.0));
  pre.setProgressCallback (
    [] (int done, int total)
    {
      if (done == total || done % 10 == 0)
        std::cerr << "\rpcl_ge_precompute: posture " << done << " / " << total << std::flush;
    });
  const auto t0 = std::chrono::steady_clock::now ();
  pcl::CollisionMap map;
  namespace apps = pcl::grasp_envelope::apps;
  pre.setCancelCallback (apps::interruptCallback ());
  if (!pre.compute (map) || apps::interrupted ())
  {
    if (apps::interrupted ())
    {
      std::cerr << "\npcl_ge_precompute: interrupted; " << output << " not written\n";
      return apps::kInterruptedExitCode;
    }
    std::cerr << "\npcl_ge_precompute: precomputation failed: " << pre.getLastError () << "\n";
    return 1;
  }
  const double seconds = std::chrono::duration<double> (std::chrono::steady_clock::now () - t0).count ();
  std::cerr << "\n";
  std::string error;
  if (!map.save (output, &error))
  {
    std::cerr << "pcl_ge_precompute: " << error << "\n";
    return 1;
  }
  std::cout << "gripper " << gripper.getName () << ", primitive " << primitive.getParameterSignature ()
            << "\nresolution " << resolution << " m, reach radius " << map.getReachRadius () << " m, "
            << map.getKeyCount () << " keys, " << map.getEntryCount () << " (posture, step) entries\n"
            << "precompute " << seconds << " s, memory " << map.getMemoryBytes () / 1048576.0 << " MiB, file "
            << std::filesystem::file_size (output) / 1048576.0 << " MiB -> " << output << "\n";
  return 0;
}
