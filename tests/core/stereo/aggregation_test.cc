#include "core/stereo/aggregation.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "core/util/error.h"

namespace hair4d {
namespace {

constexpr double kMaxGuidedError = 1e-4;
constexpr double kMaxBoxError = 1e-5;
constexpr int kWidth = 23;
constexpr int kHeight = 19;
constexpr int kLabels = 5;

struct Inputs {
  cv::Mat re, im, mask;
  CostVolume cost;
};

Inputs RandomInputs(uint64_t seed, double mask_share) {
  Inputs in;
  cv::RNG rng(seed);
  in.re.create(kHeight, kWidth, CV_32F);
  in.im.create(kHeight, kWidth, CV_32F);
  in.mask.create(kHeight, kWidth, CV_8U);
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) {
      // A guide inside the unit disc, like O = F e^{2iθ}.
      const double f = rng.uniform(0.0, 1.0), angle = rng.uniform(0.0, 2 * M_PI);
      in.re.at<float>(y, x) = static_cast<float>(f * std::cos(angle));
      in.im.at<float>(y, x) = static_cast<float>(f * std::sin(angle));
      in.mask.at<uchar>(y, x) = rng.uniform(0.0, 1.0) < mask_share ? 255 : 0;
    }
  }
  in.cost = CostVolume(kWidth, kHeight, kLabels);
  for (int k = 0; k < kLabels; ++k) {
    for (int y = 0; y < kHeight; ++y) {
      for (int x = 0; x < kWidth; ++x)
        in.cost.at(k, y, x) = static_cast<float>(rng.uniform(0.0, 1.0));
    }
  }
  return in;
}

// Pixels of the (2r+1)² box around (x, y) inside the image and the mask.
std::vector<cv::Point> Window(const cv::Mat& mask, int x, int y, int r) {
  std::vector<cv::Point> points;
  for (int yy = std::max(0, y - r); yy <= std::min(mask.rows - 1, y + r); ++yy) {
    for (int xx = std::max(0, x - r); xx <= std::min(mask.cols - 1, x + r); ++xx) {
      if (mask.at<uchar>(yy, xx)) points.emplace_back(xx, yy);
    }
  }
  return points;
}

// Textbook guided filter (He et al.) with masked windows, in double, one pixel at a time.
CostVolume NaiveGuided(const Inputs& in, int r, double eps) {
  CostVolume out = in.cost;
  for (int k = 0; k < kLabels; ++k) {
    cv::Mat a1(kHeight, kWidth, CV_64F), a2(kHeight, kWidth, CV_64F), b(kHeight, kWidth, CV_64F);
    for (int y = 0; y < kHeight; ++y) {
      for (int x = 0; x < kWidth; ++x) {
        const std::vector<cv::Point> window = Window(in.mask, x, y, r);
        if (window.empty()) continue;
        Eigen::Vector2d mu = Eigen::Vector2d::Zero(), cov = Eigen::Vector2d::Zero();
        Eigen::Matrix2d sigma = Eigen::Matrix2d::Zero();
        double mean_c = 0;
        for (const cv::Point& q : window) {
          const Eigen::Vector2d g(in.re.at<float>(q), in.im.at<float>(q));
          const double c = in.cost.at(k, q.y, q.x);
          mu += g;
          sigma += g * g.transpose();
          mean_c += c;
          cov += g * c;
        }
        const double n = static_cast<double>(window.size());
        mu /= n;
        mean_c /= n;
        sigma = sigma / n - mu * mu.transpose();
        cov = cov / n - mu * mean_c;
        const Eigen::Vector2d a = (sigma + eps * Eigen::Matrix2d::Identity()).inverse() * cov;
        a1.at<double>(y, x) = a.x();
        a2.at<double>(y, x) = a.y();
        b.at<double>(y, x) = mean_c - a.dot(mu);
      }
    }
    for (int y = 0; y < kHeight; ++y) {
      for (int x = 0; x < kWidth; ++x) {
        if (!in.mask.at<uchar>(y, x)) continue;
        const std::vector<cv::Point> window = Window(in.mask, x, y, r);
        double sa1 = 0, sa2 = 0, sb = 0;
        for (const cv::Point& q : window) {
          sa1 += a1.at<double>(q);
          sa2 += a2.at<double>(q);
          sb += b.at<double>(q);
        }
        const double n = static_cast<double>(window.size());
        out.at(k, y, x) = static_cast<float>(sa1 / n * in.re.at<float>(y, x) +
                                             sa2 / n * in.im.at<float>(y, x) + sb / n);
      }
    }
  }
  return out;
}

CostVolume NaiveBox(const Inputs& in, int r) {
  CostVolume out = in.cost;
  for (int k = 0; k < kLabels; ++k) {
    for (int y = 0; y < kHeight; ++y) {
      for (int x = 0; x < kWidth; ++x) {
        if (!in.mask.at<uchar>(y, x)) continue;
        double sum = 0;
        const std::vector<cv::Point> window = Window(in.mask, x, y, r);
        for (const cv::Point& q : window) sum += in.cost.at(k, q.y, q.x);
        out.at(k, y, x) = static_cast<float>(sum / window.size());
      }
    }
  }
  return out;
}

