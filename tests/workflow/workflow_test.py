"""Tests of the Snakemake workflow (workflow/Snakefile) with the hair4d binary $HAIR4D_BINARY.

Run by the Python of the virtual environment scripts/setup.sh makes (it has Snakemake):
    HAIR4D_BINARY=build/apps/hair4d .venv/bin/python3 tests/workflow/workflow_test.py -v DryRun
Suites: DryRun (the jobs and frame ranges of two takes), BadInput (clear messages at parse time),
SlurmProfile (the sbatch lines of workflow/profiles/slurm, against stand-in SLURM commands),
EndToEnd (two tiny takes run, killed, resumed, merged; under a minute on 2 cores). Each test
works in its own temporary folder (kept when HAIR4D_KEEP_TEST_DIRS is set). Jobs run with the
local executor only: SLURM is a lab's own installation.
"""

import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import unittest
import xml.etree.ElementTree as ElementTree

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SNAKEFILE = os.path.join(REPO, "workflow", "Snakefile")
SNAKEMAKE = os.path.join(os.path.dirname(sys.executable), "snakemake")
LOCAL_PROFILE = os.path.join(REPO, "workflow", "profiles", "local")
HAIR4D = os.path.abspath(
    os.environ.get("HAIR4D_BINARY", os.path.join(REPO, "build", "apps", "hair4d"))
)

# Tiny captures: the dry runs need only frame counts; the end-to-end run real reconstructions.
DRY_SYNTH = ["--preset", "demo", "--width", "64", "--height", "48", "--strands", "200", "--quiet"]
RUN_SYNTH = ["--preset", "demo", "--width", "160", "--height", "120", "--strands", "1500"]
RUN_SYNTH.append("--quiet")
FRAME_RATE_HZ = 100.0


def Run(args, cwd=None, timeout=600):
    return subprocess.run(
        args, cwd=cwd, capture_output=True, text=True, timeout=timeout, check=False
    )


def Synth(out, frames, synth_args, ground_truth=True):
    r = Run([HAIR4D, "synth", "--out", out, "--frames", str(frames)] + synth_args)
    if r.returncode != 0:
        raise RuntimeError(f"hair4d synth failed:\n{r.stdout}{r.stderr}")
    if not ground_truth:
        shutil.rmtree(os.path.join(out, "groundtruth"))


def WriteConfig(path, config):
    with open(path, "w") as f:
        json.dump(config, f, indent=1)  # JSON is YAML
    return path


def Snakemake(workdir, configfile, *args, timeout=600):
    return Run(
        [SNAKEMAKE, "-s", SNAKEFILE, "--configfile", configfile, "--cores", "2", *args],
        cwd=workdir,
        timeout=timeout,
    )


def Summary(workdir, configfile):
    """(rule, output file, plan) of every job of the workflow, from `snakemake --summary`."""
    r = Snakemake(workdir, configfile, "--summary")
    if r.returncode != 0:
        raise AssertionError(f"snakemake --summary failed:\n{r.stdout}{r.stderr}")
    rows = []
    lines = r.stdout.splitlines()
    header = next(i for i, line in enumerate(lines) if line.startswith("output_file\t"))
    for line in lines[header + 1 :]:
        fields = line.split("\t")
        if len(fields) >= 6:
            rows.append((fields[2], fields[0], fields[5]))
    return rows


def ExpectedJobs(take, chunks, eval_=True, strands=True, report=True, out="results"):
    jobs = {
        ("template", f"{out}/work/{take}/template.vtp"),
        ("head", f"{out}/work/{take}/head.done"),
        ("merge", f"{out}/work/{take}/merge.done"),
    }
    jobs |= {("chunk", f"{out}/work/{take}/chunks/{a}_{b}.done") for a, b in chunks}
    if strands:
        jobs.add(("strands", f"{out}/work/{take}/strands.done"))
    if eval_:
        jobs.add(("eval", f"{out}/takes/{take}/eval.json"))
    if report:
        jobs.add(("report", f"{out}/takes/{take}/report/index.html"))
    return jobs


