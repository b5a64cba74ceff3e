// Builds a StereoSource from a short description, for the CLI, the GUI's source picker and
// tests:
//   v4l2:/dev/video0,/dev/video2     two V4L2 cameras
//   dc1394                           the first two IEEE-1394 cameras on the bus
//   dc1394:0x0814436100a3b2c1,0x…    two IEEE-1394 cameras by GUID
//   session:/path/to/session         a recorded session
//   images:/path/left,/path/right    two folders of images
//   videos:/path/left.avi,/path/right.avi   two video files
#pragma once

#include <memory>
#include <string>

#include "capture/indexed_source.h"
#include "capture/stereo_source.h"

namespace facecap {

struct SourceSpec {
  enum class Kind { kV4l2, kDc1394, kSession, kImages, kVideos };
  Kind kind = Kind::kSession;
  std::string left;  // device / GUID / folder / file; the session folder for kSession
  std::string right;
  int width = 640;  // live cameras
  int height = 480;
  double fps = 30.0;      // live cameras and image folders
  bool realtime = false;  // sessions: pace by recorded time
  bool loop = false;      // file sources
  // videos: the right video started this many ms after the left (VideoFileSource); not part of
  // the text form (the CLI's --offset-ms).
  double right_offset_ms = 0.0;

  // Throws InputError quoting `text` and listing the accepted forms.
  static SourceSpec Parse(const std::string& text);
};

// Nothing is opened for live sources until Start(); file sources check their files now
// (InputError naming the file).
std::unique_ptr<StereoSource> OpenStereoSource(const SourceSpec& spec);

// A recording (a session, two image folders, two videos) as a paced, seekable source, at the
// recording's own rate, starting over after its last frame when `loop` (the GUI's replay with a
// timeline). Null for live cameras, and for videos whose length the container does not give.
// Throws InputError as OpenStereoSource does.
std::unique_ptr<IndexedStereoSource> OpenSeekableRecording(const SourceSpec& spec, bool loop = true);

}  // namespace facecap
