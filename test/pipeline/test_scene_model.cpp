#include <pcl_grasp_envelope/common/instance_palette.h>
// The pipeline's scene models on their own: LabelledSceneModel (semantic map: objects are its
// instances) and UnlabelledSceneModel (one TSDF: support removed, clusters), each fusing the
// synthetic shelf, finding its objects and support, meshing, and marking the target.
#include <pcl_grasp_envelope/pipeline/labelled_scene_model.h>
#include <pcl_grasp_envelope/pipeline/unlabelled_scene_model.h>

#include <pcl/common/io.h>
#include <pcl/conversions.h>
#include <pcl/exceptions.h>

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <set>

#include "support/semantic_scenes.h"

namespace
{

const pcl::CameraIntrinsics kCamera = pcl::CameraIntrinsics::primeSenseDefault ();

/** The shelf without its back panel: the board is then the one large plane, the support. */
pcl_ge_test::SemanticScene
boardScene ()
{
  pcl_ge_test::SemanticScene scene = pcl_ge_test::shelfScene ();
  scene.objects.pop_back (); // objects[5], the back panel
  return scene;
}

pcl::SceneModel::Cloud::Ptr
frameCloud (const pcl_ge_test::SemanticScene& scene, const Eigen::Isometry3f& camera_to_map, unsigned seed)
{
  const auto labelled = pcl_ge_test::renderLabelled (scene, kCamera, camera_to_map, 0.001f, seed);
  pcl::SceneModel::Cloud::Ptr cloud (new pcl::SceneModel::Cloud);
  pcl::copyPointCloud (*labelled, *cloud);
  return cloud;
}

/** Fuses the four front views of boardScene() (map frame poses). */
void
fuseFrontViews (pcl::SceneModel& model)
{
  const auto scene = boardScene ();
  const auto views = pcl_ge_test::frontViews (4);
  for (std::size_t f = 0; f < views.size (); ++f)
    EXPECT_TRUE (
      model.integrate (frameCloud (scene, views[f], static_cast<unsigned> (f + 1)), kCamera, views[f]))
      << "frame " << f;
}

/** The scene label most of \a object's surface points are nearest to, and that fraction. */
std::uint32_t
trueLabel (const pcl::PipelineObject& object, const pcl_ge_test::SemanticScene& scene, double& fraction)
{
  std::map<std::uint32_t, std::size_t> votes;
  for (const auto& p : *object.surface)
    ++votes[scene.objects[scene.nearest (p.getVector3fMap ())].label];
  std::uint32_t best = 0;
  std::size_t most = 0;
  for (const auto& [label, n] : votes)
    if (n > most)
      best = label, most = n;
  fraction = object.surface->empty () ? 0.0 : static_cast<double> (most) / object.surface->size ();
  return best;
}

/** Every object is one true object (≥ 95 % of its points nearest to it), each true object once;
 * centroid and bounds agree with the surface. */
void
expectOneObjectPerTrueObject (const std::vector<pcl::PipelineObject>& objects)
{
  const auto scene = boardScene ();
  ASSERT_EQ (objects.size (), 4u);
  std::set<std::uint32_t> labels, ids;
  for (const auto& o : objects)
  {
    ASSERT_TRUE (o.surface);
    ASSERT_FALSE (o.surface->empty ());
    double fraction = 0.0;
    const std::uint32_t label = trueLabel (o, scene, fraction);
    EXPECT_NE (label, 0u) << "object " << o.id << " is the board";
    EXPECT_GE (fraction, 0.95) << "object " << o.id;
    labels.insert (label);
    ids.insert (o.id);
    Eigen::Vector3d sum = Eigen::Vector3d::Zero ();
    for (const auto& p : *o.surface)
    {
      EXPECT_TRUE (o.bounds.contains (p.getVector3fMap ()));
      sum += p.getVector3fMap ().cast<double> ();
    }
    EXPECT_LT ((o.centroid.cast<double> () - sum / o.surface->size ()).norm (), 1e-5);
  }
  EXPECT_EQ (labels, (std::set<std::uint32_t>{1, 2, 3, 4}));
  EXPECT_EQ (ids.size (), objects.size ()) << "ids are unique";
  for (std::size_t i = 1; i < objects.size (); ++i)
    EXPECT_LT (objects[i - 1].id, objects[i].id) << "objects are in the order of their ids";
}

/** Fraction of \a object's surface points whose cell \a occupancy labels \a label. */
double
fractionLabelled (const pcl::OccupancySource& occupancy, const pcl::PipelineObject& object,
                  pcl::CellLabel label)
{
  std::size_t n = 0;
  for (const auto& p : *object.surface)
    n += occupancy.labelAt (p.getVector3fMap (), 0.01f) == label;
  return static_cast<double> (n) / object.surface->size ();
}

/** Labels of the mesh's vertices, and whether every vertex has \a color_of its label. */
std::set<std::uint32_t>
meshLabels (const pcl::PolygonMesh& mesh,
            const std::function<std::array<std::uint8_t, 3> (std::uint32_t)>& color_of, bool& colors_match)
{
  bool has_label = false, has_rgb = false;
  for (const auto& f : mesh.cloud.fields)
  {
    has_label |= f.name == "label";
    has_rgb |= f.name == "rgb" || f.name == "rgba";
  }
  EXPECT_TRUE (has_label && has_rgb) << "the mesh vertices carry label and rgb";
  pcl::PointCloud<pcl::PointXYZRGBL> vertices;
  pcl::fromPCLPointCloud2 (mesh.cloud, vertices);
  std::set<std::uint32_t> labels;
  colors_match = true;
  for (const auto& v : vertices)
  {
    labels.insert (v.label);
    const std::array<std::uint8_t, 3> c = color_of (v.label);
    colors_match &= v.r == c[0] && v.g == c[1] && v.b == c[2];
  }
  for (const auto& poly : mesh.polygons)
    for (const auto i : poly.vertices)
      EXPECT_LT (static_cast<std::size_t> (i), vertices.size ());
  return labels;
}

pcl::MultiTSDFMapParameters
labelledParameters ()
{
  pcl::MultiTSDFMapParameters p;
  p.label_mode = pcl::InstanceLabelMode::CONSISTENT_IDS;
  return p;
}

pcl::SparseTSDFVolumeParameters
unlabelledParameters ()
{
  return pcl::MultiTSDFMapParameters::makeVolume (0.005f, 0.02f);
}

/** \a scene fused from its \a n front views into a labelled model whose map frame is
 * \a scene_to_map (the views are poses in the scene), up +z of the map. */
std::unique_ptr<pcl::LabelledSceneModel>
fuseInMapFrame (const pcl_ge_test::SemanticScene& scene, const Eigen::Isometry3f& scene_to_map, int n)
{
  auto model = std::make_unique<pcl::LabelledSceneModel> (labelledParameters ());
  const auto views = pcl_ge_test::frontViews (n);
  for (std::size_t f = 0; f < views.size (); ++f)
    EXPECT_TRUE (model->integrate (frameCloud (scene, views[f], static_cast<unsigned> (f + 1)), kCamera,
                                   scene_to_map * views[f]))
      << "frame " << f;
  model->setUpVector (Eigen::Vector3f::UnitZ ());
  return model;
}

/** The object of \a found with id \a id, or null. */
const pcl::PipelineObject*
objectWithId (const pcl::SceneObjects& found, std::uint32_t id)
{
  for (const auto& o : found.objects)
    if (o.id == id)
      return &o;
  return nullptr;
}

} // namespace

