// Viewer library: glyph and footprint geometry against the gripper solids of docs/architecture.md, the
// mesh conversion, selection, and the off-screen screenshot (needs an X server: the README's
// test command runs ctest under xvfb-run when there is no DISPLAY).
#include <pcl_grasp_envelope/common/instance_palette.h>
#include <pcl_grasp_envelope/visualization/grasp_envelope_visualizer.h>
#include <pcl_grasp_envelope/visualization/viewer_poly_data.h>

#include <pcl/conversions.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <sys/wait.h>
#include <tuple>
#include <vtkCellData.h>
#include <vtkImageData.h>
#include <vtkPNGReader.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>
#include <vtkUnsignedCharArray.h>

namespace
{

using pcl::GraspEnvelopePrimitive;
using pcl::GraspEnvelopeVisualizer;
using pcl::GripperModel;
using pcl::OrientedBox;

Eigen::Isometry3f
randomPose (std::mt19937& rng)
{
  std::uniform_real_distribution<float> u (-1.f, 1.f);
  Eigen::Quaternionf q (u (rng), u (rng), u (rng), u (rng));
  q.normalize ();
  Eigen::Isometry3f T = Eigen::Isometry3f::Identity ();
  T.linear () = q.toRotationMatrix ();
  T.translation () = Eigen::Vector3f (u (rng), u (rng), u (rng));
  return T;
}

Eigen::Vector3f
point (vtkPolyData& poly, vtkIdType i)
{
  double p[3];
  poly.GetPoint (i, p);
  return Eigen::Vector3f (static_cast<float> (p[0]), static_cast<float> (p[1]), static_cast<float> (p[2]));
}

/// The corners of an axis-aligned box {center, size} moved by T, from the documented numbers alone
/// (docs/architecture.md).
std::vector<Eigen::Vector3f>
movedBoxCorners (const Eigen::Isometry3f& T, const Eigen::Vector3f& center, const Eigen::Vector3f& size)
{
  std::vector<Eigen::Vector3f> c;
  for (int i = 0; i < 8; ++i)
    c.push_back (T
                 * (center
                    + 0.5f
                        * Eigen::Vector3f ((i & 1) ? size.x () : -size.x (), (i & 2) ? size.y () : -size.y (),
                                           (i & 4) ? size.z () : -size.z ())));
  return c;
}

/// A table top (label 1) and an upright cylinder of radius r, height hgt standing on it at
/// (cx, cy) (label 2), as a triangle mesh with a per-vertex "label" field.
pcl::PolygonMesh::Ptr
makeTableAndCylinder (float cx, float cy, float r, float hgt)
{
  pcl::PointCloud<pcl::PointXYZL> v;
  pcl::PolygonMesh::Ptr mesh (new pcl::PolygonMesh);
  auto tri = [&] (std::uint32_t a, std::uint32_t b, std::uint32_t c)
  {
    pcl::Vertices t;
    t.vertices = {a, b, c};
    mesh->polygons.push_back (t);
  };
  auto add = [&] (float x, float y, float z, std::uint32_t label)
  {
    pcl::PointXYZL p;
    p.x = x;
    p.y = y;
    p.z = z;
    p.label = label;
    v.push_back (p);
    return static_cast<std::uint32_t> (v.size () - 1);
  };
  const std::uint32_t t0 = add (-0.6f, -0.6f, 0.f, 1), t1 = add (0.6f, -0.6f, 0.f, 1),
                      t2 = add (0.6f, 0.6f, 0.f, 1), t3 = add (-0.6f, 0.6f, 0.f, 1);
  tri (t0, t1, t2);
  tri (t0, t2, t3);
  const int n = 32;
  for (int s = 0; s < n; ++s)
  {
    const float a0 = 2.f * static_cast<float> (M_PI) * s / n,
                a1 = 2.f * static_cast<float> (M_PI) * (s + 1) / n;
    const std::uint32_t b0 = add (cx + r * std::cos (a0), cy + r * std::sin (a0), 0.f, 2);
    const std::uint32_t b1 = add (cx + r * std::cos (a1), cy + r * std::sin (a1), 0.f, 2);
    const std::uint32_t u0 = add (cx + r * std::cos (a0), cy + r * std::sin (a0), hgt, 2);
    const std::uint32_t u1 = add (cx + r * std::cos (a1), cy + r * std::sin (a1), hgt, 2);
    const std::uint32_t top = add (cx, cy, hgt, 2);
    tri (b0, b1, u1);
    tri (b0, u1, u0);
    tri (u0, u1, top);
  }
  pcl::toPCLPointCloud2 (v, mesh->cloud);
  return mesh;
}

/// A cylinder primitive around the object of makeTableAndCylinder and two envelopes built by
/// GraspEnvelope::fromBox from sample states (valid, q in [0.3, 0.9]) inside two index boxes;
/// the first crosses the α wrap border.
struct Scene
{
  pcl::PolygonMesh::Ptr mesh;
  GraspEnvelopePrimitive primitive = GraspEnvelopePrimitive::cylinder ();
  GripperModel gripper = GripperModel::velvetFingers ();
  std::vector<pcl::GraspEnvelope> envelopes;
};

Scene
makeScene ()
{
  Scene s;
  s.mesh = makeTableAndCylinder (0.1f, 0.05f, 0.04f, 0.2f);
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity ();
  pose.translation () = Eigen::Vector3f (0.1f, 0.05f, 0.1f);
  s.primitive.setPose (pose);
  std::vector<pcl::IndexBox> boxes (2);
  boxes[0].lo = {4, 95, 2};
  boxes[0].extent = {5, 10, 3};
  boxes[1].lo = {4, 40, 2};
  boxes[1].extent = {5, 10, 3};
  std::vector<pcl::GraspSampleState> states (s.primitive.size (),
                                             pcl::GraspSampleState (s.gripper.getOpeningMax ()));
  const auto dims = s.primitive.getDimensions ();
  for (std::size_t l = 0; l < states.size (); ++l)
    for (const auto& box : boxes)
      if (box.contains (s.primitive.gridIndex (l), dims))
      {
        states[l].q_min = 0.3f;
        states[l].q_max = 0.9f;
        states[l].target_contact = true;
      }
  for (int rank = 0; rank < 2; ++rank)
    s.envelopes.push_back (pcl::GraspEnvelope::fromBox (s.primitive, boxes[rank], states, rank));
  return s;
}

void
configure (GraspEnvelopeVisualizer& vis, const Scene& s)
{
  vis.setSceneMesh (s.mesh);
  vis.setGripper (s.gripper);
  vis.setMapResolution (0.01f);
  ASSERT_TRUE (vis.setEnvelopes (s.envelopes));
}

std::string
outputPath (const std::string& name)
{
  const std::filesystem::path dir = std::filesystem::path (PCL_GE_BINARY_DIR) / "test_output";
  std::filesystem::create_directories (dir);
  return (dir / name).string ();
}

/// Mean and variance over all channels of a PNG, and the fraction of pixels not background white.
struct ImageStats
{
  int width = 0, height = 0, channels = 0;
  double mean = 0.0, variance = 0.0, non_white = 0.0;
};

bool
readPng (const std::string& path, ImageStats& stats)
{
  auto reader = vtkSmartPointer<vtkPNGReader>::New ();
  if (!reader->CanReadFile (path.c_str ()))
    return false;
  reader->SetFileName (path.c_str ());
  reader->Update ();
  vtkImageData* image = reader->GetOutput ();
  int dims[3];
  image->GetDimensions (dims);
  stats.width = dims[0];
  stats.height = dims[1];
  stats.channels = image->GetNumberOfScalarComponents ();
  const auto* px = static_cast<const unsigned char*> (image->GetScalarPointer ());
  const std::size_t n = static_cast<std::size_t> (dims[0]) * dims[1];
  double sum = 0.0, sum2 = 0.0;
  std::size_t non_white = 0;
  for (std::size_t i = 0; i < n; ++i)
  {
    bool white = true;
    for (int c = 0; c < stats.channels; ++c)
    {
      const double v = px[i * stats.channels + c];
      sum += v;
      sum2 += v * v;
      if (c < 3 && px[i * stats.channels + c] < 245)
        white = false;
    }
    non_white += white ? 0 : 1;
  }
  const double m = static_cast<double> (n) * stats.channels;
  stats.mean = sum / m;
  stats.variance = sum2 / m - stats.mean * stats.mean;
  stats.non_white = static_cast<double> (non_white) / static_cast<double> (n);
  return true;
}

#define PCL_GE_REQUIRE_DISPLAY()                                                                             \
  do                                                                                                         \
  {                                                                                                          \
    std::string why_;                                                                                        \
    if (!GraspEnvelopeVisualizer::isDisplayAvailable (&why_))                                                \
      GTEST_SKIP () << "no X server: " << why_;                                                              \
  } while (0)

} // namespace

