#pragma once

#include <pcl/ModelCoefficients.h>
#include <pcl/PointIndices.h>
#include <pcl/pcl_base.h>
#include <pcl/point_cloud.h>

#include <Eigen/Core>

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

namespace pcl
{

/** \brief Supporting planes and object clusters found in an unlabelled surface cloud. */
struct InstanceSegmentation
{
  /** \brief Plane coefficients [a, b, c, d] (a·x + b·y + c·z + d = 0, unit normal oriented
   * to the up vector or, without one, towards the viewpoint), in the order removed. */
  std::vector<Eigen::Vector4f> planes;
  /** \brief Indices (into the input cloud) of each plane's inliers. */
  std::vector<pcl::PointIndices> plane_inliers;
  /** \brief Indices (into the input cloud) of each object instance, largest first. */
  std::vector<pcl::PointIndices> clusters;
};

/** \brief Object instances from a cloud without labels:
 * removes the supporting planes with pcl::SACSegmentation (RANSAC plane, or a plane
 * perpendicular to the up vector when one is given) and splits what remains with
 * pcl::EuclideanClusterExtraction.
 *
 * Meant for the surface cloud of a fused map (or a single organized frame). Objects that
 * touch each other end up in one cluster: Euclidean clustering cannot separate them, which
 * is what labels are for.
 *
 * \code
 * pcl::UnlabelledInstanceSegmentation<pcl::PointXYZ> segmentation;
 * segmentation.setInputCloud (surface);              // e.g. a fused map's surface, map frame
 * segmentation.setUpVector (Eigen::Vector3f::UnitZ ()); // supports are horizontal
 * pcl::InstanceSegmentation result;
 * if (!segmentation.segment (result))
 *   std::cerr << segmentation.getLastError () << "\n";
 * \endcode
 *
 * Precompiled for pcl::PointXYZ, pcl::PointXYZRGB, pcl::PointXYZRGBA, pcl::PointXYZRGBL and
 * pcl::PointXYZL (define PCL_NO_PRECOMPILE to instantiate it for other point types).
 */
template <typename PointT> class UnlabelledInstanceSegmentation : public pcl::PCLBase<PointT>
{
public:
  using Ptr = std::shared_ptr<UnlabelledInstanceSegmentation<PointT>>;            ///< shared pointer
  using ConstPtr = std::shared_ptr<const UnlabelledInstanceSegmentation<PointT>>; ///< shared pointer to const

  /** \brief Most planes to remove (default 1: the table or the shelf board). */
  void setMaxPlanes (int n) { max_planes_ = n; }
  /** \brief Plane inlier distance, metres (default 0.01). */
  void setPlaneDistanceThreshold (float metres) { plane_threshold_ = metres; }
  /** \brief A plane is removed only when it holds at least this fraction of the points still
   * unassigned (default 0.1), so object faces are not taken for supports. */
  void setMinPlaneFraction (float fraction) { min_plane_fraction_ = fraction; }
  /** \brief Only planes whose normal is within \a eps_angle of \a up are supports.
   * \param[in] up up direction of the cloud's frame (any length); a zero vector (the default)
   * accepts planes of any orientation
   * \param[in] eps_angle largest angle between a support's normal and \a up, radians */
  void setUpVector (const Eigen::Vector3f& up, float eps_angle = 0.26f)
  {
    up_ = up;
    eps_angle_ = eps_angle;
  }
  /** \brief Viewpoint the plane normals face when no up vector is set (default origin: the
   * camera of a camera-frame cloud). */
  void setViewpoint (const Eigen::Vector3f& viewpoint) { viewpoint_ = viewpoint; }
  /** \brief Also drops points below (on the far side of) the first plane, e.g. the floor
   * under a table; default false. */
  void setRemoveBelowFirstPlane (bool remove) { remove_below_ = remove; }
  /** \brief Euclidean cluster tolerance, metres (default 0.02). */
  void setClusterTolerance (float metres) { cluster_tolerance_ = metres; }
  /** \brief Cluster size limits in points (default 100 and unlimited).
   * \param[in] min_size clusters with fewer points are dropped
   * \param[in] max_size clusters with more points are dropped */
  void setClusterSizeLimits (std::size_t min_size, std::size_t max_size)
  {
    min_cluster_size_ = min_size;
    max_cluster_size_ = max_size;
  }

  /** \brief Runs plane removal and clustering on the input cloud (and indices); non-finite
   * points are ignored.
   * \param[out] result the planes removed and the clusters, indices into the input cloud
   * \return false with a PCL_ERROR (and getLastError()) when there is no input, no finite
   * point or a setting is out of range. Finding no plane or no cluster is not an error. */
  bool segment (InstanceSegmentation& result);

  /** \brief Why the last segment() failed (empty after a success). */
  const std::string& getLastError () const { return last_error_; }

protected:
  using pcl::PCLBase<PointT>::input_;
  using pcl::PCLBase<PointT>::indices_;

  /** \brief Reports \a message (reportError) and keeps it for getLastError(); returns false. */
  bool fail (const std::string& message);

  int max_planes_ = 1;                                   ///< most planes removed
  float plane_threshold_ = 0.01f;                        ///< plane inlier distance, metres
  float min_plane_fraction_ = 0.1f;                      ///< smallest plane, fraction of the points left
  Eigen::Vector3f up_ = Eigen::Vector3f::Zero ();        ///< support normal direction (zero: any)
  float eps_angle_ = 0.26f;                              ///< largest support tilt from up_, radians
  Eigen::Vector3f viewpoint_ = Eigen::Vector3f::Zero (); ///< plane normals face it when up_ is zero
  bool remove_below_ = false;                            ///< drop points below the first plane
  float cluster_tolerance_ = 0.02f;                      ///< Euclidean cluster tolerance, metres
  std::size_t min_cluster_size_ = 100;                   ///< smallest cluster kept, points
  std::size_t max_cluster_size_ = static_cast<std::size_t> (-1) >> 1; ///< largest cluster kept, points
  std::string last_error_;                                            ///< why the last segment() failed
};

} // namespace pcl

#ifdef PCL_NO_PRECOMPILE
#include <pcl_grasp_envelope/segmentation/impl/unlabelled_instance_segmentation.hpp>
#endif