// ----------------------------------------------------------------------------- labelled

TEST (LabelledSceneModel, ObjectsAreTheMapInstances)
{
  pcl::LabelledSceneModel model (labelledParameters ());
  EXPECT_TRUE (model.isLabelled ());
  fuseFrontViews (model);
  model.setUpVector (Eigen::Vector3f::UnitZ ());
  pcl::SceneObjects found;
  ASSERT_TRUE (model.findObjects (found)) << model.getLastError ();
  EXPECT_TRUE (found.reason.empty ()) << found.reason;
  expectOneObjectPerTrueObject (found.objects);
  // With consistent ids the objects carry the frames' labels.
  const auto ids = model.getMap ().getInstanceIds ();
  ASSERT_EQ (ids.size (), found.objects.size ());
  for (std::size_t i = 0; i < ids.size (); ++i)
    EXPECT_EQ (found.objects[i].id, ids[i]);
  double fraction = 0.0;
  for (const auto& o : found.objects)
    EXPECT_EQ (trueLabel (o, boardScene (), fraction), o.id);
  // The up vector is known: the labelled model does not look for the support.
  EXPECT_FALSE (found.has_support);
}

TEST (LabelledSceneModel, StaticCameraFindsTheSupportFacingTheCamera)
{
  // A static camera: its frame is the map frame, the up vector unknown.
  pcl::LabelledSceneModel model (labelledParameters ());
  const Eigen::Isometry3f view = pcl_ge_test::frontViews (1)[0];
  ASSERT_TRUE (
    model.integrate (frameCloud (boardScene (), view, 1), kCamera, Eigen::Isometry3f::Identity ()));
  pcl::SceneObjects found;
  ASSERT_TRUE (model.findObjects (found)) << model.getLastError ();
  EXPECT_EQ (found.objects.size (), 4u);
  ASSERT_TRUE (found.has_support);
  EXPECT_NEAR (found.support_normal.norm (), 1.f, 1e-5f);
  // The board's normal +z in the camera frame; oriented towards the camera (the map origin).
  const Eigen::Vector3f expected = view.linear ().transpose () * Eigen::Vector3f::UnitZ ();
  EXPECT_GT (found.support_normal.dot (expected), std::cos (0.05f)) << found.support_normal.transpose ();
}

