#!/usr/bin/env python3
"""One HTML page of a hair4d output folder, with PNG figures drawn by matplotlib (Agg).

`hair4d report OUT` writes the thumbnails (depth maps, orientation previews, error images)
and their list, then runs this script with the Python of scripts/setup.sh's virtual
environment; by hand:

    .venv/bin/python3 scripts/run_report.py --out OUT --thumbnails OUT/report/thumbnails.json \
        --html OUT/report/index.html

Reads OUT/run.json (required), and when they exist OUT/track.json, OUT/strands.json and
OUT/eval.json; writes the figures (report_*.png) beside the page, the page last. Every file is
written under a temporary name and then renamed. The page references only files in its own
folder: no JavaScript, no network. Layout of the inputs and of the page: docs/FORMATS.md
("Run report page").

Errors: one line `error: <subject>: <reason>` on stderr; exit code 2 for a missing or bad
input file or option, 3 when this Python has no matplotlib.
"""

import argparse
import datetime
import html
import json
import math
import os
import sys

EXIT_BAD_INPUT = 2
EXIT_NO_MATPLOTLIB = 3
THUMBNAILS_FORMAT = "hair4d-report-thumbnails"
THUMBNAILS_VERSION = 1
FIGURE_DPI = 100
FIGURE_PREFIX = "report_"


class InputError(Exception):
    """A missing or bad input; the message is `<subject>: <reason>`."""


def fail(message, code):
    print(f"error: {message}", file=sys.stderr)
    sys.exit(code)


# ---- reading

def read_json(path, required):
    """The parsed file, or None when it is absent and not required."""
    if not os.path.exists(path):
        if required:
            raise InputError(f"{path}: missing")
        return None
    try:
        with open(path, encoding="utf-8") as f:
            value = json.load(f)
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise InputError(f"{path}: not valid JSON ({e})") from None
    except OSError as e:
        raise InputError(f"{path}: cannot be read ({e.strerror})") from None
    if not isinstance(value, dict):
        raise InputError(f"{path}: not a JSON object")
    return value


def is_number(value):
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def number_or_nan(value):
    return float(value) if is_number(value) else float("nan")


def frame_records(report):
    """[(frame, record)] of a journal (run.json, track.json, strands.json), frames ascending."""
    frames = report.get("frames") if report else None
    if not isinstance(frames, dict):
        return []
    records = []
    for key, record in frames.items():
        if isinstance(record, dict) and key.lstrip("-").isdigit():
            records.append((int(key), record))
    return sorted(records, key=lambda item: item[0])


def chunk_boundaries(run):
    """Frames where a later chunk of run.json's `chunks` begins (ascending): the seams."""
    chunks = run.get("chunks")
    if not isinstance(chunks, list):
        return []
    starts = []
    for chunk in chunks:
        if isinstance(chunk, dict) and is_number(chunk.get("first_frame")):
            starts.append(int(chunk["first_frame"]))
    starts.sort()
    return starts[1:]  # the first chunk's start is the start of the sequence


# ---- figures

class Figures:
    """Writes matplotlib figures as PNG files beside the page, atomically."""

    def __init__(self, folder, boundaries):
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        self.plt = plt
        self.folder = folder
        self.boundaries = boundaries
        self.written = []

    def mark_chunks(self, axes):
        """Dashed vertical lines between the last frame of a chunk and the first of the next."""
        for k, frame in enumerate(self.boundaries):
            axes.axvline(frame - 0.5, color="0.35", linestyle="--", linewidth=1,
                         label="chunk boundary" if k == 0 else None)

    def save(self, figure, name):
        path = os.path.join(self.folder, FIGURE_PREFIX + name + ".png")
        tmp = path + ".tmp-" + str(os.getpid())
        try:
            figure.savefig(tmp, dpi=FIGURE_DPI, format="png")
            os.replace(tmp, path)
        finally:
            self.plt.close(figure)
            if os.path.exists(tmp):
                os.remove(tmp)
        self.written.append(os.path.basename(path))
        return os.path.basename(path)


def frame_axis(axes, frames):
    axes.set_xlabel("frame")
    if frames and len(frames) <= 25:
        axes.set_xticks(frames)
    axes.grid(True, alpha=0.3)


