#pragma once

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Core>

#include <memory>
#include <vector>

namespace pcl
{

/** \brief Distances from query points to the nearest vertex of a surface (a k-d tree over
 * the vertices, pcl::KdTreeFLANN), to judge a fused mesh against the depth points it was
 * fused from (the point-to-nearest-vertex figure reported for Open3D's TSDF volumes).
 *
 * \code
 * pcl::NearestVertexDistance nearest;
 * nearest.setVertices (vertices);          // map frame, metres
 * std::vector<float> d;
 * nearest.compute (points_map, d);         // one distance (metres) per finite point
 * const float median = pcl::medianOf (d);
 * \endcode
 */
class NearestVertexDistance
{
public:
  using Ptr = std::shared_ptr<NearestVertexDistance>;            ///< shared pointer
  using ConstPtr = std::shared_ptr<const NearestVertexDistance>; ///< shared pointer to const

  NearestVertexDistance ();
  ~NearestVertexDistance ();

  /** \brief The surface vertices (metres); builds the search tree. */
  void setVertices (const std::vector<Eigen::Vector3f>& vertices);

  /** \brief Number of vertices given to setVertices(). */
  std::size_t numVertices () const;

  /** \brief Appends to \a distances the distance (metres) of each finite point of \a points
   * to its nearest vertex; non-finite points are skipped. \return false (nothing appended)
   * when there are no vertices. */
  bool compute (const pcl::PointCloud<pcl::PointXYZ>& points, std::vector<float>& distances) const;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/** \brief Median of \a values (the mean of the two middle values for an even count; NaN when
 * empty); reorders \a values. */
float medianOf (std::vector<float>& values);

} // namespace pcl
