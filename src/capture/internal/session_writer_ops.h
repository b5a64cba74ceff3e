// The file system calls of the session writer, behind an interface, so that tests can inject
// a full disk (ENOSPC after N bytes), an I/O error or a failing fdatasync without privileges.
// Conventions are the syscalls' own: -1 with errno set on failure; Write may write less.
#pragma once

#include <sys/types.h>

#include <cstddef>
#include <string>

namespace facecap {

class SessionWriterOps {
 public:
  virtual ~SessionWriterOps() = default;
  virtual int Open(const std::string& path, int flags, mode_t mode) = 0;
  virtual ssize_t Write(int fd, const void* data, std::size_t size) = 0;
  virtual int Fdatasync(int fd) = 0;
  virtual int Fsync(int fd) = 0;
  virtual int Ftruncate(int fd, off_t size) = 0;
  virtual int Close(int fd) = 0;
};

// ::open, ::write, ::fdatasync, ::fsync, ::ftruncate, ::close.
SessionWriterOps& SystemSessionWriterOps();

}  // namespace facecap