// ------------------------------------------------------------------- glyph geometry

TEST (GripperGlyph, DrawnPalmCornersAreThePalmBoxMovedByTheSamplePose)
{
  const unsigned seed = 20261213;
  std::mt19937 rng (seed);
  const GripperModel gripper = GripperModel::velvetFingers ();
  for (int trial = 0; trial < 20; ++trial)
  {
    const Eigen::Isometry3f T = randomPose (rng);
    const pcl::GripperGlyph glyph = pcl::makeGripperGlyph (gripper, T, 0.5f);
    auto poly = pcl::grasp_envelope::viewer_geometry::makeBoxesPolyData (
      {glyph.palm, glyph.finger_plus, glyph.finger_minus}, {});
    ASSERT_EQ (poly->GetNumberOfPoints (), 24);
    ASSERT_EQ (poly->GetNumberOfCells (), 18);
    const auto expected = movedBoxCorners (T, gripper.getPalmCenter (), gripper.getPalmSize ());
    for (int c = 0; c < 8; ++c)
      EXPECT_LT ((point (*poly, c) - expected[c]).norm (), 1e-5f)
        << "corner " << c << ", trial " << trial << ", seed " << seed;
  }
}

TEST (GripperGlyph, FingerBoxesFollowTheDesignFormula)
{
  const unsigned seed = 7;
  std::mt19937 rng (seed);
  const GripperModel gripper = GripperModel::velvetFingers ();
  const float b = gripper.getFingerBaseOffset (), L = gripper.getFingerLength ();
  const float w = gripper.getFingerWidth (), t = gripper.getFingerThickness ();
  const float q0 = std::asin (b / L);
  for (int trial = 0; trial < 20; ++trial)
  {
    const Eigen::Isometry3f T = randomPose (rng);
    const float q = std::uniform_real_distribution<float> (0.f, gripper.getOpeningMax ()) (rng);
    const pcl::GripperGlyph glyph = pcl::makeGripperGlyph (gripper, T, q);
    for (const int side : {+1, -1})
    {
      // docs/architecture.md: the finger spans [0, L] along u from its base, w along x, t across u.
      const Eigen::Vector3f base (0.f, side * b, 0.f);
      const Eigen::Vector3f u (0.f, side * std::sin (q - q0), std::cos (q - q0));
      const Eigen::Vector3f x = Eigen::Vector3f::UnitX (), n = x.cross (u);
      const OrientedBox& box = side > 0 ? glyph.finger_plus : glyph.finger_minus;
      auto poly = pcl::grasp_envelope::viewer_geometry::makeBoxesPolyData ({box}, {});
      std::vector<Eigen::Vector3f> drawn;
      for (int c = 0; c < 8; ++c)
        drawn.push_back (point (*poly, c));
      for (const float s_u : {0.f, L})
        for (const float s_x : {-0.5f * w, 0.5f * w})
          for (const float s_n : {-0.5f * t, 0.5f * t})
          {
            const Eigen::Vector3f expected = T * (base + s_u * u + s_x * x + s_n * n);
            float nearest = 1e9f;
            for (const auto& d : drawn)
              nearest = std::min (nearest, (d - expected).norm ());
            EXPECT_LT (nearest, 1e-5f) << "side " << side << " q " << q << " seed " << seed;
          }
    }
  }
}

