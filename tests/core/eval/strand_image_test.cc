// Strand pictures: colours fixed by id, strands drawn where the camera projects them over the
// dimmed input image.
#include "core/eval/strand_image.h"

#include <gtest/gtest.h>

#include <set>

namespace hair4d {
namespace {

constexpr int kWidth = 41, kHeight = 31;  // the principal point is a pixel centre (20, 15)
constexpr double kFocal_px = 100.0;
constexpr int kGrey = 200;
constexpr int kMaxAntialiasLoss = 40;  // grey levels a 1 px anti-aliased line may lose

Camera FrontCamera() {
  return LookAtCamera("cam0", kWidth, kHeight, kFocal_px, Eigen::Vector3d::Zero(),
                      Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, -1, 0));
}

const cv::Mat kInput(kHeight, kWidth, CV_8UC3, cv::Scalar(kGrey, kGrey, kGrey));
const uchar kDimmed = cv::saturate_cast<uchar>(kGrey * kStrandImageBackground);

// A strand through the optical axis, 1 m away, along image x from pixel 5 to 35.
ScoredStrand HorizontalStrand(int id, double depth_m = 1.0) {
  ScoredStrand strand{id, {}};
  for (int j = -15; j <= 15; ++j) strand.points.emplace_back(0.01f * j, 0.0f, depth_m);
  return strand;
}

TEST(StrandColour, IsFixedByTheIdSaturatedAndVariesWithIt) {
  std::set<std::vector<uchar>> colours;
  for (int id = 0; id < 50; ++id) {
    const cv::Vec3b c = StrandColour(id);
    EXPECT_EQ(c, StrandColour(id));
    EXPECT_EQ(std::max({c[0], c[1], c[2]}), 255) << id;
    EXPECT_EQ(std::min({c[0], c[1], c[2]}), 0) << id;
    colours.insert({c[0], c[1], c[2]});
  }
  EXPECT_GT(colours.size(), 30u);
}

TEST(RenderStrandImage, DrawsEachStrandInItsColourOverTheDimmedImage) {
  const ScoredStrand strand = HorizontalStrand(7);
  const cv::Mat out = RenderStrandImage(FrontCamera(), kInput, {strand});
  ASSERT_EQ(out.size(), kInput.size());
  ASSERT_EQ(out.type(), CV_8UC3);
  const cv::Vec3b colour = StrandColour(7);
  for (int x = 6; x <= 34; ++x) {
    const cv::Vec3b pixel = out.at<cv::Vec3b>(15, x);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(pixel[c], colour[c], kMaxAntialiasLoss) << x;
  }
  // Away from the strand: the input, dimmed.
  for (const cv::Point p :
       {cv::Point(20, 5), cv::Point(2, 15), cv::Point(39, 15), cv::Point(20, 25)}) {
    EXPECT_EQ(out.at<cv::Vec3b>(p), cv::Vec3b(kDimmed, kDimmed, kDimmed)) << p;
  }
}

TEST(RenderStrandImage, StrandsBehindTheCameraAreNotDrawn) {
  const cv::Mat out = RenderStrandImage(FrontCamera(), kInput, {HorizontalStrand(7, -1.0)});
  cv::Mat differs;
  cv::compare(out.reshape(1), cv::Scalar(kDimmed), differs, cv::CMP_NE);
  EXPECT_EQ(cv::countNonZero(differs), 0);
}

}  // namespace
}  // namespace hair4d
