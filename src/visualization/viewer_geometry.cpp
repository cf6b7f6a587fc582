#include <pcl_grasp_envelope/visualization/viewer_geometry.h>

#include <pcl/PCLPointField.h>
#include <pcl/common/io.h>
#include <pcl/conversions.h>
#include <pcl/point_types.h>

#include <cmath>
#include <cstring>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkUnsignedCharArray.h>

namespace
{

using pcl::grasp_envelope::viewer_geometry::Rgb;

const Rgb kGrey = {170, 170, 170};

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
appendBox (const Eigen::Vector3f& center, const Eigen::Matrix3f& axes, const Eigen::Vector3f& half_extents,
           const Rgb& color, vtkPoints& points, vtkCellArray& polys, vtkUnsignedCharArray& colors)
{
  const vtkIdType first = points.GetNumberOfPoints ();
  for (int i = 0; i < 8; ++i)
  {
    const Eigen::Vector3f s ((i & 1) ? 1.f : -1.f, (i & 2) ? 1.f : -1.f, (i & 4) ? 1.f : -1.f);
    const Eigen::Vector3f c = center + axes * s.cwiseProduct (half_extents);
    points.InsertNextPoint (c.x (), c.y (), c.z ());
  }
  for (const auto& face : kBoxFaces)
  {
    const vtkIdType ids[4] = {first + face[0], first + face[1], first + face[2], first + face[3]};
    polys.InsertNextCell (4, ids);
    colors.InsertNextTypedTuple (color.data ());
  }
}

/// Reads field \a f of point \a i of \a cloud as an unsigned integer (label fields come as
/// uint32 from PCD and as int / uint / float from PLY).
bool
readLabel (const pcl::PCLPointCloud2& cloud, const pcl::PCLPointField& f, std::size_t i, std::uint32_t& label)
{
  const std::uint8_t* p = cloud.data.data () + i * cloud.point_step + f.offset;
  switch (f.datatype)
  {
  case pcl::PCLPointField::UINT8:
    label = *p;
    return true;
  case pcl::PCLPointField::INT8:
  {
    std::int8_t v;
    std::memcpy (&v, p, 1);
    label = v < 0 ? 0 : v;
    return true;
  }
  case pcl::PCLPointField::UINT16:
  {
    std::uint16_t v;
    std::memcpy (&v, p, 2);
    label = v;
    return true;
  }
  case pcl::PCLPointField::INT16:
  {
    std::int16_t v;
    std::memcpy (&v, p, 2);
    label = v < 0 ? 0 : v;
    return true;
  }
  case pcl::PCLPointField::UINT32:
    std::memcpy (&label, p, 4);
    return true;
  case pcl::PCLPointField::INT32:
  {
    std::int32_t v;
    std::memcpy (&v, p, 4);
    label = v < 0 ? 0 : v;
    return true;
  }
  case pcl::PCLPointField::FLOAT32:
  {
    float v;
    std::memcpy (&v, p, 4);
    label = (std::isfinite (v) && v > 0.f) ? static_cast<std::uint32_t> (std::lround (v)) : 0;
    return true;
  }
  case pcl::PCLPointField::FLOAT64:
  {
    double v;
    std::memcpy (&v, p, 8);
    label = (std::isfinite (v) && v > 0.0) ? static_cast<std::uint32_t> (std::llround (v)) : 0;
    return true;
  }
  default:
    return false;
  }
}

} // namespace

pcl::grasp_envelope::viewer_geometry::Rgb
pcl::grasp_envelope::viewer_geometry::instanceColor (std::uint32_t id)
{
  if (id == 0)
    return kGrey;
  // Muted, distinct hues: the scene is the backdrop, the glyphs and footprint drawn over it
  // must stand out.
  static const Rgb palette[]
    = {{196, 178, 150}, {120, 160, 200}, {150, 200, 140}, {220, 150, 150}, {180, 160, 210}, {200, 170, 120},
       {230, 170, 210}, {200, 200, 120}, {130, 200, 210}, {240, 200, 150}, {170, 210, 170}, {210, 190, 230}};
  return palette[(id - 1) % (sizeof (palette) / sizeof (palette[0]))];
}

vtkSmartPointer<vtkPolyData>
pcl::grasp_envelope::viewer_geometry::makeBoxesPolyData (const std::vector<OrientedBox>& boxes,
                                                         const std::vector<Rgb>& colors)
{
  auto points = vtkSmartPointer<vtkPoints>::New ();
  auto polys = vtkSmartPointer<vtkCellArray>::New ();
  auto cell_colors = newColorArray ();
  for (std::size_t b = 0; b < boxes.size (); ++b)
    appendBox (boxes[b].center, boxes[b].axes, boxes[b].half_extents, b < colors.size () ? colors[b] : kGrey,
               *points, *polys, *cell_colors);
  auto poly = vtkSmartPointer<vtkPolyData>::New ();
  poly->SetPoints (points);
  poly->SetPolys (polys);
  poly->GetCellData ()->SetScalars (cell_colors);
  return poly;
}