// The guided filter (the default is no aggregation).
AggregationOptions Guided() {
  AggregationOptions options;
  options.method = AggregationMethod::kGuided;
  return options;
}

double MaxDifference(const CostVolume& a, const CostVolume& b) {
  double worst = 0;
  for (size_t i = 0; i < a.slice_size() * a.num_labels(); ++i) {
    worst = std::max(worst, static_cast<double>(std::fabs(a.data()[i] - b.data()[i])));
  }
  return worst;
}

TEST(AggregateCost, GuidedFilterEqualsNaivePerPixelReference) {
  for (double mask_share : {1.0, 0.7}) {
    for (int threads : {1, 2}) {
      Inputs in = RandomInputs(42, mask_share);
      AggregationOptions options = Guided();
      options.radius_px = 3;
      options.epsilon = 1e-3;
      options.num_threads = threads;
      const CostVolume expected = NaiveGuided(in, options.radius_px, options.epsilon);
      AggregateCost(in.re, in.im, in.mask, options, &in.cost);
      EXPECT_LT(MaxDifference(in.cost, expected), kMaxGuidedError)
          << "mask share " << mask_share << ", threads " << threads;
    }
  }
}

TEST(AggregateCost, GuidedFilterWithAlgorithmRadiusEqualsNaive) {
  Inputs in = RandomInputs(7, 0.8);
  const CostVolume expected = NaiveGuided(in, 7, 1e-3);
  AggregationOptions options = Guided();
  options.radius_px = 7;  // ALGORITHM.md's radius
  AggregateCost(in.re, in.im, in.mask, options, &in.cost);
  EXPECT_LT(MaxDifference(in.cost, expected), kMaxGuidedError);
}

TEST(AggregateCost, BoxEqualsNaiveMaskedMean) {
  Inputs in = RandomInputs(3, 0.6);
  AggregationOptions options;
  options.method = AggregationMethod::kBox;
  options.radius_px = 2;
  const CostVolume expected = NaiveBox(in, options.radius_px);
  AggregateCost(cv::Mat(), cv::Mat(), in.mask, options, &in.cost);
  EXPECT_LT(MaxDifference(in.cost, expected), kMaxBoxError);
}

TEST(AggregateCost, NoneLeavesCostUnchangedAndMaskOutsideIsKept) {
  Inputs in = RandomInputs(9, 0.5);
  const CostVolume before = in.cost;
  AggregationOptions options;
  options.method = AggregationMethod::kNone;
  AggregateCost(in.re, in.im, in.mask, options, &in.cost);
  EXPECT_EQ(MaxDifference(in.cost, before), 0.0);
  options.method = AggregationMethod::kGuided;
  AggregateCost(in.re, in.im, in.mask, options, &in.cost);
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) {
      if (!in.mask.at<uchar>(y, x)) {
        EXPECT_EQ(in.cost.at(2, y, x), before.at(2, y, x));
      }
    }
  }
}

TEST(AggregateCost, GuidedFilterKeepsEdgesOfTheGuide) {
  // Two regions of different orientation, each with its own constant cost plus
  // noise: the guided result stays close to each region's cost up to the edge.
  Inputs in = RandomInputs(1, 1.0);
  cv::RNG rng(2);
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) {
      const bool left = x < kWidth / 2;
      in.re.at<float>(y, x) = left ? 1.0f : -1.0f;
      in.im.at<float>(y, x) = 0.0f;
      in.cost.at(0, y, x) = (left ? 0.2f : 0.8f) + static_cast<float>(rng.gaussian(0.02));
    }
  }
  AggregationOptions options = Guided();
  options.radius_px = 4;
  AggregateCost(in.re, in.im, in.mask, options, &in.cost);
  EXPECT_NEAR(in.cost.at(0, kHeight / 2, kWidth / 2 - 1), 0.2f, 0.03f);
  EXPECT_NEAR(in.cost.at(0, kHeight / 2, kWidth / 2), 0.8f, 0.03f);
}

TEST(AggregateCost, RejectsMismatchedGuideAndMask) {
  Inputs in = RandomInputs(4, 1.0);
  const cv::Mat small(5, 5, CV_32F, cv::Scalar(0));
  try {
    AggregateCost(small, in.im, in.mask, Guided(), &in.cost);
    FAIL();
  } catch (const MismatchError& e) {
    EXPECT_NE(std::string(e.what()).find("guide_re"), std::string::npos) << e.what();
  }
  EXPECT_THROW(AggregateCost(in.re, in.im, cv::Mat(5, 5, CV_8U), Guided(), &in.cost),
               MismatchError);
}

TEST(AggregationOptions, ValidateNamesFieldValueAndRule) {
  AggregationOptions o;
  EXPECT_NO_THROW(o.Validate());
  auto expect = [](const AggregationOptions& options, const std::string& field,
                   const std::string& value) {
    try {
      options.Validate();
      FAIL() << field;
    } catch (const OptionsError& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(value), std::string::npos) << e.what();
    }
  };
  o.radius_px = 0;
  expect(o, "radius_px", "0");
  o = {};
  o.epsilon = 0;
  expect(o, "epsilon", "0");
  o = {};
  o.num_threads = 65;
  expect(o, "num_threads", "65");
}

}  // namespace
}  // namespace hair4d
