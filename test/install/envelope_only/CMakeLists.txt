# A consumer that wants only the envelope module: it must configure, build and run without
# Embree, VTK or OpenNI2, and receive none of the package's private build settings.
cmake_minimum_required(VERSION 3.20)
project(pcl_ge_envelope_only LANGUAGES CXX)
find_package(pcl_grasp_envelope REQUIRED COMPONENTS envelope)

foreach(forbidden embree pcl_io pcl_visualization pcl_grasp_envelope::raycast pcl_grasp_envelope::tsdf
                  nlohmann_json::nlohmann_json tsl::robin_map)
  if(TARGET ${forbidden})
    message(FATAL_ERROR "COMPONENTS envelope loaded ${forbidden}")
  endif()
endforeach()
if(DEFINED VTK_VERSION OR DEFINED OPENNI2_LIBRARY)
  message(FATAL_ERROR "COMPONENTS envelope looked for VTK or OpenNI2")
endif()
foreach(module common envelope)
  get_target_property(defs pcl_grasp_envelope::${module} INTERFACE_COMPILE_DEFINITIONS)
  if(defs)
    message(FATAL_ERROR "pcl_grasp_envelope::${module} exports compile definitions: ${defs}")
  endif()
  get_target_property(features pcl_grasp_envelope::${module} INTERFACE_COMPILE_FEATURES)
  if(NOT "cxx_std_17" IN_LIST features)
    message(FATAL_ERROR "pcl_grasp_envelope::${module} does not export cxx_std_17 (${features})")
  endif()
endforeach()

add_executable(envelope_only main.cpp)
target_link_libraries(envelope_only PRIVATE pcl_grasp_envelope::envelope)
