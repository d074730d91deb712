hair4d_add_test(NAME mesh_depth_mesh_test SRCS depth_mesh_test.cc DEPS hair4d_mesh)
