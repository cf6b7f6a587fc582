find_package(benchmark REQUIRED)
# Peers measured side by side in the same run (optional: a benchmark that needs one is
# compiled only when it is found; scripts/install_deps.sh bench installs them).
find_package(fcl QUIET)
find_package(octomap QUIET)
find_package(Open3D QUIET)

# bench/bench_<name>.cpp -> build/bin/bench_<name>
file(GLOB PCL_GE_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src ${PCL_GE_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE pcl_grasp_envelope benchmark::benchmark nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX
    pcl_io pcl_kdtree)
  target_compile_definitions(${name} PRIVATE ${PCL_GE_PCL_DEFINITIONS})
  target_compile_definitions(${name} PRIVATE PCL_GE_TEST_DATA="${PCL_GE_TEST_DATA}")
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/test)
  if(name STREQUAL "bench_tracking")
    # the frame-to-frame ICP / GICP baseline
    target_link_libraries(${name} PRIVATE pcl_registration pcl_filters pcl_search)
  endif()
  if(fcl_FOUND AND octomap_FOUND)
    target_link_libraries(${name} PRIVATE fcl ${OCTOMAP_LIBRARIES})
    target_include_directories(${name} PRIVATE ${OCTOMAP_INCLUDE_DIRS})
    target_compile_definitions(${name} PRIVATE PCL_GE_HAVE_FCL=1)
  endif()
  if(Open3D_FOUND)
    target_link_libraries(${name} PRIVATE Open3D::Open3D)
    target_compile_definitions(${name} PRIVATE PCL_GE_HAVE_OPEN3D=1)
    # Open3D peers of bench_<x> live in their own translation units, bench/peers/open3d_<x>*.cpp
    # (Open3D's and PCL's Eigen/fmt headers do not mix in one file).
    string(REGEX REPLACE "^bench_" "" short ${name})
    file(GLOB peer_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/peers/open3d_${short}*.cpp)
    target_sources(${name} PRIVATE ${peer_sources})
  endif()
endforeach()
