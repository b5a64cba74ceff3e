// Opens a recorded session and replays its frames bit-identically (images, timestamps,
// sequence numbers), recovering from whatever a crash or a full disk left behind:
//  - the index is used where each entry agrees with frames.bin, and the rest of frames.bin is
//    scanned record by record (the index lags the data after a kill, or is missing);
//  - a damaged record header is skipped by resynchronising on the next valid header;
//  - a truncated trailing record (an interrupted write) is reported and ignored;
//  - damaged image data is found by the record's CRC when the frame is read (or by Verify()),
//    reported, and the frame is skipped.
// Only a missing / invalid session.json or a frames.bin that is not a facecap frames file is
// fatal (InputError). Reading uses pread and is safe from several threads.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "capture/frame.h"
#include "capture/session_metadata.h"

namespace facecap {

class SessionReader {
 public:
  struct Options {
    // Rewrite frames.idx (atomically) when it was missing or did not cover every record.
    bool repair_index = false;
  };

  // What opening found.
  struct Report {
    std::size_t frames = 0;             // readable records (headers valid)
    std::size_t from_index = 0;         // of which found through frames.idx
    std::size_t recovered_by_scan = 0;  // of which found by scanning frames.bin
    std::size_t damaged_headers = 0;    // damaged record headers skipped while scanning
    std::uint64_t skipped_bytes = 0;    // bytes of frames.bin skipped over damage
    std::uint64_t truncated_bytes = 0;  // bytes of an incomplete last record
    bool index_missing = false;
    bool index_incomplete = false;  // it stopped short of frames.bin or disagreed with it
    bool index_repaired = false;
    bool complete = false;              // session.json says the recording closed cleanly
    std::vector<std::string> problems;  // one line each, naming file, offset, frame
    std::string OneLine() const;
  };

  // Where a record lives.
  struct FrameRef {
    std::uint64_t offset = 0;
    std::uint64_t record_bytes = 0;
    std::uint64_t sequence = 0;
    std::int64_t timestamp_ns = 0;  // the pair's mean time
  };

  SessionReader(std::filesystem::path folder, Options options);
  explicit SessionReader(std::filesystem::path folder);
  ~SessionReader();
  SessionReader(const SessionReader&) = delete;
  SessionReader& operator=(const SessionReader&) = delete;

  const SessionMetadata& metadata() const { return metadata_; }
  const Report& report() const { return report_; }
  const std::filesystem::path& folder() const { return folder_; }
  std::size_t size() const { return frames_.size(); }
  const std::vector<FrameRef>& frames() const { return frames_; }

  // Frame i (0 ≤ i < size()). Nothing when its image data fails the CRC check (or cannot be
  // read); `problem`, if given, then says which frame, where, and why.
  std::optional<StereoFrame> Read(std::size_t i, std::string* problem = nullptr) const;
  // Reads into `frame`, reusing its buffers (for replay loops). False as Read() returns nothing.
  bool ReadInto(std::size_t i, StereoFrame& frame, std::string* problem = nullptr) const;
  // Checks every frame's CRC; returns the indices of the damaged ones.
  std::vector<std::size_t> Verify(std::vector<std::string>* problems = nullptr) const;
  // Writes frames.idx afresh from the recovered frame list (atomic replace).
  void WriteIndex() const;

 private:
  void Scan(std::uint64_t from, std::uint64_t file_size);
  bool ReadAt(std::uint64_t offset, void* out, std::size_t bytes) const;

  std::filesystem::path folder_;
  SessionMetadata metadata_;
  int fd_ = -1;
  std::vector<FrameRef> frames_;
  Report report_;
};

}  // namespace facecap
