#pragma once

#include <pcl_grasp_envelope/tsdf/impl/projective_frame.hpp>
#include <pcl_grasp_envelope/tsdf/sparse_tsdf_volume.h>

template <typename PointT>
void
pcl::SparseTSDFVolume::setInputCloud (const std::shared_ptr<const pcl::PointCloud<PointT>>& cloud)
{
  has_input_ = false;
  has_estimated_intrinsics_ = false;
  input_error_.clear ();
  if (!cloud)
    return;
  has_input_ = true;
  input_is_cloud_ = true;
  if (!grasp_envelope::detail::isOrganizedImage (*cloud))
  {
    input_error_
      = grasp_envelope::detail::notOrganizedError (cloud->width, cloud->height); // integrate() says it
    return;
  }
  ProjectiveFrame::fromOrganizedCloud (
    *cloud, input_, parameters_.use_color ? ProjectiveFrame::COLOR : ProjectiveFrame::DEPTH_ONLY);
  // Estimated here, while the cloud is at hand, and only when no intrinsics were given.
  if (!has_intrinsics_)
    has_estimated_intrinsics_ = estimateIntrinsicsFromOrganizedCloud (*cloud, estimated_intrinsics_);
}
