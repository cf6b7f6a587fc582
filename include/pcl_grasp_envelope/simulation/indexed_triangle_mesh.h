#pragma once

#include <pcl/PolygonMesh.h>

#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace pcl
{

/** \brief An indexed triangle mesh (vertices in metres, in the frame stated by its owner),
 * the form RaycastScene::addMesh() takes. Triangles are wound counter-clockwise seen from
 * outside (outward normals) for closed solids.
 */
struct IndexedTriangleMesh
{
  using Ptr = std::shared_ptr<IndexedTriangleMesh>;            ///< shared pointer to a mesh
  using ConstPtr = std::shared_ptr<const IndexedTriangleMesh>; ///< shared pointer to a const mesh

  std::vector<Eigen::Vector3f> vertices; ///< vertex positions, metres
  std::vector<Eigen::Vector3i>
    triangles; ///< vertex indices of each triangle, counter-clockwise seen from outside

  /** \brief True when the mesh has no triangles. */
  bool empty () const { return triangles.empty (); }

  /** \brief Appends \a other transformed by \a transform. */
  void append (const IndexedTriangleMesh& other,
               const Eigen::Affine3f& transform = Eigen::Affine3f::Identity ());

  /** \brief Applies \a transform to every vertex. */
  void transform (const Eigen::Affine3f& transform);

  /** \brief Axis-aligned bounds of the vertices (min, max); both zero when empty. */
  std::pair<Eigen::Vector3f, Eigen::Vector3f> bounds () const;

  /** \brief Surface area, m². */
  double area () const;
};

/** \brief Builders of primitive solids as closed triangle meshes, in their own frame. */
namespace grasp_envelope
{
namespace mesh_primitives
{

/** \brief Box of the given full sizes centred at the origin (12 triangles). */
IndexedTriangleMesh box (const Eigen::Vector3f& size);

/** \brief Solid of revolution about z: the profile (r, z) pairs, in order, are swept through
 * 2π in \a segments steps. A point with r = 0 closes the surface at the axis (a cap); the
 * profile of a closed solid runs from the axis at the bottom, outward and up, back to the
 * axis at the top (e.g. a capped cylinder: (0,0) (R,0) (R,H) (0,H)). Wound so normals point
 * away from the solid when the profile runs counter-clockwise in the (r, z) half-plane. */
IndexedTriangleMesh lathe (const std::vector<Eigen::Vector2f>& profile, int segments = 48);

/** \brief Closed cylinder of radius \a radius and height \a height, axis z, base at z = 0. */
IndexedTriangleMesh cylinder (float radius, float height, int segments = 48);

/** \brief Ellipsoid with semi-axes \a radii centred at the origin (UV sphere). */
IndexedTriangleMesh ellipsoid (const Eigen::Vector3f& radii, int slices = 32, int stacks = 16);

/** \brief Sphere of radius \a radius centred at the origin. */
IndexedTriangleMesh sphere (float radius, int slices = 32, int stacks = 16);

/** \brief Part of a torus about z (ring in the x-y plane, major radius \a major, tube radius
 * \a minor), for angles of the ring in [angle_begin, angle_end] (radians), open at the ends
 * unless the range is a full turn. */
IndexedTriangleMesh torus (float major, float minor, float angle_begin, float angle_end,
                           int ring_segments = 32, int tube_segments = 12);

} // namespace mesh_primitives
} // namespace grasp_envelope

/** \brief Converts meshes to a pcl::PolygonMesh (vertex cloud PointXYZRGB, one color per
 * input mesh) for pcl::io::savePLYFile and viewers. */
pcl::PolygonMesh toPolygonMesh (const std::vector<const IndexedTriangleMesh*>& meshes,
                                const std::vector<std::array<std::uint8_t, 3>>& colors);

/** \brief A mesh from a pcl::PolygonMesh (x y z of its cloud; polygons with more than three
 * vertices are fanned into triangles).
 *
 * \param[in] polygon_mesh the mesh to convert
 * \param[out] mesh the triangle mesh (empty on failure)
 * \param[out] error receives the reason when not null: the cloud has no x y z fields or a
 * polygon index is out of range
 * \return false on failure, logged with reportError()
 */
bool fromPolygonMesh (const pcl::PolygonMesh& polygon_mesh, IndexedTriangleMesh& mesh,
                      std::string* error = nullptr);

} // namespace pcl
