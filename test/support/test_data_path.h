#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

namespace pcl_ge_test
{

/** \brief Root of ../shared/data as configured at build time (PCL_GE_TEST_DATA). */
inline std::string
dataRoot ()
{
  return PCL_GE_TEST_DATA;
}

/** \brief Path of \a relative under the data root. */
inline std::string
dataPath (const std::string& relative)
{
  return (std::filesystem::path (dataRoot ()) / relative).string ();
}

/** \brief A fresh, empty directory build/test_scratch/<suite>/<name> for one test (removed and
 * created again on every call). */
inline std::string
scratchDirectory (const std::string& suite, const std::string& name)
{
  const std::filesystem::path dir = std::filesystem::path (PCL_GE_BINARY_DIR) / "test_scratch" / suite / name;
  std::filesystem::remove_all (dir);
  std::filesystem::create_directories (dir);
  return dir.string ();
}

} // namespace pcl_ge_test

/** Skips the current test, naming the path, when the data at \a relative is absent. */
#define PCL_GE_REQUIRE_DATA(relative)                                                                        \
  do                                                                                                         \
  {                                                                                                          \
    const std::string pcl_ge_path_ = pcl_ge_test::dataPath (relative);                                       \
    if (!std::filesystem::exists (pcl_ge_path_))                                                             \
      GTEST_SKIP () << "test data not found: " << pcl_ge_path_                                               \
                    << " (set PCL_GE_TEST_DATA to the shared data root)";                                    \
  } while (0)
