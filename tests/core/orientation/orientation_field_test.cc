#include "core/orientation/orientation_field.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "core/util/error.h"

namespace hair4d {
namespace {

constexpr double kMaxStripeAngleError_deg = 0.5;  // sub-bin accuracy with 1° bins
constexpr double kMaxMedianStripeAngleError_deg = 0.25;
constexpr double kMaxCoarseLevelAngleError_deg = 2.0;
constexpr double kMinStripeToNoiseConfidenceRatio = 2.0;
constexpr double kMaxSampleError = 1e-5;
constexpr double kMinConfidenceForAngle = 0.2;
// Noisy stripes: averaging over σ = 2 px keeps at most this share of the raw field's
// median error (measured: about a third).
constexpr double kMaxSmoothedToRawError = 0.6;
constexpr double kMinRawErrorOfNoisyStripes_deg = 2.0;
// Normalised convolution: the mask's edge column keeps at least this share of the
// interior's mean confidence (about half without the normalisation).
constexpr double kMinEdgeToInteriorConfidence = 0.85;

double Deg(double rad) { return rad * 180.0 / M_PI; }

// Distance between two orientations modulo π, radians.
double OrientationDistance(double a, double b) {
  double d = std::fmod(std::fabs(a - b), M_PI);
  return std::min(d, M_PI - d);
}

// Sinusoidal stripes running along theta (varying across it), period in pixels.
cv::Mat Stripes(int width, int height, double theta_rad, double period_px) {
  cv::Mat image(height, width, CV_32F);
  const double s = std::sin(theta_rad), c = std::cos(theta_rad);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const double across = -(x - width / 2.0) * s + (y - height / 2.0) * c;
      image.at<float>(y, x) =
          static_cast<float>(0.5 + 0.5 * std::cos(2 * M_PI * across / period_px));
    }
  }
  return image;
}

// Largest orientation error over the interior (away from the border by
// `margin`) at pixels whose confidence is at least `min_confidence`. An even
// filter has no response where the stripe crosses its mean, so orientation is
// only defined where the confidence is not tiny.
double MaxInteriorError_deg(const OrientationField& field, double theta_rad, int margin,
                            double min_confidence = kMinConfidenceForAngle) {
  double worst = 0;
  for (int y = margin; y < field.height() - margin; ++y) {
    for (int x = margin; x < field.width() - margin; ++x) {
      if (field.confidence.at<float>(y, x) < min_confidence) continue;
      worst = std::max(worst, OrientationDistance(field.theta.at<float>(y, x), theta_rad));
    }
  }
  return Deg(worst);
}

// Median orientation error over the interior, all pixels.
double MedianInteriorError_deg(const OrientationField& field, double theta_rad, int margin) {
  std::vector<double> errors;
  for (int y = margin; y < field.height() - margin; ++y) {
    for (int x = margin; x < field.width() - margin; ++x) {
      errors.push_back(OrientationDistance(field.theta.at<float>(y, x), theta_rad));
    }
  }
  std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
  return Deg(errors[errors.size() / 2]);
}

// O = F·e^{2iθ} at every pixel, F in [0, 1], θ in [0, π).
void ExpectComplexFieldOfThetaAndConfidence(const OrientationField& field, double tolerance) {
  for (int y = 0; y < field.height(); ++y) {
    for (int x = 0; x < field.width(); ++x) {
      const float f = field.confidence.at<float>(y, x);
      const float theta = field.theta.at<float>(y, x);
      ASSERT_GE(f, 0.0f);
      ASSERT_LE(f, 1.0f);
      ASSERT_GE(theta, 0.0f);
      ASSERT_LT(theta, static_cast<float>(M_PI));
      EXPECT_NEAR(field.re.at<float>(y, x), f * std::cos(2 * theta), tolerance);
      EXPECT_NEAR(field.im.at<float>(y, x), f * std::sin(2 * theta), tolerance);
    }
  }
}

class StripeOrientationTest : public ::testing::TestWithParam<FilterKernel> {};

