// What fuzzing found in the io readers, each pinned with the input that found it (also in
// test/fuzz/corpus/<parser>/regression_*, replayed by the fuzz label's tests).
#include <pcl_grasp_envelope/io/frame_source.h>
#include <pcl_grasp_envelope/io/pcd_inspection.h>

#include <gtest/gtest.h>

#include <filesystem>

#include "support/file_bytes.h"

#ifndef PCL_GE_SOURCE_DIR
#error "PCL_GE_SOURCE_DIR must be defined by the build"
#endif

namespace
{

std::filesystem::path
corpus (const std::string& parser, const std::string& file)
{
  return std::filesystem::path (PCL_GE_SOURCE_DIR) / "test" / "fuzz" / "corpus" / parser / file;
}

} // namespace

// A size beyond int was converted to int before any check (undefined behaviour).
TEST (FuzzFindings, IntrinsicsLineWithAHugeWidthIsRejected)
{
  const std::string text = pcl_ge_test::readBytes (corpus ("intrinsics", "regression_huge_width.txt"));
  ASSERT_FALSE (text.empty ());
  pcl::CameraIntrinsics k;
  std::string error;
  EXPECT_FALSE (pcl::parseIntrinsics (text, k, &error));
  EXPECT_NE (error.find ("width and height must be between 1 and"), std::string::npos) << error;
  EXPECT_FALSE (pcl::parseIntrinsics ("525 525 319.5 239.5 0 480", k, &error));
  EXPECT_TRUE (pcl::parseIntrinsics ("525 525 319.5 239.5 640 480", k, &error)) << error;
}

// PCL's readHeader threw std::out_of_range (a second FIELDS line longer than the SIZE line),
// which ended the program.
TEST (FuzzFindings, PCDHeaderThatMakesPCLThrowIsAnError)
{
  const auto path = corpus ("pcd", "regression_header_out_of_range.pcd");
  ASSERT_TRUE (std::filesystem::exists (path));
  pcl::PCDFileInfo info;
  std::string error;
  EXPECT_FALSE (pcl::readPCDFileInfo (path.string (), info, &error));
  EXPECT_NE (error.find ("invalid PCD header"), std::string::npos) << error;
}

// A COUNT of 4·10⁹ in an ASCII file: the checker listed that many columns (minutes, gigabytes).
TEST (FuzzFindings, PCDCountBeyondWhatTheDataHoldsIsRefused)
{
  const auto path = corpus ("pcd", "regression_huge_count.pcd");
  pcl::PCDFileInfo info;
  std::string error;
  if (!pcl::readPCDFileInfo (path.string (), info, &error))
    GTEST_SKIP () << "PCL's header reader already refuses it: " << error;
  EXPECT_FALSE (pcl::checkPCDFileData (info, 0, &error));
  EXPECT_NE (error.find ("values per point, more than its"), std::string::npos) << error;
}
