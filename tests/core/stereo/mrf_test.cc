#include "core/stereo/mrf.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "core/util/error.h"

namespace hair4d {
namespace {

constexpr double kEnergyTolerance = 1e-6;
// Share of random 3-label instances on which alpha-expansion must find the optimum.
constexpr double kMinShareOptimal = 0.8;
// Share of pixels of the noisy step that must get their true label back.
constexpr double kMinShareRestored = 0.99;

// Independent energy of a labelling for brute-force checks (all pixels valid).
double BruteEnergy(const CostVolume& cost, const EdgeWeights& w, double lambda, int tau,
                   const std::vector<int>& l) {
  const int width = cost.width();
  const int height = cost.height();
  double e = 0.0;
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const int k = l[y * width + x];
      e += cost.at(k, y, x);
      if (x + 1 < width) {
        e += lambda * w.right.at<float>(y, x) * std::min(std::abs(k - l[y * width + x + 1]), tau);
      }
      if (y + 1 < height) {
        e += lambda * w.down.at<float>(y, x) * std::min(std::abs(k - l[(y + 1) * width + x]), tau);
      }
    }
  }
  return e;
}

// Minimum energy over all labellings, by enumeration.
double BruteForceOptimum(const CostVolume& cost, const EdgeWeights& w, double lambda, int tau) {
  const int n = cost.width() * cost.height();
  const int labels = cost.num_labels();
  std::vector<int> l(n, 0);
  double best = BruteEnergy(cost, w, lambda, tau, l);
  for (;;) {
    int i = 0;
    while (i < n && ++l[i] == labels) l[i++] = 0;
    if (i == n) break;
    best = std::min(best, BruteEnergy(cost, w, lambda, tau, l));
  }
  return best;
}

CostVolume RandomCost(int width, int height, int labels, std::mt19937* rng) {
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  CostVolume cost(width, height, labels);
  for (int k = 0; k < labels; ++k) {
    for (int y = 0; y < height; ++y) {
      for (int x = 0; x < width; ++x) cost.at(k, y, x) = u(*rng);
    }
  }
  return cost;
}

EdgeWeights RandomWeights(int width, int height, std::mt19937* rng) {
  std::uniform_real_distribution<float> u(0.2f, 1.0f);
  EdgeWeights w;
  w.right.create(height, width, CV_32F);
  w.down.create(height, width, CV_32F);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      w.right.at<float>(y, x) = u(*rng);
      w.down.at<float>(y, x) = u(*rng);
    }
  }
  return w;
}

// Cost of a noisy observation of a label image: a V-shaped profile around the
// true label, uniform noise, and a share of pixels whose minimum is elsewhere.
CostVolume NoisyCost(const cv::Mat& truth, int labels, double outlier_share, std::mt19937* rng) {
  std::uniform_real_distribution<float> noise(0.0f, 0.3f);
  std::uniform_real_distribution<double> coin(0.0, 1.0);
  std::uniform_int_distribution<int> any_label(0, labels - 1);
  CostVolume cost(truth.cols, truth.rows, labels);
  for (int y = 0; y < truth.rows; ++y) {
    for (int x = 0; x < truth.cols; ++x) {
      const int k_obs = coin(*rng) < outlier_share ? any_label(*rng) : truth.at<int>(y, x);
      for (int k = 0; k < labels; ++k) {
        cost.at(k, y, x) = std::min(1.0f, std::abs(k - k_obs) / 4.0f) + noise(*rng);
      }
    }
  }
  return cost;
}

cv::Mat StepLabels(int width, int height, int left, int right) {
  cv::Mat truth(height, width, CV_32S, cv::Scalar(left));
  truth.colRange(width / 2, width).setTo(right);
  return truth;
}

