#include "capture/v4l2_camera.h"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <sys/mman.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <opencv2/imgcodecs.hpp>

#include "capture/capture_error.h"
#include "capture/v4l2_devices.h"

namespace facecap {
namespace {

std::uint32_t FourccFromName(const std::string& name) {
  std::string n = name;
  n.resize(4, ' ');
  return v4l2_fourcc(n[0], n[1], n[2], n[3]);
}

std::string Join(const std::vector<std::string>& items) {
  std::string s;
  for (const auto& i : items) s += (s.empty() ? "" : ", ") + i;
  return s.empty() ? "none" : s;
}

}  // namespace

void V4l2Camera::Options::Check() const {
  if (width <= 0 || height <= 0 || width % 2 != 0) {
    throw InputError("V4l2Camera::Options.width/height: need a positive even width and height");
  }
  if (!(fps > 0.0) || fps > 1000.0) throw InputError("V4l2Camera::Options.fps: must be in (0, 1000]");
  if (formats.empty()) throw InputError("V4l2Camera::Options.formats: name at least one format");
  if (buffer_count < 2 || buffer_count > 32) {
    throw InputError("V4l2Camera::Options.buffer_count: must be in [2, 32]");
  }
}

V4l2Camera::V4l2Camera(std::string device, Options options, V4l2DeviceOps& ops)
    : device_(std::move(device)), options_(std::move(options)), ops_(ops) {
  options_.Check();
  info_.device = device_;
}

V4l2Camera::~V4l2Camera() { Release(); }

void V4l2Camera::Fail(const std::string& what, int err) const {
  const std::string reason = std::strerror(err);
  const std::string who = device_ + (info_.name.empty() ? "" : " (" + info_.name + ")");
  switch (err) {
    case ENOENT:
    case ENXIO:
      throw CaptureError(CaptureErrorKind::kNoDevice,
                         who + ": no such video device (" + reason +
                             "); check that the camera is plugged in and pick one of the "
                             "devices listed by `v4l2-ctl --list-devices` or `ls /dev/video*`");
    case EBUSY:
      throw CaptureError(CaptureErrorKind::kDeviceBusy, who + ": " + what +
                                                            ": device busy; close the other program using the "
                                                            "camera (a browser, another facecap) and try again");
    case EACCES:
    case EPERM:
      throw CaptureError(CaptureErrorKind::kPermissionDenied,
                         who +
                             ": permission denied; add your user to the 'video' group "
                             "(sudo usermod -aG video $USER) and log in again");
    case ENODEV:
      throw CaptureError(CaptureErrorKind::kUnplugged,
                         who + ": " + what + ": the device disappeared (" + reason +
                             "); it was unplugged or lost power — reconnect it and restart "
                             "capture");
    default:
      throw CaptureError(CaptureErrorKind::kDriverError, who + ": " + what + " failed (" + reason + ")");
  }
}

void V4l2Camera::Start() {
  if (streaming_) return;
  Release();
  info_ = CameraInfo{};
  info_.device = device_;
  unset_controls_.clear();
  last_sequence_.reset();
  fd_ = ops_.Open(device_, O_RDWR | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0) Fail("open", errno);
  try {
    v4l2_capability cap{};
    if (ops_.Ioctl(fd_, VIDIOC_QUERYCAP, &cap) != 0) {
      if (errno == ENOTTY || errno == EINVAL) {
        throw CaptureError(CaptureErrorKind::kUnsupportedFormat,
                           device_ + ": not a V4L2 video device (VIDIOC_QUERYCAP refused)");
      }
      Fail("VIDIOC_QUERYCAP", errno);
    }
    info_.name = reinterpret_cast<const char*>(cap.card);
    info_.driver = reinterpret_cast<const char*>(cap.driver);
    info_.bus = reinterpret_cast<const char*>(cap.bus_info);
    const std::uint32_t caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
    if (!(caps & V4L2_CAP_VIDEO_CAPTURE) || !(caps & V4L2_CAP_STREAMING)) {
      throw CaptureError(CaptureErrorKind::kUnsupportedFormat,
                         device_ + " (" + info_.name +
                             "): not a video capture device with streaming I/O (it may be the "
                             "metadata node of a camera; try the neighbouring /dev/video number)");
    }
    Negotiate();
    SetRate();
    SetControls();
    MapBuffers();
    v4l2_buf_type type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (ops_.Ioctl(fd_, VIDIOC_STREAMON, &type) != 0) Fail("VIDIOC_STREAMON", errno);
    streaming_ = true;
  } catch (...) {
    Release();
    throw;
  }
}

void V4l2Camera::Negotiate() {
  const std::vector<V4l2FormatInfo> offered = QueryV4l2Formats(ops_, fd_);
  std::vector<std::string> offered_names;
  offered_names.reserve(offered.size());
  for (const auto& f : offered) offered_names.push_back(f.name);
  const std::string want = std::to_string(options_.width) + "x" + std::to_string(options_.height);

  std::vector<std::string> tried;
  for (const std::string& name : options_.formats) {
    const std::uint32_t fourcc = FourccFromName(name);
    const auto it =
        std::find_if(offered.begin(), offered.end(), [&](const V4l2FormatInfo& f) { return f.fourcc == fourcc; });
    if (it == offered.end() || !it->Offers(options_.width, options_.height)) continue;
    tried.push_back(name);
    v4l2_format fmt{};
    fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    fmt.fmt.pix.width = static_cast<std::uint32_t>(options_.width);
    fmt.fmt.pix.height = static_cast<std::uint32_t>(options_.height);
    fmt.fmt.pix.pixelformat = fourcc;
    fmt.fmt.pix.field = V4L2_FIELD_NONE;
    if (ops_.Ioctl(fd_, VIDIOC_S_FMT, &fmt) != 0) {
      if (errno == EINVAL) continue;  // this format refused; try the next
      Fail("VIDIOC_S_FMT " + name + " " + want, errno);
    }
    // Drivers adjust silently: accept only exactly what was asked.
    if (fmt.fmt.pix.pixelformat != fourcc || fmt.fmt.pix.width != static_cast<std::uint32_t>(options_.width) ||
        fmt.fmt.pix.height != static_cast<std::uint32_t>(options_.height)) {
      continue;
    }
    fourcc_ = fourcc;
    bytes_per_line_ = static_cast<int>(fmt.fmt.pix.bytesperline);
    info_.native_format = name;
    info_.width = options_.width;
    info_.height = options_.height;
    if (fourcc == V4L2_PIX_FMT_YUYV)
      info_.format = PixelFormat::kYuyv;
    else if (fourcc == V4L2_PIX_FMT_UYVY)
      info_.format = PixelFormat::kUyvy;
    else if (fourcc == V4L2_PIX_FMT_GREY)
      info_.format = PixelFormat::kGrey;
    else if (fourcc == V4L2_PIX_FMT_MJPEG)
      info_.format = PixelFormat::kBgr;
    else
      continue;  // a format this code cannot convert
    const int min_line = options_.width * (fourcc == V4L2_PIX_FMT_GREY ? 1 : 2);
    if (fourcc != V4L2_PIX_FMT_MJPEG && bytes_per_line_ < min_line) bytes_per_line_ = min_line;
    return;
  }
  throw CaptureError(CaptureErrorKind::kUnsupportedFormat,
                     device_ + " (" + info_.name + "): cannot deliver " + want + " in any of " +
                         Join(options_.formats) + " (the device offers " + Join(offered_names) +
                         (tried.empty() ? "" : "; refused by VIDIOC_S_FMT: " + Join(tried)) +
                         "); use a camera that offers " + want + " YUYV or MJPEG");
}

void V4l2Camera::SetRate() {
  v4l2_streamparm parm{};
  parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  const double fps = options_.fps;
  const bool integral = std::fabs(fps - std::round(fps)) < 1e-9;
  parm.parm.capture.timeperframe.numerator = integral ? 1U : 1000U;
  parm.parm.capture.timeperframe.denominator = static_cast<std::uint32_t>(std::lround(integral ? fps : fps * 1000.0));
  info_.fps = fps;
  if (ops_.Ioctl(fd_, VIDIOC_S_PARM, &parm) != 0) {
    info_.warnings.push_back(std::string("frame rate: VIDIOC_S_PARM failed (") + std::strerror(errno) +
                             "); the driver's default rate is used");
    return;
  }
  const auto& tpf = parm.parm.capture.timeperframe;
  if (tpf.numerator > 0 && tpf.denominator > 0) {
    info_.fps = static_cast<double>(tpf.denominator) / tpf.numerator;
    if (std::fabs(info_.fps - fps) > 0.01 * fps) {
      info_.warnings.push_back("frame rate: asked for " + std::to_string(fps) + " fps, the driver set " +
                               std::to_string(info_.fps) + " fps");
    }
  }
}

void V4l2Camera::SetControls() {
  auto set = [&](std::uint32_t id, std::int32_t value, const char* name, const char* effect) {
    v4l2_control ctrl{};
    ctrl.id = id;
    ctrl.value = value;
    if (ops_.Ioctl(fd_, VIDIOC_S_CTRL, &ctrl) != 0) {
      const std::string msg = std::string(name) + ": could not be set (" + std::strerror(errno) + "); " + effect;
      unset_controls_.push_back(msg);
      info_.warnings.push_back(msg);
    }
  };
  if (options_.manual_exposure) {
    set(V4L2_CID_EXPOSURE_AUTO, V4L2_EXPOSURE_MANUAL, "V4L2_CID_EXPOSURE_AUTO",
        "exposure stays automatic and marker colours may drift");
  }
  if (options_.manual_white_balance) {
    set(V4L2_CID_AUTO_WHITE_BALANCE, 0, "V4L2_CID_AUTO_WHITE_BALANCE",
        "white balance stays automatic and marker colours may drift");
  }
}

void V4l2Camera::MapBuffers() {
  v4l2_requestbuffers req{};
  req.count = static_cast<std::uint32_t>(options_.buffer_count);
  req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  req.memory = V4L2_MEMORY_MMAP;
  if (ops_.Ioctl(fd_, VIDIOC_REQBUFS, &req) != 0) {
    if (errno == EINVAL) {
      throw CaptureError(CaptureErrorKind::kUnsupportedFormat,
                         device_ + ": memory-mapped streaming is not supported by the driver");
    }
    Fail("VIDIOC_REQBUFS", errno);
  }
  if (req.count < 2) {
    throw CaptureError(CaptureErrorKind::kDriverError, device_ + ": the driver granted " + std::to_string(req.count) +
                                                           " capture buffers, at least 2 are needed");
  }
  buffers_.resize(req.count);
  for (std::uint32_t i = 0; i < req.count; ++i) {
    v4l2_buffer buf{};
    buf.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    buf.memory = V4L2_MEMORY_MMAP;
    buf.index = i;
    if (ops_.Ioctl(fd_, VIDIOC_QUERYBUF, &buf) != 0) Fail("VIDIOC_QUERYBUF", errno);
    void* p = ops_.Mmap(buf.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, buf.m.offset);
    if (p == MAP_FAILED) Fail("mmap of capture buffer " + std::to_string(i), errno);
    buffers_[i] = {p, buf.length};
  }
  for (std::uint32_t i = 0; i < req.count; ++i) {
    v4l2_buffer buf{};
    buf.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    buf.memory = V4L2_MEMORY_MMAP;
    buf.index = i;
    if (ops_.Ioctl(fd_, VIDIOC_QBUF, &buf) != 0) Fail("VIDIOC_QBUF", errno);
  }
}

void V4l2Camera::Release() {
  if (fd_ < 0) return;
  if (streaming_) {
    v4l2_buf_type type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    ops_.Ioctl(fd_, VIDIOC_STREAMOFF, &type);  // fails harmlessly on an unplugged device
    streaming_ = false;
  }
  for (auto& b : buffers_) {
    if (b.start) ops_.Munmap(b.start, b.length);
  }
  if (!buffers_.empty()) {
    v4l2_requestbuffers req{};
    req.count = 0;
    req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    req.memory = V4L2_MEMORY_MMAP;
    ops_.Ioctl(fd_, VIDIOC_REQBUFS, &req);
  }
  buffers_.clear();
  ops_.Close(fd_);
  fd_ = -1;
}

void V4l2Camera::Stop() { Release(); }

bool V4l2Camera::Convert(const std::uint8_t* data, std::size_t bytes, Image& out) {
  if (fourcc_ == V4L2_PIX_FMT_MJPEG) {
    if (bytes == 0) return false;
    const cv::Mat encoded(1, static_cast<int>(bytes), CV_8UC1, const_cast<std::uint8_t*>(data));
    const cv::Mat bgr = cv::imdecode(encoded, cv::IMREAD_COLOR);
    if (bgr.empty() || bgr.cols != options_.width || bgr.rows != options_.height) return false;
    out = Image(bgr.cols, bgr.rows, PixelFormat::kBgr);
    for (int y = 0; y < bgr.rows; ++y) std::memcpy(out.row(y), bgr.ptr(y), out.stride);
    return true;
  }
  out = Image(options_.width, options_.height, info_.format);
  const std::size_t need =
      static_cast<std::size_t>(bytes_per_line_) * (options_.height - 1) + static_cast<std::size_t>(out.stride);
  if (bytes < need) return false;  // short frame
  for (int y = 0; y < options_.height; ++y) {
    std::memcpy(out.row(y), data + static_cast<std::size_t>(y) * bytes_per_line_, out.stride);
  }
  return true;
}

std::optional<CameraFrame> V4l2Camera::Dequeue(std::chrono::milliseconds timeout) {
  if (!streaming_) {
    throw CaptureError(CaptureErrorKind::kDriverError, device_ + ": Dequeue before Start");
  }
  pollfd pfd{fd_, POLLIN, 0};
  const int r = ops_.Poll(&pfd, 1, static_cast<int>(timeout.count()));
  if (r < 0) {
    if (errno == EINTR) return std::nullopt;
    Fail("poll", errno);
  }
  if (r == 0) return std::nullopt;
  v4l2_buffer buf{};
  buf.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  buf.memory = V4L2_MEMORY_MMAP;
  if (ops_.Ioctl(fd_, VIDIOC_DQBUF, &buf) != 0) {
    const int err = errno;
    if (err == EAGAIN || err == EINTR) return std::nullopt;
    if (err == EIO) {  // a transient transfer error: the frame is lost, streaming goes on
      ++dropped_;
      return std::nullopt;
    }
    Fail("VIDIOC_DQBUF", err);
  }
  const std::int64_t arrival_ns = MonotonicNowNs();
  if (buf.index >= buffers_.size()) {
    throw CaptureError(CaptureErrorKind::kDriverError, device_ + ": VIDIOC_DQBUF returned buffer " +
                                                           std::to_string(buf.index) + " of " +
                                                           std::to_string(buffers_.size()));
  }
  if (last_sequence_ && buf.sequence > *last_sequence_ + 1) {
    dropped_ += buf.sequence - *last_sequence_ - 1;
  }
  last_sequence_ = buf.sequence;

  std::optional<CameraFrame> frame;
  CameraFrame f;
  const std::size_t bytes = std::min<std::size_t>(buf.bytesused, buffers_[buf.index].length);
  if ((buf.flags & V4L2_BUF_FLAG_ERROR) == 0 &&
      Convert(static_cast<const std::uint8_t*>(buffers_[buf.index].start), bytes, f.image)) {
    const bool has_time = (buf.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) != V4L2_BUF_FLAG_TIMESTAMP_UNKNOWN &&
                          (buf.timestamp.tv_sec != 0 || buf.timestamp.tv_usec != 0);
    f.timestamp_ns = has_time ? static_cast<std::int64_t>(buf.timestamp.tv_sec) * 1'000'000'000LL +
                                    static_cast<std::int64_t>(buf.timestamp.tv_usec) * 1000LL
                              : arrival_ns;
    f.sequence = buf.sequence;
    frame = std::move(f);
  } else {
    ++dropped_;  // corrupt or short buffer
  }
  if (ops_.Ioctl(fd_, VIDIOC_QBUF, &buf) != 0) Fail("VIDIOC_QBUF", errno);
  return frame;
}

}  // namespace facecap
