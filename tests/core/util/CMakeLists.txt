hair4d_add_test(NAME util_file_util_test SRCS file_util_test.cc DEPS hair4d_util)
hair4d_add_test(NAME util_parallel_for_test SRCS parallel_for_test.cc DEPS hair4d_util)
hair4d_add_test(NAME util_statistics_test SRCS statistics_test.cc DEPS hair4d_util)
hair4d_add_test(NAME util_subprocess_test SRCS subprocess_test.cc DEPS hair4d_util)
