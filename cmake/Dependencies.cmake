# Dependencies shared by the build tree and (through pcl_grasp_envelopeConfig.cmake) by users.
# The Debian packages behind them are listed once, in scripts/debian-packages.txt.

# find_package(PNG) first silences PCL's png/pcap warning; libpng also reads/writes depth PNGs.
find_package(PNG REQUIRED)
set(PCL_GE_PCL_CORE_COMPONENTS common io kdtree search octree features sample_consensus segmentation filters surface)
find_package(PCL 1.12 REQUIRED COMPONENTS ${PCL_GE_PCL_CORE_COMPONENTS})
find_package(PCL 1.12 QUIET COMPONENTS visualization)
set(PCL_GE_PCL_CORE_TARGETS)
foreach(c ${PCL_GE_PCL_CORE_COMPONENTS})
  list(APPEND PCL_GE_PCL_CORE_TARGETS pcl_${c})
endforeach()
# PCL's definitions are -D flags only (never -march): keep them for ABI agreement with Debian's PCL.
set(PCL_GE_PCL_DEFINITIONS)
foreach(d ${PCL_DEFINITIONS})
  if(d MATCHES "^-D")
    string(REGEX REPLACE "^-D" "" d "${d}")
    list(APPEND PCL_GE_PCL_DEFINITIONS ${d})
  endif()
endforeach()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(embree 3 REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(nlohmann_json 3 REQUIRED)
find_package(tsl-robin-map REQUIRED)
