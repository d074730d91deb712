hair4d_add_test(NAME eval_depth_eval_test SRCS depth_eval_test.cc DEPS hair4d_eval)
hair4d_add_test(NAME eval_strand_distance_test SRCS strand_distance_test.cc DEPS hair4d_eval)
hair4d_add_test(NAME eval_error_image_test SRCS error_image_test.cc DEPS hair4d_eval)
