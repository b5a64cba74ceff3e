// Wide CSV trajectories in and out (interchange/wide_csv.h): round trips with gaps, the process markers CSV, malformed
// files.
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

}  // namespace
}  // namespace facecap
