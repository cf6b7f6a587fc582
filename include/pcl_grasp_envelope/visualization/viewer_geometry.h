#pragma once

#include <pcl_grasp_envelope/envelope/grasp_envelope_primitive.h>
#include <pcl_grasp_envelope/envelope/gripper_model.h>
#include <pcl_grasp_envelope/visualization/envelope_selection.h>
#include <pcl_grasp_envelope/visualization/gripper_glyph.h>

#include <pcl/PCLPointCloud2.h>
#include <pcl/PolygonMesh.h>

#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <string>
#include <variant>
#include <vector>

namespace pcl
{
namespace grasp_envelope
{
/** \brief What the grasp-envelope viewer draws, as plain data (map frame, metres, RGB
 * 0–255): boxes, polylines, points and meshes with their colors and looks, the camera and the
 * caption. Nothing here needs VTK or a display; viewer_poly_data.h turns the data into VTK
 * poly data and GraspEnvelopeVisualizer renders it. */
namespace viewer_geometry
{

/** \brief An RGB color, components in [0, 255]. */
using Rgb = std::array<std::uint8_t, 3>;

/** \brief Solid of the chosen sample's palm. */
constexpr Rgb kSamplePalmColor = {70, 80, 100};
/** \brief Solid of the chosen sample's fingers. */
constexpr Rgb kSampleFingerColor = {235, 140, 20};
/** \brief Outline of a member's palm. */
constexpr Rgb kMemberPalmColor = {120, 130, 150};
/** \brief Outline of a member's fingers. */
constexpr Rgb kMemberFingerColor = {240, 180, 90};
/** \brief The target primitive's shells. */
constexpr Rgb kPrimitiveColor = {20, 150, 60};
/** \brief The target primitive's axis. */
constexpr Rgb kAxisColor = {10, 90, 30};
/** \brief Footprint cells covered by the palm. */
constexpr Rgb kFootprintPalmColor = {215, 40, 40};
/** \brief Points of a cloud without labels or colors. */
constexpr Rgb kCloudColor = {90, 90, 90};

/** \brief Closed boxes, one color each (grey, pcl::instanceColor (0), where colors is
 * shorter). */
struct ColoredBoxes
{
  std::vector<OrientedBox> boxes; ///< map frame
  std::vector<Rgb> colors;        ///< one per box

  /** \brief Appends \a box drawn in \a color. */
  void add (const OrientedBox& box, const Rgb& color)
  {
    boxes.push_back (box);
    colors.push_back (color);
  }
};

/** \brief Polylines, one color each. */
struct ColoredPolylines
{
  std::vector<std::vector<Eigen::Vector3f>> polylines; ///< vertices in order, map frame
  std::vector<Rgb> colors;                             ///< one per polyline

  /** \brief Appends the polyline through \a points in \a color; fewer than two points add
   * nothing. */
  void add (const std::vector<Eigen::Vector3f>& points, const Rgb& color)
  {
    if (points.size () < 2)
      return;
    polylines.push_back (points);
    colors.push_back (color);
  }
};

/** \brief Points, one color each (finite points only). */
struct ColoredPoints
{
  std::vector<Eigen::Vector3f> points; ///< map frame
  std::vector<Rgb> colors;             ///< one per point
};

/** \brief A polygon mesh ready to draw: finite vertices, one color per vertex, and the
 * polygons that can be drawn. */
struct MeshGeometry
{
  /** \brief Vertex positions, map frame; non-finite vertices of the input are moved onto a
   * finite one (unused: no polygon refers to them) so they do not spoil the bounds. */
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Rgb> colors;                          ///< one per vertex
  std::vector<std::vector<std::uint32_t>> polygons; ///< vertex indices, ≥ 3 per polygon
  std::size_t dropped = 0;                          ///< input polygons that could not be drawn
};

/** \brief How a layer looks. */
struct Appearance
{
  /** \brief Filled faces or only their edges. */
  enum class Representation
  {
    SURFACE,  ///< filled faces
    WIREFRAME ///< edges only
  };

