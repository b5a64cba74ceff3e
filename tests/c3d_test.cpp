// C3D trajectories in and out (interchange/c3d.h): round trips, a file read back field by field from its bytes, DEC and
// MIPS files, malformed and damaged files.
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
#include "test_trajectories.h"
#include "util/error.h"

namespace facecap {
namespace {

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

}  // namespace
}  // namespace facecap