TEST (LabelledSceneModel, OccupancyMarksTheChosenTargetAndRetargets)
{
  pcl::LabelledSceneModel model (labelledParameters ());
  fuseFrontViews (model);
  model.setUpVector (Eigen::Vector3f::UnitZ ());
  pcl::SceneObjects found;
  ASSERT_TRUE (model.findObjects (found));
  ASSERT_EQ (found.objects.size (), 4u);
  const pcl::PipelineObject& first = found.objects[0];
  const pcl::PipelineObject& second = found.objects[1];
  pcl::OccupancySource::ConstPtr occupancy;
  ASSERT_TRUE (model.getOccupancySource (first, occupancy)) << model.getLastError ();
  ASSERT_TRUE (occupancy);
  EXPECT_GE (fractionLabelled (*occupancy, first, pcl::CellLabel::TARGET), 0.95);
  EXPECT_GE (fractionLabelled (*occupancy, second, pcl::CellLabel::OTHER_OBJECT), 0.95);
  // The source is the map: choosing another target retargets it.
  pcl::OccupancySource::ConstPtr again;
  ASSERT_TRUE (model.getOccupancySource (second, again));
  EXPECT_EQ (again.get (), occupancy.get ());
  EXPECT_GE (fractionLabelled (*occupancy, second, pcl::CellLabel::TARGET), 0.95);
  EXPECT_GE (fractionLabelled (*occupancy, first, pcl::CellLabel::OTHER_OBJECT), 0.95);

  pcl::PipelineObject stranger = first;
  stranger.id = 99;
  EXPECT_FALSE (model.getOccupancySource (stranger, again));
  EXPECT_NE (model.getLastError ().find ("no instance 99"), std::string::npos) << model.getLastError ();
}

TEST (LabelledSceneModel, MeshColorsEachInstance)
{
  pcl::LabelledSceneModel model (labelledParameters ());
  fuseFrontViews (model);
  pcl::PolygonMesh mesh;
  model.getColoredMesh (mesh);
  EXPECT_GT (mesh.polygons.size (), 1000u);
  bool colors_match = false;
  const auto labels = meshLabels (
    mesh, [] (std::uint32_t id) { return pcl::instanceColor (id); }, colors_match);
  EXPECT_EQ (labels, (std::set<std::uint32_t>{0, 1, 2, 3, 4}));
  EXPECT_TRUE (colors_match);
}

