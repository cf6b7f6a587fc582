# cmake -DSOURCE_DIR=<repo> -DDEPENDENCIES=<build>/module_dependencies.cmake -P CheckLayering.cmake
#
# Fails when a file of module M (include/pcl_grasp_envelope/M/**, src/M/**) includes a header of
# a module that M does not depend on, directly or through its dependencies, as declared by
# pcl_ge_add_module() in the top-level CMakeLists.txt (written to DEPENDENCIES at configure
# time). Lists every offending include with its file and line.
cmake_minimum_required(VERSION 3.20)
include(${DEPENDENCIES})
set(violations 0)
foreach(m ${PCL_GE_MODULES})
  # transitive closure of the declared dependencies
  set(allowed ${m})
  set(queue ${PCL_GE_MODULE_DEPENDS_${m}})
  while(queue)
    list(POP_FRONT queue d)
    if(NOT d IN_LIST allowed)
      list(APPEND allowed ${d})
      list(APPEND queue ${PCL_GE_MODULE_DEPENDS_${d}})
    endif()
  endwhile()
  file(GLOB_RECURSE files
    ${SOURCE_DIR}/include/pcl_grasp_envelope/${m}/*.h ${SOURCE_DIR}/include/pcl_grasp_envelope/${m}/*.hpp
    ${SOURCE_DIR}/src/${m}/*.h ${SOURCE_DIR}/src/${m}/*.cpp)
  foreach(f ${files})
    file(STRINGS ${f} lines REGEX "^[ \t]*#[ \t]*include[ \t]*[<\"]pcl_grasp_envelope/")
    foreach(line ${lines})
      string(REGEX MATCH "pcl_grasp_envelope/([a-z_]+)/" _ "${line}")
      set(used ${CMAKE_MATCH_1})
      if(NOT used)
        file(RELATIVE_PATH rel ${SOURCE_DIR} ${f})
        message(SEND_ERROR "${rel}: '${line}' names no module folder")
        math(EXPR violations "${violations} + 1")
      elseif(NOT used IN_LIST allowed)
        file(RELATIVE_PATH rel ${SOURCE_DIR} ${f})
        message(SEND_ERROR "${rel}: module '${m}' includes '${line}', but '${used}' is not among its dependencies (${allowed})")
        math(EXPR violations "${violations} + 1")
      endif()
    endforeach()
  endforeach()
endforeach()
if(violations GREATER 0)
  message(FATAL_ERROR "layering: ${violations} include(s) point up or sideways")
endif()
list(LENGTH PCL_GE_MODULES n)
message(STATUS "layering: ${n} modules, every include points down")
