#pragma once

#include <pcl/point_cloud.h>

#include <Eigen/Core>

#include <string>

namespace pcl
{

/** \brief Pinhole intrinsics of a depth camera (no distortion), image size in pixels.
 *
 * Pixel (u, v) has its centre at integer coordinates; a camera-frame point (x, y, z)
 * (z forward, metres) projects to u = fx·x/z + cx, v = fy·y/z + cy.
 */
struct CameraIntrinsics
{
  float fx = 0.f; ///< focal length along u, pixels
  float fy = 0.f; ///< focal length along v, pixels
  float cx = 0.f; ///< principal point u, pixels
  float cy = 0.f; ///< principal point v, pixels
  int width = 0;  ///< image width, pixels
  int height = 0; ///< image height, pixels

  /** \brief All zero: not valid until set (isValid()). */
  CameraIntrinsics () = default;

  /** \brief Intrinsics from focal lengths and principal point (pixels) and the image size. */
  CameraIntrinsics (float fx_, float fy_, float cx_, float cy_, int width_, int height_) :
    fx (fx_), fy (fy_), cx (cx_), cy (cy_), width (width_), height (height_)
  {
  }

  /** \brief The PrimeSense / Kinect v1 / Asus Xtion default for 640 × 480 depth. */
  static CameraIntrinsics primeSenseDefault () { return {525.f, 525.f, 319.5f, 239.5f, 640, 480}; }

  /** \brief True when the focal lengths are positive and finite, the principal point is
   * finite and the image size is positive. A check: nothing is logged.
   * \param[out] error receives what is wrong when not null */
  bool isValid (std::string* error = nullptr) const;

  /** \brief True when the image size equals width × height. */
  bool matchesSize (int image_width, int image_height) const
  {
    return image_width == width && image_height == height;
  }

  /** \brief Camera-frame point of pixel (u, v) at depth z (metres). */
  Eigen::Vector3f backProject (float u, float v, float z) const
  {
    return {(u - cx) * z / fx, (v - cy) * z / fy, z};
  }

  /** \brief Projects a camera-frame point; false when it is behind the camera (z ≤ 0). */
  bool project (const Eigen::Vector3f& p, float& u, float& v) const
  {
    if (!(p.z () > 0.f))
      return false;
    u = fx * p.x () / p.z () + cx;
    v = fy * p.y () / p.z () + cy;
    return true;
  }

  /** \brief The 3 × 3 camera matrix K. */
  Eigen::Matrix3f matrix () const;

  /** \brief Scaled copy for an image resized by \a factor (e.g. 0.5 for half size). */
  CameraIntrinsics scaled (float factor) const;
};

/** \brief Estimates pinhole intrinsics from an organized cloud in its camera frame by a
 * least-squares fit of u against x/z and v against y/z over the finite points.
 *
 * A probe: callers use it on clouds that may not be organized, so a false result is an
 * answer and nothing is logged (docs/architecture.md, "Errors").
 *
 * Precompiled for pcl::PointXYZ, pcl::PointXYZRGB, pcl::PointXYZRGBA, pcl::PointXYZRGBL and
 * pcl::PointXYZL; other point types need PCL_NO_PRECOMPILE (or including
 * impl/camera_intrinsics.hpp).
 *
 * \param[in] cloud organized cloud (height > 1), camera optical frame (z forward), metres
 * \param[out] intrinsics the fit, with width and height of the cloud; unchanged on failure
 * \param[out] error receives the reason for failure when not null (empty or unorganized
 * cloud, fewer than 16 finite points with positive depth, degenerate fit, non-positive
 * focal lengths)
 * \param[out] rms_residual_px RMS reprojection residual of the fit in pixels (if given)
 * \return true on success
 */
template <typename PointT>
bool estimateIntrinsicsFromOrganizedCloud (const pcl::PointCloud<PointT>& cloud, CameraIntrinsics& intrinsics,
                                           std::string* error = nullptr, float* rms_residual_px = nullptr);

} // namespace pcl

#ifdef PCL_NO_PRECOMPILE
#include <pcl_grasp_envelope/common/impl/camera_intrinsics.hpp>
#endif
