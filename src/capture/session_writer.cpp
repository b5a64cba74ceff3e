#include "capture/session_writer.h"

#include <fcntl.h>

#include <cerrno>
#include <cstring>
#include <ctime>
#include <sstream>

#include "capture/capture_error.h"
#include "capture/session_record.h"
#include "util/error.h"

namespace facecap {
namespace {

std::string UtcNow() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

}  // namespace

void SessionWriter::Options::Check() const {
  if (!(sync_interval_s > 0.0) || sync_interval_s > 1.0) {
    throw InputError(
        "SessionWriter::Options.sync_interval_s: must be in (0, 1] seconds so that "
        "at most one second is lost, got " +
        std::to_string(sync_interval_s));
  }
}

std::string SessionWriter::Summary::OneLine() const {
  std::ostringstream s;
  s << frames << " frames, " << bytes << " bytes, " << syncs << " syncs";
  if (failed) s << "; stopped: " << error;
  return s.str();
}

SessionWriter::SessionWriter(std::filesystem::path folder, SessionMetadata metadata, Options options,
                             SessionWriterOps& ops)
    : folder_(std::move(folder)), metadata_(std::move(metadata)), options_(options), ops_(ops) {
  options_.Check();
  std::error_code ec;
  std::filesystem::create_directories(folder_, ec);
  if (ec) {
    throw CaptureError(CaptureErrorKind::kWriteFailed,
                       folder_.string() + ": cannot create the session folder (" + ec.message() + ")");
  }
  if (std::filesystem::exists(folder_ / SessionFiles::kMetadata) ||
      std::filesystem::exists(folder_ / SessionFiles::kFrames)) {
    throw InputError(folder_.string() + ": already holds a session; record into a new folder");
  }
  metadata_.software_version = FACECAP_VERSION;
  metadata_.created_utc = UtcNow();
  metadata_.complete = false;
  metadata_.frame_count.reset();
  WriteSessionMetadata(folder_, metadata_);

  try {
    const int flags = O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC;
    const std::string data_path = (folder_ / SessionFiles::kFrames).string();
    const std::string index_path = (folder_ / SessionFiles::kIndex).string();
    data_fd_ = ops_.Open(data_path, flags, 0644);
    if (data_fd_ < 0) FailWrite(SessionFiles::kFrames, errno);
    index_fd_ = ops_.Open(index_path, flags, 0644);
    if (index_fd_ < 0) FailWrite(SessionFiles::kIndex, errno);
    int err = 0;
    if (!WriteAll(data_fd_, SessionRecord::kDataFileHeader.data(), SessionRecord::kFileHeaderBytes, &err)) {
      FailWrite(SessionFiles::kFrames, err);
    }
    data_size_ = SessionRecord::kFileHeaderBytes;
    if (!WriteAll(index_fd_, SessionRecord::kIndexFileHeader.data(), SessionRecord::kFileHeaderBytes, &err)) {
      FailWrite(SessionFiles::kIndex, err);
    }
    index_size_ = SessionRecord::kFileHeaderBytes;
    summary_.bytes = data_size_;
    // Make the new files' directory entries durable too.
    const int dir_fd = ops_.Open(folder_.string(), O_RDONLY | O_DIRECTORY | O_CLOEXEC, 0);
    if (dir_fd >= 0) {
      ops_.Fsync(dir_fd);
      ops_.Close(dir_fd);
    }
    Sync();
  } catch (...) {
    if (data_fd_ >= 0) ops_.Close(data_fd_);
    if (index_fd_ >= 0) ops_.Close(index_fd_);
    data_fd_ = index_fd_ = -1;
    throw;
  }
}

SessionWriter::~SessionWriter() { Close(); }

bool SessionWriter::WriteAll(int fd, const void* data, std::size_t size, int* err) {
  const auto* p = static_cast<const std::uint8_t*>(data);
  while (size > 0) {
    const ssize_t n = ops_.Write(fd, p, size);
    if (n < 0) {
      if (errno == EINTR) continue;
      *err = errno;
      return false;
    }
    if (n == 0) {
      *err = ENOSPC;
      return false;
    }
    p += n;
    size -= static_cast<std::size_t>(n);
  }
  return true;
}

void SessionWriter::FailWrite(const std::string& file, int err) {
  std::string advice = "check the disk";
  if (err == ENOSPC || err == EDQUOT) advice = "free disk space or record to another disk";
  if (err == EACCES || err == EROFS) advice = "record to a writable folder";
  const std::string message = (folder_ / file).string() + ": write failed (" + std::strerror(err) + ") after " +
                              std::to_string(summary_.frames) + " frames; the " + std::to_string(summary_.frames) +
                              " frames already written are kept and replay; " + advice;
  summary_.failed = true;
  summary_.error = message;
  // Drop a partial record so the data file ends on a record boundary; keep what is whole.
  if (data_fd_ >= 0 && data_size_ > 0) {
    ops_.Ftruncate(data_fd_, static_cast<off_t>(data_size_));
    ops_.Fdatasync(data_fd_);
  }
  if (index_fd_ >= 0 && index_size_ > 0) {
    ops_.Ftruncate(index_fd_, static_cast<off_t>(index_size_));
    ops_.Fdatasync(index_fd_);
  }
  throw CaptureError(CaptureErrorKind::kWriteFailed, message);
}

void SessionWriter::Append(const StereoFrame& frame) {
  if (closed_) throw InputError(folder_.string() + ": the session writer is closed");
  if (summary_.failed) throw CaptureError(CaptureErrorKind::kWriteFailed, summary_.error);
  const SessionRecord::Header header = SessionRecord::HeaderFor(frame);
  std::uint8_t head[SessionRecord::kHeaderBytes];
  SessionRecord::Encode(header, head);
  int err = 0;
  if (!WriteAll(data_fd_, head, sizeof head, &err) ||
      !WriteAll(data_fd_, frame.left.image.data.data(), frame.left.image.data.size(), &err) ||
      !WriteAll(data_fd_, frame.right.image.data.data(), frame.right.image.data.size(), &err)) {
    FailWrite(SessionFiles::kFrames, err);
  }
  SessionRecord::IndexEntry entry;
  entry.offset = data_size_;
  entry.sequence = frame.sequence;
  entry.timestamp_ns = frame.timestamp_ns();
  entry.record_bytes = static_cast<std::uint32_t>(header.RecordBytes());
  data_size_ += header.RecordBytes();
  ++summary_.frames;
  summary_.bytes = data_size_;
  std::uint8_t idx[SessionRecord::kIndexEntryBytes];
  SessionRecord::EncodeIndex(entry, idx);
  if (!WriteAll(index_fd_, idx, sizeof idx, &err)) FailWrite(SessionFiles::kIndex, err);
  index_size_ += sizeof idx;
  const auto now = std::chrono::steady_clock::now();
  if (std::chrono::duration<double>(now - last_sync_).count() >= options_.sync_interval_s) Sync();
}

void SessionWriter::Sync() {
  if (summary_.failed || data_fd_ < 0) return;
  // Data before index: an index entry on disk then always points at data on disk.
  if (ops_.Fdatasync(data_fd_) != 0) FailWrite(SessionFiles::kFrames, errno);
  if (ops_.Fdatasync(index_fd_) != 0) FailWrite(SessionFiles::kIndex, errno);
  ++summary_.syncs;
  last_sync_ = std::chrono::steady_clock::now();
}

SessionWriter::Summary SessionWriter::Close() {
  if (closed_) return summary_;
  closed_ = true;
  try {
    Sync();
  } catch (const CaptureError&) {
    // already recorded in the summary
  }
  if (data_fd_ >= 0) ops_.Close(data_fd_);
  if (index_fd_ >= 0) ops_.Close(index_fd_);
  data_fd_ = index_fd_ = -1;
  metadata_.complete = !summary_.failed;
  metadata_.frame_count = summary_.frames;
  metadata_.end_reason = summary_.error;
  try {
    WriteSessionMetadata(folder_, metadata_);
  } catch (const std::exception& e) {
    // The old session.json stays; the reader recovers the frames without the final count.
    if (summary_.error.empty()) summary_.error = e.what();
  }
  return summary_;
}

}  // namespace facecap