def stage_seconds(run, track, strands):
    """{stage: {frame: seconds}}: run.json's stages, then those track.json and strands.json add
    (a stage already in run.json is not counted twice). `total` is a sum and is left out."""
    stages = {}
    for report in (run, track, strands):
        added = {}
        for frame, record in frame_records(report):
            seconds = record.get("seconds")
            if not isinstance(seconds, dict):
                continue
            for stage, value in seconds.items():
                if stage == "total" or stage in stages or not is_number(value):
                    continue
                added.setdefault(stage, {})[frame] = float(value)
        stages.update(added)
    return stages


def plot_seconds(figures, stages):
    frames = sorted({f for per_frame in stages.values() for f in per_frame})
    order = sorted(stages, key=lambda s: -sum(stages[s].values()))
    figure, axes = figures.plt.subplots(figsize=(9, 4.5), layout="constrained")
    cmap = figures.plt.get_cmap("tab20")
    bottom = [0.0] * len(frames)
    for k, stage in enumerate(order):
        heights = [stages[stage].get(f, 0.0) for f in frames]
        axes.bar(frames, heights, bottom=bottom, width=0.8, label=stage, color=cmap(k % 20))
        bottom = [b + h for b, h in zip(bottom, heights)]
    figures.mark_chunks(axes)
    frame_axis(axes, frames)
    axes.set_ylabel("seconds")
    axes.set_title("Seconds per frame by stage (stacked)")
    axes.legend(loc="upper left", bbox_to_anchor=(1.01, 1), fontsize="small", title="stage")
    return figures.save(figure, "seconds")


# (label, key, unit) of the per-frame accuracy figures; the keys of eval.json's depth blocks
# (`reconstruction`, `smoothed_truth_5x5`) and of `fused_points.frames`.
ACCURACY_PANELS = [
    ("Accuracy (median distance to the true strands)", "accuracy_median_mm", "mm"),
    ("Precision at 2 mm", "precision_2mm", "share of points"),
    ("Completeness at 2 mm", "completeness_2mm", "share of true hair"),
    ("F-score at 2 mm", "f_score_2mm", "F-score"),
]


def accuracy_series(evaluation):
    """[(label, style, [(frame, block)])] of the per-frame figures in eval.json."""
    series = []
    references = evaluation.get("references")
    if isinstance(references, dict):
        for camera, reference in sorted(references.items()):
            rows = reference.get("frames") if isinstance(reference, dict) else None
            if not isinstance(rows, list):
                continue
            blocks = (("reconstruction", f"{camera} depth map", "-"),
                      ("smoothed_truth_5x5", f"{camera} yardstick: truth, 5×5 smoothed", ":"))
            for block, label, style in blocks:
                points = [(row["frame"], row[block]) for row in rows
                          if isinstance(row, dict) and is_number(row.get("frame"))
                          and isinstance(row.get(block), dict)]
                if points:
                    series.append((label, style, points))
    fused = evaluation.get("fused_points")
    rows = fused.get("frames") if isinstance(fused, dict) else None
    if isinstance(rows, list):
        points = [(row["frame"], row) for row in rows
                  if isinstance(row, dict) and is_number(row.get("frame"))]
        if points:
            series.append(("fused points (all views)", "-", points))
    return series


def plot_accuracy(figures, series):
    figure, grid = figures.plt.subplots(2, 2, figsize=(10, 6.5), layout="constrained")
    frames = sorted({f for _, _, points in series for f, _ in points})
    for axes, (title, key, unit) in zip(grid.flat, ACCURACY_PANELS):
        for label, style, points in series:
            axes.plot([f for f, _ in points], [number_or_nan(b.get(key)) for _, b in points],
                      style, marker="o", markersize=3, label=label)
        figures.mark_chunks(axes)
        frame_axis(axes, frames)
        axes.set_title(title)
        axes.set_ylabel(unit)
        axes.set_ylim(0, 1.02 if key != "accuracy_median_mm" else None)
    handles, labels = grid.flat[0].get_legend_handles_labels()
    figure.legend(handles, labels, loc="outside lower center", ncols=min(len(labels), 4),
                  fontsize="small")
    figure.suptitle("Reconstruction against the ground truth, per frame")
    return figures.save(figure, "accuracy")


