// The viewer's parts that need no display and no VTK: the selection (which envelope and sample,
// the keys) and the geometry drawn (boxes, lines, points, mesh colors, camera, caption), as plain
// data. This file includes no VTK header and opens no X connection.
#include <pcl_grasp_envelope/common/instance_palette.h>
#include <pcl_grasp_envelope/visualization/envelope_selection.h>
#include <pcl_grasp_envelope/visualization/grasp_envelope_visualizer.h>
#include <pcl_grasp_envelope/visualization/viewer_geometry.h>

#include <pcl/conversions.h>
#include <pcl/point_types.h>

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>

namespace
{

namespace vg = pcl::grasp_envelope::viewer_geometry;
using pcl::EnvelopeSelection;
using pcl::GraspEnvelope;
using pcl::GraspEnvelopeMember;
using pcl::GraspEnvelopePrimitive;
using pcl::GripperModel;

/// An envelope of \a n members on a line along x at z = \a z, rank \a rank, member i at
/// x = i cm with grid index (i, rank, 0) and q range [0.2, 0.2 + 0.01 i].
GraspEnvelope
lineEnvelope (int rank, int n, float z = 0.f)
{
  GraspEnvelope e;
  e.rank = rank;
  for (int i = 0; i < n; ++i)
  {
    GraspEnvelopeMember m;
    m.index = {i, rank, 0};
    m.pose.translation () = Eigen::Vector3f (0.01f * i, 0.f, z);
    m.q_min = 0.2f;
    m.q_max = 0.2f + 0.01f * i;
    e.samples.push_back (m);
  }
  e.quality = e.samples.size ();
  return e;
}

std::vector<GraspEnvelope>
threeEnvelopes ()
{
  return {lineEnvelope (0, 9), lineEnvelope (1, 5, 0.1f), lineEnvelope (2, 1, 0.2f)};
}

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

} // namespace

// ------------------------------------------------------------------------ selection

TEST (EnvelopeSelection, StartsAtTheCentreMemberOfTheBestEnvelope)
{
  EnvelopeSelection s;
  EXPECT_TRUE (s.empty ());
  EXPECT_EQ (s.getEnvelope (), nullptr);
  EXPECT_EQ (s.getSample (), nullptr);
  ASSERT_TRUE (s.setEnvelopes (threeEnvelopes ()));
  EXPECT_TRUE (s.getLastError ().empty ());
  EXPECT_EQ (s.getCurrentEnvelope (), 0u);
  // Nine members at x = 0 … 8 cm: the mean is at 4 cm, member 4.
  EXPECT_EQ (s.getSamplePosition (), 4u);
  ASSERT_NE (s.getSample (), nullptr);
  EXPECT_EQ (s.getSample ()->index, (EnvelopeSelection::Index{4, 0, 0}));
}

TEST (EnvelopeSelection, CentreMemberIsNearestToTheMeanWhateverTheOrder)
{
  GraspEnvelope e = lineEnvelope (0, 7);
  std::mt19937 rng (11);
  std::shuffle (e.samples.begin (), e.samples.end (), rng);
  const std::size_t c = EnvelopeSelection::centreMember (e);
  EXPECT_EQ (e.samples[c].index[0], 3);
  EXPECT_EQ (EnvelopeSelection::centreMember (GraspEnvelope ()), 0u);
}

