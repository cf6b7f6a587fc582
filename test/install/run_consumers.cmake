# ctest -R install_consumers: installs the build tree into a temporary prefix, then configures,
# builds and runs consumers against that prefix only:
#   examples/            the README's examples: project(... LANGUAGES CXX), the umbrella target
#                        (every module, the viewer's VTK included); all are built, pcl_ge_example
#                        is run;
#   envelope_only/       COMPONENTS envelope: no Embree, VTK or OpenNI2 is looked for or linked,
#                        and no private compile definition or dependency reaches it.
file(REMOVE_RECURSE ${WORK_DIR})
set(prefix ${WORK_DIR}/prefix)
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
  message(STATUS "${out}")
  set(last_output "${out}" PARENT_SCOPE)
endfunction()
function(consumer name source_dir)
  set(build ${WORK_DIR}/${name})
  run(${CMAKE_COMMAND} -S ${source_dir} -B ${build} -G ${GENERATOR}
      -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=${prefix})
  run(${CMAKE_COMMAND} --build ${build} -j 2)
endfunction()

run(${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix})
set(ENV{LD_LIBRARY_PATH} "${prefix}/lib:$ENV{LD_LIBRARY_PATH}")

consumer(example ${SOURCE_DIR}/examples)
run(${WORK_DIR}/example/pcl_ge_example)

consumer(envelope_only ${SOURCE_DIR}/test/install/envelope_only)
run(${WORK_DIR}/envelope_only/envelope_only)
# what the program loads at run time: our two modules and PCL's common, nothing heavier
run(ldd ${WORK_DIR}/envelope_only/envelope_only)
foreach(forbidden embree vtk OpenNI pcl_io pcl_grasp_envelope_raycast pcl_grasp_envelope_tsdf)
  if(last_output MATCHES "${forbidden}")
    message(FATAL_ERROR "envelope_only loads ${forbidden}:\n${last_output}")
  endif()
endforeach()
