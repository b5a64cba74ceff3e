#include "capture/capture_worker.h"

#include <sstream>

namespace facecap {

std::string_view CaptureEventTypeName(CaptureEvent::Type type) {
  switch (type) {
    case CaptureEvent::Type::kStarted:
      return "started";
    case CaptureEvent::Type::kStopped:
      return "stopped";
    case CaptureEvent::Type::kEndOfStream:
      return "end of stream";
    case CaptureEvent::Type::kError:
      return "error";
    case CaptureEvent::Type::kNotice:
      return "notice";
    case CaptureEvent::Type::kRecordingStarted:
      return "recording started";
    case CaptureEvent::Type::kRecordingStopped:
      return "recording stopped";
    case CaptureEvent::Type::kRecordingFailed:
      return "recording failed";
  }
  return "unknown";
}

void CaptureWorker::Options::Check() const {
  if (queue_capacity == 0) throw InputError("CaptureWorker::Options.queue_capacity: must be > 0");
  if (record_queue_capacity == 0) {
    throw InputError("CaptureWorker::Options.record_queue_capacity: must be > 0");
  }
  if (poll_timeout.count() <= 0) throw InputError("CaptureWorker::Options.poll_timeout: must be > 0");
}

std::string CaptureWorker::Stats::OneLine() const {
  std::ostringstream s;
  s << captured << " captured, " << queue_dropped << " dropped by the consumer queue";
  if (recorded > 0 || record_dropped > 0) {
    s << ", " << recorded << " recorded, " << record_dropped << " not recorded (disk too slow)";
  }
  s << "; source: " << source.OneLine();
  return s.str();
}

CaptureWorker::CaptureWorker(std::unique_ptr<StereoSource> source, Options options, EventCallback callback)
    : source_(std::move(source)),
      options_(options),
      callback_(std::move(callback)),
      frames_((options.Check(), options.queue_capacity)) {
  if (!source_) throw InputError("CaptureWorker: no source");
}

CaptureWorker::~CaptureWorker() {
  Stop();
  StopRecording();
}

void CaptureWorker::Emit(const CaptureEvent& event) {
  {
    std::lock_guard lock(mutex_);
    events_.push_back(event);
  }
  if (callback_) callback_(event);
}

void CaptureWorker::Start() {
  if (capture_thread_.joinable()) {
    if (running_) return;
    capture_thread_.join();  // a previous run ended by itself
  }
  stop_ = false;
  running_ = true;
  frames_.Reopen();
  capture_thread_ = std::thread([this] { RunCapture(); });
}

void CaptureWorker::Stop() {
  stop_ = true;
  if (capture_thread_.joinable()) capture_thread_.join();
}

bool CaptureWorker::WaitUntilStopped(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  return stopped_cv_.wait_for(lock, timeout, [&] { return !running_.load(); });
}

void CaptureWorker::RunCapture() {
  auto fail = [&](std::optional<CaptureErrorKind> kind, const std::string& message) {
    Emit({CaptureEvent::Type::kError, kind, message});
  };
  bool started = false;
  try {
    source_->Start();
    started = true;
    const SourceInfo info = source_->Info();
    {
      std::lock_guard lock(mutex_);
      info_ = info;
    }
    Emit({CaptureEvent::Type::kStarted, std::nullopt, info.description});
    for (const auto& w : info.warnings) Emit({CaptureEvent::Type::kNotice, std::nullopt, w});
    while (!stop_) {
      std::optional<StereoFrame> frame = source_->Next(options_.poll_timeout);
      for (auto& n : source_->TakeNotices()) {
        Emit({CaptureEvent::Type::kNotice, std::nullopt, std::move(n)});
      }
      if (!frame) {
        if (source_->AtEnd()) {
          Emit({CaptureEvent::Type::kEndOfStream, std::nullopt, info.description});
          break;
        }
        continue;
      }
      {
        std::lock_guard lock(record_mutex_);
        if (record_queue_ && !record_failed_) record_queue_->Push(*frame);
      }
      frames_.Push(std::move(*frame));
      const SourceStats source_stats = source_->Stats();
      std::lock_guard lock(mutex_);
      ++stats_.captured;
      stats_.queue_dropped = frames_.dropped();
      stats_.source = source_stats;
    }
  } catch (const CaptureError& e) {
    fail(e.kind(), e.what());
  } catch (const std::exception& e) {
    fail(std::nullopt, e.what());
  }
  if (started) {
    try {
      source_->Stop();
    } catch (const std::exception& e) {
      Emit({CaptureEvent::Type::kNotice, std::nullopt, e.what()});
    }
  }
  frames_.Close();
  std::string summary;
  {
    std::lock_guard lock(mutex_);
    stats_.queue_dropped = frames_.dropped();
    summary = stats_.OneLine();
  }
  Emit({CaptureEvent::Type::kStopped, std::nullopt, summary});
  {
    std::lock_guard lock(mutex_);
    running_ = false;
  }
  stopped_cv_.notify_all();
}

void CaptureWorker::StartRecording(std::unique_ptr<SessionWriter> writer) {
  if (!writer) throw InputError("CaptureWorker::StartRecording: no writer");
  const std::string folder = writer->folder().string();
  {
    std::lock_guard lock(record_mutex_);
    if (writer_) throw InputError("CaptureWorker: already recording to " + writer_->folder().string());
    writer_ = std::move(writer);
    record_queue_ = std::make_unique<BoundedQueue<StereoFrame>>(options_.record_queue_capacity);
    record_failed_ = false;
    recorder_thread_ = std::thread([this] { RunRecorder(); });
  }
  Emit({CaptureEvent::Type::kRecordingStarted, std::nullopt, folder});
}

void CaptureWorker::RunRecorder() {
  // writer_ and record_queue_ are set before this thread starts and reset only after it is
  // joined, so they are read here without the lock.
  BoundedQueue<StereoFrame>& queue = *record_queue_;
  SessionWriter& writer = *writer_;
  while (true) {
    std::optional<StereoFrame> frame = queue.Pop(std::chrono::milliseconds(100));
    if (!frame) {
      if (queue.closed()) break;
      continue;
    }
    if (record_failed_) continue;  // drain
    try {
      writer.Append(*frame);
      std::lock_guard lock(mutex_);
      ++stats_.recorded;
    } catch (const CaptureError& e) {
      record_failed_ = true;
      Emit({CaptureEvent::Type::kRecordingFailed, e.kind(), e.what()});
    } catch (const std::exception& e) {
      record_failed_ = true;
      Emit({CaptureEvent::Type::kRecordingFailed, CaptureErrorKind::kWriteFailed, e.what()});
    }
  }
}

SessionWriter::Summary CaptureWorker::StopRecording() {
  std::unique_ptr<SessionWriter> writer;
  std::unique_ptr<BoundedQueue<StereoFrame>> queue;
  std::thread thread;
  {
    std::lock_guard lock(record_mutex_);
    if (!writer_) return {};
    record_queue_->Close();
    thread = std::move(recorder_thread_);
  }
  thread.join();
  {
    std::lock_guard lock(record_mutex_);
    writer = std::move(writer_);
    queue = std::move(record_queue_);
  }
  const std::uint64_t dropped = queue->dropped();
  {
    std::lock_guard lock(mutex_);
    stats_.record_dropped += dropped;
    writer->extra()["capture"] = {{"captured", stats_.captured},
                                  {"not_recorded_disk_too_slow", stats_.record_dropped},
                                  {"source", stats_.source.OneLine()}};
  }
  if (dropped > 0) {
    Emit({CaptureEvent::Type::kNotice, std::nullopt,
          writer->folder().string() + ": " + std::to_string(dropped) +
              " frames were not recorded because the disk could not keep up"});
  }
  SessionWriter::Summary summary = writer->Close();
  Emit({CaptureEvent::Type::kRecordingStopped, std::nullopt, writer->folder().string() + ": " + summary.OneLine()});
  return summary;
}

bool CaptureWorker::recording() const {
  std::lock_guard lock(record_mutex_);
  return writer_ != nullptr;
}

std::vector<CaptureEvent> CaptureWorker::TakeEvents() {
  std::lock_guard lock(mutex_);
  return std::exchange(events_, {});
}

CaptureWorker::Stats CaptureWorker::stats() const {
  std::lock_guard lock(mutex_);
  Stats s = stats_;
  std::lock_guard rlock(record_mutex_);
  if (record_queue_) s.record_dropped += record_queue_->dropped();
  return s;
}

SourceInfo CaptureWorker::info() const {
  std::lock_guard lock(mutex_);
  return info_;
}

}  // namespace facecap
