#include <pcl_grasp_envelope/common/instance_palette.h>
#include <pcl_grasp_envelope/envelope/collision_map.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_estimation.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_reference.h>
#include <pcl_grasp_envelope/segmentation/target_primitive_fitting.h>
#include <pcl_grasp_envelope/segmentation/unlabelled_instance_segmentation.h>
#include <pcl_grasp_envelope/tsdf/instance_label_renderer.h>
#include <pcl_grasp_envelope/tsdf/multi_tsdf_map.h>
#include <pcl_grasp_envelope/tsdf/multi_tsdf_map_export.h>
#include <pcl_grasp_envelope/tsdf/segment_association.h>
#include <pcl_grasp_envelope/tsdf/sparse_tsdf_volume.h>

#include <pcl/conversions.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/kdtree/kdtree_flann.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>

#include "support/semantic_fusion.h"
#include "support/semantic_scenes.h"
#include "support/test_data_path.h"

using pcl_ge_test::expectOneInstancePerObject;
using pcl_ge_test::fuseShelf;
using pcl_ge_test::fuseShelfWith;
using pcl_ge_test::kCamera;
using pcl_ge_test::kFine;
using pcl_ge_test::trueLabels;

TEST (MultiTSDFMap, ConsistentIdsGiveOneInstancePerObject)
{
  const auto map = fuseShelf (pcl::InstanceLabelMode::CONSISTENT_IDS);
  expectOneInstancePerObject (*map);
  for (const std::uint32_t id : {1u, 2u, 3u, 4u})
  {
    ASSERT_TRUE (map->hasInstance (id));
    EXPECT_EQ (map->getInstance (id)->observations, 4u);
  }
  EXPECT_EQ (map->getInstance (3)->classLabel (), "ball");
  EXPECT_EQ (map->getInstance (1)->classLabel (), "can");
  EXPECT_EQ (map->getInstance (1)->class_votes.at ("can"), 4u);
}

TEST (MultiTSDFMap, PerFrameSegmentsAreAssociatedByRenderedOverlap)
{
  const auto map = fuseShelf (pcl::InstanceLabelMode::PER_FRAME_SEGMENTS);
  expectOneInstancePerObject (*map);
  for (const std::uint32_t id : map->getInstanceIds ())
    EXPECT_EQ (map->getInstance (id)->observations, 4u) << "instance " << id << " was split";
  const auto& last = map->getLastAssociation ();
  EXPECT_TRUE (last.new_instances.empty ());
  EXPECT_EQ (last.segment_to_instance.size (), 4u);
  for (const auto& entry : last.segment_iou)
    EXPECT_GT (entry.second, 0.5f);
}

TEST (MultiTSDFMap, RenderedLabelImageMatchesTheScene)
{
  const auto map = fuseShelf (pcl::InstanceLabelMode::CONSISTENT_IDS);
  const auto scene = pcl_ge_test::shelfScene ();
  // A view between the fused ones: the Embree label rendering of the maps against the
  // labels of the true scene from there.
  const auto pose = pcl_ge_test::frontViews (5, 0.75f, 0.5f, 0.45f)[1];
  const auto truth = pcl_ge_test::renderLabelled (scene, kCamera, pose);
  std::vector<std::uint32_t> labels;
  std::vector<float> depth;
  pcl::InstanceLabelRenderer renderer;
  renderer.render (*map, kCamera, pose, labels, &depth);
  ASSERT_EQ (labels.size (), truth->size ());
  ASSERT_EQ (depth.size (), truth->size ());
  std::size_t object_pixels = 0, agree = 0, depth_ok = 0, both = 0;
  for (std::size_t i = 0; i < labels.size (); ++i)
  {
    const auto& t = (*truth)[i];
    if (t.label != 0)
    {
      ++object_pixels;
      agree += labels[i] == t.label;
    }
    if (std::isfinite (t.z) && std::isfinite (depth[i]))
    {
      ++both;
      depth_ok += std::abs (depth[i] - t.z) < 0.01f;
    }
  }
  ASSERT_GT (object_pixels, 5000u);
  EXPECT_GE (static_cast<double> (agree) / object_pixels, 0.9) << agree << " of " << object_pixels;
  EXPECT_GE (static_cast<double> (depth_ok) / both, 0.9);
  // Removing an instance removes it from the rendering (the raycaster is rebuilt).
  ASSERT_TRUE (map->removeInstance (2));
  renderer.render (*map, kCamera, pose, labels);
  EXPECT_EQ (std::count (labels.begin (), labels.end (), 2u), 0);
  EXPECT_GT (std::count (labels.begin (), labels.end (), 1u), 500);
}

