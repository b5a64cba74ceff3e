// Biharmonic RBF (method.md §7): interpolation, affine maps, the Jacobian, smoothing, bad input and
// the coefficient file.
#include "rbf/rbf.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <fstream>
#include <random>

#include "muscle/deformer.h"
#include "test_faces.h"
#include "util/csv.h"
#include "util/error.h"

namespace facecap {
namespace {

constexpr double kInterpolationTol = 1e-9;
constexpr double kAffineTol = 1e-8;
constexpr double kFdStep = 1e-6;
constexpr double kFdTol = 1e-6;

Eigen::Matrix3Xd RandomPoints(int n, unsigned seed, double scale = 100.0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-scale, scale);
  Eigen::Matrix3Xd p(3, n);
  for (int i = 0; i < n; ++i) p.col(i) = Eigen::Vector3d(u(rng), u(rng), u(rng));
  return p;
}

TEST(Rbf, InterpolatesItsCentres) {
  for (int n : {4, 13, 60}) {
    const Eigen::Matrix3Xd c = RandomPoints(n, 1), v = RandomPoints(n, 2);
    RbfFitSummary s;
    const RbfMap map = RbfMap::Fit(c, v, {}, &s);
    EXPECT_LT((map.Evaluate(c) - v).cwiseAbs().maxCoeff(), kInterpolationTol);
    EXPECT_LT(s.max_centre_residual, kInterpolationTol);
    EXPECT_GT(s.condition_estimate, 1.0);
    EXPECT_TRUE(std::isfinite(s.condition_estimate));
    EXPECT_NE(s.BriefReport().find("condition"), std::string::npos);
  }
}

TEST(Rbf, ReproducesAffineMapsExactly) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 5; ++trial) {
    Eigen::Matrix3d a;
    for (int i = 0; i < 9; ++i) a(i / 3, i % 3) = u(rng);
    const Eigen::Vector3d b(u(rng) * 10, u(rng) * 10, u(rng) * 10);
    const Eigen::Matrix3Xd c = RandomPoints(20, 10 + trial);
    const Eigen::Matrix3Xd v = (a * c).colwise() + b;
    const RbfMap map = RbfMap::Fit(c, v);
    const Eigen::Matrix3Xd test = RandomPoints(50, 99);
    const Eigen::Matrix3Xd expected = (a * test).colwise() + b;
    EXPECT_LT((map.Evaluate(test) - expected).cwiseAbs().maxCoeff(), kAffineTol);
    EXPECT_LT(map.weights().cwiseAbs().maxCoeff(), 1e-9) << "an affine map needs no radial part";
    EXPECT_TRUE(map.Jacobian(Eigen::Vector3d(1, 2, 3)).isApprox(a, 1e-9));
  }
}

TEST(Rbf, JacobianMatchesFiniteDifferences) {
  const RbfMap map = RbfMap::Fit(RandomPoints(13, 4), RandomPoints(13, 5));
  const Eigen::Matrix3Xd points = RandomPoints(20, 6, 80.0);
  for (Eigen::Index j = 0; j < points.cols(); ++j) {
    const Eigen::Vector3d x = points.col(j);
    const Eigen::MatrixXd jac = map.Jacobian(x);
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d hi = x, lo = x;
      hi[k] += kFdStep;
      lo[k] -= kFdStep;
      const Eigen::VectorXd fd = (map.Evaluate(hi) - map.Evaluate(lo)) / (2 * kFdStep);
      EXPECT_LT((fd - jac.col(k)).norm(), kFdTol * std::max(1.0, fd.norm()));
    }
  }
}

