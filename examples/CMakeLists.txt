# A downstream project: builds only against the installed package.
cmake_minimum_required(VERSION 3.20)
# CXX only: the package config enables C itself when a module it loads needs it (VTK).
project(pcl_ge_example LANGUAGES CXX)
find_package(pcl_grasp_envelope REQUIRED)
add_executable(pcl_ge_example example.cpp)
target_link_libraries(pcl_ge_example PRIVATE pcl_grasp_envelope::pcl_grasp_envelope)
# The examples of the README and docs/gripper.md, built the same way.
add_executable(grasp_pointed_object grasp_pointed_object.cpp)
target_link_libraries(grasp_pointed_object PRIVATE pcl_grasp_envelope::pcl_grasp_envelope)
add_executable(fuse_and_mesh fuse_and_mesh.cpp)
target_link_libraries(fuse_and_mesh PRIVATE pcl_grasp_envelope::pcl_grasp_envelope)
