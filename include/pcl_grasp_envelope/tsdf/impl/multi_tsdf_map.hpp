#pragma once

#include <pcl_grasp_envelope/tsdf/multi_tsdf_map.h>

#include <pcl/common/point_tests.h>
#include <pcl/point_traits.h>

#include <limits>
#include <string>
#include <type_traits>

namespace pcl
{
namespace grasp_envelope
{
namespace detail
{

template <typename PointT, typename = void> struct HasLabelField : std::false_type
{
};
template <typename PointT>
struct HasLabelField<PointT, std::void_t<decltype (std::declval<PointT> ().label)>> : std::true_type
{
};

} // namespace detail
} // namespace grasp_envelope
} // namespace pcl

template <typename PointT>
void
pcl::MultiTSDFMap::setInputCloud (const typename pcl::PointCloud<PointT>::ConstPtr& cloud)
{
  has_input_ = false;
  has_labels_ = false;
  has_estimated_intrinsics_ = false;
  if (!cloud)
    return;
  input_width_ = static_cast<int> (cloud->width);
  input_height_ = static_cast<int> (cloud->height);
  input_organized_ = cloud->isOrganized () && cloud->height > 1;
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
  if constexpr (grasp_envelope::detail::HasLabelField<PointT>::value)
  {
    input_labels_.resize (n);
    for (std::size_t i = 0; i < n; ++i)
      input_labels_[i] = (*cloud)[i].label;
    labels_width_ = input_width_;
    labels_height_ = input_height_;
    has_labels_ = true;
  }
  if (!has_intrinsics_)
  {
    std::string why;
    has_estimated_intrinsics_ = estimateIntrinsicsFromOrganizedCloud (*cloud, estimated_intrinsics_, &why);
  }
}
