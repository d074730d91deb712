hair4d_add_library(
  NAME hair4d_pipeline
  SRCS
    commands.cc
    frame_pipeline.cc
    frame_range.cc
    head_pass.cc
    head_pose_file.cc
    masks.cc
    merge.cc
    option_table.cc
    options.cc
    output_folder.cc
    python_env.cc
    run_journal.cc
    run_report.cc
    scoring.cc
    sequence_pipeline.cc
    sequence_runner.cc
    strand_pass.cc
    strands_usd.cc
    template_file.cc
  PUBLIC_DEPS hair4d_temporal hair4d_strands hair4d_stereo hair4d_mesh hair4d_io hair4d_eval hair4d_masks
              nlohmann_json::nlohmann_json)
# The helper scripts (scripts/*.py) and their Python environment are found in the source tree.
set_source_files_properties(python_env.cc PROPERTIES COMPILE_DEFINITIONS
                            HAIR4D_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
