// Wide CSV marker trajectories: a header `time, NAME_x, NAME_y, NAME_z, …` and one row per frame;
// an empty or NaN field is a missing sample. On read the time column may be called `time` or
// `time_s` and be preceded by a `frame` column, and each marker may carry a `NAME_lost` column
// (1 = missing) — so `facecap-cli process`'s markers.csv reads as it is. Units are mm unless the
// caller says otherwise; the rate is the median time step unless given.
#pragma once

#include <filesystem>
#include <string>

#include "interchange/marker_trajectories.h"

namespace facecap {

MarkerTrajectories ReadWideCsv(const std::filesystem::path& path, const TrajectoryReadOptions& options = {});
MarkerTrajectories ParseWideCsv(const std::string& text, const std::string& source,
                                const TrajectoryReadOptions& options = {});
std::string EncodeWideCsv(const MarkerTrajectories& trajectories);
void WriteWideCsv(const MarkerTrajectories& trajectories, const std::filesystem::path& path);

}  // namespace facecap
