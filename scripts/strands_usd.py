#!/usr/bin/env python3
"""Hair strands of a sequence as one USD stage, with Pixar's USD library (usd-core).

Reads the hair4d strands stream on stdin and writes a binary (crate) USD file; both are
described in docs/FORMATS.md ("The strands stream", "strands.usd"). `hair4d export-usd OUT`
runs it with the Python of scripts/setup.sh's virtual environment; by hand:

    .venv/bin/python3 scripts/strands_usd.py --out strands.usd < strands.stream

The stage: upAxis Y, metersPerUnit 1, timeCodesPerSecond = framesPerSecond = the frame rate,
time code = frame number. /Hair (Xform, the default prim) holds /Hair/Strands, one linear
BasisCurves prim with every strand id of the sequence (ascending), so that its topology is
constant. A strand absent from a frame (not yet born, or gone) takes the points of its
nearest earlier frame (before its first frame: its first frame's) with width 0.

Errors: one line `error: <subject>: <reason>` on stderr; exit code 2 for a bad stream or
option, 3 when this Python has no pxr module.
"""

import argparse
import array
import json
import math
import os
import sys

STREAM_FORMAT = "hair4d-strands"
STREAM_VERSION = 1
EXIT_BAD_INPUT = 2
EXIT_NO_PXR = 3


class InputError(Exception):
    """Bad stream or option; the message is `<subject>: <reason>`."""


class Frame:
    """One frame of the stream: per strand id, active flag, point count; points as bytes."""

    def __init__(self, frame, time_s, ids, active, counts, points):
        self.frame = frame
        self.time_s = time_s
        self.ids = ids
        self.active = active
        self.counts = counts
        self.points = points  # float32 little-endian x y z, strand after strand


def fail(message, code):
    print(f"error: {message}", file=sys.stderr)
    sys.exit(code)


def read_json_line(stream, what):
    line = stream.readline()
    if not line:
        raise InputError(f"stdin: the stream ends before {what}")
    try:
        value = json.loads(line)
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise InputError(f"stdin: {what} is not a JSON line ({e})") from None
    if not isinstance(value, dict):
        raise InputError(f"stdin: {what} is not a JSON object")
    return value


def is_int(value):
    return isinstance(value, int) and not isinstance(value, bool)


def is_number(value):
    return (is_int(value) or isinstance(value, float)) and math.isfinite(value)


def read_header(stream):
    header = read_json_line(stream, "the header line")
    if header.get("format") != STREAM_FORMAT or header.get("version") != STREAM_VERSION:
        raise InputError(f"stdin: not a {STREAM_FORMAT} stream of version {STREAM_VERSION} "
                         f"(header {json.dumps(header)[:200]})")
    rate = header.get("frame_rate_hz")
    if not is_number(rate) or rate <= 0:
        raise InputError(f"stdin: header: frame_rate_hz {rate!r} is not a number > 0")
    frames = header.get("frames")
    if not is_int(frames) or frames < 1:
        raise InputError(f"stdin: header: frames {frames!r} is not an integer >= 1")
    return header


def check_frame_meta(meta, what):
    for key, check, rule in (("frame", is_int, "an integer"), ("time_s", is_number, "a number")):
        if not check(meta.get(key)):
            raise InputError(f"stdin: {what}: '{key}' {meta.get(key)!r} is not {rule}")
    lists = [meta.get(key) for key in ("ids", "active", "counts")]
    if not all(isinstance(v, list) and all(is_int(x) for x in v) for v in lists):
        raise InputError(f"stdin: {what}: 'ids', 'active', 'counts' must be lists of integers")
    ids, active, counts = lists
    if not len(ids) == len(active) == len(counts):
        raise InputError(f"stdin: {what}: 'ids', 'active', 'counts' differ in length "
                         f"({len(ids)}, {len(active)}, {len(counts)})")
    where = f"stdin: frame {meta['frame']}"
    if any(flag not in (0, 1) for flag in active):
        raise InputError(f"{where}: 'active' holds a value other than 0 and 1")
    if len(set(ids)) != len(ids):
        raise InputError(f"{where}: a strand id appears twice")
    for strand_id, count in zip(ids, counts):
        if strand_id < 0 or count < 2:
            raise InputError(f"{where}: strand {strand_id}: needs an id >= 0 and >= 2 points "
                             f"(has {count})")