def plot_sequence_over_time(figures, rows):
    """The tracked sequence per frame: displacement error since the first frame beside the
    true motion, and the jitter of each three-frame window beside the truth's."""
    figure, (left, right) = figures.plt.subplots(1, 2, figsize=(10, 3.6), layout="constrained")
    frames = [row["frame"] for row in rows]
    for axes, lines, title, unit in (
            (left, (("displacement error, median", "displacement_error_median_mm", "tab:red"),
                    ("true motion, median", "true_motion_median_mm", "tab:green")),
             "Displacement since the first frame", "mm"),
            (right, (("tracked", "jitter_mm", "tab:blue"),
                     ("truth", "jitter_truth_mm", "tab:green")),
             "Jitter (three-frame windows)", "mm, mean |second difference|")):
        for label, key, colour in lines:
            axes.plot(frames, [number_or_nan(row.get(key)) for row in rows], color=colour,
                      label=label)
        figures.mark_chunks(axes)
        frame_axis(axes, frames)
        axes.set_title(title)
        axes.set_ylabel(unit)
        axes.legend(fontsize="small")
    return figures.save(figure, "sequence_over_time")


def plot_sequence(figures, sequence):
    """Bars of the tracked sequence's summary figures beside the truth's."""
    figure, (left, right) = figures.plt.subplots(1, 2, figsize=(10, 3.6), layout="constrained",
                                                 width_ratios=(3, 2))
    groups = [("displacement error, median", "displacement_error_median_mm", "tab:red"),
              ("displacement error, p90", "displacement_error_p90_mm", "tab:red"),
              ("tracked motion, median", "tracked_motion_median_mm", "tab:blue"),
              ("true motion, median", "true_motion_median_mm", "tab:green"),
              ("depth flicker, mean", "depth_flicker_mean_mm", "tab:purple")]
    jitter = [("tracked", "jitter_mm", "tab:blue"), ("truth", "jitter_truth_mm", "tab:green"),
              ("per-frame meshes", "jitter_independent_mm", "tab:gray")]
    after = sequence.get("displacement_after_frames")
    for axes, bars, title in (
            (left, groups, "Tracked sequence" + (f", displacement after {after} frames"
                                                 if is_number(after) else "")),
            (right, jitter, "Jitter of vertex paths")):
        bars = [bar for bar in bars if is_number(sequence.get(bar[1]))][::-1]
        drawn = axes.barh(range(len(bars)), [sequence[key] for _, key, _ in bars],
                          color=[colour for _, _, colour in bars])
        axes.bar_label(drawn, fmt="%.3g", padding=3, fontsize="small")
        axes.set_yticks(range(len(bars)), [label for label, _, _ in bars])
        axes.set_xlabel("mm" if axes is left else "mm, mean |second difference|")
        axes.set_title(title)
        axes.margins(x=0.15)
        axes.grid(True, axis="x", alpha=0.3)
    return figures.save(figure, "sequence")


STRAND_PANELS = [
    ("Precision and recall (2 mm, 20°)",
     [("precision", "precision_2mm_20deg"), ("recall", "recall_2mm_20deg"),
      ("F-score", "f_score_2mm_20deg")], "share of length"),
    ("Strand length", [("median", "length_median_mm"), ("p90", "length_p90_mm")], "mm"),
    ("Displacement error of followed points",
     [("error, median", "displacement_error_median_mm"),
      ("error, p90", "displacement_error_p90_mm"),
      ("true motion, median", "true_motion_median_mm")], "mm"),
    ("Strands", [("active", "active_strands"), ("in the file", "strands")], "count"),
]


def plot_strands(figures, rows):
    rows = [row for row in rows if isinstance(row, dict) and is_number(row.get("frame"))]
    frames = [row["frame"] for row in rows]
    figure, grid = figures.plt.subplots(2, 2, figsize=(10, 6.5), layout="constrained")
    for axes, (title, lines, unit) in zip(grid.flat, STRAND_PANELS):
        for label, key in lines:
            axes.plot(frames, [number_or_nan(row.get(key)) for row in rows], marker="o",
                      markersize=3, label=label)
        figures.mark_chunks(axes)
        frame_axis(axes, frames)
        axes.set_title(title)
        axes.set_ylabel(unit)
        axes.set_ylim(0, 1.02 if unit.startswith("share") else None)
        axes.legend(fontsize="small")
    figure.suptitle("Hair strands against the true strands, per frame")
    return figures.save(figure, "strands")


# ---- the page

def esc(value):
    return html.escape(str(value), quote=True)


def fmt(value, digits=3):
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if is_number(value):
        return f"{value:.{digits}g}"
    return "–" if value is None else str(value)


