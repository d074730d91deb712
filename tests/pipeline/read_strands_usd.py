#!/usr/bin/env python3
"""Prints what a strands.usd holds, as one JSON object, for tests/pipeline/strands_usd_test.cc.

    python3 tests/pipeline/read_strands_usd.py strands.usd

Read back with Pixar's USD library, the same that wrote it. Floats are the float32 values
as Python floats (exact), so the test can compare them with what it wrote.
"""

import json
import sys

from pxr import Usd, UsdGeom


def samples(attribute, frames):
    """{frame: value as a list} when time-sampled, else {"default": value}."""
    if attribute.GetNumTimeSamples() == 0:
        return {"default": list(attribute.Get())}
    return {str(f): list(attribute.Get(Usd.TimeCode(f))) for f in frames}


def main():
    stage = Usd.Stage.Open(sys.argv[1])
    root = stage.GetDefaultPrim()
    curves = UsdGeom.BasisCurves(stage.GetPrimAtPath("/Hair/Strands"))
    primvars = UsdGeom.PrimvarsAPI(curves.GetPrim())
    frames = [int(t) for t in curves.GetPointsAttr().GetTimeSamples()]
    points = {str(f): [list(p) for p in curves.GetPointsAttr().Get(Usd.TimeCode(f))]
              for f in frames}
    time_s = curves.GetPrim().GetAttribute("hair4d:time_s")
    report = {
        "crate": open(sys.argv[1], "rb").read(8) == b"PXR-USDC",
        "up_axis": str(UsdGeom.GetStageUpAxis(stage)),
        "meters_per_unit": UsdGeom.GetStageMetersPerUnit(stage),
        "time_codes_per_second": stage.GetTimeCodesPerSecond(),
        "frames_per_second": stage.GetFramesPerSecond(),
        "start_time_code": stage.GetStartTimeCode(),
        "end_time_code": stage.GetEndTimeCode(),
        "default_prim": str(root.GetPath()),
        "root_transform": [list(row) for row in
                           UsdGeom.Xformable(root).GetLocalTransformation(Usd.TimeCode.Default())],
        "type": str(curves.GetTypeAttr().Get()),
        "curve_vertex_counts": samples(curves.GetCurveVertexCountsAttr(), frames),
        "points_frames": frames,
        "points": points,
        "widths_interpolation": str(curves.GetWidthsInterpolation()),
        "widths": samples(curves.GetWidthsAttr(), frames),
        "strand_id_interpolation": str(primvars.GetPrimvar("strand_id").GetInterpolation()),
        "strand_id": samples(primvars.GetPrimvar("strand_id").GetAttr(), frames),
        "active_interpolation": str(primvars.GetPrimvar("active").GetInterpolation()),
        "active": samples(primvars.GetPrimvar("active").GetAttr(), frames),
        "time_s": {str(f): time_s.Get(Usd.TimeCode(f)) for f in frames},
    }
    print(json.dumps(report))


if __name__ == "__main__":
    main()
