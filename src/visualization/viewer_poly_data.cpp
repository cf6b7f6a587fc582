#include <pcl_grasp_envelope/common/instance_palette.h>
#include <pcl_grasp_envelope/visualization/viewer_poly_data.h>

#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkUnsignedCharArray.h>

namespace vg = pcl::grasp_envelope::viewer_geometry;

namespace
{

vtkSmartPointer<vtkUnsignedCharArray>
newColorArray ()
{
  auto colors = vtkSmartPointer<vtkUnsignedCharArray>::New ();
  colors->SetNumberOfComponents (3);
  colors->SetName ("Colors");
  return colors;
}

/// Quads of a box whose corners are numbered by sign bits (bit a set = + along axis a),
/// wound counter-clockwise seen from outside.
constexpr int kBoxFaces[6][4] = {
  {0, 4, 6, 2}, // −axis0
  {1, 3, 7, 5}, // +axis0
  {0, 1, 5, 4}, // −axis1
  {2, 6, 7, 3}, // +axis1
  {0, 2, 3, 1}, // −axis2
  {4, 5, 7, 6}, // +axis2
};

void
appendBox (const pcl::OrientedBox& box, const vg::Rgb& color, vtkPoints& points, vtkCellArray& polys,
           vtkUnsignedCharArray& colors)
{
  const vtkIdType first = points.GetNumberOfPoints ();
  for (int i = 0; i < 8; ++i)
  {
    const Eigen::Vector3f s ((i & 1) ? 1.f : -1.f, (i & 2) ? 1.f : -1.f, (i & 4) ? 1.f : -1.f);
    const Eigen::Vector3f c = box.center + box.axes * s.cwiseProduct (box.half_extents);
    points.InsertNextPoint (c.x (), c.y (), c.z ());
  }
  for (const auto& face : kBoxFaces)
  {
    const vtkIdType ids[4] = {first + face[0], first + face[1], first + face[2], first + face[3]};
    polys.InsertNextCell (4, ids);
    colors.InsertNextTypedTuple (color.data ());
  }
}

} // namespace

vtkSmartPointer<vtkPolyData>
vg::makeBoxesPolyData (const std::vector<OrientedBox>& boxes, const std::vector<Rgb>& colors)
{
  auto points = vtkSmartPointer<vtkPoints>::New ();
  auto polys = vtkSmartPointer<vtkCellArray>::New ();
  auto cell_colors = newColorArray ();
  for (std::size_t b = 0; b < boxes.size (); ++b)
    appendBox (boxes[b], b < colors.size () ? colors[b] : pcl::instanceColor (0), *points, *polys,
               *cell_colors);
  auto poly = vtkSmartPointer<vtkPolyData>::New ();
  poly->SetPoints (points);
  poly->SetPolys (polys);
  poly->GetCellData ()->SetScalars (cell_colors);
  return poly;
}

vtkSmartPointer<vtkPolyData>
vg::makeBoxesPolyData (const ColoredBoxes& boxes)
{
  return makeBoxesPolyData (boxes.boxes, boxes.colors);
}

vtkSmartPointer<vtkPolyData>
vg::makePolylinesPolyData (const ColoredPolylines& polylines)
{
  auto points = vtkSmartPointer<vtkPoints>::New ();
  auto lines = vtkSmartPointer<vtkCellArray>::New ();
  auto colors = newColorArray ();
  std::vector<vtkIdType> ids;
  for (std::size_t l = 0; l < polylines.polylines.size (); ++l)
  {
    ids.clear ();
    for (const auto& p : polylines.polylines[l])
      ids.push_back (points->InsertNextPoint (p.x (), p.y (), p.z ()));
    lines->InsertNextCell (static_cast<vtkIdType> (ids.size ()), ids.data ());
    const Rgb color = l < polylines.colors.size () ? polylines.colors[l] : pcl::instanceColor (0);
    colors->InsertNextTypedTuple (color.data ());
  }
  auto poly = vtkSmartPointer<vtkPolyData>::New ();
  poly->SetPoints (points);
  poly->SetLines (lines);
  poly->GetCellData ()->SetScalars (colors);
  return poly;
}

vtkSmartPointer<vtkPolyData>
vg::makePointsPolyData (const ColoredPoints& points)
{
  auto vtk_points = vtkSmartPointer<vtkPoints>::New ();
  auto verts = vtkSmartPointer<vtkCellArray>::New ();
  auto colors = newColorArray ();
  for (std::size_t i = 0; i < points.points.size (); ++i)
  {
    const Eigen::Vector3f& p = points.points[i];
    const vtkIdType id = vtk_points->InsertNextPoint (p.x (), p.y (), p.z ());
    verts->InsertNextCell (1, &id);
    const Rgb color = i < points.colors.size () ? points.colors[i] : pcl::instanceColor (0);
    colors->InsertNextTypedTuple (color.data ());
  }
  auto poly = vtkSmartPointer<vtkPolyData>::New ();
  poly->SetPoints (vtk_points);
  poly->SetVerts (verts);
  poly->GetPointData ()->SetScalars (colors);
  return poly;
}

vtkSmartPointer<vtkPolyData>
vg::makeMeshPolyData (const MeshGeometry& mesh)
{
  auto points = vtkSmartPointer<vtkPoints>::New ();
  points->SetNumberOfPoints (static_cast<vtkIdType> (mesh.vertices.size ()));
  auto colors = newColorArray ();
  colors->SetNumberOfTuples (static_cast<vtkIdType> (mesh.vertices.size ()));
  for (std::size_t i = 0; i < mesh.vertices.size (); ++i)
  {
    const Eigen::Vector3f& p = mesh.vertices[i];
    points->SetPoint (static_cast<vtkIdType> (i), p.x (), p.y (), p.z ());
    const Rgb color = i < mesh.colors.size () ? mesh.colors[i] : pcl::instanceColor (0);
    colors->SetTypedTuple (static_cast<vtkIdType> (i), color.data ());
  }
  auto polys = vtkSmartPointer<vtkCellArray>::New ();
  std::vector<vtkIdType> ids;
  for (const auto& polygon : mesh.polygons)
  {
    ids.assign (polygon.begin (), polygon.end ());
    polys->InsertNextCell (static_cast<vtkIdType> (ids.size ()), ids.data ());
  }
  auto poly = vtkSmartPointer<vtkPolyData>::New ();
  poly->SetPoints (points);
  poly->SetPolys (polys);
  poly->GetPointData ()->SetScalars (colors);
  return poly;
}

vtkSmartPointer<vtkPolyData>
vg::makeMeshPolyData (const pcl::PolygonMesh& mesh, std::size_t* dropped)
{
  const MeshGeometry geometry = makeMeshGeometry (mesh);
  if (dropped)
    *dropped = geometry.dropped;
  return makeMeshPolyData (geometry);
}

vtkSmartPointer<vtkPolyData>
vg::makePolyData (const Geometry& geometry)
{
  struct
  {
    vtkSmartPointer<vtkPolyData> operator() (const ColoredBoxes& g) const { return makeBoxesPolyData (g); }
    vtkSmartPointer<vtkPolyData> operator() (const ColoredPolylines& g) const
    {
      return makePolylinesPolyData (g);
    }
    vtkSmartPointer<vtkPolyData> operator() (const ColoredPoints& g) const { return makePointsPolyData (g); }
    vtkSmartPointer<vtkPolyData> operator() (const MeshGeometry& g) const { return makeMeshPolyData (g); }
  } convert;
  return std::visit (convert, geometry);
}
