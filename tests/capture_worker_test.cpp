// BoundedQueue and CaptureWorker: drop-oldest counting, clean start/stop, errors as events
// (no device, busy, unsupported format, unplugged mid-capture), end of stream, and recording
// through the worker including a disk that fills up.
#include "capture/capture_worker.h"

#include <gtest/gtest.h>
#include <linux/videodev2.h>

#include <atomic>
#include <cerrno>
#include <thread>

#include "capture/session_reader.h"
#include "capture/testing/fake_v4l2_device.h"
#include "capture/testing/test_frames.h"
#include "capture/v4l2_stereo_source.h"

namespace facecap {
namespace {

using namespace std::chrono_literals;
using testing::MakeTestFrame;

// A finite in-memory source of test frames.
class ListSource final : public StereoSource {
 public:
  explicit ListSource(int n, std::chrono::milliseconds delay = 0ms) : n_(n), delay_(delay) {}
  void Start() override { started_ = true; }
  void Stop() override { stopped_ = true; }
  std::optional<StereoFrame> Next(std::chrono::milliseconds) override {
    if (next_ >= n_) return std::nullopt;
    if (delay_.count() > 0) std::this_thread::sleep_for(delay_);
    return MakeTestFrame(static_cast<std::uint64_t>(next_++));
  }
  bool AtEnd() const override { return next_ >= n_; }
  SourceInfo Info() const override {
    SourceInfo i;
    i.kind = "list";
    i.description = "test list";
    return i;
  }
  SourceStats Stats() const override { return {}; }
  std::atomic<bool> started_{false}, stopped_{false};

