#include "capture/v4l2_devices.h"

#include <fcntl.h>
#include <linux/videodev2.h>

#include <cerrno>
#include <cstring>

namespace facecap {

bool V4l2FormatInfo::Offers(int width, int height) const {
  if (stepwise && sizes.size() == 2) {
    return width >= sizes[0].width && width <= sizes[1].width && height >= sizes[0].height && height <= sizes[1].height;
  }
  if (sizes.empty()) return true;  // not enumerable: let VIDIOC_S_FMT decide
  for (const auto& s : sizes) {
    if (s.width == width && s.height == height) return true;
  }
  return false;
}

std::string FourccName(std::uint32_t fourcc) {
  std::string s;
  for (int k = 0; k < 4; ++k) {
    const char c = static_cast<char>((fourcc >> (8 * k)) & 0xFFU);
    s += (c >= 32 && c < 127) ? c : '?';
  }
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

namespace {

std::vector<double> QueryRates(V4l2DeviceOps& ops, int fd, std::uint32_t fourcc, int w, int h) {
  std::vector<double> rates;
  for (std::uint32_t i = 0;; ++i) {
    v4l2_frmivalenum iv{};
    iv.index = i;
    iv.pixel_format = fourcc;
    iv.width = static_cast<std::uint32_t>(w);
    iv.height = static_cast<std::uint32_t>(h);
    if (ops.Ioctl(fd, VIDIOC_ENUM_FRAMEINTERVALS, &iv) != 0) break;
    if (iv.type != V4L2_FRMIVAL_TYPE_DISCRETE) break;
    if (iv.discrete.numerator > 0) {
      rates.push_back(static_cast<double>(iv.discrete.denominator) / iv.discrete.numerator);
    }
  }
  return rates;
}

}  // namespace

std::vector<V4l2FormatInfo> QueryV4l2Formats(V4l2DeviceOps& ops, int fd) {
  std::vector<V4l2FormatInfo> formats;
  for (std::uint32_t i = 0; i < 64; ++i) {
    v4l2_fmtdesc desc{};
    desc.index = i;
    desc.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (ops.Ioctl(fd, VIDIOC_ENUM_FMT, &desc) != 0) break;  // EINVAL ends the list
    V4l2FormatInfo f;
    f.fourcc = desc.pixelformat;
    f.name = FourccName(desc.pixelformat);
    f.description = reinterpret_cast<const char*>(desc.description);
    f.compressed = (desc.flags & V4L2_FMT_FLAG_COMPRESSED) != 0;
    for (std::uint32_t j = 0; j < 256; ++j) {
      v4l2_frmsizeenum fs{};
      fs.index = j;
      fs.pixel_format = desc.pixelformat;
      if (ops.Ioctl(fd, VIDIOC_ENUM_FRAMESIZES, &fs) != 0) break;
      if (fs.type == V4L2_FRMSIZE_TYPE_DISCRETE) {
        const int w = static_cast<int>(fs.discrete.width);
        const int h = static_cast<int>(fs.discrete.height);
        f.sizes.push_back({w, h, QueryRates(ops, fd, desc.pixelformat, w, h)});
      } else {
        f.stepwise = true;
        f.sizes = {{static_cast<int>(fs.stepwise.min_width), static_cast<int>(fs.stepwise.min_height), {}},
                   {static_cast<int>(fs.stepwise.max_width), static_cast<int>(fs.stepwise.max_height), {}}};
        break;
      }
    }
    formats.push_back(std::move(f));
  }
  return formats;
}

std::vector<V4l2DeviceInfo> EnumerateV4l2Devices(V4l2DeviceOps& ops) {
  std::vector<V4l2DeviceInfo> out;
  for (const std::string& path : ops.ListDevices()) {
    V4l2DeviceInfo info;
    info.path = path;
    const int fd = ops.Open(path, O_RDWR | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) {
      info.error = std::strerror(errno);
      out.push_back(std::move(info));
      continue;
    }
    v4l2_capability cap{};
    if (ops.Ioctl(fd, VIDIOC_QUERYCAP, &cap) == 0) {
      info.card = reinterpret_cast<const char*>(cap.card);
      info.driver = reinterpret_cast<const char*>(cap.driver);
      info.bus = reinterpret_cast<const char*>(cap.bus_info);
      const std::uint32_t caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
      info.can_capture = (caps & V4L2_CAP_VIDEO_CAPTURE) && (caps & V4L2_CAP_STREAMING);
      if (info.can_capture) info.formats = QueryV4l2Formats(ops, fd);
    } else {
      info.error = std::string("not a V4L2 device (") + std::strerror(errno) + ")";
    }
    ops.Close(fd);
    out.push_back(std::move(info));
  }
  return out;
}

}  // namespace facecap
