find_package(GTest REQUIRED)
include(GoogleTest)

# test/<module>/test_<name>.cpp -> build/bin/test_<name>, linked to that module (and the modules
# its fixtures need). Shared fixtures and scene builders for tests live in test/support/.
file(GLOB PCL_GE_TEST_SUPPORT CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cpp)
add_library(pcl_ge_test_support STATIC ${PCL_GE_TEST_SUPPORT})
target_link_libraries(pcl_ge_test_support PUBLIC pcl_grasp_envelope_raycast GTest::gtest PRIVATE nlohmann_json::nlohmann_json pcl_registration)
target_include_directories(pcl_ge_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(pcl_ge_test_support PUBLIC PCL_GE_TEST_DATA="${PCL_GE_TEST_DATA}"
  PRIVATE PCL_GE_BINARY_DIR="${CMAKE_BINARY_DIR}")

# folder -> libraries its suites link (beyond the support library, GoogleTest and PCL's io)
set(PCL_GE_TEST_LINK_common pcl_grasp_envelope_common)
set(PCL_GE_TEST_LINK_raycast pcl_grasp_envelope_raycast)
# the mOSD oracle suite fits the objects with TargetPrimitiveFitting
set(PCL_GE_TEST_LINK_envelope pcl_grasp_envelope_envelope pcl_grasp_envelope_segmentation)
set(PCL_GE_TEST_LINK_segmentation pcl_grasp_envelope_segmentation)
# the tracker suite tracks simulated hand-held sequences
set(PCL_GE_TEST_LINK_tsdf pcl_grasp_envelope_tsdf pcl_grasp_envelope_io pcl_grasp_envelope_simulation)
set(PCL_GE_TEST_LINK_io pcl_grasp_envelope_io)
set(PCL_GE_TEST_LINK_simulation pcl_grasp_envelope_simulation)
set(PCL_GE_TEST_LINK_pipeline pcl_grasp_envelope_pipeline pcl_grasp_envelope_simulation)
set(PCL_GE_TEST_LINK_visualization pcl_grasp_envelope_visualization)
set(PCL_GE_TEST_LINK_apps pcl_grasp_envelope pcl_ge_app_common)
# threads sharing a collision map and a fused volume (also built alone under ThreadSanitizer)
set(PCL_GE_TEST_LINK_concurrency pcl_grasp_envelope_envelope pcl_grasp_envelope_tsdf)
# suites that run programs build them first
set(PCL_GE_TEST_PROGRAMS_tsdf pcl_ge_fuse)
set(PCL_GE_TEST_PROGRAMS_visualization pcl_ge_viewer)
set(PCL_GE_TEST_PROGRAMS_apps ${PCL_GE_INSTALLED_PROGRAMS})

foreach(module ${PCL_GE_MODULE_LIST} apps concurrency)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/test_*.cpp)
  foreach(src ${sources})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE ${PCL_GE_TEST_LINK_${module}} pcl_ge_test_support
      GTest::gtest GTest::gtest_main nlohmann_json::nlohmann_json pcl_io pcl_kdtree)
    target_compile_definitions(${name} PRIVATE ${PCL_GE_PCL_DEFINITIONS}
      PCL_GE_BINARY_DIR="${CMAKE_BINARY_DIR}"
      PCL_GE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
    foreach(program ${PCL_GE_TEST_PROGRAMS_${module}})
      if(TARGET ${program})
        add_dependencies(${name} ${program})
      endif()
    endforeach()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 LABELS ${module})
  endforeach()
endforeach()

# The fuzz targets' corpora replayed as regression tests (label fuzz), and the seed writer.
add_subdirectory(fuzz)

# Every include points down the module graph (cmake/CheckLayering.cmake).
add_test(NAME layering
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR}
    -DDEPENDENCIES=${CMAKE_BINARY_DIR}/module_dependencies.cmake
    -P ${CMAKE_SOURCE_DIR}/cmake/CheckLayering.cmake)

# The installed package, proven: install to a temporary prefix, then build consumers against
# that prefix only (test/install/run_consumers.cmake says which and what each checks).
add_test(NAME install_consumers
  COMMAND ${CMAKE_COMMAND}
    -DBUILD_DIR=${CMAKE_BINARY_DIR}
    -DSOURCE_DIR=${CMAKE_SOURCE_DIR}
    -DWORK_DIR=${CMAKE_BINARY_DIR}/install_consumers
    -DGENERATOR=${CMAKE_GENERATOR}
    -DHAVE_VISUALIZATION=${PCL_GE_HAVE_VISUALIZATION}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/install/run_consumers.cmake)
set_tests_properties(install_consumers PROPERTIES TIMEOUT 900 RUN_SERIAL TRUE)

# The API reference builds without a single doxygen warning (docs/Doxyfile: WARN_AS_ERROR).
find_program(PCL_GE_DOXYGEN doxygen)
if(PCL_GE_DOXYGEN)
  add_test(NAME doxygen
    COMMAND ${CMAKE_COMMAND} -E env PCL_GE_DOXYGEN_OUTPUT=${CMAKE_BINARY_DIR}/doxygen ${PCL_GE_DOXYGEN} docs/Doxyfile
    WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
endif()

# Measurement tools built on the test oracle (not tests themselves; used for reports).
add_executable(check_envelope_postures tools/check_envelope_postures.cpp)
target_link_libraries(check_envelope_postures PRIVATE pcl_ge_test_support nlohmann_json::nlohmann_json pcl_io pcl_kdtree)

