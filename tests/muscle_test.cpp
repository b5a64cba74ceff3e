// Tests of the muscle models of method.md §1–2 (muscle/muscle.h): every equation against values
// computed by hand, the radial factors' continuity, the analytic d δ / d p against finite
// differences, InZone, mirroring and parameter validation.
#include "muscle/muscle.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "util/error.h"

namespace facecap {
namespace {

constexpr double kTol = 1e-12;           // hand values: only rounding separates them
constexpr double kEdgeTol = 1e-12;       // |δ| at a zone edge, where the factor is cos(π/2) ≈ 6e-17
constexpr double kFdStep = 1e-6;         // central finite-difference step
constexpr double kFdTol = 1e-6;          // relative agreement of analytic and numeric derivatives
constexpr double kContinuityEps = 1e-9;  // half-width of the gap straddling Rs, Rf, s and 1
constexpr double kPi = std::numbers::pi;
const double kSqrt2 = std::sqrt(2.0);
const double kSqrt3 = std::sqrt(3.0);

double Deg(double degrees) { return degrees * kPi / 180.0; }

void ExpectVecNear(const Eigen::Vector3d& actual, const Eigen::Vector3d& expected, double tol) {
  EXPECT_LE((actual - expected).norm(), tol)
      << "actual   " << actual.transpose() << "\nexpected " << expected.transpose();
}

// Linear muscle along +z from the model origin: o = 0, i = (0, 0, 2), ω = 60° (cos ω = 1/2),
// Rs = 1, Rf = 3. Every hand value below uses these numbers.
Muscle AxisMuscle(MuscleProfile profile) {
  Muscle m;
  m.name = profile == MuscleProfile::kPaper ? "paper_z" : "waters_z";
  m.type = MuscleType::kLinear;
  m.profile = profile;
  m.origin = Eigen::Vector3d::Zero();
  m.insertion = Eigen::Vector3d(0.0, 0.0, 2.0);
  m.zone_rad = Deg(60.0);
  m.rs = 1.0;
  m.rf = 3.0;
  m.min = 0.0;
  m.max = 1.0;
  return m;
}

// Ellipsoid at c = (1, 2, 3), semi-axes (2, 1, 4) along the model axes, s = 1/2.
Muscle BoxEllipsoid() {
  Muscle m;
  m.name = "ellipsoid";
  m.type = MuscleType::kEllipsoid;
  m.centre = Eigen::Vector3d(1.0, 2.0, 3.0);
  m.semi_axes = Eigen::Vector3d(2.0, 1.0, 4.0);
  m.falloff_start = 0.5;
  return m;
}

// A point at distance d from the origin, at angle α from +z in the xz-plane.
Eigen::Vector3d AtAngle(double d, double alpha_rad) {
  return d * Eigen::Vector3d(std::sin(alpha_rad), 0.0, std::cos(alpha_rad));
}

// ---------------------------------------------------------------------------------------------
// §1 linear muscle, paper profile: A = (cos α − cos ω)/(1 − cos ω), R cosine ramps, δ = −A R q/|q|.

TEST(PaperLinearMuscle, OnAxisInsideRs) {
  // p = (0, 0, 0.5): D = 0.5 < Rs, cos α = 1 → A = 1; R = cos(π/2 · (1 − 0.5)) = cos(π/4) = √2/2.
  const Muscle m = AxisMuscle(MuscleProfile::kPaper);
  ExpectVecNear(UnitDisplacement(m, Eigen::Vector3d(0, 0, 0.5)), Eigen::Vector3d(0, 0, -kSqrt2 / 2), kTol);
}

TEST(PaperLinearMuscle, OnAxisBetweenRsAndRf) {
  // D = 7/3: R = cos(π/2 · (4/3)/2) = cos(π/3) = 1/2, A = 1 → δ = (0, 0, −1/2).
  const Muscle m = AxisMuscle(MuscleProfile::kPaper);
  ExpectVecNear(UnitDisplacement(m, Eigen::Vector3d(0, 0, 7.0 / 3.0)), Eigen::Vector3d(0, 0, -0.5), kTol);
  // D = Rs = 1: R = cos(0) = 1 → δ = (0, 0, −1): k is the displacement on the axis at full R.
  ExpectVecNear(UnitDisplacement(m, Eigen::Vector3d(0, 0, 1.0)), Eigen::Vector3d(0, 0, -1.0), kTol);
}

TEST(PaperLinearMuscle, OffAxisInsideZone) {
  // α = 45°, D = 1: A = (√2/2 − 1/2)/(1/2) = √2 − 1, R = 1, q/|q| = (√2/2, 0, √2/2)
  // → δ = −(√2 − 1)(√2/2)(1, 0, 1) = −(1 − √2/2)(1, 0, 1).
  const Muscle m = AxisMuscle(MuscleProfile::kPaper);
  const double c = 1.0 - kSqrt2 / 2.0;
  ExpectVecNear(UnitDisplacement(m, AtAngle(1.0, Deg(45.0))), Eigen::Vector3d(-c, 0, -c), kTol);
  // α = 30°, D = 2: A = (√3/2 − 1/2)/(1/2) = √3 − 1, R = cos(π/4) = √2/2, n = (1/2, 0, √3/2).
  const double s = (kSqrt3 - 1.0) * kSqrt2 / 2.0;
  ExpectVecNear(UnitDisplacement(m, AtAngle(2.0, Deg(30.0))), -s * Eigen::Vector3d(0.5, 0, kSqrt3 / 2.0), kTol);
}

TEST(PaperLinearMuscle, ZeroAtZoneEdgeAndOutside) {
  const Muscle m = AxisMuscle(MuscleProfile::kPaper);
  // α = ω: A = 0.
  EXPECT_LE(UnitDisplacement(m, AtAngle(2.0, Deg(60.0))).norm(), kEdgeTol);
  // Just outside the angular zone, and behind the origin: exactly zero.
  EXPECT_EQ(UnitDisplacement(m, AtAngle(2.0, Deg(60.5))), Eigen::Vector3d::Zero());
  EXPECT_EQ(UnitDisplacement(m, Eigen::Vector3d(0, 0, -1.0)), Eigen::Vector3d::Zero());
  // D = Rf: R = cos(π/2) ≈ 0; beyond Rf: exactly zero.
  EXPECT_LE(UnitDisplacement(m, Eigen::Vector3d(0, 0, 3.0)).norm(), kEdgeTol);
  EXPECT_EQ(UnitDisplacement(m, Eigen::Vector3d(0, 0, 3.0001)), Eigen::Vector3d::Zero());
  EXPECT_EQ(UnitDisplacement(m, AtAngle(10.0, Deg(10.0))), Eigen::Vector3d::Zero());
}

TEST(PaperLinearMuscle, ZeroAtOriginWithoutNaN) {
  const Muscle m = AxisMuscle(MuscleProfile::kPaper);
  Eigen::Matrix3d jac;
  const Eigen::Vector3d d = UnitDisplacement(m, m.origin, &jac);
  EXPECT_EQ(d, Eigen::Vector3d::Zero());
  EXPECT_TRUE(jac.allFinite());
  EXPECT_EQ(jac, Eigen::Matrix3d::Zero());
  EXPECT_FALSE(InZone(m, m.origin));
}

TEST(PaperLinearMuscle, ScalesWithContractionTowardOrigin) {
  // δ(p; k) = k · UnitDisplacement(p) points toward the origin for k > 0: (δ · q) < 0.
  const Muscle m = AxisMuscle(MuscleProfile::kPaper);
  const Eigen::Vector3d p = AtAngle(1.5, Deg(20.0));
  EXPECT_LT(UnitDisplacement(m, p).dot(p - m.origin), 0.0);
}

// ---------------------------------------------------------------------------------------------
// §1 linear muscle, waters profile: A_w = 1 − cos α / cos ω, R_w = 1 below Rs, δ = A_w R_w q.

TEST(WatersLinearMuscle, OnAxisInsideRs) {
  // p = (0, 0, 0.5): A_w = 1 − 1/(1/2) = −1, R_w = 1 → δ = −q = (0, 0, −0.5).
  const Muscle m = AxisMuscle(MuscleProfile::kWaters);
  ExpectVecNear(UnitDisplacement(m, Eigen::Vector3d(0, 0, 0.5)), Eigen::Vector3d(0, 0, -0.5), kTol);
}

TEST(WatersLinearMuscle, OnAxisBetweenRsAndRf) {
  // D = 7/3: A_w = −1, R_w = cos(π/3) = 1/2 → δ = −(1/2)(0, 0, 7/3) = (0, 0, −7/6).
  const Muscle m = AxisMuscle(MuscleProfile::kWaters);
  ExpectVecNear(UnitDisplacement(m, Eigen::Vector3d(0, 0, 7.0 / 3.0)), Eigen::Vector3d(0, 0, -7.0 / 6.0), kTol);
}

TEST(WatersLinearMuscle, OffAxisInsideZone) {
  // α = 30°, D = 2: A_w = 1 − (√3/2)/(1/2) = 1 − √3, R_w = cos(π/4) = √2/2, q = (1, 0, √3).
  const Muscle m = AxisMuscle(MuscleProfile::kWaters);
  ExpectVecNear(UnitDisplacement(m, AtAngle(2.0, Deg(30.0))),
                (1.0 - kSqrt3) * (kSqrt2 / 2.0) * Eigen::Vector3d(1.0, 0, kSqrt3), kTol);
  // α = 45°, D = 1 (= Rs, R_w = 1): A_w = 1 − √2, q = (√2/2, 0, √2/2).
  const double c = (1.0 - kSqrt2) * kSqrt2 / 2.0;
  ExpectVecNear(UnitDisplacement(m, AtAngle(1.0, Deg(45.0))), Eigen::Vector3d(c, 0, c), kTol);
}

TEST(WatersLinearMuscle, ZeroAtZoneEdgeAndOutside) {
  const Muscle m = AxisMuscle(MuscleProfile::kWaters);
  EXPECT_LE(UnitDisplacement(m, AtAngle(2.0, Deg(60.0))).norm(), kEdgeTol);  // A_w = 0
  EXPECT_EQ(UnitDisplacement(m, AtAngle(2.0, Deg(60.5))), Eigen::Vector3d::Zero());
  EXPECT_LE(UnitDisplacement(m, Eigen::Vector3d(0, 0, 3.0)).norm(), kEdgeTol);  // R_w(Rf) ≈ 0
  EXPECT_EQ(UnitDisplacement(m, Eigen::Vector3d(0, 0, 3.0001)), Eigen::Vector3d::Zero());
  EXPECT_EQ(UnitDisplacement(m, Eigen::Vector3d(0, 0, -0.5)), Eigen::Vector3d::Zero());
}

TEST(WatersLinearMuscle, ZeroAtOriginWithoutNaN) {
  const Muscle m = AxisMuscle(MuscleProfile::kWaters);
  Eigen::Matrix3d jac;
  EXPECT_EQ(UnitDisplacement(m, m.origin, &jac), Eigen::Vector3d::Zero());
  EXPECT_TRUE(jac.allFinite());
  EXPECT_FALSE(InZone(m, m.origin));
}

TEST(WatersLinearMuscle, PullsTowardOriginForPositiveContraction) {
  const Muscle m = AxisMuscle(MuscleProfile::kWaters);
  const Eigen::Vector3d p = AtAngle(2.5, Deg(15.0));
  EXPECT_LT(UnitDisplacement(m, p).dot(p - m.origin), 0.0);
}

// ---------------------------------------------------------------------------------------------
// §2 ellipsoid muscle: ρ = |(d_u/lx, d_v/ly, d_w/lz)|, R(ρ) cosine ramps, δ = R (c − p)/|c − p|.

TEST(EllipsoidMuscle, InsideFalloffStart) {
  // d = (0.5, 0, 0): ρ = 0.5/2 = 1/4 < s; R = cos(π/2 · (1 − 1/2)) = √2/2; direction −x.
  const Muscle m = BoxEllipsoid();
  ExpectVecNear(UnitDisplacement(m, m.centre + Eigen::Vector3d(0.5, 0, 0)), Eigen::Vector3d(-kSqrt2 / 2.0, 0, 0), kTol);
}

TEST(EllipsoidMuscle, BeyondFalloffStart) {
  const Muscle m = BoxEllipsoid();
  // d = (0, 0, 3): ρ = 3/4; R = cos(π/2 · (1/4)/(1/2)) = √2/2; direction −z.
  ExpectVecNear(UnitDisplacement(m, m.centre + Eigen::Vector3d(0, 0, 3.0)), Eigen::Vector3d(0, 0, -kSqrt2 / 2.0), kTol);
  // d = (0, 2/3, 0): ρ = 2/3; R = cos(π/2 · (1/6)/(1/2)) = cos(π/6) = √3/2; direction −y.
  ExpectVecNear(UnitDisplacement(m, m.centre + Eigen::Vector3d(0, 2.0 / 3.0, 0)), Eigen::Vector3d(0, -kSqrt3 / 2.0, 0),
                kTol);
  // d = (1, 0, 0): ρ = s → R = 1.
  ExpectVecNear(UnitDisplacement(m, m.centre + Eigen::Vector3d(1.0, 0, 0)), Eigen::Vector3d(-1.0, 0, 0), kTol);
  // d = (1, 1/2, 0): scaled (1/2, 1/2, 0), ρ = √2/2; R = cos(π (ρ − 1/2)); direction −(2, 1, 0)/√5.
  const double rho = kSqrt2 / 2.0;
  ExpectVecNear(UnitDisplacement(m, m.centre + Eigen::Vector3d(1.0, 0.5, 0)),
                -std::cos(kPi * (rho - 0.5)) * Eigen::Vector3d(2.0, 1.0, 0) / std::sqrt(5.0), kTol);
}

TEST(EllipsoidMuscle, ZeroAtSurfaceAndOutside) {
  const Muscle m = BoxEllipsoid();
  const Eigen::Vector3d on_surface = m.centre + Eigen::Vector3d(0, 1.0, 0);  // ρ = 1
  EXPECT_LE(UnitDisplacement(m, on_surface).norm(), kEdgeTol);
  EXPECT_TRUE(InZone(m, on_surface));
  const Eigen::Vector3d outside = m.centre + Eigen::Vector3d(0, 1.0001, 0);
  EXPECT_EQ(UnitDisplacement(m, outside), Eigen::Vector3d::Zero());
  EXPECT_FALSE(InZone(m, outside));
  // Within the largest semi-axis but outside the ellipsoid (ρ = 1.5 along y).
  EXPECT_EQ(UnitDisplacement(m, m.centre + Eigen::Vector3d(0, 1.5, 0)), Eigen::Vector3d::Zero());
}

TEST(EllipsoidMuscle, ZeroAtCentreWithoutNaN) {
  const Muscle m = BoxEllipsoid();
  Eigen::Matrix3d jac;
  EXPECT_EQ(UnitDisplacement(m, m.centre, &jac), Eigen::Vector3d::Zero());
  EXPECT_TRUE(jac.allFinite());
  EXPECT_FALSE(InZone(m, m.centre));
}

TEST(EllipsoidMuscle, RotatedAxes) {
  // Rows u = (cos 30°, sin 30°, 0), v = (−sin 30°, cos 30°, 0), w = z; semi-axes (2, 1, 4).
  Muscle m = BoxEllipsoid();
  const Eigen::Vector3d u(std::cos(Deg(30)), std::sin(Deg(30)), 0.0);
  const Eigen::Vector3d v(-std::sin(Deg(30)), std::cos(Deg(30)), 0.0);
  m.axes.row(0) = u.transpose();
  m.axes.row(1) = v.transpose();
  m.axes.row(2) = Eigen::Vector3d::UnitZ().transpose();
  // 1 along u: local (1, 0, 0), ρ = 1/2 = s → R = 1, δ = −u.
  ExpectVecNear(UnitDisplacement(m, m.centre + u), -u, kTol);
  // 0.75 along v: local (0, 0.75, 0), ρ = 3/4 → R = √2/2, δ = −(√2/2) v.
  ExpectVecNear(UnitDisplacement(m, m.centre + 0.75 * v), -(kSqrt2 / 2.0) * v, kTol);
  // 0.75 along u: ρ = 3/8 → R = cos(π/2 · (1 − 3/4)) = cos(π/8).
  ExpectVecNear(UnitDisplacement(m, m.centre + 0.75 * u), -std::cos(kPi / 8.0) * u, kTol);
  // 1.5 along v is outside (ρ = 1.5) although 1.5 along the model's x would be inside (ρ < 1).
  EXPECT_EQ(UnitDisplacement(m, m.centre + 1.5 * v), Eigen::Vector3d::Zero());
  EXPECT_TRUE(InZone(m, m.centre + 1.5 * u));
}

TEST(EllipsoidMuscle, PullsTowardCentre) {
  const Muscle m = BoxEllipsoid();
  const Eigen::Vector3d p = m.centre + Eigen::Vector3d(0.3, -0.2, 1.1);
  const Eigen::Vector3d d = UnitDisplacement(m, p);
  EXPECT_NEAR(d.normalized().dot((m.centre - p).normalized()), 1.0, kTol);
}

// ---------------------------------------------------------------------------------------------
// Radial factors.

TEST(RadialFactor, PaperHandValuesAndContinuity) {
  constexpr double rs = 1.0, rf = 3.0;
  EXPECT_NEAR(PaperRadialFactor(0.0, rs, rf), 0.0, kTol);         // cos(π/2)
  EXPECT_NEAR(PaperRadialFactor(0.5, rs, rf), kSqrt2 / 2, kTol);  // cos(π/4)
  EXPECT_NEAR(PaperRadialFactor(rs, rs, rf), 1.0, kTol);
  EXPECT_NEAR(PaperRadialFactor(2.0, rs, rf), kSqrt2 / 2, kTol);
  EXPECT_NEAR(PaperRadialFactor(rf, rs, rf), 0.0, kTol);
  EXPECT_EQ(PaperRadialFactor(rf + 1e-9, rs, rf), 0.0);
  // Continuity: values straddling Rs and Rf agree to the gap's order.
  EXPECT_NEAR(PaperRadialFactor(rs - kContinuityEps, rs, rf), PaperRadialFactor(rs + kContinuityEps, rs, rf),
              10 * kContinuityEps);
  EXPECT_NEAR(PaperRadialFactor(rf - kContinuityEps, rs, rf), PaperRadialFactor(rf + kContinuityEps, rs, rf),
              10 * kContinuityEps);
}

TEST(RadialFactor, WatersHandValuesAndContinuity) {
  constexpr double rs = 1.0, rf = 3.0;
  EXPECT_EQ(WatersRadialFactor(0.0, rs, rf), 1.0);
  EXPECT_EQ(WatersRadialFactor(0.5, rs, rf), 1.0);
  EXPECT_NEAR(WatersRadialFactor(rs, rs, rf), 1.0, kTol);
  EXPECT_NEAR(WatersRadialFactor(7.0 / 3.0, rs, rf), 0.5, kTol);
  EXPECT_NEAR(WatersRadialFactor(rf, rs, rf), 0.0, kTol);
  EXPECT_EQ(WatersRadialFactor(rf + 1e-9, rs, rf), 0.0);
  EXPECT_NEAR(WatersRadialFactor(rs - kContinuityEps, rs, rf), WatersRadialFactor(rs + kContinuityEps, rs, rf),
              10 * kContinuityEps);
  EXPECT_NEAR(WatersRadialFactor(rf - kContinuityEps, rs, rf), WatersRadialFactor(rf + kContinuityEps, rs, rf),
              10 * kContinuityEps);
}

TEST(RadialFactor, EllipsoidHandValuesAndContinuity) {
  constexpr double s = 0.5;
  EXPECT_NEAR(EllipsoidRadialFactor(0.0, s), 0.0, kTol);
  EXPECT_NEAR(EllipsoidRadialFactor(0.25, s), kSqrt2 / 2, kTol);
  EXPECT_NEAR(EllipsoidRadialFactor(s, s), 1.0, kTol);
  EXPECT_NEAR(EllipsoidRadialFactor(2.0 / 3.0, s), kSqrt3 / 2, kTol);
  EXPECT_NEAR(EllipsoidRadialFactor(1.0, s), 0.0, kTol);
  EXPECT_EQ(EllipsoidRadialFactor(1.0 + 1e-9, s), 0.0);
  EXPECT_NEAR(EllipsoidRadialFactor(s - kContinuityEps, s), EllipsoidRadialFactor(s + kContinuityEps, s),
              10 * kContinuityEps);
  EXPECT_NEAR(EllipsoidRadialFactor(1.0 - kContinuityEps, s), EllipsoidRadialFactor(1.0 + kContinuityEps, s),
              10 * kContinuityEps);
}

TEST(RadialFactor, StaysInUnitInterval) {
  for (int i = 0; i <= 1000; ++i) {
    const double t = 4.0 * i / 1000.0;
    for (double r :
         {PaperRadialFactor(t, 1.0, 3.0), WatersRadialFactor(t, 1.0, 3.0), EllipsoidRadialFactor(t / 3.0, 0.5)}) {
      EXPECT_GE(r, -kTol) << "at " << t;
      EXPECT_LE(r, 1.0 + kTol) << "at " << t;
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Derivatives, InZone and mirroring over random muscles and points (fixed seeds).

enum class Variant { kPaper, kWaters, kEllipsoid, kRotatedEllipsoid };

std::string VariantName(const testing::TestParamInfo<Variant>& info) {
  switch (info.param) {
    case Variant::kPaper:
      return "LinearPaper";
    case Variant::kWaters:
      return "LinearWaters";
    case Variant::kEllipsoid:
      return "Ellipsoid";
    case Variant::kRotatedEllipsoid:
      return "RotatedEllipsoid";
  }
  return "Unknown";
}

Eigen::Vector3d RandomUnit(std::mt19937& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::Vector3d v;
  do {
    v = Eigen::Vector3d(g(rng), g(rng), g(rng));
  } while (v.norm() < 1e-3);
  return v.normalized();
}

Muscle RandomMuscle(Variant variant, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Muscle m;
  m.name = "random";
  if (variant == Variant::kPaper || variant == Variant::kWaters) {
    m.type = MuscleType::kLinear;
    m.profile = variant == Variant::kPaper ? MuscleProfile::kPaper : MuscleProfile::kWaters;
    m.origin = Eigen::Vector3d(u(rng), u(rng), u(rng)) * 4.0 - Eigen::Vector3d::Constant(2.0);
    m.insertion = m.origin + (0.5 + 2.0 * u(rng)) * RandomUnit(rng);
    m.zone_rad = Deg(15.0 + 60.0 * u(rng));
    m.rs = 0.2 + 1.5 * u(rng);
    m.rf = m.rs + 0.5 + 3.0 * u(rng);
  } else {
    m.type = MuscleType::kEllipsoid;
    m.centre = Eigen::Vector3d(u(rng), u(rng), u(rng)) * 4.0 - Eigen::Vector3d::Constant(2.0);
    m.semi_axes = Eigen::Vector3d(0.5 + 2 * u(rng), 0.5 + 2 * u(rng), 0.5 + 2 * u(rng));
    m.falloff_start = 0.2 + 0.6 * u(rng);
    if (variant == Variant::kRotatedEllipsoid) {
      const Eigen::Matrix3d r = Eigen::AngleAxisd(2 * kPi * u(rng), RandomUnit(rng)).toRotationMatrix();
      m.axes = r.transpose();  // rows: the rotated basis u, v, w
    }
  }
  m.Validate();
  return m;
}

// A random point strictly inside the muscle's zone, away from the surfaces where δ is only C0
// (zone edge, Rf, ρ = 1) and from Rs / s, where the second derivative jumps.
Eigen::Vector3d RandomInteriorPoint(const Muscle& m, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  constexpr double kMargin = 0.05;
  if (m.type == MuscleType::kLinear) {
    const Eigen::Vector3d axis = (m.insertion - m.origin).normalized();
    Eigen::Vector3d side = axis.unitOrthogonal();
    for (;;) {
      const double d = m.rf * (kMargin + (1.0 - 2 * kMargin) * u(rng));
      if (std::abs(d - m.rs) < kMargin * m.rs) continue;
      const double alpha = m.zone_rad * (1.0 - kMargin) * u(rng);
      const double phi = 2 * kPi * u(rng);
      const Eigen::Vector3d perp = Eigen::AngleAxisd(phi, axis) * side;
      return m.origin + d * (std::cos(alpha) * axis + std::sin(alpha) * perp);
    }
  }
  for (;;) {
    const double rho = kMargin + (1.0 - 2 * kMargin) * u(rng);
    if (std::abs(rho - m.falloff_start) < kMargin * m.falloff_start) continue;
    const Eigen::Vector3d local = rho * RandomUnit(rng).cwiseProduct(m.semi_axes);
    return m.centre + m.axes.transpose() * local;
  }
}

class MuscleVariantTest : public testing::TestWithParam<Variant> {};

TEST_P(MuscleVariantTest, JacobianMatchesCentralDifferences) {
  std::mt19937 rng(20240611);
  int checked = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const Muscle m = RandomMuscle(GetParam(), rng);
    for (int i = 0; i < 25; ++i) {
      const Eigen::Vector3d p = RandomInteriorPoint(m, rng);
      ASSERT_TRUE(InZone(m, p));
      Eigen::Matrix3d jac;
      const Eigen::Vector3d d = UnitDisplacement(m, p, &jac);
      EXPECT_EQ(d, UnitDisplacement(m, p));  // the out-param does not change the value
      Eigen::Matrix3d numeric;
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3d h = kFdStep * Eigen::Vector3d::Unit(k);
        numeric.col(k) = (UnitDisplacement(m, p + h) - UnitDisplacement(m, p - h)) / (2 * kFdStep);
      }
      EXPECT_LE((jac - numeric).norm(), kFdTol * std::max(1.0, jac.norm()))
          << "at p = " << p.transpose() << "\nanalytic\n"
          << jac << "\nnumeric\n"
          << numeric;
      ++checked;
    }
  }
  EXPECT_EQ(checked, 500);
}

TEST_P(MuscleVariantTest, InZoneAgreesWithNonZeroDisplacement) {
  std::mt19937 rng(77);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int inside = 0, outside = 0;
  for (int trial = 0; trial < 10; ++trial) {
    const Muscle m = RandomMuscle(GetParam(), rng);
    const double box = 1.3 * m.InfluenceRadius();
    for (int i = 0; i < 2000; ++i) {
      const Eigen::Vector3d p = m.AnchorPoint() + box * Eigen::Vector3d(u(rng), u(rng), u(rng));
      const Eigen::Vector3d d = UnitDisplacement(m, p);
      if (InZone(m, p)) {
        EXPECT_GT(d.norm(), 0.0) << p.transpose();
        EXPECT_LE((p - m.AnchorPoint()).norm(), m.InfluenceRadius() * (1 + kTol));
        ++inside;
      } else {
        EXPECT_EQ(d, Eigen::Vector3d::Zero()) << p.transpose();
        ++outside;
      }
    }
  }
  // The sampling box covers both cases well.
  EXPECT_GT(inside, 500);
  EXPECT_GT(outside, 500);
}

TEST_P(MuscleVariantTest, MirroredMuscleMirrorsDisplacement) {
  // δ_mirrored(S p) = S δ(p), S = diag(−1, 1, 1); and the Jacobian J' = S J S.
  std::mt19937 rng(4242);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Eigen::Matrix3d s = Eigen::Vector3d(-1.0, 1.0, 1.0).asDiagonal();
  for (int trial = 0; trial < 10; ++trial) {
    Muscle m = RandomMuscle(GetParam(), rng);
    m.name = "zygo_L";
    m.mirror = "zygo_R";
    const Muscle mirrored = MirroredMuscle(m);
    EXPECT_EQ(mirrored.name, "zygo_R");
    EXPECT_EQ(mirrored.mirror, "zygo_L");
    EXPECT_NO_THROW(mirrored.Validate());
    for (int i = 0; i < 50; ++i) {
      const Eigen::Vector3d p =
          i % 2 ? RandomInteriorPoint(m, rng)
                : m.AnchorPoint() + 1.2 * m.InfluenceRadius() * Eigen::Vector3d(u(rng), u(rng), u(rng));
      Eigen::Matrix3d jac, jac_m;
      const Eigen::Vector3d d = UnitDisplacement(m, p, &jac);
      const Eigen::Vector3d d_m = UnitDisplacement(mirrored, s * p, &jac_m);
      ExpectVecNear(d_m, s * d, kTol);
      EXPECT_LE((jac_m - s * jac * s).norm(), 1e-9 * std::max(1.0, jac.norm()));
      EXPECT_EQ(InZone(mirrored, s * p), InZone(m, p));
    }
    // Mirroring twice gives the muscle back.
    const Muscle twice = MirroredMuscle(mirrored);
    EXPECT_EQ(twice.name, m.name);
    EXPECT_LE((twice.AnchorPoint() - m.AnchorPoint()).norm(), kTol);
    EXPECT_LE((twice.axes - m.axes).norm(), kTol);
  }
}

INSTANTIATE_TEST_SUITE_P(AllTypes, MuscleVariantTest,
                         testing::Values(Variant::kPaper, Variant::kWaters, Variant::kEllipsoid,
                                         Variant::kRotatedEllipsoid),
                         VariantName);

TEST(MirroredMuscle, WithoutTwinKeepsName) {
  Muscle m = BoxEllipsoid();
  m.name = "orbicularis_oris";
  const Muscle mirrored = MirroredMuscle(m);
  EXPECT_EQ(mirrored.name, "orbicularis_oris");
  EXPECT_TRUE(mirrored.mirror.empty());
  EXPECT_EQ(mirrored.centre, Eigen::Vector3d(-1.0, 2.0, 3.0));
}

// ---------------------------------------------------------------------------------------------
// Validate.

// The message of the InputError that Validate throws; "" if it does not throw.
std::string ValidateError(const Muscle& m) {
  try {
    m.Validate();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(MuscleValidate, AcceptsGoodMuscles) {
  EXPECT_NO_THROW(AxisMuscle(MuscleProfile::kPaper).Validate());
  EXPECT_NO_THROW(AxisMuscle(MuscleProfile::kWaters).Validate());
  EXPECT_NO_THROW(BoxEllipsoid().Validate());
}

TEST(MuscleValidate, RejectsEachBadParameterNamingTheMuscle) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  constexpr double kInf = std::numeric_limits<double>::infinity();
  struct Case {
    const char* what;
    Muscle muscle;
    const char* expected;  // a word the message must hold besides the muscle's name
  };
  std::vector<Case> cases;
  auto linear = [](auto edit) {
    Muscle m = AxisMuscle(MuscleProfile::kPaper);
    m.name = "bad_linear";
    edit(m);
    return m;
  };
  auto ellipsoid = [](auto edit) {
    Muscle m = BoxEllipsoid();
    m.name = "bad_ellipsoid";
    edit(m);
    return m;
  };
  cases.push_back({"coincident origin/insertion", linear([](Muscle& m) { m.insertion = m.origin; }), "coincide"});
  cases.push_back({"zone 90°", linear([](Muscle& m) { m.zone_rad = kPi / 2; }), "zone"});
  cases.push_back({"zone 120°", linear([](Muscle& m) { m.zone_rad = Deg(120); }), "zone"});
  cases.push_back({"zone 0", linear([](Muscle& m) { m.zone_rad = 0.0; }), "zone"});
  cases.push_back({"zone NaN", linear([](Muscle& m) { m.zone_rad = kNaN; }), "zone"});
  cases.push_back({"rs = rf", linear([](Muscle& m) { m.rs = m.rf; }), "rs"});
  cases.push_back({"rs > rf", linear([](Muscle& m) { m.rs = 4.0; }), "rs"});
  cases.push_back({"rs = 0", linear([](Muscle& m) { m.rs = 0.0; }), "rs"});
  cases.push_back({"rs NaN", linear([](Muscle& m) { m.rs = kNaN; }), "rs"});
  cases.push_back({"rf NaN", linear([](Muscle& m) { m.rf = kNaN; }), "rf"});
  cases.push_back({"rf infinite", linear([](Muscle& m) { m.rf = kInf; }), "rf"});
  cases.push_back({"origin NaN", linear([](Muscle& m) { m.origin.x() = kNaN; }), "origin"});
  cases.push_back({"insertion NaN", linear([](Muscle& m) { m.insertion.z() = kNaN; }), "insertion"});
  cases.push_back({"min > max", linear([](Muscle& m) {
                     m.min = 2.0;
                     m.max = 1.0;
                   }),
                   "min"});
  cases.push_back({"min NaN", linear([](Muscle& m) { m.min = kNaN; }), "min"});
  cases.push_back({"max NaN", ellipsoid([](Muscle& m) { m.max = kNaN; }), "max"});
  cases.push_back({"non-orthonormal axes (scaled)", ellipsoid([](Muscle& m) { m.axes(0, 0) = 2.0; }), "orthonormal"});
  cases.push_back({"non-orthonormal axes (skewed)",
                   ellipsoid([](Muscle& m) { m.axes.row(1) = Eigen::RowVector3d(1, 1, 0) / kSqrt2; }), "orthonormal"});
  cases.push_back({"axes NaN", ellipsoid([](Muscle& m) { m.axes(2, 2) = kNaN; }), "orthonormal"});
  cases.push_back({"falloff_start 0", ellipsoid([](Muscle& m) { m.falloff_start = 0.0; }), "falloff_start"});
  cases.push_back({"falloff_start 1", ellipsoid([](Muscle& m) { m.falloff_start = 1.0; }), "falloff_start"});
  cases.push_back({"falloff_start 1.5", ellipsoid([](Muscle& m) { m.falloff_start = 1.5; }), "falloff_start"});
  cases.push_back({"falloff_start -0.1", ellipsoid([](Muscle& m) { m.falloff_start = -0.1; }), "falloff_start"});
  cases.push_back({"falloff_start NaN", ellipsoid([](Muscle& m) { m.falloff_start = kNaN; }), "falloff_start"});
  cases.push_back({"semi-axis 0", ellipsoid([](Muscle& m) { m.semi_axes.y() = 0.0; }), "semi-axes"});
  cases.push_back({"semi-axis NaN", ellipsoid([](Muscle& m) { m.semi_axes.z() = kNaN; }), "semi-axes"});
  cases.push_back({"centre NaN", ellipsoid([](Muscle& m) { m.centre.y() = kNaN; }), "centre"});

  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    const std::string message = ValidateError(c.muscle);
    ASSERT_FALSE(message.empty()) << "accepted";
    EXPECT_NE(message.find("muscle '" + c.muscle.name + "'"), std::string::npos) << message;
    EXPECT_NE(message.find(c.expected), std::string::npos) << message;
  }
}

TEST(MuscleValidate, RejectsEmptyName) {
  Muscle m = AxisMuscle(MuscleProfile::kPaper);
  m.name = "";
  EXPECT_NE(ValidateError(m).find("no name"), std::string::npos);
}

TEST(Muscle, InfluenceRadiusAndAnchor) {
  const Muscle linear = AxisMuscle(MuscleProfile::kPaper);
  EXPECT_EQ(linear.InfluenceRadius(), 3.0);
  EXPECT_EQ(linear.AnchorPoint(), linear.origin);
  const Muscle ellipsoid = BoxEllipsoid();
  EXPECT_EQ(ellipsoid.InfluenceRadius(), 4.0);
  EXPECT_EQ(ellipsoid.AnchorPoint(), ellipsoid.centre);
}

}  // namespace
}  // namespace facecap