vtkSmartPointer<vtkPolyData>
pcl::grasp_envelope::viewer_geometry::makeCubesPolyData (const std::vector<Eigen::Vector3f>& centers,
                                                         const Eigen::Matrix3f& axes, float edge,
                                                         const std::vector<Rgb>& colors)
{
  auto points = vtkSmartPointer<vtkPoints>::New ();
  auto polys = vtkSmartPointer<vtkCellArray>::New ();
  auto cell_colors = newColorArray ();
  const Eigen::Vector3f half = Eigen::Vector3f::Constant (0.5f * edge);
  for (std::size_t c = 0; c < centers.size (); ++c)
    appendBox (centers[c], axes, half, c < colors.size () ? colors[c] : kGrey, *points, *polys, *cell_colors);
  auto poly = vtkSmartPointer<vtkPolyData>::New ();
  poly->SetPoints (points);
  poly->SetPolys (polys);
  poly->GetCellData ()->SetScalars (cell_colors);
  return poly;
}

vtkSmartPointer<vtkPolyData>
pcl::grasp_envelope::viewer_geometry::makeMeshPolyData (const pcl::PolygonMesh& mesh, std::size_t* dropped)
{
  const pcl::PCLPointCloud2& cloud = mesh.cloud;
  const std::size_t n = static_cast<std::size_t> (cloud.width) * cloud.height;

  pcl::PointCloud<pcl::PointXYZ> xyz;
  if (n > 0 && pcl::getFieldIndex (cloud, "x") >= 0)
    pcl::fromPCLPointCloud2 (cloud, xyz);

  std::vector<bool> finite (xyz.size (), false);
  Eigen::Vector3f fallback = Eigen::Vector3f::Zero ();
  bool have_fallback = false;
  auto points = vtkSmartPointer<vtkPoints>::New ();
  points->SetNumberOfPoints (static_cast<vtkIdType> (xyz.size ()));
  for (std::size_t i = 0; i < xyz.size (); ++i)
  {
    finite[i] = xyz[i].getVector3fMap ().allFinite ();
    if (finite[i] && !have_fallback)
    {
      fallback = xyz[i].getVector3fMap ();
      have_fallback = true;
    }
  }
  for (std::size_t i = 0; i < xyz.size (); ++i)
  {
    // Unused non-finite vertices would still spoil the bounds (and the camera framing).
    const Eigen::Vector3f p = finite[i] ? Eigen::Vector3f (xyz[i].getVector3fMap ()) : fallback;
    points->SetPoint (static_cast<vtkIdType> (i), p.x (), p.y (), p.z ());
  }

  // Per-vertex colors: instance label first (that is what "colored by instance" means),
  // else the mesh's own colors.
  auto colors = newColorArray ();
  colors->SetNumberOfTuples (static_cast<vtkIdType> (xyz.size ()));
  const int label_index = pcl::getFieldIndex (cloud, "label");
  const bool has_rgb = pcl::getFieldIndex (cloud, "rgb") >= 0 || pcl::getFieldIndex (cloud, "rgba") >= 0;
  pcl::PointCloud<pcl::PointXYZRGB> rgb;
  if (label_index < 0 && has_rgb && !xyz.empty ())
    pcl::fromPCLPointCloud2 (cloud, rgb);
  for (std::size_t i = 0; i < xyz.size (); ++i)
  {
    Rgb c = kGrey;
    std::uint32_t label = 0;
    if (label_index >= 0 && readLabel (cloud, cloud.fields[label_index], i, label))
      c = instanceColor (label);
    else if (i < rgb.size ())
      c = {rgb[i].r, rgb[i].g, rgb[i].b};
    colors->SetTypedTuple (static_cast<vtkIdType> (i), c.data ());
  }

  auto polys = vtkSmartPointer<vtkCellArray>::New ();
  std::size_t bad = 0;
  std::vector<vtkIdType> ids;
  for (const auto& polygon : mesh.polygons)
  {
    ids.clear ();
    bool ok = polygon.vertices.size () >= 3;
    for (const auto v : polygon.vertices)
    {
      if (v >= xyz.size () || !finite[v])
      {
        ok = false;
        break;
      }
      ids.push_back (static_cast<vtkIdType> (v));
    }
    if (!ok)
    {
      ++bad;
      continue;
    }
    polys->InsertNextCell (static_cast<vtkIdType> (ids.size ()), ids.data ());
  }
  if (dropped)
    *dropped = bad;

  auto poly = vtkSmartPointer<vtkPolyData>::New ();
  poly->SetPoints (points);
  poly->SetPolys (polys);
  poly->GetPointData ()->SetScalars (colors);
  return poly;
}
