hair4d_add_library(
  NAME hair4d_strands
  SRCS strand_set.cc strand_tracing.cc
  PUBLIC_DEPS hair4d_mesh hair4d_geometry hair4d_io)