def table(header, rows):
    head = "".join(f"<th>{esc(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{esc(c)}</td>" for c in row) + "</tr>" for row in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def image(file, alt):
    return f'<p><img src="{esc(file)}" alt="{esc(alt)}"></p>'


def memory_text(value):
    return f"{value / 2**20:.0f} MiB" if is_number(value) else "–"


def warnings_of(name, report):
    values = report.get("warnings") if report else None
    if not isinstance(values, list):
        return []
    return [f"{name}: {w}" for w in values]


def header_section(out, run, run_path):
    options = run.get("options") if isinstance(run.get("options"), dict) else {}
    capture = options.get("capture", "–")
    frames = [f for f, _ in frame_records(run)]
    span = f"{len(frames)} ({frames[0]}–{frames[-1]})" if frames else "0"
    written = datetime.datetime.fromtimestamp(os.path.getmtime(run_path)).strftime(
        "%Y-%m-%d %H:%M")
    rows = [("output folder", out), ("capture", capture), ("frames", span),
            ("command", "hair4d " + str(run.get("command", "–"))),
            ("hair4d version", run.get("version", "–")), ("run.json written", written),
            ("report made", datetime.datetime.now().strftime("%Y-%m-%d %H:%M"))]
    body = "<table class=\"facts\"><tbody>" + "".join(
        f"<tr><th>{esc(k)}</th><td>{esc(v)}</td></tr>" for k, v in rows) + "</tbody></table>"
    chunks = run.get("chunks")
    if isinstance(chunks, list) and chunks:
        body += "<h3>Chunks</h3>" + table(
            ["folder", "frames (half-open)"],
            [(c.get("folder", "–"), f"{c.get('first_frame', '?')}:{c.get('end_frame', '?')}")
             for c in chunks if isinstance(c, dict)])
        boundaries = chunk_boundaries(run)
        if boundaries:
            body += ("<p>Chunk boundaries, dashed lines in the plots over frames: before frame "
                     + ", ".join(esc(b) for b in boundaries) + ".</p>")
    return body, capture


def timing_section(figures, run, track, strands):
    stages = stage_seconds(run, track, strands)
    if not stages:
        return "<p>run.json has no per-frame seconds.</p>"
    body = "<h3>Seconds per frame by stage</h3>" + image(plot_seconds(figures, stages),
                                                          "seconds per frame by stage")
    rows = [(stage, fmt(sum(v.values()) / len(v)), len(v))
            for stage, v in sorted(stages.items(), key=lambda item: -sum(item[1].values()))]
    totals = [record["seconds"]["total"] for _, record in frame_records(run)
              if isinstance(record.get("seconds"), dict)
              and is_number(record["seconds"].get("total"))]
    if totals:
        rows.append(("total (run.json)", fmt(sum(totals) / len(totals)), len(totals)))
    body += table(["stage", "mean seconds per frame", "frames"], rows)
    memory = [("run.json", memory_text(run.get("peak_memory_bytes")))]
    for name, report in (("track.json", track), ("strands.json", strands)):
        if report and is_number(report.get("peak_memory_bytes")):
            memory.append((name, memory_text(report["peak_memory_bytes"])))
    if is_number(run.get("merge_seconds")):
        body += f"<p>Merging the chunks (hair4d merge): {esc(fmt(run['merge_seconds']))} s.</p>"
    body += "<p>Peak memory: " + ", ".join(f"{esc(v)} ({esc(k)})" for k, v in memory) + "</p>"
    return body


