#include <pcl_grasp_envelope/segmentation/impl/unlabelled_instance_segmentation.hpp>
#include <pcl_grasp_envelope/segmentation/unlabelled_instance_segmentation.h>

#include <pcl/point_types.h>

#define PCL_GE_INSTANTIATE_UNLABELLED_SEGMENTATION(T) template class pcl::UnlabelledInstanceSegmentation<T>;
PCL_GE_INSTANTIATE_UNLABELLED_SEGMENTATION (pcl::PointXYZ)
PCL_GE_INSTANTIATE_UNLABELLED_SEGMENTATION (pcl::PointXYZRGB)
PCL_GE_INSTANTIATE_UNLABELLED_SEGMENTATION (pcl::PointXYZRGBA)
PCL_GE_INSTANTIATE_UNLABELLED_SEGMENTATION (pcl::PointXYZRGBL)
PCL_GE_INSTANTIATE_UNLABELLED_SEGMENTATION (pcl::PointXYZL)
