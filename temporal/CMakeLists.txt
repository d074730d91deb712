hair4d_add_library(
  NAME hair4d_temporal
  SRCS deformation_graph.cc nonrigid_fit.cc template_mesh.cc
  PUBLIC_DEPS hair4d_geometry
  PRIVATE_DEPS Ceres::ceres)
