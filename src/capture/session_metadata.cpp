#include "capture/session_metadata.h"

#include "util/error.h"
#include "util/file_util.h"

namespace facecap {

std::optional<PixelFormat> PixelFormatFromName(std::string_view name) {
  for (PixelFormat f : {PixelFormat::kYuyv, PixelFormat::kUyvy, PixelFormat::kBgr, PixelFormat::kGrey}) {
    if (PixelFormatName(f) == name) return f;
  }
  return std::nullopt;
}

Json SessionMetadata::ToJson() const {
  Json cams = Json::array();
  for (const auto& c : cameras) cams.push_back({{"name", c.name}, {"device", c.device}});
  Json recording = {{"complete", complete}};
  if (frame_count) recording["frames"] = *frame_count;
  if (!end_reason.empty()) recording["end_reason"] = end_reason;
  return Json{
      {"format", "facecap.session"},
      {"version", kVersion},
      {"software_version", software_version},
      {"created_utc", created_utc},
      {"source", source},
      {"cameras", cams},
      {"image", {{"width", width}, {"height", height}, {"pixel_format", std::string(PixelFormatName(pixel_format))}}},
      {"fps", fps},
      {"calibration", calibration},
      {"template", marker_template},
      {"files",
       {{"frames", SessionFiles::kFrames},
        {"index", SessionFiles::kIndex},
        {"markers", SessionFiles::kMarkers},
        {"dofs", SessionFiles::kDofs},
        {"script", SessionFiles::kScript}}},
      {"recording", recording},
      {"extra", extra}};
}

SessionMetadata SessionMetadata::FromJson(const Json& doc, const std::string& source) {
  CheckFormat(doc, "facecap.session", kVersion, source);
  SessionMetadata m;
  m.software_version = GetStringOr(doc, "software_version", "", source);
  m.created_utc = GetStringOr(doc, "created_utc", "", source);
  m.source = GetStringOr(doc, "source", "", source);
  const Json& cams = Field(doc, "cameras", source);
  if (!cams.is_array() || cams.size() != 2) {
    throw InputError(source + ": cameras: expected an array of 2 cameras (left, right)");
  }
  m.cameras.clear();
  for (std::size_t i = 0; i < cams.size(); ++i) {
    const std::string where = source + ": cameras[" + std::to_string(i) + "]";
    m.cameras.push_back({GetString(cams[i], "name", where), GetStringOr(cams[i], "device", "", where)});
  }
  const std::string iw = source + ": image";
  const Json& image = Field(doc, "image", source);
  m.width = GetInt(image, "width", iw);
  m.height = GetInt(image, "height", iw);
  if (m.width <= 0 || m.height <= 0) throw InputError(iw + ": width and height must be > 0");
  const std::string pf = GetString(image, "pixel_format", iw);
  const auto format = PixelFormatFromName(pf);
  if (!format) throw InputError(iw + ".pixel_format: \"" + pf + "\" is not one of YUYV, UYVY, BGR, GREY");
  m.pixel_format = *format;
  m.fps = GetNumber(doc, "fps", source);
  if (!(m.fps > 0.0)) throw InputError(source + ": fps: must be > 0");
  m.calibration = GetStringOr(doc, "calibration", "", source);
  m.marker_template = GetStringOr(doc, "template", "", source);
  if (HasField(doc, "recording")) {
    const Json& r = doc["recording"];
    const std::string rw = source + ": recording";
    if (HasField(r, "complete")) {
      if (!r["complete"].is_boolean()) throw InputError(rw + ".complete: expected true or false");
      m.complete = r["complete"].get<bool>();
    }
    if (HasField(r, "frames")) {
      if (!r["frames"].is_number_unsigned()) throw InputError(rw + ".frames: expected a count");
      m.frame_count = r["frames"].get<std::uint64_t>();
    }
    m.end_reason = GetStringOr(r, "end_reason", "", rw);
  }
  if (HasField(doc, "extra")) m.extra = doc["extra"];
  return m;
}

SessionMetadata MetadataForRecording(const SourceInfo& info, const Image* first_left, double fps_if_unknown,
                                     bool calibrated) {
  SessionMetadata meta;
  meta.source = info.description;
  if (info.cameras.size() == 2) meta.cameras = {{"left", info.cameras[0]}, {"right", info.cameras[1]}};
  meta.width = first_left ? first_left->width : info.width;
  meta.height = first_left ? first_left->height : info.height;
  meta.pixel_format = first_left ? first_left->format : info.format;
  meta.fps = info.fps > 0.0 ? info.fps : fps_if_unknown;
  if (calibrated) meta.calibration = "calib.yml";
  return meta;
}

SessionMetadata ReadSessionMetadata(const std::filesystem::path& folder) {
  const std::filesystem::path path = folder / SessionFiles::kMetadata;
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    throw InputError(folder.string() + ": not a facecap session (no " + SessionFiles::kMetadata +
                     "); choose a session folder recorded by facecap");
  }
  return SessionMetadata::FromJson(ParseJson(ReadTextFile(path), path.string()), path.string());
}

void WriteSessionMetadata(const std::filesystem::path& folder, const SessionMetadata& m) {
  WriteFileAtomic(folder / SessionFiles::kMetadata, m.ToJson().dump(2) + "\n");
}

}  // namespace facecap