TEST (EnvelopeSelection, StepsWrapAroundAtBothEnds)
{
  EnvelopeSelection s;
  ASSERT_TRUE (s.setEnvelopes (threeEnvelopes ()));
  s.stepEnvelope (-1);
  EXPECT_EQ (s.getCurrentEnvelope (), 2u);
  EXPECT_EQ (s.getSamplePosition (), 0u) << "the only member of the last envelope";
  s.stepEnvelope (2);
  EXPECT_EQ (s.getCurrentEnvelope (), 1u);
  EXPECT_EQ (s.getSamplePosition (), 2u) << "centre of five";
  s.stepEnvelope (-7); // 1 − 7 = −6 ≡ 0 (mod 3)
  EXPECT_EQ (s.getCurrentEnvelope (), 0u);
  s.stepSample (5); // 4 + 5 = 9 ≡ 0 (mod 9)
  EXPECT_EQ (s.getSamplePosition (), 0u);
  s.stepSample (-1);
  EXPECT_EQ (s.getSamplePosition (), 8u);
  s.stepSample (-17); // 8 − 17 = −9 ≡ 0
  EXPECT_EQ (s.getSamplePosition (), 0u);

  EnvelopeSelection empty;
  empty.stepEnvelope (1);
  empty.stepSample (1);
  EXPECT_EQ (empty.getCurrentEnvelope (), 0u);
  EXPECT_EQ (empty.getSamplePosition (), 0u);
}

TEST (EnvelopeSelection, KeysStepEnvelopesAndSamples)
{
  EnvelopeSelection s;
  ASSERT_TRUE (s.setEnvelopes (threeEnvelopes ()));
  EXPECT_EQ (s.applyKey ("period"), EnvelopeSelection::Change::ENVELOPE);
  EXPECT_EQ (s.getCurrentEnvelope (), 1u);
  EXPECT_EQ (s.applyKey ("comma"), EnvelopeSelection::Change::ENVELOPE);
  EXPECT_EQ (s.applyKey ("comma"), EnvelopeSelection::Change::ENVELOPE);
  EXPECT_EQ (s.getCurrentEnvelope (), 2u);
  EXPECT_EQ (s.applyKey ("period"), EnvelopeSelection::Change::ENVELOPE);
  EXPECT_EQ (s.getCurrentEnvelope (), 0u);
  EXPECT_EQ (s.getSamplePosition (), 4u);
  EXPECT_EQ (s.applyKey ("bracketright"), EnvelopeSelection::Change::SAMPLE);
  EXPECT_EQ (s.getSamplePosition (), 5u);
  EXPECT_EQ (s.applyKey ("bracketleft"), EnvelopeSelection::Change::SAMPLE);
  EXPECT_EQ (s.applyKey ("bracketleft"), EnvelopeSelection::Change::SAMPLE);
  EXPECT_EQ (s.getSamplePosition (), 3u);
  EXPECT_EQ (s.getCurrentEnvelope (), 0u) << "sample keys keep the envelope";
  for (const char* other : {"h", "q", "Right", "space", "", "Period"})
  {
    EXPECT_EQ (s.applyKey (other), EnvelopeSelection::Change::NONE) << other;
    EXPECT_EQ (s.getCurrentEnvelope (), 0u) << other;
    EXPECT_EQ (s.getSamplePosition (), 3u) << other;
  }
}

TEST (EnvelopeSelection, FailedChoicesChangeNothingAndSayWhy)
{
  EnvelopeSelection s;
  EXPECT_FALSE (s.setSample ({0, 0, 0}));
  EXPECT_NE (s.getLastError ().find ("no envelopes"), std::string::npos) << s.getLastError ();
  ASSERT_TRUE (s.setEnvelopes (threeEnvelopes ()));
  ASSERT_TRUE (s.setSample ({7, 0, 0}));
  EXPECT_TRUE (s.getLastError ().empty ());
  EXPECT_EQ (s.getSamplePosition (), 7u);

  EXPECT_FALSE (s.setSample ({1, 1, 0})) << "a member of another envelope";
  EXPECT_NE (s.getLastError ().find ("(1, 1, 0)"), std::string::npos) << s.getLastError ();
  EXPECT_EQ (s.getSamplePosition (), 7u);
  EXPECT_FALSE (s.setCurrentEnvelope (3));
  EXPECT_NE (s.getLastError ().find ("position 3"), std::string::npos) << s.getLastError ();
  EXPECT_FALSE (s.setCurrentEnvelopeByRank (9));
  EXPECT_NE (s.getLastError ().find ("rank 9"), std::string::npos) << s.getLastError ();
  EXPECT_EQ (s.getCurrentEnvelope (), 0u);
  EXPECT_EQ (s.getSamplePosition (), 7u);

  ASSERT_TRUE (s.setCurrentEnvelopeByRank (2));
  EXPECT_TRUE (s.getLastError ().empty ());
  EXPECT_EQ (s.getCurrentEnvelope (), 2u);

  std::vector<GraspEnvelope> bad = threeEnvelopes ();
  bad[1].samples[3].pose.linear () *= 1.5f;
  EXPECT_FALSE (s.setEnvelopes (bad));
  EXPECT_NE (s.getLastError ().find ("member 3"), std::string::npos) << s.getLastError ();
  EXPECT_NE (s.getLastError ().find ("not rigid"), std::string::npos) << s.getLastError ();
  EXPECT_EQ (s.getEnvelopes ().size (), 3u);
  EXPECT_EQ (s.getCurrentEnvelope (), 2u);
}

