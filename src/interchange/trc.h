// TRC (Motion Analysis "PathFileType 4", as OpenSim reads it): tab-separated text with a
// three-line file header (DataRate, CameraRate, NumFrames, NumMarkers, Units, OrigDataRate,
// OrigDataStartFrame, OrigNumFrames), a marker-name line (`Frame#  Time  NAME  <tab><tab> …`),
// an X1 Y1 Z1 … line, then one row per frame: frame number, time, X Y Z per marker. A missing
// sample is empty fields (or NaN); trailing empty fields may be left off.
#pragma once

#include <filesystem>
#include <string>

#include "interchange/marker_trajectories.h"

namespace facecap {

MarkerTrajectories ReadTrc(const std::filesystem::path& path, const TrajectoryReadOptions& options = {});
MarkerTrajectories ParseTrc(const std::string& text, const std::string& source,
                            const TrajectoryReadOptions& options = {});
std::string EncodeTrc(const MarkerTrajectories& trajectories, const std::string& file_name = "markers.trc");
void WriteTrc(const MarkerTrajectories& trajectories, const std::filesystem::path& path);

}  // namespace facecap
