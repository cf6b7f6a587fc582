#include <pcl_grasp_envelope/common/camera_intrinsics.h>
#include <pcl_grasp_envelope/common/impl/camera_intrinsics.hpp>

#include <pcl/point_types.h>

#include <cmath>
#include <sstream>

bool
pcl::CameraIntrinsics::isValid (std::string* error) const
{
  std::ostringstream reason;
  if (!(std::isfinite (fx) && fx > 0.f) || !(std::isfinite (fy) && fy > 0.f))
    reason << "focal lengths must be positive and finite (fx " << fx << ", fy " << fy << ")";
  else if (!std::isfinite (cx) || !std::isfinite (cy))
    reason << "principal point is not finite (cx " << cx << ", cy " << cy << ")";
  else if (width <= 0 || height <= 0)
    reason << "image size must be positive (" << width << " x " << height << ")";
  if (reason.tellp () == 0)
    return true;
  if (error)
    *error = reason.str ();
  return false;
}

Eigen::Matrix3f
pcl::CameraIntrinsics::matrix () const
{
  Eigen::Matrix3f k;
  k << fx, 0.f, cx, 0.f, fy, cy, 0.f, 0.f, 1.f;
  return k;
}

pcl::CameraIntrinsics
pcl::CameraIntrinsics::scaled (float factor) const
{
  // Pixel centres at integers: a pixel-centre coordinate c maps to (c + ½)·f − ½.
  return {fx * factor,
          fy * factor,
          (cx + 0.5f) * factor - 0.5f,
          (cy + 0.5f) * factor - 0.5f,
          static_cast<int> (std::lround (width * factor)),
          static_cast<int> (std::lround (height * factor))};
}

#define PCL_GE_INSTANTIATE_INTRINSICS(T)                                                                     \
  template bool pcl::estimateIntrinsicsFromOrganizedCloud<T> (const pcl::PointCloud<T>&, CameraIntrinsics&,  \
                                                              std::string*, float*);
PCL_GE_INSTANTIATE_INTRINSICS (pcl::PointXYZ)
PCL_GE_INSTANTIATE_INTRINSICS (pcl::PointXYZRGB)
PCL_GE_INSTANTIATE_INTRINSICS (pcl::PointXYZRGBA)
PCL_GE_INSTANTIATE_INTRINSICS (pcl::PointXYZRGBL)
PCL_GE_INSTANTIATE_INTRINSICS (pcl::PointXYZL)
