// Number and sample helpers shared by the TRC and wide-CSV readers, with messages that name the
// file, line and column (lines, fields and trimming: util/csv.h).
#pragma once

#include <string>
#include <vector>

#include "interchange/marker_trajectories.h"
#include "util/csv.h"

namespace facecap::interchange_detail {

bool IsBlank(const std::string& s);
// A sample value: false for an empty field or NaN (a missing sample); throws InputError
// "<source>:<line>: column <c>: '<text>' is not a number" for anything else that is not a number.
bool ParseSample(const std::string& field, const std::string& source, int line, int column, double* value);
// A required finite number.
double ParseNumber(const std::string& field, const std::string& source, int line, const std::string& what);
std::string FormatNumber(double v);  // shortest text that reads back to the same double (≤ 17 digits)
// Frame f's X Y Z per marker, each preceded by `delimiter` (empty fields for a gap), then '\n'.
void AppendSamples(const MarkerTrajectories& t, int f, char delimiter, std::string* out);

}  // namespace facecap::interchange_detail
