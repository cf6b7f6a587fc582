// Writes the fuzz seed corpora test/fuzz/corpus/<parser>/ with the library's own writers:
// small, real-format files (a coarse collision map, a volume with a few blocks, envelope and
// gripper JSON, poses, intrinsics, depth PNGs, PCD files of each encoding).
// Usage: fuzz_write_seeds <corpus folder>
#include <pcl_grasp_envelope/envelope/collision_map.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_set.h>
#include <pcl_grasp_envelope/io/depth_image.h>
#include <pcl_grasp_envelope/io/intrinsics_io.h>
#include <pcl_grasp_envelope/io/pose_io.h>
#include <pcl_grasp_envelope/tsdf/multi_tsdf_map.h>
#include <pcl_grasp_envelope/tsdf/multi_tsdf_map_io.h>
#include <pcl_grasp_envelope/tsdf/sparse_tsdf_volume.h>

#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

namespace fs = std::filesystem;

namespace
{

bool ok = true;

void
check (bool good, const std::string& what)
{
  if (!good)
  {
    std::fprintf (stderr, "fuzz_write_seeds: %s failed\n", what.c_str ());
    ok = false;
  }
}

void
writeText (const fs::path& path, const std::string& text)
{
  std::ofstream f (path, std::ios::binary);
  f << text;
  check (static_cast<bool> (f), path.string ());
}

// A volume with a few blocks: a 3 × 2 depth image of a tilted plane about 0.4 m away.
pcl::SparseTSDFVolume::Ptr
smallVolume (const pcl::SparseTSDFVolumeParameters& p)
{
  auto volume = std::make_shared<pcl::SparseTSDFVolume> (p);
  const int w = 3, h = 2;
  std::vector<float> depth (w * h);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u)
      depth[v * w + u] = 0.4f + 0.002f * u;
  depth[4] = 0.f; // one pixel without a measurement
  volume->setInputDepthImage (depth.data (), w, h);
  volume->setIntrinsics ({60.f, 60.f, 1.f, 0.5f, w, h});
  volume->setSensorPose (Eigen::Isometry3f::Identity ());
  check (volume->integrate (), "integrating the seed volume");
  return volume;
}

} // namespace

