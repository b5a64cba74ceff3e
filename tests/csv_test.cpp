// util/csv.h: point lists and headed tables, their round trips and their messages.
#include <gtest/gtest.h>

#include <functional>
#include <string>

#include "test_faces.h"
#include "util/csv.h"
#include "util/error.h"

namespace facecap {
namespace {

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(CsvTable, ReadsColumnsRowsAndNumbersWithTheirLines) {
  const CsvTable t = ParseCsvTable("frame,time_s,nearest\n\n0, 0.5 ,happiness\r\n1,1e-3,neutral\n", "e.csv");
  ASSERT_EQ(t.columns, (std::vector<std::string>{"frame", "time_s", "nearest"}));
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.lines, (std::vector<int>{3, 4}));
  EXPECT_EQ(t.Column("time_s"), 1);
  EXPECT_EQ(t.Column("margin"), -1);
  EXPECT_DOUBLE_EQ(t.Number(0, 1), 0.5);
  EXPECT_DOUBLE_EQ(t.Number(1, 1), 1e-3);
  EXPECT_EQ(t.rows[0][2], "happiness");
  EXPECT_NE(ErrorOf([&] { t.Number(1, 2); }).find("e.csv:4: column 'nearest': 'neutral' is not a finite number"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] { t.RequireColumn("margin"); }).find("e.csv: no 'margin' column"), std::string::npos);
}

TEST(CsvTable, RefusesEmptyTextsRaggedRowsAndNonFiniteNumbers) {
  EXPECT_NE(ErrorOf([] { ParseCsvTable(" \n\n", "a.csv"); }).find("a.csv: empty file"), std::string::npos);
  EXPECT_NE(ErrorOf([] { ParseCsvTable("a,b\n1,2\n3\n", "b.csv"); }).find("b.csv:3: expected 2 fields"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] { ParseCsvTable("a,b\n1,2,\n", "c.csv"); }).find("found 3"), std::string::npos);
  const CsvTable t = ParseCsvTable("a,b\nnan,inf\n,x1\n", "d.csv");
  EXPECT_NE(ErrorOf([&] { t.Number(0, 0); }).find("'nan' is not a finite number"), std::string::npos);
  EXPECT_NE(ErrorOf([&] { t.Number(0, 1); }).find("'inf'"), std::string::npos);
  EXPECT_NE(ErrorOf([&] { t.Number(1, 0); }).find("d.csv:3: column 'a': ''"), std::string::npos);
  EXPECT_FALSE(ErrorOf([&] { t.Number(1, 1); }).empty());
}

TEST(CsvTable, ReadsAFileAndNamesAMissingOne) {
  const std::filesystem::path dir = TestTempDir();
  EXPECT_NE(ErrorOf([&] { ReadCsvTable(dir / "none.csv"); }).find("none.csv"), std::string::npos);
  WritePointsCsv(Eigen::Matrix3Xd::Identity(3, 3), dir / "p.csv");
  const CsvTable t = ReadCsvTable(dir / "p.csv");
  EXPECT_EQ(t.columns, (std::vector<std::string>{"x", "y", "z"}));
  ASSERT_EQ(t.rows.size(), 3u);
  EXPECT_DOUBLE_EQ(t.Number(1, 1), 1.0);
  EXPECT_EQ(t.source, (dir / "p.csv").string());
}

TEST(PointsCsv, RoundTripsAndSkipsAHeaderButNotABadRow) {
  const std::filesystem::path dir = TestTempDir();
  Eigen::Matrix3Xd p(3, 2);
  p << 1.0 / 3.0, -2, 1e-17, 4, 5.5, 6;
  WritePointsCsv(p, dir / "p.csv");
  EXPECT_EQ(ReadPointsCsv(dir / "p.csv").points, p);
  const NamedPoints named = ParsePointsCsv("name,x,y,z\nchin,1,2,3\n", "n.csv", true);
  EXPECT_EQ(named.names, (std::vector<std::string>{"chin"}));
  EXPECT_NE(ErrorOf([] { ParsePointsCsv("x,y,z\n1,2,3\n1,2\n", "q.csv", false); }).find("q.csv:3"), std::string::npos);
  EXPECT_NE(ErrorOf([] { ParsePointsCsv("1,nan,3\n", "r.csv", false); }).find("NaN"), std::string::npos);
  EXPECT_NE(ErrorOf([] { ParsePointsCsv("x,y,z\n", "s.csv", false); }).find("no points"), std::string::npos);
}

// facecap's one number reader: whole texts only, one '+' allowed, no hex, and what went wrong.
TEST(NumberText, ReadsWholeNumbersAndSaysWhyOthersAreNot) {
  double x = 0.0;
  EXPECT_EQ(ReadDouble(" 1.5 ", &x), NumberText::kNumber);
  EXPECT_EQ(x, 1.5);
  EXPECT_EQ(ReadDouble("+2e3", &x), NumberText::kNumber);
  EXPECT_EQ(x, 2000.0);
  EXPECT_EQ(ReadDouble("-0.25", &x), NumberText::kNumber);
  for (const char* bad : {"", "+", "+-1", "++1", "1.5x", "0x10", "1 2", "abc"}) {
    EXPECT_EQ(ReadDouble(bad, &x), NumberText::kNotANumber) << bad;
    EXPECT_FALSE(ParseDouble(bad, &x)) << bad;
  }
  EXPECT_EQ(ReadDouble("1e400", &x), NumberText::kOutOfRange);
  for (const char* special : {"nan", "inf", "-Infinity"}) {
    EXPECT_EQ(ReadDouble(special, &x), NumberText::kNotFinite) << special;
    EXPECT_TRUE(ParseDouble(special, &x)) << "the caller decides about " << special;
  }
  int n = 0;
  EXPECT_TRUE(ParseInt(" 42", &n));
  EXPECT_EQ(n, 42);
  EXPECT_TRUE(ParseInt("+7", &n));
  EXPECT_EQ(n, 7);
  EXPECT_TRUE(ParseInt("-3", &n));
  EXPECT_EQ(n, -3);
  for (const char* bad : {"", "1.5", "9x6", "+-1", "99999999999", "0x10"}) EXPECT_FALSE(ParseInt(bad, &n)) << bad;
}

}  // namespace
}  // namespace facecap