TEST (GripperGlyph, ClosedFingertipsMeetOnTheApproachAxis)
{
  const GripperModel gripper = GripperModel::velvetFingers ();
  const pcl::GripperGlyph glyph = pcl::makeGripperGlyph (gripper, Eigen::Isometry3f::Identity (), 0.f);
  const Eigen::Vector3f tip_plus
    = glyph.finger_plus.center + glyph.finger_plus.axes.col (1) * glyph.finger_plus.half_extents (1);
  const Eigen::Vector3f tip_minus
    = glyph.finger_minus.center + glyph.finger_minus.axes.col (1) * glyph.finger_minus.half_extents (1);
  EXPECT_NEAR (tip_plus.y (), 0.f, 1e-5f);
  EXPECT_NEAR (tip_minus.y (), 0.f, 1e-5f);
  EXPECT_NEAR (tip_plus.z (), tip_minus.z (), 1e-5f);
  EXPECT_GT (tip_plus.z (), 0.f);
}

TEST (GripperGlyph, OpeningIsTheMiddleOfTheValidRange)
{
  const GripperModel gripper = GripperModel::velvetFingers ();
  EXPECT_FLOAT_EQ (pcl::glyphOpening (gripper, 0.2f, 0.6f), 0.4f);
  EXPECT_FLOAT_EQ (pcl::glyphOpening (gripper, 0.6f, 0.2f), 0.5f * gripper.getOpeningMax ());
  EXPECT_FLOAT_EQ (pcl::glyphOpening (gripper, NAN, 0.2f), 0.5f * gripper.getOpeningMax ());
  EXPECT_FLOAT_EQ (pcl::glyphOpening (gripper, 2.f, 4.f), gripper.getOpeningMax ());
}