def evaluation_section(figures, evaluation, out, capture):
    if evaluation is None:
        return ("<p class=\"missing\">No eval.json: score the run against the ground truth "
                f"with <code>hair4d eval --capture {esc(capture)} --out {esc(out)}</code> "
                "(synthetic captures only), then make this page again.</p>")
    body = ""
    series = accuracy_series(evaluation)
    if series:
        body += "<h3>Accuracy over frames</h3>" + image(plot_accuracy(figures, series),
                                                         "accuracy over frames")
        rows = []
        for label, _, points in series:
            rows.append([label] + [fmt(sum(number_or_nan(b.get(key)) for _, b in points)
                                       / len(points)) for _, key, _ in ACCURACY_PANELS])
        body += table(["mean over frames", "accuracy median, mm", "precision 2 mm",
                       "completeness 2 mm", "F-score 2 mm"], rows)
    sequence = evaluation.get("sequence")
    if isinstance(sequence, dict):
        body += "<h3>Tracked sequence</h3>" + image(plot_sequence(figures, sequence),
                                                     "tracked sequence against the truth")
        over_time = sequence.get("frames_over_time")
        if isinstance(over_time, list) and len(over_time) > 1 and all(
                isinstance(row, dict) and is_number(row.get("frame")) for row in over_time):
            body += image(plot_sequence_over_time(figures, over_time),
                          "tracked sequence over time")
        keys = ["frames", "segments", "topology_constant", "displacement_error_median_mm",
                "displacement_error_p90_mm", "jitter_mm", "jitter_truth_mm",
                "jitter_independent_mm", "mesh_accuracy_median_mm", "mesh_coverage_5mm",
                "independent_mesh_coverage_5mm", "depth_flicker_mean_mm",
                "flicker_reference"]
        body += table(["figure", "value"],
                      [(k, fmt(sequence[k])) for k in keys if k in sequence])
        boundaries = sequence.get("chunk_boundaries")
        if isinstance(boundaries, list) and boundaries:
            body += ("<h3>Chunk boundaries</h3><p>At each seam (a later chunk's first frame, "
                     "and the frames blended after it with --overlap-frames), the tracked "
                     "vertices' largest step between two frames, beside the truth's and the "
                     "median motion between other frames.</p>") + table(
                ["seam frame", "largest step median, mm", "true motion median, mm",
                 "frame motion median, mm", "ratio (jump / frame motion)"],
                [(fmt(b.get("frame")), fmt(b.get("jump_median_mm")),
                  fmt(b.get("true_motion_median_mm")), fmt(b.get("frame_motion_median_mm")),
                  fmt(b.get("ratio"))) for b in boundaries if isinstance(b, dict)])
    strands = evaluation.get("strands")
    rows = strands.get("frames") if isinstance(strands, dict) else None
    if isinstance(rows, list) and rows:
        body += "<h3>Hair strands</h3>" + image(plot_strands(figures, rows),
                                                 "hair strands against the truth")
        summary = strands.get("summary") if isinstance(strands.get("summary"), dict) else {}
        keys = ["frames", "strand_ids", "ids_constant", "precision_2mm_20deg",
                "recall_2mm_20deg", "f_score_2mm_20deg", "length_median_mm",
                "displacement_error_last_median_mm", "jitter_mm", "jitter_truth_mm"]
        body += table(["figure (mean over frames)", "value"],
                      [(k, fmt(summary[k])) for k in keys if k in summary])
    if not body:
        body = "<p>eval.json holds no per-frame figures.</p>"
    return body


EVAL_IMAGE_CAPTIONS = {
    "depth_error": "depth error, 0 (blue) to 10 mm (red)",
    "direction_error": "3D direction error, 0 (blue) to 90° (red)",
    "strands": "strands over the image, coloured by id",
}


def caption(thumb):
    kind = thumb.get("kind")
    if kind == "depth":
        low, high = thumb.get("depth_min_mm"), thumb.get("depth_max_mm")
        what = (f"depth, turbo: {fmt(low, 4)} mm (blue) to {fmt(high, 4)} mm (red); "
                "black = no depth" if is_number(low) and is_number(high)
                else "depth: no valid pixel")
    elif kind == "orientation":
        what = "orientation preview: hue = angle, brightness = confidence"
    elif kind == "eval":
        name = thumb.get("name", "")
        what = EVAL_IMAGE_CAPTIONS.get(name, name.replace("_", " "))
    else:
        what = str(kind)
    return f"{thumb.get('camera', '?')}, frame {thumb.get('frame', '?')}: {what}"


def thumbnails_section(thumbnails, folder):
    """The pictures in a grid, one per frame (the list is in frame order)."""
    groups = []
    for thumb in thumbnails:
        file = thumb.get("file")
        if not isinstance(file, str) or os.path.basename(file) != file:
            raise InputError(f"thumbnails: {file!r} is not a file name in the report folder")
        if not os.path.exists(os.path.join(folder, file)):
            raise InputError(f"{os.path.join(folder, file)}: missing")
        if not groups or groups[-1][0] != thumb.get("frame"):
            groups.append((thumb.get("frame"), []))
        groups[-1][1].append(f'<figure><img src="{esc(file)}" alt="{esc(caption(thumb))}">'
                             f"<figcaption>{esc(caption(thumb))}</figcaption></figure>")
    if not groups:
        return "<p>No depth maps, orientation previews or error images to show.</p>"
    return "".join(f'<h3>Frame {esc(frame)}</h3><div class="grid">' + "".join(items) + "</div>"
                   for frame, items in groups)


