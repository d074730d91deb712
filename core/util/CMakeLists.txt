hair4d_add_library(
  NAME hair4d_util
  SRCS file_util.cc parallel_for.cc progress.cc statistics.cc subprocess.cc timer.cc
  PUBLIC_DEPS Threads::Threads)
