#include "muscle/script.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "capture/testing/test_tmp.h"
#include "util/error.h"

namespace facecap {
namespace {

constexpr double kTol = 1e-12;

// Bitwise equality, so that -0.0 vs 0.0 and the last ulp both count.
bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof(double)) == 0; }

Script ParseText(const std::string& text, const std::string& source = "test.fcs") {
  std::istringstream in(text);
  return ReadScript(in, source);
}

// The InputError message ReadScript throws for `text`; empty if it does not throw.
std::string ParseError(const std::string& text, const std::string& source = "bad.fcs") {
  try {
    ParseText(text, source);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

Script MakeScript(Interpolation interpolation, const std::vector<double>& times,
                  const std::vector<std::vector<double>>& rows) {
  Script script;
  script.interpolation = interpolation;
  for (size_t i = 0; i < rows.front().size(); ++i) script.dof_names.push_back("d" + std::to_string(i));
  for (size_t k = 0; k < times.size(); ++k) {
    script.AddKey(times[k],
                  Eigen::Map<const Eigen::VectorXd>(rows[k].data(), static_cast<Eigen::Index>(rows[k].size())));
  }
  return script;
}

const Interpolation kAllInterpolations[] = {Interpolation::kStep, Interpolation::kLinear, Interpolation::kCubic};

constexpr char kGoodHeader[] =
    "facecap-script 1\n"
    "fps 30\n"
    "face default\n"
    "interpolation linear\n"
    "dofs a b c\n";

TEST(Script, ReadsExampleFromFormatsDoc) {
  const Script script = ParseText(
      "facecap-script 1\n"
      "fps 30\n"
      "face default\n"
      "interpolation linear\n"
      "dofs zygomatic_major_L zygomatic_major_R jaw\n"
      "# time_s  values in the order of `dofs`\n"
      "0.000  0.0 0.0 0.0\n"
      "0.500  6.0 6.0 0.1\n");
  EXPECT_EQ(script.fps, 30.0);
  EXPECT_EQ(script.face, "default");
  EXPECT_EQ(script.interpolation, Interpolation::kLinear);
  EXPECT_EQ(script.dof_names, (std::vector<std::string>{"zygomatic_major_L", "zygomatic_major_R", "jaw"}));
  ASSERT_EQ(script.times.size(), 2u);
  EXPECT_EQ(script.times[1], 0.5);
  EXPECT_EQ(script.values[1], Eigen::Vector3d(6.0, 6.0, 0.1));
  EXPECT_EQ(script.source_name, "test.fcs");
  EXPECT_EQ(script.dofs_line, 5);
  EXPECT_DOUBLE_EQ(script.Duration(), 0.5);
}

TEST(Script, RoundTripIsBitExact) {
  std::mt19937_64 rng(20240611);
  std::uniform_real_distribution<double> mantissa(-1.0, 1.0);
  std::uniform_int_distribution<int> exponent(-300, 300);
  std::uniform_real_distribution<double> step(1e-9, 0.7);

  Script script;
  script.fps = 29.97;
  script.face = "geoface";
  script.interpolation = Interpolation::kCubic;
  constexpr int kDofs = 7;
  for (int i = 0; i < kDofs; ++i) script.dof_names.push_back("dof_" + std::to_string(i));
  const double specials[] = {0.0,
                             -0.0,
                             std::numeric_limits<double>::denorm_min(),
                             -std::numeric_limits<double>::min(),
                             std::numeric_limits<double>::max(),
                             -std::numeric_limits<double>::max(),
                             1e-300,
                             1e300,
                             0.1,
                             1.0 / 3.0};
  double t = -1.2345678901234567;
  for (int k = 0; k < 40; ++k) {
    Eigen::VectorXd v(kDofs);
    for (int i = 0; i < kDofs; ++i) v[i] = mantissa(rng) * std::pow(10.0, exponent(rng));
    if (k < 10) v[k % kDofs] = specials[k];
    script.AddKey(t, v);
    t += step(rng);
  }

  const std::string text = FormatScript(script);
  const Script back = ParseText(text);
  EXPECT_TRUE(SameBits(back.fps, script.fps));
  EXPECT_EQ(back.face, script.face);
  EXPECT_EQ(back.interpolation, script.interpolation);
  EXPECT_EQ(back.dof_names, script.dof_names);
  ASSERT_EQ(back.times.size(), script.times.size());
  for (size_t k = 0; k < script.times.size(); ++k) {
    EXPECT_TRUE(SameBits(back.times[k], script.times[k])) << "key " << k;
    ASSERT_EQ(back.values[k].size(), kDofs);
    for (int i = 0; i < kDofs; ++i) {
      EXPECT_TRUE(SameBits(back.values[k][i], script.values[k][i]))
          << "key " << k << " dof " << i << ": " << script.values[k][i] << " read back as " << back.values[k][i];
    }
  }
  EXPECT_EQ(FormatScript(back), text);
}

TEST(Script, FormatOmitsEmptyFaceAndReadsBack) {
  Script script = MakeScript(Interpolation::kStep, {0.0, 1.0}, {{1.0}, {2.0}});
  const std::string text = FormatScript(script);
  EXPECT_EQ(text.find("\nface "), std::string::npos);
  const Script back = ParseText(text);
  EXPECT_EQ(back.face, "");
  EXPECT_EQ(back.interpolation, Interpolation::kStep);
}

TEST(Script, SaveAndLoadThroughTempDir) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("facecap_script_test_" + std::to_string(std::random_device{}()));
  std::filesystem::create_directories(dir);
  facecap::test_tmp::Register(dir);
  const std::filesystem::path path = dir / "performance.fcs";

  Script script = MakeScript(Interpolation::kCubic, {0.0, 0.25, 0.5}, {{0.0, 1.5}, {2.0, -1e-7}, {3.0, 4.0}});
  script.face = "default";
  script.fps = 60.0;
  SaveScript(script, path);
  const Script loaded = LoadScript(path);
  EXPECT_EQ(loaded.source_name, path.string());
  EXPECT_EQ(loaded.fps, 60.0);
  EXPECT_EQ(loaded.face, "default");
  EXPECT_EQ(loaded.dof_names, script.dof_names);
  EXPECT_EQ(loaded.times, script.times);
  for (size_t k = 0; k < script.times.size(); ++k) EXPECT_EQ(loaded.values[k], script.values[k]);

  // Overwriting works and leaves no temporary file behind.
  script.AddKey(1.0, Eigen::Vector2d(5.0, 6.0));
  SaveScript(script, path);
  EXPECT_EQ(LoadScript(path).times.size(), 4u);
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir), std::filesystem::directory_iterator()), 1);

  try {
    LoadScript(dir / "missing.fcs");
    ADD_FAILURE() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("missing.fcs"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}

TEST(Script, SampleAtKeysReturnsKeysExactly) {
  const std::vector<double> times = {0.0, 0.1, 0.35, 0.4, 1.0 / 3.0 + 1.0};
  const std::vector<std::vector<double>> rows = {{0.1, -3.0}, {0.7, 1e-9}, {0.3, 1e6}, {1.0 / 7.0, 2.0}, {5.0, -5.0}};
  for (const Interpolation interpolation : kAllInterpolations) {
    const Script script = MakeScript(interpolation, times, rows);
    for (size_t k = 0; k < times.size(); ++k) {
      EXPECT_EQ(script.Sample(times[k]), script.values[k]) << InterpolationName(interpolation) << " key " << k;
    }
  }
}

TEST(Script, LinearMidpointIsAverage) {
  const Script script = MakeScript(Interpolation::kLinear, {1.0, 2.0, 4.0}, {{0.0, 10.0}, {6.0, -2.0}, {8.0, 0.0}});
  EXPECT_NEAR(script.Sample(1.5)[0], 3.0, kTol);
  EXPECT_NEAR(script.Sample(1.5)[1], 4.0, kTol);
  EXPECT_NEAR(script.Sample(3.0)[0], 7.0, kTol);
  EXPECT_NEAR(script.Sample(2.5)[1], -1.5, kTol);
}

TEST(Script, StepHoldsPreviousKey) {
  const Script script = MakeScript(Interpolation::kStep, {0.0, 1.0, 2.0}, {{1.0}, {5.0}, {-2.0}});
  EXPECT_EQ(script.Sample(0.5)[0], 1.0);
  EXPECT_EQ(script.Sample(0.999)[0], 1.0);
  EXPECT_EQ(script.Sample(1.0)[0], 5.0);
  EXPECT_EQ(script.Sample(1.999)[0], 5.0);
  EXPECT_EQ(script.Sample(2.0)[0], -2.0);
}

TEST(Script, CubicReproducesQuadraticInside) {
  // Catmull–Rom is exact for quadratics on interior segments of uniform keys: t² at t = 1.5.
  const Script script = MakeScript(Interpolation::kCubic, {0.0, 1.0, 2.0, 3.0}, {{0.0}, {1.0}, {4.0}, {9.0}});
  EXPECT_NEAR(script.Sample(1.5)[0], 2.25, kTol);
  EXPECT_NEAR(script.Sample(1.25)[0], 1.5625, kTol);
  // End segment uses the one-sided tangent (1 - 0) / 1 at t = 0 and (4 - 0) / 2 at t = 1:
  // h00·0 + h10·1 + h01·1 + h11·2 at s = 0.5 = 0.125 + 0.5 - 0.25.
  EXPECT_NEAR(script.Sample(0.5)[0], 0.375, kTol);
}

TEST(Script, CubicNeverOvershootsMonotoneData) {
  // A step-like, non-uniformly timed monotone curve: plain Catmull–Rom overshoots here.
  const std::vector<double> times = {0.0, 0.1, 0.15, 1.0, 1.05, 3.0};
  const std::vector<std::vector<double>> rows = {{0.0, 5.0}, {0.0, 5.0},  {1.0, 4.0},
                                                 {1.0, 0.0}, {10.0, 0.0}, {10.0, -0.5}};
  const Script script = MakeScript(Interpolation::kCubic, times, rows);
  constexpr int kSamples = 3000;
  Eigen::VectorXd previous = script.Sample(times.front());
  for (int j = 1; j <= kSamples; ++j) {
    const double t = times.front() + (times.back() - times.front()) * j / kSamples;
    const Eigen::VectorXd v = script.Sample(t);
    const size_t seg =
        static_cast<size_t>(std::min<std::ptrdiff_t>(std::upper_bound(times.begin(), times.end(), t) - times.begin(),
                                                     static_cast<std::ptrdiff_t>(times.size() - 1)));
    for (int d = 0; d < 2; ++d) {
      const double a = rows[seg - 1][static_cast<size_t>(d)];
      const double b = rows[seg][static_cast<size_t>(d)];
      EXPECT_GE(v[d], std::min(a, b)) << "t=" << t << " dof " << d;
      EXPECT_LE(v[d], std::max(a, b)) << "t=" << t << " dof " << d;
    }
    EXPECT_GE(v[0], previous[0] - kTol) << "dof 0 not non-decreasing at t=" << t;
    EXPECT_LE(v[1], previous[1] + kTol) << "dof 1 not non-increasing at t=" << t;
    previous = v;
  }
  // It is a real cubic, not linear, where the data curves.
  const double mid = script.Sample(0.575)[0];
  EXPECT_NEAR(mid, 1.0, kTol);  // flat segment stays flat
  EXPECT_GT(std::abs(script.Sample(0.125)[0] - 0.5), 1e-3);
}

TEST(Script, SampleClampsOutsideRange) {
  for (const Interpolation interpolation : kAllInterpolations) {
    const Script script = MakeScript(interpolation, {1.0, 2.0}, {{3.0}, {7.0}});
    EXPECT_EQ(script.Sample(-100.0)[0], 3.0);
    EXPECT_EQ(script.Sample(0.999)[0], 3.0);
    EXPECT_EQ(script.Sample(2.001)[0], 7.0);
    EXPECT_EQ(script.Sample(std::numeric_limits<double>::infinity())[0], 7.0);
    EXPECT_EQ(script.Sample(-std::numeric_limits<double>::infinity())[0], 3.0);
  }
  const Script single = MakeScript(Interpolation::kCubic, {0.5}, {{4.0, 2.0}});
  EXPECT_EQ(single.Sample(0.0), Eigen::Vector2d(4.0, 2.0));
  EXPECT_EQ(single.Sample(9.0), Eigen::Vector2d(4.0, 2.0));
  EXPECT_EQ(single.Duration(), 0.0);
  EXPECT_THROW(single.Sample(std::nan("")), InputError);
}

TEST(Script, HugeValuesInterpolateFinitely) {
  const double big = std::numeric_limits<double>::max();
  for (const Interpolation interpolation : kAllInterpolations) {
    const Script script = MakeScript(interpolation, {0.0, 1.0, 2.0}, {{-big}, {big}, {-big}});
    const double v = script.Sample(0.5)[0];
    EXPECT_TRUE(std::isfinite(v)) << InterpolationName(interpolation);
  }
}

TEST(Script, AcceptsCommentsBlankLinesCrlfAndAnyHeaderOrder) {
  const Script script = ParseText(
      "# leading comment\r\n"
      "\r\n"
      "facecap-script 1   # version\r\n"
      "interpolation\tcubic\r\n"
      "dofs  x y # two DOFs\r\n"
      "   \r\n"
      "face geoface\r\n"
      "fps +24\r\n"
      "# rows\r\n"
      "0\t1 2\r\n"
      "  +1.5e0 -3 4e-2 # trailing comment\r\n"
      "2 5 6");  // no final newline
  EXPECT_EQ(script.fps, 24.0);
  EXPECT_EQ(script.face, "geoface");
  EXPECT_EQ(script.interpolation, Interpolation::kCubic);
  EXPECT_EQ(script.dof_names, (std::vector<std::string>{"x", "y"}));
  EXPECT_EQ(script.dofs_line, 5);
  EXPECT_EQ(script.times, (std::vector<double>{0.0, 1.5, 2.0}));
  EXPECT_EQ(script.values[1], Eigen::Vector2d(-3.0, 0.04));
}

TEST(Script, ReadsVeryLongLines) {
  constexpr int kDofs = 20000;
  std::string text = "facecap-script 1\nfps 30\ndofs";
  for (int i = 0; i < kDofs; ++i) text += " m" + std::to_string(i);
  text += "\n0";
  for (int i = 0; i < kDofs; ++i) text += " " + std::to_string(i) + ".25";
  text += "\n";
  const Script script = ParseText(text);
  ASSERT_EQ(script.dof_names.size(), static_cast<size_t>(kDofs));
  EXPECT_EQ(script.values[0][kDofs - 1], kDofs - 1 + 0.25);
}

struct MalformedCase {
  const char* what;
  std::string text;
  int line;
  std::vector<std::string> keywords;
};

TEST(Script, RejectsMalformedInputWithSourceLineAndReason) {
  const std::string h = kGoodHeader;  // lines 1–5; rows start on line 6
  const std::vector<MalformedCase> cases = {
      {"empty file", "", 1, {"not a facecap script"}},
      {"only comments", "# nothing\n\n", 2, {"not a facecap script"}},
      {"wrong magic", "# hi\nhello 1\n", 2, {"not a facecap script", "expected 'facecap-script 1'"}},
      {"data first", "0 1 2 3\n", 1, {"not a facecap script"}},
      {"newer version", "\nfacecap-script 2\nfps 30\n", 2, {"script version 2", "newer", "(1)"}},
      {"bad version", "facecap-script one\n", 1, {"expected 'facecap-script 1'"}},
      {"version 0", "facecap-script 0\n", 1, {"version 0"}},
      {"unknown key", "facecap-script 1\nfps 30\nspeed 2\ndofs a\n0 1\n", 3, {"unknown header key 'speed'"}},
      {"duplicate fps", "facecap-script 1\nfps 30\ndofs a\nfps 25\n0 1\n", 4, {"duplicate", "'fps'", "line 2"}},
      {"duplicate dofs", "facecap-script 1\nfps 30\ndofs a\ndofs a\n0 1\n", 4, {"duplicate", "'dofs'"}},
      {"missing fps", "facecap-script 1\ndofs a b\n# c\n0 1 2\n", 4, {"missing 'fps'"}},
      {"missing dofs", "facecap-script 1\nfps 30\n0 1 2\n", 3, {"missing 'dofs'"}},
      {"missing fps no rows", "facecap-script 1\ndofs a\n\n", 3, {"missing 'fps'"}},
      {"header after rows",
       h + "0 1 2 3\nface other\n1 1 2 3\n",
       7,
       {"'face'", "before the first keyframe row", "line 6"}},
      {"no rows", h + "# only a comment\n", 6, {"no keyframes"}},
      {"abc value", h + "0 1 abc 3\n", 6, {"bad number 'abc'", "value 2", "'b'"}},
      {"1.5x value", h + "0 1 2 3\n0.5 1.5x 2 3\n", 7, {"bad number '1.5x'", "value 1"}},
      {"bad time", h + "0 1 2 3\n1.5x 1 2 3\n", 7, {"bad number '1.5x'", "time"}},
      {"garbage row after rows", h + "0 1 2 3\nabc 1 2 3\n", 7, {"bad number 'abc'"}},
      {"hex value", h + "0 0x10 2 3\n", 6, {"bad number '0x10'"}},
      {"double sign", h + "0 +-1 2 3\n", 6, {"bad number '+-1'"}},
      {"nan value", h + "0 1 nan 3\n", 6, {"NaN/Inf not allowed"}},
      {"NaN value", h + "0 1 2 NaN\n", 6, {"NaN/Inf not allowed"}},
      {"inf value", h + "0 inf 2 3\n", 6, {"NaN/Inf not allowed"}},
      {"-Infinity value", h + "0 -Infinity 2 3\n", 6, {"NaN/Inf not allowed"}},
      {"inf time", h + "0 1 2 3\ninf 1 2 3\n", 7, {"NaN/Inf not allowed", "time"}},
      {"nan time", h + "nan 1 2 3\n", 6, {"NaN/Inf not allowed", "time"}},
      {"out of range", h + "0 1e999 2 3\n", 6, {"'1e999'", "out of range"}},
      {"too few values", h + "0 1 2\n", 6, {"expected 3 values after the time, found 2"}},
      {"too many values", h + "0 1 2 3\n1 1 2 3 4\n", 7, {"expected 3 values after the time, found 4"}},
      {"truncated last line", h + "0 1 2 3\n0.5 1 2", 7, {"expected 3 values after the time, found 2"}},
      {"time goes back", h + "0.5 1 2 3\n# x\n0.4 1 2 3\n", 8, {"time 0.4 is not after the previous row's 0.5"}},
      {"time repeats", h + "0.5 1 2 3\n0.5 1 2 3\n", 7, {"time 0.5 is not after"}},
      {"duplicate dof names", "facecap-script 1\nfps 30\ndofs a b a\n0 1 2 3\n", 3, {"duplicate DOF name 'a'"}},
      {"empty dofs", "facecap-script 1\nfps 30\ndofs # none\n0\n", 3, {"no DOF names"}},
      {"fps zero", "facecap-script 1\nfps 0\ndofs a\n0 1\n", 2, {"fps must be > 0"}},
      {"fps negative", "facecap-script 1\nfps -30\ndofs a\n0 1\n", 2, {"fps must be > 0"}},
      {"fps nan", "facecap-script 1\nfps nan\ndofs a\n0 1\n", 2, {"NaN/Inf not allowed"}},
      {"fps two values", "facecap-script 1\nfps 30 60\ndofs a\n0 1\n", 2, {"'fps' expects one"}},
      {"fps abc", "facecap-script 1\nfps abc\ndofs a\n0 1\n", 2, {"bad number 'abc'", "fps"}},
      {"face two names", "facecap-script 1\nfps 30\nface a b\ndofs a\n0 1\n", 3, {"'face' expects one name"}},
      {"unknown interpolation",
       "facecap-script 1\nfps 30\ninterpolation spline\ndofs a\n0 1\n",
       3,
       {"unknown interpolation 'spline'", "step, linear or cubic"}},
  };
  for (const MalformedCase& c : cases) {
    const std::string message = ParseError(c.text, "perf/bad.fcs");
    ASSERT_FALSE(message.empty()) << c.what << ": no error thrown";
    const std::string location = "perf/bad.fcs:" + std::to_string(c.line) + ": ";
    EXPECT_EQ(message.rfind(location, 0), 0u)
        << c.what << ": expected to start with '" << location << "', got: " << message;
    for (const std::string& keyword : c.keywords) {
      EXPECT_NE(message.find(keyword), std::string::npos) << c.what << ": missing '" << keyword << "' in: " << message;
    }
  }
}

TEST(Script, MapScriptDofsFindsIndicesByName) {
  const Script script = ParseText(std::string(kGoodHeader) + "0 1 2 3\n");
  const std::vector<int> mapping = MapScriptDofs(script, {"x", "c", "a", "y", "b"});
  EXPECT_EQ(mapping, (std::vector<int>{2, 4, 1}));
}

TEST(Script, MapScriptDofsNamesUnknownDofAndFaceDofs) {
  const Script script = ParseText(
      "facecap-script 1\n"
      "fps 30\n"
      "face default\n"
      "# the DOFs\n"
      "dofs jaw brow_L\n"
      "0 1 2\n",
      "takes/smile.fcs");
  try {
    MapScriptDofs(script, {"jaw", "zygomatic_major_L", "zygomatic_major_R"});
    ADD_FAILURE() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(),
                 "takes/smile.fcs:5: unknown DOF 'brow_L'; the face 'default' has: jaw, "
                 "zygomatic_major_L, zygomatic_major_R");
  }
  // A script built in code has no line to cite but still names the DOF.
  Script built = MakeScript(Interpolation::kLinear, {0.0}, {{1.0}});
  try {
    MapScriptDofs(built, {});
    ADD_FAILURE() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown DOF 'd0'"), std::string::npos) << e.what();
  }
}

