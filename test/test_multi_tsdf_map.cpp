#include <pcl_grasp_envelope/collision_map.h>
#include <pcl_grasp_envelope/grasp_envelope_estimation.h>
#include <pcl_grasp_envelope/grasp_envelope_reference.h>
#include <pcl_grasp_envelope/multi_tsdf_map.h>
#include <pcl_grasp_envelope/target_primitive_fitting.h>
#include <pcl_grasp_envelope/tsdf_volume.h>
#include <pcl_grasp_envelope/unlabelled_instance_segmentation.h>

#include "common/semantic_scenes.h"
#include "common/test_data_path.h"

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

namespace {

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
    auto cloud = pcl_ge_test::renderLabelled (scene, kCamera, views[f], 0.001f, static_cast<unsigned> (f + 1));
    if (mode == pcl::InstanceLabelMode::PerFrameSegments)
      for (auto& pt : *cloud)
        if (pt.label != 0)
          pt.label = 100 + ((pt.label * 7 + f * 3) % 11);  // ids that mean nothing across frames
    std::map<std::uint32_t, std::string> classes;
    for (const auto& o : scene.objects)
      if (o.label != 0)
      {
        const std::uint32_t seg = mode == pcl::InstanceLabelMode::PerFrameSegments ? 100 + ((o.label * 7 + f * 3) % 11) : o.label;
        classes[seg] = o.kind == pcl_ge_test::SceneObject::Kind::Sphere ? "ball"
                     : o.kind == pcl_ge_test::SceneObject::Kind::Cylinder ? "can" : "box";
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
  const auto map = fuseShelf (pcl::InstanceLabelMode::ConsistentIds);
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
  const auto map = fuseShelf (pcl::InstanceLabelMode::PerFrameSegments);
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
  const auto map = fuseShelf (pcl::InstanceLabelMode::ConsistentIds);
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
  const auto map = fuseShelf (pcl::InstanceLabelMode::ConsistentIds);
  const auto scene = pcl_ge_test::shelfScene ();
  pcl::PointCloud<pcl::PointXYZ> background;
  pcl::detail::extractSurfacePoints (map->getBackground (), background);
  ASSERT_GT (background.size (), 1000u);
  std::size_t on_objects = 0;
  for (const auto& p : background)
  {
    float d = 0.f;
    const int i = scene.nearest (p.getVector3fMap (), &d);
    on_objects += scene.objects[i].label != 0 && p.z > 0.01f;  // above the board: an object surface
  }
  EXPECT_LT (static_cast<double> (on_objects) / background.size (), 0.01)
      << on_objects << " of " << background.size () << " background surface points lie on objects";

  // The same frames without labels put the objects into the background: the test can fail.
  pcl::TSDFVolume plain (map->getParameters ().background);
  const auto views = pcl_ge_test::frontViews (4);
  for (const auto& pose : views)
  {
    auto cloud = pcl_ge_test::renderLabelled (scene, kCamera, pose);
    plain.setInputCloud<pcl::PointXYZL> (cloud);
    plain.setIntrinsics (kCamera);
    plain.setSensorPose (pose);
    ASSERT_TRUE (plain.integrate ());
  }
  pcl::detail::extractSurfacePoints (plain, background);
  std::size_t plain_on_objects = 0;
  for (const auto& p : background)
    plain_on_objects += scene.objects[scene.nearest (p.getVector3fMap ())].label != 0 && p.z > 0.01f;
  EXPECT_GT (static_cast<double> (plain_on_objects) / background.size (), 0.1);
}

TEST (MultiTSDFMap, FittedPrimitivesOfInstancesWithinOneVoxel)
{
  const auto map = fuseShelf (pcl::InstanceLabelMode::PerFrameSegments);
  const auto scene = pcl_ge_test::shelfScene ();
  double purity = 0.0;
  const auto truth = trueLabels (*map, scene, purity);
  for (const auto& [id, label] : truth)
  {
    const pcl_ge_test::SceneObject& o = scene.objects[label];
    if (o.kind == pcl_ge_test::SceneObject::Kind::Box)
      continue;
    // The class ("can", "ball") picks the shape.
    pcl::TargetPrimitive primitive;
    std::string why;
    ASSERT_TRUE (map->fitInstancePrimitive (id, primitive, &why)) << why;
    SCOPED_TRACE ("object " + std::to_string (label));
    EXPECT_NEAR (primitive.radius, o.size.x (), kFine);
    EXPECT_LT ((primitive.center ().head<2> () - o.center.head<2> ()).norm (), kFine);
    if (o.kind == pcl_ge_test::SceneObject::Kind::Cylinder)
    {
      EXPECT_EQ (primitive.shape, pcl::TargetShape::Cylinder);
      EXPECT_NEAR (primitive.height, o.size.z (), kFine);
      EXPECT_NEAR (primitive.center ().z (), o.center.z (), kFine);
    }
    else
    {
      EXPECT_EQ (primitive.shape, pcl::TargetShape::Sphere);
      EXPECT_NEAR (primitive.center ().z (), o.center.z (), kFine);
    }
    // Without the class hint the residual chooses the same shape.
    pcl::PointCloud<pcl::PointXYZ>::Ptr surface (new pcl::PointCloud<pcl::PointXYZ>);
    ASSERT_TRUE (map->getInstanceSurface (id, *surface));
    pcl::TargetPrimitiveFitting<pcl::PointXYZ> fitting;
    fitting.setInputCloud (surface);
    pcl::TargetPrimitive automatic;
    ASSERT_TRUE (fitting.compute (automatic)) << fitting.getErrorMessage ();
    EXPECT_EQ (automatic.shape, primitive.shape);
    // A forced shape wins over the class.
    pcl::TargetPrimitiveFitting<pcl::PointXYZ> forced;
    forced.setShape (o.kind == pcl_ge_test::SceneObject::Kind::Sphere
                         ? pcl::TargetPrimitiveFitting<pcl::PointXYZ>::ShapeChoice::Cylinder
                         : pcl::TargetPrimitiveFitting<pcl::PointXYZ>::ShapeChoice::Sphere);
    pcl::TargetPrimitive other;
    if (map->fitInstancePrimitive (id, other, &why, &forced))
      EXPECT_NE (other.shape, primitive.shape);
    // A manual pose and size override stays available.
    pcl::TargetPrimitive manual;
    manual.shape = pcl::TargetShape::Cylinder;
    manual.pose = pcl::makePrimitivePose (o.center, Eigen::Vector3f::UnitZ ());
    manual.radius = 0.05f;
    manual.height = 0.2f;
    pcl::TargetPrimitiveFitting<pcl::PointXYZ> with_manual;
    with_manual.setManualPrimitive (manual);
    pcl::TargetPrimitive got;
    ASSERT_TRUE (map->fitInstancePrimitive (id, got, &why, &with_manual)) << why;
    EXPECT_TRUE (got.manual);
    EXPECT_FLOAT_EQ (got.radius, 0.05f);
  }
}

TEST (MultiTSDFMap, OccupancyReadsTargetOthersBackgroundAndUnknown)
{
  const auto map = fuseShelf (pcl::InstanceLabelMode::ConsistentIds);
  const auto scene = pcl_ge_test::shelfScene ();
  ASSERT_TRUE (map->setTargetInstance (1));
  const pcl_ge_test::SceneObject& target = scene.objects[1];
  // Points on the front of the surfaces (seen by the cameras at −y).
  const Eigen::Vector3f target_front = target.center - Eigen::Vector3f (0.f, target.size.x (), 0.f);
  EXPECT_EQ (map->labelAt (target_front, kFine), pcl::CellLabel::Target);
  const pcl_ge_test::SceneObject& other = scene.objects[2];
  EXPECT_EQ (map->labelAt (other.center - Eigen::Vector3f (0.f, other.size.x (), 0.f), kFine), pcl::CellLabel::OtherObject);
  EXPECT_EQ (map->labelAt ({0.3f, -0.15f, -0.001f}, 0.01f), pcl::CellLabel::Background);  // board top
  // Air just above the board in front of the objects (seen free within the truncation band;
  // farther out the scene's open sky keeps TSDFVolume from certifying whole blocks free).
  const Eigen::Vector3f air (0.3f, -0.15f, 0.025f);
  EXPECT_EQ (map->labelAt (air, 0.01f), pcl::CellLabel::Free);
  EXPECT_EQ (map->labelAt ({0.f, 0.f, -0.1f}, 0.01f), pcl::CellLabel::Unknown);             // under the board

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
    const std::uint64_t key = (std::uint64_t (c.index.x () + 1000) << 40) | (std::uint64_t (c.index.y () + 1000) << 20) | (c.index.z () + 1000);
    EXPECT_TRUE (seen.insert (key).second) << "cell listed twice";
    const Eigen::Vector3f centre = (c.index.cast<float> () + Eigen::Vector3f::Constant (0.5f)) * kFine;
    EXPECT_TRUE (region.contains (centre));
    EXPECT_NE (c.label, pcl::CellLabel::Free);
    if (c.label == pcl::CellLabel::Target && std::abs (target.distance (centre)) > 0.025f)
      ++target_off_surface;
    if (c.label == pcl::CellLabel::Background)
      for (std::size_t o = 1; o < scene.objects.size (); ++o)
        if (scene.objects[o].label != 0)
          ASSERT_GT (scene.objects[o].distance (centre), -0.01f) << "background cell inside object " << o;
  }
  EXPECT_GT (counts[pcl::CellLabel::Target], 100u);
  EXPECT_GT (counts[pcl::CellLabel::Background], 100u);
  EXPECT_GT (counts[pcl::CellLabel::Unknown], 100u);
  EXPECT_EQ (target_off_surface, 0u);
  std::vector<pcl::OccupancyCell> known;
  ASSERT_TRUE (map->getCells (region, kFine, false, known));
  EXPECT_EQ (known.size (), cells.size () - counts[pcl::CellLabel::Unknown]);

