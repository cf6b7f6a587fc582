#pragma once

#include <pcl_grasp_envelope/tsdf/multi_tsdf_map.h>

#include <string>

namespace pcl
{

/** \brief Writes \a map into \a directory: map.json (format "pcl_grasp_envelope/multi_tsdf_map/2":
 * parameters, next instance id, per instance its id, file, class votes, counts and point
 * bounds), background.tsdf and instance_<id>.tsdf (SparseTSDFVolume::save()).
 * map.json is written last, through a temporary file, so a directory it names is complete.
 * \param[in] map the map
 * \param[in] directory created if needed
 * \param[out] error why it failed, when not null
 * \return false, with the reason logged, when a file cannot be written. */
bool saveMultiTSDFMap (const MultiTSDFMap& map, const std::string& directory, std::string* error = nullptr);

/** \brief Replaces \a map by the map saveMultiTSDFMap() wrote into \a directory (its
 * parameters included).
 * \param[in] directory the folder holding map.json
 * \param[in,out] map receives the map; unchanged on failure
 * \param[out] error why it failed, when not null
 * \return false, with the reason logged, when a file is missing, corrupt or inconsistent with
 * map.json (voxel sizes, repeated ids). */
bool loadMultiTSDFMap (const std::string& directory, MultiTSDFMap& map, std::string* error = nullptr);

} // namespace pcl
