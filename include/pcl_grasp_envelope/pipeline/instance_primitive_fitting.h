#pragma once

#include <pcl_grasp_envelope/segmentation/target_primitive_fitting.h>
#include <pcl_grasp_envelope/tsdf/multi_tsdf_map.h>

#include <pcl/point_types.h>

#include <cstdint>
#include <string>

namespace pcl
{

/** \brief Fits the grasp-envelope primitive of instance \a id of \a map to its surface points
 * (TargetPrimitiveFitting<PointXYZ>): unless \a fitting forces a shape, the shape its class
 * names (shapeForClass), else the lower residual; \a fitting carries the other settings (up
 * vector, thresholds, a manual primitive, which then wins).
 * \return false with the reason in \a why when there is no such instance or the fit fails
 * (e.g. too few points). */
bool fitInstancePrimitive (const MultiTSDFMap& map, std::uint32_t id, TargetPrimitive& primitive,
                           std::string* why = nullptr,
                           TargetPrimitiveFitting<pcl::PointXYZ>* fitting = nullptr);

} // namespace pcl
