# pcl_ge_add_module(<name> [DEPENDS <module>...] [PUBLIC <lib>...] [PRIVATE <lib>...]
#                   [FIND_DEPENDENCIES <text>] [SOURCES <file>...])
#
# One library per module, like PCL's subsystems: headers in include/pcl_grasp_envelope/<name>/
# (templates in its impl/), sources in src/<name>/ (all *.cpp there unless SOURCES is given),
# target pcl_grasp_envelope_<name>, exported as pcl_grasp_envelope::<name> in its own export
# set so that a consumer loads only the modules (and external dependencies) it asks for.
# DEPENDS names the modules below it; the layering check (cmake/CheckLayering.cmake) allows a
# module's files to include only its own headers and those of its transitive DEPENDS.
# FIND_DEPENDENCIES is the CMake code the package config runs before loading the module's
# targets (find_dependency calls for its PUBLIC external libraries).

function(pcl_ge_add_module name)
  cmake_parse_arguments(M "" "FIND_DEPENDENCIES" "DEPENDS;PUBLIC;PRIVATE;SOURCES" ${ARGN})
  if(M_SOURCES)
    set(sources ${M_SOURCES})
  else()
    file(GLOB sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/${name}/*.cpp)
  endif()
  set(target pcl_grasp_envelope_${name})
  add_library(${target} SHARED ${sources})
  add_library(pcl_grasp_envelope::${name} ALIAS ${target})
  target_include_directories(${target} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
    $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_compile_features(${target} PUBLIC cxx_std_17)
  set(deps)
  foreach(d ${M_DEPENDS})
    list(APPEND deps pcl_grasp_envelope_${d})
  endforeach()
  target_link_libraries(${target} PUBLIC ${deps} ${M_PUBLIC} PRIVATE ${M_PRIVATE})
  target_compile_definitions(${target} PRIVATE ${PCL_GE_PCL_DEFINITIONS})
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wno-unused-parameter)
  set_target_properties(${target} PROPERTIES
    EXPORT_NAME ${name}
    VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
  install(TARGETS ${target} EXPORT pcl_grasp_envelope_${name}Targets
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/pcl_grasp_envelope/${name}
    DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/pcl_grasp_envelope)
  install(EXPORT pcl_grasp_envelope_${name}Targets NAMESPACE pcl_grasp_envelope::
    DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pcl_grasp_envelope)

  set_property(GLOBAL APPEND PROPERTY PCL_GE_MODULES ${name})
  set_property(GLOBAL PROPERTY PCL_GE_MODULE_DEPENDS_${name} ${M_DEPENDS})
  set_property(GLOBAL PROPERTY PCL_GE_MODULE_FIND_${name} "${M_FIND_DEPENDENCIES}")
endfunction()

# Writes <file>: the modules in dependency order and what each depends on, for the layering
# check and the package config.
function(pcl_ge_write_module_dependencies file)
  get_property(modules GLOBAL PROPERTY PCL_GE_MODULES)
  set(text "set(PCL_GE_MODULES ${modules})\n")
  foreach(m ${modules})
    get_property(deps GLOBAL PROPERTY PCL_GE_MODULE_DEPENDS_${m})
    string(APPEND text "set(PCL_GE_MODULE_DEPENDS_${m} ${deps})\n")
  endforeach()
  file(WRITE ${file} "${text}")
endfunction()