def Commands(dry_run_output, subcommand):
    """The `hair4d <subcommand>` lines of `snakemake -n -p`."""
    pattern = rf"^(?:Shell command: )?({re.escape(HAIR4D)} {subcommand} .*)$"
    return re.findall(pattern, dry_run_output, re.MULTILINE)


class TempDirTest(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="hair4d_workflow_")
        if not os.environ.get("HAIR4D_KEEP_TEST_DIRS"):
            self.addCleanup(shutil.rmtree, self.dir, True)


class DryRun(TempDirTest):
    """Two takes: `a` (7 frames, ground truth) and `b` (6 frames, none), chunks of 3 frames."""

    @classmethod
    def setUpClass(cls):
        cls.captures = tempfile.mkdtemp(prefix="hair4d_workflow_captures_")
        Synth(os.path.join(cls.captures, "a"), 7, DRY_SYNTH)
        Synth(os.path.join(cls.captures, "b"), 6, DRY_SYNTH, ground_truth=False)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.captures, True)

    def Config(self, **keys):
        config = {
            "takes": {"a": os.path.join(self.captures, "a"), "b": os.path.join(self.captures, "b")},
            "out": "results",
            "chunk_frames": 3,
            "overlap_frames": 1,
            "hair4d": HAIR4D,
        }
        config.update(keys)
        return WriteConfig(os.path.join(self.dir, "config.yaml"), config)

    def test_two_takes_list_template_chunks_merge_strands_eval_report(self):
        rows = Summary(self.dir, self.Config())
        jobs = {(rule, path) for rule, path, _ in rows}
        expected = ExpectedJobs("a", [(0, 3), (3, 6), (6, 7)]) | ExpectedJobs(
            "b", [(0, 3), (3, 6)], eval_=False
        )
        self.assertEqual(jobs, expected)
        self.assertTrue(all(plan == "update pending" for _, _, plan in rows), rows)

    def test_each_chunk_runs_its_frame_range_with_the_shared_template(self):
        r = Snakemake(self.dir, self.Config(run_args=["--no-image-tracks"]), "-n", "-p")
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        runs = Commands(r.stdout, "run")
        chunks = []
        for command in runs:
            take = re.search(r"--capture \S*/(\w+) ", command).group(1)
            first, end = re.search(r"--out \S*/chunks/(\d+)_(\d+) ", command).groups()
            # A later chunk's run starts overlap_frames (1) before its own frames.
            run_first = max(0, int(first) - 1)
            self.assertIn(f"--frames {run_first}:{end} ", command)
            self.assertIn(f"--out results/work/{take}/chunks/{first}_{end} ", command)
            chunks.append((take, int(first), int(end)))
            self.assertIn(f"--template results/work/{take}/template.vtp ", command)
            # Every chunk on the take's one head track.
            self.assertIn(f"--head-poses results/work/{take}/head/head/head_pose.json ", command)
            self.assertIn("--no-strands", command)
            self.assertIn("--no-image-tracks", command)
        self.assertEqual(
            sorted(chunks), [("a", 0, 3), ("a", 3, 6), ("a", 6, 7), ("b", 0, 3), ("b", 3, 6)]
        )
        merges = Commands(r.stdout, "merge")
        self.assertEqual(len(merges), 2, r.stdout)
        merge_a = next(m for m in merges if "takes/a " in m)
        self.assertIn("--overlap-frames 1 ", merge_a)
        # The chunks in frame order.
        self.assertRegex(merge_a, r"chunks/0_3 \S*chunks/3_6 \S*chunks/6_7 ")

    def test_one_chunk_when_the_chunk_is_longer_than_the_take(self):
        rows = Summary(self.dir, self.Config(chunk_frames=50))
        chunks = sorted(path for rule, path, _ in rows if rule == "chunk")
        self.assertEqual(
            chunks, ["results/work/a/chunks/0_7.done", "results/work/b/chunks/0_6.done"]
        )

    def test_without_strands_eval_or_report(self):
        rows = Summary(self.dir, self.Config(strands=False, report=False))
        rules = sorted({rule for rule, _, _ in rows})
        self.assertEqual(rules, ["chunk", "eval", "head", "merge", "template"])
        r = Snakemake(self.dir, self.Config(strands=False, eval_sequence_only=False), "-n", "-p")
        evals = Commands(r.stdout, "eval")
        self.assertEqual(len(evals), 1, r.stdout)
        self.assertIn("--no-strands", evals[0])
        self.assertNotIn("--sequence-only", evals[0])
        rows = Summary(self.dir, self.Config(eval=False, report=False))
        self.assertNotIn("eval", {rule for rule, _, _ in rows})

    def test_resources_scale_with_the_chunk_length(self):
        config = self.Config(
            chunk_frames=3,
            resources={"seconds_per_frame": {"chunk": 600}, "mem_mb": {"chunk": 1234}},
        )
        r = Snakemake(self.dir, config, "-n")
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        # 2 x 3 frames x 600 s = 60 min for 0:3; later chunks run one overlap frame more
        # (3:6 runs 2:6, 80 min; the 1-frame chunk 6:7 runs 5:7, 40 min).
        blocks = r.stdout.split("rule ")
        chunk = [b for b in blocks if b.startswith("chunk:")]
        self.assertEqual(len(chunk), 5)
        for block in chunk:
            frames = re.search(r"first=(\d+), end=(\d+)", block).groups()
            run_first = max(0, int(frames[0]) - 1)
            minutes = 2 * (int(frames[1]) - run_first) * 600 // 60
            self.assertRegex(block, rf"runtime={minutes}\b")
            self.assertRegex(block, r"mem_mb=1234\b")
            self.assertRegex(block, r"threads: 2\b")


