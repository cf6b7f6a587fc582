# A downstream project: builds only against the installed package.
cmake_minimum_required(VERSION 3.20)
# CXX only: the package config enables C itself when a module it loads needs it (VTK).
project(pcl_ge_example LANGUAGES CXX)
find_package(pcl_grasp_envelope REQUIRED)
add_executable(pcl_ge_example example.cpp)
target_link_libraries(pcl_ge_example PRIVATE pcl_grasp_envelope::pcl_grasp_envelope)
