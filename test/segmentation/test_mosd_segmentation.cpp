// Segmentation and primitive fitting on the 17 labelled real tabletop scenes of mOSD, scored
// against their ground-truth labels (label / 10 = object id, 1–9 the table).
#include <pcl_grasp_envelope/segmentation/target_primitive_fitting.h>
#include <pcl_grasp_envelope/segmentation/unlabelled_instance_segmentation.h>

#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <unordered_set>
#include <vector>

#include "support/instance_matching.h"
#include "support/test_data_path.h"

namespace
{

const char* const kScenes[]
  = {"learn0",  "learn8",  "learn16", "learn17", "learn21", "learn24", "learn25", "learn29", "learn32",
     "learn33", "learn38", "learn44", "test44",  "test49",  "test54",  "test60",  "test64"};

using Cloud = pcl::PointCloud<pcl::PointXYZRGBL>;

/** The table plane from the ground-truth table points (labels 1–9): least squares through
 * their centroid (smallest eigenvector of the scatter), normal towards the camera. */
Eigen::Vector4f
tablePlane (const Cloud& cloud)
{
  Eigen::Vector3d sum = Eigen::Vector3d::Zero ();
  std::vector<Eigen::Vector3d> points;
  for (const auto& p : cloud)
    if (std::isfinite (p.z) && p.label >= 1 && p.label <= 9)
      points.push_back (p.getVector3fMap ().cast<double> ());
  for (const auto& p : points)
    sum += p;
  const Eigen::Vector3d mean = sum / static_cast<double> (points.size ());
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero ();
  for (const auto& p : points)
    scatter += (p - mean) * (p - mean).transpose ();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver (scatter);
  Eigen::Vector3d n = solver.eigenvectors ().col (0);
  double d = -n.dot (mean);
  if (d < 0.0) // the camera (origin) is on the positive side
    n = -n, d = -d;
  return Eigen::Vector4f (n.x (), n.y (), n.z (), d);
}

/** A ground-truth cylinder standing on the table: axis along the table normal, circle by an
 * algebraic (Kåsa) least-squares fit to the object's points below 80 % of its height (the
 * mantle; the top cap would pull the circle in), bottom on the table, top at the highest
 * point. \return false when the points are not a cylinder: an RMS radial residual of 4 mm or
 * more (the boxes of the set measure 4.3–11 mm, its cans, mugs and bowls 1.0–3.6 mm). */
struct TrueCylinder
{
  Eigen::Vector3f center;
  float radius = 0.f, height = 0.f, rms = 0.f;
};

bool
trueCylinder (const Cloud& cloud, const std::vector<int>& indices, const Eigen::Vector4f& table,
              TrueCylinder& out)
{
  const Eigen::Vector3f n = table.head<3> ();
  Eigen::Vector3f u = n.unitOrthogonal (), v = n.cross (u);
  float top = 0.f;
  for (const int i : indices)
    top = std::max (top, n.dot (cloud[i].getVector3fMap ()) + table[3]);
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero ();
  Eigen::Vector3d b = Eigen::Vector3d::Zero ();
  std::vector<Eigen::Vector2d> mantle;
  for (const int i : indices)
  {
    const Eigen::Vector3f p = cloud[i].getVector3fMap ();
    if (n.dot (p) + table[3] > 0.8f * top)
      continue;
    const Eigen::Vector2d q (u.dot (p), v.dot (p));
    mantle.push_back (q);
    const Eigen::Vector3d row (q.x (), q.y (), 1.0);
    A += row * row.transpose ();
    b += row * q.squaredNorm ();
  }
  if (mantle.size () < 50)
    return false;
  const Eigen::Vector3d x = A.ldlt ().solve (b); // x² + y² = 2a x + 2b y + c
  const Eigen::Vector2d c (0.5 * x[0], 0.5 * x[1]);
  const double r = std::sqrt (x[2] + c.squaredNorm ());
  double sq = 0.0;
  for (const auto& q : mantle)
    sq += std::pow ((q - c).norm () - r, 2);
  out.rms = static_cast<float> (std::sqrt (sq / mantle.size ()));
  out.radius = static_cast<float> (r);
  out.height = top;
  // Centre: on the circle's axis, half way between the table and the top.
  const Eigen::Vector3f on_table = -table[3] * n; // a point of the table plane
  const Eigen::Vector3f axis_point = on_table + (static_cast<float> (c.x ()) - u.dot (on_table)) * u
                                     + (static_cast<float> (c.y ()) - v.dot (on_table)) * v;
  out.center = axis_point + 0.5f * top * n;
  return r > 0.01 && r < 0.15 && out.rms < 0.004f;
}

struct SceneScore
{
  std::size_t objects = 0, segments = 0, matched = 0;
};

} // namespace

