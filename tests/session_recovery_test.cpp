// Crash safety of sessions: a recorder killed with SIGKILL, a disk that fills up, a failing
// fdatasync, and damage to frames.bin / frames.idx — each must leave a session that opens,
// replays every whole frame bit-identically, and says what was lost.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <fstream>
#include <thread>

#include "capture/capture_error.h"
#include "capture/session_reader.h"
#include "capture/session_record.h"
#include "capture/session_writer.h"
#include "capture/testing/test_frames.h"

namespace facecap {
namespace {

using namespace std::chrono_literals;
using testing::FreshTempDir;
using testing::MakeTestFrame;
using testing::SameFrame;

constexpr int kW = 64;
constexpr int kH = 48;
constexpr std::uint64_t kRecordBytes = SessionRecord::kHeaderBytes + 2ULL * kW * kH * 2;

std::filesystem::path Record(const std::string& name, int frames) {
  const auto dir = FreshTempDir(name) / "s";
  SessionWriter writer(dir, SessionMetadata{});
  for (int k = 0; k < frames; ++k) writer.Append(MakeTestFrame(static_cast<std::uint64_t>(k)));
  writer.Close();
  return dir;
}

void Patch(const std::filesystem::path& file, std::uint64_t offset, std::uint8_t xor_mask) {
  std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
  f.seekg(static_cast<std::streamoff>(offset));
  char c;
  f.get(c);
  f.seekp(static_cast<std::streamoff>(offset));
  f.put(static_cast<char>(c ^ static_cast<char>(xor_mask)));
}

std::uint64_t OffsetOf(int record) {
  return SessionRecord::kFileHeaderBytes + static_cast<std::uint64_t>(record) * kRecordBytes;
}

void ExpectFramesAreTheOriginals(const SessionReader& reader, const std::vector<std::uint64_t>& sequences) {
  ASSERT_EQ(reader.size(), sequences.size());
  for (std::size_t i = 0; i < reader.size(); ++i) {
    std::string why;
    const auto f = reader.Read(i);
    ASSERT_TRUE(f) << "frame " << i;
    EXPECT_TRUE(SameFrame(*f, MakeTestFrame(sequences[i]), &why)) << "frame " << i << ": " << why;
  }
}

std::vector<std::uint64_t> Range(std::uint64_t from, std::uint64_t to) {
  std::vector<std::uint64_t> v;
  for (auto k = from; k < to; ++k) v.push_back(k);
  return v;
}

bool AnyProblemContains(const SessionReader& reader, const std::string& text) {
  for (const auto& p : reader.report().problems) {
    if (p.find(text) != std::string::npos) return true;
  }
  return false;
}

TEST(SessionRecovery, KilledRecorderLeavesAReadableSession) {
  const auto dir = FreshTempDir("kill9") / "s";
  const auto index = dir / SessionFiles::kIndex;
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    // The recorder: appends until killed. Large frames make a kill mid-record likely.
    SessionWriter::Options o;
    o.sync_interval_s = 0.2;
    SessionWriter writer(dir, SessionMetadata{}, o);
    for (std::uint64_t k = 0;; ++k) writer.Append(MakeTestFrame(k, PixelFormat::kYuyv, 640, 480));
  }
  constexpr std::uintmax_t kWanted = 20;
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  std::error_code ec;
  while (std::chrono::steady_clock::now() < deadline) {
    const auto size = std::filesystem::file_size(index, ec);
    if (!ec && size >= SessionRecord::kFileHeaderBytes + kWanted * SessionRecord::kIndexEntryBytes) break;
    std::this_thread::sleep_for(2ms);
  }
  std::this_thread::sleep_for(3ms);  // let the recorder get into the middle of some record
  ASSERT_EQ(::kill(child, SIGKILL), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status));

  SessionReader reader(dir);
  const auto& r = reader.report();
  EXPECT_GE(reader.size(), kWanted);
  EXPECT_FALSE(r.complete);
  EXPECT_TRUE(AnyProblemContains(reader, "did not finish cleanly"));
  EXPECT_EQ(r.damaged_headers, 0u);
  for (std::size_t i = 0; i < reader.size(); ++i) {
    std::string why;
    const auto f = reader.Read(i);
    ASSERT_TRUE(f) << "frame " << i;
    ASSERT_TRUE(SameFrame(*f, MakeTestFrame(i, PixelFormat::kYuyv, 640, 480), &why)) << i << ": " << why;
  }
  // Whatever was not a whole record is accounted for as truncated, nothing else is missing.
  const auto data_size = std::filesystem::file_size(dir / SessionFiles::kFrames);
  const std::uint64_t whole = reader.size() == 0 ? SessionRecord::kFileHeaderBytes
                                                 : reader.frames().back().offset + reader.frames().back().record_bytes;
  EXPECT_EQ(data_size - whole, r.truncated_bytes);
  std::printf("  killed recorder: %s\n", r.OneLine().c_str());
}

