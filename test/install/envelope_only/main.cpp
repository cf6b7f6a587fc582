// Grasp envelopes of a can on a table from a plain point cloud, with nothing but the envelope
// module: the gripper, the primitive, the collision map and the collision pass.
#include <pcl_grasp_envelope/envelope/collision_map.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_estimation.h>
#include <pcl_grasp_envelope/envelope/max_volume_box.h>

#include <pcl/point_types.h>

#include <cmath>
#include <iostream>
#include <vector>

int
main ()
{
  // A can of radius 3.5 cm and height 12 cm standing on a 60 × 60 cm table at z = 0.
  pcl::PointCloud<pcl::PointXYZ>::Ptr scene (new pcl::PointCloud<pcl::PointXYZ>);
  std::vector<int> can;
  for (float x = -0.3f; x <= 0.3f; x += 0.005f)
    for (float y = -0.3f; y <= 0.3f; y += 0.005f)
      if (std::hypot (x, y) > 0.04f)
        scene->push_back ({x, y, 0.f});
  for (float z = 0.005f; z <= 0.12f; z += 0.005f)
    for (int a = 0; a < 64; ++a)
    {
      const float t = static_cast<float> (2.0 * M_PI * a / 64);
      can.push_back (static_cast<int> (scene->size ()));
      scene->push_back ({0.035f * std::cos (t), 0.035f * std::sin (t), z});
    }

  pcl::GraspEnvelopePrimitive primitive = pcl::GraspEnvelopePrimitive::cylinder ();
  primitive.setPose (Eigen::Isometry3f (Eigen::Translation3f (0.f, 0.f, 0.06f)));
  const pcl::GripperModel gripper = pcl::GripperModel::velvetFingers ();

  pcl::CollisionMapPrecompute precompute;
  precompute.setGripper (gripper);
  precompute.setPrimitive (primitive);
  precompute.setResolution (0.01f);
  auto map = std::make_shared<pcl::CollisionMap> ();
  if (!precompute.compute (*map))
    return 1;

  pcl::GraspEnvelopeEstimation<pcl::PointXYZ> estimation;
  estimation.setInputCloud (scene);
  estimation.setIndices (can);
  estimation.setPrimitive (primitive);
  estimation.setGripper (gripper);
  estimation.setCollisionMap (map);
  std::vector<pcl::GraspEnvelope> envelopes;
  if (!estimation.compute (envelopes) || envelopes.empty ())
  {
    std::cerr << "no envelope\n";
    return 1;
  }
  std::cout << envelopes.size () << " envelopes, best Q = " << envelopes.front ().quality << "\n";
  return envelopes.front ().quality > 0 ? 0 : 1;
}