TEST(Script, SampleFaceDofsFillsUnlistedDofsWithZero) {
  const Script script = ParseText(
      "facecap-script 1\nfps 30\ndofs b d\n"
      "0 2 4\n"
      "1 4 8\n");
  const std::vector<std::string> face = {"a", "b", "c", "d", "e"};
  const std::vector<int> mapping = MapScriptDofs(script, face);
  const Eigen::VectorXd dofs = SampleFaceDofs(script, mapping, static_cast<int>(face.size()), 0.5);
  ASSERT_EQ(dofs.size(), 5);
  EXPECT_EQ(dofs[0], 0.0);
  EXPECT_NEAR(dofs[1], 3.0, kTol);
  EXPECT_EQ(dofs[2], 0.0);
  EXPECT_NEAR(dofs[3], 6.0, kTol);
  EXPECT_EQ(dofs[4], 0.0);
  EXPECT_THROW(SampleFaceDofs(script, {1}, 5, 0.0), InputError);
  EXPECT_THROW(SampleFaceDofs(script, {1, 5}, 5, 0.0), InputError);
}

TEST(Script, AddKeyRejectsBadKeys) {
  Script script = MakeScript(Interpolation::kLinear, {0.0, 0.5}, {{1.0, 2.0}, {3.0, 4.0}});
  EXPECT_THROW(script.AddKey(0.5, Eigen::Vector2d(1.0, 1.0)), InputError);
  EXPECT_THROW(script.AddKey(0.4, Eigen::Vector2d(1.0, 1.0)), InputError);
  EXPECT_THROW(script.AddKey(1.0, Eigen::Vector3d(1.0, 1.0, 1.0)), InputError);
  EXPECT_THROW(script.AddKey(std::nan(""), Eigen::Vector2d(1.0, 1.0)), InputError);
  EXPECT_THROW(script.AddKey(1.0, Eigen::Vector2d(1.0, std::numeric_limits<double>::infinity())), InputError);
  EXPECT_EQ(script.times.size(), 2u);
  script.AddKey(0.75, Eigen::Vector2d(1.0, 1.0));
  EXPECT_EQ(script.times.size(), 3u);
  EXPECT_DOUBLE_EQ(script.Duration(), 0.75);
}

