hair4d_add_test(NAME mesh_depth_mesh_test SRCS depth_mesh_test.cc DEPS hair4d_mesh)
hair4d_add_test(NAME mesh_oriented_points_test SRCS oriented_points_test.cc DEPS hair4d_mesh)