TEST (LabelledSceneModel, UnfusableFrameLeavesTheModelUnchanged)
{
  pcl::LabelledSceneModel model (labelledParameters ());
  const Eigen::Isometry3f view = pcl_ge_test::frontViews (1)[0];
  pcl::SceneModel::Cloud::Ptr empty (new pcl::SceneModel::Cloud (kCamera.width, kCamera.height));
  for (auto& p : *empty)
    p.x = p.y = p.z = std::numeric_limits<float>::quiet_NaN ();
  EXPECT_FALSE (model.integrate (empty, kCamera, view));
  pcl::SceneObjects found;
  ASSERT_TRUE (model.findObjects (found)) << "no objects is not a failure";
  EXPECT_TRUE (found.objects.empty ());
  EXPECT_FALSE (found.reason.empty ());
  // Later frames still fuse.
  EXPECT_TRUE (model.integrate (frameCloud (boardScene (), view, 1), kCamera, view));
  model.setUpVector (Eigen::Vector3f::UnitZ ());
  ASSERT_TRUE (model.findObjects (found));
  EXPECT_EQ (found.objects.size (), 4u);
}

TEST (LabelledSceneModel, TooSmallInstancesAreNoObjects)
{
  pcl::LabelledSceneModel model (labelledParameters ());
  fuseFrontViews (model);
  model.setUpVector (Eigen::Vector3f::UnitZ ());
  model.setMinObjectPoints (std::numeric_limits<std::size_t>::max ());
  pcl::SceneObjects found;
  ASSERT_TRUE (model.findObjects (found));
  EXPECT_TRUE (found.objects.empty ());
  EXPECT_NE (found.reason.find ("4 labelled instances"), std::string::npos) << found.reason;
}

// The support under each object is the board: in a map frame where the board is level and in
// one where it is tilted by 10° (within the 15° the model accepts), the plane's normal is the
// board's (along up) and its offset the board top's.
TEST (LabelledSceneModel, SupportBelowIsTheBoardUnderEachObject)
{
  for (const float tilt_degrees : {0.f, 10.f})
  {
    SCOPED_TRACE ("tilt " + std::to_string (tilt_degrees) + " deg");
    const Eigen::Isometry3f scene_to_map
      = Eigen::Translation3f (0.1f, -0.2f, 0.7f)
        * Eigen::AngleAxisf (tilt_degrees * static_cast<float> (M_PI) / 180.f,
                             Eigen::Vector3f (1.f, 1.f, 0.f).normalized ());
    const auto model = fuseInMapFrame (boardScene (), scene_to_map, 4);
    pcl::SceneObjects found;
    ASSERT_TRUE (model->findObjects (found)) << model->getLastError ();
    ASSERT_EQ (found.objects.size (), 4u);
    // The board's top, z = 0 in the scene.
    const Eigen::Vector3f normal = scene_to_map.linear () * Eigen::Vector3f::UnitZ ();
    const float offset = -normal.dot (scene_to_map.translation ());
    for (const auto& object : found.objects)
    {
      Eigen::Vector4f plane;
      ASSERT_TRUE (model->findSupportBelow (object, Eigen::Vector3f::UnitZ (), plane))
        << "object " << object.id;
      // Unit normal along up, within 1.5° of the board's; offset within 6 mm: the plane is
      // fitted to the centres of the background's 10 mm evidence cells, up to half a cell from
      // the points they hold (the level board's top lies on a cell boundary), plus 1 mm.
      // Measured: at most 0.9° and 4.1 mm (the box, whose region reaches the board's front
      // edge and face).
      EXPECT_NEAR (plane.head<3> ().norm (), 1.f, 1e-5f);
      EXPECT_GT (plane.head<3> ().dot (Eigen::Vector3f::UnitZ ()), 0.f);
      const float angle = std::acos (std::min (1.f, plane.head<3> ().dot (normal)));
      EXPECT_LT (angle, 1.5f * static_cast<float> (M_PI) / 180.f) << "object " << object.id;
      EXPECT_NEAR (plane[3], offset, 0.006f) << "object " << object.id;
      std::printf ("tilt %.0f: object %u: normal off by %.2f deg, offset %+.4f m\n", tilt_degrees, object.id,
                   angle * 180.f / M_PI, plane[3] - offset);
    }
  }
}

