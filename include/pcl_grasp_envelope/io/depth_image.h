#pragma once

#include <pcl_grasp_envelope/common/camera_intrinsics.h>

#include <pcl/point_cloud.h>

#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace pcl
{

/** \brief A 16-bit depth image in raw sensor units (row-major, index v·width + u).
 *
 * Raw value 0 is "no measurement"; 65535 is treated as invalid too (7-Scenes marks saturated
 * pixels with it). Metres are raw / depth_scale, depth_scale being depth units per metre
 * (1000 for millimetres, 5000 for TUM RGB-D).
 */
struct RawDepthImage
{
  using Ptr = std::shared_ptr<RawDepthImage>;
  using ConstPtr = std::shared_ptr<const RawDepthImage>;

  /** \brief Raw value that means "no measurement". */
  static constexpr std::uint16_t kInvalid = 0;
  /** \brief Raw value that means "saturated / no data" in 7-Scenes; treated as invalid. */
  static constexpr std::uint16_t kSaturated = 65535;

  int width = 0;
  int height = 0;
  std::vector<std::uint16_t> data;

  RawDepthImage () = default;
  RawDepthImage (int w, int h, std::uint16_t value = 0) :
    width (w), height (h), data (static_cast<std::size_t> (w) * h, value)
  {
  }

  std::uint16_t& at (int u, int v) { return data[static_cast<std::size_t> (v) * width + u]; }
  std::uint16_t at (int u, int v) const { return data[static_cast<std::size_t> (v) * width + u]; }

  bool empty () const { return data.empty (); }
};

/** \brief Reads a 16-bit grayscale PNG (libpng) into \a image.
 * \return false with a reason in \a why when the file is missing, not a PNG, truncated or
 * corrupt, or not 16-bit single-channel. */
bool readDepthPNG (const std::string& path, RawDepthImage& image, std::string* why = nullptr);

/** \brief Writes \a image as a 16-bit grayscale PNG (libpng), lossless.
 * \return false with a reason in \a why on an empty / inconsistent image or a write error. */
bool writeDepthPNG (const std::string& path, const RawDepthImage& image, std::string* why = nullptr);

/** \brief Back-projects a depth image to an organized cloud in the camera optical frame
 * (z forward, metres): pixel (u, v) with raw depth d becomes intrinsics.backProject(u, v,
 * d / depth_scale). Raw 0 and 65535 and depths above \a max_depth (metres) become NaN points.
 * Fields other than x, y, z are left as PointT's default (label 0, color as constructed).
 *
 * \param[in] depth_scale raw depth units per metre (> 0)
 * \return false with a reason in \a why when the intrinsics are invalid, do not match the
 * image size, or depth_scale is not positive.
 */
template <typename PointT>
bool depthImageToCloud (const RawDepthImage& image, const CameraIntrinsics& intrinsics, float depth_scale,
                        pcl::PointCloud<PointT>& cloud, std::string* why = nullptr,
                        float max_depth = std::numeric_limits<float>::infinity ());

/** \brief The z of each point of an organized camera-frame cloud as a depth image
 * (raw = round(z · depth_scale); NaN, z ≤ 0 and values beyond 65534 units become 0).
 * \return false with a reason in \a why for an unorganized cloud or depth_scale ≤ 0. */
template <typename PointT>
bool cloudToDepthImage (const pcl::PointCloud<PointT>& cloud, float depth_scale, RawDepthImage& image,
                        std::string* why = nullptr);

} // namespace pcl

#ifdef PCL_NO_PRECOMPILE
#include <pcl_grasp_envelope/io/impl/depth_image.hpp>
#endif