TEST (MosdSegmentation, FindsTheLabelledObjectsAndFitsTheCylinders)
{
  PCL_GE_REQUIRE_DATA ("mosd_tabletop/learn0.pcd");
  SceneScore total;
  std::size_t cylinders = 0;
  double centre_error_sum = 0.0, radius_error_sum = 0.0, height_error_sum = 0.0;
  double centre_error_max = 0.0, radius_error_max = 0.0;
  std::string report;
  for (const char* name : kScenes)
  {
    Cloud::Ptr cloud (new Cloud);
    ASSERT_EQ (
      pcl::io::loadPCDFile (pcl_ge_test::dataPath (std::string ("mosd_tabletop/") + name + ".pcd"), *cloud),
      0);
    pcl::UnlabelledInstanceSegmentation<pcl::PointXYZRGBL> segmentation;
    segmentation.setInputCloud (cloud);
    segmentation.setClusterSizeLimits (300, 1000000);
    pcl::InstanceSegmentation result;
    ASSERT_TRUE (segmentation.segment (result)) << segmentation.getLastError ();
    ASSERT_FALSE (result.planes.empty ()) << name << ": no table found";

    std::vector<std::vector<int>> segments;
    for (const auto& c : result.clusters)
      segments.push_back (c.indices);
    const auto truth = pcl_ge_test::mosdObjects (*cloud, 500);
    std::string scene_report;
    const std::size_t matched = pcl_ge_test::matchByIoU (truth, segments, 0.5, &scene_report);
    total.objects += truth.size ();
    total.segments += segments.size ();
    total.matched += matched;
    report += std::string (name) + ": " + std::to_string (matched) + "/" + std::to_string (truth.size ())
              + " objects, " + std::to_string (segments.size ()) + " segments\n";

    // Cylinders: the primitive fitted to the segment that overlaps the object most, against
    // the cylinder of its ground-truth points (up = the found table's normal, as a program
    // without poses would use).
    const Eigen::Vector4f table = tablePlane (*cloud);
    for (const auto& [id, points] : truth)
    {
      TrueCylinder gt;
      if (!trueCylinder (*cloud, points, table, gt))
        continue;
      const std::unordered_set<int> object (points.begin (), points.end ());
      std::size_t best = segments.size (), best_common = 0;
      for (std::size_t s = 0; s < segments.size (); ++s)
      {
        std::size_t common = 0;
        for (const int i : segments[s])
          common += object.count (i);
        if (common > best_common)
          best = s, best_common = common;
      }
      ++cylinders;
      float centre_error = 1.f, radius_error = 1.f, height_error = 1.f;
      if (best < segments.size ())
      {
        pcl::TargetPrimitiveFitting<pcl::PointXYZRGBL> fitting;
        fitting.setInputCloud (cloud);
        fitting.setIndices (std::make_shared<pcl::Indices> (segments[best].begin (), segments[best].end ()));
        fitting.setUpVector (result.planes.front ().head<3> ());
        fitting.setSupportPlane (result.planes.front ());
        fitting.setShape (pcl::TargetPrimitiveFitting<pcl::PointXYZRGBL>::ShapeChoice::CYLINDER);
        pcl::TargetPrimitive primitive;
        if (fitting.compute (primitive))
        {
          centre_error = (primitive.center () - gt.center).norm ();
          radius_error = std::abs (primitive.radius - gt.radius);
          height_error = std::abs (primitive.height - gt.height);
        }
        else
          report += std::string ("  fit failed: ") + fitting.getLastError () + "\n";
      }
      centre_error_sum += centre_error;
      radius_error_sum += radius_error;
      height_error_sum += height_error;
      centre_error_max = std::max<double> (centre_error_max, centre_error);
      radius_error_max = std::max<double> (radius_error_max, radius_error);
      char line[200];
      std::snprintf (
        line, sizeof line,
        "  %s object %u: true r %.3f h %.3f rms %.4f; errors centre %.4f radius %.4f height %.4f\n", name, id,
        gt.radius, gt.height, gt.rms, centre_error, radius_error, height_error);
      report += line;
    }
  }
  const double recall = static_cast<double> (total.matched) / total.objects;
  const double precision = static_cast<double> (total.matched) / total.segments;
  char summary[300];
  std::snprintf (summary, sizeof summary,
                 "recall %zu/%zu = %.3f, precision %zu/%zu = %.3f; %zu cylinders: mean errors centre %.4f "
                 "radius %.4f height %.4f, max centre %.4f radius %.4f\n",
                 total.matched, total.objects, recall, total.matched, total.segments, precision, cylinders,
                 centre_error_sum / cylinders, radius_error_sum / cylinders, height_error_sum / cylinders,
                 centre_error_max, radius_error_max);
  std::printf ("%s%s", report.c_str (), summary);
  // Bounds from the measurement (recall 80/82, precision 80/94 at IoU >= 0.5; 24 cylinders,
  // mean errors centre 19.6 mm, radius 9.8 mm) with a margin of two objects, three segments
  // and about 30 %. Support removal plus Euclidean clustering measured recall 44/82,
  // precision 44/56 (touching objects merge).
  EXPECT_GE (recall, 0.95) << report << summary;
  EXPECT_GE (precision, 0.82) << report << summary;
  ASSERT_GE (cylinders, 20u) << report;
  EXPECT_LT (centre_error_sum / cylinders, 0.025) << report << summary;
  EXPECT_LT (radius_error_sum / cylinders, 0.013) << report << summary;
}
