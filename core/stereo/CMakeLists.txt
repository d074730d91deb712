hair4d_add_library(
  NAME hair4d_stereo
  SRCS mrf.cc refinement.cc
  PUBLIC_DEPS hair4d_geometry hair4d_orientation ${OpenCV_LIBS})