TEST (MultiTSDFMap, BackgroundGrowsNoSurfaceInsideObjects)
{
  const auto map = fuseShelf (pcl::InstanceLabelMode::CONSISTENT_IDS);
  const auto scene = pcl_ge_test::shelfScene ();
  pcl::PointCloud<pcl::PointXYZ> background;
  pcl::grasp_envelope::detail::extractSurfacePoints (map->getBackground (), background);
  ASSERT_GT (background.size (), 1000u);
  std::size_t on_objects = 0;
  for (const auto& p : background)
  {
    float d = 0.f;
    const int i = scene.nearest (p.getVector3fMap (), &d);
    on_objects += scene.objects[i].label != 0 && p.z > 0.01f; // above the board: an object surface
  }
  EXPECT_LT (static_cast<double> (on_objects) / background.size (), 0.01)
    << on_objects << " of " << background.size () << " background surface points lie on objects";

  // The same frames without labels put the objects into the background: the test can fail.
  pcl::SparseTSDFVolume plain (map->getParameters ().background);
  const auto views = pcl_ge_test::frontViews (4);
  for (const auto& pose : views)
  {
    auto cloud = pcl_ge_test::renderLabelled (scene, kCamera, pose);
    plain.setInputCloud<pcl::PointXYZL> (cloud);
    plain.setIntrinsics (kCamera);
    plain.setSensorPose (pose);
    ASSERT_TRUE (plain.integrate ());
  }
  pcl::grasp_envelope::detail::extractSurfacePoints (plain, background);
  std::size_t plain_on_objects = 0;
  for (const auto& p : background)
    plain_on_objects += scene.objects[scene.nearest (p.getVector3fMap ())].label != 0 && p.z > 0.01f;
  EXPECT_GT (static_cast<double> (plain_on_objects) / background.size (), 0.1);
}

TEST (MultiTSDFMap, OccupancyReadsTargetOthersBackgroundAndUnknown)
{
  const auto map = fuseShelf (pcl::InstanceLabelMode::CONSISTENT_IDS);
  const auto scene = pcl_ge_test::shelfScene ();
  ASSERT_TRUE (map->setTargetInstance (1));
  const pcl_ge_test::SceneObject& target = scene.objects[1];
  // Points on the front of the surfaces (seen by the cameras at −y).
  const Eigen::Vector3f target_front = target.center - Eigen::Vector3f (0.f, target.size.x (), 0.f);
  EXPECT_EQ (map->labelAt (target_front, kFine), pcl::CellLabel::TARGET);
  const pcl_ge_test::SceneObject& other = scene.objects[2];
  EXPECT_EQ (map->labelAt (other.center - Eigen::Vector3f (0.f, other.size.x (), 0.f), kFine),
             pcl::CellLabel::OTHER_OBJECT);
  EXPECT_EQ (map->labelAt ({0.3f, -0.15f, -0.001f}, 0.01f), pcl::CellLabel::BACKGROUND); // board top
  // Air just above the board in front of the objects (seen free within the truncation band;
  // farther out the scene's open sky keeps SparseTSDFVolume from certifying whole blocks free).
  const Eigen::Vector3f air (0.3f, -0.15f, 0.025f);
  EXPECT_EQ (map->labelAt (air, 0.01f), pcl::CellLabel::FREE);
  EXPECT_EQ (map->labelAt ({0.f, 0.f, -0.1f}, 0.01f), pcl::CellLabel::UNKNOWN); // under the board

  const Eigen::AlignedBox3f region (target.center - Eigen::Vector3f::Constant (0.15f),
                                    target.center + Eigen::Vector3f::Constant (0.15f));
  std::vector<pcl::OccupancyCell> cells;
  ASSERT_TRUE (map->getCells (region, kFine, true, cells));
  std::map<pcl::CellLabel, std::size_t> counts;
  std::set<std::uint64_t> seen;
  std::size_t target_off_surface = 0;
  for (const auto& c : cells)
  {
    ++counts[c.label];
    const std::uint64_t key = (std::uint64_t (c.index.x () + 1000) << 40)
                              | (std::uint64_t (c.index.y () + 1000) << 20) | (c.index.z () + 1000);
    EXPECT_TRUE (seen.insert (key).second) << "cell listed twice";
    const Eigen::Vector3f centre = (c.index.cast<float> () + Eigen::Vector3f::Constant (0.5f)) * kFine;
    EXPECT_TRUE (region.contains (centre));
    EXPECT_NE (c.label, pcl::CellLabel::FREE);
    if (c.label == pcl::CellLabel::TARGET && std::abs (target.distance (centre)) > 0.025f)
      ++target_off_surface;
    if (c.label == pcl::CellLabel::BACKGROUND)
      for (std::size_t o = 1; o < scene.objects.size (); ++o)
        if (scene.objects[o].label != 0)
          ASSERT_GT (scene.objects[o].distance (centre), -0.01f) << "background cell inside object " << o;
  }
  EXPECT_GT (counts[pcl::CellLabel::TARGET], 100u);
  EXPECT_GT (counts[pcl::CellLabel::BACKGROUND], 100u);
  EXPECT_GT (counts[pcl::CellLabel::UNKNOWN], 100u);
  EXPECT_EQ (target_off_surface, 0u);
  std::vector<pcl::OccupancyCell> known;
  ASSERT_TRUE (map->getCells (region, kFine, false, known));
  EXPECT_EQ (known.size (), cells.size () - counts[pcl::CellLabel::UNKNOWN]);

  // Every cell agrees with labelAt at its centre.
  for (std::size_t i = 0; i < known.size (); i += 7)
  {
    const Eigen::Vector3f centre = (known[i].index.cast<float> () + Eigen::Vector3f::Constant (0.5f)) * kFine;
    ASSERT_EQ (map->labelAt (centre, kFine), known[i].label) << "cell " << known[i].index.transpose ();
  }
  // Without a target the instance reads as another object.
  map->clearTargetInstance ();
  EXPECT_EQ (map->labelAt (target_front, kFine), pcl::CellLabel::OTHER_OBJECT);
  EXPECT_TRUE (map->bounds ().contains (target.center));
  EXPECT_EQ (map->instanceAt (target_front), 1u);
  EXPECT_EQ (map->instanceAt (air), 0u);
}

