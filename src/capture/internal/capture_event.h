// What a capture worker tells its owner: started, stopped, end of a file source, errors (no
// device, device busy, unplugged mid-capture, unsupported format, write failed) and non-fatal
// notices (controls that could not be set, damaged frames skipped). Plain data, no Qt: the GUI
// turns them into queued signals / status text.
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include "capture/capture_error.h"

namespace facecap {

struct CaptureEvent {
  enum class Type {
    kStarted,           // the source is delivering; message = its description
    kStopped,           // the capture thread has ended; message = statistics
    kEndOfStream,       // a file source delivered its last frame
    kError,             // capture stopped because of `error_kind`
    kNotice,            // something non-fatal worth showing
    kRecordingStarted,  // message = the session folder
    kRecordingStopped,  // message = the writer's summary
    kRecordingFailed,   // recording stopped (error_kind = kWriteFailed); capture goes on
  };
  Type type = Type::kNotice;
  std::optional<CaptureErrorKind> error_kind;
  std::string message;
};

std::string_view CaptureEventTypeName(CaptureEvent::Type type);

}  // namespace facecap
