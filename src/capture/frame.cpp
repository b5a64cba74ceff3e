#include "capture/frame.h"

#include "util/error.h"

namespace facecap {

std::string_view PixelFormatName(PixelFormat format) {
  switch (format) {
    case PixelFormat::kYuyv:
      return "YUYV";
    case PixelFormat::kUyvy:
      return "UYVY";
    case PixelFormat::kBgr:
      return "BGR";
    case PixelFormat::kGrey:
      return "GREY";
  }
  return "unknown";
}

int BytesPerPixel(PixelFormat format) {
  switch (format) {
    case PixelFormat::kYuyv:
    case PixelFormat::kUyvy:
      return 2;
    case PixelFormat::kBgr:
      return 3;
    case PixelFormat::kGrey:
      return 1;
  }
  return 1;
}

Image::Image(int w, int h, PixelFormat f) : width(w), height(h), format(f) {
  if (w <= 0 || h <= 0 || w > 16384 || h > 16384) {
    throw InputError("image size " + std::to_string(w) + "x" + std::to_string(h) + " is out of range");
  }
  if ((f == PixelFormat::kYuyv || f == PixelFormat::kUyvy) && w % 2 != 0) {
    throw InputError("a 4:2:2 image needs an even width, got " + std::to_string(w));
  }
  stride = w * BytesPerPixel(f);
  data.assign(static_cast<size_t>(stride) * h, 0);
}

}  // namespace facecap
