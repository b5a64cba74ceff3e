// The one exception type of the capture layer: what went wrong with a camera, a file source or a
// recording, with a kind the worker and the GUI can act on (offer "retry", "pick another
// device", "free disk space") and a message that names the device or file and what to do.
#pragma once

#include <string>
#include <string_view>

#include "util/error.h"

namespace facecap {

enum class CaptureErrorKind {
  kNoDevice,           // the device / camera / file does not exist
  kDeviceBusy,         // another program holds it (EBUSY)
  kPermissionDenied,   // EACCES / EPERM
  kUnplugged,          // it vanished while streaming (ENODEV, bus reset)
  kUnsupportedFormat,  // it cannot deliver the requested size / pixel format / rate
  kDriverError,        // any other failure of the driver or library
  kWriteFailed,        // recording could not be written (ENOSPC, EIO, ...)
};
std::string_view CaptureErrorKindName(CaptureErrorKind kind);

// An InputError (bad or missing input, docs/style.md "Errors") with a kind.
class CaptureError : public InputError {
 public:
  CaptureError(CaptureErrorKind kind, const std::string& message) : InputError(message), kind_(kind) {}
  CaptureErrorKind kind() const { return kind_; }

 private:
  CaptureErrorKind kind_;
};

}  // namespace facecap
