# Dependencies of the build tree. The Debian packages behind them are listed once, in
# scripts/debian-packages.txt; the package config (pcl_grasp_envelopeConfig.cmake.in) asks
# consumers only for the PUBLIC dependencies of the modules they load.

# find_package(PNG) first silences PCL's png/pcap warning; libpng also reads/writes depth PNGs.
find_package(PNG REQUIRED)
find_package(PCL 1.12 REQUIRED COMPONENTS common io kdtree search features sample_consensus segmentation filters registration)
find_package(PCL 1.12 QUIET COMPONENTS visualization)
# PCL's definitions are -D flags only (never -march). PCL's imported targets carry them to
# whoever links them; we also compile our own sources with them, privately.
set(PCL_GE_PCL_DEFINITIONS)
foreach(d ${PCL_DEFINITIONS})
  if(d MATCHES "^-D")
    string(REGEX REPLACE "^-D" "" d "${d}")
    list(APPEND PCL_GE_PCL_DEFINITIONS ${d})
  endif()
endforeach()
# PCL's OpenNI2 grabber (Debian's PCL has it): the io module's OpenNI2Source is built with it.
set(PCL_GE_HAVE_OPENNI2 OFF)
foreach(dir ${PCL_INCLUDE_DIRS})
  if(EXISTS ${dir}/pcl/pcl_config.h)
    file(STRINGS ${dir}/pcl/pcl_config.h _pcl_openni2 REGEX "^#define HAVE_OPENNI2")
    if(_pcl_openni2)
      set(PCL_GE_HAVE_OPENNI2 ON)
    endif()
  endif()
endforeach()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(embree 3 REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(nlohmann_json 3 REQUIRED)
find_package(tsl-robin-map REQUIRED)
find_package(Boost REQUIRED COMPONENTS program_options)
find_package(X11)