// Wraps the real calls; frames.bin writes fail with ENOSPC after `budget` bytes, or
// fdatasync fails with EIO after `syncs_ok` successful calls.
class FaultyOps final : public SessionWriterOps {
 public:
  std::size_t budget = SIZE_MAX;
  int syncs_ok = 1 << 30;
  int Open(const std::string& path, int flags, mode_t mode) override {
    const int fd = SystemSessionWriterOps().Open(path, flags, mode);
    if (path.find("frames.bin") != std::string::npos) data_fd_ = fd;
    return fd;
  }
  ssize_t Write(int fd, const void* data, std::size_t size) override {
    if (fd == data_fd_) {
      if (written_ >= budget) {
        errno = ENOSPC;
        return -1;
      }
      size = std::min(size, budget - written_);
      written_ += size;
    }
    return SystemSessionWriterOps().Write(fd, data, size);
  }
  int Fdatasync(int fd) override {
    if (fd == data_fd_ && syncs_ok-- <= 0) {
      errno = EIO;
      return -1;
    }
    return SystemSessionWriterOps().Fdatasync(fd);
  }
  int Fsync(int fd) override { return SystemSessionWriterOps().Fsync(fd); }
  int Ftruncate(int fd, off_t size) override { return SystemSessionWriterOps().Ftruncate(fd, size); }
  int Close(int fd) override { return SystemSessionWriterOps().Close(fd); }

 private:
  std::size_t written_ = 0;
  int data_fd_ = -1;
};

