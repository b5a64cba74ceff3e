// The system calls the V4L2 backend makes, behind an interface, so that the real V4L2 code runs
// in tests against a fake device (testing/fake_v4l2_device.h) that answers with real v4l2
// structures and errno codes. Conventions are the syscalls' own: -1 (MAP_FAILED for Mmap) with
// errno set on failure.
#pragma once

#include <poll.h>
#include <sys/types.h>

#include <cstddef>
#include <string>
#include <vector>

namespace facecap {

class V4l2DeviceOps {
 public:
  virtual ~V4l2DeviceOps() = default;
  virtual int Open(const std::string& path, int flags) = 0;
  virtual int Close(int fd) = 0;
  virtual int Ioctl(int fd, unsigned long request, void* arg) = 0;
  virtual void* Mmap(std::size_t length, int prot, int flags, int fd, off_t offset) = 0;
  virtual int Munmap(void* address, std::size_t length) = 0;
  virtual int Poll(pollfd* fds, nfds_t count, int timeout_ms) = 0;
  // Video device nodes present now ("/dev/video0", ...), in numeric order.
  virtual std::vector<std::string> ListDevices() = 0;
};

// The real thing: ::open, ::ioctl (retried on EINTR), ::mmap, ::poll, a scan of /dev.
V4l2DeviceOps& SystemV4l2Ops();

}  // namespace facecap