TEST (MultiTSDFMap, SaveAndLoadKeepInstancesAndOccupancy)
{
  const auto map = fuseShelf (pcl::InstanceLabelMode::CONSISTENT_IDS);
  const std::string dir = (std::filesystem::temp_directory_path () / "pcl_ge_multimap_roundtrip").string ();
  std::filesystem::remove_all (dir);
  ASSERT_TRUE (map->save (dir)) << map->getLastError ();
  const auto loaded = std::make_shared<pcl::MultiTSDFMap> ();
  ASSERT_TRUE (loaded->load (dir)) << loaded->getLastError ();
  EXPECT_TRUE (loaded->getLastError ().empty ());
  EXPECT_EQ (loaded->getInstanceIds (), map->getInstanceIds ());
  EXPECT_EQ (loaded->getInstance (3)->classLabel (), "ball");
  EXPECT_EQ (loaded->getInstance (2)->observations, 4u);
  ASSERT_TRUE (map->setTargetInstance (2));
  ASSERT_TRUE (loaded->setTargetInstance (2));
  const Eigen::AlignedBox3f region (Eigen::Vector3f (-0.3f, -0.2f, -0.05f),
                                    Eigen::Vector3f (0.3f, 0.2f, 0.2f));
  std::vector<pcl::OccupancyCell> a, b;
  ASSERT_TRUE (map->getCells (region, 0.01f, true, a));
  ASSERT_TRUE (loaded->getCells (region, 0.01f, true, b));
  EXPECT_EQ (a.size (), b.size ());
  EXPECT_EQ (loaded->getNextInstanceId (), map->getNextInstanceId ());
  EXPECT_EQ (loaded->getParameters ().instance.voxel_size, map->getParameters ().instance.voxel_size);

  const std::string mesh = dir + "/surface.ply";
  ASSERT_TRUE (pcl::saveColoredSurface (*map, mesh));
  pcl::PointCloud<pcl::PointXYZRGB> colored;
  ASSERT_EQ (pcl::io::loadPLYFile (mesh, colored), 0);
  std::set<std::uint32_t> colors;
  for (const auto& p : colored)
    colors.insert (p.rgba & 0xffffff);
  EXPECT_EQ (colors.size (), 5u); // four instances and the grey background

  // Meshes colored by instance: each instance's mesh lies on its object, in its color.
  const auto scene = pcl_ge_test::shelfScene ();
  for (const std::uint32_t id : map->getInstanceIds ())
  {
    pcl::PolygonMesh instance_mesh;
    ASSERT_TRUE (pcl::getInstanceMesh (*map, id, instance_mesh));
    ASSERT_GT (instance_mesh.polygons.size (), 100u) << "instance " << id;
    pcl::PointCloud<pcl::PointXYZRGBNormal> vertices;
    pcl::fromPCLPointCloud2 (instance_mesh.cloud, vertices);
    const std::array<std::uint8_t, 3> c = pcl::instanceColor (id);
    std::size_t on_object = 0;
    for (const auto& v : vertices)
    {
      EXPECT_EQ ((std::array<std::uint8_t, 3>{v.r, v.g, v.b}), c);
      on_object += std::abs (scene.objects[id].distance (v.getVector3fMap ())) < 2 * kFine;
    }
    EXPECT_GE (static_cast<double> (on_object) / vertices.size (), 0.95) << "instance " << id;
  }
  pcl::PolygonMesh all, objects_only;
  pcl::getColoredMesh (*map, all);
  pcl::getColoredMesh (*map, objects_only, false);
  EXPECT_GT (all.polygons.size (), objects_only.polygons.size ());
  ASSERT_TRUE (pcl::saveColoredMesh (*map, dir + "/mesh.ply"));
  pcl::PolygonMesh reread;
  ASSERT_EQ (pcl::io::loadPLYFile (dir + "/mesh.ply", reread), 0);
  EXPECT_EQ (reread.polygons.size (), all.polygons.size ());
  ASSERT_TRUE (pcl::saveInstanceMeshes (*map, dir + "/meshes"));
  for (const std::uint32_t id : map->getInstanceIds ())
    EXPECT_TRUE (std::filesystem::exists (dir + "/meshes/instance_" + std::to_string (id) + ".ply"));
  std::string error;
  EXPECT_FALSE (pcl::saveColoredMesh (*map, dir + "/mesh.xyz", true, &error)); // unknown extension
  EXPECT_NE (error.find ("unknown extension"), std::string::npos) << error;
  pcl::PolygonMesh none;
  EXPECT_FALSE (pcl::getInstanceMesh (*map, 42, none, &error));
  EXPECT_NE (error.find ("no instance with id 42"), std::string::npos) << error;
  EXPECT_FALSE (
    pcl::saveColoredMesh (pcl::MultiTSDFMap (), dir + "/empty.ply", true, &error)); // nothing to write
  EXPECT_NE (error.find ("no surface"), std::string::npos) << error;
  EXPECT_FALSE (pcl::saveColoredSurface (*map, dir + "/surface.obj", &error));
  EXPECT_NE (error.find ("unknown extension"), std::string::npos) << error;
  EXPECT_GT (map->memoryUsage (), map->getBackground ().memoryUsage ());

  // Corrupt and missing files are reported, not loaded; the map loaded into stays as it was.
  const std::vector<std::uint32_t> ids = loaded->getInstanceIds ();
  auto expectRejected = [&] (const std::string& directory, const std::string& reason)
  {
    EXPECT_FALSE (loaded->load (directory));
    EXPECT_NE (loaded->getLastError ().find (reason), std::string::npos) << loaded->getLastError ();
    EXPECT_EQ (loaded->getInstanceIds (), ids);
    EXPECT_EQ (loaded->getInstance (3)->classLabel (), "ball");
  };
  {
    std::ofstream (dir + "/instance_3.tsdf", std::ios::binary | std::ios::trunc) << "garbage";
  }
  expectRejected (dir, "instance_3.tsdf");
  std::filesystem::remove (dir + "/instance_3.tsdf");
  expectRejected (dir, "instance_3.tsdf");
  {
    std::ofstream (dir + "/map.json", std::ios::trunc) << "{ not json";
  }
  expectRejected (dir, "corrupt");
  expectRejected (dir + "/nowhere", "cannot open");
  std::filesystem::remove_all (dir);
}