class BadInput(TempDirTest):
    def Expect(self, config, key, reason):
        path = WriteConfig(os.path.join(self.dir, "my config.yaml"), {"hair4d": HAIR4D, **config})
        r = Snakemake(self.dir, path, "-n")
        output = r.stdout + r.stderr
        self.assertNotEqual(r.returncode, 0, output)
        self.assertIn(f"{path}: {key}: ", output)
        self.assertRegex(output, reason)
        return output

    def Capture(self):
        capture = os.path.join(self.dir, "capture")
        os.makedirs(capture, exist_ok=True)
        return capture

    def test_capture_that_does_not_exist(self):
        missing = os.path.join(self.dir, "no_such_capture")
        self.Expect(
            {"takes": {"front": missing}},
            "takes.front",
            f"capture folder {missing} does not exist",
        )

    def test_chunk_size_zero(self):
        self.Expect(
            {"takes": {"a": self.Capture()}, "chunk_frames": 0},
            "chunk_frames",
            "must be a whole number of at least 1, got 0",
        )

    def test_chunk_size_negative(self):
        self.Expect(
            {"takes": {"a": self.Capture()}, "chunk_frames": -5},
            "chunk_frames",
            "must be a whole number of at least 1, got -5",
        )

    def test_overlap_not_shorter_than_a_chunk(self):
        self.Expect(
            {"takes": {"a": self.Capture()}, "chunk_frames": 4, "overlap_frames": 4},
            "overlap_frames",
            r"must be a whole number from 0 to chunk_frames - 1 \(3\), got 4",
        )

    def test_capture_with_no_frames(self):
        # A capture with its rig but no frame in any camera folder.
        capture = os.path.join(self.dir, "empty")
        Synth(capture, 1, DRY_SYNTH, ground_truth=False)
        for name in os.listdir(capture):
            if os.path.isdir(os.path.join(capture, name)):
                shutil.rmtree(os.path.join(capture, name))
                os.makedirs(os.path.join(capture, name))
        self.Expect({"takes": {"empty": capture}}, "takes.empty", "no frames")

    def test_unknown_key(self):
        self.Expect(
            {"takes": {"a": self.Capture()}, "chunk_size": 10}, "chunk_size", "unknown key"
        )

    def test_hair4d_that_is_not_there(self):
        self.Expect(
            {"takes": {"a": self.Capture()}, "hair4d": "/nonexistent/hair4d"},
            "hair4d",
            "/nonexistent/hair4d is not an executable",
        )


