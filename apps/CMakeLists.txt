add_executable(hair4d main.cc chunk_commands.cc commands.cc console.cc eval_command.cc head_command.cc masks_command.cc
               reconstruct_command.cc strands_command.cc track_command.cc)
target_link_libraries(hair4d PRIVATE hair4d_pipeline CLI11::CLI11 nlohmann_json::nlohmann_json)

# hair4d synth (data/synth)
target_sources(hair4d PRIVATE synth_command.cc)
target_link_libraries(hair4d PRIVATE hair4d_synth)

# hair4d calibrate (core/calib)
target_sources(hair4d PRIVATE calibrate_command.cc)
target_link_libraries(hair4d PRIVATE hair4d_calib)

# hair4d export-usd (pipeline/strands_usd.h; runs scripts/strands_usd.py)
target_sources(hair4d PRIVATE export_usd_command.cc)

# hair4d report (pipeline/run_report.h; runs scripts/run_report.py)
target_sources(hair4d PRIVATE report_command.cc)
