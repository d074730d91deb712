hair4d_add_test(NAME geometry_camera_test SRCS camera_test.cc DEPS hair4d_geometry)