TEST (EnvelopeSelection, DrawnMembersAreSpreadCappedAndHoldTheChosenSample)
{
  EnvelopeSelection s;
  ASSERT_TRUE (s.setEnvelopes ({lineEnvelope (0, 100)}));
  ASSERT_TRUE (s.setSample ({37, 0, 0}));
  const auto drawn = s.getDrawnMembers (10);
  ASSERT_EQ (drawn.size (), 11u) << "ten spread members and the chosen one";
  EXPECT_EQ (drawn.front (), 0u);
  EXPECT_EQ (drawn[9], 99u);
  EXPECT_EQ (drawn.back (), 37u);
  EXPECT_EQ (std::set<std::size_t> (drawn.begin (), drawn.end ()).size (), drawn.size ()) << "no duplicates";
  ASSERT_TRUE (s.setSample ({11, 0, 0})); // 11 = 1 · 99 / 9: already among the ten
  EXPECT_EQ (s.getDrawnMembers (10).size (), 10u);
  EXPECT_EQ (s.getDrawnMembers (100).size (), 100u);
  EXPECT_EQ (s.getDrawnMembers (1000).size (), 100u);
  EXPECT_TRUE (EnvelopeSelection ().getDrawnMembers (10).empty ());
}

// ------------------------------------------------------------------ plain geometry

TEST (ViewerGeometry, GlyphBoxesArePalmThenFingersInTheirColors)
{
  const GripperModel gripper = GripperModel::velvetFingers ();
  std::mt19937 rng (5);
  std::vector<pcl::GripperGlyph> glyphs;
  for (int g = 0; g < 4; ++g)
    glyphs.push_back (pcl::makeGripperGlyph (gripper, randomPose (rng), 0.3f));
  const vg::ColoredBoxes boxes = vg::makeGlyphBoxes (glyphs, vg::kMemberPalmColor, vg::kMemberFingerColor);
  ASSERT_EQ (boxes.boxes.size (), 12u);
  ASSERT_EQ (boxes.colors.size (), 12u);
  for (std::size_t g = 0; g < glyphs.size (); ++g)
  {
    EXPECT_TRUE (boxes.boxes[3 * g].center.isApprox (glyphs[g].palm.center));
    EXPECT_TRUE (boxes.boxes[3 * g + 1].axes.isApprox (glyphs[g].finger_plus.axes));
    EXPECT_TRUE (boxes.boxes[3 * g + 2].half_extents.isApprox (glyphs[g].finger_minus.half_extents));
    EXPECT_EQ (boxes.colors[3 * g], vg::kMemberPalmColor);
    EXPECT_EQ (boxes.colors[3 * g + 1], vg::kMemberFingerColor);
    EXPECT_EQ (boxes.colors[3 * g + 2], vg::kMemberFingerColor);
  }
}

