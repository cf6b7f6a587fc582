#include <pcl_grasp_envelope/common/pose_utils.h>
#include <pcl_grasp_envelope/tsdf/impl/projective_frame.hpp>
#include <pcl_grasp_envelope/tsdf/projective_frame.h>

#include <pcl/point_types.h>

namespace
{

std::string
sizeText (int width, int height)
{
  return std::to_string (width) + " × " + std::to_string (height);
}

} // namespace

bool
pcl::ProjectiveFrame::isValid (std::string* error) const
{
  auto fail = [&] (const std::string& message)
  {
    if (error)
      *error = message;
    return false;
  };
  if (width <= 0 || height <= 0)
    return fail ("the frame size " + sizeText (width, height) + " is not positive");
  const std::size_t n = numPixels ();
  if (depth.size () != n)
    return fail ("the depth image has " + std::to_string (depth.size ()) + " pixels for a "
                 + sizeText (width, height) + " frame");
  if (!rgb.empty () && rgb.size () != 3 * n)
    return fail ("the RGB image has " + std::to_string (rgb.size ()) + " bytes for a "
                 + sizeText (width, height) + " frame (3 per pixel)");
  if (!carve_only.empty () && carve_only.size () != n)
    return fail ("the carve-only mask has " + std::to_string (carve_only.size ()) + " entries for a "
                 + sizeText (width, height) + " frame");
  if (!labels.empty () && labels.size () != n)
    return fail ("the label image has " + std::to_string (labels.size ()) + " labels for a "
                 + sizeText (width, height) + " frame");
  std::string reason;
  if (!intrinsics.isValid (&reason))
    return fail ("invalid intrinsics: " + reason);
  if (!intrinsics.matchesSize (width, height))
    return fail ("intrinsics are for " + sizeText (intrinsics.width, intrinsics.height) + " but the input is "
                 + sizeText (width, height));
  if (!isRigidTransform (camera_to_map, 1e-3f, &reason))
    return fail ("the sensor pose is not rigid: " + reason);
  return true;
}

#define PCL_GE_INSTANTIATE_PROJECTIVE_FRAME(T)                                                               \
  template bool pcl::ProjectiveFrame::fromOrganizedCloud<T> (const pcl::PointCloud<T>&, ProjectiveFrame&,    \
                                                             unsigned, std::string*);
PCL_GE_INSTANTIATE_PROJECTIVE_FRAME (pcl::PointXYZ)
PCL_GE_INSTANTIATE_PROJECTIVE_FRAME (pcl::PointXYZRGB)
PCL_GE_INSTANTIATE_PROJECTIVE_FRAME (pcl::PointXYZRGBA)
PCL_GE_INSTANTIATE_PROJECTIVE_FRAME (pcl::PointXYZRGBL)
PCL_GE_INSTANTIATE_PROJECTIVE_FRAME (pcl::PointXYZL)
#undef PCL_GE_INSTANTIATE_PROJECTIVE_FRAME
