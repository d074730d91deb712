hair4d_add_library(
  NAME hair4d_io
  SRCS rig_json.cc image_io.cc exr_map.cc vtk_polydata.cc stream_discovery.cc timestamps_csv.cc
       stream_sync.cc capture_reader.cc
  PUBLIC_DEPS hair4d_geometry ${OpenCV_LIBS}
  PRIVATE_DEPS nlohmann_json::nlohmann_json OpenEXR::OpenEXR
               VTK::CommonCore VTK::CommonMisc VTK::CommonDataModel VTK::IOXML
               VTK::IOXMLParser)
