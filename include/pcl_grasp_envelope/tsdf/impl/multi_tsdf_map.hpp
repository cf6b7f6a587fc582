#pragma once

#include <pcl_grasp_envelope/tsdf/impl/projective_frame.hpp>
#include <pcl_grasp_envelope/tsdf/multi_tsdf_map.h>

template <typename PointT>
void
pcl::MultiTSDFMap::setInputCloud (const std::shared_ptr<const pcl::PointCloud<PointT>>& cloud)
{
  has_input_ = false;
  has_labels_ = false;
  has_estimated_intrinsics_ = false;
  input_error_.clear ();
  if (!cloud)
    return;
  has_input_ = true;
  if (!grasp_envelope::detail::isOrganizedImage (*cloud))
  {
    input_error_
      = grasp_envelope::detail::notOrganizedError (cloud->width, cloud->height); // integrate() says it
    return;
  }
  const bool color = parameters_.background.use_color || parameters_.instance.use_color;
  ProjectiveFrame::fromOrganizedCloud (*cloud, input_,
                                       ProjectiveFrame::LABELS | (color ? ProjectiveFrame::COLOR : 0u));
  if (!input_.labels.empty ())
  {
    labels_width_ = input_.width;
    labels_height_ = input_.height;
    has_labels_ = true;
  }
  // Estimated here, while the cloud is at hand, and only when no intrinsics were given.
  if (!has_intrinsics_)
    has_estimated_intrinsics_ = estimateIntrinsicsFromOrganizedCloud (*cloud, estimated_intrinsics_);
}