// No support where the background under the target is no plane within 15° of up: the board
// tilted by 25° (a strip of its cells lies within the threshold of a plane at the limit, which
// is not the board's).
TEST (LabelledSceneModel, NoSupportBelowOnASteeperBoard)
{
  const Eigen::Isometry3f scene_to_map (Eigen::AngleAxisf (25.f * static_cast<float> (M_PI) / 180.f,
                                                           Eigen::Vector3f (1.f, 1.f, 0.f).normalized ()));
  const auto model = fuseInMapFrame (boardScene (), scene_to_map, 4);
  pcl::SceneObjects found;
  ASSERT_TRUE (model->findObjects (found)) << model->getLastError ();
  ASSERT_FALSE (found.objects.empty ());
  for (const auto& object : found.objects)
  {
    Eigen::Vector4f plane;
    EXPECT_FALSE (model->findSupportBelow (object, Eigen::Vector3f::UnitZ (), plane))
      << "object " << object.id;
  }
}

// No background under the target, no support: a cylinder hanging 15 cm above the board (its
// foot beyond the 8 cm the model looks below it) and the same scene without the board.
TEST (LabelledSceneModel, NoSupportBelowWithoutBackgroundUnderTheTarget)
{
  pcl_ge_test::SemanticScene hanging = boardScene ();
  hanging.objects[2].center.z () += 0.15f;
  pcl_ge_test::SemanticScene no_board = boardScene ();
  no_board.objects.erase (no_board.objects.begin ()); // objects[0], the board
  for (const auto* scene : {&hanging, &no_board})
  {
    SCOPED_TRACE (scene == &hanging ? "hanging cylinder" : "no board");
    const auto model = fuseInMapFrame (*scene, Eigen::Isometry3f::Identity (), 2);
    pcl::SceneObjects found;
    ASSERT_TRUE (model->findObjects (found)) << model->getLastError ();
    const pcl::PipelineObject* cylinder = objectWithId (found, 2);
    ASSERT_NE (cylinder, nullptr);
    Eigen::Vector4f plane = Eigen::Vector4f::Constant (7.f);
    EXPECT_FALSE (model->findSupportBelow (*cylinder, Eigen::Vector3f::UnitZ (), plane));
    EXPECT_EQ (plane, Eigen::Vector4f::Constant (7.f)) << "untouched";
    // The object that still stands on the board has it.
    const pcl::PipelineObject* standing = objectWithId (found, 1);
    ASSERT_NE (standing, nullptr);
    EXPECT_EQ (model->findSupportBelow (*standing, Eigen::Vector3f::UnitZ (), plane), scene == &hanging);
  }
  // Bad input: no up direction, an object without points.
  const auto model = fuseInMapFrame (boardScene (), Eigen::Isometry3f::Identity (), 2);
  pcl::SceneObjects found;
  ASSERT_TRUE (model->findObjects (found));
  ASSERT_FALSE (found.objects.empty ());
  Eigen::Vector4f plane;
  EXPECT_FALSE (model->findSupportBelow (found.objects.front (), Eigen::Vector3f::Zero (), plane));
  EXPECT_FALSE (model->findSupportBelow (pcl::PipelineObject (), Eigen::Vector3f::UnitZ (), plane));
}

// --------------------------------------------------------------------------- unlabelled

TEST (UnlabelledSceneModel, ObjectsAreClustersAboveTheSupport)
{
  pcl::UnlabelledSceneModel model (unlabelledParameters ());
  EXPECT_FALSE (model.isLabelled ());
  fuseFrontViews (model);
  model.setUpVector (Eigen::Vector3f::UnitZ ());
  pcl::SceneObjects found;
  ASSERT_TRUE (model.findObjects (found)) << model.getLastError ();
  EXPECT_TRUE (found.reason.empty ()) << found.reason;
  expectOneObjectPerTrueObject (found.objects);
  // Numbered 1, 2, … by decreasing size.
  for (std::size_t i = 0; i < found.objects.size (); ++i)
  {
    EXPECT_EQ (found.objects[i].id, static_cast<std::uint32_t> (i + 1));
    if (i > 0)
      EXPECT_LE (found.objects[i].surface->size (), found.objects[i - 1].surface->size ());
  }
  ASSERT_TRUE (found.has_support);
  EXPECT_GT (found.support_normal.dot (Eigen::Vector3f::UnitZ ()), std::cos (0.05f))
    << found.support_normal.transpose ();
  // Nothing of the board is left in an object: all points above its top (z = 0).
  for (const auto& o : found.objects)
    EXPECT_GT (o.bounds.min ().z (), -0.005f) << "object " << o.id;
}