def Stat(path):
    with open(path, "rb") as f:
        return os.stat(path).st_mtime_ns, f.read()


def VtpPointCount(path):
    """The point count of a VTK XML PolyData file (ValueError when it is not one)."""
    with open(path, "rb") as f:
        head = f.read(8192).decode("latin-1")
    if not re.search(r'<VTKFile type="PolyData"', head):
        raise ValueError(f"{path}: not a VTK XML PolyData file")
    return int(re.search(r'<Piece NumberOfPoints="(\d+)"', head).group(1))


def PvdEntries(path):
    """(timestep, file) of each DataSet of a .pvd collection, in file order."""
    root = ElementTree.parse(path).getroot()
    return [(float(d.get("timestep")), d.get("file")) for d in root.iter("DataSet")]


def JournalFrames(folder):
    """The frames a hair4d output folder's run.json records as finished (written atomically,
    after each frame's outputs)."""
    try:
        with open(os.path.join(folder, "run.json")) as f:
            return sorted(int(k) for k in json.load(f).get("frames", {}))
    except (OSError, ValueError):
        return []


def HasSubcommand(name):
    """True when `hair4d --help` lists the subcommand."""
    listing = Run([HAIR4D, "--help"]).stdout
    return re.search(rf"^\s+{re.escape(name)}\s", listing, re.MULTILINE) is not None


