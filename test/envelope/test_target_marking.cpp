// TargetMarkingOccupancySource: which cells become the target, checked against the geometry
// of a standing cylinder placed by hand (expected labels from where each point lies).
#include <pcl_grasp_envelope/envelope/point_cloud_occupancy_source.h>

#include <pcl/point_types.h>

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

namespace
{

constexpr float kRes = 0.01f;

// A can (r 2.8 cm, fitted as r 3 cm, h 10 cm, centre 5 cm above the table z = 0), a point on
// the table under it, and a box 4.5 cm beside it.
struct Scene
{
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud{new pcl::PointCloud<pcl::PointXYZ>};
  std::vector<Eigen::Vector3f> segment;            // the can's points a segmentation found (one side only)
  Eigen::Vector3f rim_inside{0.015f, 0.f, 0.098f}; // on the can, missed by the segment
  Eigen::Vector3f table{0.f, 0.f, 0.002f};         // under the can
  Eigen::Vector3f neighbour{0.075f, 0.f, 0.05f};   // the box's face, 4.5 cm from the mantle
};

Scene
makeScene ()
{
  Scene s;
  for (int a = 0; a < 64; ++a)
    for (int k = 0; k <= 20; ++k)
    {
      const float t = 2.f * static_cast<float> (M_PI) * a / 64.f;
      const Eigen::Vector3f p (0.028f * std::cos (t), 0.028f * std::sin (t), 0.005f * k + 0.001f);
      s.cloud->push_back (pcl::PointXYZ (p.x (), p.y (), p.z ()));
      if (std::cos (t) < 0.f) // the segment saw the -x half
        s.segment.push_back (p);
    }
  for (const auto& p : {s.rim_inside, s.table, s.neighbour})
    s.cloud->push_back (pcl::PointXYZ (p.x (), p.y (), p.z ()));
  return s;
}

} // namespace

TEST (TargetMarking, CellsInsideTheFittedSolidBecomeTargetButNotTheSupport)
{
  const Scene s = makeScene ();
  auto base = std::make_shared<pcl::PointCloudOccupancySource<pcl::PointXYZ>> ();
  base->setInputCloud (s.cloud);
  pcl::TargetMarkingOccupancySource marking (base);
  marking.setTargetPoints (s.segment);
  // Without the solid only the segment's cells are the target.
  EXPECT_EQ (marking.labelAt (s.rim_inside, kRes), pcl::CellLabel::OTHER_OBJECT);
  EXPECT_EQ (marking.labelAt (Eigen::Vector3f (0.028f, 0.001f, 0.055f), kRes), pcl::CellLabel::OTHER_OBJECT);
  EXPECT_EQ (marking.labelAt (s.segment.front (), kRes), pcl::CellLabel::TARGET);

  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity ();
  pose.translation () = Eigen::Vector3f (0.f, 0.f, 0.05f);
  marking.setTargetSolid (pcl::PrimitiveShape::CYLINDER, pose, 0.03f, 0.1f, 0.5f * kRes,
                          Eigen::Vector3f::UnitZ (), kRes);
  // The unseen +x half and the rim: inside the solid, the target's own.
  EXPECT_EQ (marking.labelAt (Eigen::Vector3f (0.028f, 0.001f, 0.055f), kRes), pcl::CellLabel::TARGET);
  EXPECT_EQ (marking.labelAt (s.rim_inside, kRes), pcl::CellLabel::TARGET);
  // The table under it (within one cell of the solid's bottom) and the neighbour stay obstacles.
  EXPECT_EQ (marking.labelAt (s.table, kRes), pcl::CellLabel::OTHER_OBJECT);
  EXPECT_EQ (marking.labelAt (s.neighbour, kRes), pcl::CellLabel::OTHER_OBJECT);
  // getCells agrees with labelAt for every occupied cell.
  std::vector<pcl::OccupancyCell> cells;
  ASSERT_TRUE (marking.getCells (
    Eigen::AlignedBox3f (Eigen::Vector3f (-0.1f, -0.1f, -0.05f), Eigen::Vector3f (0.1f, 0.1f, 0.15f)), kRes,
    false, cells));
  std::size_t target = 0;
  for (const auto& c : cells)
  {
    const Eigen::Vector3f centre = (c.index.cast<float> ().array () + 0.5f) * kRes;
    EXPECT_EQ (c.label, marking.labelAt (centre, kRes));
    target += c.label == pcl::CellLabel::TARGET;
    // Geometry: a cell that the solid made the target has its centre within the solid grown
    // by half a cell, above the table's cell row.
    bool in_segment = false;
    for (const auto& p : s.segment)
      in_segment = in_segment || ((p / kRes).array ().floor ().cast<int> () == c.index.array ()).all ();
    if (c.label == pcl::CellLabel::TARGET && !in_segment)
    {
      EXPECT_LE (centre.head<2> ().norm (), 0.03f + 0.5f * kRes + 1e-5f);
      EXPECT_GE (centre.z (), kRes - 1e-5f);
    }
  }
  EXPECT_GT (target, 0u);
}