TEST (MultiTSDFMap, BadInputIsReported)
{
  const auto scene = pcl_ge_test::shelfScene ();
  const auto pose = pcl_ge_test::frontViews (1)[0];
  const auto labelled = pcl_ge_test::renderLabelled (scene, kCamera, pose);
  pcl::MultiTSDFMap map;
  // Every rejection says why (getLastError(), the same words as the log).
  auto rejected = [&] (const std::string& reason)
  {
    EXPECT_FALSE (map.integrate ());
    EXPECT_NE (map.getLastError ().find (reason), std::string::npos) << map.getLastError ();
  };
  rejected ("no input");

  // Labels absent: a PointXYZ cloud without a label image.
  pcl::PointCloud<pcl::PointXYZ>::Ptr xyz (new pcl::PointCloud<pcl::PointXYZ>);
  pcl::copyPointCloud (*labelled, *xyz);
  map.setInputCloud<pcl::PointXYZ> (xyz);
  map.setIntrinsics (kCamera);
  map.setSensorPose (pose);
  rejected ("labels absent");
  // A label image of the wrong size.
  map.setInputLabels (std::vector<std::uint32_t> (320 * 240, 1), 320, 240);
  rejected ("label image is 320 × 240");
  // The right size works, and gives the labels.
  std::vector<std::uint32_t> labels;
  for (const auto& p : *labelled)
    labels.push_back (p.label);
  map.setInputLabels (labels, kCamera.width, kCamera.height);
  EXPECT_TRUE (map.integrate ());
  EXPECT_TRUE (map.getLastError ().empty ()) << map.getLastError ();
  EXPECT_EQ (map.numInstances (), 4u);
  EXPECT_EQ (map.getBackground ().modificationCount (), 1u);

  // Non-rigid pose, unorganized cloud, a frame without labels or depth: rejected, nothing
  // changes.
  Eigen::Isometry3f scaled = pose;
  scaled.linear () *= 1.5f;
  map.setInputCloud<pcl::PointXYZL> (labelled);
  map.setSensorPose (scaled);
  rejected ("not rigid");
  pcl::PointCloud<pcl::PointXYZL>::Ptr flat (new pcl::PointCloud<pcl::PointXYZL> (*labelled));
  flat->width = static_cast<std::uint32_t> (flat->size ());
  flat->height = 1;
  map.setInputCloud<pcl::PointXYZL> (flat);
  map.setSensorPose (pose);
  rejected ("not organized");
  pcl::ProjectiveFrame frame;
  ASSERT_TRUE (pcl::ProjectiveFrame::fromOrganizedCloud (*labelled, frame, pcl::ProjectiveFrame::DEPTH_ONLY));
  frame.intrinsics = kCamera;
  frame.camera_to_map = pose;
  EXPECT_FALSE (map.integrate (frame));
  EXPECT_NE (map.getLastError ().find ("no labels"), std::string::npos) << map.getLastError ();
  frame.labels = labels;
  frame.labels.pop_back ();
  EXPECT_FALSE (map.integrate (frame));
  EXPECT_NE (map.getLastError ().find ("label image has"), std::string::npos) << map.getLastError ();
  frame.labels = labels;
  std::fill (frame.depth.begin (), frame.depth.end (), std::numeric_limits<float>::quiet_NaN ());
  EXPECT_FALSE (map.integrate (frame));
  EXPECT_NE (map.getLastError ().find ("no valid depth"), std::string::npos) << map.getLastError ();
  EXPECT_EQ (map.getBackground ().modificationCount (), 1u);
  EXPECT_EQ (map.numInstances (), 4u);

  // An instance id that does not exist.
  EXPECT_FALSE (map.setTargetInstance (42));
  EXPECT_NE (map.getLastError ().find ("no instance with id 42"), std::string::npos) << map.getLastError ();
  pcl::PointCloud<pcl::PointXYZ> surface;
  EXPECT_FALSE (map.getInstanceSurface (42, surface));
  EXPECT_FALSE (map.getInstance (42));
  EXPECT_FALSE (map.removeInstance (42));
  std::vector<pcl::OccupancyCell> cells;
  EXPECT_FALSE (map.getCells (Eigen::AlignedBox3f (), 0.01f, false, cells));
  EXPECT_FALSE (map.getCells (map.bounds (), 0.f, false, cells));

  // A segment too small for an instance only carves the background.
  pcl::PointCloud<pcl::PointXYZL>::Ptr speck (new pcl::PointCloud<pcl::PointXYZL> (*labelled));
  for (auto& p : *speck)
    p.label = 0;
  int specks = 0;
  for (std::size_t i = speck->size () / 2; i < speck->size () && specks < 5; ++i)
    if (std::isfinite ((*speck)[i].z))
    {
      (*speck)[i].label = 77;
      ++specks;
    }
  ASSERT_EQ (specks, 5);
  pcl::MultiTSDFMap small;
  small.setInputCloud<pcl::PointXYZL> (speck);
  small.setIntrinsics (kCamera);
  small.setSensorPose (pose);
  ASSERT_TRUE (small.integrate ());
  EXPECT_EQ (small.numInstances (), 0u);
  ASSERT_EQ (small.getLastAssociation ().ignored_segments.size (), 1u);
  EXPECT_EQ (small.getLastAssociation ().ignored_segments[0], 77u);

  EXPECT_THROW (
    pcl::MultiTSDFMap (pcl::MultiTSDFMap::Parameters{pcl::MultiTSDFMapParameters::makeVolume (0.f, 0.04f)}),
    pcl::PCLException);
}

