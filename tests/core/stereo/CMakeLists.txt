hair4d_add_test(NAME stereo_mrf_test SRCS mrf_test.cc DEPS hair4d_stereo)
hair4d_add_test(NAME stereo_refinement_test SRCS refinement_test.cc DEPS hair4d_stereo)
