// Marker trajectories in and out: round trips (write → read) for C3D, TRC and wide CSV with gaps,
// a C3D file read back field by field from its bytes, and hand-made malformed files for every
// reader (each must give an InputError that says what is wrong, never crash).
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <random>

#include "interchange/c3d.h"
#include "interchange/marker_trajectories.h"
#include "interchange/trc.h"
#include "interchange/wide_csv.h"
#include "test_faces.h"
#include "util/error.h"

namespace facecap {
namespace {

constexpr double kTextTol = 1e-9;   // text keeps every digit
constexpr double kFloatTol = 1e-3;  // float32 at ~1000 mm
constexpr double kRate = 60.0;

// Markers moving on smooth paths around a head 1 m away, with gaps: marker 1 missing for frames
// 5–14, marker 2 missing in frame 0, and every marker missing in frame 20.
MarkerTrajectories MakeTrajectories(int frames = 40, int markers = 4, bool residuals = true) {
  MarkerTrajectories t;
  for (int j = 0; j < markers; ++j) t.names.push_back(j == 0 ? "forehead" : "M" + std::to_string(j));
  t.rate_hz = kRate;
  for (int f = 0; f < frames; ++f) {
    Eigen::Matrix3Xd p(3, markers);
    std::vector<bool> v(static_cast<size_t>(markers), true);
    for (int j = 0; j < markers; ++j) {
      p.col(j) = Eigen::Vector3d(30.0 * j - 45.0 + 5.0 * std::sin(0.1 * f + j),
                                 -20.0 + 3.0 * std::cos(0.07 * f * (j + 1)), 1000.0 + 2.0 * j + 0.37 * f);
    }
    if (markers > 1 && f >= 5 && f < 15) v[1] = false;
    if (markers > 2 && f == 0) v[2] = false;
    if (f == 20) v.assign(v.size(), false);
    t.AddFrame(f / kRate, p, v);
    if (residuals) {
      Eigen::VectorXd r(markers);
      for (int j = 0; j < markers; ++j) r[j] = v[j] ? 0.05 * ((f + j) % 20) : std::nan("");
      t.residual_mm.push_back(r);
    }
  }
  return t;
}

void ExpectSame(const MarkerTrajectories& a, const MarkerTrajectories& b, double tol) {
  ASSERT_EQ(a.names, b.names);
  EXPECT_NEAR(a.rate_hz, b.rate_hz, 1e-4);
  ASSERT_EQ(a.frames(), b.frames());
  for (int f = 0; f < a.frames(); ++f) {
    EXPECT_NEAR(a.time_s[f], b.time_s[f], 1e-6) << "frame " << f;
    for (int j = 0; j < a.markers(); ++j) {
      ASSERT_EQ(a.valid[f][j], b.valid[f][j]) << "frame " << f << " marker " << j;
      if (a.valid[f][j]) {
        EXPECT_LT((a.positions_mm[f].col(j) - b.positions_mm[f].col(j)).cwiseAbs().maxCoeff(), tol)
            << "frame " << f << " marker " << j;
      } else {
        EXPECT_FALSE(b.positions_mm[f].col(j).allFinite()) << "a gap reads as NaN";
      }
    }
  }
}

template <typename F>
void ExpectInputError(F&& f, const std::string& fragment) {
  try {
    f();
    ADD_FAILURE() << "no InputError; expected one mentioning '" << fragment << "'";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

std::uint16_t U16(const std::string& b, size_t at) {
  return static_cast<std::uint16_t>(static_cast<std::uint8_t>(b[at]) | (static_cast<std::uint8_t>(b[at + 1]) << 8));
}
float F32(const std::string& b, size_t at) {
  std::uint32_t u;
  std::memcpy(&u, b.data() + at, 4);  // the test machine is little-endian like the file
  return std::bit_cast<float>(u);
}
void PutU16(std::string* b, size_t at, std::uint16_t v) {
  (*b)[at] = static_cast<char>(v & 0xff);
  (*b)[at + 1] = static_cast<char>(v >> 8);
}
// Where a parameter's item starts: its name-length byte, its group id, its name.
size_t FindParameter(const std::string& b, int group, const std::string& name) {
  for (size_t at = 512; at + 2 + name.size() < b.size(); ++at) {
    const int len = std::abs(static_cast<std::int8_t>(b[at]));
    if (len == static_cast<int>(name.size()) && static_cast<std::int8_t>(b[at + 1]) == group &&
        b.compare(at + 2, name.size(), name) == 0) {
      return at;
    }
  }
  ADD_FAILURE() << "parameter " << name << " not found";
  return 0;
}

TEST(C3d, FloatRoundTripKeepsNamesTimesGapsAndResiduals) {
  const MarkerTrajectories t = MakeTrajectories();
  const std::string bytes = EncodeC3d(t);
  C3dInfo info;
  const MarkerTrajectories back = ParseC3d(bytes, "float.c3d", {}, &info);
  EXPECT_EQ(info.storage, C3dStorage::kFloat);
  ExpectSame(t, back, kFloatTol);
  ASSERT_EQ(back.residual_mm.size(), t.residual_mm.size());
  const double step = std::abs(info.scale);
  for (int f = 0; f < t.frames(); ++f) {
    for (int j = 0; j < t.markers(); ++j) {
      if (t.valid[f][j]) {
        EXPECT_NEAR(back.residual_mm[f][j], t.residual_mm[f][j], 0.5 * step + 1e-9);
        EXPECT_EQ(info.camera_mask[f][j], 3) << "the stereo pair";
      }
    }
  }
}

TEST(C3d, IntegerRoundTripIsWithinHalfTheScale) {
  const MarkerTrajectories t = MakeTrajectories();
  C3dWriteOptions o;
  o.storage = C3dStorage::kInt16;
  C3dInfo info;
  const MarkerTrajectories back = ParseC3d(EncodeC3d(t, o), "int.c3d", {}, &info);
  EXPECT_EQ(info.storage, C3dStorage::kInt16);
  ASSERT_GT(info.scale, 0.0);
  EXPECT_LT(info.scale, 0.05) << "±32000 spans the largest coordinate";
  ExpectSame(t, back, 0.5 * info.scale + 1e-9);
}

TEST(C3d, UnitsAreConvertedToMillimetres) {
  const MarkerTrajectories t = MakeTrajectories();
  for (const char* units : {"m", "cm"}) {
    C3dWriteOptions o;
    o.units = units;
    C3dInfo info;
    const MarkerTrajectories back = ParseC3d(EncodeC3d(t, o), "units.c3d", {}, &info);
    EXPECT_EQ(info.parameters.at("POINT:UNITS").Strings().at(0), units);
    EXPECT_EQ(back.source_units, units);
    ExpectSame(t, back, kFloatTol);
    // Overriding the units reads the same numbers as millimetres.
    TrajectoryReadOptions ro;
    ro.units = "mm";
    const MarkerTrajectories raw = ParseC3d(EncodeC3d(t, o), "units.c3d", ro);
    const double factor = std::string(units) == "m" ? 1000.0 : 10.0;
    EXPECT_NEAR(raw.positions_mm[1](2, 0) * factor, t.positions_mm[1](2, 0), 1e-2);
  }
}

TEST(C3d, WrittenFileReadsBackFieldByField) {
  const MarkerTrajectories t = MakeTrajectories(30, 3);
  const std::string b = EncodeC3d(t);
  ASSERT_EQ(b.size() % 512, 0u);
  // Header (decoded here from the bytes, not by the reader).
  EXPECT_EQ(static_cast<int>(static_cast<std::uint8_t>(b[0])), 2) << "parameters start at block 2";
  EXPECT_EQ(static_cast<int>(static_cast<std::uint8_t>(b[1])), 0x50);
  EXPECT_EQ(U16(b, 2), 3) << "points";
  EXPECT_EQ(U16(b, 4), 0) << "analog values per frame";
  EXPECT_EQ(U16(b, 6), 1) << "first frame";
  EXPECT_EQ(U16(b, 8), 30) << "last frame";
  EXPECT_LT(F32(b, 12), 0.0f) << "negative scale: float storage";
  EXPECT_FLOAT_EQ(F32(b, 20), static_cast<float>(kRate));
  const int data_start = U16(b, 16);
  // Parameter section header.
  EXPECT_EQ(static_cast<int>(static_cast<std::uint8_t>(b[512 + 3])), 84) << "Intel/PC processor";
  const int blocks = static_cast<std::uint8_t>(b[512 + 2]);
  EXPECT_EQ(data_start, 2 + blocks);
  // Parameters through the reader: every required one, consistent with the header.
  C3dInfo info;
  ParseC3d(b, "fields.c3d", {}, &info);
  auto num = [&](const std::string& key) { return info.parameters.at(key).Numbers().at(0); };
  EXPECT_EQ(num("POINT:USED"), 3);
  EXPECT_EQ(num("POINT:FRAMES"), 30);
  EXPECT_EQ(num("POINT:DATA_START"), data_start);
  EXPECT_FLOAT_EQ(static_cast<float>(num("POINT:RATE")), static_cast<float>(kRate));
  EXPECT_FLOAT_EQ(static_cast<float>(num("POINT:SCALE")), F32(b, 12));
  EXPECT_EQ(num("ANALOG:USED"), 0);
  EXPECT_EQ(info.parameters.at("POINT:LABELS").Strings(), t.names);
  EXPECT_EQ(info.parameters.at("POINT:LABELS").dims, (std::vector<int>{8, 3}));
  EXPECT_EQ(info.parameters.at("POINT:UNITS").Strings(), std::vector<std::string>{"mm"});
  EXPECT_EQ(info.parameters.at("TRIAL:ACTUAL_START_FIELD").Numbers(), (std::vector<double>{1, 0}));
  EXPECT_EQ(info.parameters.at("TRIAL:ACTUAL_END_FIELD").Numbers(), (std::vector<double>{30, 0}));
  EXPECT_EQ(info.parameters.at("MANUFACTURER:COMPANY").Strings().at(0), "facecap");
  // Data: frame 0 marker 0 (valid) then marker 2 (a gap: residual word −1).
  const size_t at = static_cast<size_t>(data_start - 1) * 512;
  EXPECT_NEAR(F32(b, at), t.positions_mm[0](0, 0), kFloatTol);
  EXPECT_NEAR(F32(b, at + 4), t.positions_mm[0](1, 0), kFloatTol);
  EXPECT_NEAR(F32(b, at + 8), t.positions_mm[0](2, 0), kFloatTol);
  EXPECT_GE(F32(b, at + 12), 0.0f);
  EXPECT_EQ(F32(b, at + 2 * 16 + 12), -1.0f) << "an invalid sample";
  // Frame 1 starts after 3 points × 16 bytes.
  EXPECT_NEAR(F32(b, at + 48), t.positions_mm[1](0, 0), kFloatTol);
}

TEST(C3d, AnalogChannelsAreSkipped) {
  const MarkerTrajectories t = MakeTrajectories(20, 3);
  const std::string plain = EncodeC3d(t);
  const int data_start = U16(plain, 16);
  const size_t at = static_cast<size_t>(data_start - 1) * 512;
  // Two analog channels, 4 samples per 3-D frame: 8 floats after each frame's points.
  constexpr int kAnalog = 8;
  std::string b = plain.substr(0, at);
  PutU16(&b, 4, kAnalog);
  PutU16(&b, 18, 4);
  const size_t used = FindParameter(b, 2, "USED");
  PutU16(&b, used + 2 + 4 + 2 + 2, 2);  // name length, id, name, pointer, type, dims → value
  for (int f = 0; f < t.frames(); ++f) {
    b += plain.substr(at + static_cast<size_t>(f) * 48, 48);
    for (int k = 0; k < kAnalog; ++k) {
      const float v = 1234.5f + static_cast<float>(k);
      b.append(reinterpret_cast<const char*>(&v), 4);
    }
  }
  C3dInfo info;
  const MarkerTrajectories back = ParseC3d(b, "analog.c3d", {}, &info);
  EXPECT_EQ(info.analog_per_frame, kAnalog);
  EXPECT_EQ(info.parameters.at("ANALOG:USED").Numbers().at(0), 2);
  ExpectSame(t, back, kFloatTol);
  // ANALOG:USED that does not divide the header's count is refused.
  PutU16(&b, used + 2 + 4 + 2 + 2, 3);
  ExpectInputError([&] { ParseC3d(b, "analog.c3d"); }, "ANALOG:USED");
  // A file of analog channels alone is refused, saying what it holds.
  PutU16(&b, used + 2 + 4 + 2 + 2, 2);
  PutU16(&b, 2, 0);
  PutU16(&b, FindParameter(b, 1, "USED") + 2 + 4 + 2 + 2, 0);
  ExpectInputError([&] { ParseC3d(b, "force.c3d"); }, "no 3-D points (POINT:USED is 0); it holds 2 analog channels");
}

TEST(C3d, MoreThan65535FramesGoThroughTheTrialFields) {
  MarkerTrajectories t;
  t.names = {"a"};
  t.rate_hz = 1000.0;
  constexpr int kFrames = 70000;
  for (int f = 0; f < kFrames; ++f) {
    t.AddFrame(f / 1000.0, Eigen::Matrix3Xd::Constant(3, 1, static_cast<double>(f % 1000)), {true});
  }
  C3dInfo info;
  const MarkerTrajectories back = ParseC3d(EncodeC3d(t), "long.c3d", {}, &info);
  ASSERT_EQ(back.frames(), kFrames);
  EXPECT_EQ(info.parameters.at("POINT:FRAMES").Numbers().at(0), -1) << "65535 as int16";
  EXPECT_NEAR(back.positions_mm[kFrames - 1](0, 0), (kFrames - 1) % 1000, kFloatTol);
  EXPECT_NEAR(back.time_s[kFrames - 1], (kFrames - 1) / 1000.0, 1e-9);
}

// Re-encodes an Intel file written by facecap (float or 16-bit storage) for the DEC (85) or MIPS
// (86) processor: walks the header, the parameter section and the data, and rewrites every
// 16-bit word and float in that processor's format.
std::string ToProcessor(const std::string& intel, int processor, bool float_storage) {
  std::string b = intel;
  auto word = [&](size_t at) {
    if (processor == 86) std::swap(b[at], b[at + 1]);
  };
  auto real = [&](size_t at) {
    if (processor == 86) {
      std::reverse(b.begin() + static_cast<long>(at), b.begin() + static_cast<long>(at) + 4);
      return;
    }
    // VAX F = IEEE with the exponent raised by 2 (value × 4), its 16-bit halves swapped.
    const float v = F32(intel, at) * 4.0f;
    std::uint32_t u = std::bit_cast<std::uint32_t>(v);
    if (F32(intel, at) == 0.0f) u = 0;
    const char c[4] = {static_cast<char>(u >> 16), static_cast<char>(u >> 24), static_cast<char>(u),
                       static_cast<char>(u >> 8)};
    std::memcpy(&b[at], c, 4);
  };
  for (size_t at = 2; at < 512; at += 2) {
    if (at == 12 || at == 14 || at == 20 || at == 22) continue;
    word(at);
  }
  real(12);
  real(20);
  b[512 + 3] = static_cast<char>(processor);
  size_t pos = 512 + 4;
  while (true) {
    const int len = std::abs(static_cast<std::int8_t>(intel[pos]));
    const int id = static_cast<std::int8_t>(intel[pos + 1]);
    if (len == 0) break;
    const size_t ptr = pos + 2 + static_cast<size_t>(len);
    const int offset = U16(intel, ptr);
    word(ptr);
    if (id > 0) {
      const int type = static_cast<std::int8_t>(intel[ptr + 2]);
      const int ndims = static_cast<std::uint8_t>(intel[ptr + 3]);
      size_t count = 1;
      for (int k = 0; k < ndims; ++k) count *= static_cast<std::uint8_t>(intel[ptr + 4 + static_cast<size_t>(k)]);
      const size_t data = ptr + 4 + static_cast<size_t>(ndims);
      for (size_t i = 0; i < count; ++i) {
        if (type == 2) word(data + 2 * i);
        if (type == 4) real(data + 4 * i);
      }
    }
    if (offset == 0) break;
    pos = ptr + static_cast<size_t>(offset);
  }
  const size_t data_start = (static_cast<size_t>(U16(intel, 16)) - 1) * 512;
  for (size_t at = data_start; at + (float_storage ? 4 : 2) <= intel.size(); at += float_storage ? 4 : 2) {
    if (float_storage) {
      real(at);
    } else {
      word(at);
    }
  }
  return b;
}

TEST(C3d, DecAndMipsFilesReadAsTheirIntelTwin) {
  const MarkerTrajectories t = MakeTrajectories(25, 3);
  for (const bool float_storage : {true, false}) {
    C3dWriteOptions o;
    o.storage = float_storage ? C3dStorage::kFloat : C3dStorage::kInt16;
    const std::string intel = EncodeC3d(t, o);
    const MarkerTrajectories expected = ParseC3d(intel, "intel.c3d");
    for (const int processor : {85, 86}) {
      SCOPED_TRACE(processor);
      C3dInfo info;
      const std::string other = ToProcessor(intel, processor, float_storage);
      const MarkerTrajectories back = ParseC3d(other, "other.c3d", {}, &info);
      EXPECT_EQ(info.processor, processor);
      ExpectSame(expected, back, 1e-9);
      EXPECT_DOUBLE_EQ(info.parameters.at("POINT:RATE").Numbers().at(0), kRate);
      if (processor == 85) {
        // 60.0 as a VAX F float, worked out by hand: 0.9375 × 2^6, exponent 134, words 0x4370 0x0000.
        const size_t rate = FindParameter(other, 1, "RATE") + 2 + 4 + 2 + 2;
        EXPECT_EQ(other.substr(rate, 4), std::string("\x70\x43\x00\x00", 4));
      }
    }
  }
}

TEST(C3d, MalformedFilesAreRefusedWithAReason) {
  const std::string good = EncodeC3d(MakeTrajectories(30, 3));
  const int data_start = U16(good, 16);
  ExpectInputError([] { ParseC3d("", "empty.c3d"); }, "truncated");
  ExpectInputError([&] { ParseC3d(good.substr(0, 300), "short.c3d"); }, "512-byte header");
  std::string b = good;
  b[1] = 0x20;
  ExpectInputError([&] { ParseC3d(b, "key.c3d"); }, "not a C3D file");
  b = good;
  b[0] = 0;
  ExpectInputError([&] { ParseC3d(b, "pointer.c3d"); }, "parameter pointer");
  b = good;
  b[0] = 90;  // past the end
  ExpectInputError([&] { ParseC3d(b, "pointer2.c3d"); }, "truncated");
  b = good;
  b[512 + 3] = 7;
  ExpectInputError([&] { ParseC3d(b, "cpu.c3d"); }, "processor byte");
  // The data section cut before its first frame is whole.
  b = good.substr(0, static_cast<size_t>(data_start - 1) * 512 + 20);
  ExpectInputError([&] { ParseC3d(b, "cut.c3d"); }, "holds 0 whole frames");
  // The header and POINT:USED disagree.
  b = good;
  PutU16(&b, 2, 5);
  ExpectInputError([&] { ParseC3d(b, "count.c3d"); }, "POINT:USED");
  // More points than labels.
  b = good;
  PutU16(&b, 2, 4);
  PutU16(&b, FindParameter(b, 1, "USED") + 2 + 4 + 2 + 2, 4);
  ExpectInputError([&] { ParseC3d(b, "labels.c3d"); }, "POINT:LABELS names 3 points");
  // A parameter pointer beyond the section, a bad type, a zero scale, a zero rate, no POINT group.
  b = good;
  const size_t used = FindParameter(b, 1, "USED");
  PutU16(&b, used + 2 + 4, 0xfff0);
  ExpectInputError([&] { ParseC3d(b, "ptr.c3d"); }, "outside the parameter section");
  b = good;
  b[used + 2 + 4 + 2] = 3;
  ExpectInputError([&] { ParseC3d(b, "type.c3d"); }, "type 3");
  b = good;
  const size_t scale = FindParameter(b, 1, "SCALE") + 2 + 5 + 2 + 2;
  std::memset(&b[scale], 0, 4);
  ExpectInputError([&] { ParseC3d(b, "scale.c3d"); }, "POINT:SCALE");
  b = good;
  std::memset(&b[FindParameter(b, 1, "RATE") + 2 + 4 + 2 + 2], 0, 4);
  ExpectInputError([&] { ParseC3d(b, "rate.c3d"); }, "POINT:RATE");
  b = good;
  b[512 + 4 + 1] = -9;  // the POINT group's id no longer matches its parameters
  ExpectInputError([&] { ParseC3d(b, "group.c3d"); }, "no POINT parameters");
  b = good;
  b[FindParameter(b, 1, "UNITS") + 2 + 5 + 2 + 3] = 'q';
  ExpectInputError([&] { ParseC3d(b, "units.c3d"); }, "units");
}

// As ezc3d reads them where the data is whole: a file cut after frame 12 of the 30 its header
// promises gives those 12 frames and says so; a header whose data start is 0 takes
// POINT:DATA_START's.
TEST(C3d, ShortDataAndAZeroHeaderDataStartAreReadAsFarAsTheyGo) {
  const MarkerTrajectories full = MakeTrajectories(30, 3);
  const std::string good = EncodeC3d(full);
  const int data_start = U16(good, 16);
  const std::string cut = good.substr(0, static_cast<size_t>(data_start - 1) * 512 + 12 * 48 + 20);
  const MarkerTrajectories t = ParseC3d(cut, "cut.c3d");
  ASSERT_EQ(t.frames(), 12);
  ASSERT_EQ(t.notices.size(), 1u);
  EXPECT_NE(t.notices[0].find("cut.c3d: 30 frames"), std::string::npos) << t.notices[0];
  EXPECT_NE(t.notices[0].find("read those 12"), std::string::npos) << t.notices[0];
  for (int f = 0; f < 12; ++f) {
    EXPECT_DOUBLE_EQ(t.time_s[static_cast<size_t>(f)], full.time_s[static_cast<size_t>(f)]);
    for (int j = 0; j < 3; ++j) {
      if (!full.valid[static_cast<size_t>(f)][static_cast<size_t>(j)]) continue;
      EXPECT_TRUE(t.positions_mm[static_cast<size_t>(f)].col(j).isApprox(
          full.positions_mm[static_cast<size_t>(f)].col(j), 1e-5));
    }
  }
  EXPECT_TRUE(ParseC3d(good, "whole.c3d").notices.empty());
  std::string zero = good;
  PutU16(&zero, 16, 0);
  const MarkerTrajectories z = ParseC3d(zero, "zero.c3d");
  EXPECT_EQ(z.frames(), 30);
  EXPECT_TRUE(z.notices.empty());
}

TEST(C3d, AnyTruncationOrByteDamageGivesTrajectoriesOrAnInputError) {
  const std::string good = EncodeC3d(MakeTrajectories(12, 3));
  for (size_t len = 0; len < good.size(); len += 7) {
    try {
      ParseC3d(good.substr(0, len), "cut.c3d");
    } catch (const InputError&) {
    }
  }
  std::mt19937 rng(7);
  std::uniform_int_distribution<size_t> where(0, good.size() - 1);
  std::uniform_int_distribution<int> byte(0, 255);
  int parsed = 0, refused = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    std::string b = good;
    const int edits = 1 + trial % 8;
    for (int e = 0; e < edits; ++e)
      b[trial % 3 == 0 ? 512 + where(rng) % 1024 : where(rng)] = static_cast<char>(byte(rng));
    try {
      const MarkerTrajectories t = ParseC3d(b, "damaged.c3d");
      EXPECT_GT(t.markers(), 0);
      ++parsed;
    } catch (const InputError&) {
      ++refused;
    }
  }
  EXPECT_EQ(parsed + refused, 3000);
  EXPECT_GT(refused, 0);
}

TEST(C3d, RepeatedAndEmptyLabelsBecomeUnique) {
  MarkerTrajectories t = MakeTrajectories(3, 4);
  t.names = {"AAAA", "AAAB", "AAAC", "AAAD"};
  std::string b = EncodeC3d(t);
  const size_t labels = FindParameter(b, 1, "LABELS") + 2 + 6 + 2 + 4;  // name, pointer, type, dims
  b.replace(labels + 4, 4, "AAAA");                                     // the second label repeats the first
  b.replace(labels + 8, 4, "    ");                                     // the third is blank
  const MarkerTrajectories back = ParseC3d(b, "labels.c3d");
  EXPECT_EQ(back.names, (std::vector<std::string>{"AAAA", "AAAA_2", "point_3", "AAAD"}));
}

TEST(TextReaders, RandomDamageGivesTrajectoriesOrAnInputError) {
  const MarkerTrajectories t = MakeTrajectories(10, 3);
  std::mt19937 rng(11);
  const std::string alphabet = "0123456789.,-+eE\t\n\r naNxyz_";
  for (const std::string& good : {EncodeTrc(t), EncodeWideCsv(t)}) {
    std::uniform_int_distribution<size_t> where(0, good.size() - 1);
    std::uniform_int_distribution<size_t> pick(0, alphabet.size() - 1);
    for (int trial = 0; trial < 2000; ++trial) {
      std::string b = good;
      for (int e = 0; e < 1 + trial % 6; ++e) {
        if (b.empty()) break;
        const size_t at = where(rng) % b.size();
        if (trial % 4 == 0) {
          b.erase(at, 1 + at % 5);
        } else {
          b[at] = trial % 3 ? alphabet[pick(rng)] : static_cast<char>(rng() & 0xff);
        }
      }
      try {
        if (good[0] == 'P') {
          ParseTrc(b, "damaged.trc");
        } else {
          ParseWideCsv(b, "damaged.csv");
        }
      } catch (const InputError&) {
      }
    }
  }
}

TEST(Trc, RoundTripWithGaps) {
  const MarkerTrajectories t = MakeTrajectories();
  const std::string text = EncodeTrc(t, "x.trc");
  EXPECT_EQ(text.rfind("PathFileType\t4", 0), 0u);
  const MarkerTrajectories back = ParseTrc(text, "x.trc");
  ExpectSame(t, back, kTextTol);
  const auto dir = TestTempDir();
  WriteTrajectories(t, dir / "a.TRC");
  ExpectSame(t, ReadTrajectories(dir / "a.TRC"), kTextTol);
}

TEST(Trc, CentimetresNanAndShortRowsAreRead) {
  const std::string text =
      "PathFileType\t4\t(X/Y/Z)\tcm.trc\n"
      "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n"
      "100\t100\t3\t2\tcm\t100\t1\t3\n"
      "Frame#\tTime\tA\t\t\tB\t\t\n"
      "\t\tX1\tY1\tZ1\tX2\tY2\tZ2\n"
      "\n"
      "1\t0.00\t1\t2\t3\t4\t5\t6\n"
      "2\t0.01\t1.5\t2\t3\tNaN\tNaN\tNaN\n"
      "3\t0.02\t1\t2\t3\n";
  const MarkerTrajectories t = ParseTrc(text, "cm.trc");
  ASSERT_EQ(t.frames(), 3);
  EXPECT_EQ(t.names, (std::vector<std::string>{"A", "B"}));
  EXPECT_DOUBLE_EQ(t.rate_hz, 100.0);
  EXPECT_NEAR(t.positions_mm[1](0, 0), 15.0, kTextTol);
  EXPECT_NEAR(t.positions_mm[0](2, 1), 60.0, kTextTol);
  EXPECT_FALSE(t.valid[1][1]);
  EXPECT_FALSE(t.valid[2][1]) << "left-off trailing fields are a gap";
}

TEST(Trc, MalformedFilesAreRefusedWithAReason) {
  const std::string good = EncodeTrc(MakeTrajectories(5, 2), "g.trc");
  ExpectInputError([] { ParseTrc("", "e.trc"); }, "not a TRC file");
  ExpectInputError([] { ParseTrc("time,a_x\n", "csv.trc"); }, "PathFileType");
  ExpectInputError([] { ParseTrc("PathFileType\t4\nDataRate\n", "short.trc"); }, "5 header lines");
  auto replace = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    const size_t at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return s.replace(at, from.size(), to);
  };
  ExpectInputError([&] { ParseTrc(replace("NumFrames", "Frames"), "k.trc"); }, "no NumFrames");
  ExpectInputError([&] { ParseTrc(replace("\t5\t2\tmm", "\tfive\t2\tmm"), "n.trc"); }, "NumFrames");
  ExpectInputError([&] { ParseTrc(replace("\t5\t2\tmm", "\t7\t2\tmm"), "t.trc"); }, "truncated");
  ExpectInputError([&] { ParseTrc(replace("\t5\t2\tmm", "\t5\t3\tmm"), "m.trc"); }, "no name for marker 3");
  ExpectInputError([&] { ParseTrc(replace("\t5\t2\tmm", "\t5\t2\tinch"), "u.trc"); }, "inch");
  std::string extra = good;
  extra.insert(extra.size() - 1, "\t99");
  ExpectInputError([&] { ParseTrc(extra, "x.trc"); }, "fields");
  std::string bad = good;
  bad.insert(bad.size() - 1, "x");
  ExpectInputError([&] { ParseTrc(bad, "b.trc"); }, "is not a number");
  ExpectInputError([&] { ParseTrc(replace("\n2\t0.0166", "\n2\t-1"), "o.trc"); }, "does not come after");
}

TEST(WideCsv, RoundTripWithGaps) {
  const MarkerTrajectories t = MakeTrajectories();
  const std::string text = EncodeWideCsv(t);
  EXPECT_EQ(text.rfind("time,forehead_x,forehead_y,forehead_z,M1_x", 0), 0u);
  ExpectSame(t, ParseWideCsv(text, "x.csv"), kTextTol);
  const auto dir = TestTempDir();
  WriteTrajectories(t, dir / "a.csv");
  ExpectSame(t, ReadTrajectories(dir / "a.csv"), kTextTol);
}

TEST(WideCsv, ProcessMarkersCsvWithFrameAndLostColumnsReads) {
  const std::string text =
      "frame,time_s,a_x,a_y,a_z,a_lost,b_x,b_y,b_z,b_lost\n"
      "0,0,1,2,3,0,4,5,6,0\n"
      "1,0.5,1,2,3,1,4,5,6,0\n"
      "2,1.0,1,2,3,0,nan,,6,0\n";
  TrajectoryReadOptions o;
  o.units = "m";
  const MarkerTrajectories t = ParseWideCsv(text, "markers.csv", o);
  EXPECT_DOUBLE_EQ(t.rate_hz, 2.0);
  EXPECT_TRUE(t.valid[0][0]);
  EXPECT_FALSE(t.valid[1][0]) << "_lost = 1";
  EXPECT_FALSE(t.valid[2][1]) << "NaN / blank";
  EXPECT_DOUBLE_EQ(t.positions_mm[0](2, 1), 6000.0);
}

TEST(WideCsv, MalformedFilesAreRefusedWithAReason) {
  ExpectInputError([] { ParseWideCsv("", "e.csv"); }, "empty file");
  ExpectInputError([] { ParseWideCsv("t,a_x,a_y,a_z\n0,1,2,3\n", "t.csv"); }, "column 1 't'");
  ExpectInputError([] { ParseWideCsv("a_x,a_y,a_z\n1,2,3\n", "n.csv"); }, "no time column");
  ExpectInputError([] { ParseWideCsv("time\n0\n1\n", "m.csv"); }, "no marker columns");
  ExpectInputError([] { ParseWideCsv("time,a_x,a_y\n0,1,2\n1,1,2\n", "z.csv"); }, "no a_z column");
  ExpectInputError([] { ParseWideCsv("time,a_x,a_y,a_z,a_x\n0,1,2,3,4\n", "d.csv"); }, "appears twice");
  ExpectInputError([] { ParseWideCsv("time,a_x,a_y,a_z\n0,1,2,3\n1,1,2\n", "f.csv"); }, ":3: 3 fields");
  ExpectInputError([] { ParseWideCsv("time,a_x,a_y,a_z\n0,1,2,3\n1,1,two,3\n", "b.csv"); }, "'two' is not a number");
  ExpectInputError([] { ParseWideCsv("time,a_x,a_y,a_z\n0,1,2,3\n0,1,2,3\n", "o.csv"); }, "does not come after");
  ExpectInputError([] { ParseWideCsv("time,a_x,a_y,a_z\n0,1,2,3\n", "one.csv"); }, "--fps");
  ExpectInputError([] { ParseWideCsv("time,a_x,a_y,a_z\n0,1,2,inf\n1,1,2,3\n", "i.csv"); }, "not a finite number");
  TrajectoryReadOptions o;
  o.rate_hz = 30.0;
  EXPECT_EQ(ParseWideCsv("time,a_x,a_y,a_z\n0,1,2,3\n", "one.csv", o).frames(), 1);
}

TEST(Trajectories, FormatsConvertIntoEachOther) {
  const MarkerTrajectories t = MakeTrajectories();
  const auto dir = TestTempDir();
  WriteTrajectories(t, dir / "a.c3d");
  const MarkerTrajectories c3d = ReadTrajectories(dir / "a.c3d");
  WriteTrajectories(c3d, dir / "b.trc");
  const MarkerTrajectories trc = ReadTrajectories(dir / "b.trc");
  WriteTrajectories(trc, dir / "c.csv");
  ExpectSame(t, ReadTrajectories(dir / "c.csv"), kFloatTol);
  ExpectInputError([&] { ReadTrajectories(dir / "a.bvh"); }, "unknown trajectory format");
  ExpectInputError([&] { ReadTrajectories(dir / "missing.c3d"); }, "missing.c3d");
}

TEST(Trajectories, WritersRefuseWhatTheFormatCannotHold) {
  MarkerTrajectories t = MakeTrajectories(3, 2);
  t.names[1] = "a,b";
  ExpectInputError([&] { EncodeWideCsv(t); }, "comma");
  t.names[1] = "a\tb";
  ExpectInputError([&] { EncodeTrc(t); }, "tab");
  t.names[1] = "forehead";
  ExpectInputError([&] { EncodeC3d(t); }, "appears twice");
  t.names[1] = "ok";
  t.rate_hz = 0.0;
  ExpectInputError([&] { EncodeC3d(t); }, "frame rate");
}

}  // namespace
}  // namespace facecap