  // Every cell agrees with labelAt at its centre.
  for (std::size_t i = 0; i < known.size (); i += 7)
  {
    const Eigen::Vector3f centre = (known[i].index.cast<float> () + Eigen::Vector3f::Constant (0.5f)) * kFine;
    ASSERT_EQ (map->labelAt (centre, kFine), known[i].label) << "cell " << known[i].index.transpose ();
  }
  // Without a target the instance reads as another object.
  map->clearTargetInstance ();
  EXPECT_EQ (map->labelAt (target_front, kFine), pcl::CellLabel::OtherObject);
  EXPECT_TRUE (map->bounds ().contains (target.center));
  EXPECT_EQ (map->instanceAt (target_front), 1u);
  EXPECT_EQ (map->instanceAt (air), 0u);
}

TEST (MultiTSDFMap, SaveAndLoadKeepInstancesAndOccupancy)
{
  const auto map = fuseShelf (pcl::InstanceLabelMode::ConsistentIds);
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
  const Eigen::AlignedBox3f region (Eigen::Vector3f (-0.3f, -0.2f, -0.05f), Eigen::Vector3f (0.3f, 0.2f, 0.2f));
  std::vector<pcl::OccupancyCell> a, b;
  ASSERT_TRUE (map->getCells (region, 0.01f, true, a));
  ASSERT_TRUE (loaded->getCells (region, 0.01f, true, b));
  EXPECT_EQ (a.size (), b.size ());

  const std::string mesh = dir + "/surface.ply";
  ASSERT_TRUE (map->saveColouredSurface (mesh));
  pcl::PointCloud<pcl::PointXYZRGB> coloured;
  ASSERT_EQ (pcl::io::loadPLYFile (mesh, coloured), 0);
  std::set<std::uint32_t> colours;
  for (const auto& p : coloured)
    colours.insert (p.rgba & 0xffffff);
  EXPECT_EQ (colours.size (), 5u);  // four instances and the grey background

  // Meshes coloured by instance: each instance's mesh lies on its object, in its colour.
  const auto scene = pcl_ge_test::shelfScene ();
  for (const std::uint32_t id : map->getInstanceIds ())
  {
    pcl::PolygonMesh instance_mesh;
    ASSERT_TRUE (map->getInstanceMesh (id, instance_mesh));
    ASSERT_GT (instance_mesh.polygons.size (), 100u) << "instance " << id;
    pcl::PointCloud<pcl::PointXYZRGBNormal> vertices;
    pcl::fromPCLPointCloud2 (instance_mesh.cloud, vertices);
    const Eigen::Vector3i c = pcl::MultiTSDFMap::instanceColour (id);
    std::size_t on_object = 0;
    for (const auto& v : vertices)
    {
      EXPECT_EQ (Eigen::Vector3i (v.r, v.g, v.b), c);
      on_object += std::abs (scene.objects[id].distance (v.getVector3fMap ())) < 2 * kFine;
    }
    EXPECT_GE (static_cast<double> (on_object) / vertices.size (), 0.95) << "instance " << id;
  }
  pcl::PolygonMesh all, objects_only;
  map->getColouredMesh (all);
  map->getColouredMesh (objects_only, false);
  EXPECT_GT (all.polygons.size (), objects_only.polygons.size ());
  ASSERT_TRUE (map->saveColouredMesh (dir + "/mesh.ply"));
  pcl::PolygonMesh reread;
  ASSERT_EQ (pcl::io::loadPLYFile (dir + "/mesh.ply", reread), 0);
  EXPECT_EQ (reread.polygons.size (), all.polygons.size ());
  ASSERT_TRUE (map->saveInstanceMeshes (dir + "/meshes"));
  for (const std::uint32_t id : map->getInstanceIds ())
    EXPECT_TRUE (std::filesystem::exists (dir + "/meshes/instance_" + std::to_string (id) + ".ply"));
  EXPECT_FALSE (map->saveColouredMesh (dir + "/mesh.xyz"));  // unknown extension
  pcl::PolygonMesh none;
  EXPECT_FALSE (map->getInstanceMesh (42, none));
  EXPECT_FALSE (pcl::MultiTSDFMap ().saveColouredMesh (dir + "/empty.ply"));  // nothing to write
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
  EXPECT_FALSE (map.integrate ());  // no input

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

  EXPECT_THROW (pcl::MultiTSDFMap (pcl::MultiTSDFMap::Parameters {pcl::MultiTSDFMapParameters::makeVolume (0.f, 0.04f)}),
                pcl::PCLException);
}

