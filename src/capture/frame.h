// Frames as the capture layer delivers them: one camera image in its native pixel format, and a
// synchronised stereo pair with timing. Everything downstream (tracking, recording, the GUI)
// takes these types.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace facecap {

// YUYV (Y0 U Y1 V) and UYVY (U Y0 V Y1) are the cameras' native 4:2:2 formats, 2 bytes a pixel;
// BGR 3 bytes a pixel; grey 1.
enum class PixelFormat : std::uint8_t { kYuyv, kUyvy, kBgr, kGrey };
std::string_view PixelFormatName(PixelFormat format);
int BytesPerPixel(PixelFormat format);

struct Image {
  int width = 0;
  int height = 0;
  PixelFormat format = PixelFormat::kYuyv;
  int stride = 0;                  // bytes per row (≥ width × BytesPerPixel)
  std::vector<std::uint8_t> data;  // stride × height bytes

  Image() = default;
  Image(int w, int h, PixelFormat f);
  bool empty() const { return width == 0 || height == 0; }
  std::uint8_t* row(int y) { return data.data() + static_cast<size_t>(y) * stride; }
  const std::uint8_t* row(int y) const { return data.data() + static_cast<size_t>(y) * stride; }
};

// One frame of one camera.
struct CameraFrame {
  Image image;
  std::int64_t timestamp_ns = 0;  // the driver's capture time where it gives one, else arrival
  std::uint64_t sequence = 0;     // the camera's own frame counter
};

// A synchronised stereo pair.
struct StereoFrame {
  CameraFrame left;
  CameraFrame right;
  std::uint64_t sequence = 0;  // the pair's index in its stream
  std::int64_t timestamp_ns() const { return (left.timestamp_ns + right.timestamp_ns) / 2; }
  std::int64_t skew_ns() const { return right.timestamp_ns - left.timestamp_ns; }
};

}  // namespace facecap