TEST (ViewerGeometry, MemberGlyphIsTheGripperAtTheMemberPoseAndMiddleOpening)
{
  const GripperModel gripper = GripperModel::velvetFingers ();
  std::mt19937 rng (8);
  GraspEnvelopeMember m;
  m.pose = randomPose (rng);
  m.q_min = 0.1f;
  m.q_max = 0.5f;
  const pcl::GripperGlyph glyph = vg::makeMemberGlyph (gripper, m);
  EXPECT_FLOAT_EQ (glyph.opening, 0.3f);
  const pcl::OrientedBox palm = gripper.palmBox ().transformed (m.pose);
  EXPECT_LT ((glyph.palm.center - palm.center).norm (), 1e-6f);
  EXPECT_TRUE (glyph.finger_plus.axes.isApprox (gripper.fingerBox (+1, 0.3f).transformed (m.pose).axes));
}

TEST (ViewerGeometry, FootprintCubesTileTheGridInPartColors)
{
  const float q_open = 1.2f;
  std::vector<pcl::FootprintCell> cells (3);
  cells[0].part = pcl::FootprintCell::Part::PALM;
  cells[0].center = Eigen::Vector3f (0.1f, 0.2f, 0.3f);
  cells[1].part = pcl::FootprintCell::Part::FINGER;
  cells[1].openings.lo = 0.f;
  cells[1].openings.hi = 0.4f;
  cells[2].part = pcl::FootprintCell::Part::FINGER;
  cells[2].openings.lo = q_open;
  cells[2].openings.hi = q_open;
  const Eigen::Matrix3f axes
    = Eigen::AngleAxisf (0.4f, Eigen::Vector3f (1, 2, 3).normalized ()).toRotationMatrix ();
  const vg::ColoredBoxes cubes = vg::makeFootprintBoxes (cells, axes, 0.008f, q_open);
  ASSERT_EQ (cubes.boxes.size (), 3u);
  for (std::size_t i = 0; i < 3; ++i)
  {
    EXPECT_TRUE (cubes.boxes[i].center.isApprox (cells[i].center));
    EXPECT_TRUE (cubes.boxes[i].axes.isApprox (axes));
    EXPECT_TRUE (cubes.boxes[i].half_extents.isApprox (Eigen::Vector3f::Constant (0.004f)));
  }
  EXPECT_EQ (cubes.colors[0], vg::kFootprintPalmColor);
  EXPECT_EQ (cubes.colors[1], (vg::Rgb{30, 80, 200})) << "reached nearly closed: dark blue";
  EXPECT_EQ (cubes.colors[2], (vg::Rgb{170, 220, 250})) << "reached only wide open: light blue";
  // Lighter the later the fingers reach the cell; clamped outside [0, q_open].
  const vg::Rgb mid = vg::fingerFootprintColor (0.5f * q_open, q_open);
  EXPECT_GT (mid[0], cubes.colors[1][0]);
  EXPECT_LT (mid[0], cubes.colors[2][0]);
  EXPECT_EQ (vg::fingerFootprintColor (-1.f, q_open), cubes.colors[1]);
  EXPECT_EQ (vg::fingerFootprintColor (5.f, q_open), cubes.colors[2]);
}

