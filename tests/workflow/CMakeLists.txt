# The Snakemake workflow (workflow/Snakefile): its dry runs, its messages for a bad config, the
# SLURM profile's sbatch lines (stand-in SLURM commands), and a small run killed and resumed. Python's unittest, run by the Python of the virtual
# environment scripts/setup.sh makes (it has the pinned Snakemake): <repo>/.venv, or
# $HAIR4D_VENV at configure time. Jobs run with the local executor; SLURM is not installed here.
if(DEFINED ENV{HAIR4D_VENV})
  set(hair4d_workflow_python "$ENV{HAIR4D_VENV}/bin/python3")
else()
  set(hair4d_workflow_python "${PROJECT_SOURCE_DIR}/.venv/bin/python3")
endif()
foreach(suite DryRun BadInput SlurmProfile EndToEnd)
  string(REGEX REPLACE "([a-z])([A-Z])" "\\1_\\2" name "${suite}")
  string(TOLOWER "workflow_${name}" name)
  add_test(NAME ${name}
           COMMAND ${hair4d_workflow_python} ${CMAKE_CURRENT_SOURCE_DIR}/workflow_test.py -v ${suite})
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "HAIR4D_BINARY=$<TARGET_FILE:hair4d>"
                                          TIMEOUT 600 LABELS workflow)
endforeach()