TEST (MultiTSDFMap, ParallelInstanceIntegrationEqualsSerial)
{
  // Default: instance maps integrated in parallel, one thread each; with an explicit thread
  // count they run one after the other. Same voxels either way.
  pcl::MultiTSDFMap::Parameters parallel;
  pcl::MultiTSDFMap::Parameters serial;
  serial.instance.num_threads = 1;
  const auto a = fuseShelfWith (parallel);
  const auto b = fuseShelfWith (serial);
  ASSERT_EQ (a->getInstanceIds (), b->getInstanceIds ());
  for (const std::uint32_t id : a->getInstanceIds ())
  {
    const pcl::SparseTSDFVolume& va = *a->getInstance (id)->volume;
    const pcl::SparseTSDFVolume& vb = *b->getInstance (id)->volume;
    ASSERT_EQ (va.numBlocks (), vb.numBlocks ()) << "instance " << id;
    for (const Eigen::Vector3i& block : va.getBlockIndices ())
    {
      const pcl::TSDFBlock* x = va.findBlock (block);
      const pcl::TSDFBlock* y = vb.findBlock (block);
      ASSERT_TRUE (x && y);
      for (int i = 0; i < pcl::TSDFBlock::kVoxels; ++i)
      {
        ASSERT_EQ (x->weight[i], y->weight[i]);
        ASSERT_EQ (x->sdf[i], y->sdf[i]);
      }
    }
    EXPECT_EQ (a->getInstance (id)->observations, b->getInstance (id)->observations);
  }
}

