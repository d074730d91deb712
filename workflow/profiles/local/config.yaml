# Snakemake 9 profile: every job on this machine (2 cores; a job's threads count against them).
#   .venv/bin/snakemake -s workflow/Snakefile --configfile my.yaml --profile workflow/profiles/local
cores: 2
keep-going: true
rerun-incomplete: true
printshellcmds: true