TEST (ViewerGeometry, CylinderOutlineIsTheAxisAndBothShells)
{
  GraspEnvelopePrimitive primitive = GraspEnvelopePrimitive::cylinder ();
  std::mt19937 rng (3);
  const Eigen::Isometry3f pose = randomPose (rng);
  primitive.setPose (pose);
  const auto& d = primitive.getAxis (0);
  const auto& h = primitive.getAxis (2);
  const vg::ColoredPolylines lines = vg::makePrimitiveOutline (primitive);
  // Axis, rings at (d_min, d_max) × (h_min, h_max), eight lines along the outer shell.
  ASSERT_EQ (lines.polylines.size (), 13u);
  ASSERT_EQ (lines.colors.size (), 13u);
  EXPECT_EQ (lines.colors[0], vg::kAxisColor);
  const Eigen::Isometry3f to_primitive = pose.inverse ();
  for (const auto& p : lines.polylines[0])
    EXPECT_LT ((to_primitive * p).head<2> ().norm (), 1e-5f) << "the axis is the primitive's z";
  std::multiset<std::pair<int, int>> rings; // (radius mm, height mm)
  for (std::size_t l = 1; l < 5; ++l)
  {
    EXPECT_EQ (lines.colors[l], vg::kPrimitiveColor);
    const Eigen::Vector3f first = to_primitive * lines.polylines[l].front ();
    const float r = first.head<2> ().norm (), z = first.z ();
    for (const auto& p : lines.polylines[l])
    {
      const Eigen::Vector3f q = to_primitive * p;
      EXPECT_NEAR (q.head<2> ().norm (), r, 1e-5f);
      EXPECT_NEAR (q.z (), z, 1e-5f);
    }
    rings.insert ({static_cast<int> (std::lround (1000 * r)), static_cast<int> (std::lround (1000 * z))});
  }
  for (const float r : {d.min, d.max})
    for (const float z : {h.min, h.max})
      EXPECT_EQ (
        rings.count ({static_cast<int> (std::lround (1000 * r)), static_cast<int> (std::lround (1000 * z))}),
        1u)
        << "ring r " << r << " h " << z;
  for (std::size_t l = 5; l < 13; ++l)
  {
    ASSERT_EQ (lines.polylines[l].size (), 2u);
    const Eigen::Vector3f a = to_primitive * lines.polylines[l][0], b = to_primitive * lines.polylines[l][1];
    EXPECT_NEAR (a.head<2> ().norm (), d.max, 1e-5f);
    EXPECT_NEAR (a.z (), h.min, 1e-5f);
    EXPECT_NEAR (b.z (), h.max, 1e-5f);
  }
}

TEST (ViewerGeometry, SphereOutlineLiesOnBothShells)
{
  GraspEnvelopePrimitive primitive = GraspEnvelopePrimitive::sphere ();
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity ();
  pose.translation () = Eigen::Vector3f (0.4f, -0.1f, 0.9f);
  primitive.setPose (pose);
  const auto& r = primitive.getAxis (0);
  const auto& theta = primitive.getAxis (2);
  const vg::ColoredPolylines lines = vg::makePrimitiveOutline (primitive);
  // Axis, then per shell five parallels and eight meridians.
  ASSERT_EQ (lines.polylines.size (), 1u + 2u * (5u + 8u));
  for (std::size_t l = 1; l < lines.polylines.size (); ++l)
  {
    const float shell = l <= 13 ? r.min : r.max;
    for (const auto& p : lines.polylines[l])
    {
      const Eigen::Vector3f q = p - pose.translation ();
      EXPECT_NEAR (q.norm (), shell, 1e-5f) << "polyline " << l;
      const float inclination = std::acos (std::min (1.f, std::max (-1.f, q.z () / q.norm ())));
      EXPECT_GE (inclination, theta.min - 1e-4f);
      EXPECT_LE (inclination, theta.max + 1e-4f);
    }
  }
}

TEST (ViewerGeometry, MeshColorsComeFromTheInstancePalette)
{
  pcl::PointCloud<pcl::PointXYZL> v;
  for (std::uint32_t label : {0u, 1u, 2u, 7u})
  {
    pcl::PointXYZL p;
    p.x = static_cast<float> (label);
    p.y = 1.f;
    p.z = 0.f;
    p.label = label;
    v.push_back (p);
  }
  pcl::PolygonMesh mesh;
  pcl::toPCLPointCloud2 (v, mesh.cloud);
  pcl::Vertices tri;
  tri.vertices = {0, 1, 2};
  mesh.polygons = {tri};
  const vg::MeshGeometry g = vg::makeMeshGeometry (mesh);
  ASSERT_EQ (g.colors.size (), 4u);
  for (std::size_t i = 0; i < 4; ++i)
    EXPECT_EQ (g.colors[i], pcl::instanceColor (v[i].label)) << "label " << v[i].label;
  // The palette's rule: the background (label 0) is grey, instances are not.
  EXPECT_TRUE (g.colors[0][0] == g.colors[0][1] && g.colors[0][1] == g.colors[0][2]);
  EXPECT_FALSE (g.colors[1][0] == g.colors[1][1] && g.colors[1][1] == g.colors[1][2]);
  EXPECT_EQ (g.polygons.size (), 1u);
  EXPECT_EQ (g.dropped, 0u);
}

