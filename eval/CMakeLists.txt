# The evaluation (docs/evaluation.md, scripts/evaluate.sh): built with the tests, not installed.
add_executable(pcl_ge_evaluate pcl_ge_evaluate.cpp evaluation_geometry.cpp real_data.cpp)
target_link_libraries(pcl_ge_evaluate PRIVATE pcl_grasp_envelope_pipeline pcl_grasp_envelope_simulation
  pcl_ge_test_support pcl_io)
target_compile_definitions(pcl_ge_evaluate PRIVATE ${PCL_GE_PCL_DEFINITIONS})

# The reduced evaluation as a test: every listed posture free of the true meshes, contact
# wherever eval/known_contact_failures.txt does not say otherwise, and the report builds.
add_test(NAME evaluation_reduced
  COMMAND bash ${CMAKE_SOURCE_DIR}/scripts/evaluate.sh --reduced --check --no-build --no-deps
    --results ${CMAKE_BINARY_DIR}/evaluation_reduced
    --report ${CMAKE_BINARY_DIR}/evaluation_reduced/evaluation.md
    --plots ${CMAKE_BINARY_DIR}/evaluation_reduced/plots)
set_tests_properties(evaluation_reduced PROPERTIES TIMEOUT 600 LABELS eval)
