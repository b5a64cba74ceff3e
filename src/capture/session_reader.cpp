#include "capture/session_reader.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <sstream>

#include "capture/crc32c.h"
#include "capture/session_record.h"
#include "util/error.h"
#include "util/file_util.h"

namespace facecap {

std::string SessionReader::Report::OneLine() const {
  std::ostringstream s;
  s << frames << " frames";
  if (recovered_by_scan > 0) s << " (" << recovered_by_scan << " recovered beyond the index)";
  if (!complete) s << "; recording did not finish cleanly";
  if (damaged_headers > 0) s << "; " << damaged_headers << " damaged records skipped";
  if (truncated_bytes > 0) s << "; incomplete last record (" << truncated_bytes << " bytes) lost";
  if (index_missing) s << "; index missing (rebuilt)";
  return s.str();
}

SessionReader::SessionReader(std::filesystem::path folder) : SessionReader(std::move(folder), Options{}) {}

SessionReader::SessionReader(std::filesystem::path folder, Options options) : folder_(std::move(folder)) {
  metadata_ = ReadSessionMetadata(folder_);
  report_.complete = metadata_.complete;
  const std::filesystem::path data_path = folder_ / SessionFiles::kFrames;
  fd_ = ::open(data_path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) {
    throw InputError(data_path.string() + ": cannot open the session's frames (" + std::strerror(errno) + ")");
  }
  struct stat st {};
  ::fstat(fd_, &st);
  const auto file_size = static_cast<std::uint64_t>(st.st_size);
  const std::string data_name = data_path.string();
  if (file_size < SessionRecord::kFileHeaderBytes) {
    report_.truncated_bytes = file_size;
    report_.problems.push_back(data_name + ": shorter than its 16-byte header (" + std::to_string(file_size) +
                               " bytes); the session holds no frames");
  } else {
    std::uint8_t head[SessionRecord::kFileHeaderBytes];
    if (!ReadAt(0, head, sizeof head) || std::memcmp(head, SessionRecord::kDataFileHeader.data(), 8) != 0) {
      ::close(fd_);
      fd_ = -1;
      throw InputError(data_name + ": not a facecap frames file (bad header)");
    }
    if (head[8] != SessionRecord::kVersion || head[9] || head[10] || head[11]) {
      ::close(fd_);
      fd_ = -1;
      throw InputError(data_name + ": frames file version " + std::to_string(head[8]) +
                       " is not supported (this facecap reads version 1)");
    }
  }

  // The index, as far as it agrees with the data.
  std::uint64_t pos = SessionRecord::kFileHeaderBytes;
  const std::filesystem::path index_path = folder_ / SessionFiles::kIndex;
  std::error_code ec;
  if (!std::filesystem::exists(index_path, ec)) {
    report_.index_missing = true;
    report_.problems.push_back(index_path.string() + ": missing; frames found by scanning " + SessionFiles::kFrames);
  } else if (file_size >= SessionRecord::kFileHeaderBytes) {
    const std::string index = ReadTextFile(index_path);
    const auto* p = reinterpret_cast<const std::uint8_t*>(index.data());
    std::size_t at = SessionRecord::kFileHeaderBytes;
    if (index.size() < at || std::memcmp(p, SessionRecord::kIndexFileHeader.data(), 8) != 0) {
      report_.index_incomplete = true;
      report_.problems.push_back(index_path.string() + ": bad header; ignored");
      at = index.size();
    }
    for (; at + SessionRecord::kIndexEntryBytes <= index.size(); at += SessionRecord::kIndexEntryBytes) {
      const auto entry = SessionRecord::DecodeIndex(p + at);
      if (!entry || entry->offset != pos || pos + entry->record_bytes > file_size) break;
      std::uint8_t rh[SessionRecord::kHeaderBytes];
      if (!ReadAt(pos, rh, sizeof rh)) break;
      const auto header = SessionRecord::Decode(rh);
      if (!header || header->sequence != entry->sequence || header->RecordBytes() != entry->record_bytes) {
        break;
      }
      frames_.push_back({pos, header->RecordBytes(), header->sequence, entry->timestamp_ns});
      pos += header->RecordBytes();
    }
    report_.from_index = frames_.size();
  }
  if (file_size > pos) Scan(pos, file_size);
  report_.frames = frames_.size();
  if (report_.recovered_by_scan > 0 && !report_.index_missing) {
    report_.index_incomplete = true;
    report_.problems.push_back(index_path.string() + ": covered " + std::to_string(report_.from_index) + " of " +
                               std::to_string(report_.frames) +
                               " frames (the recorder stopped before updating it); the rest were "
                               "found by scanning " +
                               SessionFiles::kFrames);
  }
  if (!metadata_.complete) {
    report_.problems.insert(report_.problems.begin(),
                            folder_.string() +
                                ": the recording did not finish cleanly (the "
                                "recorder was killed, crashed, lost power or ran out of disk); " +
                                std::to_string(report_.frames) + " frames recovered" +
                                (metadata_.end_reason.empty() ? "" : " — " + metadata_.end_reason));
  }
  if (options.repair_index && (report_.index_missing || report_.index_incomplete)) {
    WriteIndex();
    report_.index_repaired = true;
  }
}

SessionReader::~SessionReader() {
  if (fd_ >= 0) ::close(fd_);
}

bool SessionReader::ReadAt(std::uint64_t offset, void* out, std::size_t bytes) const {
  auto* p = static_cast<std::uint8_t*>(out);
  while (bytes > 0) {
    const ssize_t n = ::pread(fd_, p, bytes, static_cast<off_t>(offset));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    p += n;
    offset += static_cast<std::uint64_t>(n);
    bytes -= static_cast<std::size_t>(n);
  }
  return true;
}

void SessionReader::Scan(std::uint64_t pos, std::uint64_t file_size) {
  const std::string name = (folder_ / SessionFiles::kFrames).string();
  std::uint8_t rh[SessionRecord::kHeaderBytes];
  while (pos < file_size) {
    if (file_size - pos < SessionRecord::kHeaderBytes) {
      report_.truncated_bytes = file_size - pos;
      report_.problems.push_back(name + ": incomplete last record at offset " + std::to_string(pos) + " (" +
                                 std::to_string(file_size - pos) + " bytes, an interrupted write); ignored");
      return;
    }
    std::optional<SessionRecord::Header> header;
    if (ReadAt(pos, rh, sizeof rh)) header = SessionRecord::Decode(rh);
    if (header) {
      if (pos + header->RecordBytes() > file_size) {
        report_.truncated_bytes = file_size - pos;
        report_.problems.push_back(name + ": incomplete last record (frame sequence " +
                                   std::to_string(header->sequence) + ") at offset " + std::to_string(pos) + ": " +
                                   std::to_string(file_size - pos) + " of " + std::to_string(header->RecordBytes()) +
                                   " bytes (an interrupted write); ignored");
        return;
      }
      frames_.push_back({pos, header->RecordBytes(), header->sequence,
                         (header->cameras[0].timestamp_ns + header->cameras[1].timestamp_ns) / 2});
      ++report_.recovered_by_scan;
      pos += header->RecordBytes();
      continue;
    }
    // Damaged header: find the next position with the magic and a valid header.
    const std::uint64_t bad = pos;
    std::uint64_t next = file_size;
    std::vector<std::uint8_t> chunk(1 << 20);
    std::uint64_t at = pos + 1;
    bool found = false;
    while (!found && at + SessionRecord::kHeaderBytes <= file_size) {
      const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(chunk.size(), file_size - at));
      if (!ReadAt(at, chunk.data(), n)) break;
      for (std::size_t k = 0; k + 4 <= n; ++k) {
        if (chunk[k] != 'F' || chunk[k + 1] != 'C' || chunk[k + 2] != 'F' || chunk[k + 3] != 'R') continue;
        std::uint8_t cand[SessionRecord::kHeaderBytes];
        if (ReadAt(at + k, cand, sizeof cand) && SessionRecord::Decode(cand)) {
          next = at + k;
          found = true;
          break;
        }
      }
      if (n <= 3) break;
      at += n - 3;  // overlap so a magic across the chunk border is seen
    }
    ++report_.damaged_headers;
    report_.skipped_bytes += next - bad;
    report_.problems.push_back(name + ": damaged record at offset " + std::to_string(bad) +
                               (found ? "; skipped " + std::to_string(next - bad) + " bytes to the next valid record"
                                      : "; nothing readable after it (" + std::to_string(next - bad) + " bytes lost)"));
    pos = next;
  }
}

