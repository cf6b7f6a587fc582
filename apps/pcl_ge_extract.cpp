// pcl_ge_extract: grasp envelopes of a target in a scene cloud (paper Sec. III-C/D) from a
// collision map written by pcl_ge_precompute; envelope JSON (docs/envelope_json.md) on -o.
#include <pcl_grasp_envelope/common/atomic_file.h>
#include <pcl_grasp_envelope/common/pose_utils.h>
#include <pcl_grasp_envelope/envelope/collision_map.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_estimation.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_set.h>
#include <pcl_grasp_envelope/envelope/grasp_export.h>
#include <pcl_grasp_envelope/io/pcd_inspection.h>
#include <pcl_grasp_envelope/segmentation/target_primitive_fitting.h>

#include <pcl/ModelCoefficients.h>
#include <pcl/PointIndices.h>
#include <pcl/common/io.h>
#include <pcl/common/point_tests.h>
#include <pcl/conversions.h>
#include <pcl/filters/filter.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/segmentation/sac_segmentation.h>

#include <boost/program_options.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "common/program_options.h"

namespace po = boost::program_options;
using json = nlohmann::json;

namespace
{

const char* const kProgram = "pcl_ge_extract";

int
failWith (const std::string& message, int code = 1)
{
  std::cerr << kProgram << ": " << message << "\n";
  return code;
}

/** Reads whitespace- or comma-separated integer indices; false with the reason. */
bool
readIndices (const std::string& path, std::vector<int>& indices, std::string& why)
{
  std::ifstream in (path);
  if (!in)
  {
    why = "cannot open the target indices file " + path;
    return false;
  }
  std::string token;
  std::size_t line_count = 0;
  std::string line;
  while (std::getline (in, line))
  {
    ++line_count;
    for (char& c : line)
      if (c == ',')
        c = ' ';
    std::istringstream ls (line);
    while (ls >> token)
    {
      std::size_t used = 0;
      long long v = 0;
      try
      {
        v = std::stoll (token, &used);
      }
      catch (const std::exception&)
      {
        used = 0;
      }
      if (used != token.size ())
      {
        why = path + ":" + std::to_string (line_count) + ": '" + token + "' is not an integer index";
        return false;
      }
      if (v < 0 || v > std::numeric_limits<int>::max ())
      {
        why = path + ":" + std::to_string (line_count) + ": target index " + token + " is out of range";
        return false;
      }
      indices.push_back (static_cast<int> (v));
    }
  }
  return true;
}

/** The dominant plane of the finite points (the support surface), normal oriented towards the
 * sensor side (\a sensor lies on its positive side). False when there is no plane. */
bool
dominantPlaneNormal (const pcl::PointCloud<pcl::PointXYZL>& cloud, const Eigen::Vector3f& sensor,
                     Eigen::Vector3f& normal, std::size_t& inliers_out)
{
  pcl::PointCloud<pcl::PointXYZL>::Ptr finite (new pcl::PointCloud<pcl::PointXYZL>);
  for (const auto& p : cloud)
    if (std::isfinite (p.x) && std::isfinite (p.y) && std::isfinite (p.z))
      finite->push_back (p);
  if (finite->size () < 3)
    return false;
  pcl::SACSegmentation<pcl::PointXYZL> seg;
  seg.setOptimizeCoefficients (true);
  seg.setModelType (pcl::SACMODEL_PLANE);
  seg.setMethodType (pcl::SAC_RANSAC);
  seg.setDistanceThreshold (0.01);
  seg.setMaxIterations (200);
  seg.setInputCloud (finite);
  pcl::ModelCoefficients coefficients;
  pcl::PointIndices inliers;
  seg.segment (inliers, coefficients);
  if (inliers.indices.size () < 3 || coefficients.values.size () != 4)
    return false;
  normal = Eigen::Vector3f (coefficients.values[0], coefficients.values[1], coefficients.values[2]);
  if (!normal.allFinite () || normal.norm () < 1e-6f)
    return false;
  const float norm = normal.norm ();
  normal /= norm;
  const float offset = coefficients.values[3] / norm;
  if (normal.dot (sensor) + offset < 0.f)
    normal = -normal;
  inliers_out = inliers.indices.size ();
  return true;
}

} // namespace

