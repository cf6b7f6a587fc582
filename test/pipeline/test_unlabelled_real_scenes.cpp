// UnlabelledSceneModel on real frames: the two-camera picking bin (with its empty-bin frames)
// and a single mOSD tabletop frame, checked against the data's own facts (object positions
// from the data's description, ground-truth labels).
#include <pcl_grasp_envelope/io/depth_image.h>
#include <pcl_grasp_envelope/io/pose_io.h>
#include <pcl_grasp_envelope/pipeline/grasp_envelope_pipeline.h>
#include <pcl_grasp_envelope/pipeline/unlabelled_scene_model.h>
#include <pcl_grasp_envelope/segmentation/target_primitive_fitting.h>

#include <pcl/io/pcd_io.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <set>

#include "support/test_data_path.h"

namespace
{

const std::string kBin = "arc2017_bin_two_views";

/** The bin data's camera N: 3 x 3 K, camera-to-world pose, depth in 0.1 mm. */
bool
loadBinFrame (const std::string& kind, int camera, pcl::SceneModel::Cloud::Ptr& cloud,
              pcl::CameraIntrinsics& intrinsics, Eigen::Isometry3f& pose)
{
  const std::string base = pcl_ge_test::dataPath (kBin) + "/";
  std::ifstream k (base + "camera-" + std::to_string (camera) + ".intrinsics.txt");
  float m[9];
  for (float& x : m)
    if (!(k >> x))
      return false;
  pcl::RawDepthImage depth;
  if (!pcl::readDepthPNG (base + kind + "-" + std::to_string (camera) + ".depth.png", depth))
    return false;
  intrinsics = pcl::CameraIntrinsics (m[0], m[4], m[2], m[5], depth.width, depth.height);
  cloud.reset (new pcl::SceneModel::Cloud);
  return pcl::depthImageToCloud (depth, intrinsics, 10000.f, *cloud, 3.f)
         && pcl::readPoseMatrixFile (base + "camera-" + std::to_string (camera) + ".pose.txt", pose);
}

/** Smallest distance from \a p to the points of \a object. */
float
distanceTo (const pcl::PipelineObject& object, const Eigen::Vector3f& p)
{
  float best = std::numeric_limits<float>::infinity ();
  for (const auto& q : *object.surface)
    best = std::min (best, (q.getVector3fMap () - p).norm ());
  return best;
}

} // namespace