TEST(Script, ValidateAndFormatRejectInvalidScripts) {
  const Script good = MakeScript(Interpolation::kLinear, {0.0, 1.0}, {{1.0, 2.0}, {3.0, 4.0}});
  EXPECT_NO_THROW(good.Validate());

  Script s = good;
  s.dof_names[1] = "d0";
  EXPECT_THROW(FormatScript(s), InputError);
  s = good;
  s.dof_names[0] = "has space";
  EXPECT_THROW(s.Validate(), InputError);
  s = good;
  s.face = "a#b";
  EXPECT_THROW(s.Validate(), InputError);
  s = good;
  s.fps = 0.0;
  EXPECT_THROW(s.Validate(), InputError);
  s = good;
  s.times[1] = 0.0;
  EXPECT_THROW(s.Validate(), InputError);
  s = good;
  s.values.pop_back();
  EXPECT_THROW(s.Validate(), InputError);
  s = good;
  s.values[0] = Eigen::Vector3d::Zero();
  EXPECT_THROW(s.Validate(), InputError);
  s = good;
  s.times.clear();
  s.values.clear();
  try {
    s.Validate();
    ADD_FAILURE() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no keyframes"), std::string::npos) << e.what();
  }
}

TEST(Script, InterpolationNamesRoundTrip) {
  for (const Interpolation interpolation : kAllInterpolations) {
    EXPECT_EQ(ParseInterpolation(InterpolationName(interpolation)), interpolation);
  }
  EXPECT_EQ(InterpolationName(Interpolation::kCubic), "cubic");
  EXPECT_FALSE(ParseInterpolation("Linear").has_value());
}

}  // namespace
}  // namespace facecap
