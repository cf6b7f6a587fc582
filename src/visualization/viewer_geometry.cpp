#include <pcl_grasp_envelope/common/instance_palette.h>
#include <pcl_grasp_envelope/visualization/viewer_geometry.h>

#include <pcl/PCLPointField.h>
#include <pcl/common/io.h>
#include <pcl/conversions.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <iomanip>
#include <sstream>

namespace vg = pcl::grasp_envelope::viewer_geometry;

namespace
{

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

bool
hasColorField (const pcl::PCLPointCloud2& cloud)
{
  return pcl::getFieldIndex (cloud, "rgb") >= 0 || pcl::getFieldIndex (cloud, "rgba") >= 0;
}

/// Per-point colors of \a cloud (\a n points): instance label first (that is what "colored
/// by instance" means), else the cloud's own colors, else \a fallback.
std::vector<vg::Rgb>
pointColors (const pcl::PCLPointCloud2& cloud, std::size_t n, const vg::Rgb& fallback)
{
  std::vector<vg::Rgb> colors (n, fallback);
  const int label_index = pcl::getFieldIndex (cloud, "label");
  if (label_index >= 0)
  {
    std::uint32_t label = 0;
    for (std::size_t i = 0; i < n; ++i)
      if (readLabel (cloud, cloud.fields[label_index], i, label))
        colors[i] = pcl::instanceColor (label);
    return colors;
  }
  if (hasColorField (cloud) && n > 0)
  {
    pcl::PointCloud<pcl::PointXYZRGB> rgb;
    pcl::fromPCLPointCloud2 (cloud, rgb);
    for (std::size_t i = 0; i < n && i < rgb.size (); ++i)
      colors[i] = {rgb[i].r, rgb[i].g, rgb[i].b};
  }
  return colors;
}

/// Samples of an angular range of an axis: the whole circle on a wrap axis, else [min, max].
std::vector<float>
angleSamples (const pcl::GraspEnvelopeAxis& axis, int segments)
{
  std::vector<float> a;
  const float lo = axis.min;
  const float hi = axis.wrap ? axis.min + static_cast<float> (2.0 * M_PI) : axis.max;
  for (int s = 0; s <= segments; ++s)
    a.push_back (lo + (hi - lo) * static_cast<float> (s) / static_cast<float> (segments));
  return a;
}

std::string
formatIndex (const pcl::GraspEnvelopePrimitive::Index& index)
{
  std::ostringstream s;
  s << "(" << index[0] << ", " << index[1] << ", " << index[2] << ")";
  return s.str ();
}

} // namespace

bool
vg::isEmpty (const Geometry& geometry)
{
  struct
  {
    bool operator() (const ColoredBoxes& g) const { return g.boxes.empty (); }
    bool operator() (const ColoredPolylines& g) const { return g.polylines.empty (); }
    bool operator() (const ColoredPoints& g) const { return g.points.empty (); }
    bool operator() (const MeshGeometry& g) const { return g.polygons.empty (); }
  } empty;
  return std::visit (empty, geometry);
}

vg::Rgb
vg::fingerFootprintColor (float opening_lo, float q_open)
{
  const float t = q_open > 0.f ? std::min (std::max (opening_lo / q_open, 0.f), 1.f) : 0.f;
  return {static_cast<std::uint8_t> (30 + 140 * t), static_cast<std::uint8_t> (80 + 140 * t),
          static_cast<std::uint8_t> (200 + 50 * t)};
}

vg::MeshGeometry
vg::makeMeshGeometry (const pcl::PolygonMesh& mesh)
{
  MeshGeometry out;
  const pcl::PCLPointCloud2& cloud = mesh.cloud;
  const std::size_t n = static_cast<std::size_t> (cloud.width) * cloud.height;
  pcl::PointCloud<pcl::PointXYZ> xyz;
  if (n > 0 && pcl::getFieldIndex (cloud, "x") >= 0)
    pcl::fromPCLPointCloud2 (cloud, xyz);

  std::vector<bool> finite (xyz.size (), false);
  Eigen::Vector3f fallback = Eigen::Vector3f::Zero ();
  bool have_fallback = false;
  for (std::size_t i = 0; i < xyz.size (); ++i)
  {
    finite[i] = xyz[i].getVector3fMap ().allFinite ();
    if (finite[i] && !have_fallback)
    {
      fallback = xyz[i].getVector3fMap ();
      have_fallback = true;
    }
  }
  out.vertices.reserve (xyz.size ());
  for (std::size_t i = 0; i < xyz.size (); ++i)
    out.vertices.push_back (finite[i] ? Eigen::Vector3f (xyz[i].getVector3fMap ()) : fallback);
  out.colors = pointColors (cloud, xyz.size (), pcl::instanceColor (0));

  for (const auto& polygon : mesh.polygons)
  {
    bool ok = polygon.vertices.size () >= 3;
    for (const auto v : polygon.vertices)
    {
      // A negative index becomes huge as an unsigned: out of range too.
      const auto index = static_cast<std::size_t> (v);
      ok = ok && index < xyz.size () && finite[index];
    }
    if (!ok)
    {
      ++out.dropped;
      continue;
    }
    out.polygons.emplace_back (polygon.vertices.begin (), polygon.vertices.end ());
  }
  return out;
}

