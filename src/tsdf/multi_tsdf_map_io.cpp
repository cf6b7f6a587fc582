// MultiTSDFMap files: map.json (format kFormat) beside one SparseTSDFVolume file per map.
#include <pcl_grasp_envelope/common/error.h>
#include <pcl_grasp_envelope/tsdf/multi_tsdf_map_io.h>

#include <pcl/exceptions.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>

namespace
{

namespace fs = std::filesystem;
using pcl::grasp_envelope::reportError;

// Version 3: each instance may name a file of its measured points (MeasuredPointSet) and the
// map records their spacing. Version 2: the volumes are .tsdf version 2 (evidence and per-voxel
// free space). Folders of versions 1 and 2 still load, without measured points.
constexpr const char* kFormat = "pcl_grasp_envelope/multi_tsdf_map/3";
constexpr const char* kFormatV2 = "pcl_grasp_envelope/multi_tsdf_map/2";
constexpr const char* kFormatV1 = "pcl_grasp_envelope/multi_tsdf_map/1";

nlohmann::json
volumeParametersToJson (const pcl::SparseTSDFVolumeParameters& p)
{
  return {{"voxel_size", p.voxel_size},
          {"truncation_distance", p.truncation_distance},
          {"max_weight", p.max_weight},
          {"use_color", p.use_color},
          {"depth_weighting", p.depth_weighting},
          {"min_depth", p.min_depth},
          {"max_depth", p.max_depth},
          {"track_free_space", p.track_free_space}};
}

pcl::SparseTSDFVolumeParameters
volumeParametersFromJson (const nlohmann::json& j)
{
  pcl::SparseTSDFVolumeParameters p;
  p.voxel_size = j.at ("voxel_size").get<float> ();
  p.truncation_distance = j.at ("truncation_distance").get<float> ();
  p.max_weight = j.at ("max_weight").get<float> ();
  p.use_color = j.at ("use_color").get<bool> ();
  p.depth_weighting = j.at ("depth_weighting").get<bool> ();
  p.min_depth = j.at ("min_depth").get<float> ();
  p.max_depth = j.at ("max_depth").get<float> ();
  p.track_free_space = j.at ("track_free_space").get<bool> ();
  return p;
}

} // namespace

bool
pcl::saveMultiTSDFMap (const MultiTSDFMap& map, const std::string& directory, std::string* error)
{
  constexpr const char* kWhere = "pcl::saveMultiTSDFMap";
  std::error_code ec;
  fs::create_directories (directory, ec);
  if (ec)
    return reportError (kWhere, "cannot create directory " + directory + ": " + ec.message (), error);
  const MultiTSDFMapParameters& p = map.getParameters ();
  nlohmann::json j;
  j["format"] = kFormat;
  j["background_parameters"] = volumeParametersToJson (p.background);
  j["instance_parameters"] = volumeParametersToJson (p.instance);
  j["label_mode"]
    = p.label_mode == InstanceLabelMode::CONSISTENT_IDS ? "consistent_ids" : "per_frame_segments";
  j["background_label"] = p.background_label;
  j["min_association_iou"] = p.min_association_iou;
  j["association_depth_tolerance"] = p.association_depth_tolerance;
  j["min_segment_pixels"] = p.min_segment_pixels;
  j["measured_point_spacing"] = p.measured_point_spacing;
  j["next_id"] = map.getNextInstanceId ();
  j["background"] = "background.tsdf";
  j["instances"] = nlohmann::json::array ();
  auto save_volume = [&] (const SparseTSDFVolume& volume, const std::string& file)
  {
    if (volume.save ((fs::path (directory) / file).string ()))
      return true;
    if (error)
      *error = volume.getLastError (); // already logged by SparseTSDFVolume::save
    return false;
  };
  if (!save_volume (map.getBackground (), "background.tsdf"))
    return false;
  for (const std::uint32_t id : map.getInstanceIds ())
  {
    const ObjectInstance& instance = *map.getInstance (id);
    const std::string file = "instance_" + std::to_string (id) + ".tsdf";
    if (!save_volume (*instance.volume, file))
      return false;
    nlohmann::json e;
    e["id"] = id;
    e["file"] = file;
    if (!instance.measured_points.empty ())
    {
      const std::string points_file = "instance_" + std::to_string (id) + ".points";
      if (!instance.measured_points.save ((fs::path (directory) / points_file).string (), error))
        return false;
      e["points"] = points_file;
    }
    e["class_votes"] = instance.class_votes;
    e["observations"] = instance.observations;
    e["observed_pixels"] = instance.observed_pixels;
    if (!instance.point_bounds.isEmpty ())
      e["point_bounds"] = {instance.point_bounds.min ().x (), instance.point_bounds.min ().y (),
                           instance.point_bounds.min ().z (), instance.point_bounds.max ().x (),
                           instance.point_bounds.max ().y (), instance.point_bounds.max ().z ()};
    j["instances"].push_back (e);
  }
  const fs::path json_path = fs::path (directory) / "map.json";
  const fs::path tmp = json_path.string () + ".tmp";
  {
    std::ofstream out (tmp);
    out << j.dump (2) << "\n";
    if (!out)
      return reportError (kWhere, "cannot write " + tmp.string (), error);
  }
  fs::rename (tmp, json_path, ec);
  if (ec)
    return reportError (kWhere, "cannot rename " + tmp.string () + ": " + ec.message (), error);
  return true;
}

