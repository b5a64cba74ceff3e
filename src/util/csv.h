// CSV files: point lists (three columns x,y,z per row, an optional header line — a first line
// whose fields are not all numbers — and an optional leading name column for named points), and
// tables with a header of column names (dofs.csv, expression.csv, …). facecap never quotes a
// field, so neither reader takes quotes; fields are trimmed of spaces.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <filesystem>
#include <string>
#include <vector>

namespace facecap {

struct NamedPoints {
  std::vector<std::string> names;  // empty strings where the file has no name column
  Eigen::Matrix3Xd points;
};

// Reads x,y,z rows (or name,x,y,z when `allow_names`); throws InputError "<file>:<line>: …" for
// a wrong column count, a bad number, NaN/Inf, or an empty file.
NamedPoints ReadPointsCsv(const std::filesystem::path& path, bool allow_names = false);
NamedPoints ParsePointsCsv(const std::string& text, const std::string& source, bool allow_names);
void WritePointsCsv(const Eigen::Matrix3Xd& points, const std::filesystem::path& path,
                    const std::vector<std::string>& header = {"x", "y", "z"});

// Text helpers of every CSV-like reader (here and interchange/'s TRC and wide CSV).
// Lines without their '\n' / "\r\n".
std::vector<std::string> SplitLines(const std::string& text);
// The fields between delimiters, as they are ("a,,b," gives "a", "", "b", "").
std::vector<std::string> SplitFields(const std::string& line, char delimiter);
std::string Trim(const std::string& s);  // spaces, tabs and '\r' at both ends
// facecap's one reader of numbers in text (files and command-line values alike): the whole text,
// trimmed, read by std::from_chars, with one leading '+' allowed (not "+-1" or "++1"), no hex.
enum class NumberText { kNumber, kNotANumber, kOutOfRange, kNotFinite };
NumberText ReadDouble(const std::string& text, double* value);  // kNotFinite: "nan", "inf" read
// ReadDouble's kNumber or kNotFinite (the caller decides about NaN and infinities).
bool ParseDouble(const std::string& text, double* value);
// The whole text, trimmed, an integer within int's range (one leading '+' allowed).
bool ParseInt(const std::string& text, int* value);

// A table: its first non-blank line names the columns, each later non-blank line is a row of as
// many fields (an InputError "<source>:<line>: expected N fields, found M" otherwise).
struct CsvTable {
  std::string source;  // for messages (the path for ReadCsvTable)
  std::vector<std::string> columns;
  std::vector<std::vector<std::string>> rows;
  std::vector<int> lines;  // each row's 1-based line in the file

  int Column(const std::string& name) const;  // −1 when absent
  // Column(name), or an InputError naming the source and the column it lacks.
  int RequireColumn(const std::string& name) const;
  // rows[row][column] as a finite number; InputError "<source>:<line>: column '<name>': '<text>'
  // is not a finite number" otherwise.
  double Number(std::size_t row, int column) const;
};
// InputError for an empty text (no header) as for a bad row.
CsvTable ParseCsvTable(const std::string& text, const std::string& source);
CsvTable ReadCsvTable(const std::filesystem::path& path);

// A pose per row: `frame,time_s,r00,…,r22,tx,ty,tz` (a rotation row-major and a translation;
// head_pose.csv, head_pose_truth.csv). InputError naming the line for a matrix that is not a
// rotation.
struct PoseTable {
  std::vector<long> frames;
  std::vector<double> times;
  std::vector<Eigen::Isometry3d> poses;
};
PoseTable ReadPoseTable(const std::filesystem::path& path);

}  // namespace facecap