STYLE = """
body { font-family: sans-serif; margin: 2em auto; max-width: 1100px; color: #222; }
h1 { font-size: 1.6em; } h2 { border-bottom: 1px solid #ccc; margin-top: 1.6em; }
table { border-collapse: collapse; margin: 0.6em 0; }
th, td { border: 1px solid #ccc; padding: 0.2em 0.6em; text-align: left; }
td { font-variant-numeric: tabular-nums; }
table.facts th { background: #f4f4f4; }
img { max-width: 100%; }
.grid { display: flex; flex-wrap: wrap; gap: 12px; }
figure { margin: 0; width: 320px; } figcaption { font-size: 0.85em; color: #444; }
.missing { background: #fff6dd; padding: 0.5em; }
code { background: #f2f2f2; padding: 0 0.2em; }
"""


def write_page(path, title, sections):
    parts = [f"<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
             f"<title>{esc(title)}</title><style>{STYLE}</style></head><body>"
             f"<h1>{esc(title)}</h1>"]
    for heading, body in sections:
        parts.append((f"<h2>{esc(heading)}</h2>" if heading else "") + body)
    parts.append("</body></html>\n")
    tmp = path + ".tmp-" + str(os.getpid())
    try:
        with open(tmp, "w", encoding="utf-8") as f:
            f.write("\n".join(parts))
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def read_thumbnails(path):
    listing = read_json(path, required=True)
    if (listing.get("format") != THUMBNAILS_FORMAT
            or listing.get("version") != THUMBNAILS_VERSION
            or not isinstance(listing.get("thumbnails"), list)):
        raise InputError(f"{path}: not a {THUMBNAILS_FORMAT} list of version "
                         f"{THUMBNAILS_VERSION}")
    return [t for t in listing["thumbnails"] if isinstance(t, dict)]


def make_report(out, thumbnails_path, html_path):
    run_path = os.path.join(out, "run.json")
    run = read_json(run_path, required=True)
    track = read_json(os.path.join(out, "track.json"), required=False)
    strands = read_json(os.path.join(out, "strands.json"), required=False)
    evaluation = read_json(os.path.join(out, "eval.json"), required=False)
    thumbnails = read_thumbnails(thumbnails_path)
    folder = os.path.dirname(os.path.abspath(html_path))
    figures = Figures(folder, chunk_boundaries(run))

    facts, capture = header_section(out, run, run_path)
    warnings = (warnings_of("run.json", run) + warnings_of("track.json", track)
                + warnings_of("strands.json", strands) + warnings_of("eval.json", evaluation))
    facts += ("<h3>Warnings</h3><ul>" + "".join(f"<li>{esc(w)}</li>" for w in warnings)
              + "</ul>" if warnings else "<p>No warnings.</p>")
    sections = [
        ("", facts),
        ("Time and memory", timing_section(figures, run, track, strands)),
        ("Accuracy against the ground truth", evaluation_section(figures, evaluation, out,
                                                                 capture)),
        ("Pictures", thumbnails_section(thumbnails, folder)),
    ]
    write_page(html_path, f"hair4d report: {os.path.basename(os.path.normpath(out))}", sections)
    return figures.written


def parse_args():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", required=True, help="hair4d output folder (with run.json)")
    parser.add_argument("--thumbnails", required=True,
                        help="the thumbnail list hair4d report wrote (JSON)")
    parser.add_argument("--html", required=True,
                        help="the page to write; its figures go into the same folder")
    return parser.parse_args()


def main():
    args = parse_args()
    try:
        import matplotlib  # noqa: F401  (checked before anything is read)
    except ImportError:
        requirements = os.path.join(os.path.dirname(os.path.abspath(__file__)), "requirements.txt")
        fail(f"{sys.executable}: has no module matplotlib; run scripts/setup.sh, or "
             f"{sys.executable} -m pip install -r {requirements}", EXIT_NO_MATPLOTLIB)
    try:
        written = make_report(args.out, args.thumbnails, args.html)
    except InputError as e:
        fail(str(e), EXIT_BAD_INPUT)
    print(f"figures: {' '.join(written)}")


if __name__ == "__main__":
    main()
