# libFuzzer targets, one per parser the project owns: test/fuzz/fuzz_<parser>.cpp defines
# LLVMFuzzerTestOneInput; its seeds are in corpus/<parser>/ (written by fuzz_write_seeds).
# - With PCL_GE_FUZZ=ON (clang, scripts/fuzz.sh): build/bin/fuzz_<parser>, a libFuzzer program.
# - Otherwise: fuzz_<parser>_replay, the same function driven by replay_main.cpp over the
#   corpus, a ctest regression test labelled "fuzz" (no clang needed).

# parser -> libraries it needs
set(PCL_GE_FUZZ_LINK_collision_map pcl_grasp_envelope_envelope)
set(PCL_GE_FUZZ_LINK_envelope_json pcl_grasp_envelope_envelope)
set(PCL_GE_FUZZ_LINK_gripper_json pcl_grasp_envelope_envelope)
set(PCL_GE_FUZZ_LINK_tsdf_volume pcl_grasp_envelope_tsdf)
set(PCL_GE_FUZZ_LINK_multi_map pcl_grasp_envelope_tsdf)
set(PCL_GE_FUZZ_LINK_tum_poses pcl_grasp_envelope_io)
set(PCL_GE_FUZZ_LINK_pose_matrix pcl_grasp_envelope_io)
set(PCL_GE_FUZZ_LINK_intrinsics pcl_grasp_envelope_io)
set(PCL_GE_FUZZ_LINK_depth_png pcl_grasp_envelope_io)
set(PCL_GE_FUZZ_LINK_pcd pcl_grasp_envelope_io pcl_io)

file(GLOB PCL_GE_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
set(PCL_GE_FUZZ_TARGETS)
foreach(src ${PCL_GE_FUZZ_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  string(REGEX REPLACE "^fuzz_" "" parser ${name})
  if(NOT DEFINED PCL_GE_FUZZ_LINK_${parser})
    message(FATAL_ERROR "test/fuzz/${name}.cpp: add PCL_GE_FUZZ_LINK_${parser} to test/fuzz/CMakeLists.txt")
  endif()
  if(PCL_GE_FUZZ)
    add_executable(${name} ${src})
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  else()
    set(name ${name}_replay)
    add_executable(${name} ${src} replay_main.cpp)
    add_test(NAME fuzz_replay_${parser}
      COMMAND ${name} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${parser})
    set_tests_properties(fuzz_replay_${parser} PROPERTIES LABELS fuzz TIMEOUT 120)
  endif()
  target_link_libraries(${name} PRIVATE ${PCL_GE_FUZZ_LINK_${parser}})
  target_compile_definitions(${name} PRIVATE ${PCL_GE_PCL_DEFINITIONS})
  list(APPEND PCL_GE_FUZZ_TARGETS ${name})
endforeach()
add_custom_target(fuzz_targets DEPENDS ${PCL_GE_FUZZ_TARGETS})

# The seed writer: real-format files from the library's own writers (not a test).
if(NOT PCL_GE_FUZZ)
  add_executable(fuzz_write_seeds write_seeds.cpp)
  target_link_libraries(fuzz_write_seeds PRIVATE pcl_grasp_envelope_envelope pcl_grasp_envelope_tsdf
    pcl_grasp_envelope_io pcl_io)
  target_compile_definitions(fuzz_write_seeds PRIVATE ${PCL_GE_PCL_DEFINITIONS})
endif()
