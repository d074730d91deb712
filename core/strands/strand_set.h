// Hair strands of one frame and their file form, strands/strands_NNNNNN.vtp (docs/FORMATS.md):
//   points       every strand's points, strand after strand, world frame, metres (float32)
//   lines        one polyline per strand, in the order of `strands`
//   point arrays "strand_id" (int32), "direction" (3 × float32, unit tangent from a strand's
//                first point toward its last), "confidence" (float32, [0, 1]: the point's
//                support by the frame's oriented points), "velocity" (3 × float32, m/s)
//   cell arrays  "strand_id" (int32), "active" (int32, 1 = still carried and refined; 0 =
//                retired for lack of support), "unsupported_frames" (int32, consecutive frames
//                up to this one in which the strand lacked support)
//   field data   "frame", "time_s", "next_strand_id" (ids handed out so far)
// A strand keeps its id and its point count while it is carried through time; one that loses
// support is kept, inactive, so that ids never shift. Pure conversion; metres, seconds.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/io/vtk_polydata.h"

namespace hair4d {

struct Strand {
  int id = 0;
  bool active = true;
  int unsupported_frames = 0;               // consecutive frames without support, up to this one
  std::vector<Eigen::Vector3f> points;      // world frame, metres, ≥ 2 of them
  std::vector<Eigen::Vector3f> directions;  // unit tangents, one per point
  std::vector<float> confidence;            // [0, 1], one per point
  std::vector<Eigen::Vector3f> velocity;    // m/s, one per point (zero where unknown)

  double LengthM() const;
};

struct StrandSet {
  int frame = 0;
  double time_s = 0;
  int next_id = 0;  // the next new strand's id (> every id in `strands`)
  std::vector<Strand> strands;

  int NumActive() const;
};

// Sum of the segment lengths, metres.
double PolylineLength(const std::vector<Eigen::Vector3f>& points);

// Unit tangents of a polyline: central differences inside, one-sided at the ends.
std::vector<Eigen::Vector3f> PolylineTangents(const std::vector<Eigen::Vector3f>& points);

// Throws FormatError naming `source_name` for strands with fewer than 2 points, per-point
// arrays of the wrong length, non-finite values, or ids that repeat or reach next_id.
void ValidateStrandSet(const StrandSet& set, const std::string& source_name);

PolyData StrandSetToPolyData(const StrandSet& set);

// The strands of `data` (e.g. ReadPolyData of a strands/ file). Throws FormatError naming
// `source_name` when an array or field value is missing, has the wrong number of components
// or type, or disagrees with the lines.
StrandSet StrandSetFromPolyData(const PolyData& data, const std::string& source_name);

}  // namespace hair4d
