add_library(hair4d_calib_test_fixtures STATIC synthetic_board.cc)
target_link_libraries(hair4d_calib_test_fixtures PUBLIC hair4d_calib)

hair4d_add_test(NAME calib_bundle_adjustment_test SRCS bundle_adjustment_test.cc
                DEPS hair4d_calib hair4d_calib_test_fixtures Ceres::ceres)
hair4d_add_test(NAME calib_corner_detection_test SRCS corner_detection_test.cc
                DEPS hair4d_calib hair4d_calib_test_fixtures)
hair4d_add_test(NAME calib_calibration_test SRCS calibration_test.cc
                DEPS hair4d_calib hair4d_calib_test_fixtures nlohmann_json::nlohmann_json)
hair4d_add_test(NAME calib_calibrate_command_test SRCS calibrate_command_test.cc
                DEPS hair4d_calib hair4d_calib_test_fixtures nlohmann_json::nlohmann_json)
hair4d_add_test(NAME calib_stream_calibration_test SRCS stream_calibration_test.cc
                DEPS hair4d_calib hair4d_calib_test_fixtures nlohmann_json::nlohmann_json)
