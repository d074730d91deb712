hair4d_add_library(
  NAME hair4d_masks
  SRCS plate_mask.cc mask_eval.cc
  PUBLIC_DEPS hair4d_util ${OpenCV_LIBS})