def read_frames(stream, header):
    frames = []
    total = header["frames"]
    for k in range(total):
        meta = read_json_line(stream, f"frame line {k + 1} of {total}")
        check_frame_meta(meta, f"frame line {k + 1} of {total}")
        if frames and meta["frame"] <= frames[-1].frame:
            raise InputError(f"stdin: frame {meta['frame']} follows frame {frames[-1].frame} "
                             "(frames must ascend)")
        size = 12 * sum(meta["counts"])
        points = stream.read(size)
        if len(points) != size:
            raise InputError(f"stdin: frame {meta['frame']}: the stream ends after "
                             f"{len(points)} of its {size} point bytes")
        frames.append(Frame(meta["frame"], float(meta["time_s"]), meta["ids"],
                            meta["active"], meta["counts"], points))
    if stream.read(1):
        raise InputError(f"stdin: data after the last of the header's {total} frames")
    return frames


def point_counts(frames):
    """Each strand id's point count; InputError naming the frame and id when it changes."""
    counts = {}
    first_frame = {}
    for f in frames:
        for strand_id, count in zip(f.ids, f.counts):
            if strand_id not in counts:
                counts[strand_id] = count
                first_frame[strand_id] = f.frame
            elif counts[strand_id] != count:
                raise InputError(
                    f"stdin: frame {f.frame}: strand {strand_id} has {count} points, "
                    f"{counts[strand_id]} in frame {first_frame[strand_id]} "
                    "(a strand keeps its point count)")
    return counts


def strand_slices(f):
    """{id: (active, point bytes)} of one frame."""
    slices = {}
    offset = 0
    for strand_id, active, count in zip(f.ids, f.active, f.counts):
        slices[strand_id] = (active != 0, f.points[offset:offset + 12 * count])
        offset += 12 * count
    return slices


def float_array(data):
    values = array.array("f")
    values.frombytes(data)
    if sys.byteorder == "big":
        values.byteswap()
    return values


class CurveSamples:
    """Per frame, the curves' points, widths and active flags in ascending id order."""

    def __init__(self, frames, counts, width_m):
        self.ids = sorted(counts)
        self.counts = [counts[i] for i in self.ids]
        self.width_m = width_m
        self.frames = frames
        self.always_present = all(len(f.ids) == len(self.ids) for f in frames)
        self._first = {}
        for f in reversed(frames):
            for strand_id, (_, points) in strand_slices(f).items():
                self._first[strand_id] = points
        shown = {i: array.array("f", [width_m] * counts[i]).tobytes() for i in self.ids}
        hidden = {i: bytes(4 * counts[i]) for i in self.ids}
        self._widths = {True: shown, False: hidden}

    def __iter__(self):
        """Yields (frame, points bytes, widths bytes, active list)."""
        held = dict(self._first)
        for f in self.frames:
            present = strand_slices(f)
            for strand_id, (_, points) in present.items():
                held[strand_id] = points
            points = b"".join(held[i] for i in self.ids)
            widths = b"".join(self._widths[i in present][i] for i in self.ids)
            active = [1 if i in present and present[i][0] else 0 for i in self.ids]
            yield f, points, widths, active