int
main (int argc, char** argv)
{
  if (argc != 2)
  {
    std::fprintf (stderr, "usage: fuzz_write_seeds <corpus folder>\n");
    return 2;
  }
  const fs::path root (argv[1]);
  auto dir = [&] (const char* parser)
  {
    fs::create_directories (root / parser);
    return root / parser;
  };

  // Collision maps: a coarse grid, with and without approach footprints.
  const pcl::GraspEnvelopePrimitive prim
    = pcl::GraspEnvelopePrimitive::cylinder (0.1f, 0.25f, 2, 12, -0.05f, 0.05f, 2);
  auto map = std::make_shared<pcl::CollisionMap> ();
  {
    pcl::CollisionMapPrecompute pre;
    pre.setGripper (pcl::GripperModel::velvetFingers ());
    pre.setPrimitive (prim);
    pre.setResolution (0.04f);
    check (pre.compute (*map), "collision map");
    check (map->save ((dir ("collision_map") / "coarse.cmap").string ()), "collision map save");
    pcl::CollisionMap approach;
    pre.setApproachStandoff (0.04f);
    check (pre.compute (approach), "collision map with approach");
    check (approach.save ((dir ("collision_map") / "coarse_approach.cmap").string ()), "approach map save");
  }

  // Envelope JSON: two envelopes, with and without their samples, and a set
  // without envelopes that says why.
  {
    // two envelopes built from sample states (every sample valid, openings varying), one of
    // them wrapping around the angular axis
    pcl::GraspEnvelopePrimitive placed = prim;
    Eigen::Isometry3f pose = Eigen::Isometry3f::Identity ();
    pose.translation () = Eigen::Vector3f (0.2f, -0.1f, 0.7f);
    placed.setPose (pose);
    const float q_open = map->getGripper ().getOpeningMax ();
    std::vector<pcl::GraspSampleState> states (placed.size (), pcl::GraspSampleState (q_open));
    for (std::size_t i = 0; i < states.size (); ++i)
    {
      states[i].target_contact = true;
      states[i].q_min = 0.05f * q_open * (i % 3);
      states[i].q_max = q_open * (1.f - 0.05f * (i % 4));
    }
    pcl::GraspEnvelopeSet set;
    set.primitive = placed;
    set.gripper = map->getGripper ();
    set.map_resolution = map->getResolution ();
    pcl::IndexBox box;
    box.lo = {0, 2, 0};
    box.extent = {2, 4, 1};
    set.envelopes.push_back (pcl::GraspEnvelope::fromBox (placed, box, states, 0));
    box.lo = {1, 10, 1};
    box.extent = {1, 4, 1};
    set.envelopes.push_back (pcl::GraspEnvelope::fromBox (placed, box, states, 1));
    writeText (dir ("envelope_json") / "envelopes.json", set.toJson (2, true));
    writeText (dir ("envelope_json") / "envelopes_compact.json", set.toJson (-1, false));
    set.envelopes.clear ();
    set.no_envelope_reason = "no posture of the grid is free";
    writeText (dir ("envelope_json") / "none.json", set.toJson (2, false));
  }

  // Grippers: the presets.
  writeText (dir ("gripper_json") / "velvet_fingers.json", pcl::GripperModel::velvetFingers ().toJson ());
  writeText (dir ("gripper_json") / "parallel_jaw.json", pcl::GripperModel::parallelJaw ().toJson ());

  // Volumes, and a multi-map folder whose map.json is the manifest seed.
  {
    pcl::MultiTSDFMap multi;
    const auto background = smallVolume (multi.getParameters ().background);
    check (background->save ((dir ("tsdf_volume") / "plane.tsdf").string ()), "volume save");
    pcl::SparseTSDFVolumeParameters colored = multi.getParameters ().instance;
    colored.use_color = true;
    colored.depth_weighting = true;
    check (smallVolume (colored)->save ((dir ("tsdf_volume") / "plane_fine.tsdf").string ()),
           "fine volume save");
    check (pcl::SparseTSDFVolume ().save ((dir ("tsdf_volume") / "empty.tsdf").string ()),
           "empty volume save");
    // the same instance files as fuzz_multi_map.cpp writes beside the input
    for (std::uint32_t id : {1u, 2u})
    {
      auto instance = std::make_shared<pcl::ObjectInstance> ();
      instance->id = id;
      instance->volume = std::make_shared<pcl::SparseTSDFVolume> (multi.getParameters ().instance);
      instance->class_votes["cup"] = id;
      instance->observations = id;
      check (multi.addInstance (instance), "instance");
    }
    const fs::path tmp = root / ".multi_map";
    check (pcl::saveMultiTSDFMap (multi, tmp.string ()), "multi map save");
    fs::copy_file (tmp / "map.json", dir ("multi_map") / "map.json", fs::copy_options::overwrite_existing);
    fs::remove_all (tmp);
  }

  // Poses: a TUM trajectory and a pose matrix.
  {
    std::vector<pcl::StampedPose> poses (3);
    for (int i = 0; i < 3; ++i)
    {
      poses[i].timestamp = 1305031102.175304 + 0.033 * i;
      poses[i].camera_to_map
        = Eigen::Translation3f (0.1f * i, -0.2f, 1.5f)
          * Eigen::AngleAxisf (0.2f * i, Eigen::Vector3f (0.3f, 1.f, 0.1f).normalized ());
    }
    check (pcl::writeTUMPoses ((dir ("tum_poses") / "trajectory.txt").string (), poses), "TUM poses");
    writeText (dir ("tum_poses") / "commented.txt",
               "# timestamp tx ty tz qx qy qz qw\n1.0 0 0 0 0 0 0 1\n\n2.5 1 2 3 0 0.7071068 0 0.7071068\n");
    check (pcl::writePoseMatrixFile ((dir ("pose_matrix") / "frame-000000.pose.txt").string (),
                                     poses[2].camera_to_map),
           "pose matrix");
  }

  // Intrinsics: K with and without the size line, and the command-line form.
  {
    const pcl::CameraIntrinsics k = pcl::CameraIntrinsics::primeSenseDefault ();
    check (pcl::writeIntrinsicsMatrixFile ((dir ("intrinsics") / "k.txt").string (), k, false), "K");
    check (pcl::writeIntrinsicsMatrixFile ((dir ("intrinsics") / "k_size.txt").string (), k, true),
           "K + size");
    writeText (dir ("intrinsics") / "line.txt", "525 525 319.5 239.5 640 480");
    writeText (dir ("intrinsics") / "preset.txt", "primesense");
  }

  // Depth PNGs: a small gradient with invalid and saturated pixels, and a single pixel.
  {
    pcl::RawDepthImage image (8, 6);
    for (int v = 0; v < 6; ++v)
      for (int u = 0; u < 8; ++u)
        image.at (u, v) = static_cast<std::uint16_t> (500 + 40 * u + 7 * v);
    image.at (0, 0) = pcl::RawDepthImage::kInvalid;
    image.at (7, 5) = pcl::RawDepthImage::kSaturated;
    check (pcl::writeDepthPNG ((dir ("depth_png") / "gradient.png").string (), image), "depth PNG");
    check (pcl::writeDepthPNG ((dir ("depth_png") / "pixel.png").string (), pcl::RawDepthImage (1, 1, 1000)),
           "one-pixel PNG");
  }

  // PCD: an organized labelled cloud in each encoding, and an unorganized XYZ cloud.
  {
    pcl::PointCloud<pcl::PointXYZRGBL> cloud (4, 3);
    for (int v = 0; v < 3; ++v)
      for (int u = 0; u < 4; ++u)
      {
        auto& p = cloud.at (u, v);
        p.x = 0.1f * u;
        p.y = 0.1f * v;
        p.z = 1.f;
        p.r = 10 * u;
        p.g = 20 * v;
        p.b = 30;
        p.label = u + v;
      }
    cloud.at (1, 1).z = std::numeric_limits<float>::quiet_NaN ();
    pcl::PCDWriter writer;
    check (writer.writeASCII ((dir ("pcd") / "organized_ascii.pcd").string (), cloud) == 0, "ASCII PCD");
    check (writer.writeBinary ((dir ("pcd") / "organized_binary.pcd").string (), cloud) == 0, "binary PCD");
    check (writer.writeBinaryCompressed ((dir ("pcd") / "organized_compressed.pcd").string (), cloud) == 0,
           "compressed PCD");
    pcl::PointCloud<pcl::PointXYZ> xyz;
    for (int i = 0; i < 5; ++i)
      xyz.push_back (pcl::PointXYZ (0.01f * i, 0.f, 0.5f));
    check (writer.writeASCII ((dir ("pcd") / "xyz_ascii.pcd").string (), xyz) == 0, "XYZ PCD");
  }
  return ok ? 0 : 1;
}