TEST (MultiTSDFMap, TooFewPointsToFitAnInstanceIsAnError)
{
  const auto scene = pcl_ge_test::shelfScene ();
  const auto pose = pcl_ge_test::frontViews (1)[0];
  auto cloud = pcl_ge_test::renderLabelled (scene, kCamera, pose);
  // Keep only a sliver of object 1.
  int kept = 0;
  for (auto& p : *cloud)
    if (p.label == 1 && ++kept > 60)
      p.label = 0;
  pcl::MultiTSDFMap map;
  map.setInputCloud<pcl::PointXYZL> (cloud);
  map.setIntrinsics (kCamera);
  map.setSensorPose (pose);
  ASSERT_TRUE (map.integrate ());
  ASSERT_TRUE (map.hasInstance (1));
  pcl::TargetPrimitiveFitting<pcl::PointXYZ> fitting;
  fitting.setMinPoints (200);
  pcl::TargetPrimitive primitive;
  std::string why;
  EXPECT_FALSE (map.fitInstancePrimitive (1, primitive, &why, &fitting));
  EXPECT_NE (why.find ("too few"), std::string::npos) << why;
  EXPECT_NE (why.find ("instance 1"), std::string::npos) << why;
  EXPECT_FALSE (map.fitInstancePrimitive (42, primitive, &why));
  EXPECT_NE (why.find ("no instance with id 42"), std::string::npos) << why;
}

