# One source per line, alphabetical, so that both stereo authors can edit the list.
hair4d_add_library(
  NAME hair4d_stereo
  SRCS
    aggregation.cc
    depth_ordering.cc
    frame_stereo.cc
    label_band.cc
    label_range.cc
    line_cost.cc
    line_fusion.cc
    mrf.cc
    ncc_cost.cc
    orientation_cost.cc
    refinement.cc
    strand_direction.cc
    support_maps.cc
    view_support.cc
  PUBLIC_DEPS hair4d_geometry hair4d_orientation ${OpenCV_LIBS})
