// The fused oriented point cloud of the strand-level stereo (core/stereo/line_fusion.h) as
// PolyData (core/io/vtk_polydata.h), the points/NNNNNN.vtp files (docs/FORMATS.md):
//   points       world frame, metres (float32 in the file)
//   cells        one vertex cell per point, so that ParaView draws the cloud
//   point arrays "direction" (3 × float32, unit tangent, world frame, sign arbitrary),
//                "confidence" (float32, [0, 1]), "view" (int32, index of the view the
//                point started from)
//   field data   "frame", "time_s" (the frame time in seconds)
// Pure conversion; the caller reads or writes the PolyData.
#pragma once

#include <string>

#include "core/io/vtk_polydata.h"
#include "core/stereo/line_fusion.h"

namespace hair4d {

PolyData OrientedPointsToPolyData(const OrientedPoints& points, int frame, double time_s);

// The cloud of `data` (e.g. ReadPolyData of a points/ file). Throws FormatError naming
// `source_name` when an array is missing or has the wrong number of components or type.
// Cells and field data are not needed (frame and time_s stay in data.field_values).
OrientedPoints OrientedPointsFromPolyData(const PolyData& data, const std::string& source_name);

}  // namespace hair4d