bool SessionReader::ReadInto(std::size_t i, StereoFrame& frame, std::string* problem) const {
  if (i >= frames_.size()) {
    throw InputError(folder_.string() + ": frame " + std::to_string(i) + " out of range (" +
                     std::to_string(frames_.size()) + " frames)");
  }
  const FrameRef& ref = frames_[i];
  auto fail = [&](const std::string& why) {
    if (problem) {
      *problem = (folder_ / SessionFiles::kFrames).string() + ": frame " + std::to_string(i) + " (sequence " +
                 std::to_string(ref.sequence) + ", offset " + std::to_string(ref.offset) + "): " + why + "; skipped";
    }
    return false;
  };
  std::uint8_t rh[SessionRecord::kHeaderBytes];
  if (!ReadAt(ref.offset, rh, sizeof rh)) return fail("cannot read the record header");
  const auto header = SessionRecord::Decode(rh);
  if (!header) return fail("damaged record header");
  CameraFrame* cams[2] = {&frame.left, &frame.right};
  std::uint64_t at = ref.offset + SessionRecord::kHeaderBytes;
  std::uint32_t crc = 0;
  for (int k = 0; k < 2; ++k) {
    const SessionRecord::Camera& c = header->cameras[k];
    Image& im = cams[k]->image;
    im.width = static_cast<int>(c.width);
    im.height = static_cast<int>(c.height);
    im.stride = static_cast<int>(c.stride);
    im.format = c.format;
    im.data.resize(c.bytes);
    if (!ReadAt(at, im.data.data(), c.bytes)) return fail("cannot read the image data");
    crc = Crc32c(im.data.data(), c.bytes, crc);
    at += c.bytes;
    cams[k]->timestamp_ns = c.timestamp_ns;
    cams[k]->sequence = c.sequence;
  }
  if (crc != header->payload_crc) return fail("image data damaged (CRC mismatch)");
  frame.sequence = header->sequence;
  return true;
}

