#include "capture/capture_error.h"

namespace facecap {

std::string_view CaptureErrorKindName(CaptureErrorKind kind) {
  switch (kind) {
    case CaptureErrorKind::kNoDevice:
      return "no device";
    case CaptureErrorKind::kDeviceBusy:
      return "device busy";
    case CaptureErrorKind::kPermissionDenied:
      return "permission denied";
    case CaptureErrorKind::kUnplugged:
      return "unplugged";
    case CaptureErrorKind::kUnsupportedFormat:
      return "unsupported format";
    case CaptureErrorKind::kDriverError:
      return "driver error";
    case CaptureErrorKind::kWriteFailed:
      return "write failed";
  }
  return "unknown";
}

}  // namespace facecap