class EndToEnd(TempDirTest):
    """Two takes of 6 frames, chunks of 3 (two per take), 1 thread per job on 2 cores: killed
    (Ctrl-C to its process group) while a chunk is half done, then rerun with the same command."""

    FRAMES = 6
    CHUNK = 3
    OVERLAP = 1  # overlap_frames: a later chunk's run starts a frame early

    def WaitForHalfDoneChunk(self, process, log_path, work, timeout_s=300):
        """Chunk folders Snakemake reported finished, and the depth maps of the finished frames
        (those run.json records) of a chunk that has frames left to do, once both exist."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and process.poll() is None:
            with open(log_path) as f:
                log = f.read()
            jobs = re.findall(
                r"rule chunk:\n    input: .*\n    output: (\S+)\.done\n"
                r"(?:    .*\n)*?    jobid: (\d+)",
                log,
            )
            outputs = {jobid: path for path, jobid in jobs}
            done = set(re.findall(r"Finished jobid: (\d+) \(Rule: chunk\)", log))
            finished = [os.path.join(self.dir, outputs[j]) for j in done if j in outputs]
            half = {}
            for jobid, path in outputs.items():
                chunk = os.path.join(self.dir, path)
                frames = JournalFrames(chunk)
                first, end = (int(n) for n in os.path.basename(chunk).split("_"))
                first = max(0, first - self.OVERLAP) if first > 0 else 0  # where its run starts
                # At least one frame to go: a chunk whose frames are all recorded may be one
                # whose job ended but that Snakemake has not reported yet.
                if jobid not in done and 0 < len(frames) < end - first:
                    depth = os.path.join(chunk, "depth", "cam0")
                    half[chunk] = [os.path.join(depth, f"{i:06d}.exr") for i in frames]
            if finished and half:
                return finished, half
            time.sleep(0.05)
        self.fail("the workflow ended, or took too long, before a chunk was half done")

    def test_killed_workflow_resumes_and_merges_every_frame(self):
        captures = os.path.join(self.dir, "captures")
        Synth(os.path.join(captures, "a"), self.FRAMES, RUN_SYNTH)
        Synth(os.path.join(captures, "b"), self.FRAMES, RUN_SYNTH, ground_truth=False)
        report = HasSubcommand("report")
        if not report:
            print("note: this hair4d has no `report` subcommand; the report jobs are left out")
        config = WriteConfig(
            os.path.join(self.dir, "config.yaml"),
            {
                "takes": {"a": os.path.join(captures, "a"), "b": os.path.join(captures, "b")},
                "out": "results",
                "chunk_frames": self.CHUNK,
                "overlap_frames": self.OVERLAP,
                "hair4d": HAIR4D,
                "threads": 1,
                "run_args": ["--no-image-tracks"],
                "strand_args": ["--strand-support-radius-m", "0.005", "--no-usd"],
                "eval_sequence_only": True,
                "report": report,
            },
        )
        # The local profile (2 cores, --rerun-incomplete), as README says to run it.
        command = [SNAKEMAKE, "-s", SNAKEFILE, "--configfile", config, "--profile", LOCAL_PROFILE]
        work = os.path.join(self.dir, "results", "work")

        # 1. Start, and kill it as Ctrl-C would once one chunk is done and another half done.
        log_path = os.path.join(self.dir, "first.log")
        with open(log_path, "w") as log:
            process = subprocess.Popen(
                command, cwd=self.dir, stdout=log, stderr=subprocess.STDOUT, start_new_session=True
            )
            try:
                finished, half = self.WaitForHalfDoneChunk(process, log_path, work)
                os.killpg(process.pid, signal.SIGINT)
                process.wait(timeout=120)
            finally:
                if process.poll() is None:
                    os.killpg(process.pid, signal.SIGKILL)
                    process.wait()
        self.assertNotEqual(process.returncode, 0, "the killed workflow reported success")
        kept = {}
        for chunk in finished:
            for path in (chunk + ".done", os.path.join(chunk, "run.json")):
                kept[path] = Stat(path)
        for frames in half.values():
            for path in frames:
                kept[path] = Stat(path)
        # Frames of the unfinished chunks finished when the workflow stopped (hair4d finishes
        # the frame in progress on Ctrl-C).
        unfinished = {
            c: len(JournalFrames(c)) for c in half if not os.path.exists(c + ".done")
        }
        self.assertTrue(unfinished, "no chunk was left unfinished by the kill")

        # 2. The same command again finishes the workflow.
        r = Run(command, cwd=self.dir)
        with open(os.path.join(self.dir, "second.log"), "w") as f:
            f.write(r.stdout + r.stderr)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        for path, before in kept.items():
            self.assertEqual(Stat(path), before, f"{path} rewritten: finished work redone")
        # A chunk that was half done resumed: the rerun computed only its remaining frames.
        for chunk, done in unfinished.items():
            take, name = chunk.split(os.sep)[-3], os.path.basename(chunk)
            with open(os.path.join(self.dir, "results", "logs", take, f"chunk_{name}.log")) as f:
                now = [int(n) for n in re.findall(r"(\d+) reconstructed now", f.read())]
            runs = self.CHUNK + (self.OVERLAP if not name.startswith("0_") else 0)
            self.assertEqual(now, [runs - done], f"chunk {chunk}: {done} frames were done")

        # 3. Every take is one output folder over all frames.
        for take in ("a", "b"):
            out = os.path.join(self.dir, "results", "takes", take)
            entries = PvdEntries(os.path.join(out, "sequence", "hair.pvd"))
            self.assertEqual(
                [f for _, f in entries], [f"hair_{i:06d}.vtp" for i in range(self.FRAMES)], take
            )
            for i, (t, _) in enumerate(entries):
                self.assertAlmostEqual(t, i / FRAME_RATE_HZ, places=6)
            counts = {VtpPointCount(os.path.join(out, "sequence", f)) for _, f in entries}
            self.assertEqual(len(counts), 1, f"take {take}: point counts {counts}")
            self.assertGreater(counts.pop(), 0)
            with open(os.path.join(out, "run.json")) as f:
                run = json.load(f)
            self.assertEqual(sorted(int(k) for k in run["frames"]), list(range(self.FRAMES)))
            self.assertIn("chunks", run)
            # The merged frames are the chunks' files, hard-linked (one filesystem: `out`).
            merged_name = "hair_000004.vtp"
            merged = os.stat(os.path.join(out, "sequence", merged_name))
            chunk = os.stat(os.path.join(work, take, "chunks", "3_6", "sequence", merged_name))
            self.assertEqual(merged.st_ino, chunk.st_ino)
            strands = PvdEntries(os.path.join(out, "strands", "strands.pvd"))
            self.assertEqual(len(strands), self.FRAMES, take)
            self.assertTrue(os.path.exists(os.path.join(work, take, "strands.done")))
            # The take's one head track, beside its frames.
            with open(os.path.join(out, "head", "head_pose.json")) as f:
                self.assertEqual(len(json.load(f)["frames"]), self.FRAMES, take)
            self.assertEqual(os.path.exists(os.path.join(out, "eval.json")), take == "a")
            page = os.path.join(out, "report", "index.html")
            self.assertEqual(os.path.exists(page), report)
            if report:
                with open(page) as f:
                    self.assertIn("<html", f.read(4096).lower())

        # 4. Nothing is left to do.
        r = Snakemake(self.dir, config, "-n")
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn("Nothing to be done", r.stdout + r.stderr)


class SlurmProfile(TempDirTest):
    """workflow/profiles/slurm with the pinned executor plugin, against stand-ins for SLURM's
    commands (no SLURM here): each job is one sbatch with its account, partition, threads,
    memory and minutes. The jobs never run; the workflow is stopped after the submissions."""

    FAKE_SBATCH = """#!/bin/sh