bool
pcl::loadMultiTSDFMap (const std::string& directory, MultiTSDFMap& map, std::string* error)
{
  auto fail
    = [&] (const std::string& reason) { return reportError ("pcl::loadMultiTSDFMap", reason, error); };
  // For failures the failing part has logged already.
  auto pass_on = [&] (const std::string& reason)
  {
    if (error)
      *error = reason;
    return false;
  };
  const fs::path json_path = fs::path (directory) / "map.json";
  std::ifstream in (json_path);
  if (!in)
    return fail ("cannot open " + json_path.string ());
  try
  {
    nlohmann::json j;
    in >> j;
    const std::string format = j.value ("format", std::string ());
    if (format != kFormat && format != kFormatV2 && format != kFormatV1)
      return fail (json_path.string () + " is not a " + std::string (kFormat) + " (or " + kFormatV2 + ", "
                   + kFormatV1 + ") file");
    MultiTSDFMapParameters p;
    p.background = volumeParametersFromJson (j.at ("background_parameters"));
    p.instance = volumeParametersFromJson (j.at ("instance_parameters"));
    const std::string mode = j.at ("label_mode").get<std::string> ();
    if (mode != "consistent_ids" && mode != "per_frame_segments")
      return fail ("unknown label_mode '" + mode + "' in " + json_path.string ());
    p.label_mode
      = mode == "consistent_ids" ? InstanceLabelMode::CONSISTENT_IDS : InstanceLabelMode::PER_FRAME_SEGMENTS;
    p.background_label = j.at ("background_label").get<std::uint32_t> ();
    p.min_association_iou = j.at ("min_association_iou").get<float> ();
    p.association_depth_tolerance = j.at ("association_depth_tolerance").get<float> ();
    p.min_segment_pixels = j.at ("min_segment_pixels").get<std::size_t> ();
    if (j.contains ("measured_point_spacing"))
      p.measured_point_spacing = j.at ("measured_point_spacing").get<float> ();
    // Built aside and swapped in at the end, so that a failure leaves \a map as it was.
    std::unique_ptr<MultiTSDFMap> staged;
    try
    {
      staged = std::make_unique<MultiTSDFMap> (p);
    }
    catch (const pcl::PCLException& e)
    {
      return fail (std::string ("invalid parameters in map.json: ") + e.what ());
    }
    // Each volume is read into a volume built with the map's parameters (its thread count,
    // one per instance map), then checked against map.json.
    auto read_volume = [&] (const std::string& file, SparseTSDFVolumeParameters expected,
                            bool instance) -> SparseTSDFVolume::Ptr
    {
      if (instance && expected.num_threads <= 0)
        expected.num_threads = 1;
      auto volume = std::make_shared<SparseTSDFVolume> (expected);
      if (!volume->load ((fs::path (directory) / file).string ()))
      {
        pass_on (volume->getLastError ()); // it names the file
        return nullptr;
      }
      if (std::abs (volume->getVoxelSize () - expected.voxel_size) > 1e-7f)
      {
        fail (file + " has voxel size " + std::to_string (volume->getVoxelSize ()) + " m but map.json says "
              + std::to_string (expected.voxel_size) + " m");
        return nullptr;
      }
      return volume;
    };
    const SparseTSDFVolume::Ptr background
      = read_volume (j.at ("background").get<std::string> (), p.background, false);
    if (!background)
      return false;
    if (!staged->setBackground (background))
      return pass_on (staged->getLastError ());
    for (const auto& e : j.at ("instances"))
    {
      const std::uint32_t id = e.at ("id").get<std::uint32_t> ();
      if (id == 0 || staged->hasInstance (id))
        return fail ("instance id " + std::to_string (id) + " is zero or repeated in map.json");
      auto instance = std::make_shared<ObjectInstance> ();
      instance->id = id;
      instance->volume = read_volume (e.at ("file").get<std::string> (), p.instance, true);
      if (!instance->volume)
        return false;
      instance->class_votes = e.at ("class_votes").get<std::map<std::string, std::size_t>> ();
      instance->observations = e.at ("observations").get<std::size_t> ();
      instance->observed_pixels = e.at ("observed_pixels").get<std::size_t> ();
      if (e.contains ("point_bounds"))
      {
        const auto b = e.at ("point_bounds").get<std::vector<float>> ();
        if (b.size () != 6)
          return fail ("point_bounds of instance " + std::to_string (id) + " needs 6 numbers");
        instance->point_bounds
          = Eigen::AlignedBox3f (Eigen::Vector3f (b[0], b[1], b[2]), Eigen::Vector3f (b[3], b[4], b[5]));
      }
      instance->measured_points = MeasuredPointSet (staged->measuredPointSpacing ());
      if (e.contains ("points"))
      {
        const std::string points_file = e.at ("points").get<std::string> ();
        if (points_file.empty () || fs::path (points_file).has_parent_path ())
          return fail ("points file '" + points_file + "' of instance " + std::to_string (id)
                       + " must be a file name inside " + directory);
        std::string reason;
        if (!instance->measured_points.load ((fs::path (directory) / points_file).string (), &reason))
          return pass_on (reason);
        if (std::abs (instance->measured_points.getSpacing () - staged->measuredPointSpacing ()) > 1e-7f)
          return fail (points_file + " has spacing "
                       + std::to_string (instance->measured_points.getSpacing ()) + " m but map.json says "
                       + std::to_string (staged->measuredPointSpacing ()) + " m");
      }
      if (!staged->addInstance (instance))
        return pass_on (staged->getLastError ());
    }
    staged->setNextInstanceId (j.at ("next_id").get<std::uint32_t> ());
    map.swap (*staged);
    return true;
  }
  catch (const nlohmann::json::exception& e)
  {
    return fail (json_path.string () + " is corrupt: " + e.what ());
  }
}
