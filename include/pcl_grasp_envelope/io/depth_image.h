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
  using Ptr = std::shared_ptr<RawDepthImage>;            ///< shared pointer to an image
  using ConstPtr = std::shared_ptr<const RawDepthImage>; ///< shared pointer to a const image

  /** \brief Raw value that means "no measurement". */
  static constexpr std::uint16_t kInvalid = 0;
  /** \brief Raw value that means "saturated / no data" in 7-Scenes; treated as invalid. */
  static constexpr std::uint16_t kSaturated = 65535;

  int width = 0;                   ///< columns, pixels
  int height = 0;                  ///< rows, pixels
  std::vector<std::uint16_t> data; ///< raw depths, row-major (index v·width + u)

  /** \brief An empty image (0 × 0). */
  RawDepthImage () = default;

  /** \brief A \a w × \a h image with every pixel set to \a value (raw units; 0: no
   * measurement). */
  RawDepthImage (int w, int h, std::uint16_t value = 0) :
    width (w), height (h), data (static_cast<std::size_t> (w) * h, value)
  {
  }

  /** \brief The raw depth at column \a u, row \a v (not bounds-checked). */
  std::uint16_t& at (int u, int v) { return data[static_cast<std::size_t> (v) * width + u]; }
  /** \brief The raw depth at column \a u, row \a v (not bounds-checked). */
  std::uint16_t at (int u, int v) const { return data[static_cast<std::size_t> (v) * width + u]; }

  /** \brief True when the image has no pixels. */
  bool empty () const { return data.empty (); }
};

/** \brief Reads a 16-bit grayscale PNG (libpng) into \a image.
 *
 * \param[in] path the PNG file
 * \param[out] image the depth image; unchanged on failure
 * \param[out] error receives the reason when not null: the file is missing, not a PNG,
 * truncated or corrupt, or not 16-bit single-channel
 * \return false on failure, logged with reportError()
 */
bool readDepthPNG (const std::string& path, RawDepthImage& image, std::string* error = nullptr);

/** \brief Writes \a image as a 16-bit grayscale PNG (libpng), lossless.
 *
 * \param[in] path the PNG file to create or overwrite
 * \param[in] image the depth image (raw units)
 * \param[out] error receives the reason when not null: an empty or inconsistent image, or a
 * write error
 * \return false on failure, logged with reportError()
 */
bool writeDepthPNG (const std::string& path, const RawDepthImage& image, std::string* error = nullptr);

/** \brief Back-projects a depth image to an organized cloud in the camera optical frame
 * (z forward, metres): pixel (u, v) with raw depth d becomes intrinsics.backProject(u, v,
 * d / depth_scale). Raw 0 and 65535 become NaN points. Fields other than x, y, z are left as
 * PointT's default (label 0, color as constructed).
 *
 * Precompiled for pcl::PointXYZ, pcl::PointXYZRGB, pcl::PointXYZRGBA, pcl::PointXYZRGBL and
 * pcl::PointXYZL; other point types need impl/depth_image.hpp (or PCL_NO_PRECOMPILE).
 *
 * \param[in] image the raw depth image
 * \param[in] intrinsics the camera's pinhole intrinsics, of the image's size
 * \param[in] depth_scale raw depth units per metre (> 0)
 * \param[out] cloud the organized cloud, image.width × image.height
 * \param[out] error receives the reason when not null: invalid intrinsics, intrinsics of
 * another size than the image, or a depth scale that is not positive
 * \return false on failure, logged with reportError()
 */
template <typename PointT>
bool depthImageToCloud (const RawDepthImage& image, const CameraIntrinsics& intrinsics, float depth_scale,
                        pcl::PointCloud<PointT>& cloud, std::string* error = nullptr);

/** \brief depthImageToCloud() that also turns depths above \a max_depth (metres) into NaN
 * points. Precompiled for the same point types.
 *
 * \param[in] image the raw depth image
 * \param[in] intrinsics the camera's pinhole intrinsics, of the image's size
 * \param[in] depth_scale raw depth units per metre (> 0)
 * \param[out] cloud the organized cloud, image.width × image.height
 * \param[in] max_depth farthest depth kept, metres
 * \param[out] error receives the reason when not null (see the other overload)
 * \return false on failure, logged with reportError()
 */
template <typename PointT>
bool depthImageToCloud (const RawDepthImage& image, const CameraIntrinsics& intrinsics, float depth_scale,
                        pcl::PointCloud<PointT>& cloud, float max_depth, std::string* error = nullptr);

/** \brief The z of each point of an organized camera-frame cloud as a depth image
 * (raw = round(z · depth_scale); NaN, z ≤ 0 and values beyond 65534 units become 0).
 *
 * Precompiled for pcl::PointXYZ, pcl::PointXYZRGB, pcl::PointXYZRGBA, pcl::PointXYZRGBL and
 * pcl::PointXYZL; other point types need impl/depth_image.hpp (or PCL_NO_PRECOMPILE).
 *
 * \param[in] cloud an organized cloud in the camera optical frame, metres
 * \param[in] depth_scale raw depth units per metre (> 0)
 * \param[out] image the depth image, cloud.width × cloud.height
 * \param[out] error receives the reason when not null: an unorganized cloud or a depth scale
 * that is not positive
 * \return false on failure, logged with reportError()
 */
template <typename PointT>
bool cloudToDepthImage (const pcl::PointCloud<PointT>& cloud, float depth_scale, RawDepthImage& image,
                        std::string* error = nullptr);

} // namespace pcl

#ifdef PCL_NO_PRECOMPILE
#include <pcl_grasp_envelope/io/impl/depth_image.hpp>
#endif