int
main (int argc, char** argv)
{
  std::string scene_path, map_path, output, indices_path, primitive_name, gripper_name;
  std::string tsr_path, moveit_path;
  float standoff = 0.1f;
  std::vector<float> pose_values, axis_values, cone_values;
  long long target_label = -1;
  unsigned label_divisor = 1;
  int top = 1;
  float resolution = 0.f, cone_width = static_cast<float> (M_PI / 2.0);
  float contact_inset = pcl::GraspEnvelopeEstimation<pcl::PointXYZ>::kDefaultContactInset;
  bool unknown_free = false, check_approach = false;
  po::options_description opts ("pcl_ge_extract: grasp envelopes of a target in a scene cloud\n"
                                "usage: pcl_ge_extract SCENE.pcd --map MAP (--target-label L | "
                                "--target-indices FILE | --primitive-pose ...) -o OUT.json\n"
                                "Options");
  opts.add_options () ("help,h", "this help") (
    "scene", po::value (&scene_path),
    "scene cloud (PCD, map frame, metres); also the first positional argument") (
    "map", po::value (&map_path), "collision map written by pcl_ge_precompute (required)") (
    "target-label", po::value (&target_label), "target = points whose label field / label-divisor equals L") (
    "label-divisor", po::value (&label_divisor)->default_value (label_divisor),
    "divide labels by this first (10 for mOSD object ids)") (
    "target-indices", po::value (&indices_path),
    "file of target point indices (whitespace or comma separated)") (
    "primitive-pose", po::value (&pose_values)->multitoken (),
    "x y z qx qy qz qw: primitive pose in the map frame") (
    "axis", po::value (&axis_values)->multitoken (),
    "x y z: primitive axis when no pose is given (default: normal of the dominant plane, towards the "
    "sensor)") ("primitive", po::value (&primitive_name), "cylinder | sphere (checked against the map)") (
    "gripper", po::value (&gripper_name), "gripper preset or JSON file (checked against the map)") (
    "resolution", po::value (&resolution), "expected map resolution, metres (checked against the map)") (
    "top", po::value (&top)->default_value (top),
    "number of envelopes (N ≥ 1)") ("cone", po::value (&cone_values)->multitoken (),
                                    "x y z: keep approach directions within a cone around this direction") (
    "cone-width", po::value (&cone_width)->default_value (cone_width),
    "full cone width, radians (the JSON's approach_cone holds the half-angle, width / 2)") (
    "contact-inset", po::value (&contact_inset)->default_value (contact_inset, "0.003"),
    "a target point certifies contact only this deep inside a closing finger, metres (raise it when "
    "the poses or the depth are less certain; below half the finger's smallest dimension)") (
    "unknown-free", po::bool_switch (&unknown_free),
    "OPTIMISTIC: treat unobserved space (behind the observed surfaces, seen from the viewpoint) as free "
    "for the palm and the fingers (default: occupied for both)") (
    "output,o", po::value (&output), "envelope JSON file to write (required; '-' for stdout)") (
    "check-approach", po::bool_switch (&check_approach),
    "a posture is valid only when its straight approach from the pre-grasp pose is free (needs a map "
    "built with pcl_ge_precompute --approach-standoff)") (
    "tsr", po::value (&tsr_path), "also write the envelopes as TSR chains (JSON, docs/tsr_format.md)") (
    "moveit-yaml", po::value (&moveit_path),
    "also write a MoveIt-style grasp list (YAML, docs/moveit_grasps_format.md)") (
    "standoff", po::value (&standoff)->default_value (standoff),
    "pre-grasp stand-off and retreat distance along the approach axis, metres (--moveit-yaml; with "
    "--check-approach the default is the map's approach stand-off)");
  po::positional_options_description pos;
  pos.add ("scene", 1);
  po::variables_map vm;
  if (!pcl::grasp_envelope::apps::parseCommandLine (kProgram, argc, argv, opts, vm, &pos))
    return pcl::grasp_envelope::apps::kUsageError;
  if (vm.count ("help"))
  {
    std::cout << opts << "\n";
    return 0;
  }
  if (scene_path.empty ())
    return failWith ("a scene PCD is required (first argument or --scene)", 2);
  if (map_path.empty ())
    return failWith ("--map FILE is required", 2);
  if (output.empty ())
    return failWith ("-o FILE is required", 2);
  const int target_modes = (vm.count ("target-label") ? 1 : 0) + (vm.count ("target-indices") ? 1 : 0);
  if (target_modes > 1)
    return failWith ("give either --target-label or --target-indices, not both", 2);
  if (target_modes == 0 && !vm.count ("primitive-pose"))
    return failWith ("no target: give --target-label, --target-indices or --primitive-pose", 2);
  pcl::grasp_envelope::apps::OptionChecks check (kProgram);
  check.integerAtLeast ("top", top, 1);
  check.integerAtLeast ("label-divisor", label_divisor, 1);
  if (vm.count ("primitive-pose"))
    check.count ("primitive-pose", pose_values, 7, "x y z qx qy qz qw");
  if (vm.count ("axis") && check.count ("axis", axis_values, 3, "x y z"))
    check.nonZeroVector ("axis", axis_values);
  if (vm.count ("cone") && check.count ("cone", cone_values, 3, "x y z"))
    check.nonZeroVector ("cone", cone_values);
  check.finiteRange ("cone-width", cone_width, 0.0, 2.0 * M_PI);
  if (vm.count ("resolution"))
    check.positive ("resolution", resolution);
  check.existingFile ("scene", scene_path);
  check.existingFile ("map", map_path);
  check.existingFile ("target-indices", indices_path);
  std::vector<std::pair<std::string, std::string>> inputs
    = {{"scene", scene_path}, {"map", map_path}, {"target-indices", indices_path}};
  if (std::filesystem::is_regular_file (gripper_name))
    inputs.emplace_back ("gripper", gripper_name);
  check.outputDiffers ("output", output, inputs);
  check.nonNegative ("standoff", standoff);
  check.nonNegative ("contact-inset", contact_inset);
  check.outputDiffers ("tsr", tsr_path, inputs);
  check.outputDiffers ("moveit-yaml", moveit_path, inputs);
  for (const auto& [name, path] :
       {std::make_pair ("tsr", tsr_path), std::make_pair ("moveit-yaml", moveit_path)})
    if (!path.empty () && path != "-" && pcl::grasp_envelope::apps::samePath (path, output))
      check.error (std::string ("--") + name + " must not be the -o file");
  if (!check.ok ())
    return check.fail ();
  if (vm.count ("target-label")
      && (target_label < 0 || target_label > std::numeric_limits<std::uint32_t>::max ()))
    return failWith (
      "--target-label must be a non-negative 32-bit label (got " + std::to_string (target_label) + ")", 2);

  const auto t_start = std::chrono::steady_clock::now ();
  // The map: its gripper, grid and resolution define the extraction; options only check it.
  auto map = std::make_shared<pcl::CollisionMap> ();
  if (!map->load (map_path))
    return failWith ("cannot use the collision map " + map_path + ": " + map->getLastError ());
  pcl::GripperModel gripper = map->getGripper ();
  if (!gripper_name.empty () && !gripper.loadPresetOrFile (gripper_name))
    return failWith (gripper.getLastError ());
  {
    const float limit = gripper.maxContactInset ();
    if (contact_inset >= limit)
      return failWith ("--contact-inset must be below half the smallest finger dimension of the gripper "
                         + gripper.getName () + " (" + std::to_string (limit) + " m; got "
                         + std::to_string (contact_inset) + ")",
                       2);
  }
  std::string why;
  pcl::GraspEnvelopePrimitive primitive = map->getPrimitive ();
  if (!primitive_name.empty ())
  {
    pcl::PrimitiveShape type;
    if (!pcl::parsePrimitiveShape (primitive_name, type))
      return failWith ("--primitive must be cylinder or sphere (got " + primitive_name + ")", 2);
    if (type != primitive.getType ())
      return failWith ("the collision map " + map_path + " was built for a " + primitive.getTypeName ()
                       + " primitive, not a " + primitive_name);
  }
  if (check_approach && !vm["standoff"].defaulted () && standoff > map->getApproachStandoff () + 1e-6f)
    std::cerr << kProgram << ": WARNING: --standoff " << standoff
              << " m exceeds the map's checked approach of " << map->getApproachStandoff ()
              << " m; the pre-grasp poses lie beyond what was checked\n";
  if (check_approach && vm["standoff"].defaulted ())
    standoff = map->getApproachStandoff (); // the pre-grasp poses where the checked approach starts
  if (check_approach && !map->hasApproach ())
    return failWith ("--check-approach needs a collision map with approach footprints; " + map_path
                       + " has none (build it with pcl_ge_precompute --approach-standoff D)",
                     2);
  if (!map->isCompatible (gripper, primitive, vm.count ("resolution") ? resolution : map->getResolution (),
                          &why))
    return failWith ("the collision map " + map_path + " does not match: " + why);
  const double map_ms
    = std::chrono::duration<double, std::milli> (std::chrono::steady_clock::now () - t_start).count ();

  // The scene: label field used when present.
  pcl::PCLPointCloud2 blob;
  if (!std::filesystem::is_regular_file (scene_path))
    return failWith ("the scene " + scene_path + " does not exist or is not a file");
  // Header first: PCDReader::read can crash on a file whose header is not a PCD header, and
  // readHeader accepts such a file as a cloud without fields or points.
  pcl::PCDFileInfo info;
  if (!pcl::readPCDFileInfo (scene_path, info, &why))
    return failWith ("cannot read the scene " + scene_path + " as PCD: " + why);
  auto has_field = [&] (const char* name)
  { return std::find (info.fields.begin (), info.fields.end (), name) != info.fields.end (); };
  if (!has_field ("x") || !has_field ("y") || !has_field ("z"))
    return failWith ("the scene " + scene_path + " is not a PCD point cloud with x/y/z fields (fields: '"
                     + info.fieldString () + "')");
  const bool has_label = has_field ("label");
  if (vm.count ("target-label") && !has_label)
    return failWith ("--target-label given but the scene " + scene_path + " has no 'label' field");
  // The cloud is read as PointXYZL: PCL's conversion leaves a field of another type at 0 (with
  // only a "Failed to find match" line), which would put phantom points at the origin.
  for (const char* name : {"x", "y", "z"})
  {
    const int i = info.fieldIndex (name);
    if (info.datatypes[i] != pcl::PCLPointField::FLOAT32 || info.counts[i] != 1)
      return failWith (
        "the scene's field '" + std::string (name) + "' is " + pcl::pcdDatatypeName (info.datatypes[i])
        + (info.counts[i] != 1 ? " with COUNT " + std::to_string (info.counts[i]) : std::string ())
        + "; x, y and z must be float32 (TYPE F, SIZE 4, COUNT 1)");
  }
  if (vm.count ("target-label"))
  {
    const int i = info.fieldIndex ("label");
    if (info.datatypes[i] != pcl::PCLPointField::UINT32 || info.counts[i] != 1)
      return failWith ("the scene's field 'label' is " + pcl::pcdDatatypeName (info.datatypes[i])
                       + "; --target-label needs an unsigned 32-bit label field (TYPE U, SIZE 4, COUNT 1)");
  }
  if (!pcl::checkPCDFileData (info, 0, &why))
    return failWith ("the scene " + scene_path + " is not usable: " + why);
  auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZL>> ();
  if (static_cast<std::size_t> (info.width) * info.height > 0)
  {
    try
    {
      if (pcl::io::loadPCDFile (scene_path, blob) < 0)
        return failWith ("cannot read the scene " + scene_path + " as PCD (bad or truncated data)");
    }
    catch (const std::exception& e)
    {
      return failWith ("cannot read the scene " + scene_path + ": " + e.what ());
    }
    if (blob.data.size () < static_cast<std::size_t> (blob.row_step) * blob.height)
      return failWith ("the scene " + scene_path + " is truncated");
    pcl::fromPCLPointCloud2 (blob, *cloud);
  }
  // An empty or all-invalid scene, or points far beyond any scene in metres (a point at 1e30
  // would move the primitive placed on its target's centroid off to 1e27 m).
  constexpr float kMaxCoordinate = 1e5f; // metres
  std::size_t finite_points = 0;
  for (std::size_t i = 0; i < cloud->size (); ++i)
  {
    const auto& p = (*cloud)[i];
    if (!pcl::isFinite (p))
      continue;
    ++finite_points;
    if (std::abs (p.x) > kMaxCoordinate || std::abs (p.y) > kMaxCoordinate || std::abs (p.z) > kMaxCoordinate)
      return failWith ("point " + std::to_string (i) + " of the scene " + scene_path + " lies at ("
                       + pcl::grasp_envelope::apps::formatValue (p.x) + ", "
                       + pcl::grasp_envelope::apps::formatValue (p.y) + ", "
                       + pcl::grasp_envelope::apps::formatValue (p.z) + "), more than "
                       + pcl::grasp_envelope::apps::formatValue (kMaxCoordinate)
                       + " m from the origin: the scene must be in metres around the robot");
  }
  if (cloud->empty ())
    return failWith ("the scene " + scene_path + " has no points");
  if (finite_points == 0)
    return failWith ("the scene " + scene_path + " has no finite points (all "
                     + std::to_string (cloud->size ()) + " are NaN or infinite)");
  Eigen::Vector3f sensor = cloud->sensor_origin_.head<3> ();
  if (!sensor.allFinite ())
    sensor.setZero ();

  std::vector<int> target_indices;
  if (!indices_path.empty () && !readIndices (indices_path, target_indices, why))
    return failWith (why);
  if (!indices_path.empty () && target_indices.empty ())
    return failWith ("the target indices file " + indices_path + " lists no index");
  if (vm.count ("target-label"))
  {
    std::size_t n = 0;
    std::vector<std::uint32_t> present;
    for (const auto& p : *cloud)
    {
      const std::uint32_t l = p.label / label_divisor;
      n += l == static_cast<std::uint32_t> (target_label);
      if (present.size () < 20 && std::find (present.begin (), present.end (), l) == present.end ())
        present.push_back (l);
    }
    if (n == 0)
    {
      std::sort (present.begin (), present.end ());
      std::string list;
      for (const std::uint32_t l : present)
        list += (list.empty () ? "" : ", ") + std::to_string (l);
      return failWith ("no point of the scene " + scene_path + " has the target label "
                       + std::to_string (target_label) + " (label / " + std::to_string (label_divisor)
                       + "; labels present: " + list + (present.size () == 20 ? ", ..." : "") + ")");
    }
  }
  for (const int idx : target_indices)
    if (static_cast<std::size_t> (idx) >= cloud->size ())
      return failWith ("target index " + std::to_string (idx) + " is out of range (the scene has "
                       + std::to_string (cloud->size ()) + " points)");

  std::string reason;

  // The primitive pose: given, or centred on the target's centroid.
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity ();
  bool have_pose = false;
  // The target's finite points, for its fitted solid (the hidden side).
  std::vector<Eigen::Vector3f> target_points;
  if (vm.count ("target-label"))
  {
    for (const auto& p : *cloud)
      if (p.label / label_divisor == static_cast<std::uint32_t> (target_label) && pcl::isFinite (p))
        target_points.push_back (p.getVector3fMap ());
  }
  else
    for (const int idx : target_indices)
      if (pcl::isFinite ((*cloud)[idx]))
        target_points.push_back ((*cloud)[idx].getVector3fMap ());
  if (!pose_values.empty ())
  {
    std::array<float, 7> v;
    std::copy (pose_values.begin (), pose_values.end (), v.begin ());
    if (!pcl::poseFromVector (v, pose, &why))
      return failWith ("--primitive-pose: " + why);
    have_pose = true;
  }
  else
  {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero ();
    std::size_t count = 0;
    auto add = [&] (const pcl::PointXYZL& p)
    {
      if (std::isfinite (p.x) && std::isfinite (p.y) && std::isfinite (p.z))
      {
        sum += p.getVector3fMap ().cast<double> ();
        ++count;
      }
    };
    if (vm.count ("target-label"))
    {
      for (const auto& p : *cloud)
        if (p.label / label_divisor == static_cast<std::uint32_t> (target_label))
          add (p);
    }
    else
      for (const int idx : target_indices)
        add ((*cloud)[idx]);
    if (count == 0)
      return failWith ("the target has no finite points in the scene, so no primitive can be placed on it");
    else
    {
      const Eigen::Vector3f centroid = (sum / static_cast<double> (count)).cast<float> ();
      Eigen::Vector3f axis;
      if (!axis_values.empty ())
      {
        axis = Eigen::Vector3f (axis_values[0], axis_values[1], axis_values[2]);
        if (!axis.allFinite () || axis.norm () < 1e-6f)
          return failWith ("--axis must be a non-zero finite vector");
      }
      else
      {
        std::size_t inliers = 0;
        if (!dominantPlaneNormal (*cloud, sensor, axis, inliers))
          return failWith ("no dominant plane found in the scene to orient the primitive; give --axis x y z");
        std::cerr << kProgram << ": axis = support plane normal (" << axis.x () << ", " << axis.y () << ", "
                  << axis.z () << "), " << inliers << " inliers\n";
      }
      pose = pcl::makePrimitivePose (centroid, axis.normalized ());
      have_pose = true;
      std::cerr << kProgram << ": primitive centred on the target centroid (" << centroid.x () << ", "
                << centroid.y () << ", " << centroid.z () << ") of " << count << " points\n";
    }
  }

  pcl::GraspEnvelopeEstimation<pcl::PointXYZL> estimation;
  std::vector<pcl::GraspEnvelope> envelopes;
  if (have_pose)
  {
    primitive.setPose (pose);
    estimation.setInputCloud (cloud);
    if (vm.count ("target-label"))
      estimation.setTargetLabel (static_cast<std::uint32_t> (target_label), label_divisor);
    else
      estimation.setTargetIndices (target_indices); // empty with a pose only: no target (empty result)
    estimation.setPrimitive (primitive);
    estimation.setCollisionMap (map);
    estimation.setGripper (gripper);
    estimation.setMaxEnvelopes (static_cast<std::size_t> (top));
    estimation.setUnknownPolicy (!unknown_free, !unknown_free);
    if (!estimation.setContactInset (contact_inset))
      return failWith ("--contact-inset: " + estimation.getLastError (), 2);
    estimation.setCheckApproach (check_approach);
    if (!cone_values.empty ())
      estimation.setApproachCone (Eigen::Vector3f (cone_values[0], cone_values[1], cone_values[2]),
                                  0.5f * cone_width);
    // The target's fitted solid stands for its hidden side (unknown cells in its own shadow).
    if (!unknown_free && target_points.size () >= 10)
    {
      auto target_cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZ>> ();
      for (const auto& p : target_points)
        target_cloud->push_back (pcl::PointXYZ (p.x (), p.y (), p.z ()));
      pcl::TargetPrimitiveFitting<pcl::PointXYZ> fit;
      fit.setInputCloud (target_cloud);
      fit.setUpVector (pose.linear ().col (2));
      fit.setShape (primitive.getType () == pcl::PrimitiveShape::SPHERE
                      ? pcl::TargetPrimitiveFitting<pcl::PointXYZ>::ShapeChoice::SPHERE
                      : pcl::TargetPrimitiveFitting<pcl::PointXYZ>::ShapeChoice::CYLINDER);
      pcl::TargetPrimitive fitted;
      if (fit.compute (fitted))
      {
        estimation.setTargetShape (fitted.shape, fitted.pose, fitted.radius, fitted.height);
        std::cerr << kProgram << ": target " << pcl::primitiveShapeName (fitted.shape) << " fitted, radius "
                  << fitted.radius << " m, height " << fitted.height << " m (stands for its hidden side)\n";
      }
      else
        std::cerr << kProgram << ": no " << primitive.getTypeName ()
                  << " fits the target; its hidden side stays unknown (" << fit.getLastError () << ")\n";
    }
    if (!estimation.compute (envelopes))
      return failWith (estimation.getLastError ());
    reason = estimation.getNoEnvelopeReason ();
  }

  const auto& t = estimation.getTiming ();
  pcl::GraspEnvelopeSet result;
  result.primitive = primitive;
  result.gripper = gripper;
  result.map_resolution = map->getResolution ();
  result.envelopes = envelopes;
  result.timing_ms.collision = t.collision_ms;
  result.timing_ms.box_search = t.box_search_ms;
  result.timing_ms.total = t.total_ms;
  result.no_envelope_reason = reason;
  result.diagnosis = estimation.getDiagnosis ();
  // The GraspEnvelopeSet document, plus what this program knows beyond it.
  json out = json::parse (result.toJson ());
  out["scene"] = scene_path;
  out["valid_samples"] = estimation.getValidCount ();
  out["timing_ms"]["map_load"] = map_ms;
  out["timing_ms"]["voxelization"] = t.voxelization_ms;
  out["timing_ms"]["cells"] = t.cells_ms;
  if (check_approach)
  {
    out["timing_ms"]["approach"] = t.approach_ms;
    out["approach_standoff"] = map->getApproachStandoff ();
  }

  const std::string text = out.dump (2) + "\n";
  // The envelope file and the planner exports as one set: all of them are new, or (a write
  // failed) all keep their old contents.
  pcl::grasp_envelope::AtomicOutputSet outputs;
  if (output != "-" && !outputs.write (output, text, &why))
    return failWith ("cannot write " + output + ": " + why);
  if (!tsr_path.empty () && !outputs.write (tsr_path, pcl::taskSpaceRegionsJson (envelopes, gripper), &why))
    return failWith ("--tsr: cannot write " + tsr_path + ": " + why);
  if (!moveit_path.empty ())
  {
    pcl::MoveItGraspOptions moveit;
    moveit.standoff = standoff;
    moveit.retreat = standoff;
    moveit.min_approach = std::min (moveit.min_approach, standoff);
    moveit.min_retreat = std::min (moveit.min_retreat, standoff);
    if (!outputs.write (moveit_path, pcl::moveitGraspsYaml (envelopes, gripper, moveit), &why))
      return failWith ("--moveit-yaml: cannot write " + moveit_path + ": " + why);
  }
  if (!outputs.commit (&why))
    return failWith ("cannot write the outputs: " + why);
  if (output == "-")
    std::cout << text;
  std::cerr << kProgram << ": " << envelopes.size () << " envelope(s)";
  if (!envelopes.empty ())
    std::cerr << ", best quality " << envelopes.front ().quality;
  if (!reason.empty ())
    std::cerr << " (" << reason << ")";
  std::cerr << "; collision " << t.collision_ms << " ms";
  if (check_approach)
    std::cerr << " (approach check " << t.approach_ms << " ms, stand-off " << map->getApproachStandoff ()
              << " m)";
  std::cerr << ", box search " << t.box_search_ms << " ms\n";
  if (estimation.getDiagnosis ().available)
    std::cerr << kProgram << ": " << estimation.getDiagnosis ().summary () << "\n";
  if (unknown_free)
    std::cerr << kProgram
              << ": WARNING: --unknown-free: unobserved space was treated as FREE for the palm and "
                 "the fingers; these envelopes may collide with what the sensor did not see\n";
  else
    std::cerr << kProgram << ": unobserved space treated as occupied for the palm and the fingers\n";
  return 0;
}
