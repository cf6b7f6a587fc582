#pragma once

#include <pcl_grasp_envelope/visualization/gripper_glyph.h>

#include <pcl/PolygonMesh.h>

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <vector>
#include <vtkSmartPointer.h>

class vtkPolyData;

namespace pcl
{
namespace grasp_envelope
{
namespace viewer_geometry
{

/** \brief An RGB color, components in [0, 255]. */
using Rgb = std::array<std::uint8_t, 3>;

/** \brief A distinct color for instance \a id (a fixed palette; id 0, the background, is a
 * neutral grey). */
Rgb instanceColor (std::uint32_t id);

/** \brief Closed surfaces of \a boxes as one vtkPolyData: 8 points per box (in the order of
 * OrientedBox::corners(): corner i at center + axes · (±h) with bit 0/1/2 of i giving the sign
 * along axis 0/1/2), 6 quads per box, per-cell colors ("Colors", unsigned char RGB) from
 * \a colors (one per box; grey when shorter). */
vtkSmartPointer<vtkPolyData> makeBoxesPolyData (const std::vector<OrientedBox>& boxes,
                                                const std::vector<Rgb>& colors);

/** \brief Axis-aligned cubes of edge \a edge (metres) centred at \a centers, as one vtkPolyData
 * with per-cell colors, for footprint cells. Cubes are aligned with \a axes (columns: the
 * primitive frame's axes in the map frame), so they tile like the collision-map grid. */
vtkSmartPointer<vtkPolyData> makeCubesPolyData (const std::vector<Eigen::Vector3f>& centers,
                                                const Eigen::Matrix3f& axes, float edge,
                                                const std::vector<Rgb>& colors);

/** \brief The polygons of \a mesh as vtkPolyData with per-point colors: from a "label" field
 * (instanceColor of the label) when the mesh's cloud has one, else from its "rgb" / "rgba"
 * field, else uniform grey. Polygons with fewer than 3 vertices, out-of-range indices or
 * non-finite vertices are dropped (their count goes to \a dropped, if given); non-finite
 * vertices are moved onto a finite one so they do not spoil the bounds. */
vtkSmartPointer<vtkPolyData> makeMeshPolyData (const pcl::PolygonMesh& mesh, std::size_t* dropped = nullptr);

} // namespace viewer_geometry
} // namespace grasp_envelope
} // namespace pcl