vg::ColoredPoints
vg::makeCloudPoints (const pcl::PCLPointCloud2& cloud)
{
  ColoredPoints out;
  const std::size_t n = static_cast<std::size_t> (cloud.width) * cloud.height;
  if (n == 0 || pcl::getFieldIndex (cloud, "x") < 0)
    return out;
  pcl::PointCloud<pcl::PointXYZ> xyz;
  pcl::fromPCLPointCloud2 (cloud, xyz);
  const std::vector<Rgb> colors = pointColors (cloud, xyz.size (), kCloudColor);
  for (std::size_t i = 0; i < xyz.size (); ++i)
    if (xyz[i].getVector3fMap ().allFinite ())
    {
      out.points.push_back (xyz[i].getVector3fMap ());
      out.colors.push_back (colors[i]);
    }
  return out;
}

vg::ColoredPolylines
vg::makePrimitiveOutline (const GraspEnvelopePrimitive& primitive)
{
  ColoredPolylines lines;
  const Eigen::Isometry3f& T = primitive.getPose ();
  const auto& a0 = primitive.getAxis (0);
  const auto& a1 = primitive.getAxis (1);
  const auto& a2 = primitive.getAxis (2);
  const std::vector<float> angles = angleSamples (a1, 96);
  if (primitive.getType () == PrimitiveShape::CYLINDER)
  {
    const float margin = 0.25f * (a2.max - a2.min) + 0.02f;
    lines.add ({T * Eigen::Vector3f (0, 0, a2.min - margin), T * Eigen::Vector3f (0, 0, a2.max + margin)},
               kAxisColor);
    for (const float d : {a0.min, a0.max})
      for (const float h : {a2.min, a2.max})
      {
        std::vector<Eigen::Vector3f> ring;
        for (const float a : angles)
          ring.push_back (T * Eigen::Vector3f (d * std::cos (a), d * std::sin (a), h));
        lines.add (ring, kPrimitiveColor);
      }
    for (int s = 0; s < 8; ++s)
    {
      const float a = angles[s * (angles.size () - 1) / 8];
      lines.add ({T * Eigen::Vector3f (a0.max * std::cos (a), a0.max * std::sin (a), a2.min),
                  T * Eigen::Vector3f (a0.max * std::cos (a), a0.max * std::sin (a), a2.max)},
                 kPrimitiveColor);
    }
    return lines;
  }
  lines.add ({T * Eigen::Vector3f (0, 0, -0.05f), T * Eigen::Vector3f (0, 0, a0.max + 0.05f)}, kAxisColor);
  auto point = [&] (float r, float phi, float theta)
  {
    return T
           * Eigen::Vector3f (r * std::sin (theta) * std::cos (phi), r * std::sin (theta) * std::sin (phi),
                              r * std::cos (theta));
  };
  for (const float r : {a0.min, a0.max})
  {
    for (int p = 0; p <= 4; ++p) // parallels
    {
      const float theta = a2.min + (a2.max - a2.min) * static_cast<float> (p) / 4.f;
      std::vector<Eigen::Vector3f> ring;
      for (const float phi : angles)
        ring.push_back (point (r, phi, theta));
      lines.add (ring, kPrimitiveColor);
    }
    for (int s = 0; s < 8; ++s) // meridians
    {
      const float phi = angles[s * (angles.size () - 1) / 8];
      std::vector<Eigen::Vector3f> meridian;
      for (int t = 0; t <= 24; ++t)
        meridian.push_back (point (r, phi, a2.min + (a2.max - a2.min) * static_cast<float> (t) / 24.f));
      lines.add (meridian, kPrimitiveColor);
    }
  }
  return lines;
}

vg::ColoredBoxes
vg::makeGlyphBoxes (const std::vector<GripperGlyph>& glyphs, const Rgb& palm_color, const Rgb& finger_color)
{
  ColoredBoxes boxes;
  for (const auto& glyph : glyphs)
  {
    boxes.add (glyph.palm, palm_color);
    boxes.add (glyph.finger_plus, finger_color);
    boxes.add (glyph.finger_minus, finger_color);
  }
  return boxes;
}

vg::ColoredBoxes
vg::makeFootprintBoxes (const std::vector<FootprintCell>& cells, const Eigen::Matrix3f& axes, float edge,
                        float q_open)
{
  ColoredBoxes boxes;
  for (const auto& c : cells)
  {
    OrientedBox cube;
    cube.center = c.center;
    cube.axes = axes;
    cube.half_extents = Eigen::Vector3f::Constant (0.5f * edge);
    boxes.add (cube, c.part == FootprintCell::Part::PALM ? kFootprintPalmColor
                                                         : fingerFootprintColor (c.openings.lo, q_open));
  }
  return boxes;
}

