#include <pcl_grasp_envelope/segmentation/unlabelled_instance_segmentation.h>

#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <gtest/gtest.h>

#include <limits>
#include <random>

#include "support/instance_matching.h"
#include "support/test_data_path.h"

namespace
{

/** A 1 m × 1 m table at z = 0 and three boxes on it, 3 mm grid, 1 mm noise. Labels: 1 the
 * table, 2.. the boxes. Every side of the boxes is there, as in a fused map: \a normals
 * (when not null) receives their outward normals, which the convexity test needs. */
pcl::PointCloud<pcl::PointXYZL>::Ptr
tableWithBoxes (unsigned seed, pcl::PointCloud<pcl::Normal>* normals = nullptr)
{
  std::mt19937 rng (seed);
  std::normal_distribution<float> noise (0.f, 0.001f);
  pcl::PointCloud<pcl::PointXYZL>::Ptr cloud (new pcl::PointCloud<pcl::PointXYZL>);
  auto add
    = [&] (float x, float y, float z, std::uint32_t label, float nx = 0.f, float ny = 0.f, float nz = 1.f)
  {
    if (normals)
      normals->push_back (pcl::Normal (nx, ny, nz));
    pcl::PointXYZL p;
    p.x = x + noise (rng);
    p.y = y + noise (rng);
    p.z = z + noise (rng);
    p.label = label;
    cloud->push_back (p);
  };
  for (float x = -0.5f; x < 0.5f; x += 0.003f)
    for (float y = -0.5f; y < 0.5f; y += 0.003f)
      add (x, y, 0.f, 1);
  const float centres[3][2] = {{-0.2f, -0.1f}, {0.15f, 0.2f}, {0.2f, -0.25f}};
  for (int b = 0; b < 3; ++b)
  {
    const float s = 0.03f + 0.01f * b, h = 0.08f + 0.03f * b;
    for (float u = -s; u <= s; u += 0.003f)
    {
      for (float z = 0.012f; z <= h; z += 0.003f) // the four sides
      {
        add (centres[b][0] + u, centres[b][1] - s, z, 2 + b, 0.f, -1.f, 0.f);
        add (centres[b][0] + u, centres[b][1] + s, z, 2 + b, 0.f, 1.f, 0.f);
        add (centres[b][0] - s, centres[b][1] + u, z, 2 + b, -1.f, 0.f, 0.f);
        add (centres[b][0] + s, centres[b][1] + u, z, 2 + b, 1.f, 0.f, 0.f);
      }
      for (float v = -s; v <= s; v += 0.003f)
        add (centres[b][0] + u, centres[b][1] + v, h, 2 + b);
    }
  }
  return cloud;
}

} // namespace

TEST (UnlabelledInstanceSegmentation, RemovesTheTableAndSplitsTheObjects)
{
  pcl::PointCloud<pcl::Normal>::Ptr normals (new pcl::PointCloud<pcl::Normal>);
  const auto cloud = tableWithBoxes (1, normals.get ());
  pcl::UnlabelledInstanceSegmentation<pcl::PointXYZL> seg;
  seg.setInputCloud (cloud);
  seg.setInputNormals (normals);
  seg.setUpVector (Eigen::Vector3f::UnitZ ());
  pcl::InstanceSegmentation result;
  ASSERT_TRUE (seg.segment (result)) << seg.getLastError ();
  ASSERT_EQ (result.planes.size (), 1u);
  EXPECT_GT (result.planes[0].z (), 0.999f); // oriented up
  EXPECT_NEAR (result.planes[0][3], 0.f, 0.002f);
  ASSERT_EQ (result.clusters.size (), 3u);
  for (const auto& c : result.clusters)
  {
    const std::uint32_t label = (*cloud)[c.indices.front ()].label;
    EXPECT_GE (label, 2u);
    for (const int i : c.indices)
      ASSERT_EQ ((*cloud)[i].label, label) << "a cluster mixes objects";
  }
}

