hair4d_add_library(
  NAME hair4d_calib
  SRCS calibration_board.cc corner_detection.cc intrinsics.cc extrinsics.cc
       bundle_adjustment.cc calibration.cc calibration_io.cc stream_calibration.cc
  PUBLIC_DEPS hair4d_io
  PRIVATE_DEPS Ceres::ceres nlohmann_json::nlohmann_json)
