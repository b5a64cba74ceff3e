#include "capture/source_factory.h"

#include <chrono>
#include <optional>

#include "capture/dc1394_stereo_source.h"
#include "capture/image_folder_source.h"
#include "capture/session_reader.h"
#include "capture/session_source.h"
#include "capture/v4l2_stereo_source.h"
#include "capture/video_file_source.h"
#include "util/error.h"

namespace facecap {
namespace {

const char* kForms =
    "expected one of v4l2:DEV,DEV | dc1394 | dc1394:GUID,GUID | session:FOLDER | "
    "images:LEFT_FOLDER,RIGHT_FOLDER | videos:LEFT_FILE,RIGHT_FILE";

std::uint64_t ParseGuid(const std::string& text, const std::string& spec) {
  try {
    std::size_t used = 0;
    const std::uint64_t g = std::stoull(text, &used, 0);
    if (used == text.size()) return g;
  } catch (const std::exception&) {
  }
  throw InputError("source \"" + spec + "\": \"" + text + "\" is not a camera GUID (e.g. 0x0814436100a3b2c1)");
}

}  // namespace

SourceSpec SourceSpec::Parse(const std::string& text) {
  SourceSpec spec;
  const auto colon = text.find(':');
  const std::string kind = text.substr(0, colon);
  const std::string rest = colon == std::string::npos ? "" : text.substr(colon + 1);
  std::string a = rest;
  std::string b;
  if (const auto comma = rest.find(','); comma != std::string::npos) {
    a = rest.substr(0, comma);
    b = rest.substr(comma + 1);
  }
  auto need_two = [&] {
    if (a.empty() || b.empty()) throw InputError("source \"" + text + "\": needs two items, left,right; " + kForms);
  };
  if (kind == "v4l2") {
    spec.kind = Kind::kV4l2;
    need_two();
  } else if (kind == "dc1394") {
    spec.kind = Kind::kDc1394;
    if (!rest.empty()) {
      need_two();
      ParseGuid(a, text);
      ParseGuid(b, text);
    }
  } else if (kind == "session") {
    spec.kind = Kind::kSession;
    a = rest;
    b.clear();
    if (a.empty()) throw InputError("source \"" + text + "\": needs the session folder; " + kForms);
  } else if (kind == "images") {
    spec.kind = Kind::kImages;
    need_two();
  } else if (kind == "videos") {
    spec.kind = Kind::kVideos;
    need_two();
  } else {
    throw InputError("source \"" + text + "\": unknown kind \"" + kind + "\"; " + kForms);
  }
  spec.left = a;
  spec.right = b;
  return spec;
}

std::unique_ptr<StereoSource> OpenStereoSource(const SourceSpec& spec) {
  if (spec.right_offset_ms != 0.0 && spec.kind != SourceSpec::Kind::kVideos) {
    throw InputError("an offset between the cameras (--offset-ms) applies to two videos only");
  }
  switch (spec.kind) {
    case SourceSpec::Kind::kV4l2: {
      V4l2Camera::Options o;
      o.width = spec.width;
      o.height = spec.height;
      o.fps = spec.fps;
      return MakeV4l2StereoSource(spec.left, spec.right, o);
    }
    case SourceSpec::Kind::kDc1394: {
      if (spec.width != 640 || spec.height != 480) {
        throw InputError("dc1394 source: only 640x480 is supported, asked for " + std::to_string(spec.width) + "x" +
                         std::to_string(spec.height));
      }
      Dc1394Options o;
      o.fps = spec.fps;
      if (!spec.left.empty()) o.left_guid = ParseGuid(spec.left, spec.left);
      if (!spec.right.empty()) o.right_guid = ParseGuid(spec.right, spec.right);
      return MakeDc1394StereoSource(o);
    }
    case SourceSpec::Kind::kSession: {
      SessionSource::Options o;
      o.realtime = spec.realtime;
      o.loop = spec.loop;
      return std::make_unique<SessionSource>(spec.left, o);
    }
    case SourceSpec::Kind::kImages: {
      ImageFolderSource::Options o;
      o.fps = spec.fps;
      o.loop = spec.loop;
      return std::make_unique<ImageFolderSource>(spec.left, spec.right, o);
    }
    case SourceSpec::Kind::kVideos:
      return std::make_unique<VideoFileSource>(spec.left, spec.right, spec.right_offset_ms);
  }
  throw InputError("OpenStereoSource: unknown source kind");
}

std::unique_ptr<IndexedStereoSource> OpenSeekableRecording(const SourceSpec& spec, bool loop) {
  IndexedStereoSource::Options pacing;
  pacing.loop = loop;
  SourceInfo info;
  switch (spec.kind) {
    case SourceSpec::Kind::kSession: {
      auto reader = std::make_shared<SessionReader>(spec.left);
      const SessionMetadata& meta = reader->metadata();
      info.kind = "session";
      info.description = "session " + spec.left;
      info.width = meta.width;
      info.height = meta.height;
      info.format = meta.pixel_format;
      pacing.fps = meta.fps > 0.0 ? meta.fps : 30.0;
      return std::make_unique<IndexedStereoSource>(
          static_cast<std::int64_t>(reader->size()),
          [reader](std::int64_t i, StereoFrame* f) {
            std::string problem;
            if (!reader->ReadInto(static_cast<std::size_t>(i), *f, &problem)) throw InputError(problem);
            return true;
          },
          info, pacing);
    }
    case SourceSpec::Kind::kImages: {
      ImageFolderSource::Options o;
      o.fps = spec.fps;
      auto folders = std::make_shared<ImageFolderSource>(spec.left, spec.right, o);
      folders->Read(0);  // the image size, for the recording's description
      info = folders->Info();
      pacing.fps = spec.fps;
      return std::make_unique<IndexedStereoSource>(
          static_cast<std::int64_t>(folders->size()),
          [folders](std::int64_t i, StereoFrame* f) {
            *f = folders->Read(static_cast<std::size_t>(i));
            return true;
          },
          info, pacing);
    }
    case SourceSpec::Kind::kVideos: {
      auto videos = std::make_shared<VideoFileSource>(spec.left, spec.right, spec.right_offset_ms);
      videos->Start();
      info = videos->Info();
      if (info.frame_count <= 0) return nullptr;
      pacing.fps = info.fps;
      // Decoding runs on: only a jump (a seek, or the start over after the last pair) repositions
      // the files.
      auto next = std::make_shared<std::int64_t>(0);
      return std::make_unique<IndexedStereoSource>(
          info.frame_count,
          [videos, next](std::int64_t i, StereoFrame* f) {
            if (i != *next && !videos->SeekPair(i)) {
              throw InputError("the videos cannot be positioned at pair " + std::to_string(i));
            }
            *next = i + 1;
            std::optional<StereoFrame> frame = videos->Next(std::chrono::milliseconds(0));
            if (!frame) {
              std::string why = "a video ended";
              for (const std::string& n : videos->TakeNotices()) why = n;
              *next = -1;  // reposition on the next call
              throw InputError(why);
            }
            *f = std::move(*frame);
            return true;
          },
          info, pacing);
    }
    case SourceSpec::Kind::kV4l2:
    case SourceSpec::Kind::kDc1394:
      return nullptr;
  }
  return nullptr;
}

}  // namespace facecap
