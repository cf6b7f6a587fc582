cmake_minimum_required(VERSION 3.20)
# C is needed: VTK's config (pulled by PCL's io and visualization) looks for MPI::MPI_C.
project(pcl_grasp_envelope VERSION 0.2.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()
# Debian's RelWithDebInfo default is -O2 -g; keep it, and make asserts active only in Debug.

option(PCL_GE_BUILD_TESTS "Build the GoogleTest suites" ON)
option(PCL_GE_BUILD_BENCH "Build the Google Benchmark programs" OFF)
option(PCL_GE_BUILD_APPS "Build the command-line programs" ON)
option(PCL_GE_BUILD_VISUALIZATION "Build the PCLVisualizer-based viewer module" ON)
set(PCL_GE_SANITIZE "" CACHE STRING "Sanitizers to build with, e.g. address,undefined")
# libFuzzer programs of test/fuzz (clang only; scripts/fuzz.sh): the libraries get the fuzzer's
# coverage instrumentation, everything ASan + UBSan; no other tests or programs are built.
option(PCL_GE_FUZZ "Build the libFuzzer targets of test/fuzz (clang)" OFF)
if(PCL_GE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "PCL_GE_FUZZ needs clang (CXX=clang++-14, see scripts/fuzz.sh)")
  endif()
  if(NOT PCL_GE_SANITIZE)
    set(PCL_GE_SANITIZE address,undefined)
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
  set(PCL_GE_BUILD_APPS OFF)
  set(PCL_GE_BUILD_VISUALIZATION OFF)
endif()
set(PCL_GE_TEST_DATA "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH "Root of the real sensor data used by tests")

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

if(PCL_GE_SANITIZE)
  # Every report is fatal (UBSan would otherwise print and go on), so a test fails on it.
  add_compile_options(-fsanitize=${PCL_GE_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${PCL_GE_SANITIZE} -fno-sanitize-recover=all)
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
include(cmake/Dependencies.cmake)
include(cmake/Modules.cmake)


# ------------------------------------------------------------------ modules
# Dependencies point down only; docs/architecture.md draws them. A module's PUBLIC libraries
# are those its headers need; everything else is PRIVATE and does not reach consumers.
pcl_ge_add_module(common
  PUBLIC pcl_common Eigen3::Eigen
  FIND_DEPENDENCIES "find_dependency(Eigen3 3.3 NO_MODULE)\nfind_dependency(PCL 1.12 COMPONENTS common)")
pcl_ge_add_module(envelope DEPENDS common
  PRIVATE nlohmann_json::nlohmann_json tsl::robin_map Boost::boost)
pcl_ge_add_module(segmentation DEPENDS common
  PUBLIC pcl_segmentation pcl_sample_consensus pcl_search pcl_kdtree pcl_filters
  PRIVATE pcl_features
  FIND_DEPENDENCIES "find_dependency(PCL 1.12 COMPONENTS segmentation sample_consensus search kdtree filters)")
pcl_ge_add_module(raycast DEPENDS common
  PUBLIC embree
  PRIVATE OpenMP::OpenMP_CXX
  FIND_DEPENDENCIES "find_dependency(embree 3)")
pcl_ge_add_module(tsdf DEPENDS common raycast
  PRIVATE pcl_io pcl_kdtree nlohmann_json::nlohmann_json tsl::robin_map OpenMP::OpenMP_CXX Boost::boost)
set(PCL_GE_IO_SOURCES
  src/io/depth_image.cpp src/io/frame_sequence.cpp src/io/frame_source.cpp src/io/intrinsics_io.cpp
  src/io/pcd_inspection.cpp src/io/pose_io.cpp)
if(PCL_GE_HAVE_OPENNI2)
  list(APPEND PCL_GE_IO_SOURCES src/io/openni2_frame_source.cpp)
endif()
pcl_ge_add_module(io DEPENDS common
  SOURCES ${PCL_GE_IO_SOURCES}
  PRIVATE pcl_io PNG::PNG Boost::boost)
pcl_ge_add_module(simulation DEPENDS common raycast io
  PRIVATE pcl_io nlohmann_json::nlohmann_json)
pcl_ge_add_module(pipeline DEPENDS envelope segmentation tsdf io
  PRIVATE pcl_filters pcl_features pcl_registration)
set(PCL_GE_HAVE_VISUALIZATION OFF)
if(PCL_GE_BUILD_VISUALIZATION AND PCL_VISUALIZATION_FOUND)
  pcl_ge_add_module(visualization DEPENDS envelope
    PUBLIC pcl_visualization
    PRIVATE X11::X11
    FIND_DEPENDENCIES "pcl_grasp_envelope_enable_c()
find_package(PCL 1.12 QUIET COMPONENTS visualization)
if(NOT PCL_VISUALIZATION_FOUND)
  set(_pcl_ge_dependencies_found FALSE)
endif()")
  set(PCL_GE_HAVE_VISUALIZATION ON)
endif()
if(NOT PCL_GE_HAVE_OPENNI2)
  # its header is installed only when its source is built
  install(CODE "file(REMOVE \"\$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_INCLUDEDIR}/pcl_grasp_envelope/io/openni2_frame_source.h\")")
endif()
# Build options a consumer's code may test: include/pcl_grasp_envelope/common/config.h.
set(PCL_GE_HAVE_OPENNI2_01 0)
set(PCL_GE_HAVE_VISUALIZATION_01 0)
if(PCL_GE_HAVE_OPENNI2)
  set(PCL_GE_HAVE_OPENNI2_01 1)
endif()
if(PCL_GE_HAVE_VISUALIZATION)
  set(PCL_GE_HAVE_VISUALIZATION_01 1)
endif()
configure_file(cmake/config.h.in ${PROJECT_BINARY_DIR}/include/pcl_grasp_envelope/common/config.h @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/include/pcl_grasp_envelope/common/config.h
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/pcl_grasp_envelope/common)
pcl_ge_write_module_dependencies(${PROJECT_BINARY_DIR}/module_dependencies.cmake)
get_property(PCL_GE_MODULE_LIST GLOBAL PROPERTY PCL_GE_MODULES)

# The umbrella: every module built here.
add_library(pcl_grasp_envelope INTERFACE)
add_library(pcl_grasp_envelope::pcl_grasp_envelope ALIAS pcl_grasp_envelope)
foreach(m ${PCL_GE_MODULE_LIST})
  target_link_libraries(pcl_grasp_envelope INTERFACE pcl_grasp_envelope_${m})
endforeach()

# ------------------------------------------------------------------ programs
# apps/pcl_ge_*.cpp each become build/bin/pcl_ge_*; apps/viz/pcl_ge_*.cpp need the viewer.
if(PCL_GE_BUILD_APPS)
  file(GLOB PCL_GE_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/apps/pcl_ge_*.cpp)
  if(PCL_GE_HAVE_VISUALIZATION)
    file(GLOB PCL_GE_VIZ_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/apps/viz/pcl_ge_*.cpp)
    list(APPEND PCL_GE_APP_SOURCES ${PCL_GE_VIZ_APP_SOURCES})
  endif()
  # apps/common: the programs' shared command-line layer (not installed, not part of the library).
  file(GLOB PCL_GE_APP_COMMON_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/apps/common/*.cpp)
  add_library(pcl_ge_app_common STATIC ${PCL_GE_APP_COMMON_SOURCES})
  target_include_directories(pcl_ge_app_common PUBLIC ${CMAKE_SOURCE_DIR}/apps)
  target_link_libraries(pcl_ge_app_common PUBLIC Boost::program_options pcl_grasp_envelope_common)
  foreach(src ${PCL_GE_APP_SOURCES})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE pcl_ge_app_common pcl_grasp_envelope Boost::program_options
      nlohmann_json::nlohmann_json pcl_io)
    target_compile_definitions(${name} PRIVATE ${PCL_GE_PCL_DEFINITIONS}
      PCL_GE_DEFAULT_DATA="${PCL_GE_TEST_DATA}" PCL_GE_CACHE_DIR="${CMAKE_BINARY_DIR}/cache")
    list(APPEND PCL_GE_INSTALLED_PROGRAMS ${name})
  endforeach()
  if(PCL_GE_INSTALLED_PROGRAMS)
    install(TARGETS ${PCL_GE_INSTALLED_PROGRAMS} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  endif()
endif()

# -------------------------------------------------------------------- tests
if(PCL_GE_FUZZ)
  add_subdirectory(test/fuzz)
elseif(PCL_GE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(test)
  add_subdirectory(eval)
endif()

# -------------------------------------------------------------------- bench
if(PCL_GE_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# ------------------------------------------------------------------ package
# find_package(pcl_grasp_envelope [COMPONENTS <module>...]): the config loads the requested
# modules (all, when none are named) with their module and external dependencies.
set(PCL_GE_CONFIG_MODULES "")
foreach(m ${PCL_GE_MODULE_LIST})
  get_property(deps GLOBAL PROPERTY PCL_GE_MODULE_DEPENDS_${m})
  get_property(find GLOBAL PROPERTY PCL_GE_MODULE_FIND_${m})
  string(APPEND PCL_GE_CONFIG_MODULES "set(_pcl_ge_depends_${m} ${deps})\n")
  string(APPEND PCL_GE_CONFIG_MODULES "macro(_pcl_ge_find_${m})\n${find}\nendmacro()\n")
endforeach()
configure_package_config_file(cmake/pcl_grasp_envelopeConfig.cmake.in
  ${CMAKE_BINARY_DIR}/pcl_grasp_envelopeConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pcl_grasp_envelope)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/pcl_grasp_envelopeConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/pcl_grasp_envelopeConfig.cmake
  ${CMAKE_BINARY_DIR}/pcl_grasp_envelopeConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pcl_grasp_envelope)