namespace {

/** Loads a mOSD cloud with labels mapped to object ids (label / 10 ≥ 2), 0 otherwise. */
pcl::PointCloud<pcl::PointXYZL>::Ptr
loadMosd (const std::string& name)
{
  pcl::PointCloud<pcl::PointXYZRGBL> raw;
  EXPECT_EQ (pcl::io::loadPCDFile (pcl_ge_test::dataPath ("mosd_tabletop/" + name + ".pcd"), raw), 0);
  pcl::PointCloud<pcl::PointXYZL>::Ptr cloud (new pcl::PointCloud<pcl::PointXYZL> (raw.width, raw.height));
  for (std::size_t i = 0; i < raw.size (); ++i)
  {
    (*cloud)[i].x = raw[i].x; (*cloud)[i].y = raw[i].y; (*cloud)[i].z = raw[i].z;
    (*cloud)[i].label = raw[i].label / 10 >= 2 ? raw[i].label / 10 : 0;
  }
  return cloud;
}

} // namespace

TEST (MultiTSDFMap, MosdLabelledAndUnlabelledPathsFindTheSameObjects)
{
  PCL_GE_REQUIRE_DATA ("mosd_tabletop/learn0.pcd");
  const pcl::CameraIntrinsics k = pcl::CameraIntrinsics::primeSenseDefault ();  // SOURCE.md
  for (const char* name : {"learn0", "learn8", "learn16", "learn44"})
  {
    SCOPED_TRACE (name);
    const auto cloud = loadMosd (name);
    // Labelled path: per-point labels into the semantic map.
    pcl::MultiTSDFMap::Parameters p;
    p.min_segment_pixels = 500;
    pcl::MultiTSDFMap map (p);
    map.setInputCloud<pcl::PointXYZL> (cloud);
    map.setIntrinsics (k);
    ASSERT_TRUE (map.integrate ());
    std::set<std::uint32_t> objects;
    std::map<std::uint32_t, std::size_t> pixels;
    for (const auto& pt : *cloud)
      if (pt.label != 0 && std::isfinite (pt.z))
        ++pixels[pt.label];
    for (const auto& [id, n] : pixels)
      if (n >= p.min_segment_pixels)
        objects.insert (id);
    const auto ids = map.getInstanceIds ();
    EXPECT_EQ (std::set<std::uint32_t> (ids.begin (), ids.end ()), objects);

    // Unlabelled path: the same cloud fused into one fine map, planes removed, clustered.
    pcl::TSDFVolume plain (p.instance);
    plain.setInputCloud<pcl::PointXYZL> (cloud);
    plain.setIntrinsics (k);
    ASSERT_TRUE (plain.integrate ());
    pcl::PointCloud<pcl::PointXYZ>::Ptr surface (new pcl::PointCloud<pcl::PointXYZ>);
    pcl::detail::extractSurfacePoints (plain, *surface);
    pcl::UnlabelledInstanceSegmentation<pcl::PointXYZ> seg;
    seg.setInputCloud (surface);
    seg.setClusterTolerance (0.012f);
    seg.setClusterSizeLimits (200, 10000000);
    pcl::InstanceSegmentation result;
    ASSERT_TRUE (seg.segment (result));

    // Match: each cluster's points take the instance whose surface is within 1.5 voxels.
    pcl::PointCloud<pcl::PointXYZL>::Ptr instance_surface (new pcl::PointCloud<pcl::PointXYZL>);
    for (const std::uint32_t id : ids)
    {
      pcl::PointCloud<pcl::PointXYZ> s;
      map.getInstanceSurface (id, s);
      for (const auto& q : s)
      {
        pcl::PointXYZL l;
        l.x = q.x; l.y = q.y; l.z = q.z; l.label = id;
        instance_surface->push_back (l);
      }
    }
    pcl::KdTreeFLANN<pcl::PointXYZL> tree;
    tree.setInputCloud (instance_surface);
    std::map<std::uint32_t, std::size_t> cluster_of;  // instance → clusters where it is the majority
    for (const auto& c : result.clusters)
    {
      std::map<std::uint32_t, std::size_t> votes;
      for (const int i : c.indices)
      {
        pcl::PointXYZL q;
        q.x = (*surface)[i].x; q.y = (*surface)[i].y; q.z = (*surface)[i].z;
        pcl::Indices nn (1);
        std::vector<float> d2 (1);
        if (tree.nearestKSearch (q, 1, nn, d2) == 1 && d2[0] < 0.0075f * 0.0075f)
          ++votes[(*instance_surface)[nn[0]].label];
        else
          ++votes[0];
      }
      std::uint32_t best = 0;
      std::size_t most = 0;
      for (const auto& [id, n] : votes)
        if (n > most)
          best = id, most = n;
      EXPECT_NE (best, 0u) << "a cluster of " << c.indices.size () << " points belongs to no instance";
      EXPECT_GE (static_cast<double> (most) / c.indices.size (), 0.8);
      ++cluster_of[best];
    }
    for (const std::uint32_t id : ids)
      EXPECT_EQ (cluster_of[id], 1u) << "instance " << id;
    EXPECT_EQ (result.clusters.size (), ids.size ());
  }
}

