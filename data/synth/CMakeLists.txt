hair4d_add_library(
  NAME hair4d_synth
  SRCS head.cc hair_model.cc motion.cc rig_presets.cc renderer.cc capture_writer.cc
  PUBLIC_DEPS hair4d_io hair4d_geometry hair4d_util Eigen3::Eigen ${OpenCV_LIBS}
  PRIVATE_DEPS Threads::Threads nlohmann_json::nlohmann_json)
