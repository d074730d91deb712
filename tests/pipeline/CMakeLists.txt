hair4d_add_test(NAME pipeline_options_test SRCS options_test.cc DEPS hair4d_pipeline)
hair4d_add_test(NAME pipeline_frame_pipeline_test SRCS frame_pipeline_test.cc
                DEPS hair4d_pipeline hair4d_synth)
hair4d_add_test(NAME pipeline_sequence_pipeline_test SRCS sequence_pipeline_test.cc
                DEPS hair4d_pipeline hair4d_synth)
hair4d_add_test(NAME pipeline_sequence_runner_test SRCS sequence_runner_test.cc
                DEPS hair4d_pipeline)
hair4d_add_test(NAME pipeline_masks_test SRCS masks_test.cc DEPS hair4d_pipeline hair4d_synth)
hair4d_add_test(NAME pipeline_scoring_test SRCS scoring_test.cc DEPS hair4d_pipeline)
hair4d_add_test(NAME pipeline_output_folder_test SRCS output_folder_test.cc DEPS hair4d_pipeline)
hair4d_add_test(NAME pipeline_strand_scoring_test SRCS strand_scoring_test.cc DEPS hair4d_pipeline)
hair4d_add_test(NAME pipeline_python_env_test SRCS python_env_test.cc DEPS hair4d_pipeline)
hair4d_add_test(NAME pipeline_strands_usd_test SRCS strands_usd_test.cc DEPS hair4d_pipeline)
hair4d_add_test(NAME pipeline_run_report_test SRCS run_report_test.cc DEPS hair4d_pipeline)
