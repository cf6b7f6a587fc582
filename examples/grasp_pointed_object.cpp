// "Grasp the object I point at in this PCD": the points around a given point above the support
// plane are the target; a cylinder is fitted to them, the grasp envelopes of the velvet_fingers
// gripper extracted, and the representative grasp and its pre-grasp printed as 4 x 4 matrices
// (map frame = the cloud's frame).
//
//   grasp_pointed_object SCENE.pcd X Y Z [MAP.gecm]
//
// Without MAP.gecm the collision map is built first (about a second).
#include <pcl_grasp_envelope/envelope/grasp_envelope_estimation.h>
#include <pcl_grasp_envelope/segmentation/target_primitive_fitting.h>

#include <pcl/ModelCoefficients.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/segmentation/sac_segmentation.h>

#include <cstdlib>
#include <iostream>

int
main (int argc, char** argv)
{
  if (argc < 5)
  {
    std::cerr << "usage: " << argv[0] << " SCENE.pcd X Y Z [MAP.gecm]\n";
    return 2;
  }
  auto scene = std::make_shared<pcl::PointCloud<pcl::PointXYZ>> ();
  if (pcl::io::loadPCDFile (argv[1], *scene) < 0 || scene->empty ())
  {
    std::cerr << "cannot read " << argv[1] << "\n";
    return 1;
  }
  const Eigen::Vector3f pointed (std::strtof (argv[2], nullptr), std::strtof (argv[3], nullptr),
                                 std::strtof (argv[4], nullptr));

  // The support plane: its normal is "up", its inliers are not the object.
  pcl::SACSegmentation<pcl::PointXYZ> plane;
  plane.setModelType (pcl::SACMODEL_PLANE);
  plane.setMethodType (pcl::SAC_RANSAC);
  plane.setDistanceThreshold (0.01);
  plane.setInputCloud (scene);
  pcl::PointIndices support;
  pcl::ModelCoefficients coefficients;
  plane.segment (support, coefficients);
  if (coefficients.values.size () != 4)
  {
    std::cerr << "no support plane found\n";
    return 1;
  }
  Eigen::Vector4f p (coefficients.values[0], coefficients.values[1], coefficients.values[2],
                     coefficients.values[3]);
  p /= p.head<3> ().norm ();
  if (p.head<3> ().dot (pointed) + p[3] < 0.f)
    p = -p; // up: towards the pointed point

  // The target: points within 12 cm of the pointed point and 1.5 cm above the plane.
  auto target = std::make_shared<pcl::PointIndices> ();
  for (int i = 0; i < static_cast<int> (scene->size ()); ++i)
  {
    const Eigen::Vector3f q = (*scene)[i].getVector3fMap ();
    if (q.allFinite () && (q - pointed).norm () < 0.12f && p.head<3> ().dot (q) + p[3] > 0.015f)
      target->indices.push_back (i);
  }
  if (target->indices.size () < 20)
  {
    std::cerr << "only " << target->indices.size () << " points near (" << pointed.transpose () << ")\n";
    return 1;
  }

  // Fit the target's cylinder: it places the grasp primitive.
  auto target_cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZ>> (*scene, target->indices);
  pcl::TargetPrimitiveFitting<pcl::PointXYZ> fitting;
  fitting.setInputCloud (target_cloud);
  fitting.setUpVector (p.head<3> ());
  fitting.setShape (pcl::TargetPrimitiveFitting<pcl::PointXYZ>::ShapeChoice::CYLINDER);
  pcl::TargetPrimitive fitted;
  if (!fitting.compute (fitted))
  {
    std::cerr << "no cylinder fits the target: " << fitting.getLastError () << "\n";
    return 1;
  }

  // The collision map: of the gripper, the sample grid and the cell size.
  const pcl::GripperModel gripper = pcl::GripperModel::velvetFingers ();
  pcl::GraspEnvelopePrimitive primitive = pcl::GraspEnvelopePrimitive::cylinder ();
  auto map = std::make_shared<pcl::CollisionMap> ();
  if (argc > 5)
  {
    if (!map->load (argv[5], gripper, primitive, 0.01f))
      return 1; // the reason is logged
  }
  else
  {
    pcl::CollisionMapPrecompute pre;
    pre.setGripper (gripper);
    pre.setPrimitive (primitive);
    pre.setResolution (0.01f);
    if (!pre.compute (*map))
      return 1;
  }

  // Envelopes: the scene is the whole cloud, the target its indices.
  primitive.setPose (fitted.pose);
  pcl::GraspEnvelopeEstimation<pcl::PointXYZ> estimation;
  estimation.setInputCloud (scene);
  estimation.setTargetIndices (pcl::PointIndices::ConstPtr (target));
  estimation.setPrimitive (primitive);
  estimation.setCollisionMap (map);
  estimation.setTargetShape (fitted.shape, fitted.pose, fitted.radius, fitted.height);
  estimation.setMaxEnvelopes (3);
  std::vector<pcl::GraspEnvelope> envelopes;
  if (!estimation.compute (envelopes))
  {
    std::cerr << estimation.getLastError () << "\n";
    return 1;
  }
  if (envelopes.empty ())
  {
    std::cout << "no grasp: " << estimation.getNoEnvelopeReason () << "\n";
    return 0;
  }
  const pcl::Grasp grasp = envelopes.front ().representativeGrasp (gripper, 0.1f);
  std::cout << envelopes.size () << " envelope(s), the best with " << envelopes.front ().quality
            << " postures\n"
            << "grasp (gripper frame in the map frame):\n"
            << grasp.pose.matrix () << "\npre-grasp, 0.1 m back along the approach axis:\n"
            << grasp.pre_grasp.matrix () << "\nopen to " << grasp.opening () << " rad (fingertips "
            << grasp.width << " m apart), approach, close\n";
  return 0;
}