TEST (ViewerGeometry, MeshWithoutLabelsKeepsItsColorsOrIsGrey)
{
  pcl::PointCloud<pcl::PointXYZRGB> colored;
  pcl::PointXYZRGB p;
  p.x = p.y = p.z = 0.f;
  p.r = 10;
  p.g = 20;
  p.b = 30;
  colored.push_back (p);
  pcl::PolygonMesh mesh;
  pcl::toPCLPointCloud2 (colored, mesh.cloud);
  vg::MeshGeometry g = vg::makeMeshGeometry (mesh);
  ASSERT_EQ (g.colors.size (), 1u);
  EXPECT_EQ (g.colors[0], (vg::Rgb{10, 20, 30}));

  pcl::PointCloud<pcl::PointXYZ> plain;
  plain.push_back ({0.f, 0.f, 0.f});
  pcl::toPCLPointCloud2 (plain, mesh.cloud);
  g = vg::makeMeshGeometry (mesh);
  ASSERT_EQ (g.colors.size (), 1u);
  EXPECT_EQ (g.colors[0], pcl::instanceColor (0));
}

TEST (ViewerGeometry, BadMeshPolygonsAreDroppedAndNonFiniteVerticesMoved)
{
  pcl::PointCloud<pcl::PointXYZ> v;
  v.push_back ({0.f, 0.f, 0.f});
  v.push_back ({1.f, 0.f, 0.f});
  v.push_back ({0.f, 1.f, 0.f});
  v.push_back ({NAN, 0.f, INFINITY});
  pcl::PolygonMesh mesh;
  pcl::toPCLPointCloud2 (v, mesh.cloud);
  pcl::Vertices good, quad, out_of_range, negative, nan_vertex, degenerate;
  good.vertices = {0, 1, 2};
  quad.vertices = {0, 1, 2, 0};
  out_of_range.vertices = {0, 1, 4};
  negative.vertices = {0, 1, -1};
  nan_vertex.vertices = {0, 3, 1};
  degenerate.vertices = {0, 1};
  mesh.polygons = {good, out_of_range, quad, negative, nan_vertex, degenerate};
  const vg::MeshGeometry g = vg::makeMeshGeometry (mesh);
  EXPECT_EQ (g.dropped, 4u);
  ASSERT_EQ (g.polygons.size (), 2u);
  EXPECT_EQ (g.polygons[0], (std::vector<std::uint32_t>{0, 1, 2}));
  EXPECT_EQ (g.polygons[1].size (), 4u);
  ASSERT_EQ (g.vertices.size (), 4u);
  for (const auto& x : g.vertices)
    EXPECT_TRUE (x.allFinite ());
  EXPECT_TRUE (g.vertices[3].isApprox (g.vertices[0])) << "moved onto the first finite vertex";
}