// ------------------------------------------------------------------------ footprint

TEST (GripperFootprint, CellsAreExactlyThoseWhoseCentresTheSolidsCover)
{
  const GripperModel gripper = GripperModel::velvetFingers ();
  GraspEnvelopePrimitive primitive = GraspEnvelopePrimitive::cylinder ();
  Eigen::Isometry3f primitive_in_map = Eigen::Isometry3f::Identity ();
  primitive_in_map.translation () = Eigen::Vector3f (0.3f, -0.2f, 0.5f);
  primitive_in_map.linear () = Eigen::AngleAxisf (0.3f, Eigen::Vector3f::UnitX ()).toRotationMatrix ();
  primitive.setPose (primitive_in_map);
  const float res = 0.01f;
  const GraspEnvelopePrimitive::Index index{{5, 13, 3}};
  const Eigen::Isometry3f in_primitive = primitive.samplePose (index);
  const auto cells = pcl::voxelizeGripperFootprint (gripper, in_primitive, primitive_in_map, res);
  ASSERT_FALSE (cells.empty ());

  std::set<std::tuple<int, int, int>> seen;
  std::size_t palm = 0;
  const Eigen::Isometry3f map_to_gripper = (primitive_in_map * in_primitive).inverse ();
  for (const auto& c : cells)
  {
    EXPECT_TRUE (seen.insert ({c.cell.x (), c.cell.y (), c.cell.z ()}).second) << "duplicate cell";
    // The centre follows from the integer cell, in the primitive frame.
    const Eigen::Vector3f expected_center
      = primitive_in_map * ((c.cell.cast<float> () + Eigen::Vector3f::Constant (0.5f)) * res);
    EXPECT_LT ((c.center - expected_center).norm (), 1e-5f);
    const Eigen::Vector3f p = map_to_gripper * c.center;
    if (c.part == pcl::FootprintCell::Part::PALM)
    {
      ++palm;
      EXPECT_TRUE (gripper.palmBox ().contains (p, 1e-5f));
    }
    else
    {
      EXPECT_LE (c.openings.lo, c.openings.hi);
      const float q = c.openings.lo;
      EXPECT_TRUE (gripper.fingerBox (+1, q).contains (p, 1e-4f)
                   || gripper.fingerBox (-1, q).contains (p, 1e-4f))
        << "finger cell not covered at its own opening " << q;
    }
  }
  // About the palm's volume in cells (its faces cut cells: allow the boundary layer).
  const Eigen::Vector3f s = gripper.getPalmSize () / res;
  const double volume = s.prod ();
  const double boundary = 2.0 * (s.x () * s.y () + s.y () * s.z () + s.x () * s.z ());
  EXPECT_NEAR (static_cast<double> (palm), volume, boundary);

  // Completeness: brute force over a generous block of cells finds no covered cell we missed.
  std::size_t brute = 0;
  pcl::OpeningInterval hull;
  for (int i = -80; i <= 80; ++i)
    for (int j = -80; j <= 80; ++j)
      for (int k = -40; k <= 40; ++k)
      {
        const Eigen::Vector3f center = (Eigen::Vector3f (i, j, k) + Eigen::Vector3f::Constant (0.5f)) * res;
        const Eigen::Vector3f p = in_primitive.inverse () * center;
        if (gripper.palmBox ().contains (p) || gripper.fingerCoverHull (p, 0.f, hull))
          ++brute;
      }
  EXPECT_EQ (brute, cells.size ());
}

TEST (GripperFootprint, NonsenseResolutionGivesNoCells)
{
  const GripperModel gripper = GripperModel::velvetFingers ();
  const Eigen::Isometry3f I = Eigen::Isometry3f::Identity ();
  EXPECT_TRUE (pcl::voxelizeGripperFootprint (gripper, I, I, 0.f).empty ());
  EXPECT_TRUE (pcl::voxelizeGripperFootprint (gripper, I, I, -0.01f).empty ());
  EXPECT_TRUE (pcl::voxelizeGripperFootprint (gripper, I, I, NAN).empty ());
  EXPECT_TRUE (pcl::voxelizeGripperFootprint (gripper, I, I, 1e-5f).empty ()); // > 5e7 cells
}

// ----------------------------------------------------------------------------- mesh

