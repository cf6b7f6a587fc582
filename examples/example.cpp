// A downstream program built against the installed pcl_grasp_envelope package.
#include <pcl_grasp_envelope/common/camera_intrinsics.h>
#include <pcl_grasp_envelope/raycast/raycast_scene.h>

#include <pcl/point_types.h>

#include <iostream>

int
main ()
{
  // Render a 0.3 m square at 1 m into a small camera and estimate the intrinsics back.
  pcl::RaycastScene scene;
  scene.addMesh ({{-0.15f, -0.15f, 1.f}, {0.15f, -0.15f, 1.f}, {0.15f, 0.15f, 1.f}, {-0.15f, 0.15f, 1.f}},
                 {{0, 1, 2}, {0, 2, 3}});
  scene.commit ();
  const pcl::CameraIntrinsics k (80.f, 80.f, 39.5f, 29.5f, 80, 60);
  std::vector<pcl::RaycastScene::Hit> hits;
  scene.castCamera (k, Eigen::Isometry3f::Identity (), hits);
  pcl::PointCloud<pcl::PointXYZ> cloud (k.width, k.height);
  for (int v = 0; v < k.height; ++v)
    for (int u = 0; u < k.width; ++u)
    {
      const auto& h = hits[v * k.width + u];
      const float nan = std::numeric_limits<float>::quiet_NaN ();
      const Eigen::Vector3f p = h.hit () ? k.backProject (u, v, h.t) : Eigen::Vector3f (nan, nan, nan);
      cloud (u, v) = pcl::PointXYZ (p.x (), p.y (), p.z ());
    }
  pcl::CameraIntrinsics estimated;
  std::string why;
  if (!pcl::estimateIntrinsicsFromOrganizedCloud (cloud, estimated, &why))
  {
    std::cerr << "estimation failed: " << why << "\n";
    return 1;
  }
  std::cout << "fx " << estimated.fx << " cx " << estimated.cx << "\n";
  return std::abs (estimated.fx - k.fx) < 0.01f ? 0 : 1;
}
