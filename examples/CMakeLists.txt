# A downstream project: builds only against the installed package.
cmake_minimum_required(VERSION 3.20)
project(pcl_ge_example LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(pcl_grasp_envelope REQUIRED)
add_executable(pcl_ge_example example.cpp)
target_link_libraries(pcl_ge_example PRIVATE pcl_grasp_envelope::pcl_grasp_envelope)
