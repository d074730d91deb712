# Config of workflow/Snakefile: hair4d over many takes, in frame chunks. Copy it, list your
# takes, and pass it with --configfile (without one, the Snakefile reads this file). Every key
# but `takes` may be left out; the value shown is the default. Unknown keys are errors.
# Paths are relative to the directory Snakemake runs in.

# Take name (letters, digits, _ . -; it names folders) -> capture folder (rig.json and
# cam*/NNNNNN.png, or one video per camera). The frame count comes from `hair4d info`.
takes:
  front: demo/capture_front
  back: demo/capture_back

# Where everything goes: OUT/takes/<take>/ holds each take's results (run.json,
# sequence/hair.pvd, strands/, eval.json, the report); OUT/work/ the chunks and sentinels;
# OUT/logs/ one log per job.
out: results

# Frames per chunk job, >= 1; the last chunk of a take takes the remainder. 50 frames run
# about 2.5 minutes on 2 threads (docs/BENCHMARKS.md). Each chunk registers the template
# afresh at its first frame; with overlap_frames and the head track the seam costs little (200
# frames in chunks of 50: jitter 1.2-1.5x one run's; docs/BENCHMARKS.md). At least the take's length
# gives one chunk per take.
chunk_frames: 50

# Frames each later chunk runs before its own first frame, [0, chunk_frames): over them
# `hair4d merge --overlap-frames` blends the earlier chunk's tracked meshes into the later
# one's, so the seam between two registrations is spread over W + 1 frame steps. Costs W frames
# of work per chunk (10 % at 50-frame chunks); docs/BENCHMARKS.md has the seam with and without.
overlap_frames: 5

# The frame the shared tracking template is built from (`hair4d template --frame`).
template_frame: 0

# One head pose track over each take (`hair4d head --template`, from the template's frame on;
# about 0.04-0.1 s a frame), given to every chunk (`run --head-poses`): a chunk then starts
# where the head's motion takes the template and anchors its hair to the same track, so chunks
# agree at their seams (back rig, 60 frames: 2.4 mm displacement error against 9.6 mm
# without; docs/BENCHMARKS.md). head_args: extra arguments of `hair4d head`, e.g. the fast
# head options of docs/BENCHMARKS.md for fast head motion.
head: true
head_args: []

# The hair4d binary; default <repo>/build/apps/hair4d. On a cluster: a path every node sees.
# hair4d: /shared/hair4d/build/apps/hair4d

# Worker threads of each template, chunk and strands job (hair4d --threads), >= 1.
threads: 2

# Extra arguments of `hair4d template` and of every `hair4d run` chunk: one set of options for
# the whole take (`hair4d merge` refuses chunks of different ones), e.g. [--no-image-tracks].
run_args: []

# Trace strands over each merged take (`hair4d strands`), with these extra arguments, e.g.
# [--strand-support-radius-m, "0.004"] on images smaller than 640x480, or [--no-usd].
strands: true
strand_args: []

# Score each take against its ground truth (`hair4d eval`), only where CAPTURE/groundtruth/
# exists; --sequence-only scores the tracked sequence alone (seconds, not minutes, per take).
eval: true
eval_sequence_only: true
eval_args: []

# One HTML page per take (`hair4d report`), the last job of each take.
report: true

# What each job asks the scheduler for: runtime (minutes) = max(min_runtime_min,
# runtime_factor x frames x seconds_per_frame / 60); memory in MB. seconds_per_frame and mem_mb
# come from docs/BENCHMARKS.md at 640x480 on 2 threads (reconstruct + track 2.0-2.8 s/frame,
# peak 0.7 GB); eval, merge and report are estimates. Raise them for larger images.
resources:
  seconds_per_frame:
    template: 5.0       # one frame, full label range
    head: 0.1           # the take's head pass
    chunk: 2.5          # reconstruct + track
    merge: 0.05         # hard links
    strands: 0.5        # mean 0.2-0.5, max 1.3 s
    eval: 25.0          # full eval with strands (15-20 s of it at 10,000 strands)
    eval_sequence: 1.0  # --sequence-only
    report: 0.1
  mem_mb:
    template: 1000
    head: 500
    chunk: 1000
    merge: 500
    strands: 1000
    eval: 2000
    report: 1000
  runtime_factor: 2.0
  min_runtime_min: 5
