// SparseTSDFVolume frame input: the PCL-style setters fill a ProjectiveFrame that integrate()
// hands to integrate(const ProjectiveFrame&).
#include <pcl_grasp_envelope/tsdf/impl/sparse_tsdf_volume.hpp>
#include <pcl_grasp_envelope/tsdf/sparse_tsdf_volume.h>

#include <pcl/point_types.h>

#include <limits>
#include <utility>

namespace
{

// Why an image given to setInputDepthImage() cannot be used, or empty.
std::string
imageError (bool have_data, int width, int height)
{
  if (!have_data)
    return "the depth image is null";
  if (width <= 0 || height <= 0)
    return "the depth image size " + std::to_string (width) + " × " + std::to_string (height)
           + " is not positive";
  return {};
}

} // namespace

void
pcl::SparseTSDFVolume::setInputDepthImage (const std::uint16_t* depth, int width, int height,
                                           float depth_scale, const std::uint8_t* rgb)
{
  has_input_ = true;
  input_is_cloud_ = false;
  has_estimated_intrinsics_ = false;
  input_error_ = imageError (depth != nullptr, width, height);
  if (input_error_.empty () && !(depth_scale > 0.f))
    input_error_ = "the depth scale " + std::to_string (depth_scale) + " (units per metre) is not positive";
  if (!input_error_.empty ())
    return;
  const std::size_t n = static_cast<std::size_t> (width) * height;
  input_.width = width;
  input_.height = height;
  input_.depth.resize (n);
  const float inv_scale = 1.f / depth_scale;
  constexpr float kNaN = std::numeric_limits<float>::quiet_NaN ();
  for (std::size_t i = 0; i < n; ++i)
    input_.depth[i] = (depth[i] == 0 || depth[i] == 65535) ? kNaN : depth[i] * inv_scale;
  input_.rgb.assign (rgb && parameters_.use_color ? rgb : nullptr,
                     rgb && parameters_.use_color ? rgb + 3 * n : nullptr);
  input_.labels.clear ();
}

void
pcl::SparseTSDFVolume::setInputDepthImage (const float* depth, int width, int height, const std::uint8_t* rgb)
{
  has_input_ = true;
  input_is_cloud_ = false;
  has_estimated_intrinsics_ = false;
  input_error_ = imageError (depth != nullptr, width, height);
  if (!input_error_.empty ())
    return;
  const std::size_t n = static_cast<std::size_t> (width) * height;
  input_.width = width;
  input_.height = height;
  input_.depth.assign (depth, depth + n);
  input_.rgb.assign (rgb && parameters_.use_color ? rgb : nullptr,
                     rgb && parameters_.use_color ? rgb + 3 * n : nullptr);
  input_.labels.clear ();
}

bool
pcl::SparseTSDFVolume::integrate ()
{
  constexpr const char* kWhere = "pcl::SparseTSDFVolume::integrate";
  if (!has_input_)
    return fail (kWhere, "no input: call setInputCloud() or setInputDepthImage() first");
  if (!input_error_.empty ())
    return fail (kWhere, input_error_);
  if (has_intrinsics_)
    input_.intrinsics = intrinsics_;
  else if (input_is_cloud_ && has_estimated_intrinsics_)
    input_.intrinsics = estimated_intrinsics_;
  else
    return fail (kWhere, input_is_cloud_
                           ? "no intrinsics given and they could not be estimated from the cloud"
                           : "a depth image needs intrinsics: call setIntrinsics()");
  input_.camera_to_map = pose_;
  // The mask stays this volume's setting (kept until replaced): lend it to the frame.
  std::swap (input_.carve_only, input_carve_only_);
  const bool ok = integrate (input_);
  std::swap (input_.carve_only, input_carve_only_);
  return ok;
}

#define PCL_GE_INSTANTIATE_TSDF_INPUT(T)                                                                     \
  template void pcl::SparseTSDFVolume::setInputCloud<T> (const std::shared_ptr<const pcl::PointCloud<T>>&);
PCL_GE_INSTANTIATE_TSDF_INPUT (pcl::PointXYZ)
PCL_GE_INSTANTIATE_TSDF_INPUT (pcl::PointXYZRGB)
PCL_GE_INSTANTIATE_TSDF_INPUT (pcl::PointXYZRGBA)
PCL_GE_INSTANTIATE_TSDF_INPUT (pcl::PointXYZRGBL)
PCL_GE_INSTANTIATE_TSDF_INPUT (pcl::PointXYZL)
#undef PCL_GE_INSTANTIATE_TSDF_INPUT