TEST_P(StripeOrientationTest, RecoversStripeAngleWithinSubBinTolerance) {
  FilterBankOptions bank_options;
  bank_options.kernel = GetParam();
  const FilterBank bank(bank_options);
  const OrientationFieldOptions options;
  // 41 angles, most of them between bins (bins are 1° apart).
  for (int i = 0; i < 41; ++i) {
    const double theta = i * M_PI / 41 + 0.0123;
    const OrientationField field =
        ComputeOrientationField(Stripes(48, 48, theta, 4.0), cv::Mat(), bank, options);
    EXPECT_LT(MaxInteriorError_deg(field, theta, 10), kMaxStripeAngleError_deg)
        << "theta = " << Deg(theta) << " deg";
    EXPECT_LT(MedianInteriorError_deg(field, theta, 10), kMaxMedianStripeAngleError_deg)
        << "theta = " << Deg(theta) << " deg";
  }
}

INSTANTIATE_TEST_SUITE_P(BothKernels, StripeOrientationTest,
                         ::testing::Values(FilterKernel::kGabor, FilterKernel::kOrientedDoG));

TEST(OrientationField, ComplexFieldMatchesThetaAndConfidence) {
  const FilterBank bank(FilterBankOptions{});
  ExpectComplexFieldOfThetaAndConfidence(
      ComputeOrientationField(Stripes(40, 30, 0.7, 4.0), cv::Mat(), bank,
                              OrientationFieldOptions{}),
      1e-6);
}

TEST(OrientationField, ConfidenceHigherOnStripesThanOnFlatOrNoise) {
  const int width = 96, height = 32;
  // Left third stripes, middle flat grey, right third noise of the same spread.
  cv::Mat image = Stripes(width, height, 0.4, 4.0);
  cv::Mat noise(height, width / 3, CV_32F);
  cv::RNG rng(3);
  rng.fill(noise, cv::RNG::NORMAL, 0.5, 0.5 / std::sqrt(2.0));
  image(cv::Rect(width / 3, 0, width / 3, height)).setTo(0.5);
  noise.copyTo(image(cv::Rect(2 * width / 3, 0, width / 3, height)));
  const FilterBank bank(FilterBankOptions{});
  const OrientationField field =
      ComputeOrientationField(image, cv::Mat(), bank, OrientationFieldOptions{});
  const int margin = 9;
  auto mean_in = [&](int x0, int x1) {
    return cv::mean(field.confidence(cv::Rect(x0, margin, x1 - x0, height - 2 * margin)))[0];
  };
  const double stripes = mean_in(margin, width / 3 - margin);
  const double flat = mean_in(width / 3 + margin, 2 * width / 3 - margin);
  const double noisy = mean_in(2 * width / 3 + margin, width - margin);
  EXPECT_GT(stripes, kMinStripeToNoiseConfidenceRatio * noisy);
  EXPECT_LT(flat, 1e-3);
  EXPECT_GT(stripes, 0.5);
}

TEST(OrientationField, MaskZeroesFieldOutsideAndNormalisesInside) {
  const int width = 48, height = 40;
  cv::Mat mask = cv::Mat::zeros(height, width, CV_8U);
  mask(cv::Rect(8, 6, 30, 26)).setTo(200);
  const FilterBank bank(FilterBankOptions{});
  cv::Mat image = Stripes(width, height, 1.2, 4.0);
  cv::Mat noise(height, width, CV_32F);
  cv::RNG rng(5);
  rng.fill(noise, cv::RNG::UNIFORM, -0.2, 0.2);
  image += noise;
  const OrientationField field =
      ComputeOrientationField(image, mask, bank, OrientationFieldOptions{});
  std::vector<float> inside;
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      if (mask.at<uchar>(y, x)) {
        EXPECT_EQ(field.mask.at<uchar>(y, x), 255);
        inside.push_back(field.confidence.at<float>(y, x));
      } else {
        EXPECT_EQ(field.mask.at<uchar>(y, x), 0);
        EXPECT_EQ(field.re.at<float>(y, x), 0.0f);
        EXPECT_EQ(field.im.at<float>(y, x), 0.0f);
        EXPECT_EQ(field.confidence.at<float>(y, x), 0.0f);
      }
    }
  }
  // About 5% of the mask pixels sit at the clamp value 1.
  const double at_one = std::count(inside.begin(), inside.end(), 1.0f) / double(inside.size());
  EXPECT_GT(at_one, 0.03);
  EXPECT_LT(at_one, 0.08);
}

