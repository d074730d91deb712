hair4d_add_library(
  NAME hair4d_temporal
  SRCS deformation_graph.cc image_tracks.cc nonrigid_fit.cc template_mesh.cc depth_samples.cc depth_warp.cc sequence_tracker.cc trajectory_filter.cc temporal_metrics.cc strand_tracker.cc thin_plate_spline.cc motion_prior.cc head_tracker.cc
  PUBLIC_DEPS hair4d_mesh hair4d_strands hair4d_eval
  PRIVATE_DEPS Ceres::ceres)
