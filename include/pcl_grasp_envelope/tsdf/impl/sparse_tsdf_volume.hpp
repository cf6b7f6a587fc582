#pragma once

#include <pcl_grasp_envelope/tsdf/sparse_tsdf_volume.h>

#include <pcl/common/point_tests.h>
#include <pcl/point_types.h>

#include <cmath>
#include <limits>

template <typename PointT>
void
pcl::SparseTSDFVolume::setInputCloud (const typename pcl::PointCloud<PointT>::ConstPtr& cloud)
{
  has_input_ = false;
  has_estimated_intrinsics_ = false;
  if (!cloud)
    return;
  input_is_cloud_ = true;
  input_organized_ = cloud->isOrganized () && cloud->height > 1;
  input_width_ = static_cast<int> (cloud->width);
  input_height_ = static_cast<int> (cloud->height);
  has_input_ = true;
  if (!input_organized_)
    return; // integrate() reports it
  const std::size_t n = cloud->size ();
  input_depth_.resize (n);
  for (std::size_t i = 0; i < n; ++i)
  {
    const PointT& p = (*cloud)[i];
    input_depth_[i] = pcl::isXYZFinite (p) ? p.z : std::numeric_limits<float>::quiet_NaN ();
  }
  input_rgb_.clear ();
  if constexpr (pcl::traits::has_color_v<PointT>)
  {
    if (parameters_.use_color)
    {
      input_rgb_.resize (3 * n);
      for (std::size_t i = 0; i < n; ++i)
      {
        input_rgb_[3 * i] = (*cloud)[i].r;
        input_rgb_[3 * i + 1] = (*cloud)[i].g;
        input_rgb_[3 * i + 2] = (*cloud)[i].b;
      }
    }
  }
  // Intrinsics are estimated lazily in integrate() (only when none were given).
  if (!has_intrinsics_)
  {
    std::string why;
    has_estimated_intrinsics_ = estimateIntrinsicsFromOrganizedCloud (*cloud, estimated_intrinsics_, &why);
  }
}