TEST (UnlabelledSceneModel, StaticCameraFindsTheSupportFacingTheCamera)
{
  pcl::UnlabelledSceneModel model (unlabelledParameters ());
  const Eigen::Isometry3f view = pcl_ge_test::frontViews (1)[0];
  ASSERT_TRUE (
    model.integrate (frameCloud (boardScene (), view, 1), kCamera, Eigen::Isometry3f::Identity ()));
  pcl::SceneObjects found;
  ASSERT_TRUE (model.findObjects (found)) << model.getLastError ();
  // The single frame is segmented itself: each object is one true object (camera frame here).
  std::set<std::uint32_t> labels;
  for (const auto& o : found.objects)
  {
    pcl::PipelineObject in_map = o;
    in_map.surface.reset (new pcl::PointCloud<pcl::PointXYZ>);
    for (const auto& p : *o.surface)
    {
      pcl::PointXYZ q;
      q.getVector3fMap () = view * p.getVector3fMap ();
      in_map.surface->push_back (q);
    }
    double fraction = 0.0;
    labels.insert (trueLabel (in_map, boardScene (), fraction));
    EXPECT_GE (fraction, 0.95) << "object " << o.id;
  }
  EXPECT_EQ (labels, (std::set<std::uint32_t>{1, 2, 3, 4}));
  EXPECT_EQ (found.objects.size (), 4u);
  ASSERT_TRUE (found.has_support);
  const Eigen::Vector3f expected = view.linear ().transpose () * Eigen::Vector3f::UnitZ ();
  EXPECT_GT (found.support_normal.dot (expected), std::cos (0.05f)) << found.support_normal.transpose ();
}

TEST (UnlabelledSceneModel, OccupancyMarksOnlyTheTargetCluster)
{
  pcl::UnlabelledSceneModel model (unlabelledParameters ());
  fuseFrontViews (model);
  model.setUpVector (Eigen::Vector3f::UnitZ ());
  pcl::SceneObjects found;
  ASSERT_TRUE (model.findObjects (found));
  ASSERT_EQ (found.objects.size (), 4u);
  const pcl::PipelineObject& target = found.objects[1];
  pcl::OccupancySource::ConstPtr occupancy;
  ASSERT_TRUE (model.getOccupancySource (target, occupancy)) << model.getLastError ();
  ASSERT_TRUE (occupancy);
  EXPECT_GE (fractionLabelled (*occupancy, target, pcl::CellLabel::TARGET), 0.9);
  for (const auto& o : found.objects)
    if (o.id != target.id)
      EXPECT_EQ (fractionLabelled (*occupancy, o, pcl::CellLabel::TARGET), 0.0) << "object " << o.id;

  pcl::PipelineObject hollow;
  hollow.id = 7;
  EXPECT_FALSE (model.getOccupancySource (hollow, occupancy));
  EXPECT_NE (model.getLastError ().find ("object 7"), std::string::npos) << model.getLastError ();
}

TEST (UnlabelledSceneModel, MeshIsGreyThenColoredByObject)
{
  pcl::UnlabelledSceneModel model (unlabelledParameters ());
  fuseFrontViews (model);
  pcl::PolygonMesh mesh;
  model.getColoredMesh (mesh);
  EXPECT_GT (mesh.polygons.size (), 1000u);
  bool colors_match = false;
  auto labels = meshLabels (
    mesh, [] (std::uint32_t) { return pcl::instanceColor (0); }, colors_match);
  EXPECT_EQ (labels, (std::set<std::uint32_t>{0})) << "grey before the objects are known";
  EXPECT_TRUE (colors_match);

  model.setUpVector (Eigen::Vector3f::UnitZ ());
  pcl::SceneObjects found;
  ASSERT_TRUE (model.findObjects (found));
  ASSERT_EQ (found.objects.size (), 4u);
  model.getColoredMesh (mesh);
  labels = meshLabels (
    mesh, [] (std::uint32_t id) { return pcl::instanceColor (id); }, colors_match);
  EXPECT_EQ (labels, (std::set<std::uint32_t>{0, 1, 2, 3, 4})) << "the board and the four objects";
  EXPECT_TRUE (colors_match);
}