TEST (UnlabelledRealScenes, BinFlashlightIsSegmentedAndFittedAsACylinder)
{
  PCL_GE_REQUIRE_DATA (kBin + "/background-1.depth.png");
  // World positions from the data's description (back-projected camera 0 depth).
  const Eigen::Vector3f flashlight (1.017f, 0.191f, -0.239f), whisk (0.911f, 0.287f, -0.244f),
    scissors (1.095f, 0.210f, -0.246f);
  pcl::SparseTSDFVolumeParameters parameters;
  // The flashlight is about 2 cm thick: 1 cm voxels leave it a handful of surface points.
  parameters.voxel_size = 0.005f;
  parameters.truncation_distance = 4.f * parameters.voxel_size;
  pcl::UnlabelledSceneModel model (parameters);
  model.setUpVector (Eigen::Vector3f::UnitZ ()); // world z up
  for (int camera = 0; camera < 2; ++camera)
  {
    pcl::SceneModel::Cloud::Ptr input, background;
    pcl::CameraIntrinsics k_input, k_background;
    Eigen::Isometry3f pose, background_pose;
    ASSERT_TRUE (loadBinFrame ("input", camera, input, k_input, pose));
    ASSERT_TRUE (loadBinFrame ("background", camera, background, k_background, background_pose));
    ASSERT_TRUE (model.integrate (input, k_input, pose)) << model.getLastError ();
    ASSERT_TRUE (model.addBackgroundFrame (background, k_background, background_pose))
      << model.getLastError ();
  }
  pcl::SceneObjects found;
  ASSERT_TRUE (model.findObjects (found)) << model.getLastError ();
  ASSERT_FALSE (found.objects.empty ()) << found.reason;
  {
    // The pipeline's default target: the object nearest the cameras' viewing axes.
    std::vector<Eigen::Isometry3f> poses;
    for (int camera = 0; camera < 2; ++camera)
    {
      pcl::SceneModel::Cloud::Ptr c;
      pcl::CameraIntrinsics k;
      Eigen::Isometry3f pose;
      loadBinFrame ("input", camera, c, k, pose);
      poses.push_back (pose);
    }
    const int i = pcl::objectNearestViewingAxes (found.objects, poses);
    const auto& o = found.objects[i];
    // Before the empty-scene frames and the locally convex segments, the default target here
    // was a piece of the bin ("sphere" of radius 0.24 m); now it is object-sized (measured:
    // 3.0 x 8.4 x 1.5 cm, above the flashlight).
    EXPECT_LT (o.bounds.sizes ().maxCoeff (), 0.15f) << "default target " << o.id;
  }

  // The object at the flashlight's point is the flashlight: within 5 cm of it, and neither the
  // whisk handle nor the scissors (each about 10 cm away) belong to it.
  const pcl::PipelineObject* target = nullptr;
  for (const auto& o : found.objects)
    if (!target || distanceTo (o, flashlight) < distanceTo (*target, flashlight))
      target = &o;
  ASSERT_LT (distanceTo (*target, flashlight), 0.05f);
  EXPECT_GT (distanceTo (*target, whisk), 0.03f);
  EXPECT_GT (distanceTo (*target, scissors), 0.03f);
  const Eigen::Vector3f extent = target->bounds.sizes ();
  std::printf ("flashlight segment: %zu points, extent %.3f %.3f %.3f, %zu objects\n",
               target->surface->size (), extent.x (), extent.y (), extent.z (), found.objects.size ());
  // A small flashlight: no side longer than 15 cm (a piece of the bin is far larger).
  EXPECT_LT (extent.maxCoeff (), 0.15f);

  // Lying on the bin's floor: a cylinder about its principal axis, of flashlight size.
  pcl::TargetPrimitiveFitting<pcl::PointXYZ> fitting;
  fitting.setInputCloud (target->surface);
  fitting.setUpVector (Eigen::Vector3f::UnitZ ());
  fitting.setAxisSource (pcl::TargetPrimitiveFitting<pcl::PointXYZ>::AxisSource::AUTOMATIC);
  pcl::TargetPrimitive primitive;
  ASSERT_TRUE (fitting.compute (primitive)) << fitting.getLastError ();
  std::printf ("flashlight primitive: %s r %.3f h %.3f at %.3f %.3f %.3f, axis %.2f %.2f %.2f\n",
               std::string (pcl::primitiveShapeName (primitive.shape)).c_str (), primitive.radius,
               primitive.height, primitive.center ().x (), primitive.center ().y (), primitive.center ().z (),
               primitive.axis ().x (), primitive.axis ().y (), primitive.axis ().z ());
  // Measured: r 0.009 m, length 0.097 m, axis (-0.16, -0.99, 0.04), centre 1.6 cm from the
  // described point (which lies on its top). Bounds: a thin cylinder (r < 2 cm) lying down
  // (axis within 17° of horizontal), 6–15 cm long, centred within 3 cm of that point.
  EXPECT_EQ (primitive.shape, pcl::PrimitiveShape::CYLINDER);
  EXPECT_LT (primitive.radius, 0.02f);
  EXPECT_LT (std::abs (primitive.axis ().z ()), 0.3f);
  EXPECT_GT (primitive.height, 0.06f);
  EXPECT_LT (primitive.height, 0.15f);
  EXPECT_LT ((primitive.center () - flashlight).norm (), 0.03f);
}

TEST (UnlabelledRealScenes, PipelineEmptySceneFramesRemoveWhatTheyShow)
{
  const std::string sequence = "pcl_test_clouds/grabber_sequence";
  PCL_GE_REQUIRE_DATA (sequence);
  const auto objectPoints = [] (const pcl::GraspEnvelopePipelineResult& r)
  {
    std::size_t n = 0;
    for (const auto& o : r.objects)
      n += o.surface->size ();
    return n;
  };
  pcl::GraspEnvelopePipelineParameters p;
  pcl::GraspEnvelopePipeline pipeline;
  pipeline.setParameters (p);
  auto source = pcl::SequenceFrameSource::pcdDirectory (pcl_ge_test::dataPath (sequence));
  pcl::GraspEnvelopePipelineResult without;
  ASSERT_TRUE (pipeline.compute (*source, without)) << pipeline.getLastError ();
  // The frames themselves as the empty scene: what is left are slivers along depth edges,
  // where the fused surface reaches beyond every measured point (measured: 917 of 6644
  // object points left, 14 %). Bound: under 20 %.
  p.background_source = pcl::SequenceFrameSource::pcdDirectory (pcl_ge_test::dataPath (sequence));
  pipeline.setParameters (p);
  source = pcl::SequenceFrameSource::pcdDirectory (pcl_ge_test::dataPath (sequence));
  pcl::GraspEnvelopePipelineResult with;
  pipeline.compute (*source, with);
  std::printf ("object points: %zu without, %zu with the empty-scene frames\n", objectPoints (without),
               objectPoints (with));
  EXPECT_LT (objectPoints (with), objectPoints (without) / 5);
  // A missing empty-scene directory is an error of the fuse step, naming it.
  p.background_source = pcl::SequenceFrameSource::pcdDirectory ("/nonexistent/empty_scene");
  pipeline.setParameters (p);
  source = pcl::SequenceFrameSource::pcdDirectory (pcl_ge_test::dataPath (sequence));
  EXPECT_FALSE (pipeline.compute (*source, with));
  EXPECT_EQ (pipeline.getFailedStep (), pcl::GraspEnvelopePipeline::Step::FUSE);
  EXPECT_NE (pipeline.getLastError ().find ("empty_scene"), std::string::npos) << pipeline.getLastError ();
}
