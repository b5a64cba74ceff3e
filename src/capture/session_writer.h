// Records stereo frames into a session folder (session_metadata.h, session_record.h),
// crash-safely:
//  - frames.bin is append-only; every record is handed to the kernel with write() as soon as it
//    is appended, so a killed process loses nothing but a record cut mid-write;
//  - frames.bin and then frames.idx are fdatasync'ed at least every `sync_interval_s` (default
//    0.5 s), so a power loss or kernel crash loses at most the last interval;
//  - a failed write (ENOSPC, EIO) truncates frames.bin back to the last whole record, syncs,
//    and throws CaptureError kWriteFailed; every frame appended before stays readable, and the
//    writer refuses further frames.
// A reader recovers from all of these (session_reader.h). Not thread-safe: one writer thread.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "capture/frame.h"
#include "capture/internal/session_writer_ops.h"
#include "capture/session_metadata.h"

namespace facecap {

class SessionWriter {
 public:
  struct Options {
    double sync_interval_s = 0.5;  // fdatasync at least this often (<= 1 s keeps the promise)
    void Check() const;            // throws InputError naming the field
  };
  struct Summary {
    std::uint64_t frames = 0;  // records fully written
    std::uint64_t bytes = 0;   // size of frames.bin
    std::uint64_t syncs = 0;
    bool failed = false;
    std::string error;  // why writing stopped, when failed
    std::string OneLine() const;
  };

  // Creates `folder` (and parents) and writes session.json, frames.bin and frames.idx headers.
  // Refuses (InputError) a folder that already holds a session. `ops` must outlive the writer.
  SessionWriter(std::filesystem::path folder, SessionMetadata metadata, Options options,
                SessionWriterOps& ops = SystemSessionWriterOps());
  SessionWriter(std::filesystem::path folder, SessionMetadata metadata)
      : SessionWriter(std::move(folder), std::move(metadata), Options{}) {}
  ~SessionWriter();  // closes quietly when Close() was not called
  SessionWriter(const SessionWriter&) = delete;
  SessionWriter& operator=(const SessionWriter&) = delete;

  // Appends one pair (any size and pixel format per image). Throws CaptureError kWriteFailed
  // naming the file and the reason; InputError for an empty / inconsistent image.
  void Append(const StereoFrame& frame);
  // Forces data and index to disk now. Throws CaptureError kWriteFailed.
  void Sync();
  // Syncs, closes the files and rewrites session.json with the frame count and whether the
  // recording ended cleanly. Never throws; problems end up in the summary.
  Summary Close();

  // Free-form entries for session.json "extra" (e.g. capture statistics), written by Close().
  Json& extra() { return metadata_.extra; }
  const Summary& summary() const { return summary_; }
  const std::filesystem::path& folder() const { return folder_; }
  bool failed() const { return summary_.failed; }

 private:
  [[noreturn]] void FailWrite(const std::string& file, int err);
  bool WriteAll(int fd, const void* data, std::size_t size, int* err);

  std::filesystem::path folder_;
  SessionMetadata metadata_;
  Options options_;
  SessionWriterOps& ops_;
  int data_fd_ = -1;
  int index_fd_ = -1;
  std::uint64_t data_size_ = 0;  // bytes of whole records (plus the file header)
  std::uint64_t index_size_ = 0;
  std::chrono::steady_clock::time_point last_sync_;
  bool closed_ = false;
  Summary summary_;
};

}  // namespace facecap
