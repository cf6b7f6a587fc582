#pragma once

#include <pcl_grasp_envelope/common/camera_intrinsics.h>

#include <pcl/point_cloud.h>

#include <Eigen/Geometry>

#include <cstdint>
#include <string>
#include <vector>

namespace pcl
{

/** \brief One depth frame as projective integration reads it: the input of
 * SparseTSDFVolume::integrate() and MultiTSDFMap::integrate().
 *
 * All images are row-major, width × height, pixel (u, v) at index u + width·v, with its
 * centre at integer coordinates (CameraIntrinsics). Only \a depth is required; the optional
 * channels are either empty or hold exactly one entry (3 for RGB) per pixel.
 */
struct ProjectiveFrame
{
  int width = 0;  ///< image width, pixels
  int height = 0; ///< image height, pixels
  /** \brief Depth along the optical axis (z), metres; NaN or ≤ 0: no measurement. Pixels
   * outside the depth range of the receiving volume are ignored there. */
  std::vector<float> depth;
  /** \brief 3 bytes (r, g, b) per pixel, or empty; fused only into volumes that keep color. */
  std::vector<std::uint8_t> rgb;
  /** \brief One byte per pixel, non-zero: the pixel only carves free space (it updates only
   * voxels at least one truncation distance in front of its depth and allocates no blocks);
   * or empty for none. */
  std::vector<std::uint8_t> carve_only;
  /** \brief Instance label per pixel, or empty; MultiTSDFMap needs them (its
   * MultiTSDFMapParameters say how they name instances). */
  std::vector<std::uint32_t> labels;
  /** \brief Pinhole intrinsics of the depth image; must match width × height. */
  CameraIntrinsics intrinsics;
  /** \brief Camera-to-map pose (map frame, metres); must be rigid. */
  Eigen::Isometry3f camera_to_map = Eigen::Isometry3f::Identity ();

  /** \brief Channels fromOrganizedCloud() may copy besides the depth. */
  enum Channels : unsigned
  {
    DEPTH_ONLY = 0,
    COLOR = 1,  ///< rgb, when the point type has color
    LABELS = 2, ///< labels, when the point type has a label field
    ALL_CHANNELS = COLOR | LABELS
  };

  /** \brief Number of pixels, width × height (0 for a negative size). */
  std::size_t numPixels () const
  {
    return width > 0 && height > 0 ? static_cast<std::size_t> (width) * static_cast<std::size_t> (height) : 0;
  }

  /** \brief Checks what every projective integration needs before touching a map: a
   * positive size, depth (and every optional channel given) sized for it, valid intrinsics
   * for that size and a rigid pose. Does not look at the depth values (whether any lies in
   * a volume's depth range is for the volume to say).
   * \param[out] error what is wrong, when not null (untouched on success)
   * \return true when the frame can be integrated */
  bool isValid (std::string* error = nullptr) const;

  /** \brief Fills \a frame from an organized cloud in the camera optical frame (z forward,
   * metres): size, depth = z of each point (NaN where the point is not finite) and, as
   * \a channels asks and PointT has them, RGB and labels (the other channels are emptied).
   * The intrinsics, pose and carve-only mask of \a frame are left as they are: set them, or
   * fit the intrinsics with estimateIntrinsicsFromOrganizedCloud().
   *
   * Precompiled for pcl::PointXYZ, pcl::PointXYZRGB, pcl::PointXYZRGBA, pcl::PointXYZRGBL
   * and pcl::PointXYZL.
   *
   * \param[in] cloud the organized cloud (height > 1)
   * \param[out] frame receives the image channels
   * \param[in] channels ProjectiveFrame::Channels to copy besides the depth
   * \param[out] error why the cloud was refused (not organized), when not null
   * \return false (and \a frame unchanged) for an unorganized cloud */
  template <typename PointT>
  static bool fromOrganizedCloud (const pcl::PointCloud<PointT>& cloud, ProjectiveFrame& frame,
                                  unsigned channels = ALL_CHANNELS, std::string* error = nullptr);
};

} // namespace pcl

#ifdef PCL_NO_PRECOMPILE
#include <pcl_grasp_envelope/tsdf/impl/projective_frame.hpp>
#endif
