#pragma once

#include <pcl_grasp_envelope/common/error.h>
#include <pcl_grasp_envelope/tsdf/projective_frame.h>

#include <pcl/common/point_tests.h>
#include <pcl/point_traits.h>
#include <pcl/point_types.h>

#include <cstdint>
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

/** \brief Why a cloud of \a width × \a height cannot be a projective frame (it is not organized). */
inline std::string
notOrganizedError (std::uint32_t width, std::uint32_t height)
{
  return "the input cloud is not organized (" + std::to_string (width) + " × " + std::to_string (height)
         + "); projective integration needs an organized cloud";
}

/** \brief True when \a cloud can be a projective frame: organized, more than one row. */
template <typename PointT>
bool
isOrganizedImage (const pcl::PointCloud<PointT>& cloud)
{
  return cloud.isOrganized () && cloud.height > 1;
}

} // namespace detail
} // namespace grasp_envelope
} // namespace pcl

template <typename PointT>
bool
pcl::ProjectiveFrame::fromOrganizedCloud (const pcl::PointCloud<PointT>& cloud, ProjectiveFrame& frame,
                                          unsigned channels, std::string* error)
{
  if (!grasp_envelope::detail::isOrganizedImage (cloud))
    return grasp_envelope::reportError ("pcl::ProjectiveFrame::fromOrganizedCloud",
                                        grasp_envelope::detail::notOrganizedError (cloud.width, cloud.height),
                                        error);
  const std::size_t n = cloud.size ();
  frame.width = static_cast<int> (cloud.width);
  frame.height = static_cast<int> (cloud.height);
  frame.depth.resize (n);
  for (std::size_t i = 0; i < n; ++i)
  {
    const PointT& p = cloud[i];
    frame.depth[i] = pcl::isXYZFinite (p) ? p.z : std::numeric_limits<float>::quiet_NaN ();
  }
  frame.rgb.clear ();
  if constexpr (pcl::traits::has_color_v<PointT>)
  {
    if (channels & COLOR)
    {
      frame.rgb.resize (3 * n);
      for (std::size_t i = 0; i < n; ++i)
      {
        frame.rgb[3 * i] = cloud[i].r;
        frame.rgb[3 * i + 1] = cloud[i].g;
        frame.rgb[3 * i + 2] = cloud[i].b;
      }
    }
  }
  frame.labels.clear ();
  if constexpr (grasp_envelope::detail::HasLabelField<PointT>::value)
  {
    if (channels & LABELS)
    {
      frame.labels.resize (n);
      for (std::size_t i = 0; i < n; ++i)
        frame.labels[i] = cloud[i].label;
    }
  }
  return true;
}