std::string Message(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(Mrf, TwoLabelsOneExpansionFromConstantIsOptimal) {
  std::mt19937 rng(7);
  MrfOptions options;
  options.lambda = 0.4;
  options.truncation_labels = 1;
  options.label_skip_margin.reset();
  for (int trial = 0; trial < 30; ++trial) {
    const CostVolume cost = RandomCost(3, 4, 2, &rng);
    MrfTerms terms;
    terms.weights = RandomWeights(3, 4, &rng);
    terms.initial_labels = cv::Mat::zeros(4, 3, CV_32S);
    const MrfResult result = SolveMrf(options, cost, terms);
    const double optimum = BruteForceOptimum(cost, terms.weights, options.lambda, 1);
    EXPECT_NEAR(result.summary.final_energy, optimum, kEnergyTolerance) << "trial " << trial;
  }
}

TEST(Mrf, ThreeLabelsMostlyOptimalAndWithinBound) {
  std::mt19937 rng(11);
  MrfOptions options;
  options.lambda = 0.3;
  options.truncation_labels = 4;
  options.relative_tolerance = 0.0;
  options.label_skip_margin.reset();
  constexpr int kTrials = 40;
  // c = max V / min non-zero V on one edge = min(2, τ) / 1 for 3 labels.
  constexpr double kBound = 2.0 * 2.0;
  int optimal = 0;
  for (int trial = 0; trial < kTrials; ++trial) {
    const CostVolume cost = RandomCost(3, 3, 3, &rng);
    MrfTerms terms;
    terms.weights = RandomWeights(3, 3, &rng);
    const MrfResult result = SolveMrf(options, cost, terms);
    const double optimum = BruteForceOptimum(cost, terms.weights, options.lambda, 4);
    ASSERT_GE(result.summary.final_energy, optimum - kEnergyTolerance);
    EXPECT_LE(result.summary.final_energy, kBound * optimum + kEnergyTolerance);
    if (result.summary.final_energy <= optimum + kEnergyTolerance) ++optimal;
  }
  EXPECT_GE(optimal, kMinShareOptimal * kTrials) << optimal << " of " << kTrials;
}

TEST(Mrf, EnergyMatchesIndependentSum) {
  std::mt19937 rng(3);
  const CostVolume cost = RandomCost(5, 4, 6, &rng);
  MrfTerms terms;
  terms.weights = RandomWeights(5, 4, &rng);
  cv::Mat labels(4, 5, CV_32S);
  cv::randu(labels, 0, 6);
  MrfOptions options;
  options.lambda = 0.25;
  options.truncation_labels = 2;
  const std::vector<int> l(labels.begin<int>(), labels.end<int>());
  EXPECT_NEAR(MrfEnergy(options, cost, terms, labels), BruteEnergy(cost, terms.weights, 0.25, 2, l),
              kEnergyTolerance);
}

TEST(Mrf, NeverAboveWinnerTakeAllAndMonotonePerSweep) {
  std::mt19937 rng(5);
  const CostVolume cost = RandomCost(40, 30, 16, &rng);
  MrfTerms terms;
  terms.weights = RandomWeights(40, 30, &rng);
  MrfOptions options;
  options.relative_tolerance = 0.0;
  options.max_sweeps = 6;
  const MrfResult result = SolveMrf(options, cost, terms);
  const double wta = MrfEnergy(options, cost, terms, WinnerTakeAll(cost));
  EXPECT_NEAR(result.summary.initial_energy, wta, kEnergyTolerance * wta);
  EXPECT_LT(result.summary.final_energy, wta);
  double previous = result.summary.initial_energy;
  ASSERT_EQ(static_cast<int>(result.summary.sweep_energies.size()), result.summary.sweeps);
  for (double e : result.summary.sweep_energies) {
    EXPECT_LE(e, previous + kEnergyTolerance);
    previous = e;
  }
  EXPECT_NEAR(result.summary.final_energy, MrfEnergy(options, cost, terms, result.labels),
              kEnergyTolerance * wta);
}

TEST(Mrf, RestoresNoisyStepEdge) {
  std::mt19937 rng(17);
  const cv::Mat truth = StepLabels(48, 32, 5, 20);
  const CostVolume cost = NoisyCost(truth, 32, 0.25, &rng);
  MrfOptions options;
  options.lambda = 0.3;
  const cv::Mat wta = WinnerTakeAll(cost);
  const MrfResult result = SolveMrf(options, cost, MrfTerms());
  const double wta_share =
      1.0 - cv::countNonZero(wta != truth) / static_cast<double>(truth.total());
  const double share =
      1.0 - cv::countNonZero(result.labels != truth) / static_cast<double>(truth.total());
  EXPECT_LT(wta_share, 0.9);
  EXPECT_GE(share, kMinShareRestored);
}

TEST(Mrf, EdgeWeightsKeepStepWhereOrientationChanges) {
  std::mt19937 rng(19);
  const cv::Mat truth = StepLabels(40, 24, 4, 12);
  const CostVolume cost = NoisyCost(truth, 16, 0.2, &rng);
  // Orientation 0 on the left, π/2 on the right: O = (1, 0) and (−1, 0).
  cv::Mat re(24, 40, CV_32F, cv::Scalar(1.0f));
  re.colRange(20, 40).setTo(-1.0f);
  const cv::Mat im = cv::Mat::zeros(24, 40, CV_32F);
  MrfTerms terms;
  terms.weights = OrientationEdgeWeights(re, im, 0.35);
  EXPECT_FLOAT_EQ(terms.weights.right.at<float>(3, 5), 1.0f);
  EXPECT_NEAR(terms.weights.right.at<float>(3, 19), std::exp(-4.0 / (2 * 0.35 * 0.35)), 1e-9);
  MrfOptions options;
  options.lambda = 0.3;
  const MrfResult result = SolveMrf(options, cost, terms);
  EXPECT_EQ(cv::countNonZero(result.labels.colRange(19, 21) != truth.colRange(19, 21)), 0);
}

TEST(Mrf, BandRestrictionRespected) {
  std::mt19937 rng(23);
  const CostVolume cost = RandomCost(30, 20, 24, &rng);
  MrfTerms terms;
  terms.band.lo.create(20, 30, CV_16S);
  terms.band.hi.create(20, 30, CV_16S);
  std::uniform_int_distribution<int> centre(3, 20);
  for (int y = 0; y < 20; ++y) {
    for (int x = 0; x < 30; ++x) {
      const int c = centre(rng);
      terms.band.lo.at<int16_t>(y, x) = static_cast<int16_t>(c - 3);
      terms.band.hi.at<int16_t>(y, x) = static_cast<int16_t>(c + 3);
    }
  }
  const MrfResult result = SolveMrf(MrfOptions(), cost, terms);
  for (int y = 0; y < 20; ++y) {
    for (int x = 0; x < 30; ++x) {
      const int k = result.labels.at<int>(y, x);
      EXPECT_GE(k, terms.band.lo.at<int16_t>(y, x));
      EXPECT_LE(k, terms.band.hi.at<int16_t>(y, x));
    }
  }
  EXPECT_LE(result.summary.final_energy, result.summary.initial_energy);
}

TEST(Mrf, InvalidPixelsUntouched) {
  std::mt19937 rng(29);
  const cv::Mat truth = StepLabels(30, 20, 2, 9);
  const CostVolume cost = NoisyCost(truth, 12, 0.3, &rng);
  MrfTerms terms;
  terms.valid_mask = cv::Mat::ones(20, 30, CV_8U);
  terms.valid_mask(cv::Rect(5, 5, 8, 6)).setTo(0);
  terms.initial_labels = WinnerTakeAll(cost);
  terms.initial_labels(cv::Rect(5, 5, 8, 6)).setTo(kInvalidLabel);
  terms.initial_labels.at<int>(7, 7) = 77;  // outside the label range, must pass through
  MrfOptions options;
  options.lambda = 0.3;
  const MrfResult result = SolveMrf(options, cost, terms);
  const cv::Mat hole = result.labels(cv::Rect(5, 5, 8, 6));
  EXPECT_EQ(hole.at<int>(2, 2), 77);
  EXPECT_EQ(cv::countNonZero(hole == kInvalidLabel), 8 * 6 - 1);
  // Without initial labels, winner-take-all marks the hole invalid.
  const cv::Mat wta = WinnerTakeAll(cost, terms.valid_mask);
  EXPECT_EQ(cv::countNonZero(wta(cv::Rect(5, 5, 8, 6)) == kInvalidLabel), 8 * 6);
}

TEST(Mrf, LabelSkipWithWideMarginEqualsExact) {
  std::mt19937 rng(31);
  const cv::Mat truth = StepLabels(32, 24, 3, 11);
  const CostVolume cost = NoisyCost(truth, 16, 0.2, &rng);
  MrfOptions exact;
  exact.lambda = 0.2;
  exact.label_skip_margin.reset();
  MrfOptions skip = exact;
  skip.label_skip_margin = 10.0;  // wider than any cost difference
  const MrfResult a = SolveMrf(exact, cost, MrfTerms());
  const MrfResult b = SolveMrf(skip, cost, MrfTerms());
  EXPECT_EQ(cv::countNonZero(a.labels != b.labels), 0);
  skip.label_skip_margin = 0.3;
  const MrfResult c = SolveMrf(skip, cost, MrfTerms());
  EXPECT_LE(c.summary.final_energy, c.summary.initial_energy);
  EXPECT_LE(c.summary.moves_solved, a.summary.moves_solved);
}

TEST(Mrf, OptionsValidationNamesFieldValueAndRule) {
  MrfOptions o;
  o.lambda = -1.0;
  EXPECT_NE(Message([&] { o.Validate(); }).find("MrfOptions.lambda: -1"), std::string::npos);
  o = MrfOptions();
  o.truncation_labels = 0;
  EXPECT_NE(Message([&] { o.Validate(); }).find("MrfOptions.truncation_labels: 0 must be >= 1"),
            std::string::npos);
  o = MrfOptions();
  o.max_sweeps = 0;
  EXPECT_NE(Message([&] { o.Validate(); }).find("MrfOptions.max_sweeps: 0 must be >= 1"),
            std::string::npos);
  o = MrfOptions();
  o.relative_tolerance = 1.0;
  EXPECT_NE(Message([&] { o.Validate(); }).find("MrfOptions.relative_tolerance: 1"),
            std::string::npos);
  o = MrfOptions();
  o.label_skip_margin = 0.0;
  EXPECT_NE(Message([&] { o.Validate(); }).find("MrfOptions.label_skip_margin: 0"),
            std::string::npos);
  EXPECT_NO_THROW(MrfOptions().Validate());
}

TEST(Mrf, MismatchedInputsAreRejected) {
  const CostVolume cost(8, 6, 4);
  MrfTerms terms;
  terms.valid_mask = cv::Mat::ones(5, 8, CV_8U);
  EXPECT_NE(Message([&] { SolveMrf(MrfOptions(), cost, terms); }).find("valid_mask: size 8x5"),
            std::string::npos);
  terms = MrfTerms();
  terms.weights.right = cv::Mat::ones(6, 8, CV_64F);
  EXPECT_NE(Message([&] { SolveMrf(MrfOptions(), cost, terms); }).find("weights.right: type"),
            std::string::npos);
  terms = MrfTerms();
  terms.initial_labels = cv::Mat(6, 8, CV_32S, cv::Scalar(4));
  EXPECT_NE(Message([&] {
              SolveMrf(MrfOptions(), cost, terms);
            }).find("initial_labels: label 4 at pixel (0, 0) is outside [0, 4)"),
            std::string::npos);
  terms = MrfTerms();
  terms.band.lo = cv::Mat(6, 8, CV_32S, cv::Scalar(2));
  terms.band.hi = cv::Mat(6, 8, CV_32S, cv::Scalar(1));
  EXPECT_NE(Message([&] {
              SolveMrf(MrfOptions(), cost, terms);
            }).find("band: empty label range at pixel (0, 0)"),
            std::string::npos);
  EXPECT_NE(Message([&] {
              OrientationEdgeWeights(cv::Mat::zeros(2, 2, CV_32F), cv::Mat::zeros(2, 2, CV_32F),
                                     0.0);
            }).find("sigma_w: 0"),
            std::string::npos);
}

}  // namespace
}  // namespace hair4d
