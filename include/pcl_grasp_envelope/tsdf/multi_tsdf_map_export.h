#pragma once

#include <pcl_grasp_envelope/tsdf/multi_tsdf_map.h>

#include <pcl/PolygonMesh.h>

#include <cstdint>
#include <string>

namespace pcl
{

/** \brief The marching-cubes mesh (TSDFMesher, welded, with normals) of instance \a id of
 * \a map, map frame, every vertex colored instanceColor(id) (common/instance_palette.h).
 * \param[in] map the map
 * \param[in] id the instance
 * \param[out] mesh the mesh (PointXYZRGBNormal vertices); empty on failure
 * \param[out] error why it failed, when not null
 * \return false, with the reason logged, when there is no such instance. */
bool getInstanceMesh (const MultiTSDFMap& map, std::uint32_t id, pcl::PolygonMesh& mesh,
                      std::string* error = nullptr);

/** \brief The meshes of all maps of \a map in one pcl::PolygonMesh, vertices colored by
 * instance (instanceColor(); the background map grey, as instance 0).
 * \param[in] map the map
 * \param[out] mesh the meshes, background first, then instances by ascending id
 * \param[in] with_background false leaves the background map out */
void getColoredMesh (const MultiTSDFMap& map, pcl::PolygonMesh& mesh, bool with_background = true);

/** \brief Writes getColoredMesh() by extension (.ply, .vtk, .pcd: see saveMesh()).
 * \param[in] map the map
 * \param[in] path the file
 * \param[in] with_background false leaves the background map out
 * \param[out] error why it failed, when not null
 * \return false, with the reason logged, for a map without surface or a failed write. */
bool saveColoredMesh (const MultiTSDFMap& map, const std::string& path, bool with_background = true,
                      std::string* error = nullptr);

/** \brief Writes one mesh file per instance, \a directory/instance_<id>.ply (getInstanceMesh()).
 * \param[in] map the map
 * \param[in] directory created if needed
 * \param[out] error why it failed, when not null
 * \return false, with the reason logged, when the directory or a file cannot be written. */
bool saveInstanceMeshes (const MultiTSDFMap& map, const std::string& directory, std::string* error = nullptr);

/** \brief Writes the surface points of all maps (MultiTSDFMap::getSurfaceCloud()) as one
 * pcl::PointXYZRGB cloud colored by instance (instanceColor(); the background grey).
 * \param[in] map the map
 * \param[in] path the file, .pcd or .ply (binary)
 * \param[out] error why it failed, when not null
 * \return false, with the reason logged, for a map without surface, an unknown extension or a
 * failed write. */
bool saveColoredSurface (const MultiTSDFMap& map, const std::string& path, std::string* error = nullptr);

} // namespace pcl