 private:
  int n_;
  int next_ = 0;
  std::chrono::milliseconds delay_;
};

bool HasEvent(const std::vector<CaptureEvent>& events, CaptureEvent::Type type,
              std::optional<CaptureErrorKind> kind = std::nullopt, std::string* message = nullptr) {
  for (const auto& e : events) {
    if (e.type == type && (!kind || e.error_kind == kind)) {
      if (message) *message = e.message;
      return true;
    }
  }
  return false;
}

TEST(BoundedQueue, DropsOldestAndCounts) {
  BoundedQueue<int> q(3);
  for (int i = 0; i < 10; ++i) q.Push(i);
  EXPECT_EQ(q.size(), 3u);
  EXPECT_EQ(q.dropped(), 7u);
  EXPECT_EQ(q.pushed(), 10u);
  EXPECT_EQ(*q.TryPop(), 7);
  EXPECT_EQ(*q.TryPop(), 8);
  EXPECT_EQ(*q.Pop(10ms), 9);
  EXPECT_FALSE(q.Pop(5ms));
}

TEST(BoundedQueue, CloseWakesWaitersAndRefusesPushes) {
  BoundedQueue<int> q(2);
  std::thread t([&] {
    std::this_thread::sleep_for(20ms);
    q.Close();
  });
  const auto start = std::chrono::steady_clock::now();
  EXPECT_FALSE(q.Pop(5s));
  EXPECT_LT(std::chrono::steady_clock::now() - start, 2s);
  t.join();
  EXPECT_FALSE(q.Push(1));
  q.Reopen();
  EXPECT_TRUE(q.Push(1));
}

TEST(BoundedQueue, ProducersAndConsumersUnderContention) {
  BoundedQueue<int> q(8);
  std::atomic<int> popped{0};
  std::vector<std::thread> threads;
  for (int p = 0; p < 3; ++p) {
    threads.emplace_back([&] {
      for (int i = 0; i < 1000; ++i) q.Push(i);
    });
  }
  std::thread consumer([&] {
    while (auto v = q.Pop(200ms)) ++popped;
  });
  for (auto& t : threads) t.join();
  consumer.join();
  EXPECT_EQ(static_cast<std::uint64_t>(popped.load()) + q.dropped() + q.size(), 3000u);
}

TEST(CaptureWorker, DeliversAllFramesThenEndOfStream) {
  auto source = std::make_unique<ListSource>(20);
  ListSource* raw = source.get();
  CaptureWorker::Options o;
  o.queue_capacity = 64;
  std::atomic<int> callbacks{0};
  CaptureWorker worker(std::move(source), o, [&](const CaptureEvent&) { ++callbacks; });
  worker.Start();
  std::vector<StereoFrame> got;
  while (auto f = worker.frames().Pop(1s)) got.push_back(std::move(*f));
  ASSERT_TRUE(worker.WaitUntilStopped(2s));
  ASSERT_EQ(got.size(), 20u);
  for (std::size_t i = 0; i < got.size(); ++i) EXPECT_EQ(got[i].sequence, i);
  const auto events = worker.TakeEvents();
  EXPECT_TRUE(HasEvent(events, CaptureEvent::Type::kStarted));
  EXPECT_TRUE(HasEvent(events, CaptureEvent::Type::kEndOfStream));
  EXPECT_TRUE(HasEvent(events, CaptureEvent::Type::kStopped));
  EXPECT_EQ(callbacks.load(), static_cast<int>(events.size()));
  EXPECT_TRUE(raw->started_);
  EXPECT_TRUE(raw->stopped_);
  EXPECT_EQ(worker.stats().captured, 20u);
}

TEST(CaptureWorker, SlowConsumerDropsOldestAndCounts) {
  CaptureWorker::Options o;
  o.queue_capacity = 2;
  CaptureWorker worker(std::make_unique<ListSource>(50), o);
  worker.Start();
  ASSERT_TRUE(worker.WaitUntilStopped(5s));
  std::vector<std::uint64_t> seqs;
  while (auto f = worker.frames().TryPop()) seqs.push_back(f->sequence);
  EXPECT_EQ(seqs, (std::vector<std::uint64_t>{48, 49}));  // the newest survive
  EXPECT_EQ(worker.stats().queue_dropped, 48u);
}

TEST(CaptureWorker, StopIsPromptAndRestartable) {
  FakeV4l2Ops fake;
  FakeV4l2DeviceConfig cfg;
  cfg.realtime = true;
  fake.AddDevice("/dev/video0", cfg);
  fake.AddDevice("/dev/video2", cfg);
  CaptureWorker worker(MakeV4l2StereoSource("/dev/video0", "/dev/video2", {}, {}, fake));
  for (int round = 0; round < 2; ++round) {
    worker.Start();
    ASSERT_TRUE(worker.frames().Pop(2s)) << "round " << round;
    const auto start = std::chrono::steady_clock::now();
    worker.Stop();
    EXPECT_LT(std::chrono::steady_clock::now() - start, 1s);
    EXPECT_FALSE(worker.running());
    EXPECT_FALSE(fake.state("/dev/video0").open);
    EXPECT_FALSE(fake.state("/dev/video2").open);
    while (worker.frames().TryPop()) {
    }
  }
}

struct ErrorCase {
  const char* name;
  FakeV4l2DeviceConfig right;
  const char* right_path;
  CaptureErrorKind kind;
};

class CaptureWorkerErrors : public ::testing::TestWithParam<ErrorCase> {};

TEST_P(CaptureWorkerErrors, BecomeEvents) {
  const ErrorCase& c = GetParam();
  FakeV4l2Ops fake;
  fake.AddDevice("/dev/video0", {});
  fake.AddDevice("/dev/video2", c.right);
  CaptureWorker worker(MakeV4l2StereoSource("/dev/video0", c.right_path, {}, {}, fake));
  worker.Start();
  ASSERT_TRUE(worker.WaitUntilStopped(5s));
  std::string message;
  const auto events = worker.TakeEvents();
  EXPECT_TRUE(HasEvent(events, CaptureEvent::Type::kError, c.kind, &message)) << c.name << ": events " << events.size();
  EXPECT_NE(message.find(c.right_path), std::string::npos) << message;
  EXPECT_TRUE(HasEvent(events, CaptureEvent::Type::kStopped));
  EXPECT_TRUE(worker.frames().closed());
  EXPECT_FALSE(fake.state("/dev/video0").open);
}

FakeV4l2DeviceConfig Busy() {
  FakeV4l2DeviceConfig c;
  c.open_errno = EBUSY;
  return c;
}
FakeV4l2DeviceConfig Rgb() {
  FakeV4l2DeviceConfig c;
  c.formats = {{V4L2_PIX_FMT_RGB24, "RGB3", {{640, 480}}, {30}}};
  return c;
}
FakeV4l2DeviceConfig Unplugs() {
  FakeV4l2DeviceConfig c;
  c.unplug_after = 10;
  return c;
}

INSTANTIATE_TEST_SUITE_P(
    Kinds, CaptureWorkerErrors,
    ::testing::Values(ErrorCase{"no device", {}, "/dev/video9", CaptureErrorKind::kNoDevice},
                      ErrorCase{"busy", Busy(), "/dev/video2", CaptureErrorKind::kDeviceBusy},
                      ErrorCase{"format", Rgb(), "/dev/video2", CaptureErrorKind::kUnsupportedFormat},
                      ErrorCase{"unplugged", Unplugs(), "/dev/video2", CaptureErrorKind::kUnplugged}),
    [](const auto& info) {
      std::string n = info.param.name;
      for (auto& ch : n) ch = ch == ' ' ? '_' : ch;
      return n;
    });

TEST(CaptureWorker, ControlWarningsBecomeNotices) {
  FakeV4l2Ops fake;
  FakeV4l2DeviceConfig cfg;
  cfg.unsupported_controls = {V4L2_CID_EXPOSURE_AUTO};
  fake.AddDevice("/dev/video0", cfg);
  fake.AddDevice("/dev/video2", {});
  CaptureWorker worker(MakeV4l2StereoSource("/dev/video0", "/dev/video2", {}, {}, fake));
  worker.Start();
  ASSERT_TRUE(worker.frames().Pop(2s));
  worker.Stop();
  std::string message;
  EXPECT_TRUE(HasEvent(worker.TakeEvents(), CaptureEvent::Type::kNotice, std::nullopt, &message));
  EXPECT_NE(message.find("V4L2_CID_EXPOSURE_AUTO"), std::string::npos) << message;
}

TEST(CaptureWorker, RecordsEveryCapturedFrame) {
  const auto dir = testing::FreshTempDir("worker_record") / "session";
  CaptureWorker::Options o;
  o.record_queue_capacity = 1000;
  CaptureWorker worker(std::make_unique<ListSource>(40), o);
  SessionMetadata meta;
  meta.width = 64;
  meta.height = 48;
  worker.StartRecording(std::make_unique<SessionWriter>(dir, meta));
  worker.Start();
  ASSERT_TRUE(worker.WaitUntilStopped(5s));
  const auto summary = worker.StopRecording();
  EXPECT_EQ(summary.frames, 40u);
  EXPECT_FALSE(summary.failed);
  SessionReader reader(dir);
  ASSERT_EQ(reader.size(), 40u);
  EXPECT_TRUE(reader.report().complete);
  EXPECT_TRUE(reader.metadata().extra.contains("capture"));
  std::string why;
  EXPECT_TRUE(testing::SameFrame(*reader.Read(39), MakeTestFrame(39), &why)) << why;
  EXPECT_TRUE(HasEvent(worker.TakeEvents(), CaptureEvent::Type::kRecordingStopped));
}

// Fails every write to frames.bin once `budget` bytes went through: a full disk.
class FullDiskOps final : public SessionWriterOps {
 public:
  explicit FullDiskOps(std::size_t budget) : budget_(budget) {}
  int Open(const std::string& path, int flags, mode_t mode) override {
    const int fd = SystemSessionWriterOps().Open(path, flags, mode);
    if (path.size() >= 10 && path.compare(path.size() - 10, 10, "frames.bin") == 0) data_fd_ = fd;
    return fd;
  }
  ssize_t Write(int fd, const void* data, std::size_t size) override {
    if (fd == data_fd_) {
      if (written_ >= budget_) {
        errno = ENOSPC;
        return -1;
      }
      size = std::min(size, budget_ - written_);  // a short write first, as a real disk does
      written_ += size;
    }
    return SystemSessionWriterOps().Write(fd, data, size);
  }
  int Fdatasync(int fd) override { return SystemSessionWriterOps().Fdatasync(fd); }
  int Fsync(int fd) override { return SystemSessionWriterOps().Fsync(fd); }
  int Ftruncate(int fd, off_t size) override { return SystemSessionWriterOps().Ftruncate(fd, size); }
  int Close(int fd) override { return SystemSessionWriterOps().Close(fd); }

