# The evaluation (docs/evaluation.md, scripts/evaluate.sh): built with the tests, not installed.
add_executable(pcl_ge_evaluate pcl_ge_evaluate.cpp evaluation_geometry.cpp)
target_link_libraries(pcl_ge_evaluate PRIVATE pcl_grasp_envelope_pipeline pcl_grasp_envelope_simulation
  pcl_ge_test_support pcl_io)
target_compile_definitions(pcl_ge_evaluate PRIVATE ${PCL_GE_PCL_DEFINITIONS})