TEST (ViewerMesh, VerticesAreColoredByInstanceLabel)
{
  const auto mesh = makeTableAndCylinder (0.f, 0.f, 0.05f, 0.1f);
  std::size_t dropped = 99;
  auto poly = pcl::grasp_envelope::viewer_geometry::makeMeshPolyData (*mesh, &dropped);
  EXPECT_EQ (dropped, 0u);
  EXPECT_EQ (poly->GetNumberOfPolys (), static_cast<vtkIdType> (mesh->polygons.size ()));
  auto* colors = vtkUnsignedCharArray::SafeDownCast (poly->GetPointData ()->GetScalars ());
  ASSERT_NE (colors, nullptr);
  const auto table = pcl::instanceColor (1), object = pcl::instanceColor (2);
  EXPECT_NE (table, object);
  unsigned char c[3];
  colors->GetTypedTuple (0, c);
  EXPECT_EQ (c[0], table[0]);
  EXPECT_EQ (c[2], table[2]);
  colors->GetTypedTuple (poly->GetNumberOfPoints () - 1, c);
  EXPECT_EQ (c[0], object[0]);
  EXPECT_EQ (c[2], object[2]);
}

TEST (ViewerMesh, BadPolygonsAreDroppedAndCounted)
{
  pcl::PointCloud<pcl::PointXYZ> v;
  v.push_back ({0.f, 0.f, 0.f});
  v.push_back ({1.f, 0.f, 0.f});
  v.push_back ({0.f, 1.f, 0.f});
  v.push_back ({NAN, 0.f, 0.f});
  pcl::PolygonMesh mesh;
  pcl::toPCLPointCloud2 (v, mesh.cloud);
  pcl::Vertices good, out_of_range, nan_vertex, degenerate;
  good.vertices = {0, 1, 2};
  out_of_range.vertices = {0, 1, 7};
  nan_vertex.vertices = {0, 1, 3};
  degenerate.vertices = {0, 1};
  mesh.polygons = {good, out_of_range, nan_vertex, degenerate};
  std::size_t dropped = 0;
  auto poly = pcl::grasp_envelope::viewer_geometry::makeMeshPolyData (mesh, &dropped);
  EXPECT_EQ (dropped, 3u);
  EXPECT_EQ (poly->GetNumberOfPolys (), 1);
  double bounds[6];
  poly->GetBounds (bounds);
  EXPECT_TRUE (std::isfinite (bounds[0]) && std::isfinite (bounds[1]));
  EXPECT_LE (bounds[1], 1.0);
}

// ------------------------------------------------------------------------ selection

TEST (GraspEnvelopeVisualizer, SelectionStaysInsideTheEnvelopes)
{
  const Scene s = makeScene ();
  GraspEnvelopeVisualizer vis;
  configure (vis, s);
  EXPECT_EQ (vis.getCurrentEnvelope (), 0u);
  EXPECT_FALSE (vis.setCurrentEnvelope (2));
  EXPECT_EQ (vis.getCurrentEnvelope (), 0u);
  EXPECT_TRUE (vis.setSample ({6, 97, 3}));
  EXPECT_EQ (s.envelopes[0].samples[vis.getSamplePosition ()].index,
             (GraspEnvelopePrimitive::Index{6, 97, 3}));
  EXPECT_FALSE (vis.setSample ({6, 50, 3})) << "a sample of the other envelope";
  vis.stepEnvelope (1);
  EXPECT_EQ (vis.getCurrentEnvelope (), 1u);
  vis.stepEnvelope (1);
  EXPECT_EQ (vis.getCurrentEnvelope (), 0u);
  vis.stepEnvelope (-1);
  EXPECT_EQ (vis.getCurrentEnvelope (), 1u);
  const std::size_t n = s.envelopes[1].samples.size ();
  ASSERT_TRUE (vis.setSample (s.envelopes[1].samples[0].index));
  vis.stepSample (-1);
  EXPECT_EQ (vis.getSamplePosition (), n - 1);
  vis.stepSample (2);
  EXPECT_EQ (vis.getSamplePosition (), 1u);
}

TEST (GraspEnvelopeVisualizer, CentreMemberIsChosenFirst)
{
  const Scene s = makeScene ();
  GraspEnvelopeVisualizer vis;
  configure (vis, s);
  const auto& chosen = s.envelopes[0].samples[vis.getSamplePosition ()].index;
  EXPECT_EQ (chosen[0], 6);
  EXPECT_EQ (chosen[2], 3);
  EXPECT_TRUE (chosen[1] == 99 || chosen[1] == 0)
    << "middle of α 95..4 across the wrap border, got " << chosen[1];
}

