// A recorded session's folder and its session.json ("format": "facecap.session", version 1).
//
//   <session>/session.json   this metadata (written atomically at the start, rewritten at close)
//   <session>/frames.bin     raw stereo frames, append-only with per-record CRCs (session_record.h)
//   <session>/frames.idx     byte offsets of the records; rebuildable from frames.bin
//   <session>/markers.csv, dofs.csv, script.fcs   written later by tracking / the pipeline
//   <session>/<calibration>, <template>           optional copies or names of the rig files
//
// Paths inside session.json are relative to the session folder.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "capture/frame.h"
#include "capture/stereo_source.h"
#include "util/json_util.h"

namespace facecap {

struct SessionFiles {
  static constexpr const char* kMetadata = "session.json";
  static constexpr const char* kFrames = "frames.bin";
  static constexpr const char* kIndex = "frames.idx";
  static constexpr const char* kMarkers = "markers.csv";
  static constexpr const char* kDofs = "dofs.csv";
  static constexpr const char* kScript = "script.fcs";
};

struct SessionCamera {
  std::string name;    // "left", "right"
  std::string device;  // "/dev/video0", "1394:0x…", a file
};

struct SessionMetadata {
  static constexpr int kVersion = 1;
  std::string software_version;  // facecap version that recorded it (set by the writer)
  std::string created_utc;       // ISO 8601, set by the writer
  std::string source;            // SourceInfo::description of what was recorded
  std::vector<SessionCamera> cameras = {{"left", ""}, {"right", ""}};
  int width = 640;
  int height = 480;
  PixelFormat pixel_format = PixelFormat::kYuyv;
  double fps = 30.0;
  std::string calibration;      // file name of the stereo calibration, "" if none
  std::string marker_template;  // file name of the marker template, "" if none
  // Written at close; absent (nullopt / false) in a session whose recorder was killed.
  bool complete = false;
  std::optional<std::uint64_t> frame_count;
  std::string end_reason;       // "" or the error that ended the recording
  Json extra = Json::object();  // free-form: capture statistics, notes

  Json ToJson() const;
  // Throws InputError "<source>: <field>: …".
  static SessionMetadata FromJson(const Json& doc, const std::string& source);
};

SessionMetadata ReadSessionMetadata(const std::filesystem::path& session_folder);
// What a recording of `info` says about itself: the source's description and cameras, the image
// size and format of `first_left` (the first frame's left image, when at hand; else the source's
// own), its frame rate (`fps_if_unknown` when the source gives none), and "calib.yml" as its
// calibration when `calibrated`.
SessionMetadata MetadataForRecording(const SourceInfo& info, const Image* first_left, double fps_if_unknown,
                                     bool calibrated);
// Atomic (util WriteFileAtomic).
void WriteSessionMetadata(const std::filesystem::path& session_folder, const SessionMetadata& m);

// PixelFormat by its PixelFormatName ("YUYV", …); nullopt when unknown.
std::optional<PixelFormat> PixelFormatFromName(std::string_view name);

}  // namespace facecap