TEST (TargetMarking, AnInvalidSolidMarksNothing)
{
  const Scene s = makeScene ();
  auto base = std::make_shared<pcl::PointCloudOccupancySource<pcl::PointXYZ>> ();
  base->setInputCloud (s.cloud);
  pcl::TargetMarkingOccupancySource marking (base);
  marking.setTargetSolid (pcl::PrimitiveShape::CYLINDER, Eigen::Isometry3f::Identity (), NAN, 0.1f, 0.005f,
                          Eigen::Vector3f::UnitZ (), kRes);
  EXPECT_EQ (marking.labelAt (s.rim_inside, kRes), pcl::CellLabel::OTHER_OBJECT);
  marking.setTargetSolid (pcl::PrimitiveShape::SPHERE, Eigen::Isometry3f::Identity (), 0.05f, 0.f, 0.005f,
                          Eigen::Vector3f::Zero (), kRes);
  EXPECT_EQ (marking.labelAt (s.rim_inside, kRes), pcl::CellLabel::OTHER_OBJECT);
}

// The target's shadow from the fused views: a camera 0.5 m in front (+x) of the can sees its
// +x half (the segment below); a plate of another object stands at x = 0.2 m beside the line
// of sight. Expected answers from the lines of sight, worked out by hand.
TEST (TargetMarking, ShadowFromObservingViews)
{
  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>> ();
  std::vector<Eigen::Vector3f> segment;
  for (int a = 0; a < 64; ++a)
    for (int k = 0; k <= 20; ++k)
    {
      const float t = 2.f * static_cast<float> (M_PI) * a / 64.f;
      if (std::cos (t) <= 0.f)
        continue; // the camera saw only the +x half
      const Eigen::Vector3f p (0.028f * std::cos (t), 0.028f * std::sin (t), 0.005f * k + 0.001f);
      cloud->push_back (pcl::PointXYZ (p.x (), p.y (), p.z ()));
      segment.push_back (p);
    }
  for (int j = 0; j <= 16; ++j) // the plate: x = 0.2, y 0.08-0.16, z 0-0.1
    for (int k = 0; k <= 20; ++k)
      cloud->push_back (pcl::PointXYZ (0.2f, 0.08f + 0.005f * j, 0.005f * k + 0.001f));
  auto base = std::make_shared<pcl::PointCloudOccupancySource<pcl::PointXYZ>> ();
  base->setInputCloud (cloud);
  pcl::TargetMarkingOccupancySource marking (base);
  marking.setTargetPoints (segment);
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity ();
  pose.translation () = Eigen::Vector3f (0.f, 0.f, 0.05f);
  marking.setTargetSolid (pcl::PrimitiveShape::CYLINDER, pose, 0.03f, 0.1f, 0.5f * kRes,
                          Eigen::Vector3f::UnitZ (), kRes);
  auto cell = [] (float x, float y, float z)
  {
    return Eigen::Vector3i (int (std::floor (x / kRes)), int (std::floor (y / kRes)),
                            int (std::floor (z / kRes)));
  };
  const std::vector<Eigen::Vector3i> cells = {
    cell (0.0f, 0.0f, 0.055f),   // inside the can: its line of sight leaves through the seen mantle
    cell (-0.05f, 0.0f, 0.055f), // behind the can, outside it: the can hides it too
    cell (0.1f, 0.14f, 0.055f),  // its line of sight meets the plate first (at y ≈ 0.105)
    cell (0.6f, 0.0f, 0.055f),   // behind the camera: no view could have seen it
    cell (0.2f, -0.1f, 0.055f),  // in plain view: the line meets nothing occupied
  };
  std::vector<std::uint8_t> shadow;
  // Without views: the base source's answer (a cloud without viewpoint knows no shadow).
  marking.getTargetShadow (cells, kRes, shadow);
  ASSERT_EQ (shadow.size (), cells.size ());
  for (const auto s : shadow)
    EXPECT_EQ (s, 0);
  // Camera at (0.5, 0, 0.05) looking along −x (optical x = map y, optical y = −z).
  pcl::TargetMarkingOccupancySource::ObservingView front;
  front.camera_to_map.linear () << 0, 0, -1, 1, 0, 0, 0, -1, 0;
  front.camera_to_map.translation () = Eigen::Vector3f (0.5f, 0.f, 0.05f);
  front.intrinsics = pcl::CameraIntrinsics (140.f, 140.f, 79.5f, 59.5f, 160, 120);
  marking.setObservingViews ({front});
  marking.getTargetShadow (cells, kRes, shadow);
  ASSERT_EQ (shadow.size (), cells.size ());
  EXPECT_EQ (shadow[0], 1);
  EXPECT_EQ (shadow[1], 1);
  EXPECT_EQ (shadow[2], 0);
  EXPECT_EQ (shadow[3], 0);
  EXPECT_EQ (shadow[4], 0);
  // A second camera behind the can (at x = −0.5, looking along +x) would have seen the cells
  // behind it through the free back: every view that could see a cell must see the target in
  // front of it.
  pcl::TargetMarkingOccupancySource::ObservingView back = front;
  back.camera_to_map.linear () << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  back.camera_to_map.translation () = Eigen::Vector3f (-0.5f, 0.f, 0.05f);
  marking.setObservingViews ({front, back});
  marking.getTargetShadow (cells, kRes, shadow);
  EXPECT_EQ (shadow[0], 0);
  EXPECT_EQ (shadow[1], 0);
  // Invalid views are ignored: only the front one is kept.
  pcl::TargetMarkingOccupancySource::ObservingView broken = back;
  broken.intrinsics = pcl::CameraIntrinsics ();
  marking.setObservingViews ({front, broken});
  marking.getTargetShadow (cells, kRes, shadow);
  EXPECT_EQ (shadow[0], 1);
}