TEST(SmoothOrientationField, AveragesNoisyStripesTowardTheirAngle) {
  const int size = 64;
  const double theta = 0.6;
  cv::Mat image = Stripes(size, size, theta, 4.0);
  cv::Mat noise(size, size, CV_32F);
  cv::RNG rng(7);
  rng.fill(noise, cv::RNG::NORMAL, 0.0, 0.6);
  image += noise;
  const FilterBank bank(FilterBankOptions{});
  const OrientationField raw =
      ComputeOrientationField(image, cv::Mat(), bank, OrientationFieldOptions{});
  const OrientationField smoothed = SmoothOrientationField(raw, 2.0);
  const double raw_error = MedianInteriorError_deg(raw, theta, 10);
  const double smoothed_error = MedianInteriorError_deg(smoothed, theta, 10);
  ASSERT_GT(raw_error, kMinRawErrorOfNoisyStripes_deg) << "the noise must disturb the raw field";
  EXPECT_LT(smoothed_error, kMaxSmoothedToRawError * raw_error)
      << "raw " << raw_error << " deg, smoothed " << smoothed_error << " deg";
  ExpectComplexFieldOfThetaAndConfidence(smoothed, 1e-5);
}

TEST(SmoothOrientationField, AveragesOnlyOverTheMaskAndCopiesTheRest) {
  const int width = 48, height = 40, edge = 23;
  cv::Mat mask = cv::Mat::zeros(height, width, CV_8U);
  mask(cv::Rect(0, 0, edge + 1, height)).setTo(255);
  const FilterBank bank(FilterBankOptions{});
  const OrientationField raw = ComputeOrientationField(Stripes(width, height, 1.2, 4.0), mask, bank,
                                                       OrientationFieldOptions{});
  const OrientationField smoothed = SmoothOrientationField(raw, 3.0);
  const cv::Rect rows(0, 10, 1, height - 20);
  const double interior = cv::mean(smoothed.confidence(cv::Rect(8, rows.y, 8, rows.height)))[0];
  const double at_edge = cv::mean(smoothed.confidence(cv::Rect(edge, rows.y, 1, rows.height)))[0];
  EXPECT_GT(at_edge, kMinEdgeToInteriorConfidence * interior)
      << "edge " << at_edge << ", interior " << interior;
  EXPECT_EQ(cv::norm(smoothed.mask, raw.mask, cv::NORM_INF), 0.0);
  const cv::Rect outside(edge + 1, 0, width - edge - 1, height);
  EXPECT_EQ(cv::norm(smoothed.re(outside), raw.re(outside), cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(smoothed.im(outside), raw.im(outside), cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(smoothed.confidence(outside), cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(smoothed.theta(outside), raw.theta(outside), cv::NORM_INF), 0.0);
}

TEST(SmoothOrientationField, CoherenceConfidenceMeasuresAgreementNotContrast) {
  // A field made by hand: strands along x left of column 20 (doubled angle 0) with
  // F 0.3, along y right of it (doubled angle π) with F 0.9; in rows 4–12 the left part
  // alternates between the two orientations column by column.
  const int width = 40, height = 30, boundary = 20, mixed_row = 8;
  OrientationField field;
  field.mask = cv::Mat(height, width, CV_8U, cv::Scalar(255));
  field.re = cv::Mat(height, width, CV_32F);
  field.im = cv::Mat::zeros(height, width, CV_32F);
  field.confidence = cv::Mat(height, width, CV_32F);
  field.theta = cv::Mat::zeros(height, width, CV_32F);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const bool along_y = x >= boundary || (std::abs(y - mixed_row) <= 4 && x % 2 == 1);
      const float f = x >= boundary ? 0.9f : 0.3f;
      field.re.at<float>(y, x) = along_y ? -f : f;
      field.confidence.at<float>(y, x) = f;
    }
  }
  const OrientationField coherent =
      SmoothOrientationField(field, 1.0, SmoothedConfidence::kCoherence);
  const OrientationField response = SmoothOrientationField(field, 1.0);
  // Far from the boundary both halves agree fully, whatever their contrast.
  EXPECT_NEAR(coherent.confidence.at<float>(20, 8), 1.0f, 1e-5);
  EXPECT_NEAR(coherent.confidence.at<float>(20, 32), 1.0f, 1e-5);
  EXPECT_LT(response.confidence.at<float>(20, 8), 0.5f) << "the response keeps the contrast";
  // Where orientations disagree, the coherence falls: to about 0.01 in the alternating
  // block, and to about 0.14 beside the boundary, where the right part's larger F
  // nearly cancels the left part's larger weight.
  EXPECT_LT(coherent.confidence.at<float>(mixed_row, 8), 0.1f);
  EXPECT_LT(coherent.confidence.at<float>(20, boundary - 1), 0.3f);
  EXPECT_NEAR(coherent.theta.at<float>(20, 8), 0.0f, 1e-5);
  EXPECT_NEAR(coherent.theta.at<float>(20, 32), M_PI / 2, 1e-5);
  EXPECT_NEAR(coherent.re.at<float>(20, 32), -coherent.confidence.at<float>(20, 32), 1e-5);
}

TEST(OrientationPyramid, SmoothingOptionAveragesEveryLevel) {
  const FilterBank bank(FilterBankOptions{});
  cv::Mat image = Stripes(64, 48, 2.0, 4.0);
  cv::Mat noise(48, 64, CV_32F);
  cv::RNG rng(11);
  rng.fill(noise, cv::RNG::NORMAL, 0.0, 0.3);
  image += noise;
  OrientationFieldOptions options;
  options.num_levels = 2;
  options.smoothing_sigma_px = 0;
  const OrientationPyramid raw = ComputeOrientationPyramid(image, cv::Mat(), bank, options);
  options.smoothing_sigma_px = 1.5;
  const OrientationPyramid smoothed = ComputeOrientationPyramid(image, cv::Mat(), bank, options);
  ASSERT_EQ(smoothed.num_levels(), 2);
  for (int l = 0; l < 2; ++l) {
    const OrientationField expected = SmoothOrientationField(raw.levels[l], 1.5);
    EXPECT_EQ(cv::norm(smoothed.levels[l].re, expected.re, cv::NORM_INF), 0.0) << "level " << l;
    EXPECT_EQ(cv::norm(smoothed.levels[l].im, expected.im, cv::NORM_INF), 0.0) << "level " << l;
    EXPECT_EQ(cv::norm(smoothed.levels[l].confidence, expected.confidence, cv::NORM_INF), 0.0);
    EXPECT_GT(cv::norm(smoothed.levels[l].re, raw.levels[l].re, cv::NORM_INF), 0.01)
        << "level " << l << " was not averaged";
  }
}

TEST(OrientationPyramid, LevelSizesHalveLikePyrDown) {
  const FilterBank bank(FilterBankOptions{});
  OrientationFieldOptions options;
  options.num_levels = 3;
  const OrientationPyramid pyramid =
      ComputeOrientationPyramid(Stripes(101, 75, 0.3, 4.0), cv::Mat(), bank, options);
  ASSERT_EQ(pyramid.num_levels(), 3);
  EXPECT_EQ(pyramid.levels[0].width(), 101);
  EXPECT_EQ(pyramid.levels[0].height(), 75);
  EXPECT_EQ(pyramid.levels[1].width(), 51);
  EXPECT_EQ(pyramid.levels[1].height(), 38);
  EXPECT_EQ(pyramid.levels[2].width(), 26);
  EXPECT_EQ(pyramid.levels[2].height(), 19);
  for (const OrientationField& level : pyramid.levels) {
    EXPECT_EQ(level.mask.size(), level.re.size());
    EXPECT_EQ(level.theta.size(), level.re.size());
  }
}

TEST(OrientationPyramid, OrientationConsistentAcrossLevels) {
  const FilterBank bank(FilterBankOptions{});
  OrientationFieldOptions options;
  options.num_levels = 3;
  for (double theta : {0.25, 1.1, 2.3}) {
    // Period 12 px: 12, 6 and 3 px at levels 0, 1, 2.
    const OrientationPyramid pyramid =
        ComputeOrientationPyramid(Stripes(160, 128, theta, 12.0), cv::Mat(), bank, options);
    for (int l = 0; l < pyramid.num_levels(); ++l) {
      EXPECT_LT(MaxInteriorError_deg(pyramid.levels[l], theta, 10), kMaxCoarseLevelAngleError_deg)
          << "level " << l << " theta " << theta;
    }
  }
}

TEST(OrientationPyramid, MaskShrinksWithTheLevels) {
  const FilterBank bank(FilterBankOptions{});
  cv::Mat mask = cv::Mat::zeros(64, 64, CV_8U);
  mask(cv::Rect(16, 16, 32, 32)).setTo(1);
  const OrientationPyramid pyramid =
      ComputeOrientationPyramid(Stripes(64, 64, 0.5, 4.0), mask, bank, OrientationFieldOptions{});
  EXPECT_EQ(cv::countNonZero(pyramid.levels[0].mask), 32 * 32);
  EXPECT_NEAR(cv::countNonZero(pyramid.levels[1].mask), 16 * 16, 2 * 16 + 1);
  EXPECT_NEAR(cv::countNonZero(pyramid.levels[2].mask), 8 * 8, 2 * 8 + 1);
}

TEST(OrientationPyramid, ExtendingAShortPyramidGivesTheLongOne) {
  const FilterBank bank(FilterBankOptions{});
  cv::Mat mask = cv::Mat::zeros(96, 80, CV_8U);
  mask(cv::Rect(10, 12, 50, 60)).setTo(255);
  const cv::Mat image = Stripes(80, 96, 0.7, 5.0);
  OrientationFieldOptions options;
  options.num_levels = 4;
  const OrientationPyramid long_pyramid = ComputeOrientationPyramid(image, mask, bank, options);
  options.num_levels = 2;
  OrientationPyramid pyramid = ComputeOrientationPyramid(image, mask, bank, options);
  ExtendOrientationPyramid(image, bank, options, 4, &pyramid);
  ASSERT_EQ(pyramid.num_levels(), 4);
  for (int l = 0; l < 4; ++l) {
    const OrientationField& a = pyramid.levels[l];
    const OrientationField& b = long_pyramid.levels[l];
    ASSERT_EQ(a.re.size(), b.re.size()) << l;
    EXPECT_EQ(cv::norm(a.mask, b.mask, cv::NORM_INF), 0) << l;
    EXPECT_EQ(cv::norm(a.re, b.re, cv::NORM_INF), 0) << l;
    EXPECT_EQ(cv::norm(a.im, b.im, cv::NORM_INF), 0) << l;
  }
  // The new levels follow the mask the pyramid holds, not a fresh one.
  OrientationPyramid blanked = ComputeOrientationPyramid(image, mask, bank, options);
  blanked.levels[1].mask.setTo(0);
  ExtendOrientationPyramid(image, bank, options, 3, &blanked);
  EXPECT_EQ(cv::countNonZero(blanked.levels[2].mask), 0);
  // Already long enough: unchanged; a pyramid of another image: an error.
  ExtendOrientationPyramid(image, bank, options, 3, &pyramid);
  EXPECT_EQ(pyramid.num_levels(), 4);
  OrientationPyramid empty;
  EXPECT_THROW(ExtendOrientationPyramid(image, bank, options, 3, &empty), MismatchError);
  EXPECT_THROW(ExtendOrientationPyramid(Stripes(40, 48, 0.7, 5.0), bank, options, 3, &pyramid),
               MismatchError);
}

TEST(OrientationField, BilinearSampleEqualsNaiveInterpolation) {
  OrientationField field;
  field.re.create(9, 13, CV_32F);
  field.im.create(9, 13, CV_32F);
  cv::RNG rng(17);
  rng.fill(field.re, cv::RNG::UNIFORM, -1.0, 1.0);
  rng.fill(field.im, cv::RNG::UNIFORM, -1.0, 1.0);
  for (int i = 0; i < 500; ++i) {
    const double x = rng.uniform(0.0, 12.0), y = rng.uniform(0.0, 8.0);
    const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
    const double ax = x - x0, ay = y - y0;
    auto at = [&](const cv::Mat& m, int yy, int xx) {
      return static_cast<double>(m.at<float>(std::min(yy, 8), std::min(xx, 12)));
    };
    auto naive = [&](const cv::Mat& m) {
      return (1 - ax) * (1 - ay) * at(m, y0, x0) + ax * (1 - ay) * at(m, y0, x0 + 1) +
             (1 - ax) * ay * at(m, y0 + 1, x0) + ax * ay * at(m, y0 + 1, x0 + 1);
    };
    float re = 0, im = 0;
    ASSERT_TRUE(field.Sample(x, y, &re, &im));
    EXPECT_NEAR(re, naive(field.re), kMaxSampleError);
    EXPECT_NEAR(im, naive(field.im), kMaxSampleError);
  }
  // Corners and edges are inside; anything beyond them is not.
  float re = 0, im = 0;
  EXPECT_TRUE(field.Sample(12.0, 8.0, &re, &im));
  EXPECT_FLOAT_EQ(re, field.re.at<float>(8, 12));
  EXPECT_TRUE(field.Sample(0.0, 0.0, &re, &im));
  EXPECT_FLOAT_EQ(im, field.im.at<float>(0, 0));
  EXPECT_FALSE(field.Sample(-0.01, 3.0, &re, &im));
  EXPECT_FALSE(field.Sample(3.0, 8.01, &re, &im));
}

TEST(OrientationField, SamplingTheComplexFieldAveragesOrientationsCorrectly) {
  // θ = 1° and θ = 179° are 2° apart; their bilinear midpoint must be 0° (not 90°).
  OrientationField field;
  field.re.create(1, 2, CV_32F);
  field.im.create(1, 2, CV_32F);
  const double a = 1.0 * M_PI / 180, b = 179.0 * M_PI / 180;
  field.re.at<float>(0, 0) = std::cos(2 * a);
  field.im.at<float>(0, 0) = std::sin(2 * a);
  field.re.at<float>(0, 1) = std::cos(2 * b);
  field.im.at<float>(0, 1) = std::sin(2 * b);
  float re = 0, im = 0;
  ASSERT_TRUE(field.Sample(0.5, 0.0, &re, &im));
  EXPECT_GT(re, 0.99f);
  EXPECT_NEAR(im, 0.0f, 1e-6);
}

TEST(OrientationField, RejectsBadImageAndMask) {
  const FilterBank bank(FilterBankOptions{});
  const OrientationFieldOptions options;
  try {
    ComputeOrientationField(cv::Mat(8, 8, CV_64F, cv::Scalar(0)), cv::Mat(), bank, options);
    FAIL() << "expected MismatchError";
  } catch (const MismatchError& e) {
    EXPECT_NE(std::string(e.what()).find("orientation image"), std::string::npos) << e.what();
  }
  try {
    ComputeOrientationField(cv::Mat(8, 8, CV_8U, cv::Scalar(0)), cv::Mat(8, 9, CV_8U), bank,
                            options);
    FAIL() << "expected MismatchError";
  } catch (const MismatchError& e) {
    EXPECT_NE(std::string(e.what()).find("orientation mask"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("9x8"), std::string::npos) << e.what();
  }
}

TEST(OrientationFieldOptions, ValidateNamesFieldValueAndRule) {
  OrientationFieldOptions options;
  EXPECT_NO_THROW(options.Validate());
  options.num_levels = 0;
  try {
    options.Validate();
    FAIL();
  } catch (const OptionsError& e) {
    EXPECT_NE(std::string(e.what()).find("num_levels"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("value 0"), std::string::npos);
  }
  options = {};
  options.confidence_percentile = 1.5;
  try {
    options.Validate();
    FAIL();
  } catch (const OptionsError& e) {
    EXPECT_NE(std::string(e.what()).find("confidence_percentile"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("1.5"), std::string::npos);
  }
  options = {};
  options.smoothing_sigma_px = 0.25;
  try {
    options.Validate();
    FAIL();
  } catch (const OptionsError& e) {
    EXPECT_NE(std::string(e.what()).find("smoothing_sigma_px"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("0.25"), std::string::npos);
  }
  const OrientationField field = ComputeOrientationField(Stripes(16, 16, 0.3, 4.0), cv::Mat(),
                                                         FilterBank(FilterBankOptions{}), {});
  try {
    SmoothOrientationField(field, 20.0);
    FAIL();
  } catch (const OptionsError& e) {
    EXPECT_NE(std::string(e.what()).find("sigma_px"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("20"), std::string::npos) << e.what();
  }
}

TEST(GreyImage, ConvertsEightBitColourToUnitRange) {
  cv::Mat colour(2, 2, CV_8UC3, cv::Scalar(255, 255, 255));
  const cv::Mat grey = GreyImage(colour);
  ASSERT_EQ(grey.type(), CV_32FC1);
  EXPECT_NEAR(grey.at<float>(1, 1), 1.0f, 1e-6);
}

}  // namespace
}  // namespace hair4d
