#pragma once

#include <pcl_grasp_envelope/common/error.h>
#include <pcl_grasp_envelope/io/depth_image.h>

#include <cmath>
#include <limits>

namespace pcl
{
namespace grasp_envelope
{
namespace detail
{

/** \brief pcl::depthImageToCloud() without the logging: false with the reason in \a message,
 * for callers that report the failure themselves with more context (the file name). */
template <typename PointT>
bool
depthImageToCloud (const RawDepthImage& image, const CameraIntrinsics& intrinsics, float depth_scale,
                   pcl::PointCloud<PointT>& cloud, float max_depth, std::string& message)
{
  std::string reason;
  if (!intrinsics.isValid (&reason))
  {
    message = "invalid intrinsics: " + reason;
    return false;
  }
  if (!(depth_scale > 0.f) || !std::isfinite (depth_scale))
  {
    message = "the depth scale must be positive (depth units per metre), got " + std::to_string (depth_scale);
    return false;
  }
  if (image.width <= 0 || image.height <= 0
      || image.data.size () != static_cast<std::size_t> (image.width) * image.height)
  {
    message = "the depth image is empty or its data does not match its size";
    return false;
  }
  if (!intrinsics.matchesSize (image.width, image.height))
  {
    message = "the depth image is " + std::to_string (image.width) + " x " + std::to_string (image.height)
              + " but the intrinsics are for " + std::to_string (intrinsics.width) + " x "
              + std::to_string (intrinsics.height);
    return false;
  }

  const float nan = std::numeric_limits<float>::quiet_NaN ();
  const float inv_scale = 1.f / depth_scale;
  cloud.resize (static_cast<std::size_t> (image.width) * image.height);
  cloud.width = static_cast<std::uint32_t> (image.width);
  cloud.height = static_cast<std::uint32_t> (image.height);
  cloud.is_dense = false;
  for (int v = 0; v < image.height; ++v)
    for (int u = 0; u < image.width; ++u)
    {
      const std::uint16_t d = image.at (u, v);
      PointT& p = cloud (u, v);
      const float z = static_cast<float> (d) * inv_scale;
      if (d == RawDepthImage::kInvalid || d == RawDepthImage::kSaturated || z > max_depth)
      {
        p.x = p.y = p.z = nan;
        continue;
      }
      const Eigen::Vector3f q = intrinsics.backProject (static_cast<float> (u), static_cast<float> (v), z);
      p.x = q.x ();
      p.y = q.y ();
      p.z = q.z ();
    }
  return true;
}

} // namespace detail
} // namespace grasp_envelope
} // namespace pcl

template <typename PointT>
bool
pcl::depthImageToCloud (const RawDepthImage& image, const CameraIntrinsics& intrinsics, float depth_scale,
                        pcl::PointCloud<PointT>& cloud, std::string* error)
{
  return pcl::depthImageToCloud (image, intrinsics, depth_scale, cloud,
                                 std::numeric_limits<float>::infinity (), error);
}

template <typename PointT>
bool
pcl::depthImageToCloud (const RawDepthImage& image, const CameraIntrinsics& intrinsics, float depth_scale,
                        pcl::PointCloud<PointT>& cloud, float max_depth, std::string* error)
{
  std::string message;
  if (!grasp_envelope::detail::depthImageToCloud (image, intrinsics, depth_scale, cloud, max_depth, message))
    return grasp_envelope::reportError ("pcl::depthImageToCloud", message, error);
  return true;
}

template <typename PointT>
bool
pcl::cloudToDepthImage (const pcl::PointCloud<PointT>& cloud, float depth_scale, RawDepthImage& image,
                        std::string* error)
{
  if (!cloud.isOrganized () || cloud.empty ())
    return grasp_envelope::reportError (
      "pcl::cloudToDepthImage", "the cloud is not organized (height " + std::to_string (cloud.height) + ")",
      error);
  if (!(depth_scale > 0.f) || !std::isfinite (depth_scale))
    return grasp_envelope::reportError ("pcl::cloudToDepthImage",
                                        "the depth scale must be positive (depth units per metre)", error);
  image = RawDepthImage (static_cast<int> (cloud.width), static_cast<int> (cloud.height));
  for (std::uint32_t v = 0; v < cloud.height; ++v)
    for (std::uint32_t u = 0; u < cloud.width; ++u)
    {
      const float z = cloud (u, v).z;
      if (!std::isfinite (z) || !(z > 0.f))
        continue;
      const float raw = std::round (z * depth_scale);
      if (raw >= 1.f && raw < static_cast<float> (RawDepthImage::kSaturated))
        image.at (static_cast<int> (u), static_cast<int> (v)) = static_cast<std::uint16_t> (raw);
    }
  return true;
}
