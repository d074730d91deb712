hair4d_add_library(
  NAME hair4d_geometry
  SRCS camera.cc rig.cc nearest_neighbors.cc
  PUBLIC_DEPS hair4d_util Eigen3::Eigen
  PRIVATE_DEPS flann::flann_cpp)