def define_curves(stage, samples, header, world_up):
    from pxr import Sdf, UsdGeom, Vt

    root = UsdGeom.Xform.Define(stage, "/Hair")
    stage.SetDefaultPrim(root.GetPrim())
    if world_up == "-y":
        # A calibrated rig's world is its first camera's frame, y down: turn it upright.
        root.AddRotateXOp().Set(180.0)
    curves = UsdGeom.BasisCurves.Define(stage, "/Hair/Strands")
    curves.CreateTypeAttr(UsdGeom.Tokens.linear)
    curves.CreateWrapAttr(UsdGeom.Tokens.nonperiodic)
    curves.CreateCurveVertexCountsAttr(Vt.IntArray(samples.counts))
    primvars = UsdGeom.PrimvarsAPI(curves.GetPrim())
    primvars.CreatePrimvar("strand_id", Sdf.ValueTypeNames.IntArray,
                           UsdGeom.Tokens.uniform).Set(Vt.IntArray(samples.ids))
    active = primvars.CreatePrimvar("active", Sdf.ValueTypeNames.IntArray, UsdGeom.Tokens.uniform)
    time_s = curves.GetPrim().CreateAttribute("hair4d:time_s", Sdf.ValueTypeNames.Double,
                                              custom=True)
    widths = curves.CreateWidthsAttr()
    if samples.always_present:
        curves.SetWidthsInterpolation(UsdGeom.Tokens.constant)
        widths.Set(Vt.FloatArray([samples.width_m]))
    else:
        curves.SetWidthsInterpolation(UsdGeom.Tokens.vertex)
    stage.GetRootLayer().documentation = (
        f"hair4d strands: {len(samples.ids)} strands, frames {samples.frames[0].frame}.."
        f"{samples.frames[-1].frame} at {header['frame_rate_hz']} fps")
    return curves, active, time_s


def write_stage(path, header, frames, width_m, world_up):
    from pxr import Usd, UsdGeom, Vt

    samples = CurveSamples(frames, point_counts(frames), width_m)
    stage = Usd.Stage.CreateNew(path)
    if not stage:
        raise InputError(f"{path}: cannot create a USD stage there")
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    stage.SetTimeCodesPerSecond(header["frame_rate_hz"])
    stage.SetFramesPerSecond(header["frame_rate_hz"])
    stage.SetStartTimeCode(frames[0].frame)
    stage.SetEndTimeCode(frames[-1].frame)
    curves, active, time_s = define_curves(stage, samples, header, world_up)
    for f, points, widths, flags in samples:
        t = Usd.TimeCode(f.frame)
        point_values = Vt.Vec3fArray.FromBuffer(memoryview(float_array(points)))
        width_values = Vt.FloatArray.FromBuffer(memoryview(float_array(widths)))
        curves.GetPointsAttr().Set(point_values, t)
        curves.GetExtentAttr().Set(UsdGeom.Curves.ComputeExtent(point_values, width_values), t)
        if not samples.always_present:
            curves.GetWidthsAttr().Set(width_values, t)
        active.Set(Vt.IntArray(flags), t)
        time_s.Set(f.time_s, t)
    stage.GetRootLayer().Save()
    with open(path, "rb") as written:
        os.fsync(written.fileno())
    return samples


def parse_args():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", required=True, help="USD file to write (.usd: binary crate)")
    parser.add_argument("--width-m", type=float, default=1e-4,
                        help="drawn strand width, metres, in (0, 0.01] (default 1e-4)")
    parser.add_argument("--world-up", choices=("+y", "-y"), default="+y",
                        help="the world axis pointing up: +y (synthetic head frame) or -y "
                             "(a calibrated rig's first camera)")
    args = parser.parse_args()
    if not (0 < args.width_m <= 0.01):
        fail(f"--width-m: {args.width_m} is outside (0, 0.01] metres", EXIT_BAD_INPUT)
    if not args.out.endswith(".usd"):
        fail(f"--out: {args.out} does not end in .usd", EXIT_BAD_INPUT)
    return args


def main():
    args = parse_args()
    try:
        import pxr.Usd  # noqa: F401  (checked before the stream is read)
    except ImportError:
        requirements = os.path.join(os.path.dirname(os.path.abspath(__file__)), "requirements.txt")
        fail(f"{sys.executable}: has no module pxr (Pixar's USD); run scripts/setup.sh, or "
             f"{sys.executable} -m pip install -r {requirements}", EXIT_NO_PXR)
    try:
        header = read_header(sys.stdin.buffer)
        frames = read_frames(sys.stdin.buffer, header)
        write_stage(args.out, header, frames, args.width_m, args.world_up)
    except InputError as e:
        fail(str(e), EXIT_BAD_INPUT)


if __name__ == "__main__":
    main()
