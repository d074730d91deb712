// Tri-state mask evaluation on small synthetic masks with known counts.
#include "core/masks/mask_eval.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "core/util/error.h"

namespace hair4d {
namespace {

// A 40x40 image with a 20x20 hair square at (10,10)-(29,29).
cv::Mat Square() {
  cv::Mat m(40, 40, CV_8U, cv::Scalar(0));
  m(cv::Rect(10, 10, 20, 20)).setTo(255);
  return m;
}

TEST(TriStateTruth, BandWithoutErosionIsEmpty) {
  MaskEvalOptions options;
  options.band_px = 0;
  const cv::Mat labels = TriStateTruth(Square(), options);
  EXPECT_EQ(cv::countNonZero(labels == kTruthDoNotCare), 0);
  EXPECT_EQ(cv::countNonZero(labels == kTruthHair), 400);
  EXPECT_EQ(cv::countNonZero(labels == kTruthNotHair), 1600 - 400);
}

TEST(TriStateTruth, BandOfOnePixelEachSideOfTheBoundary) {
  MaskEvalOptions options;
  options.band_px = 1;  // a 3x3 disc is a cross: erodes one pixel on each side of a straight edge
  const cv::Mat labels = TriStateTruth(Square(), options);
  // Hair core: 18x18 square. Not-hair core: everything farther than one pixel from the square,
  // i.e. outside the 22x22 square minus its 4 corners (the cross does not reach diagonally).
  EXPECT_EQ(cv::countNonZero(labels == kTruthHair), 18 * 18);
  EXPECT_EQ(cv::countNonZero(labels == kTruthNotHair), 1600 - (22 * 22 - 4));
  EXPECT_EQ(labels.at<uchar>(10, 10), kTruthDoNotCare);
  EXPECT_EQ(labels.at<uchar>(9, 15), kTruthDoNotCare);
  EXPECT_EQ(labels.at<uchar>(8, 15), kTruthNotHair);
  EXPECT_EQ(labels.at<uchar>(11, 11), kTruthHair);
}

TEST(TriStateTruth, ImageBorderIsNoBoundary) {
  cv::Mat all(10, 10, CV_8U, cv::Scalar(255));
  const cv::Mat labels = TriStateTruth(all, MaskEvalOptions{});
  EXPECT_EQ(cv::countNonZero(labels == kTruthHair), 100);
}

TEST(EvaluateMask, PerfectEstimateScoresOne) {
  const MaskScores s = EvaluateMask(Square(), Square(), MaskEvalOptions{});
  EXPECT_EQ(s.false_positive, 0);
  EXPECT_EQ(s.false_negative, 0);
  EXPECT_DOUBLE_EQ(s.Quality(), 1.0);
  EXPECT_DOUBLE_EQ(s.FalsePositiveRate(), 0.0);
  EXPECT_DOUBLE_EQ(s.FalseNegativeRate(), 0.0);
  EXPECT_EQ(s.hair + s.not_hair + s.do_not_care, 1600);
}

TEST(EvaluateMask, ErrorsInsideTheBandAreNotCounted) {
  MaskEvalOptions options;
  options.band_px = 2;
  cv::Mat grown;  // one pixel larger on every side: all its extra pixels lie in the band
  cv::dilate(Square(), grown, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3)));
  const MaskScores s = EvaluateMask(grown, Square(), options);
  EXPECT_EQ(s.false_positive, 0);
  EXPECT_EQ(s.false_negative, 0);
  options.band_px = 0;
  const MaskScores strict = EvaluateMask(grown, Square(), options);
  EXPECT_EQ(strict.false_positive, 22 * 22 - 20 * 20);
}

TEST(EvaluateMask, KnownFalsePositivesAndNegatives) {
  MaskEvalOptions options;
  options.band_px = 0;
  cv::Mat estimate = Square();
  estimate(cv::Rect(10, 10, 20, 5)).setTo(0);  // 100 hair pixels missed
  estimate(cv::Rect(0, 0, 5, 10)).setTo(255);  // 50 background pixels marked
  const MaskScores s = EvaluateMask(estimate, Square(), options);
  EXPECT_EQ(s.true_positive, 300);
  EXPECT_EQ(s.false_negative, 100);
  EXPECT_EQ(s.false_positive, 50);
  EXPECT_DOUBLE_EQ(s.FalseNegativeRate(), 100.0 / 400.0);
  EXPECT_DOUBLE_EQ(s.FalsePositiveRate(), 50.0 / 1200.0);
  EXPECT_DOUBLE_EQ(s.Quality(), 300.0 / 450.0);
  EXPECT_DOUBLE_EQ(s.FalseShare(), 50.0 / 350.0);
  MaskScores sum = s;
  sum += s;
  EXPECT_EQ(sum.false_positive, 100);
  EXPECT_DOUBLE_EQ(sum.Quality(), s.Quality());
}

TEST(EvaluateMask, SizeMismatchIsAnError) {
  try {
    EvaluateMask(cv::Mat(10, 10, CV_8U, cv::Scalar(0)), Square(), MaskEvalOptions{});
    FAIL() << "expected MismatchError";
  } catch (const MismatchError& e) {
    EXPECT_NE(std::string(e.what()).find("estimate is 10x10, ground truth is 40x40"),
              std::string::npos)
        << e.what();
  }
}

TEST(MaskEvalOptions, BandOutOfRangeNamesTheField) {
  MaskEvalOptions options;
  options.band_px = -1;
  try {
    options.Validate();
    FAIL() << "expected OptionsError";
  } catch (const OptionsError& e) {
    EXPECT_NE(std::string(e.what()).find("MaskEvalOptions.band_px"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("-1 is outside [0, 32]"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace hair4d