TEST (GraspEnvelopeVisualizer, GlyphsAreCappedAndIncludeTheChosenSample)
{
  const Scene s = makeScene ();
  GraspEnvelopeVisualizer vis;
  configure (vis, s);
  vis.setMaxGlyphs (10);
  ASSERT_TRUE (vis.setSample (s.envelopes[0].samples[17].index));
  const auto glyphs = vis.getMemberGlyphs ();
  EXPECT_LE (glyphs.size (), 11u);
  EXPECT_GE (glyphs.size (), 10u);
  pcl::GripperGlyph sample;
  ASSERT_TRUE (vis.getSampleGlyph (sample));
  bool found = false;
  for (const auto& g : glyphs)
    found = found || (g.palm.center - sample.palm.center).norm () < 1e-6f;
  EXPECT_TRUE (found);
  // The framing covers the primitive's outer shell and every drawn glyph.
  const Eigen::AlignedBox3f bounds = vis.getFramingBounds ();
  for (const auto& g : glyphs)
    for (const auto* box : g.boxes ())
      for (const auto& c : box->corners ())
        EXPECT_TRUE (bounds.exteriorDistance (c) < 1e-5f);
  EXPECT_TRUE (bounds.contains (s.primitive.getPose () * Eigen::Vector3f (0.3f, 0.f, 0.1f)));
}

TEST (GraspEnvelopeVisualizer, NonRigidMemberPoseIsRejected)
{
  Scene s = makeScene ();
  s.envelopes[1].samples[3].pose.linear () *= 2.f;
  GraspEnvelopeVisualizer vis;
  EXPECT_FALSE (vis.setEnvelopes (s.envelopes));
  EXPECT_EQ (vis.getCaption (), "no envelopes");
}

// ----------------------------------------------------------------------- screenshot

TEST (GraspEnvelopeVisualizer, ScreenshotIsANonBlankPng)
{
  PCL_GE_REQUIRE_DISPLAY ();
  const Scene s = makeScene ();
  GraspEnvelopeVisualizer vis;
  configure (vis, s);
  vis.setImageSize (640, 480);
  const std::string path = outputPath ("viewer_screenshot.png");
  std::filesystem::remove (path);
  ASSERT_TRUE (vis.renderToFile (path));
  ImageStats stats;
  ASSERT_TRUE (readPng (path, stats)) << path;
  EXPECT_EQ (stats.width, 640);
  EXPECT_EQ (stats.height, 480);
  EXPECT_GE (stats.channels, 3);
  EXPECT_GT (stats.variance, 200.0) << "mean " << stats.mean;
  // Mesh, shell, glyphs and footprint fill a good part of the frame.
  EXPECT_GT (stats.non_white, 0.05);
}

TEST (GraspEnvelopeVisualizer, ScreenshotChangesWithTheChosenEnvelope)
{
  PCL_GE_REQUIRE_DISPLAY ();
  const Scene s = makeScene ();
  GraspEnvelopeVisualizer vis;
  configure (vis, s);
  vis.setImageSize (320, 240);
  const std::string a = outputPath ("viewer_rank0.png"), b = outputPath ("viewer_rank1.png");
  ASSERT_TRUE (vis.renderToFile (a));
  ASSERT_TRUE (vis.setCurrentEnvelope (1));
  ASSERT_TRUE (vis.renderToFile (b));
  ImageStats sa, sb;
  ASSERT_TRUE (readPng (a, sa));
  ASSERT_TRUE (readPng (b, sb));
  EXPECT_NE (sa.mean, sb.mean);
}

TEST (GraspEnvelopeVisualizer, ScreenshotOfAnEmptyViewerIsStillWritten)
{
  PCL_GE_REQUIRE_DISPLAY ();
  GraspEnvelopeVisualizer vis;
  vis.setImageSize (64, 48);
  const std::string path = outputPath ("viewer_empty.png");
  ASSERT_TRUE (vis.renderToFile (path));
  ImageStats stats;
  ASSERT_TRUE (readPng (path, stats));
  EXPECT_EQ (stats.width, 64);
}

TEST (GraspEnvelopeVisualizer, ScreenshotIntoAMissingDirectoryFails)
{
  GraspEnvelopeVisualizer vis;
  EXPECT_FALSE (vis.renderToFile (outputPath ("no_such_dir/x/shot.png")));
  EXPECT_FALSE (vis.renderToFile (""));
}

// -------------------------------------------------------- envelope file and program

