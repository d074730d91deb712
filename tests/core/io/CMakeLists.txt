hair4d_add_test(NAME io_rig_json_test SRCS rig_json_test.cc
                DEPS hair4d_io nlohmann_json::nlohmann_json)
hair4d_add_test(NAME io_exr_map_test SRCS exr_map_test.cc DEPS hair4d_io)
# The test reads and writes with VTK directly to check the files independently.
hair4d_add_test(NAME io_vtk_polydata_test SRCS vtk_polydata_test.cc
                DEPS hair4d_io VTK::CommonCore VTK::CommonDataModel VTK::IOXML)
hair4d_add_test(NAME io_capture_reader_test SRCS capture_reader_test.cc DEPS hair4d_io)
hair4d_add_test(NAME io_stream_discovery_test SRCS stream_discovery_test.cc DEPS hair4d_io)
hair4d_add_test(NAME io_timestamps_csv_test SRCS timestamps_csv_test.cc DEPS hair4d_io)
hair4d_add_test(NAME io_stream_sync_test SRCS stream_sync_test.cc DEPS hair4d_io)
hair4d_add_test(NAME io_image_io_test SRCS image_io_test.cc DEPS hair4d_io)