TEST (ViewerGeometry, CloudPointsAreFiniteAndColoredByLabel)
{
  pcl::PointCloud<pcl::PointXYZL> c;
  c.push_back ({});
  c.back ().x = 1.f;
  c.back ().label = 3;
  c.push_back ({});
  c.back ().x = NAN;
  c.back ().label = 4;
  c.push_back ({});
  c.back ().y = 2.f;
  c.back ().label = 0;
  pcl::PCLPointCloud2 blob;
  pcl::toPCLPointCloud2 (c, blob);
  const vg::ColoredPoints points = vg::makeCloudPoints (blob);
  ASSERT_EQ (points.points.size (), 2u);
  EXPECT_FLOAT_EQ (points.points[0].x (), 1.f);
  EXPECT_FLOAT_EQ (points.points[1].y (), 2.f);
  EXPECT_EQ (points.colors[0], pcl::instanceColor (3));
  EXPECT_EQ (points.colors[1], pcl::instanceColor (0));

  pcl::PointCloud<pcl::PointXYZ> plain;
  plain.push_back ({0.f, 0.f, 1.f});
  pcl::toPCLPointCloud2 (plain, blob);
  const vg::ColoredPoints grey = vg::makeCloudPoints (blob);
  ASSERT_EQ (grey.colors.size (), 1u);
  EXPECT_EQ (grey.colors[0], vg::kCloudColor);
  EXPECT_TRUE (vg::makeCloudPoints (pcl::PCLPointCloud2 ()).points.empty ());
}

TEST (ViewerGeometry, EmptyGeometryIsRecognised)
{
  EXPECT_TRUE (vg::isEmpty (vg::ColoredBoxes ()));
  EXPECT_TRUE (vg::isEmpty (vg::ColoredPolylines ()));
  EXPECT_TRUE (vg::isEmpty (vg::ColoredPoints ()));
  vg::MeshGeometry vertices_only;
  vertices_only.vertices.push_back (Eigen::Vector3f::Zero ());
  EXPECT_TRUE (vg::isEmpty (vertices_only));
  vg::ColoredPolylines one_point;
  one_point.add ({Eigen::Vector3f::Zero ()}, vg::kAxisColor);
  EXPECT_TRUE (vg::isEmpty (one_point)) << "a polyline needs two points";
  vg::ColoredBoxes box;
  box.add (pcl::OrientedBox (), vg::kSamplePalmColor);
  EXPECT_FALSE (vg::isEmpty (box));
}

TEST (ViewerGeometry, CameraLooksAtTheBoundsFromTheApproachSideRaised)
{
  EXPECT_TRUE (
    vg::frameCamera (Eigen::AlignedBox3f (), Eigen::Vector3f::UnitZ (), Eigen::Vector3f::UnitX ()).frame_all);
  const Eigen::AlignedBox3f bounds (Eigen::Vector3f (-0.1f, -0.2f, 0.f), Eigen::Vector3f (0.3f, 0.2f, 0.4f));
  const Eigen::Vector3f up = Eigen::Vector3f::UnitZ ();
  // Postures approach along +x (towards the object): the camera sits on the −x side before the
  // 70° turn about up.
  const vg::CameraView view = vg::frameCamera (bounds, up, Eigen::Vector3f (5.f, 0.f, -2.f));
  ASSERT_FALSE (view.frame_all);
  EXPECT_TRUE (view.center.isApprox (bounds.center ()));
  EXPECT_TRUE (view.up.isApprox (up));
  const Eigen::Vector3f d = view.eye - view.center;
  const float radius = 0.5f * bounds.diagonal ().norm ();
  EXPECT_NEAR (d.norm (), 1.1f * radius / std::sin (static_cast<float> (M_PI) / 12.f), 1e-4f);
  EXPECT_NEAR (d.normalized ().dot (up), 0.8f / std::sqrt (1.64f), 1e-5f) << "raised: side + 0.8 up";
  const Eigen::Vector3f side = (d - d.dot (up) * up).normalized ();
  const Eigen::Vector3f expected
    = Eigen::AngleAxisf (static_cast<float> (70.0 * M_PI / 180.0), up) * Eigen::Vector3f (-1.f, 0.f, 0.f);
  EXPECT_LT ((side - expected).norm (), 1e-5f);
  // Without a horizontal approach any side will do, but the camera still stands off the bounds.
  const vg::CameraView straight = vg::frameCamera (bounds, up, Eigen::Vector3f (0.f, 0.f, 3.f));
  EXPECT_GT ((straight.eye - straight.center).norm (), radius);
  EXPECT_TRUE (straight.eye.allFinite ());
}

