#include <pcl_grasp_envelope/common/cell_key.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_estimation.h>
#include <pcl_grasp_envelope/envelope/impl/grasp_envelope_estimation.hpp>

#include <pcl/point_types.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

Eigen::AlignedBox3f
pcl::grasp_envelope::detail::reachRegion (const CollisionMap& map, const Eigen::Isometry3f& primitive_in_map)
{
  const float r = map.getReachRadius ();
  const Eigen::Vector2f z = map.getReachHeights ();
  Eigen::AlignedBox3f box;
  for (int i = 0; i < 8; ++i)
    box.extend (primitive_in_map
                * Eigen::Vector3f ((i & 1) ? r : -r, (i & 2) ? r : -r, (i & 4) ? z[1] : z[0]));
  return box;
}

#define PCL_GE_INSTANTIATE_ESTIMATION(T) template class pcl::GraspEnvelopeEstimation<T>;
PCL_GE_INSTANTIATE_ESTIMATION (pcl::PointXYZ)
PCL_GE_INSTANTIATE_ESTIMATION (pcl::PointXYZRGB)
PCL_GE_INSTANTIATE_ESTIMATION (pcl::PointXYZRGBA)
PCL_GE_INSTANTIATE_ESTIMATION (pcl::PointXYZRGBL)
PCL_GE_INSTANTIATE_ESTIMATION (pcl::PointXYZL)