TEST (MultiTSDFMap, FramesAndSettersFuseTheSame)
{
  // integrate(ProjectiveFrame) is the one input path; the setters fill a frame for it.
  const auto scene = pcl_ge_test::shelfScene ();
  const auto by_setters = fuseShelf (pcl::InstanceLabelMode::CONSISTENT_IDS);
  pcl::MultiTSDFMap by_frames;
  const auto views = pcl_ge_test::frontViews (4);
  for (std::size_t f = 0; f < views.size (); ++f)
  {
    const auto cloud
      = pcl_ge_test::renderLabelled (scene, kCamera, views[f], 0.001f, static_cast<unsigned> (f + 1));
    pcl::ProjectiveFrame frame;
    ASSERT_TRUE (pcl::ProjectiveFrame::fromOrganizedCloud (*cloud, frame));
    frame.intrinsics = kCamera;
    frame.camera_to_map = views[f];
    ASSERT_TRUE (by_frames.integrate (frame)) << by_frames.getLastError ();
  }
  ASSERT_EQ (by_frames.getInstanceIds (), by_setters->getInstanceIds ());
  auto same = [] (const pcl::SparseTSDFVolume& a, const pcl::SparseTSDFVolume& b)
  {
    ASSERT_EQ (a.numBlocks (), b.numBlocks ());
    ASSERT_EQ (a.numFreeBlocks (), b.numFreeBlocks ());
    for (const Eigen::Vector3i& block : a.getBlockIndices ())
    {
      const pcl::TSDFBlock* x = a.findBlock (block);
      const pcl::TSDFBlock* y = b.findBlock (block);
      ASSERT_TRUE (x && y);
      for (int i = 0; i < pcl::TSDFBlock::kVoxels; ++i)
      {
        ASSERT_EQ (x->weight[i], y->weight[i]);
        ASSERT_EQ (x->sdf[i], y->sdf[i]);
      }
    }
  };
  same (by_frames.getBackground (), by_setters->getBackground ());
  for (const std::uint32_t id : by_frames.getInstanceIds ())
  {
    same (*by_frames.getInstance (id)->volume, *by_setters->getInstance (id)->volume);
    EXPECT_EQ (by_frames.getInstance (id)->observed_pixels, by_setters->getInstance (id)->observed_pixels);
  }
}

