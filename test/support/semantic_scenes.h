// Synthetic labelled scenes for the semantic-map suites: objects on a shelf board as
// triangle meshes with exact distance functions, rendered with pcl::RaycastScene into
// organized labelled clouds.
#pragma once

#include <pcl_grasp_envelope/common/camera_intrinsics.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Geometry>

#include <cstdint>
#include <string>
#include <vector>

namespace pcl_ge_test
{

struct SceneObject
{
  enum class Kind
  {
    Box,
    Cylinder,
    Sphere
  } kind
    = Kind::Box;
  std::uint32_t label = 0;                           ///< 0: background (the board)
  Eigen::Vector3f center = Eigen::Vector3f::Zero (); ///< map frame
  Eigen::Vector3f size = Eigen::Vector3f::Zero ();   ///< box: edges; cylinder: (r, r, h); sphere: (r, r, r)
  /** \brief Signed distance to the true surface (negative inside), metres. */
  float distance (const Eigen::Vector3f& p) const;
};

struct SemanticScene
{
  std::vector<SceneObject> objects; ///< including the board (label 0)
  /** \brief The object (index) whose surface is nearest \a p, and that distance. */
  int nearest (const Eigen::Vector3f& p, float* distance = nullptr) const;
};

/** \brief A 0.8 m × 0.4 m shelf board (top at z = 0) with a back panel (label 0, at
 * y = 0.2 … 0.22) and two cylinders (labels 1, 2), a sphere (3) and a box (4) standing apart
 * on it. objects[0] is the board, objects[label] object \a label, objects[5] the panel. */
SemanticScene shelfScene ();

/** \brief Camera-to-map pose at \a eye looking at \a target (image y towards −z). */
Eigen::Isometry3f lookAt (const Eigen::Vector3f& eye, const Eigen::Vector3f& target);

/** \brief \a n views from the front of the board (−y side), spread over ±\a half_angle. */
std::vector<Eigen::Isometry3f> frontViews (int n, float distance = 0.8f, float height = 0.45f,
                                           float half_angle = 0.6f);

/** \brief Organized labelled cloud (camera frame) of \a scene; Gaussian depth noise
 * \a sigma (metres) with \a seed; NaN with label 0 where nothing is hit. */
pcl::PointCloud<pcl::PointXYZL>::Ptr renderLabelled (const SemanticScene& scene,
                                                     const pcl::CameraIntrinsics& k,
                                                     const Eigen::Isometry3f& camera_to_map,
                                                     float sigma = 0.f, unsigned seed = 0);

} // namespace pcl_ge_test
