#include <pcl_grasp_envelope/envelope/collision_map.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_estimation.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_reference.h>
#include <pcl_grasp_envelope/segmentation/target_primitive_fitting.h>
#include <pcl_grasp_envelope/segmentation/unlabelled_instance_segmentation.h>
#include <pcl_grasp_envelope/tsdf/multi_tsdf_map.h>
#include <pcl_grasp_envelope/tsdf/sparse_tsdf_volume.h>

#include <pcl/conversions.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/kdtree/kdtree_flann.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include "support/semantic_scenes.h"
#include "support/test_data_path.h"

namespace
{

constexpr float kFine = 0.005f;

const pcl::CameraIntrinsics kCamera = pcl::CameraIntrinsics::primeSenseDefault ();

/** The shelf scene fused from 4 front views, labels either as rendered (consistent) or
 * replaced per frame by scrambled segment ids. */
pcl::MultiTSDFMap::Ptr
fuseShelf (pcl::InstanceLabelMode mode, std::map<std::uint32_t, std::uint32_t>* first_frame_ids = nullptr)
{
  const auto scene = pcl_ge_test::shelfScene ();
  pcl::MultiTSDFMap::Parameters p;
  p.label_mode = mode;
  auto map = std::make_shared<pcl::MultiTSDFMap> (p);
  const auto views = pcl_ge_test::frontViews (4);
  for (std::size_t f = 0; f < views.size (); ++f)
  {
    auto cloud
      = pcl_ge_test::renderLabelled (scene, kCamera, views[f], 0.001f, static_cast<unsigned> (f + 1));
    if (mode == pcl::InstanceLabelMode::PER_FRAME_SEGMENTS)
      for (auto& pt : *cloud)
        if (pt.label != 0)
          pt.label = 100 + ((pt.label * 7 + f * 3) % 11); // ids that mean nothing across frames
    std::map<std::uint32_t, std::string> classes;
    for (const auto& o : scene.objects)
      if (o.label != 0)
      {
        const std::uint32_t seg
          = mode == pcl::InstanceLabelMode::PER_FRAME_SEGMENTS ? 100 + ((o.label * 7 + f * 3) % 11) : o.label;
        classes[seg] = o.kind == pcl_ge_test::SceneObject::Kind::Sphere     ? "ball"
                       : o.kind == pcl_ge_test::SceneObject::Kind::Cylinder ? "can"
                                                                            : "box";
        if (f == 0 && first_frame_ids)
          (*first_frame_ids)[o.label] = seg;
      }
    map->setInputCloud<pcl::PointXYZL> (cloud);
    map->setIntrinsics (kCamera);
    map->setSensorPose (views[f]);
    map->setSegmentClasses (classes);
    EXPECT_TRUE (map->integrate ()) << "frame " << f;
  }
  return map;
}

/** fuseShelf with explicit instance parameters (thread count). */
pcl::MultiTSDFMap::Ptr
fuseShelfWith (const pcl::MultiTSDFMap::Parameters& p)
{
  const auto scene = pcl_ge_test::shelfScene ();
  auto map = std::make_shared<pcl::MultiTSDFMap> (p);
  const auto views = pcl_ge_test::frontViews (4);
  for (std::size_t f = 0; f < views.size (); ++f)
  {
    map->setInputCloud<pcl::PointXYZL> (
      pcl_ge_test::renderLabelled (scene, kCamera, views[f], 0.001f, static_cast<unsigned> (f + 1)));
    map->setIntrinsics (kCamera);
    map->setSensorPose (views[f]);
    EXPECT_TRUE (map->integrate ());
  }
  return map;
}

/** Instance id → true scene label, by majority of its surface points' nearest objects;
 * \a purity gets the fraction of surface points (all instances) on their true object. */
std::map<std::uint32_t, std::uint32_t>
trueLabels (const pcl::MultiTSDFMap& map, const pcl_ge_test::SemanticScene& scene, double& purity)
{
  std::map<std::uint32_t, std::uint32_t> truth;
  std::size_t total = 0, right = 0;
  for (const std::uint32_t id : map.getInstanceIds ())
  {
    pcl::PointCloud<pcl::PointXYZ> surface;
    EXPECT_TRUE (map.getInstanceSurface (id, surface));
    std::map<std::uint32_t, std::size_t> votes;
    for (const auto& p : surface)
      ++votes[scene.objects[scene.nearest (p.getVector3fMap ())].label];
    std::uint32_t best = 0;
    std::size_t most = 0;
    for (const auto& [label, n] : votes)
      if (n > most)
        best = label, most = n;
    truth[id] = best;
    total += surface.size ();
    right += most;
  }
  purity = total ? static_cast<double> (right) / total : 0.0;
  return truth;
}

void
expectOneInstancePerObject (const pcl::MultiTSDFMap& map)
{
  const auto scene = pcl_ge_test::shelfScene ();
  ASSERT_EQ (map.numInstances (), 4u);
  double purity = 0.0;
  const auto truth = trueLabels (map, scene, purity);
  std::set<std::uint32_t> objects;
  for (const auto& entry : truth)
    objects.insert (entry.second);
  EXPECT_EQ (objects, (std::set<std::uint32_t>{1, 2, 3, 4}));
  EXPECT_GE (purity, 0.95) << "surface points on their true object";
  std::printf ("surface points on their true object: %.2f %%\n", 100.0 * purity);
}

} // namespace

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
  map->renderLabels (kCamera, pose, labels, &depth);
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
  map->renderLabels (kCamera, pose, labels);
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
  ASSERT_TRUE (map->save (dir));
  std::string why;
  const auto loaded = pcl::MultiTSDFMap::load (dir, &why);
  ASSERT_TRUE (loaded) << why;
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

  const std::string mesh = dir + "/surface.ply";
  ASSERT_TRUE (map->saveColoredSurface (mesh));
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
    ASSERT_TRUE (map->getInstanceMesh (id, instance_mesh));
    ASSERT_GT (instance_mesh.polygons.size (), 100u) << "instance " << id;
    pcl::PointCloud<pcl::PointXYZRGBNormal> vertices;
    pcl::fromPCLPointCloud2 (instance_mesh.cloud, vertices);
    const Eigen::Vector3i c = pcl::MultiTSDFMap::instanceColor (id);
    std::size_t on_object = 0;
    for (const auto& v : vertices)
    {
      EXPECT_EQ (Eigen::Vector3i (v.r, v.g, v.b), c);
      on_object += std::abs (scene.objects[id].distance (v.getVector3fMap ())) < 2 * kFine;
    }
    EXPECT_GE (static_cast<double> (on_object) / vertices.size (), 0.95) << "instance " << id;
  }
  pcl::PolygonMesh all, objects_only;
  map->getColoredMesh (all);
  map->getColoredMesh (objects_only, false);
  EXPECT_GT (all.polygons.size (), objects_only.polygons.size ());
  ASSERT_TRUE (map->saveColoredMesh (dir + "/mesh.ply"));
  pcl::PolygonMesh reread;
  ASSERT_EQ (pcl::io::loadPLYFile (dir + "/mesh.ply", reread), 0);
  EXPECT_EQ (reread.polygons.size (), all.polygons.size ());
  ASSERT_TRUE (map->saveInstanceMeshes (dir + "/meshes"));
  for (const std::uint32_t id : map->getInstanceIds ())
    EXPECT_TRUE (std::filesystem::exists (dir + "/meshes/instance_" + std::to_string (id) + ".ply"));
  EXPECT_FALSE (map->saveColoredMesh (dir + "/mesh.xyz")); // unknown extension
  pcl::PolygonMesh none;
  EXPECT_FALSE (map->getInstanceMesh (42, none));
  EXPECT_FALSE (pcl::MultiTSDFMap ().saveColoredMesh (dir + "/empty.ply")); // nothing to write
  EXPECT_GT (map->memoryUsage (), map->getBackground ().memoryUsage ());

  // Corrupt and missing files are reported, not loaded.
  {
    std::ofstream (dir + "/instance_3.tsdf", std::ios::binary | std::ios::trunc) << "garbage";
  }
  EXPECT_FALSE (pcl::MultiTSDFMap::load (dir, &why));
  EXPECT_NE (why.find ("instance_3.tsdf"), std::string::npos) << why;
  std::filesystem::remove (dir + "/instance_3.tsdf");
  EXPECT_FALSE (pcl::MultiTSDFMap::load (dir, &why));
  {
    std::ofstream (dir + "/map.json", std::ios::trunc) << "{ not json";
  }
  EXPECT_FALSE (pcl::MultiTSDFMap::load (dir, &why));
  EXPECT_NE (why.find ("corrupt"), std::string::npos) << why;
  EXPECT_FALSE (pcl::MultiTSDFMap::load (dir + "/nowhere", &why));
  std::filesystem::remove_all (dir);
}