TEST (MultiTSDFMap, CarveOnlyPixelsJoinNoInstance)
{
  const auto scene = pcl_ge_test::shelfScene ();
  const auto pose = pcl_ge_test::frontViews (1)[0];
  const auto cloud = pcl_ge_test::renderLabelled (scene, kCamera, pose);
  pcl::ProjectiveFrame frame;
  ASSERT_TRUE (pcl::ProjectiveFrame::fromOrganizedCloud (*cloud, frame));
  frame.intrinsics = kCamera;
  frame.camera_to_map = pose;
  // Object 2's pixels only carve: no instance 2, and the segments leave them out.
  frame.carve_only.assign (frame.numPixels (), 0);
  for (std::size_t i = 0; i < frame.numPixels (); ++i)
    frame.carve_only[i] = frame.labels[i] == 2;
  pcl::FrameSegments segments;
  const std::size_t with_depth = pcl::collectFrameSegments (frame, 0, segments);
  EXPECT_GT (with_depth, 10000u);
  EXPECT_EQ (segments.count (2), 0u);
  EXPECT_EQ (segments.count (0), 0u) << "background pixels are no segment";
  ASSERT_EQ (segments.count (1), 1u);
  for (const int i : segments.at (1))
  {
    EXPECT_EQ (frame.labels[i], 1u);
    EXPECT_GT (frame.depth[i], 0.f);
  }
  pcl::MultiTSDFMap map;
  ASSERT_TRUE (map.integrate (frame)) << map.getLastError ();
  EXPECT_FALSE (map.hasInstance (2));
  EXPECT_TRUE (map.hasInstance (1));
  EXPECT_EQ (map.numInstances (), 3u);
}

TEST (MultiTSDFMap, AssociationOfSegmentsToInstances)
{
  const auto map = fuseShelf (pcl::InstanceLabelMode::CONSISTENT_IDS);
  const auto scene = pcl_ge_test::shelfScene ();
  const auto pose = pcl_ge_test::frontViews (5, 0.75f, 0.5f, 0.45f)[2];
  const auto cloud = pcl_ge_test::renderLabelled (scene, kCamera, pose);
  pcl::ProjectiveFrame frame;
  ASSERT_TRUE (pcl::ProjectiveFrame::fromOrganizedCloud (*cloud, frame));
  frame.intrinsics = kCamera;
  frame.camera_to_map = pose;
  // Consistent ids: labels name the instances; an unknown label starts one with its id.
  for (std::size_t i = 0; i < frame.numPixels (); ++i)
    if (frame.labels[i] == 4)
      frame.labels[i] = 9;
  pcl::FrameSegments segments;
  pcl::collectFrameSegments (frame, 0, segments);
  pcl::InstanceLabelRenderer renderer;
  const pcl::FrameAssociation a = pcl::associateSegments (*map, frame, segments, renderer);
  EXPECT_EQ (a.segment_to_instance.at (1), 1u);
  EXPECT_EQ (a.segment_to_instance.at (3), 3u);
  EXPECT_EQ (a.segment_to_instance.at (9), 9u);
  EXPECT_EQ (a.new_instances, std::vector<std::uint32_t>{9});
  EXPECT_EQ (map->numInstances (), 4u) << "association changes no map";

  // Per-frame segments against the same maps (moved into a per-frame map through the
  // container API): matched by rendered overlap, whatever the labels are; a segment too small
  // for an instance is ignored.
  pcl::MultiTSDFMap::Parameters p = map->getParameters ();
  p.label_mode = pcl::InstanceLabelMode::PER_FRAME_SEGMENTS;
  pcl::MultiTSDFMap relabelled (p);
  ASSERT_TRUE (
    relabelled.setBackground (std::const_pointer_cast<pcl::SparseTSDFVolume> (map->getBackgroundVolume ())));
  for (const std::uint32_t id : map->getInstanceIds ())
  {
    auto copy = std::make_shared<pcl::ObjectInstance> (*map->getInstance (id));
    ASSERT_TRUE (relabelled.addInstance (copy)) << relabelled.getLastError ();
  }
  EXPECT_EQ (relabelled.getNextInstanceId (), 5u);
  for (std::size_t i = 0; i < frame.numPixels (); ++i)
    if (frame.labels[i] != 0)
      frame.labels[i] = 50 + frame.labels[i];
  const auto speck
    = std::find_if (frame.depth.begin (), frame.depth.end (), [] (float d) { return d > 0.f; });
  ASSERT_NE (speck, frame.depth.end ());
  frame.labels[speck - frame.depth.begin ()] = 7; // one pixel: too small for an instance
  pcl::collectFrameSegments (frame, 0, segments);
  const pcl::FrameAssociation b = pcl::associateSegments (relabelled, frame, segments, renderer);
  EXPECT_EQ (b.segment_to_instance.at (51), 1u);
  EXPECT_EQ (b.segment_to_instance.at (52), 2u);
  EXPECT_EQ (b.segment_to_instance.at (53), 3u);
  EXPECT_EQ (b.segment_to_instance.at (59), 4u) << "label 9 was object 4";
  for (const auto& entry : b.segment_iou)
    EXPECT_GT (entry.second, 0.5f) << "segment " << entry.first;
  EXPECT_TRUE (b.new_instances.empty ());
  EXPECT_EQ (b.ignored_segments, std::vector<std::uint32_t>{7});
}

