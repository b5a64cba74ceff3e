// Marker trajectories across formats: C3D, TRC and wide CSV converted into each other, writers refusing
// what a format cannot hold, and randomly damaged text files (an InputError or trajectories, never a
// crash). Each format's own tests are in c3d_test.cpp, trc_test.cpp and wide_csv_test.cpp.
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
