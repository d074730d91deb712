
hair4d_add_benchmark(NAME stereo_mrf_bench SRCS mrf_bench.cc DEPS hair4d_stereo)
hair4d_add_benchmark(NAME orientation_bench SRCS orientation_bench.cc DEPS hair4d_orientation)
hair4d_add_benchmark(NAME synth_render_bench SRCS synth_render_bench.cc DEPS hair4d_synth)
hair4d_add_benchmark(NAME cost_bench SRCS cost_bench.cc DEPS hair4d_stereo)