TEST (MultiTSDFMap, ContainerRefusesInconsistentMaps)
{
  pcl::MultiTSDFMap map;
  const std::uint64_t version = map.structureVersion ();
  auto instance = std::make_shared<pcl::ObjectInstance> ();
  instance->id = 0;
  instance->volume = std::make_shared<pcl::SparseTSDFVolume> (map.getParameters ().instance);
  EXPECT_FALSE (map.addInstance (instance));
  EXPECT_NE (map.getLastError ().find ("zero or taken"), std::string::npos) << map.getLastError ();
  instance->id = 3;
  instance->volume = std::make_shared<pcl::SparseTSDFVolume> (map.getParameters ().background);
  EXPECT_FALSE (map.addInstance (instance));
  EXPECT_NE (map.getLastError ().find ("voxel size"), std::string::npos) << map.getLastError ();
  instance->volume.reset ();
  EXPECT_FALSE (map.addInstance (instance));
  EXPECT_EQ (map.numInstances (), 0u);
  EXPECT_EQ (map.structureVersion (), version);

  instance->volume = std::make_shared<pcl::SparseTSDFVolume> (map.getParameters ().instance);
  ASSERT_TRUE (map.addInstance (instance));
  EXPECT_TRUE (map.getLastError ().empty ());
  EXPECT_NE (map.structureVersion (), version);
  EXPECT_FALSE (map.addInstance (instance)) << "id taken";
  EXPECT_EQ (map.getNextInstanceId (), 4u);
  map.setNextInstanceId (2);
  EXPECT_EQ (map.getNextInstanceId (), 4u) << "never below the largest id + 1";
  map.setNextInstanceId (10);
  EXPECT_EQ (map.getNextInstanceId (), 10u);

  EXPECT_FALSE (map.setBackground (nullptr));
  EXPECT_FALSE (map.setBackground (std::make_shared<pcl::SparseTSDFVolume> (map.getParameters ().instance)));
  EXPECT_NE (map.getLastError ().find ("voxel size"), std::string::npos) << map.getLastError ();

  // Versions differ between maps, and change on both sides of a swap.
  pcl::MultiTSDFMap other;
  EXPECT_NE (other.structureVersion (), map.structureVersion ());
  const std::uint64_t a = map.structureVersion (), b = other.structureVersion ();
  map.swap (other);
  EXPECT_EQ (other.numInstances (), 1u);
  EXPECT_EQ (map.numInstances (), 0u);
  EXPECT_EQ (other.getNextInstanceId (), 10u);
  EXPECT_NE (map.structureVersion (), a);
  EXPECT_NE (map.structureVersion (), b);
  EXPECT_NE (other.structureVersion (), a);
  EXPECT_NE (other.structureVersion (), b);
}
