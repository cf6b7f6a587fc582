#pragma once

#include <pcl/PointIndices.h>
#include <pcl/common/pca.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <cmath>
#include <cstdint>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

namespace pcl_ge_test
{

/** \brief Ground-truth objects of a mOSD cloud (SOURCE.md: label / 10 = object id, 1–9 the
 * table, 0 NaN): object id (≥ 2) → indices of its finite points. */
std::map<std::uint32_t, std::vector<int>> mosdObjects (const pcl::PointCloud<pcl::PointXYZRGBL>& cloud,
                                                       std::size_t min_points);

/** \brief One-to-one matching of found segments to true objects by intersection over union:
 * each true object is matched to the segment with the highest IoU if that is ≥ \a min_iou
 * and the segment is not taken. \return the number of matched objects; \a report lists
 * every object with its best IoU. */
std::size_t matchByIoU (const std::map<std::uint32_t, std::vector<int>>& truth,
                        const std::vector<std::vector<int>>& segments, double min_iou,
                        std::string* report = nullptr);

/** \brief The table of a mOSD cloud (labels 1–9) and its objects (label / 10 of labels ≥ 20):
 * \a up receives the table's normal (PCA) turned towards the camera, \a objects the ids.
 * \return the number of table points (\a up is untouched when there are fewer than 3). */
template <typename PointT>
std::size_t
mosdTableUp (const pcl::PointCloud<PointT>& cloud, Eigen::Vector3f& up, std::set<std::uint32_t>& objects)
{
  auto table = std::make_shared<pcl::PointCloud<pcl::PointXYZ>> ();
  for (const auto& p : cloud)
  {
    if (!std::isfinite (p.x))
      continue;
    if (p.label >= 1 && p.label < 10)
      table->push_back (pcl::PointXYZ (p.x, p.y, p.z));
    else if (p.label >= 20)
      objects.insert (p.label / 10);
  }
  if (table->size () < 3)
    return table->size ();
  pcl::PCA<pcl::PointXYZ> pca;
  pca.setInputCloud (table);
  up = pca.getEigenVectors ().col (2);
  if (up.dot (-pca.getMean ().head<3> ()) < 0.f)
    up = -up;
  return table->size ();
}

} // namespace pcl_ge_test