TEST(SessionRecovery, FullDiskKeepsEverythingWrittenAndSaysSo) {
  const auto dir = FreshTempDir("enospc") / "s";
  FaultyOps ops;
  ops.budget = SessionRecord::kFileHeaderBytes + 7 * kRecordBytes + kRecordBytes / 2;
  SessionWriter writer(dir, SessionMetadata{}, SessionWriter::Options{}, ops);
  int appended = 0;
  try {
    for (int k = 0; k < 20; ++k) {
      writer.Append(MakeTestFrame(static_cast<std::uint64_t>(k)));
      ++appended;
    }
    FAIL() << "the disk never filled";
  } catch (const CaptureError& e) {
    EXPECT_EQ(e.kind(), CaptureErrorKind::kWriteFailed);
    EXPECT_NE(std::string(e.what()).find("frames.bin"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("No space left on device"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("free disk space"), std::string::npos) << e.what();
  }
  EXPECT_EQ(appended, 7);
  EXPECT_TRUE(writer.failed());
  EXPECT_THROW(writer.Append(MakeTestFrame(99)), CaptureError);  // refuses further frames
  const auto summary = writer.Close();
  EXPECT_EQ(summary.frames, 7u);

  SessionReader reader(dir);
  ExpectFramesAreTheOriginals(reader, Range(0, 7));
  EXPECT_EQ(reader.report().truncated_bytes, 0u);  // the half record was cut back
  EXPECT_FALSE(reader.report().complete);
  EXPECT_NE(reader.metadata().end_reason.find("No space left"), std::string::npos);
  EXPECT_TRUE(AnyProblemContains(reader, "No space left"));
}

TEST(SessionRecovery, FailedSyncIsAWriteError) {
  const auto dir = FreshTempDir("eio") / "s";
  FaultyOps ops;
  ops.syncs_ok = 1;  // the one at creation
  SessionWriter writer(dir, SessionMetadata{}, SessionWriter::Options{}, ops);
  writer.Append(MakeTestFrame(0));
  try {
    writer.Sync();
    FAIL();
  } catch (const CaptureError& e) {
    EXPECT_EQ(e.kind(), CaptureErrorKind::kWriteFailed);
    EXPECT_NE(std::string(e.what()).find("Input/output error"), std::string::npos) << e.what();
  }
  writer.Close();
  SessionReader reader(dir);
  ExpectFramesAreTheOriginals(reader, {0});
}

TEST(SessionRecovery, CorruptImageDataIsReportedAndSkipped) {
  const auto dir = Record("corrupt_pixels", 10);
  Patch(dir / SessionFiles::kFrames, OffsetOf(4) + SessionRecord::kHeaderBytes + 1000, 0x5A);
  SessionReader reader(dir);
  EXPECT_EQ(reader.size(), 10u);  // the header is sound; the damage shows on reading
  std::string problem;
  EXPECT_FALSE(reader.Read(4, &problem));
  EXPECT_NE(problem.find("frame 4"), std::string::npos) << problem;
  EXPECT_NE(problem.find("CRC"), std::string::npos) << problem;
  std::vector<std::string> problems;
  EXPECT_EQ(reader.Verify(&problems), (std::vector<std::size_t>{4}));
  ASSERT_EQ(problems.size(), 1u);
  std::string why;
  EXPECT_TRUE(SameFrame(*reader.Read(5), MakeTestFrame(5), &why)) << why;
}

TEST(SessionRecovery, DamagedRecordHeaderIsSkippedByResynchronising) {
  const auto dir = Record("corrupt_header", 10);
  Patch(dir / SessionFiles::kFrames, OffsetOf(3) + 20, 0xFF);
  SessionReader reader(dir);
  const auto& r = reader.report();
  EXPECT_EQ(r.damaged_headers, 1u);
  EXPECT_EQ(r.skipped_bytes, kRecordBytes);
  EXPECT_EQ(r.from_index, 3u);
  EXPECT_EQ(r.recovered_by_scan, 6u);
  EXPECT_TRUE(AnyProblemContains(reader, "damaged record at offset " + std::to_string(OffsetOf(3))));
  ExpectFramesAreTheOriginals(reader, {0, 1, 2, 4, 5, 6, 7, 8, 9});
}

TEST(SessionRecovery, TruncatedLastRecordIsReported) {
  const auto dir = Record("truncated", 6);
  std::filesystem::resize_file(dir / SessionFiles::kFrames, OffsetOf(5) + 500);
  SessionReader reader(dir);
  EXPECT_EQ(reader.report().truncated_bytes, 500u);
  EXPECT_TRUE(AnyProblemContains(reader, "incomplete last record"));
  ExpectFramesAreTheOriginals(reader, Range(0, 5));
  // A cut inside the record header too.
  std::filesystem::resize_file(dir / SessionFiles::kFrames, OffsetOf(5) + 40);
  SessionReader again(dir);
  EXPECT_EQ(again.report().truncated_bytes, 40u);
  EXPECT_EQ(again.size(), 5u);
}

TEST(SessionRecovery, IndexIsRebuiltFromTheDataFile) {
  const auto dir = Record("noindex", 8);
  std::filesystem::remove(dir / SessionFiles::kIndex);
  SessionReader::Options o;
  o.repair_index = true;
  {
    SessionReader reader(dir, o);
    EXPECT_TRUE(reader.report().index_missing);
    EXPECT_TRUE(reader.report().index_repaired);
    EXPECT_EQ(reader.report().recovered_by_scan, 8u);
    ExpectFramesAreTheOriginals(reader, Range(0, 8));
  }
  SessionReader reopened(dir);
  EXPECT_EQ(reopened.report().from_index, 8u);
  EXPECT_FALSE(reopened.report().index_missing);
}

TEST(SessionRecovery, StaleOrTornIndexIsCompletedByScanning) {
  const auto dir = Record("stale_index", 8);
  // The index lost its last 3 entries and half of another (as after a kill).
  const auto index = dir / SessionFiles::kIndex;
  std::filesystem::resize_file(index, SessionRecord::kFileHeaderBytes + 4 * SessionRecord::kIndexEntryBytes + 10);
  SessionReader reader(dir);
  EXPECT_EQ(reader.report().from_index, 4u);
  EXPECT_EQ(reader.report().recovered_by_scan, 4u);
  EXPECT_TRUE(reader.report().index_incomplete);
  ExpectFramesAreTheOriginals(reader, Range(0, 8));
  // A damaged entry: the index is trusted up to it only.
  Patch(index, SessionRecord::kFileHeaderBytes + 2 * SessionRecord::kIndexEntryBytes + 3, 0x01);
  SessionReader again(dir);
  EXPECT_EQ(again.report().from_index, 2u);
  ExpectFramesAreTheOriginals(again, Range(0, 8));
}

TEST(SessionRecovery, NotAFramesFileIsAnInputError) {
  const auto dir = Record("notframes", 1);
  std::ofstream(dir / SessionFiles::kFrames, std::ios::binary) << "GIF89a this is not it";
  try {
    SessionReader reader(dir);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("frames.bin: not a facecap frames file"), std::string::npos) << e.what();
  }
}

TEST(SessionRecovery, EmptySessionFromAnEarlyKillOpens) {
  const auto dir = Record("early_kill", 0);
  std::filesystem::resize_file(dir / SessionFiles::kFrames, 0);
  SessionReader reader(dir);
  EXPECT_EQ(reader.size(), 0u);
  EXPECT_FALSE(reader.report().problems.empty());
}

}  // namespace
}  // namespace facecap
