// TRC trajectories in and out (interchange/trc.h): round trips with gaps, centimetres and short rows, malformed files.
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

}  // namespace
}  // namespace facecap
