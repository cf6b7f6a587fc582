find_package(GTest REQUIRED)
include(GoogleTest)

# One executable per module: test/test_<module>.cpp -> build/bin/test_<module>.
# Shared fixtures and reference implementations for tests live in test/common/.
file(GLOB PCL_GE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
file(GLOB PCL_GE_TEST_COMMON CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/common/*.cpp)
if(PCL_GE_TEST_COMMON)
  add_library(pcl_ge_test_common STATIC ${PCL_GE_TEST_COMMON})
  target_link_libraries(pcl_ge_test_common PUBLIC pcl_grasp_envelope GTest::gtest)
  target_include_directories(pcl_ge_test_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
endif()
foreach(src ${PCL_GE_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE pcl_grasp_envelope GTest::gtest GTest::gtest_main nlohmann_json::nlohmann_json)
  if(TARGET pcl_ge_test_common)
    target_link_libraries(${name} PRIVATE pcl_ge_test_common)
  endif()
  if(name MATCHES "viewer|visualization" AND TARGET pcl_grasp_envelope_visualization)
    target_link_libraries(${name} PRIVATE pcl_grasp_envelope_visualization)
  endif()
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  # Suites that run a program (test_tsdf_fusion runs pcl_ge_fuse) build it first.
  if(name STREQUAL "test_tsdf_fusion" AND TARGET pcl_ge_fuse)
    add_dependencies(${name} pcl_ge_fuse)
  endif()
  target_compile_definitions(${name} PRIVATE
    PCL_GE_TEST_DATA="${PCL_GE_TEST_DATA}"
    PCL_GE_BINARY_DIR="${CMAKE_BINARY_DIR}"
    PCL_GE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endforeach()

# The installed package, proven: install to a temporary prefix, build examples/ against it, run it.
add_test(NAME install_example
  COMMAND ${CMAKE_COMMAND}
    -DBUILD_DIR=${CMAKE_BINARY_DIR}
    -DSOURCE_DIR=${CMAKE_SOURCE_DIR}
    -DWORK_DIR=${CMAKE_BINARY_DIR}/install_example
    -DGENERATOR=${CMAKE_GENERATOR}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/install_example.cmake)
set_tests_properties(install_example PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE)
