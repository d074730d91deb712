hair4d_add_test(NAME apps_pipeline_test SRCS pipeline_test.cc
                DEPS hair4d_io hair4d_orientation nlohmann_json::nlohmann_json ${OpenCV_LIBS})
hair4d_add_test(NAME apps_walkthrough_test SRCS walkthrough_test.cc
                DEPS hair4d_io nlohmann_json::nlohmann_json ${OpenCV_LIBS})
hair4d_add_test(NAME apps_figures_test SRCS figures_test.cc
                DEPS hair4d_util nlohmann_json::nlohmann_json)
hair4d_add_test(NAME apps_eval_strands_test SRCS eval_strands_test.cc
                DEPS hair4d_strands hair4d_io nlohmann_json::nlohmann_json ${OpenCV_LIBS})
hair4d_add_test(NAME apps_export_usd_test SRCS export_usd_test.cc DEPS hair4d_pipeline)
hair4d_add_test(NAME apps_chunk_test SRCS chunk_test.cc
                DEPS hair4d_io hair4d_util nlohmann_json::nlohmann_json)
hair4d_add_test(NAME apps_report_test SRCS report_test.cc
                DEPS hair4d_pipeline nlohmann_json::nlohmann_json ${OpenCV_LIBS})
hair4d_add_test(NAME apps_eval_head_pose_test SRCS eval_head_pose_test.cc
                DEPS hair4d_util nlohmann_json::nlohmann_json Eigen3::Eigen)
hair4d_add_test(NAME apps_synth_head_motion_test SRCS synth_head_motion_test.cc
                DEPS hair4d_util nlohmann_json::nlohmann_json)
