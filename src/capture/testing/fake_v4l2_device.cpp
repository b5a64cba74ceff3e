#include "capture/testing/fake_v4l2_device.h"

#include <sys/mman.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <deque>
#include <thread>

namespace facecap {

struct FakeV4l2Ops::Device {
  std::string path;
  FakeV4l2DeviceConfig config;
  mutable std::mutex mutex;
  bool unplugged = false;
  State state;
  std::uint32_t bytes_per_line = 0;
  std::uint32_t size_image = 0;
  std::vector<std::vector<std::uint8_t>> buffers;
  std::deque<std::uint32_t> queued;
  std::uint32_t next_sequence = 0;
  int delivered = 0;
  int dqbuf_calls = 0;
  std::chrono::steady_clock::time_point stream_start;

  std::int64_t PeriodNs() const { return static_cast<std::int64_t>(1e9 / (state.fps > 0 ? state.fps : 30.0)); }
  std::int64_t Timestamp(std::uint32_t s) const {
    std::int64_t t = config.start_ns + config.offset_ns + static_cast<std::int64_t>(s) * PeriodNs();
    if (config.jitter_ns > 0) {
      std::uint64_t h = (static_cast<std::uint64_t>(config.seed) << 32) ^ s;
      h ^= h >> 33;
      h *= 0xff51afd7ed558ccdULL;
      h ^= h >> 33;
      h *= 0xc4ceb9fe1a85ec53ULL;
      h ^= h >> 33;
      const auto span = static_cast<std::uint64_t>(2 * config.jitter_ns + 1);
      t += static_cast<std::int64_t>(h % span) - config.jitter_ns;
    }
    return t;
  }
  std::uint32_t NextDelivered() const {
    std::uint32_t s = next_sequence;
    while (config.dropped_sequences.count(s)) ++s;
    return s;
  }
  std::chrono::steady_clock::time_point DueTime(std::uint32_t s) const {
    return stream_start + std::chrono::nanoseconds(static_cast<std::int64_t>(s) * PeriodNs());
  }
  const FakeV4l2Format* Format(std::uint32_t fourcc) const {
    for (const auto& f : config.formats) {
      if (f.fourcc == fourcc) return &f;
    }
    return nullptr;
  }

