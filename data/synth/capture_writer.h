// Writes a synthetic capture: rig, colour streams, hair masks and ground truth,
// in the capture layout of DESIGN.md ("Folders"):
//
//   <out>/rig.json
//   <out>/<cam>/<frame:06d>.png             colour (or <out>/<cam>.mp4|.avi with video)
//   <out>/masks/<cam>/<frame:06d>.png       255 where hair covers the pixel: the pixel
//                                           centre sees a strand, or >= 1/3 of the
//                                           pixel's subsamples do (kMaskMinHairShare)
//   <out>/groundtruth/depth/<cam>/<frame:06d>.exr
//        "Z" (CV_32F, metres, nearest surface - hair or head - at the pixel centre,
//        NaN = background), "strand_id" (strand id + 1 at the pixel centre, 0 = none),
//        "hair" (1 where the pixel-centre surface is hair); kind "groundtruth_depth"
//   <out>/groundtruth/orientation/<cam>/<frame:06d>.exr
//        "orientation.re", "orientation.im" (cos 2 theta, sin 2 theta of the projected
//        strand tangent at the pixel centre), "confidence" (1 at hair pixels, else 0);
//        kind "groundtruth_orientation"
//   <out>/groundtruth/strands/<frame:06d>.vtp  every strand as a polyline in world
//        coordinates, point arrays "strand_id" and "point_index" (the same material
//        point in every frame); field data frame, time_s
//   <out>/groundtruth/head/<frame:06d>.json  the true head pose (HeadTruthJson): frame,
//        time_s, R (3 rows) and t_m of world_from_head (X_world = R X_head + t_m, head
//        frame origin at the head ellipsoid's centre, data/synth/head.h),
//        angular_velocity_rad_s (world); written for every frame, also on a resume that
//        skips the frame's images
//   <out>/groundtruth/scene.json            seed, presets, strand count, head
//        ellipsoid, motion and dynamics parameters, image size, mask rule
//   <out>/plates/<cam>.png                  with background_plates: the background
//                                           plate, the scene without head and hair
//                                           (RenderBackgroundPlate), for `hair4d masks`
//   with masks_in_groundtruth, the hair masks go to <out>/groundtruth/masks/<cam>/
//   instead of <out>/masks/<cam>/, so the capture looks like a lab's (no masks) and
//   estimated masks can be scored against them
//   checkerboard rig instead: colour streams and
//   <out>/groundtruth/board/<frame:06d>.json  board pose, corners in world and per
//        camera in pixels (see WriteSynthCapture)
//
// Every file is written atomically. Generation is deterministic, so a run
// resumes: frames whose outputs all exist are skipped (their simulation is
// still stepped through, which is cheap). A video is written in one pass: when
// the video file is missing every frame is rendered again for it (ground-truth
// files that exist are kept). The output folder must be empty, missing, or a
// synthetic capture made with the same scene.json; anything else is refused.
#pragma once

#include <filesystem>
#include <functional>
#include <string>

#include "core/io/vtk_polydata.h"
#include "data/synth/hair_model.h"
#include "data/synth/motion.h"
#include "data/synth/renderer.h"
#include "data/synth/rig_presets.h"

namespace hair4d::synth {

enum class VideoFormat { kNone, kMp4, kAvi };  // mp4: fourcc mp4v; avi: MJPG

struct SynthCaptureOptions {
  std::filesystem::path out_dir;     // required
  std::string preset_name = "demo";  // recorded in scene.json
  HairOptions hair;
  HeadMotionOptions motion;
  DynamicsOptions dynamics;
  RenderOptions render;
  RigPreset rig = RigPreset::kFront;
  int frames = 50;                // [1, 100000]
  int width = 640;                // pixels, [16, 8192]
  int height = 480;               // pixels, [16, 8192]
  bool motion_blur = false;       // average of motion_blur_subframes renders
  int motion_blur_subframes = 5;  // odd, [3, 15]; spread over the shutter
  double shutter_fraction = 0.4;  // open shutter as a share of the frame interval, (0, 1]
  VideoFormat video = VideoFormat::kNone;
  bool background_plates = false;     // also write plates/<cam>.png (not with the checkerboard rig)
  bool masks_in_groundtruth = false;  // hair masks to groundtruth/masks/ instead of masks/

  void Validate() const;  // OptionsError naming the field, the value and the rule
};

// Options of a named preset: "demo" (wavy, 10,000 strands), "straight", "wavy",
// "curly". Throws OptionsError for other names.
SynthCaptureOptions SynthPresetOptions(const std::string& preset);
// Sets the fields a preset chooses (preset_name, hair.preset, hair.strand_count) and
// leaves the others as they are. Throws OptionsError for other names.
void ApplyHairPreset(const std::string& preset, SynthCaptureOptions* options);

// The text of groundtruth/scene.json for `options`.
std::string SceneJson(const SynthCaptureOptions& options);

struct SynthCaptureSummary {
  int frames_total = 0;
  int frames_rendered = 0;
  int frames_skipped = 0;  // all outputs existed
  double seconds = 0.0;
};

// Called after each frame with (frames done, frames total).
using SynthProgress = std::function<void(int done, int total)>;

// Renders and writes the capture. Throws OptionsError, IoError, MismatchError
// (out_dir holds something else).
SynthCaptureSummary WriteSynthCapture(const SynthCaptureOptions& options,
                                      const SynthProgress& progress = nullptr);

// groundtruth/head/<frame:06d>.json of a capture folder.
std::filesystem::path HeadTruthPath(const std::filesystem::path& capture, int frame);
// The time of frame `frame` as the simulator computes it (seconds).
double HeadTruthTime_s(const StrandSimulator& simulator, int frame);
// The text of a head truth file for `head` at frame `frame`, time `time_s`.
std::string HeadTruthJson(const HeadState& head, int frame, double time_s);

// The ground-truth strand polylines of one frame as VTK PolyData (world frame,
// point arrays strand_id and point_index, field data frame and time_s).
PolyData StrandsPolyData(const HairModel& model, const HairFrame& frame, int frame_index);

}  // namespace hair4d::synth
