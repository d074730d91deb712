hair4d_add_library(
  NAME hair4d_mesh
  SRCS depth_mesh.cc oriented_points.cc
  PUBLIC_DEPS hair4d_stereo hair4d_io)