namespace
{

pcl::GraspEnvelopeSet
makeSet (const Scene& s)
{
  pcl::GraspEnvelopeSet set;
  set.primitive = s.primitive;
  set.gripper = s.gripper;
  set.map_resolution = 0.01f;
  set.envelopes = s.envelopes;
  return set;
}

/// Runs a shell command line, returns its exit status and (stdout + stderr) in \a output.
int
run (const std::string& command, std::string& output)
{
  output.clear ();
  FILE* pipe = popen ((command + " 2>&1").c_str (), "r");
  if (!pipe)
    return -1;
  char buffer[4096];
  while (std::fgets (buffer, sizeof (buffer), pipe))
    output += buffer;
  const int status = pclose (pipe);
  return WIFEXITED (status) ? WEXITSTATUS (status) : -1;
}

std::string
viewerProgram ()
{
  return (std::filesystem::path (PCL_GE_BINARY_DIR) / "bin" / "pcl_ge_viewer").string ();
}

void
writeText (const std::string& path, const std::string& text)
{
  std::ofstream f (path, std::ios::binary);
  f << text;
}

/// The scene mesh as a PLY written by pcl::io (colors per instance: PCL's PLY writer keeps
/// rgb, not labels), the envelopes as JSON written by GraspEnvelopeSet.
void
writeInputs (const Scene& s, const std::string& mesh_path, const std::string& envelope_path)
{
  pcl::PointCloud<pcl::PointXYZL> labelled;
  pcl::fromPCLPointCloud2 (s.mesh->cloud, labelled);
  pcl::PointCloud<pcl::PointXYZRGB> colored;
  for (const auto& p : labelled)
  {
    pcl::PointXYZRGB q;
    q.getVector3fMap () = p.getVector3fMap ();
    const auto c = pcl::instanceColor (p.label);
    q.r = c[0];
    q.g = c[1];
    q.b = c[2];
    colored.push_back (q);
  }
  pcl::PolygonMesh mesh;
  pcl::toPCLPointCloud2 (colored, mesh.cloud);
  mesh.polygons = s.mesh->polygons;
  ASSERT_EQ (pcl::io::savePLYFileBinary (mesh_path, mesh), 0);
  ASSERT_TRUE (makeSet (s).save (envelope_path));
}

#define PCL_GE_REQUIRE_VIEWER_PROGRAM()                                                                      \
  do                                                                                                         \
  {                                                                                                          \
    if (!std::filesystem::exists (viewerProgram ()))                                                         \
      GTEST_SKIP () << "pcl_ge_viewer not built (PCL_GE_BUILD_APPS=OFF?): " << viewerProgram ();             \
  } while (0)

} // namespace

TEST (GraspEnvelopeVisualizer, LoadsTheEnvelopeFileWrittenByGraspEnvelopeSet)
{
  const Scene s = makeScene ();
  const std::string path = outputPath ("viewer_envelope.json");
  ASSERT_TRUE (makeSet (s).save (path));
  GraspEnvelopeVisualizer vis;
  ASSERT_TRUE (vis.loadEnvelopeFile (path)) << vis.getLastError ();
  ASSERT_TRUE (vis.setCurrentEnvelopeByRank (1));
  EXPECT_EQ (vis.getCurrentEnvelope (), 1u);
  EXPECT_FALSE (vis.setCurrentEnvelopeByRank (5));
  EXPECT_TRUE (vis.setSample ({5, 42, 3}));
  // The glyph of a loaded member is the gripper at that sample's pose.
  pcl::GripperGlyph glyph;
  ASSERT_TRUE (vis.getSampleGlyph (glyph));
  const auto expected = movedBoxCorners (s.primitive.sampleMapPose ({5, 42, 3}), s.gripper.getPalmCenter (),
                                         s.gripper.getPalmSize ());
  const auto corners = glyph.palm.corners ();
  for (int c = 0; c < 8; ++c)
    EXPECT_LT ((corners[c] - expected[c]).norm (), 1e-4f);
}

TEST (GraspEnvelopeVisualizer, CorruptEnvelopeFilesAreRejectedWithAReason)
{
  const Scene s = makeScene ();
  const std::string good = makeSet (s).toJson ();
  GraspEnvelopeVisualizer vis;
  ASSERT_TRUE (vis.setEnvelopes (s.envelopes));
  const std::vector<std::pair<std::string, std::string>> cases
    = {{"truncated", good.substr (0, good.size () / 2)},
       {"not json", "\x89PNG garbage"},
       {"wrong format", "{\"format\": \"something/2\"}"},
       {"empty", ""}};
  for (const auto& c : cases)
  {
    const std::string path = outputPath ("viewer_bad_" + std::to_string (&c - &cases[0]) + ".json");
    writeText (path, c.second);
    EXPECT_FALSE (vis.loadEnvelopeFile (path)) << c.first;
    EXPECT_FALSE (vis.getLastError ().empty ()) << c.first;
  }
  EXPECT_FALSE (vis.loadEnvelopeFile (outputPath ("does_not_exist.json")));
  EXPECT_FALSE (vis.getLastError ().empty ());
  // Nothing changed: the envelopes set before are still there.
  EXPECT_NE (vis.getCaption (), "no envelopes");
}

