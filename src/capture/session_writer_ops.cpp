#include "capture/internal/session_writer_ops.h"

#include <fcntl.h>
#include <unistd.h>

namespace facecap {
namespace {

class SystemOps final : public SessionWriterOps {
 public:
  int Open(const std::string& path, int flags, mode_t mode) override { return ::open(path.c_str(), flags, mode); }
  ssize_t Write(int fd, const void* data, std::size_t size) override { return ::write(fd, data, size); }
  int Fdatasync(int fd) override { return ::fdatasync(fd); }
  int Fsync(int fd) override { return ::fsync(fd); }
  int Ftruncate(int fd, off_t size) override { return ::ftruncate(fd, size); }
  int Close(int fd) override { return ::close(fd); }
};

}  // namespace

SessionWriterOps& SystemSessionWriterOps() {
  static SystemOps ops;
  return ops;
}

}  // namespace facecap
