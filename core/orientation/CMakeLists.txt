hair4d_add_library(
  NAME hair4d_orientation
  SRCS
    filter_bank.cc
    orientation_field.cc
    orientation_preview.cc
  PUBLIC_DEPS hair4d_geometry ${OpenCV_LIBS} Threads::Threads)
