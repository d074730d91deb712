hair4d_add_test(NAME io_exr_map_test SRCS exr_map_test.cc DEPS hair4d_io)
