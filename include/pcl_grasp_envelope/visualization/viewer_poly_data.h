#pragma once

#include <pcl_grasp_envelope/envelope/gripper_model.h>
#include <pcl_grasp_envelope/visualization/viewer_geometry.h>

#include <pcl/PolygonMesh.h>

#include <cstddef>
#include <vector>
#include <vtkSmartPointer.h>

class vtkPolyData;

namespace pcl
{
namespace grasp_envelope
{
namespace viewer_geometry
{

/** \brief Closed surfaces of \a boxes as one vtkPolyData: 8 points per box (in the order of
 * OrientedBox::corners(): corner i at center + axes · (±h) with bit 0/1/2 of i giving the sign
 * along axis 0/1/2), 6 quads per box wound counter-clockwise seen from outside, per-cell
 * colors ("Colors", unsigned char RGB) from \a colors (one per box; pcl::instanceColor (0)
 * where it is shorter). */
vtkSmartPointer<vtkPolyData> makeBoxesPolyData (const std::vector<OrientedBox>& boxes,
                                                const std::vector<Rgb>& colors);

/** \brief makeBoxesPolyData() of \a boxes' boxes and colors. */
vtkSmartPointer<vtkPolyData> makeBoxesPolyData (const ColoredBoxes& boxes);

/** \brief The polylines as vtkPolyData lines (one cell each) with per-cell colors. */
vtkSmartPointer<vtkPolyData> makePolylinesPolyData (const ColoredPolylines& polylines);

/** \brief The points as vtkPolyData vertices (one cell each) with per-point colors. */
vtkSmartPointer<vtkPolyData> makePointsPolyData (const ColoredPoints& points);

/** \brief The mesh's vertices and polygons as vtkPolyData with per-point colors. */
vtkSmartPointer<vtkPolyData> makeMeshPolyData (const MeshGeometry& mesh);

/** \brief makeMeshPolyData() of makeMeshGeometry (\a mesh): the polygons of \a mesh colored by
 * instance label, else by its own colors; the count of polygons that could not be drawn goes
 * to \a dropped when given. */
vtkSmartPointer<vtkPolyData> makeMeshPolyData (const pcl::PolygonMesh& mesh, std::size_t* dropped = nullptr);

/** \brief The poly data of whichever geometry \a geometry holds. */
vtkSmartPointer<vtkPolyData> makePolyData (const Geometry& geometry);

} // namespace viewer_geometry
} // namespace grasp_envelope
} // namespace pcl