TEST (UnlabelledSceneModel, EmptySceneFramesAreBackground)
{
  // The "empty" scene still holds object 1: it is background, the other three are objects.
  pcl_ge_test::SemanticScene empty = boardScene ();
  empty.objects.resize (2); // the board and object 1
  pcl::UnlabelledSceneModel model (unlabelledParameters ());
  fuseFrontViews (model);
  model.setUpVector (Eigen::Vector3f::UnitZ ());
  const auto views = pcl_ge_test::frontViews (4);
  for (std::size_t f = 0; f < views.size (); ++f)
    ASSERT_TRUE (model.addBackgroundFrame (frameCloud (empty, views[f], static_cast<unsigned> (f + 11)),
                                           kCamera, views[f]))
      << model.getLastError ();
  EXPECT_EQ (model.numBackgroundFrames (), 4u);
  pcl::SceneObjects found;
  ASSERT_TRUE (model.findObjects (found)) << model.getLastError ();
  const auto scene = boardScene ();
  std::set<std::uint32_t> labels;
  for (const auto& o : found.objects)
  {
    double fraction = 0.0;
    labels.insert (trueLabel (o, scene, fraction));
    EXPECT_GE (fraction, 0.95) << "object " << o.id;
  }
  EXPECT_EQ (labels, (std::set<std::uint32_t>{2, 3, 4}));

  // Bad empty-scene frames are refused, naming the problem.
  pcl::SceneModel::Cloud::Ptr unorganized (new pcl::SceneModel::Cloud);
  unorganized->resize (10);
  EXPECT_FALSE (model.addBackgroundFrame (unorganized, kCamera, views[0]));
  EXPECT_NE (model.getLastError ().find ("organized"), std::string::npos) << model.getLastError ();
  Eigen::Isometry3f scaled = views[0];
  scaled.linear () *= 2.f;
  EXPECT_FALSE (model.addBackgroundFrame (frameCloud (empty, views[0], 1), kCamera, scaled));
  EXPECT_NE (model.getLastError ().find ("rigid"), std::string::npos) << model.getLastError ();
}

TEST (UnlabelledSceneModel, NothingFusedIsAnError)
{
  pcl::UnlabelledSceneModel model (unlabelledParameters ());
  pcl::SceneObjects found;
  EXPECT_FALSE (model.findObjects (found));
  EXPECT_NE (model.getLastError ().find ("no surface"), std::string::npos) << model.getLastError ();
}

TEST (UnlabelledSceneModel, SegmentationSettingsApply)
{
  pcl::UnlabelledSceneModel model (unlabelledParameters ());
  fuseFrontViews (model);
  model.setUpVector (Eigen::Vector3f::UnitZ ());
  // Clusters must be larger than the whole map: none is left, which is not an error.
  model.getSegmentation ().setClusterSizeLimits (100000000, 200000000);
  pcl::SceneObjects found;
  ASSERT_TRUE (model.findObjects (found)) << model.getLastError ();
  EXPECT_TRUE (found.objects.empty ());
  EXPECT_TRUE (found.has_support);
  EXPECT_NE (found.reason.find ("above the support plane"), std::string::npos) << found.reason;
  // An impossible setting is a failure, with the segmentation's reason.
  model.getSegmentation ().setClusterTolerance (-1.f);
  EXPECT_FALSE (model.findObjects (found));
  EXPECT_NE (model.getLastError ().find ("cluster tolerance"), std::string::npos) << model.getLastError ();
  // The single-frame segmentation has its own settings.
  EXPECT_EQ (model.getFrameSegmentation ().getClusterMethod (),
             pcl::UnlabelledSceneModel::FrameSegmentation::ClusterMethod::LOCALLY_CONVEX);
}

TEST (SceneModels, InvalidMapSettingsThrow)
{
  pcl::SparseTSDFVolumeParameters bad = unlabelledParameters ();
  bad.voxel_size = -1.f;
  EXPECT_THROW (pcl::UnlabelledSceneModel model (bad), pcl::PCLException);
  pcl::MultiTSDFMapParameters bad_map = labelledParameters ();
  bad_map.instance.voxel_size = 0.f;
  EXPECT_THROW (pcl::LabelledSceneModel model (bad_map), pcl::PCLException);
}