TEST (UnlabelledInstanceSegmentation, WithoutUpVectorNormalsFaceTheViewpoint)
{
  pcl::PointCloud<pcl::Normal>::Ptr normals (new pcl::PointCloud<pcl::Normal>);
  const auto cloud = tableWithBoxes (2, normals.get ());
  pcl::UnlabelledInstanceSegmentation<pcl::PointXYZL> seg;
  seg.setInputCloud (cloud);
  seg.setInputNormals (normals);
  seg.setViewpoint (Eigen::Vector3f (0.f, 0.f, 1.f));
  pcl::InstanceSegmentation result;
  ASSERT_TRUE (seg.segment (result));
  ASSERT_EQ (result.planes.size (), 1u);
  EXPECT_GT (result.planes[0].z (), 0.99f);
  EXPECT_EQ (result.clusters.size (), 3u);
}

TEST (UnlabelledInstanceSegmentation, BadInputIsAClearError)
{
  pcl::UnlabelledInstanceSegmentation<pcl::PointXYZ> seg;
  pcl::InstanceSegmentation result;
  EXPECT_FALSE (seg.segment (result));
  EXPECT_NE (seg.getLastError ().find ("no input"), std::string::npos);
  pcl::PointCloud<pcl::PointXYZ>::Ptr nans (new pcl::PointCloud<pcl::PointXYZ>);
  const float nan = std::numeric_limits<float>::quiet_NaN ();
  nans->resize (100, pcl::PointXYZ (nan, nan, nan));
  seg.setInputCloud (nans);
  EXPECT_FALSE (seg.segment (result));
  EXPECT_NE (seg.getLastError ().find ("no finite point"), std::string::npos);
  seg.setInputCloud (
    pcl::PointCloud<pcl::PointXYZ>::Ptr (new pcl::PointCloud<pcl::PointXYZ> (1, 1, pcl::PointXYZ (0, 0, 0))));
  seg.setClusterTolerance (-1.f);
  EXPECT_FALSE (seg.segment (result));
}

TEST (UnlabelledInstanceSegmentation, FindsTheLabelledObjectsOfMosdScenes)
{
  PCL_GE_REQUIRE_DATA ("mosd_tabletop/learn0.pcd");
  // Scenes whose objects stand apart (boxes, cylindric objects). In the stacked, occluded
  // and cluttered sets objects touch, which Euclidean clustering merges by design; in
  // learn33 and learn38 a bowl's rim and inside break apart at depth discontinuities.
  for (const char* name : {"learn0", "learn8", "learn16", "learn44"})
  {
    pcl::PointCloud<pcl::PointXYZRGBL>::Ptr cloud (new pcl::PointCloud<pcl::PointXYZRGBL>);
    ASSERT_EQ (
      pcl::io::loadPCDFile (pcl_ge_test::dataPath (std::string ("mosd_tabletop/") + name + ".pcd"), *cloud),
      0);
    pcl::UnlabelledInstanceSegmentation<pcl::PointXYZRGBL> seg;
    seg.setInputCloud (cloud);
    // Plain Euclidean clustering suffices for objects apart; the locally convex default is
    // scored on every labelled scene in test_mosd_segmentation.
    seg.setClusterMethod (pcl::UnlabelledInstanceSegmentation<pcl::PointXYZRGBL>::ClusterMethod::EUCLIDEAN);
    seg.setClusterTolerance (0.01f);
    seg.setClusterSizeLimits (500, 1000000);
    pcl::InstanceSegmentation result;
    ASSERT_TRUE (seg.segment (result)) << seg.getLastError ();
    std::vector<std::vector<int>> segments;
    for (const auto& c : result.clusters)
      segments.push_back (c.indices);
    const auto truth = pcl_ge_test::mosdObjects (*cloud, 500);
    std::string report;
    const std::size_t matched = pcl_ge_test::matchByIoU (truth, segments, 0.7, &report);
    EXPECT_EQ (matched, truth.size ()) << name << "\n" << report;
    EXPECT_EQ (segments.size (), truth.size ()) << name << "\n" << report;
  }
}