pcl::GripperGlyph
vg::makeMemberGlyph (const GripperModel& gripper, const GraspEnvelopeMember& member)
{
  return makeGripperGlyph (gripper, member.pose, glyphOpening (gripper, member.q_min, member.q_max));
}

Eigen::AlignedBox3f
vg::framingBounds (const GraspEnvelopePrimitive* primitive, const std::vector<GripperGlyph>& glyphs)
{
  Eigen::AlignedBox3f bounds;
  if (primitive)
  {
    // The outer shell: distance/radius axis max, height/inclination ranges.
    const auto& a0 = primitive->getAxis (0);
    const auto& a2 = primitive->getAxis (2);
    const float r = a0.max;
    Eigen::AlignedBox3f local;
    if (primitive->getType () == PrimitiveShape::CYLINDER)
      local = Eigen::AlignedBox3f (Eigen::Vector3f (-r, -r, a2.min), Eigen::Vector3f (r, r, a2.max));
    else
    {
      const float z_lo = r * std::cos (a2.max), z_hi = r * std::cos (a2.min);
      local = Eigen::AlignedBox3f (Eigen::Vector3f (-r, -r, std::min (z_lo, 0.f)),
                                   Eigen::Vector3f (r, r, std::max (z_hi, 0.f)));
    }
    for (int c = 0; c < 8; ++c)
      bounds.extend (primitive->getPose () * local.corner (static_cast<Eigen::AlignedBox3f::CornerType> (c)));
  }
  for (const auto& glyph : glyphs)
    for (const OrientedBox* box : glyph.boxes ())
      for (const auto& c : box->corners ())
        bounds.extend (c);
  return bounds;
}

vg::CameraView
vg::frameCamera (const Eigen::AlignedBox3f& bounds, const Eigen::Vector3f& up,
                 const Eigen::Vector3f& approach)
{
  CameraView view;
  if (bounds.isEmpty ())
    return view; // only a mesh or a cloud: let the renderer frame everything
  view.frame_all = false;
  view.center = bounds.center ();
  view.up = up;
  const float radius = std::max (0.5f * bounds.diagonal ().norm (), 0.05f);
  // Look from the side the envelope's postures come from (their mean approach axis points
  // towards the object), turned 70° about the up axis and raised, so object, glyphs and
  // footprint overlap as little as possible.
  Eigen::Vector3f side = -(approach - approach.dot (up) * up);
  if (side.norm () < 1e-3f)
    side = up.unitOrthogonal ();
  side.normalize ();
  side = Eigen::AngleAxisf (static_cast<float> (70.0 * M_PI / 180.0), up) * side;
  const Eigen::Vector3f direction = (side + 0.8f * up).normalized ();
  // 30° is the view angle; keep the bounding sphere inside it with a margin.
  const float distance = 1.1f * radius / std::sin (static_cast<float> (15.0 * M_PI / 180.0));
  view.eye = view.center + distance * direction;
  return view;
}

std::string
vg::makeCaption (const EnvelopeSelection& selection)
{
  std::ostringstream s;
  s.setf (std::ios::fixed);
  s.precision (2);
  const GraspEnvelope* e = selection.getEnvelope ();
  if (!e)
  {
    s << "no envelopes";
    return s.str ();
  }
  s << "envelope " << selection.getCurrentEnvelope () + 1 << "/" << selection.getEnvelopes ().size ()
    << " (rank " << e->rank << ")   Q = " << e->quality << "   q in [" << e->q_min << ", " << e->q_max
    << "] rad   " << e->samples.size () << " members";
  if (const GraspEnvelopeMember* m = selection.getSample ())
    s << "\nsample " << formatIndex (m->index) << "   q in [" << m->q_min << ", " << m->q_max
      << "] rad   footprint: palm red, fingers blue";
  return s.str ();
}

vg::Appearance
vg::meshAppearance ()
{
  Appearance a;
  a.ambient = 0.35f;
  a.diffuse = 0.7f;
  return a;
}

vg::Appearance
vg::cloudAppearance ()
{
  Appearance a;
  a.point_size = 2.f;
  a.lighting = false;
  return a;
}

vg::Appearance
vg::primitiveAppearance ()
{
  Appearance a;
  a.line_width = 2.f;
  a.lighting = false;
  return a;
}

vg::Appearance
vg::memberAppearance ()
{
  Appearance a;
  a.representation = Appearance::Representation::WIREFRAME;
  a.lighting = false;
  a.opacity = 0.4f;
  return a;
}

vg::Appearance
vg::sampleAppearance ()
{
  return Appearance ();
}

vg::Appearance
vg::footprintAppearance ()
{
  Appearance a;
  a.opacity = 0.35f;
  return a;
}