  // An ioctl's answer as a driver gives it: 0, or the errno it fails with (ENOTTY: not one of
  // the requests the V4L2 backend makes).
  int Answer(unsigned long request, void* arg);
  int QueryCapability(v4l2_capability* cap) const;
  int EnumerateFormat(v4l2_fmtdesc* desc) const;
  int EnumerateFrameSize(v4l2_frmsizeenum* fs) const;
  int EnumerateFrameInterval(v4l2_frmivalenum* iv) const;
  int SetFormat(const v4l2_format& wanted);  // S_FMT: a supported format and size chosen
  void GetFormat(v4l2_format* fmt) const;
  int SetRate(v4l2_streamparm* parm);
  int SetControl(const v4l2_control& ctrl);
  int RequestBuffers(v4l2_requestbuffers* req);
  int QueryBuffer(v4l2_buffer* buf) const;
  int QueueBuffer(const v4l2_buffer& buf);
  int StreamOn();
  void StreamOff();
  int Dequeue(v4l2_buffer* buf);
  // Buffer `index` filled with the frame of `sequence`; returns its bytes used.
  std::uint32_t FillFrame(std::uint32_t index, std::uint32_t sequence);
};

int FakeV4l2Ops::Device::Answer(unsigned long request, void* arg) {
  switch (request) {
    case VIDIOC_QUERYCAP:
      return QueryCapability(static_cast<v4l2_capability*>(arg));
    case VIDIOC_ENUM_FMT:
      return EnumerateFormat(static_cast<v4l2_fmtdesc*>(arg));
    case VIDIOC_ENUM_FRAMESIZES:
      return EnumerateFrameSize(static_cast<v4l2_frmsizeenum*>(arg));
    case VIDIOC_ENUM_FRAMEINTERVALS:
      return EnumerateFrameInterval(static_cast<v4l2_frmivalenum*>(arg));
    case VIDIOC_G_FMT:
    case VIDIOC_S_FMT: {
      auto* fmt = static_cast<v4l2_format*>(arg);
      if (fmt->type != V4L2_BUF_TYPE_VIDEO_CAPTURE) return EINVAL;
      if (request == VIDIOC_S_FMT) {
        if (const int err = SetFormat(*fmt)) return err;
      }
      GetFormat(fmt);
      return 0;
    }
    case VIDIOC_S_PARM:
      return SetRate(static_cast<v4l2_streamparm*>(arg));
    case VIDIOC_S_CTRL:
      return SetControl(*static_cast<const v4l2_control*>(arg));
    case VIDIOC_REQBUFS:
      return RequestBuffers(static_cast<v4l2_requestbuffers*>(arg));
    case VIDIOC_QUERYBUF:
      return QueryBuffer(static_cast<v4l2_buffer*>(arg));
    case VIDIOC_QBUF:
      return QueueBuffer(*static_cast<const v4l2_buffer*>(arg));
    case VIDIOC_STREAMON:
      return StreamOn();
    case VIDIOC_STREAMOFF:
      StreamOff();
      return 0;
    case VIDIOC_DQBUF:
      return Dequeue(static_cast<v4l2_buffer*>(arg));
    default:
      return ENOTTY;
  }
}

int FakeV4l2Ops::Device::QueryCapability(v4l2_capability* cap) const {
  std::memset(cap, 0, sizeof *cap);
  std::strncpy(reinterpret_cast<char*>(cap->driver), config.driver.c_str(), sizeof cap->driver - 1);
  std::strncpy(reinterpret_cast<char*>(cap->card), config.card.c_str(), sizeof cap->card - 1);
  std::strncpy(reinterpret_cast<char*>(cap->bus_info), config.bus.c_str(), sizeof cap->bus_info - 1);
  cap->version = (6U << 16) | (1U << 8);
  cap->device_caps = config.capture_capable ? (V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING)
                                            : (V4L2_CAP_META_CAPTURE | V4L2_CAP_STREAMING);
  cap->capabilities = cap->device_caps | V4L2_CAP_DEVICE_CAPS;
  return 0;
}

int FakeV4l2Ops::Device::EnumerateFormat(v4l2_fmtdesc* desc) const {
  if (desc->type != V4L2_BUF_TYPE_VIDEO_CAPTURE || desc->index >= config.formats.size()) return EINVAL;
  const auto& f = config.formats[desc->index];
  desc->pixelformat = f.fourcc;
  desc->flags = f.fourcc == V4L2_PIX_FMT_MJPEG ? V4L2_FMT_FLAG_COMPRESSED : 0;
  std::memset(desc->description, 0, sizeof desc->description);
  std::strncpy(reinterpret_cast<char*>(desc->description), f.description.c_str(), sizeof desc->description - 1);
  return 0;
}

int FakeV4l2Ops::Device::EnumerateFrameSize(v4l2_frmsizeenum* fs) const {
  const FakeV4l2Format* f = Format(fs->pixel_format);
  if (!f || fs->index >= f->sizes.size()) return EINVAL;
  fs->type = V4L2_FRMSIZE_TYPE_DISCRETE;
  fs->discrete.width = static_cast<std::uint32_t>(f->sizes[fs->index].first);
  fs->discrete.height = static_cast<std::uint32_t>(f->sizes[fs->index].second);
  return 0;
}

int FakeV4l2Ops::Device::EnumerateFrameInterval(v4l2_frmivalenum* iv) const {
  const FakeV4l2Format* f = Format(iv->pixel_format);
  if (!f || iv->index >= f->fps.size()) return EINVAL;
  const bool has_size = std::any_of(f->sizes.begin(), f->sizes.end(), [&](const auto& s) {
    return s.first == static_cast<int>(iv->width) && s.second == static_cast<int>(iv->height);
  });
  if (!has_size) return EINVAL;
  iv->type = V4L2_FRMIVAL_TYPE_DISCRETE;
  iv->discrete.numerator = 1;
  iv->discrete.denominator = static_cast<std::uint32_t>(f->fps[iv->index]);
  return 0;
}

int FakeV4l2Ops::Device::SetFormat(const v4l2_format& wanted) {
  if (!buffers.empty()) return EBUSY;
  // Like real drivers: an unknown format or size is replaced by a supported one.
  const FakeV4l2Format* f = Format(wanted.fmt.pix.pixelformat);
  if (!f) f = &config.formats.front();
  std::pair<int, int> size = f->sizes.front();
  for (const auto& s : f->sizes) {
    if (s.first == static_cast<int>(wanted.fmt.pix.width) && s.second == static_cast<int>(wanted.fmt.pix.height)) {
      size = s;
    }
  }
  state.fourcc = f->fourcc;
  state.width = size.first;
  state.height = size.second;
  if (state.fps == 0) state.fps = f->fps.empty() ? 30 : f->fps.front();
  const int bpp = f->fourcc == V4L2_PIX_FMT_GREY ? 1 : 2;
  bytes_per_line = f->fourcc == V4L2_PIX_FMT_MJPEG ? 0 : static_cast<std::uint32_t>(size.first * bpp);
  size_image = static_cast<std::uint32_t>(size.first * size.second * 2);
  if (f->fourcc == V4L2_PIX_FMT_MJPEG) {
    size_image = std::max<std::uint32_t>(size_image, static_cast<std::uint32_t>(config.mjpeg_frame.size()));
  }
  return 0;
}

void FakeV4l2Ops::Device::GetFormat(v4l2_format* fmt) const {
  fmt->fmt.pix.pixelformat = state.fourcc;
  fmt->fmt.pix.width = static_cast<std::uint32_t>(state.width);
  fmt->fmt.pix.height = static_cast<std::uint32_t>(state.height);
  fmt->fmt.pix.bytesperline = bytes_per_line;
  fmt->fmt.pix.sizeimage = size_image;
  fmt->fmt.pix.field = V4L2_FIELD_NONE;
  fmt->fmt.pix.colorspace = V4L2_COLORSPACE_SRGB;
}

int FakeV4l2Ops::Device::SetRate(v4l2_streamparm* parm) {
  if (!config.rate_settable) return ENOTTY;
  if (parm->type != V4L2_BUF_TYPE_VIDEO_CAPTURE) return EINVAL;
  const FakeV4l2Format* f = Format(state.fourcc);
  auto& tpf = parm->parm.capture.timeperframe;
  const double want = tpf.numerator ? static_cast<double>(tpf.denominator) / tpf.numerator : 30.0;
  int best = f && !f->fps.empty() ? f->fps.front() : 30;
  if (f) {
    for (int r : f->fps) {
      if (std::abs(r - want) < std::abs(best - want)) best = r;
    }
  }
  state.fps = best;
  parm->parm.capture.capability = V4L2_CAP_TIMEPERFRAME;
  tpf.numerator = 1;
  tpf.denominator = static_cast<std::uint32_t>(best);
  return 0;
}

int FakeV4l2Ops::Device::SetControl(const v4l2_control& ctrl) {
  if (config.unsupported_controls.count(ctrl.id)) return EINVAL;
  state.controls[ctrl.id] = ctrl.value;
  return 0;
}

int FakeV4l2Ops::Device::RequestBuffers(v4l2_requestbuffers* req) {
  if (req->memory != V4L2_MEMORY_MMAP || req->type != V4L2_BUF_TYPE_VIDEO_CAPTURE) return EINVAL;
  if (state.streaming) return EBUSY;
  if (req->count == 0) {
    if (state.mapped > 0) return EBUSY;
    buffers.clear();
  } else {
    req->count = std::min<std::uint32_t>(req->count, 8);
    buffers.assign(req->count, std::vector<std::uint8_t>(size_image, 0));
  }
  queued.clear();
  state.buffers = buffers.size();
  return 0;
}

int FakeV4l2Ops::Device::QueryBuffer(v4l2_buffer* buf) const {
  if (buf->index >= buffers.size()) return EINVAL;
  buf->length = static_cast<std::uint32_t>(buffers[buf->index].size());
  buf->m.offset = buf->index * 0x100000U;
  buf->flags = V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC;
  return 0;
}

int FakeV4l2Ops::Device::QueueBuffer(const v4l2_buffer& buf) {
  if (buf.index >= buffers.size()) return EINVAL;
  if (std::find(queued.begin(), queued.end(), buf.index) != queued.end()) return EINVAL;
  queued.push_back(buf.index);
  return 0;
}

int FakeV4l2Ops::Device::StreamOn() {
  if (buffers.empty()) return EINVAL;
  state.streaming = true;
  stream_start = std::chrono::steady_clock::now();
  next_sequence = 0;
  return 0;
}

void FakeV4l2Ops::Device::StreamOff() {
  state.streaming = false;
  queued.clear();
}

int FakeV4l2Ops::Device::Dequeue(v4l2_buffer* buf) {
  if (!state.streaming) return EINVAL;
  ++dqbuf_calls;
  if (config.eagain_every > 0 && dqbuf_calls % config.eagain_every == 0) return EAGAIN;
  if (queued.empty()) return EAGAIN;
  const std::uint32_t s = NextDelivered();
  if (config.realtime && std::chrono::steady_clock::now() < DueTime(s)) return EAGAIN;
  if (config.unplug_after >= 0 && delivered >= config.unplug_after) {
    unplugged = true;
    return ENODEV;
  }
  const std::uint32_t index = queued.front();
  queued.pop_front();
  const std::uint32_t used = FillFrame(index, s);
  std::memset(buf, 0, sizeof *buf);
  buf->index = index;
  buf->type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  buf->memory = V4L2_MEMORY_MMAP;
  buf->bytesused = used;
  buf->length = static_cast<std::uint32_t>(buffers[index].size());
  buf->m.offset = index * 0x100000U;
  buf->field = V4L2_FIELD_NONE;
  buf->sequence = s;
  if (config.driver_timestamps) {
    const std::int64_t t = Timestamp(s);
    buf->timestamp.tv_sec = t / 1'000'000'000;
    buf->timestamp.tv_usec = (t % 1'000'000'000) / 1000;
    buf->flags = V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC | V4L2_BUF_FLAG_TSTAMP_SRC_SOE;
  } else {
    buf->flags = V4L2_BUF_FLAG_TIMESTAMP_UNKNOWN;
  }
  if (config.error_sequences.count(s)) buf->flags |= V4L2_BUF_FLAG_ERROR;
  buf->flags |= V4L2_BUF_FLAG_DONE;
  next_sequence = s + 1;
  ++delivered;
  return 0;
}

std::uint32_t FakeV4l2Ops::Device::FillFrame(std::uint32_t index, std::uint32_t sequence) {
  auto& data = buffers[index];
  if (state.fourcc == V4L2_PIX_FMT_MJPEG) {
    std::copy(config.mjpeg_frame.begin(), config.mjpeg_frame.end(), data.begin());
    return static_cast<std::uint32_t>(config.mjpeg_frame.size());
  }
  for (int y = 0; y < state.height; ++y) {
    std::uint8_t* row = data.data() + static_cast<std::size_t>(y) * bytes_per_line;
    for (std::uint32_t i = 0; i < bytes_per_line; ++i) row[i] = FakeV4l2Pattern(sequence, static_cast<int>(i), y);
  }
  return bytes_per_line * static_cast<std::uint32_t>(state.height);
}

FakeV4l2Ops::FakeV4l2Ops() = default;
FakeV4l2Ops::~FakeV4l2Ops() = default;

void FakeV4l2Ops::AddDevice(const std::string& path, FakeV4l2DeviceConfig config) {
  std::lock_guard lock(mutex_);
  auto d = std::make_unique<Device>();
  d->path = path;
  d->config = std::move(config);
  devices_[path] = std::move(d);
}

void FakeV4l2Ops::Unplug(const std::string& path) {
  std::lock_guard lock(mutex_);
  Device& d = *devices_.at(path);
  std::lock_guard dlock(d.mutex);
  d.unplugged = true;
}

FakeV4l2Ops::State FakeV4l2Ops::state(const std::string& path) const {
  std::lock_guard lock(mutex_);
  const Device& d = *devices_.at(path);
  std::lock_guard dlock(d.mutex);
  return d.state;
}

std::int64_t FakeV4l2Ops::TimestampOf(const std::string& path, std::uint32_t sequence) const {
  std::lock_guard lock(mutex_);
  const Device& d = *devices_.at(path);
  std::lock_guard dlock(d.mutex);
  return d.Timestamp(sequence);
}

FakeV4l2Ops::Device* FakeV4l2Ops::Find(int fd) {
  std::lock_guard lock(mutex_);
  const auto it = fds_.find(fd);
  return it == fds_.end() ? nullptr : it->second;
}

std::vector<std::string> FakeV4l2Ops::ListDevices() {
  std::lock_guard lock(mutex_);
  std::vector<std::string> out;
  for (const auto& [path, d] : devices_) out.push_back(path);
  return out;
}

int FakeV4l2Ops::Open(const std::string& path, int) {
  std::lock_guard lock(mutex_);
  const auto it = devices_.find(path);
  if (it == devices_.end()) {
    errno = ENOENT;
    return -1;
  }
  Device& d = *it->second;
  std::lock_guard dlock(d.mutex);
  if (d.unplugged) {
    errno = ENODEV;
    return -1;
  }
  if (d.config.open_errno != 0) {
    errno = d.config.open_errno;
    return -1;
  }
  if (d.state.open) {
    errno = EBUSY;
    return -1;
  }
  d.state.open = true;
  ++d.state.opens;
  const int fd = next_fd_++;
  fds_[fd] = &d;
  return fd;
}

int FakeV4l2Ops::Close(int fd) {
  Device* d = nullptr;
  {
    std::lock_guard lock(mutex_);
    const auto it = fds_.find(fd);
    if (it == fds_.end()) {
      errno = EBADF;
      return -1;
    }
    d = it->second;
    fds_.erase(it);
  }
  std::lock_guard dlock(d->mutex);
  d->state.open = false;
  d->state.streaming = false;
  d->queued.clear();
  return 0;
}

void* FakeV4l2Ops::Mmap(std::size_t length, int, int, int fd, off_t offset) {
  Device* d = Find(fd);
  if (!d) {
    errno = EBADF;
    return MAP_FAILED;
  }
  std::lock_guard dlock(d->mutex);
  const auto index = static_cast<std::size_t>(offset / 0x100000);
  if (d->unplugged) {
    errno = ENODEV;
    return MAP_FAILED;
  }
  if (offset % 0x100000 != 0 || index >= d->buffers.size() || length > d->buffers[index].size()) {
    errno = EINVAL;
    return MAP_FAILED;
  }
  ++d->state.mapped;
  return d->buffers[index].data();
}

int FakeV4l2Ops::Munmap(void* address, std::size_t) {
  std::lock_guard lock(mutex_);
  for (auto& [path, d] : devices_) {
    std::lock_guard dlock(d->mutex);
    for (auto& b : d->buffers) {
      if (b.data() == address) {
        --d->state.mapped;
        return 0;
      }
    }
  }
  errno = EINVAL;
  return -1;
}

int FakeV4l2Ops::Poll(pollfd* fds, nfds_t count, int timeout_ms) {
  if (count != 1) {
    errno = EINVAL;
    return -1;
  }
  Device* d = Find(fds[0].fd);
  if (!d) {
    fds[0].revents = POLLNVAL;
    return 1;
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  std::chrono::steady_clock::time_point due;
  {
    std::lock_guard dlock(d->mutex);
    if (d->unplugged) {
      fds[0].revents = POLLERR | POLLHUP;
      return 1;
    }
    if (!d->state.streaming || d->queued.empty()) {
      fds[0].revents = 0;
      std::this_thread::sleep_for(std::chrono::milliseconds(std::min(timeout_ms, 1)));
      return 0;
    }
    due = d->config.realtime ? d->DueTime(d->NextDelivered()) : std::chrono::steady_clock::now();
  }
  if (due > deadline) {
    std::this_thread::sleep_until(deadline);
    fds[0].revents = 0;
    return 0;
  }
  std::this_thread::sleep_until(due);
  fds[0].revents = POLLIN;
  return 1;
}

int FakeV4l2Ops::Ioctl(int fd, unsigned long request, void* arg) {
  Device* dp = Find(fd);
  if (!dp) {
    errno = EBADF;
    return -1;
  }
  Device& d = *dp;
  std::lock_guard dlock(d.mutex);
  const int err = d.unplugged ? ENODEV : d.Answer(request, arg);
  if (err == 0) return 0;
  errno = err;
  return -1;
}

}  // namespace facecap