TEST(Rbf, SmoothingLowersRoughnessOnNoisyData) {
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 3.0);
  const Eigen::Matrix3Xd c = RandomPoints(40, 8);
  Eigen::Matrix3Xd v = 0.5 * c;
  for (Eigen::Index j = 0; j < v.cols(); ++j) v.col(j) += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
  const RbfMap exact = RbfMap::Fit(c, v);
  RbfOptions smooth;
  smooth.lambda = 50.0;
  RbfFitSummary s;
  const RbfMap smoothed = RbfMap::Fit(c, v, smooth, &s);
  EXPECT_LT(smoothed.Roughness(), 0.5 * exact.Roughness());
  EXPECT_GT(s.max_centre_residual, 0.1) << "λ > 0 no longer interpolates";
  // The +λI form of a positive definite kernel does the opposite for φ = r (why rbf.cpp uses −λ).
  RbfOptions wrong_sign;
  wrong_sign.lambda = -50.0;
  EXPECT_THROW(RbfMap::Fit(c, v, wrong_sign), InputError) << "λ must be >= 0";
  // And it moves toward the noise-free map.
  const Eigen::Matrix3Xd test = RandomPoints(100, 9, 60.0);
  const double err_exact = (exact.Evaluate(test) - 0.5 * test).norm();
  const double err_smooth = (smoothed.Evaluate(test) - 0.5 * test).norm();
  EXPECT_LT(err_smooth, err_exact);
}

TEST(Rbf, RefusesBadInputWithClearMessages) {
  auto message = [](const Eigen::Matrix3Xd& c, const Eigen::MatrixXd& v, RbfOptions o = {}) {
    try {
      RbfMap::Fit(c, v, o);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const Eigen::Matrix3Xd c = RandomPoints(6, 1), v = RandomPoints(6, 2);
  EXPECT_NE(message(c.leftCols(3), v.leftCols(3)).find("at least 4"), std::string::npos);
  EXPECT_NE(message(c, v.leftCols(5)).find("5 values"), std::string::npos);
  Eigen::Matrix3Xd coincident = c;
  coincident.col(4) = coincident.col(1);
  EXPECT_NE(message(coincident, v).find("coincide"), std::string::npos);
  Eigen::Matrix3Xd planar = c;
  planar.row(2).setConstant(5.0);
  EXPECT_NE(message(planar, v).find("coplanar"), std::string::npos);
  Eigen::Matrix3Xd nan = c;
  nan(0, 2) = std::nan("");
  EXPECT_NE(message(nan, v).find("NaN"), std::string::npos);
  Eigen::MatrixXd inf = v;
  inf(1, 3) = INFINITY;
  EXPECT_NE(message(c, inf).find("NaN or Inf"), std::string::npos);
  RbfOptions negative;
  negative.lambda = -1.0;
  EXPECT_NE(message(c, v, negative).find("lambda"), std::string::npos);
}

TEST(Rbf, CoefficientFileRoundTripAndMalformedFiles) {
  RbfFile file;
  file.map = RbfMap::Fit(RandomPoints(13, 1), RandomPoints(13, 2));
  file.face = "default";
  for (int i = 0; i < 13; ++i) file.marker_names.push_back("m" + std::to_string(i));
  const auto dir = TestTempDir();
  SaveRbf(file, dir / "coef.json");
  const RbfFile back = LoadRbf(dir / "coef.json");
  EXPECT_EQ(back.face, "default");
  EXPECT_EQ(back.marker_names, file.marker_names);
  const Eigen::Matrix3Xd test = RandomPoints(10, 3);
  EXPECT_LT((back.map.Evaluate(test) - file.map.Evaluate(test)).cwiseAbs().maxCoeff(), 1e-12);
  const std::string good = FormatRbf(file);
  auto fails_with = [&](std::string text, const std::string& expected) {
    try {
      ParseRbf(text, "bad.json");
      return false;
    } catch (const InputError& e) {
      return std::string(e.what()).find(expected) != std::string::npos;
    }
  };
  EXPECT_TRUE(fails_with("{", "invalid JSON"));
  EXPECT_TRUE(fails_with(R"({"format": "facecap.template", "version": 1})", "not a facecap.rbf"));
  std::string newer = good;
  newer.replace(newer.find("\"version\": 1"), 12, "\"version\": 9");
  EXPECT_TRUE(fails_with(newer, "version 9"));
  std::string short_weights = good;
  short_weights.replace(short_weights.find("\"weights\": ["), 12, "\"weights\": [[1,2,3],");
  EXPECT_TRUE(fails_with(short_weights, "weight rows"));
}

}  // namespace
}  // namespace facecap
