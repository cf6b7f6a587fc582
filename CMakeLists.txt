cmake_minimum_required(VERSION 3.20)
# C is needed: VTK's config (pulled by PCL) looks for MPI::MPI_C.
project(pcl_grasp_envelope VERSION 0.1.0 LANGUAGES C CXX)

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
option(PCL_GE_BUILD_VISUALIZATION "Build the PCLVisualizer-based viewer library" ON)
set(PCL_GE_SANITIZE "" CACHE STRING "Sanitizers to build with, e.g. address,undefined")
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
  add_compile_options(-fsanitize=${PCL_GE_SANITIZE} -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${PCL_GE_SANITIZE})
endif()

include(cmake/Dependencies.cmake)

# ---------------------------------------------------------------- core library
# Every src/*.cpp belongs to the core library; src/visualization/*.cpp to the viewer library.
file(GLOB PCL_GE_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/*.cpp)
add_library(pcl_grasp_envelope SHARED ${PCL_GE_CORE_SOURCES})
add_library(pcl_grasp_envelope::pcl_grasp_envelope ALIAS pcl_grasp_envelope)
target_include_directories(pcl_grasp_envelope PUBLIC
  $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(pcl_grasp_envelope
  PUBLIC ${PCL_GE_PCL_CORE_TARGETS} embree Eigen3::Eigen
  PRIVATE nlohmann_json::nlohmann_json tsl::robin_map OpenMP::OpenMP_CXX PNG::PNG)
target_compile_definitions(pcl_grasp_envelope PUBLIC ${PCL_GE_PCL_DEFINITIONS})
target_compile_options(pcl_grasp_envelope PRIVATE -Wall -Wextra -Wno-unused-parameter)
set_target_properties(pcl_grasp_envelope PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
target_compile_definitions(pcl_grasp_envelope PRIVATE PCL_GE_VERSION="${PROJECT_VERSION}")

# ------------------------------------------------------------ viewer library
set(PCL_GE_HAVE_VISUALIZATION OFF)
file(GLOB PCL_GE_VIS_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/visualization/*.cpp)
if(PCL_GE_BUILD_VISUALIZATION AND PCL_GE_VIS_SOURCES AND PCL_VISUALIZATION_FOUND)
  add_library(pcl_grasp_envelope_visualization SHARED ${PCL_GE_VIS_SOURCES})
  add_library(pcl_grasp_envelope::visualization ALIAS pcl_grasp_envelope_visualization)
  target_link_libraries(pcl_grasp_envelope_visualization PUBLIC pcl_grasp_envelope pcl_visualization)
  set_target_properties(pcl_grasp_envelope_visualization PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
  set(PCL_GE_HAVE_VISUALIZATION ON)
endif()

# ------------------------------------------------------------------ programs
# apps/pcl_ge_*.cpp each become build/bin/pcl_ge_*; apps/viz/pcl_ge_*.cpp also link the viewer library.
if(PCL_GE_BUILD_APPS)
  find_package(Boost REQUIRED COMPONENTS program_options)
  file(GLOB PCL_GE_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/apps/pcl_ge_*.cpp)
  foreach(src ${PCL_GE_APP_SOURCES})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE pcl_grasp_envelope Boost::program_options nlohmann_json::nlohmann_json)
    target_compile_definitions(${name} PRIVATE PCL_GE_DEFAULT_DATA="${PCL_GE_TEST_DATA}"
      PCL_GE_CACHE_DIR="${CMAKE_BINARY_DIR}/cache")
    # The pipeline renders its screenshot with the viewer library when it is built.
    if(name STREQUAL "pcl_ge_pipeline" AND PCL_GE_HAVE_VISUALIZATION)
      target_link_libraries(${name} PRIVATE pcl_grasp_envelope_visualization)
      target_compile_definitions(${name} PRIVATE PCL_GE_HAVE_VISUALIZATION)
    endif()
    list(APPEND PCL_GE_INSTALLED_PROGRAMS ${name})
  endforeach()
  if(PCL_GE_HAVE_VISUALIZATION)
    file(GLOB PCL_GE_VIZ_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/apps/viz/pcl_ge_*.cpp)
    foreach(src ${PCL_GE_VIZ_APP_SOURCES})
      get_filename_component(name ${src} NAME_WE)
      add_executable(${name} ${src})
      target_link_libraries(${name} PRIVATE pcl_grasp_envelope_visualization Boost::program_options nlohmann_json::nlohmann_json)
      list(APPEND PCL_GE_INSTALLED_PROGRAMS ${name})
    endforeach()
  endif()
endif()

# -------------------------------------------------------------------- tests
if(PCL_GE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(test)
endif()

# -------------------------------------------------------------------- bench
if(PCL_GE_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# ------------------------------------------------------------------ install
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
set(PCL_GE_EXPORT_TARGETS pcl_grasp_envelope)
if(PCL_GE_HAVE_VISUALIZATION)
  list(APPEND PCL_GE_EXPORT_TARGETS pcl_grasp_envelope_visualization)
  set_target_properties(pcl_grasp_envelope_visualization PROPERTIES EXPORT_NAME visualization)
endif()
install(TARGETS ${PCL_GE_EXPORT_TARGETS} EXPORT pcl_grasp_envelopeTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
if(PCL_GE_INSTALLED_PROGRAMS)
  install(TARGETS ${PCL_GE_INSTALLED_PROGRAMS} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
install(DIRECTORY include/pcl_grasp_envelope DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT pcl_grasp_envelopeTargets NAMESPACE pcl_grasp_envelope::
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pcl_grasp_envelope)
configure_package_config_file(cmake/pcl_grasp_envelopeConfig.cmake.in
  ${CMAKE_BINARY_DIR}/pcl_grasp_envelopeConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pcl_grasp_envelope)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/pcl_grasp_envelopeConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/pcl_grasp_envelopeConfig.cmake
  ${CMAKE_BINARY_DIR}/pcl_grasp_envelopeConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pcl_grasp_envelope)