  Representation representation = Representation::SURFACE; ///< faces or edges
  float opacity = 1.f;                                     ///< 1: opaque
  bool lighting = true;   ///< shaded by the scene's lights (off: flat colors)
  float line_width = 1.f; ///< pixels, for lines and wireframes
  float point_size = 1.f; ///< pixels, for points
  float ambient = 0.f;    ///< ambient light coefficient, 0–1
  float diffuse = 1.f;    ///< diffuse light coefficient, 0–1
};

/** \brief The geometry of one layer: boxes, polylines, points or a mesh. */
using Geometry = std::variant<ColoredBoxes, ColoredPolylines, ColoredPoints, MeshGeometry>;

/** \brief One named thing the viewer draws: its geometry and how it looks. */
struct Layer
{
  std::string name;      ///< unique per viewer ("mesh", "cloud", "primitive", "members", ...)
  Geometry geometry;     ///< what is drawn, map frame
  Appearance appearance; ///< how it looks
};

/** \brief True when \a geometry draws nothing (no boxes, lines, points or polygons). */
bool isEmpty (const Geometry& geometry);

/** \brief Where the camera stands: at \a eye looking at \a center with \a up as up (map
 * frame), or, when frame_all is set, wherever frames everything drawn. */
struct CameraView
{
  bool frame_all = true;                             ///< let the renderer frame everything
  Eigen::Vector3f eye = Eigen::Vector3f::Zero ();    ///< camera position, map frame
  Eigen::Vector3f center = Eigen::Vector3f::Zero (); ///< the point looked at, map frame
  Eigen::Vector3f up = Eigen::Vector3f::UnitZ ();    ///< up in the image, map frame
};

/** \brief The color of a footprint cell that a finger covers from opening \a opening_lo on
 * (radians): dark blue where the fingers reach the cell nearly closed, light blue where only
 * wide open (\a q_open the widest opening). */
Rgb fingerFootprintColor (float opening_lo, float q_open);

/** \brief The vertex colors and drawable polygons of \a mesh: colors from a "label" field
 * (pcl::instanceColor of the label; labels read as unsigned, negative ones as 0) when the
 * mesh's cloud has one, else from its "rgb" / "rgba" field, else pcl::instanceColor (0).
 * Polygons with fewer than 3 vertices, out-of-range indices or non-finite vertices are
 * dropped and counted. */
MeshGeometry makeMeshGeometry (const pcl::PolygonMesh& mesh);

/** \brief The finite points of \a cloud (none without an "x" field) with colors from its
 * "label" field (pcl::instanceColor), else its "rgb" / "rgba" field, else kCloudColor. */
ColoredPoints makeCloudPoints (const pcl::PCLPointCloud2& cloud);

/** \brief Outlines of the target primitive (paper Sec. III-A) in the map frame: its axis
 * (kAxisColor) and the inner and outer shell (kPrimitiveColor). Cylinder: rings at the lowest
 * and highest height for d_min and d_max and 8 lines along the outer shell; sphere: 5
 * parallels and 8 meridians of the r_min and r_max shells over the inclination range. */
ColoredPolylines makePrimitiveOutline (const GraspEnvelopePrimitive& primitive);

/** \brief The palm and finger boxes of \a glyphs, palm in \a palm_color, fingers in
 * \a finger_color. */
ColoredBoxes makeGlyphBoxes (const std::vector<GripperGlyph>& glyphs, const Rgb& palm_color,
                             const Rgb& finger_color);

/** \brief Footprint cells as cubes of edge \a edge (metres) aligned with \a axes (columns: the
 * primitive frame's axes in the map frame), so they tile like the collision-map grid; PALM
 * cells in kFootprintPalmColor, FINGER cells in fingerFootprintColor() of their lowest
 * opening. */
ColoredBoxes makeFootprintBoxes (const std::vector<FootprintCell>& cells, const Eigen::Matrix3f& axes,
                                 float edge, float q_open);

/** \brief Glyph of envelope member \a member: \a gripper at the member's pose, fingers at
 * glyphOpening() of its q range. */
GripperGlyph makeMemberGlyph (const GripperModel& gripper, const GraspEnvelopeMember& member);

/** \brief The region the camera frames (map frame): the outer shell of \a primitive when
 * given (cylinder: radius d_max over the height range; sphere: radius r_max over the
 * inclination range) and every corner of \a glyphs. */
Eigen::AlignedBox3f framingBounds (const GraspEnvelopePrimitive* primitive,
                                   const std::vector<GripperGlyph>& glyphs);

/** \brief A view of \a bounds from the side the postures come from: \a approach is the sum
 * of the members' approach axes (pointing towards the object); the camera looks against its
 * part across \a up, turned 70° about \a up and raised (direction side + 0.8·up), from a
 * distance that keeps the bounding sphere inside a 30° view angle with 10 % margin. Empty
 * \a bounds give frame_all. */
CameraView frameCamera (const Eigen::AlignedBox3f& bounds, const Eigen::Vector3f& up,
                        const Eigen::Vector3f& approach);

/** \brief The caption: rank, Q, q bounds and member count of the current envelope, and the
 * grid index and q bounds of the chosen sample; "no envelopes" when there are none. */
std::string makeCaption (const EnvelopeSelection& selection);

/** \brief Looks of the layers: the scene mesh (some ambient light keeps surfaces seen at
 * grazing angles readable). */
Appearance meshAppearance ();
/** \brief Looks of the extra point cloud (2-pixel points, unlit). */
Appearance cloudAppearance ();
/** \brief Looks of the primitive outline (2-pixel lines, unlit). */
Appearance primitiveAppearance ();
/** \brief Looks of the member glyphs: unlit wireframes at 40 % opacity (a solid cluster of
 * dozens of grippers would hide everything behind it). */
Appearance memberAppearance ();
/** \brief Looks of the chosen sample's glyph: lit solids. */
Appearance sampleAppearance ();
/** \brief Looks of the footprint cells: lit solids at 35 % opacity. */
Appearance footprintAppearance ();

} // namespace viewer_geometry
} // namespace grasp_envelope
} // namespace pcl