TEST (PclGeViewer, HelpNamesTheOptions)
{
  PCL_GE_REQUIRE_VIEWER_PROGRAM ();
  std::string out;
  EXPECT_EQ (run (viewerProgram () + " --help", out), 0);
  for (const char* option :
       {"--mesh", "--envelope", "--cloud", "--envelope-rank", "--sample", "--screenshot"})
    EXPECT_NE (out.find (option), std::string::npos) << option;
}

TEST (PclGeViewer, BadInputsGiveAClearErrorAndNonZeroExit)
{
  PCL_GE_REQUIRE_VIEWER_PROGRAM ();
  const Scene s = makeScene ();
  const std::string mesh = outputPath ("viewer_cli_mesh.ply"),
                    envelope = outputPath ("viewer_cli_envelope.json");
  writeInputs (s, mesh, envelope);
  const std::string junk_mesh = outputPath ("viewer_cli_junk.ply"),
                    junk_json = outputPath ("viewer_cli_junk.json");
  writeText (junk_mesh, "this is not a ply file\n");
  writeText (junk_json, "{\"format\": \"pcl_grasp_envelope/1\", \"envelopes\": [");
  const std::string shot = " --screenshot " + outputPath ("viewer_cli_never.png");
  const std::string p = viewerProgram ();
  struct Case
  {
    std::string args, expect;
  };
  const std::vector<Case> cases = {
    {"", "give --mesh"},
    {" --mesh /no/such/mesh.ply" + shot, "does not exist"},
    {" --mesh " + junk_mesh + shot, "not a valid PLY"},
    {" --envelope " + junk_json + shot, "cannot read the envelope file"},
    {" --envelope /no/such.json" + shot, "does not exist"},
    {" --mesh " + mesh + " --envelope " + envelope + " --envelope-rank 7" + shot, "no envelope of rank 7"},
    {" --mesh " + mesh + " --envelope " + envelope + " --sample 1 2" + shot, "three grid indices"},
    {" --mesh " + mesh + " --envelope " + envelope + " --sample 0 0 0" + shot, "is not a member"},
    {" --mesh " + mesh + " --cloud " + junk_mesh + shot, "not a valid PCD"},
    {" --mesh " + mesh + " --bogus-option", "unrecognised option"},
    {" --mesh " + mesh + " --screenshot /no/such/dir/x.png", "screenshot"},
  };
  for (const auto& c : cases)
  {
    std::string out;
    EXPECT_NE (run (p + c.args, out), 0) << c.args << "\n" << out;
    EXPECT_NE (out.find (c.expect), std::string::npos) << c.args << "\n" << out;
    EXPECT_EQ (out.find ("Segmentation"), std::string::npos) << out;
  }
  EXPECT_FALSE (std::filesystem::exists (outputPath ("viewer_cli_never.png")));
}

TEST (PclGeViewer, WithoutADisplayAndWithoutScreenshotItSaysSo)
{
  PCL_GE_REQUIRE_VIEWER_PROGRAM ();
  const Scene s = makeScene ();
  const std::string mesh = outputPath ("viewer_nodisplay_mesh.ply"),
                    envelope = outputPath ("viewer_nodisplay.json");
  writeInputs (s, mesh, envelope);
  std::string out;
  EXPECT_NE (run ("env -u DISPLAY " + viewerProgram () + " --mesh " + mesh + " --envelope " + envelope, out),
             0);
  EXPECT_NE (out.find ("cannot open a window"), std::string::npos) << out;
  EXPECT_NE (out.find ("--screenshot"), std::string::npos) << out;
}

TEST (PclGeViewer, ScreenshotEndToEnd)
{
  PCL_GE_REQUIRE_VIEWER_PROGRAM ();
  PCL_GE_REQUIRE_DISPLAY ();
  const Scene s = makeScene ();
  const std::string mesh = outputPath ("viewer_e2e_mesh.ply"), envelope = outputPath ("viewer_e2e.json");
  writeInputs (s, mesh, envelope);
  const std::string png = outputPath ("viewer_e2e.png");
  std::filesystem::remove (png);
  std::string out;
  ASSERT_EQ (run (viewerProgram () + " --mesh " + mesh + " --envelope " + envelope
                    + " --envelope-rank 1 --sample 6 44 3 --width 800 --height 600 --screenshot " + png,
                  out),
             0)
    << out;
  EXPECT_NE (out.find ("rank 1"), std::string::npos) << out;
  EXPECT_NE (out.find ("(6, 44, 3)"), std::string::npos) << out;
  ImageStats stats;
  ASSERT_TRUE (readPng (png, stats));
  EXPECT_EQ (stats.width, 800);
  EXPECT_EQ (stats.height, 600);
  EXPECT_GT (stats.variance, 200.0);
  EXPECT_GT (stats.non_white, 0.05);
}
