hair4d_add_test(NAME temporal_nonrigid_fit_test SRCS nonrigid_fit_test.cc DEPS hair4d_temporal Ceres::ceres)
hair4d_add_test(NAME temporal_template_mesh_test SRCS template_mesh_test.cc DEPS hair4d_temporal)
hair4d_add_test(NAME temporal_sequence_test SRCS sequence_test.cc DEPS hair4d_temporal)