echo "$*" >> "{log}"
cat > /dev/null
echo 4242
"""

    def test_each_job_is_one_sbatch_with_its_resources(self):
        Synth(os.path.join(self.dir, "a"), 2, DRY_SYNTH)
        Synth(os.path.join(self.dir, "b"), 2, DRY_SYNTH)
        bin_dir = os.path.join(self.dir, "bin")
        os.makedirs(bin_dir)
        sbatch_log = os.path.join(self.dir, "sbatch.log")
        scripts = {
            "sbatch": self.FAKE_SBATCH.format(log=sbatch_log),
            "sacctmgr": "#!/bin/sh\necho your_account\n",  # the profile's account is valid
        }
        for name in ("sacct", "squeue", "scontrol", "sinfo", "sshare"):
            scripts[name] = "#!/bin/sh\nexit 0\n"
        for name, text in scripts.items():
            with open(os.path.join(bin_dir, name), "w") as f:
                f.write(text)
            os.chmod(os.path.join(bin_dir, name), 0o755)
        config = WriteConfig(
            os.path.join(self.dir, "config.yaml"),
            {"takes": {"a": "a", "b": "b"}, "hair4d": HAIR4D, "chunk_frames": 1, "overlap_frames": 0},
        )
        profile = os.path.join(REPO, "workflow", "profiles", "slurm")
        env = dict(os.environ, PATH=bin_dir + os.pathsep + os.environ["PATH"])
        with open(os.path.join(self.dir, "snakemake.log"), "w") as log:
            process = subprocess.Popen(
                [SNAKEMAKE, "-s", SNAKEFILE, "--configfile", config, "--profile", profile],
                cwd=self.dir, env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True,
            )
            try:
                deadline = time.monotonic() + 120
                lines = []
                while time.monotonic() < deadline and len(lines) < 2 and process.poll() is None:
                    time.sleep(0.2)
                    if os.path.exists(sbatch_log):
                        with open(sbatch_log) as f:
                            lines = f.read().splitlines()
            finally:
                if process.poll() is None:
                    os.killpg(process.pid, signal.SIGKILL)
                process.wait()
        with open(os.path.join(self.dir, "snakemake.log")) as f:
            output = f.read()
        self.assertEqual(len(lines), 2, output)  # the two templates; the rest wait for them
        for take, line in zip(sorted("ab"), sorted(lines, key=lambda l: "wildcards_b" in l)):
            self.assertIn(f"--comment rule_template_wildcards_{take}", line)
            self.assertRegex(line, r"--job-name hair4d_")
            self.assertIn("-A your_account -p your_partition", line)
            self.assertIn("-t 5 --mem 1000", line)  # min_runtime_min; resources.mem_mb.template
            self.assertIn("--cpus-per-task=2", line)  # threads
            self.assertIn("--target-jobs 'template:take=" + take + "'", line)


if __name__ == "__main__":
    unittest.main()
