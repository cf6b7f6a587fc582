// Analytic test scenes for the TSDF suites: triangle meshes with their exact distance
// functions, rendered to noise-free organized clouds with RaycastScene.
#pragma once

#include <pcl_grasp_envelope/common/camera_intrinsics.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Geometry>

#include <functional>
#include <string>
#include <vector>

namespace pcl_ge_test
{

struct AnalyticScene
{
  std::string name;
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3i> triangles; ///< outward (counter-clockwise from outside)
  /** \brief Exact unsigned distance of a point to the true surface, metres. */
  std::function<float (const Eigen::Vector3f&)> distance;
  Eigen::Vector3f center = Eigen::Vector3f::Zero (); ///< where cameras look
};

/** \brief Square of side \a size in the plane z = \a height, centred on the origin. */
AnalyticScene planeScene (float size, float height);

/** \brief Sphere (fine UV tessellation, chord error < 0.05 mm). */
AnalyticScene sphereScene (const Eigen::Vector3f& center, float radius);

/** \brief Axis-aligned box. */
AnalyticScene boxScene (const Eigen::Vector3f& center, const Eigen::Vector3f& size);

/** \brief Open cup standing on z = 0 with axis z through (cx, cy): outer radius, height,
 * wall and bottom thickness \a wall (fine tessellation); optionally on a floor square. */
AnalyticScene cupScene (const Eigen::Vector2f& axis_xy, float outer_radius, float height, float wall);

/** \brief Camera-to-map pose at \a eye looking at \a target (optical z towards it, image y
 * as close to −up as possible). */
Eigen::Isometry3f lookAt (const Eigen::Vector3f& eye, const Eigen::Vector3f& target,
                          const Eigen::Vector3f& up = Eigen::Vector3f::UnitZ ());

/** \brief \a n poses on a circle of \a radius around \a target at height \a height above it. */
std::vector<Eigen::Isometry3f> posesAround (const Eigen::Vector3f& target, float radius, float height, int n,
                                            float phase = 0.f);

/** \brief Noise-free organized cloud (camera frame, NaN where nothing is hit) of \a scene. */
pcl::PointCloud<pcl::PointXYZ>::Ptr renderScene (const AnalyticScene& scene, const pcl::CameraIntrinsics& k,
                                                 const Eigen::Isometry3f& camera_to_map);

/** \brief A small camera for fast tests: 160 × 120, fx = fy = 140. */
pcl::CameraIntrinsics smallCamera ();

} // namespace pcl_ge_test
