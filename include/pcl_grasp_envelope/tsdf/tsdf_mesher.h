#pragma once

#include <pcl_grasp_envelope/tsdf/sparse_tsdf_volume.h>

#include <pcl/PolygonMesh.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Core>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace pcl
{

/** \brief The marching-cubes surface of one TSDF block (the cubes whose lowest corner is
 * a voxel of the block), in the map frame. */
struct TSDFBlockMesh
{
  Eigen::Vector3i block_index = Eigen::Vector3i::Zero (); ///< the block whose cubes these are
  std::vector<Eigen::Vector3f> vertices;                  ///< metres, map frame
  /** \brief Per vertex: the global id of the voxel edge it lies on (lower voxel index and
   * axis), equal for the same vertex in neighbouring blocks; used for welding. */
  std::vector<std::uint64_t> edge_ids;
  std::vector<std::uint8_t> rgb;          ///< 3 per vertex when the volume has color
  std::vector<Eigen::Vector3i> triangles; ///< counter-clockwise seen from the free side
  /** \brief TSDFMesher::generation() when the mesh was last rebuilt. */
  std::uint64_t generation = 0;
};

/** \brief Incremental marching cubes over a SparseTSDFVolume (PCL's edge and triangle tables from
 * pcl/surface/marching_cubes.h) at the zero level of the signed distance.
 *
 * A cube between 8 voxel centres is meshed only when all 8 voxels are observed (weight ≥
 * the minimum weight), so no surface is invented at the border of unobserved space.
 * update() re-meshes only the blocks changed since the last call (and the neighbours
 * whose cubes reach into them); meshes are welded across block borders by voxel-edge id,
 * so getMesh() returns a connected, watertight-where-observed surface whose normals point
 * to the free side.
 */
class TSDFMesher
{
public:
  using Ptr = std::shared_ptr<TSDFMesher>;            ///< shared pointer
  using ConstPtr = std::shared_ptr<const TSDFMesher>; ///< shared pointer to const

  TSDFMesher ();
  ~TSDFMesher ();
  TSDFMesher (const TSDFMesher&) = delete;
  TSDFMesher& operator= (const TSDFMesher&) = delete;

  /** \brief The volume to mesh; a different volume resets the meshes. */
  void setInputVolume (const SparseTSDFVolume::ConstPtr& volume);

  /** \brief The volume to mesh, held by the caller (not owned: it must outlive the mesher or
   * the next setInputVolume()). */
  void setInputVolume (const SparseTSDFVolume& volume)
  {
    setInputVolume (SparseTSDFVolume::ConstPtr (&volume, [] (const SparseTSDFVolume*) {}));
  }

  /** \brief Voxels with a weight below this count as unobserved (default: any weight > 0). */
  void setMinWeight (float min_weight) { min_weight_ = min_weight; }

  /** \brief Re-meshes the blocks changed since the last call (all on the first call).
   * OpenMP-parallel over blocks. \return the number of blocks re-meshed. */
  std::size_t update ();

  /** \brief Counts update() calls that changed something; block meshes carry the value of
   * their last rebuild. */
  std::uint64_t generation () const { return generation_; }

  /** \brief Calls \a visit for every block mesh (including empty ones of blocks with no
   * surface), in an unspecified order. */
  void forEachBlockMesh (const std::function<void (const TSDFBlockMesh&)>& visit) const;

  /** \brief Block indices whose mesh was removed (their block disappeared, e.g. after
   * SparseTSDFVolume::clear()) in the last update(). */
  const std::vector<Eigen::Vector3i>& removedBlocks () const { return removed_; }

  /** \brief The welded surface: vertices with normals (area-weighted, towards free space)
   * and colors (when the volume has them) in the map frame, as a pcl::PolygonMesh. */
  void getMesh (pcl::PolygonMesh& mesh) const;

  /** \brief The welded vertices with normals and colors (grey without color). */
  void getSurfaceCloud (pcl::PointCloud<pcl::PointXYZRGBNormal>& cloud) const;

  /** \brief The welded surface as plain arrays (blocks in key order: the same volume always
   * gives the same arrays).
   * \param[out] vertices map frame, metres
   * \param[out] triangles three indices into \a vertices each, counter-clockwise from the free side
   * \param[out] normals per vertex, area-weighted unit normals towards free space, or null
   * \param[out] rgb 3 bytes per vertex (grey without color), or null */
  void getWeldedMesh (std::vector<Eigen::Vector3f>& vertices, std::vector<Eigen::Vector3i>& triangles,
                      std::vector<Eigen::Vector3f>* normals = nullptr,
                      std::vector<std::uint8_t>* rgb = nullptr) const;

  /** \brief Triangles over all block meshes (before welding). */
  std::size_t numTriangles () const;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  SparseTSDFVolume::ConstPtr volume_;
  float min_weight_ = 0.f;
  std::uint64_t seen_modification_ = 0;
  std::uint64_t generation_ = 0;
  std::vector<Eigen::Vector3i> removed_;
};

/** \brief Writes \a mesh by extension: .ply (binary), .vtk, or .pcd (the vertices with
 * normals and colors; a point cloud has no faces). The written file is checked
 * (grasp_envelope::checkWrittenFile()): a file cut short by a full disk is a failure.
 * \param[in] path the file; its extension picks the format
 * \param[in] mesh the mesh
 * \param[out] error why writing failed, when not null
 * \return false, with the reason logged, for an unknown extension or a failed write. */
bool saveMesh (const std::string& path, const pcl::PolygonMesh& mesh, std::string* error = nullptr);

namespace grasp_envelope
{
namespace reference
{

/** \brief Marching cubes of a SparseTSDFVolume through a dense copy and pcl::MarchingCubes-style
 * per-cube evaluation without blocks or welding (a triangle soup), for tests of
 * TSDFMesher: same tables, same validity rule. */
void marchingCubesSoup (const SparseTSDFVolume& volume, std::vector<Eigen::Vector3f>& triangle_vertices,
                        float min_weight = 0.f);

} // namespace reference
} // namespace grasp_envelope

} // namespace pcl
