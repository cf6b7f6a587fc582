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
 * names (shapeForClass), else the lower residual.
 * \param[in] map the semantic map holding the instance
 * \param[in] id the instance id
 * \param[out] primitive the fitted primitive, map frame
 * \param[out] error receives the reason on failure when not null
 * \param[in,out] fitting the other settings (up vector, thresholds, a manual primitive, which
 * then wins); null for the defaults. Its shape choice is restored before returning.
 * \return false, logged through reportError, when there is no such instance or the fit fails
 * (e.g. too few points). */
bool fitInstancePrimitive (const MultiTSDFMap& map, std::uint32_t id, TargetPrimitive& primitive,
                           std::string* error = nullptr,
                           TargetPrimitiveFitting<pcl::PointXYZ>* fitting = nullptr);

} // namespace pcl
