// Background plates (issue 5): the plate is exactly the backdrop the hair views
// composite behind the subject, and `WriteSynthCapture` writes plates and, with
// masks_in_groundtruth, a capture without masks/.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "data/synth/capture_writer.h"
#include "data/synth/renderer.h"
#include "tests/support/temp_dir.h"

namespace hair4d::synth {
namespace {

namespace fs = std::filesystem;

TEST(BackgroundPlate, EqualsTheHairViewWhereNoSubjectIsSeen) {
  HairOptions hair;
  hair.strand_count = 800;
  const HairModel model = GenerateHair(hair);
  const Rig rig = MakeRig(RigPreset::kFront, 96, 72);
  StrandSimulator sim(model, HeadMotionOptions(), DynamicsOptions(), rig.frame_rate_hz);
  const PreparedFrame frame = PrepareFrame(model, sim.Frame(0), RenderOptions());
  for (const Camera& cam : rig.cameras) {
    const RenderedView view = RenderHairView(cam, model, {&frame}, RenderOptions(), 1);
    const cv::Mat plate = RenderBackgroundPlate(cam, RenderOptions(), 1);
    ASSERT_EQ(plate.size(), view.color.size());
    ASSERT_EQ(plate.type(), CV_8UC3);
    int background = 0, differ = 0;
    for (int y = 0; y < plate.rows; ++y) {
      for (int x = 0; x < plate.cols; ++x) {
        if (!std::isnan(view.depth_m.at<float>(y, x))) continue;  // head or hair at the centre
        // Whole pixel free of subject: no subsample hit, so the colours must match exactly.
        bool free = true;
        for (int dy = -1; dy <= 1 && free; ++dy)
          for (int dx = -1; dx <= 1 && free; ++dx) {
            const int yy = std::clamp(y + dy, 0, plate.rows - 1),
                      xx = std::clamp(x + dx, 0, plate.cols - 1);
            free = std::isnan(view.depth_m.at<float>(yy, xx)) && view.mask.at<uchar>(yy, xx) == 0;
          }
        if (!free) continue;
        ++background;
        if (view.color.at<cv::Vec3b>(y, x) != plate.at<cv::Vec3b>(y, x)) ++differ;
      }
    }
    EXPECT_GT(background, plate.rows * plate.cols / 3) << cam.name;
    EXPECT_EQ(differ, 0) << cam.name;
  }
}

TEST(BackgroundPlate, CaptureWritesPlatesAndKeepsMasksInGroundTruth) {
  testing::TempDir dir;
  SynthCaptureOptions options = SynthPresetOptions("demo");
  options.out_dir = dir.path() / "capture";
  options.hair.strand_count = 500;
  options.width = 64;
  options.height = 48;
  options.frames = 1;
  options.background_plates = true;
  options.masks_in_groundtruth = true;
  WriteSynthCapture(options);
  for (const char* cam : {"cam0", "cam1", "cam2", "cam3"}) {
    const cv::Mat plate =
        cv::imread((options.out_dir / "plates" / (std::string(cam) + ".png")).string());
    ASSERT_FALSE(plate.empty()) << cam;
    EXPECT_EQ(plate.cols, 64);
    EXPECT_EQ(plate.rows, 48);
    EXPECT_TRUE(fs::is_regular_file(options.out_dir / "groundtruth" / "masks" / cam / "000000.png"))
        << cam;
  }
  EXPECT_FALSE(fs::exists(options.out_dir / "masks"));
  // The options are part of scene.json, so a capture made without them is not resumed as this one.
  const std::string scene = SceneJson(options);
  EXPECT_NE(scene.find("\"background_plates\""), std::string::npos);
  EXPECT_NE(scene.find("\"masks\": \"groundtruth/masks\""), std::string::npos);
  EXPECT_EQ(SceneJson(SynthPresetOptions("demo")).find("background_plates"), std::string::npos);
}

}  // namespace
}  // namespace hair4d::synth
