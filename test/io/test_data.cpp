// Smoke test of the real data in ../shared/data: every PCD loads with PCL and its header
// matches what the folder's SOURCE.md says.
#include <pcl_grasp_envelope/io/pcd_inspection.h>

#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <regex>

#include "support/test_data_path.h"

namespace
{

struct Expectation
{
  const char* pattern; // regex on the path relative to the data root
  const char* fields;
  unsigned width; // 0: any (unorganized clouds of varying size)
  unsigned height;
};

// From each folder's SOURCE.md.
const Expectation kExpectations[] = {
  {R"(mosd_tabletop/(learn|test)\d+\.pcd)", "label x y z rgba", 640, 480},
  {R"(graspnet6dof_single_objects/\w+\.organized\.pcd)", "x y z rgb", 640, 480},
  {R"(graspnet6dof_single_objects/\w+\.object\.pcd)", "x y z", 0, 1},
  {R"(pcl_test_clouds/milk_cartoon_all_small_clorox\.pcd)", "x y z rgba", 640, 480},
  {R"(pcl_test_clouds/table_scene_mug_stereo_textured\.pcd)", "x y z rgba", 640, 480},
  {R"(pcl_test_clouds/grabber_sequence/frame_[0-9T.]+\.pcd)", "x y z rgba", 640, 480},
  {R"(pcl_test_clouds/milk\.pcd)", "x y z", 13704, 1},
  {R"(pcl_test_clouds/milk_color\.pcd)", "x y z rgba", 13704, 1},
};

const Expectation*
expectationFor (const std::string& relative)
{
  for (const auto& e : kExpectations)
    if (std::regex_match (relative, std::regex (e.pattern)))
      return &e;
  return nullptr;
}

} // namespace

TEST (TestData, EveryPCDHeaderMatchesSourceMd)
{
  PCL_GE_REQUIRE_DATA ("INDEX.md");
  const auto files = pcl::findPCDFiles (pcl_ge_test::dataRoot ());
  ASSERT_GE (files.size (), 30u) << "expected the 37 PCDs listed in the SOURCE.md files";
  for (const auto& file : files)
  {
    const std::string relative = std::filesystem::relative (file, pcl_ge_test::dataRoot ()).string ();
    SCOPED_TRACE (relative);
    pcl::PCDFileInfo info;
    std::string why;
    ASSERT_TRUE (pcl::readPCDFileInfo (file, info, &why)) << why;
    const Expectation* e = expectationFor (relative);
    ASSERT_NE (e, nullptr) << "a PCD that no SOURCE.md describes";
    EXPECT_EQ (info.fieldString (), e->fields);
    if (e->width)
      EXPECT_EQ (info.width, e->width);
    EXPECT_EQ (info.height, e->height);
    EXPECT_EQ (info.organized (), e->height > 1);
    EXPECT_EQ (info.data_encoding, "binary_compressed");
  }
}

TEST (TestData, EveryPCDLoadsWithFinitePoints)
{
  PCL_GE_REQUIRE_DATA ("INDEX.md");
  for (const auto& file : pcl::findPCDFiles (pcl_ge_test::dataRoot ()))
  {
    SCOPED_TRACE (file);
    pcl::PointCloud<pcl::PointXYZ> cloud;
    ASSERT_EQ (pcl::io::loadPCDFile (file, cloud), 0);
    pcl::PCDFileInfo info;
    ASSERT_TRUE (pcl::readPCDFileInfo (file, info));
    EXPECT_EQ (cloud.width, info.width);
    EXPECT_EQ (cloud.height, info.height);
    std::size_t finite = 0;
    for (const auto& p : cloud)
      finite += std::isfinite (p.x) && std::isfinite (p.y) && std::isfinite (p.z);
    EXPECT_GT (finite, cloud.size () / 4) << "most points of every set are valid (SOURCE.md)";
  }
}

TEST (TestData, MosdLabelsFollowTheDocumentedScheme)
{
  PCL_GE_REQUIRE_DATA ("mosd_tabletop/learn33.pcd");
  pcl::PointCloud<pcl::PointXYZRGBL> cloud;
  ASSERT_EQ (pcl::io::loadPCDFile (pcl_ge_test::dataPath ("mosd_tabletop/learn33.pcd"), cloud), 0);
  std::size_t table = 0, object = 0;
  for (const auto& p : cloud)
  {
    const bool finite = std::isfinite (p.z);
    if (p.label == 0)
      EXPECT_FALSE (finite) << "label 0 is the NaN point";
    else if (p.label < 10)
      ++table;
    else
    {
      ASSERT_GE (p.label, 20u) << "labels 10-19 are unused";
      ++object;
    }
  }
  EXPECT_GT (table, 1000u);
  EXPECT_GT (object, 1000u);
}

TEST (TestData, MissingRootGivesNoFiles)
{
  EXPECT_TRUE (pcl::findPCDFiles ("/nonexistent/pcl_ge").empty ());
  pcl::PCDFileInfo info;
  std::string why;
  EXPECT_FALSE (pcl::readPCDFileInfo ("/nonexistent/x.pcd", info, &why));
  EXPECT_NE (why.find ("/nonexistent/x.pcd"), std::string::npos);
}