TEST (MultiTSDFMap, BadInputIsReported)
{
  const auto scene = pcl_ge_test::shelfScene ();
  const auto pose = pcl_ge_test::frontViews (1)[0];
  const auto labelled = pcl_ge_test::renderLabelled (scene, kCamera, pose);
  pcl::MultiTSDFMap map;
  EXPECT_FALSE (map.integrate ()); // no input

  // Labels absent: a PointXYZ cloud without a label image.
  pcl::PointCloud<pcl::PointXYZ>::Ptr xyz (new pcl::PointCloud<pcl::PointXYZ>);
  pcl::copyPointCloud (*labelled, *xyz);
  map.setInputCloud<pcl::PointXYZ> (xyz);
  map.setIntrinsics (kCamera);
  map.setSensorPose (pose);
  EXPECT_FALSE (map.integrate ());
  // A label image of the wrong size.
  map.setInputLabels (std::vector<std::uint32_t> (320 * 240, 1), 320, 240);
  EXPECT_FALSE (map.integrate ());
  // The right size works, and gives the labels.
  std::vector<std::uint32_t> labels;
  for (const auto& p : *labelled)
    labels.push_back (p.label);
  map.setInputLabels (labels, kCamera.width, kCamera.height);
  EXPECT_TRUE (map.integrate ());
  EXPECT_EQ (map.numInstances (), 4u);
  EXPECT_EQ (map.getBackground ().modificationCount (), 1u);

  // Non-rigid pose, unorganized cloud: rejected, nothing changes.
  Eigen::Isometry3f scaled = pose;
  scaled.linear () *= 1.5f;
  map.setInputCloud<pcl::PointXYZL> (labelled);
  map.setSensorPose (scaled);
  EXPECT_FALSE (map.integrate ());
  pcl::PointCloud<pcl::PointXYZL>::Ptr flat (new pcl::PointCloud<pcl::PointXYZL> (*labelled));
  flat->width = static_cast<std::uint32_t> (flat->size ());
  flat->height = 1;
  map.setInputCloud<pcl::PointXYZL> (flat);
  map.setSensorPose (pose);
  EXPECT_FALSE (map.integrate ());
  EXPECT_EQ (map.getBackground ().modificationCount (), 1u);

  // An instance id that does not exist.
  EXPECT_FALSE (map.setTargetInstance (42));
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
        ASSERT_EQ (x->voxels[i].weight, y->voxels[i].weight);
        ASSERT_EQ (x->voxels[i].sdf, y->voxels[i].sdf);
      }
    }
    EXPECT_EQ (a->getInstance (id)->observations, b->getInstance (id)->observations);
  }
}
