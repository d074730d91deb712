# Snakemake 9 profile: every job of workflow/Snakefile submitted to SLURM with sbatch, through
# snakemake-executor-plugin-slurm 2.8 (pinned in scripts/requirements.txt). Run Snakemake itself
# on a login node (or in a long, 1-core job), from a folder on the shared filesystem:
#   .venv/bin/snakemake -s workflow/Snakefile --configfile my.yaml --profile workflow/profiles/slurm
# Each job's threads become --cpus-per-task, mem_mb --mem, runtime (minutes) -t; the Snakefile
# sizes them per rule (config key `resources`). Set your site's account and partition below.
executor: slurm

# Jobs queued or running at once, and how fast they are submitted (the controller's limit).
jobs: 100
max-jobs-per-timespan: "10/1s"
max-status-checks-per-second: 1

# Seconds to wait for a job's output to show up on the shared filesystem after the job ends.
latency-wait: 60

# One take's failure does not stop the others; a failed job is retried once (a chunk resumes
# from its last finished frame, so a retry costs only the frame in progress).
keep-going: true
retries: 1
# Outputs of jobs killed with the workflow are only sentinels, templates and eval.json (never
# a hair4d output folder), so deleting them on the next run loses no finished frame.
rerun-incomplete: true
printshellcmds: true

default-resources:
  slurm_account: "your_account"      # sbatch -A; or drop it and set slurm-no-account: true
  slurm_partition: "your_partition"  # sbatch -p
  mem_mb: 1000
  runtime: 30                        # minutes
# The Snakefile's per-rule figures win over default-resources; to change one rule's, e.g.:
# set-resources:
#   chunk:
#     mem_mb: 1500
#     slurm_partition: "short"
# set-threads:
#   chunk: 4

# The plugin's own settings (snakemake --help lists all, as --slurm-*).
slurm-logdir: "logs/slurm"            # sbatch logs, relative to the working directory
slurm-keep-successful-logs: false     # failed jobs' logs are always kept
slurm-jobname-prefix: "hair4d"
slurm-init-seconds-before-status-checks: 40
# slurm-qos: "normal"
# slurm-efficiency-report: true       # CPU and memory use per job at the end (needs sacct)