std::optional<StereoFrame> SessionReader::Read(std::size_t i, std::string* problem) const {
  StereoFrame frame;
  if (!ReadInto(i, frame, problem)) return std::nullopt;
  return frame;
}

std::vector<std::size_t> SessionReader::Verify(std::vector<std::string>* problems) const {
  std::vector<std::size_t> bad;
  StereoFrame frame;
  for (std::size_t i = 0; i < frames_.size(); ++i) {
    std::string problem;
    if (!ReadInto(i, frame, &problem)) {
      bad.push_back(i);
      if (problems) problems->push_back(problem);
    }
  }
  return bad;
}

void SessionReader::WriteIndex() const {
  std::string out(reinterpret_cast<const char*>(SessionRecord::kIndexFileHeader.data()),
                  SessionRecord::kFileHeaderBytes);
  std::uint8_t entry_bytes[SessionRecord::kIndexEntryBytes];
  for (const FrameRef& f : frames_) {
    SessionRecord::IndexEntry e;
    e.offset = f.offset;
    e.sequence = f.sequence;
    e.timestamp_ns = f.timestamp_ns;
    e.record_bytes = static_cast<std::uint32_t>(f.record_bytes);
    SessionRecord::EncodeIndex(e, entry_bytes);
    out.append(reinterpret_cast<const char*>(entry_bytes), sizeof entry_bytes);
  }
  WriteFileAtomic(folder_ / SessionFiles::kIndex, out);
}

}  // namespace facecap
