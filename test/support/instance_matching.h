#pragma once

#include <pcl/PointIndices.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <cstdint>
#include <map>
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

} // namespace pcl_ge_test
