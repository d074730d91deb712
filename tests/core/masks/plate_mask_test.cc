// Plate masks on small synthetic images with known answers: a textured hair
// patch and a smooth skin-coloured patch in front of a background plate.
#include "core/masks/plate_mask.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "core/masks/mask_eval.h"
#include "core/util/error.h"

namespace hair4d {
namespace {

constexpr int kSize = 96;
const cv::Rect kHair(8, 20, 36, 50);
const cv::Rect kSkin(54, 20, 34, 50);

// A smooth bluish gradient backdrop.
cv::Mat Plate() {
  cv::Mat plate(kSize, kSize, CV_8UC3);
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x)
      plate.at<cv::Vec3b>(y, x) =
          cv::Vec3b(static_cast<uchar>(90 + y / 4), static_cast<uchar>(70 + x / 8), 50);
  return plate;
}

// The plate with a hair patch (dark brown stripes: strands) and a skin patch
// (smoothly shaded skin colour, chromaticity about (0.41, 0.32)).
cv::Mat Scene() {
  cv::Mat image = Plate();
  for (int y = kHair.y; y < kHair.y + kHair.height; ++y) {
    for (int x = kHair.x; x < kHair.x + kHair.width; ++x) {
      const bool strand = ((x + y / 3) % 3) == 0;
      image.at<cv::Vec3b>(y, x) = strand ? cv::Vec3b(60, 100, 140) : cv::Vec3b(25, 45, 70);
    }
  }
  for (int y = kSkin.y; y < kSkin.y + kSkin.height; ++y) {
    for (int x = kSkin.x; x < kSkin.x + kSkin.width; ++x) {
      const double shade = 0.85 + 0.15 * std::sin(0.05 * x + 0.03 * y);
      image.at<cv::Vec3b>(y, x) =
          cv::Vec3b(static_cast<uchar>(139 * shade), static_cast<uchar>(162 * shade),
                    static_cast<uchar>(205 * shade));
    }
  }
  return image;
}

cv::Mat TruthOf(const cv::Rect& r) {
  cv::Mat m(kSize, kSize, CV_8U, cv::Scalar(0));
  m(r).setTo(255);
  return m;
}

TEST(PlateMask, EmptySceneGivesEmptyMask) {
  const PlateMaskResult r = EstimateHairMaskFromPlate(Plate(), Plate(), PlateMaskOptions{});
  EXPECT_EQ(r.hair_pixels, 0);
  EXPECT_EQ(r.foreground_pixels, 0);
}

TEST(PlateMask, BackgroundDifferenceFindsHeadAndHair) {
  PlateMaskOptions options;
  options.skin_key = false;
  const PlateMaskResult r = EstimateHairMaskFromPlate(Scene(), Plate(), options);
  const MaskScores both = EvaluateMask(r.mask, TruthOf(kHair) | TruthOf(kSkin), MaskEvalOptions{});
  EXPECT_EQ(both.false_positive, 0);
  EXPECT_EQ(both.false_negative, 0);
}

TEST(PlateMask, SkinKeySeparatesSmoothSkinFromTexturedHair) {
  const PlateMaskResult r = EstimateHairMaskFromPlate(Scene(), Plate(), PlateMaskOptions{});
  const MaskScores s = EvaluateMask(r.mask, TruthOf(kHair), MaskEvalOptions{});
  EXPECT_EQ(s.false_negative, 0);
  EXPECT_EQ(s.false_positive, 0);
  // The skin key marks the inside of the skin patch.
  EXPECT_EQ(r.skin.at<uchar>(45, 70), 255);
  EXPECT_EQ(r.skin.at<uchar>(45, 25), 0);
}

TEST(PlateMask, SkinKeyKeepsTexturedPatchesOfSkinColour) {
  // Skin-coloured but strongly textured: hair (e.g. blond highlights), not skin.
  cv::Mat image = Scene();
  for (int y = kSkin.y; y < kSkin.y + kSkin.height; ++y)
    for (int x = kSkin.x; x < kSkin.x + kSkin.width; ++x)
      if ((x + y) % 3 == 0) image.at<cv::Vec3b>(y, x) = cv::Vec3b(70, 81, 102);
  const PlateMaskResult r = EstimateHairMaskFromPlate(image, Plate(), PlateMaskOptions{});
  const MaskScores s = EvaluateMask(r.mask, TruthOf(kHair) | TruthOf(kSkin), MaskEvalOptions{});
  EXPECT_EQ(s.false_negative, 0);
}

TEST(PlateMask, MorphologyDropsSpecksAndFillsHoles) {
  cv::Mat image = Plate();
  image(cv::Rect(10, 10, 40, 40)).setTo(cv::Vec3b(20, 40, 60));           // dark hair region
  Plate()(cv::Rect(25, 25, 6, 6)).copyTo(image(cv::Rect(25, 25, 6, 6)));  // a small hole in it
  image(cv::Rect(70, 70, 3, 3)).setTo(cv::Vec3b(20, 40, 60));             // a speck
  const PlateMaskResult r = EstimateHairMaskFromPlate(image, Plate(), PlateMaskOptions{});
  EXPECT_EQ(r.mask.at<uchar>(27, 27), 255);  // hole filled
  EXPECT_EQ(r.mask.at<uchar>(71, 71), 0);    // speck dropped
  PlateMaskOptions raw;
  raw.close_radius_px = raw.open_radius_px = raw.min_component_pixels = raw.max_hole_pixels = 0;
  const PlateMaskResult r2 = EstimateHairMaskFromPlate(image, Plate(), raw);
  EXPECT_EQ(r2.mask.at<uchar>(27, 27), 0);
  EXPECT_EQ(r2.mask.at<uchar>(71, 71), 255);
}

TEST(PlateMask, ThresholdSetsWhatCountsAsForeground) {
  cv::Mat image = Plate();
  cv::Mat faint = image(cv::Rect(20, 20, 40, 40));
  faint += cv::Scalar(8, 8, 8);  // 8 grey levels brighter
  PlateMaskOptions options;
  options.skin_key = false;
  options.difference_threshold = 10;
  EXPECT_EQ(EstimateHairMaskFromPlate(image, Plate(), options).hair_pixels, 0);
  options.difference_threshold = 5;
  EXPECT_GT(EstimateHairMaskFromPlate(image, Plate(), options).hair_pixels, 1500);
}

TEST(PlateMask, PlateOfAnotherSizeIsAnError) {
  try {
    EstimateHairMaskFromPlate(Scene(), cv::Mat(10, 20, CV_8UC3, cv::Scalar(0, 0, 0)),
                              PlateMaskOptions{});
    FAIL() << "expected MismatchError";
  } catch (const MismatchError& e) {
    EXPECT_NE(std::string(e.what()).find("plate is 20x10, image is 96x96"), std::string::npos)
        << e.what();
  }
}

TEST(PlateMaskOptions, EveryRuleNamesTheField) {
  const auto expect = [](PlateMaskOptions o, const std::string& text) {
    try {
      o.Validate();
      FAIL() << "expected OptionsError for " << text;
    } catch (const OptionsError& e) {
      EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
    }
  };
  PlateMaskOptions o;
  o.difference_threshold = 0;
  expect(o, "PlateMaskOptions.difference_threshold");
  o = PlateMaskOptions{};
  o.blur_sigma_px = -1;
  expect(o, "PlateMaskOptions.blur_sigma_px");
  o = PlateMaskOptions{};
  o.texture_radius_px = 0;
  expect(o, "PlateMaskOptions.texture_radius_px");
  o = PlateMaskOptions{};
  o.skin_max_texture = 0;
  expect(o, "PlateMaskOptions.skin_max_texture");
  o = PlateMaskOptions{};
  o.skin_r = 1.5;
  expect(o, "PlateMaskOptions.skin_r");
  o = PlateMaskOptions{};
  o.skin_g = 0;
  expect(o, "PlateMaskOptions.skin_g");
  o = PlateMaskOptions{};
  o.skin_max_chroma_distance = 0;
  expect(o, "PlateMaskOptions.skin_max_chroma_distance");
  o = PlateMaskOptions{};
  o.skin_min_value = 300;
  expect(o, "PlateMaskOptions.skin_min_value");
  o = PlateMaskOptions{};
  o.skin_grow_px = -1;
  expect(o, "PlateMaskOptions.skin_grow_px");
  o = PlateMaskOptions{};
  o.close_radius_px = 40;
  expect(o, "PlateMaskOptions.close_radius_px");
  o = PlateMaskOptions{};
  o.open_radius_px = -1;
  expect(o, "PlateMaskOptions.open_radius_px");
  o = PlateMaskOptions{};
  o.min_component_pixels = -1;
  expect(o, "PlateMaskOptions.min_component_pixels");
  o = PlateMaskOptions{};
  o.max_hole_pixels = -1;
  expect(o, "PlateMaskOptions.max_hole_pixels");
}

}  // namespace
}  // namespace hair4d