TEST (MultiTSDFMap, GraspEnvelopeEstimationReadsTargetOthersAndBackground)
{
  // Target = cylinder 1's fine map, other objects = the other instances, environment = the
  // background. With the default unknown policy (occupied for the palm) these four views
  // from the front leave every palm pose of this small grid touching unobserved space (the
  // background certifies free space in whole 8 cm blocks only), so the envelopes are checked
  // with unknown space free, and the default policy may only remove samples.
  const auto map = fuseShelf (pcl::InstanceLabelMode::ConsistentIds);
  const auto scene = pcl_ge_test::shelfScene ();
  ASSERT_TRUE (map->setTargetInstance (1));
  pcl::TargetPrimitive fitted;
  std::string why;
  ASSERT_TRUE (map->fitInstancePrimitive (1, fitted, &why)) << why;
  ASSERT_EQ (fitted.shape, pcl::TargetShape::Cylinder);

  const float res = 0.01f;
  pcl::GraspEnvelopePrimitive prim = pcl::GraspEnvelopePrimitive::cylinder (0.1f, 0.2f, 5, 40, -0.03f, 0.03f, 3);
  prim.setPose (fitted.pose);
  pcl::CollisionMapPrecompute pre;
  pre.setGripper (pcl::GripperModel::velvetFingers ());
  pre.setPrimitive (prim);
  pre.setResolution (res);
  auto collision_map = std::make_shared<pcl::CollisionMap> ();
  ASSERT_TRUE (pre.compute (*collision_map));

  pcl::GraspEnvelopeEstimation<pcl::PointXYZ> est;
  est.setOccupancySource (map);
  est.setPrimitive (prim);
  est.setCollisionMap (collision_map);
  est.setMaxEnvelopes (3);
  std::vector<pcl::GraspEnvelope> envelopes;
  ASSERT_TRUE (est.compute (envelopes)) << est.getReason ();
  EXPECT_GT (est.getTiming ().pass.target_cells, 0u);
  std::printf ("unknown palm-occupied: %zu envelopes, %zu valid samples of %zu (%s)\n", envelopes.size (),
               est.getValidCount (), est.getSampleStates ().size (), est.getReason ().c_str ());
  // The exact reference on the same occupancy (known cells as points at their centres, the
  // unknown ones occupied for the palm only is not expressible there: compare the pass with
  // unknown space free against the reference on the known cells).
  std::vector<pcl::OccupancyCell> cells;
  ASSERT_TRUE (map->getCells (pcl::detail::reachRegion (*collision_map, prim.getPose ()), res, false, cells));
  std::vector<Eigen::Vector3f> points;
  std::vector<std::uint8_t> is_target;
  std::size_t others = 0;
  for (const auto& c : cells)
  {
    points.push_back ((c.index.cast<float> () + Eigen::Vector3f::Constant (0.5f)) * res);
    is_target.push_back (c.label == pcl::CellLabel::Target);
    others += c.label == pcl::CellLabel::OtherObject;
  }
  EXPECT_GT (others, 0u) << "the reach must include other objects, or the test proves little";
  pcl::GraspEnvelopeEstimation<pcl::PointXYZ> known_only;
  known_only.setOccupancySource (map);
  known_only.setPrimitive (prim);
  known_only.setCollisionMap (collision_map);
  known_only.setUnknownPolicy (false, false);
  std::vector<pcl::GraspEnvelope> free_envelopes;
  ASSERT_TRUE (known_only.compute (free_envelopes)) << known_only.getReason ();
  ASSERT_FALSE (free_envelopes.empty ()) << known_only.getReason ();
  std::printf ("unknown free: %zu envelopes, Q %zu, %zu valid samples of %zu\n", free_envelopes.size (),
               free_envelopes[0].quality, known_only.getValidCount (), known_only.getSampleStates ().size ());
  std::vector<pcl::GraspSampleState> exact;
  pcl::reference::sampleStatesExhaustive (prim, collision_map->getGripper (), points, is_target,
                                          2.f * collision_map->getMargin (), exact);
  const auto cmp = pcl::reference::compareSampleStates (prim, known_only.getSampleStates (), exact);
  EXPECT_TRUE (cmp.sound ()) << cmp.first_problem;
  EXPECT_GT (cmp.fast_valid, 0u);
  EXPECT_EQ (pcl::reference::verifyEnvelopes (free_envelopes, exact, &why), 0u) << why;
  // Treating unknown space as palm-occupied can only remove valid samples.
  EXPECT_LE (est.getValidCount (), known_only.getValidCount ());

  // Without a target the map has no target cells: the envelope estimation says so.
  map->clearTargetInstance ();
  std::vector<pcl::GraspEnvelope> none;
  ASSERT_TRUE (known_only.compute (none)) << known_only.getReason ();
  EXPECT_TRUE (none.empty ());
  EXPECT_FALSE (known_only.getReason ().empty ());
}
