// Helpers the scene models share (internal to the pipeline module).
#pragma once

#include <pcl_grasp_envelope/pipeline/scene_model.h>
#include <pcl_grasp_envelope/tsdf/sparse_tsdf_volume.h>

#include <pcl/PolygonMesh.h>
#include <pcl/Vertices.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <vector>

namespace pcl
{
namespace grasp_envelope
{
namespace detail
{

/** Appends the welded TSDFMesher mesh of \a volume to \a vertices / \a polygons, every vertex
 * with \a label and \a rgb. */
void appendVolumeMesh (const SparseTSDFVolume::ConstPtr& volume, std::uint32_t label,
                       const std::array<std::uint8_t, 3>& rgb, pcl::PointCloud<pcl::PointXYZRGBL>& vertices,
                       std::vector<pcl::Vertices>& polygons);

/** Replaces \a mesh by \a vertices and \a polygons. */
void setMesh (const pcl::PointCloud<pcl::PointXYZRGBL>& vertices, std::vector<pcl::Vertices>&& polygons,
              pcl::PolygonMesh& mesh);

/** An object with \a id and \a surface; its centroid and bounds computed from the surface. */
PipelineObject makePipelineObject (std::uint32_t id, const pcl::PointCloud<pcl::PointXYZ>::Ptr& surface);

} // namespace detail
} // namespace grasp_envelope
} // namespace pcl
