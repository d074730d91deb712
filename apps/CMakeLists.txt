add_executable(hair4d main.cc commands.cc)
target_link_libraries(hair4d PRIVATE hair4d_io CLI11::CLI11)

# hair4d calibrate (core/calib)
target_sources(hair4d PRIVATE calibrate_command.cc)
target_link_libraries(hair4d PRIVATE hair4d_calib)

# hair4d synth (data/synth)
target_sources(hair4d PRIVATE synth_command.cc)
target_link_libraries(hair4d PRIVATE hair4d_synth)