TEST (ViewerGeometry, CaptionNamesEnvelopeAndSample)
{
  EnvelopeSelection s;
  EXPECT_EQ (vg::makeCaption (s), "no envelopes");
  ASSERT_TRUE (s.setEnvelopes (threeEnvelopes ()));
  ASSERT_TRUE (s.setCurrentEnvelopeByRank (1));
  const std::string caption = vg::makeCaption (s);
  EXPECT_NE (caption.find ("envelope 2/3 (rank 1)"), std::string::npos) << caption;
  EXPECT_NE (caption.find ("5 members"), std::string::npos) << caption;
  EXPECT_NE (caption.find ("sample (2, 1, 0)"), std::string::npos) << caption;
  EXPECT_NE (caption.find ("q in [0.20, 0.22] rad"), std::string::npos) << caption;
}

// ------------------------------------------------------- the viewer without display

TEST (GraspEnvelopeVisualizerLayers, LayersFollowTheInputsAndTheSelection)
{
  pcl::GraspEnvelopeVisualizer vis;
  for (const auto& layer : vis.getSceneLayers ())
    EXPECT_TRUE (vg::isEmpty (layer.geometry)) << layer.name;
  for (const auto& layer : vis.getSelectionLayers ())
    EXPECT_TRUE (vg::isEmpty (layer.geometry)) << layer.name;
  EXPECT_TRUE (vis.getCameraView ().frame_all);

  std::vector<GraspEnvelope> envelopes = threeEnvelopes ();
  GraspEnvelopePrimitive primitive = GraspEnvelopePrimitive::cylinder ();
  for (auto& e : envelopes)
    e.primitive = primitive;
  vis.setGripper (GripperModel::velvetFingers ());
  vis.setMapResolution (0.01f);
  vis.setMaxGlyphs (4);
  ASSERT_TRUE (vis.setEnvelopes (envelopes));

  const auto scene = vis.getSceneLayers ();
  ASSERT_EQ (scene.size (), 3u);
  EXPECT_EQ (scene[0].name, "mesh");
  EXPECT_EQ (scene[1].name, "cloud");
  EXPECT_EQ (scene[2].name, "primitive");
  EXPECT_TRUE (vg::isEmpty (scene[0].geometry));
  EXPECT_EQ (std::get<vg::ColoredPolylines> (scene[2].geometry).polylines.size (), 13u);

  const auto selection = vis.getSelectionLayers ();
  ASSERT_EQ (selection.size (), 3u);
  EXPECT_EQ (selection[0].name, "members");
  EXPECT_EQ (selection[0].appearance.representation, vg::Appearance::Representation::WIREFRAME);
  EXPECT_EQ (std::get<vg::ColoredBoxes> (selection[0].geometry).boxes.size (),
             3 * vis.getMemberGlyphs ().size ());
  EXPECT_EQ (vis.getMemberGlyphs ().size (), 5u) << "four spread members and the centre one";
  EXPECT_EQ (selection[1].name, "sample");
  const auto& sample = std::get<vg::ColoredBoxes> (selection[1].geometry);
  ASSERT_EQ (sample.boxes.size (), 3u);
  EXPECT_EQ (sample.colors[0], vg::kSamplePalmColor);
  EXPECT_EQ (selection[2].name, "footprint");
  const auto& footprint = std::get<vg::ColoredBoxes> (selection[2].geometry);
  EXPECT_EQ (footprint.boxes.size (), vis.getSampleFootprint ().size ());
  EXPECT_FALSE (footprint.boxes.empty ());
  EXPECT_FALSE (vis.getCameraView ().frame_all);
  EXPECT_EQ (vis.getCaption (), vg::makeCaption (vis.getSelection ()));
}
