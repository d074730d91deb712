hair4d_add_library(
  NAME hair4d_eval
  SRCS depth_eval.cc error_image.cc head_pose_eval.cc strand_distance.cc strand_eval.cc
       strand_image.cc
  PUBLIC_DEPS hair4d_geometry ${OpenCV_LIBS})