 private:
  std::size_t budget_;
  std::size_t written_ = 0;
  int data_fd_ = -1;
};

TEST(CaptureWorker, FullDiskIsAnEventAndCaptureGoesOn) {
  const auto dir = testing::FreshTempDir("worker_full_disk") / "session";
  const std::size_t record = 96 + 2 * 64 * 48 * 2;
  FullDiskOps ops(16 + 5 * record + 1000);  // room for 5 records and a bit
  CaptureWorker::Options o;
  o.queue_capacity = 100;
  o.record_queue_capacity = 1000;
  CaptureWorker worker(std::make_unique<ListSource>(30, 1ms), o);
  worker.StartRecording(std::make_unique<SessionWriter>(dir, SessionMetadata{}, SessionWriter::Options{}, ops));
  worker.Start();
  ASSERT_TRUE(worker.WaitUntilStopped(5s));
  const auto summary = worker.StopRecording();
  EXPECT_TRUE(summary.failed);
  EXPECT_EQ(summary.frames, 5u);
  const auto events = worker.TakeEvents();
  std::string message;
  ASSERT_TRUE(HasEvent(events, CaptureEvent::Type::kRecordingFailed, CaptureErrorKind::kWriteFailed, &message));
  EXPECT_NE(message.find("No space left on device"), std::string::npos) << message;
  EXPECT_NE(message.find("5 frames already written are kept"), std::string::npos) << message;
  EXPECT_FALSE(HasEvent(events, CaptureEvent::Type::kError));
  EXPECT_EQ(worker.stats().captured, 30u);  // capture went on

  SessionReader reader(dir);
  EXPECT_EQ(reader.size(), 5u);
  EXPECT_EQ(reader.report().truncated_bytes, 0u);  // the partial record was cut off
  EXPECT_FALSE(reader.report().complete);
  for (std::size_t i = 0; i < reader.size(); ++i) {
    std::string why;
    EXPECT_TRUE(testing::SameFrame(*reader.Read(i), MakeTestFrame(i), &why)) << why;
  }
}

}  // namespace
}  // namespace facecap
