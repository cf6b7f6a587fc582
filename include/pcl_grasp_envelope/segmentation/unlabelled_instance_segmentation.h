#pragma once

#include <pcl/ModelCoefficients.h>
#include <pcl/PointIndices.h>
#include <pcl/pcl_base.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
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

/** \brief Object instances from a cloud without labels: removes the supporting planes, then
 * splits what remains into objects.
 *
 * Supports: on an organized cloud (a sensor frame), pcl::OrganizedMultiPlaneSegmentation on
 * pcl::IntegralImageNormalEstimation normals finds the planar regions; otherwise
 * pcl::SACSegmentation fits them (RANSAC plane, or a plane perpendicular to the up vector when
 * one is given). The largest plane that qualifies is removed, with the points on its free side
 * within the plane distance whose normal is parallel to it (and, optionally, everything below).
 *
 * Objects: by default (ClusterMethod::LOCALLY_CONVEX) pcl::SupervoxelClustering followed by
 * pcl::LCCPSegmentation: supervoxels are merged across convex and smooth edges and cut at
 * concave ones, so objects that touch each other or stand on each other are split where
 * their surfaces meet in a concave crease, and objects apart stay apart (supervoxels are
 * adjacent only within one voxel). ClusterMethod::EUCLIDEAN is plain
 * pcl::EuclideanClusterExtraction, which merges everything that touches.
 *
 * Points known to be background (setBackgroundIndices(), e.g. by subtracting an empty-scene
 * frame) help to find the supports but never belong to an object.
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
 * Organized clouds with the viewpoint at the origin (the default) are taken to be in their
 * camera's optical frame: their supervoxels use PCL's single camera transform (voxels grow
 * with depth, as the pixel footprint does).
 *
 * Precompiled for pcl::PointXYZ, pcl::PointXYZRGB, pcl::PointXYZRGBA, pcl::PointXYZRGBL and
 * pcl::PointXYZL (define PCL_NO_PRECOMPILE to instantiate it for other point types).
 */
template <typename PointT> class UnlabelledInstanceSegmentation : public pcl::PCLBase<PointT>
{
public:
  using Ptr = std::shared_ptr<UnlabelledInstanceSegmentation<PointT>>;            ///< shared pointer
  using ConstPtr = std::shared_ptr<const UnlabelledInstanceSegmentation<PointT>>; ///< shared pointer to const

  /** \brief How the points left after plane removal are split into objects. */
  enum class ClusterMethod : std::uint8_t
  {
    EUCLIDEAN = 0,     ///< pcl::EuclideanClusterExtraction (touching objects merge)
    LOCALLY_CONVEX = 1 ///< supervoxels + pcl::LCCPSegmentation (cut at concave creases)
  };

  /** \brief The clustering method (default ClusterMethod::LOCALLY_CONVEX). */
  void setClusterMethod (ClusterMethod method) { method_ = method; }
  /** \brief The clustering method. */
  ClusterMethod getClusterMethod () const { return method_; }

  /** \brief Supervoxel sizes of the locally convex clustering, metres (default 0.0075 and
   * 0.03, about a Kinect's pixel footprint at 1.5 m and a few pixels more; for a fused map use
   * at least its voxel size).
   * \param[in] voxel_resolution the octree leaf size (also the adjacency distance)
   * \param[in] seed_resolution spacing of the supervoxel seeds (> voxel_resolution) */
  void setSupervoxelResolution (float voxel_resolution, float seed_resolution)
  {
    voxel_resolution_ = voxel_resolution;
    seed_resolution_ = seed_resolution;
  }
  /** \brief Largest concave angle between the normals of adjacent supervoxels that still
   * joins them, radians (default 30°: bowls and mugs stay whole, object-on-table or
   * object-against-object creases are cut). */
  void setConcavityTolerance (float radians) { concavity_tolerance_ = radians; }
  /** \brief Segments of fewer supervoxels are merged into their largest neighbour (default 8). */
  void setMinSegmentSupervoxels (unsigned n) { min_segment_supervoxels_ = n; }

  /** \brief Oriented surface normals of the input cloud (one per point, pointing to the free
   * side, e.g. from a TSDF mesh), for the locally convex clustering, whose convexity test
   * needs normals oriented consistently. Null (the default): normals face the viewpoint, right
   * for a single view, wrong for the far side of a fused map's objects.
   * \param[in] normals as many as the input cloud has points, or null */
  void setInputNormals (const pcl::PointCloud<pcl::Normal>::ConstPtr& normals) { normals_ = normals; }

  /** \brief Indices (into the input cloud) of points known to be background, e.g. by
   * subtracting an empty-scene frame: they count for finding the supports but are never part
   * of an object. Null (the default) for none. */
  void setBackgroundIndices (const pcl::IndicesConstPtr& indices) { background_ = indices; }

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
  /** \brief Euclidean cluster tolerance, metres (default 0.02; ClusterMethod::EUCLIDEAN only). */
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
  /** \brief Support planes of an organized input by pcl::OrganizedMultiPlaneSegmentation;
   * \a remaining loses the removed points. */
  void removeOrganizedPlanes (pcl::IndicesPtr& remaining, std::size_t num_finite,
                              InstanceSegmentation& result);
  /** \brief Support planes by pcl::SACSegmentation; \a remaining loses the removed points. */
  void removeSacPlanes (pcl::IndicesPtr& remaining, InstanceSegmentation& result);
  /** \brief Orients \a plane to the free side (up, or towards the viewpoint). */
  void orientPlane (Eigen::Vector4f& plane) const;
  /** \brief Locally convex clusters of \a points (indices into the input). */
  void clusterLocallyConvex (const pcl::Indices& points, std::vector<pcl::PointIndices>& clusters) const;
  /** \brief Euclidean clusters of \a points (indices into the input). */
  void clusterEuclidean (const pcl::IndicesPtr& points, std::vector<pcl::PointIndices>& clusters) const;

  ClusterMethod method_ = ClusterMethod::LOCALLY_CONVEX; ///< how objects are split
  float voxel_resolution_ = 0.0075f;                     ///< supervoxel leaf size, metres
  float seed_resolution_ = 0.03f;                        ///< supervoxel seed spacing, metres
  float concavity_tolerance_ = 0.5235988f;               ///< LCCP concavity tolerance, radians
  unsigned min_segment_supervoxels_ = 8;                 ///< smaller LCCP segments are merged
  pcl::IndicesConstPtr background_;                      ///< known background points (may be null)
  pcl::PointCloud<pcl::Normal>::ConstPtr normals_;       ///< oriented input normals (may be null)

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
