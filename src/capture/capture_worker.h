// Runs a StereoSource on its own thread (docs/style.md "Threads at the edge") and hands frames to the
// rest of the program through a bounded drop-oldest queue. Optionally records every captured
// frame into a session on a second thread, through its own bounded queue, so a slow disk never
// stalls capture (frames the recorder could not keep up with are counted and reported).
// Errors never escape the threads: they arrive as CaptureEvents, through the callback (called
// on the worker's threads — keep it short and thread-safe) and in a list for TakeEvents().
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "capture/internal/bounded_queue.h"
#include "capture/internal/capture_event.h"
#include "capture/session_writer.h"
#include "capture/stereo_source.h"

namespace facecap {

class CaptureWorker {
 public:
  struct Options {
    std::size_t queue_capacity = 4;               // frames for the consumer (drop-oldest)
    std::size_t record_queue_capacity = 64;       // frames waiting for the disk (~2 s at 30 fps)
    std::chrono::milliseconds poll_timeout{100};  // bounds the latency of Stop()
    void Check() const;                           // throws InputError naming the field
  };
  struct Stats {
    std::uint64_t captured = 0;        // frames taken from the source
    std::uint64_t queue_dropped = 0;   // discarded because the consumer was slow
    std::uint64_t recorded = 0;        // written to the session
    std::uint64_t record_dropped = 0;  // discarded because the disk was slow
    SourceStats source;
    std::string OneLine() const;
  };
  using EventCallback = std::function<void(const CaptureEvent&)>;

  // Takes ownership of the source; nothing starts before Start().
  CaptureWorker(std::unique_ptr<StereoSource> source, Options options, EventCallback callback = {});
  explicit CaptureWorker(std::unique_ptr<StereoSource> source) : CaptureWorker(std::move(source), Options{}) {}
  ~CaptureWorker();  // Stop() and StopRecording()
  CaptureWorker(const CaptureWorker&) = delete;
  CaptureWorker& operator=(const CaptureWorker&) = delete;

  // Starts the capture thread (which starts the source; a failure there is a kError event).
  void Start();
  // Stops the capture thread and waits for it. Idempotent. Recording, if any, goes on until
  // StopRecording() so that the queued frames reach the disk.
  void Stop();
  // Waits until the capture thread ends by itself (end of stream, error) or `timeout` passes.
  bool WaitUntilStopped(std::chrono::milliseconds timeout);
  bool running() const { return running_.load(); }

  // Frames for the consumer. Closed when the capture thread ends.
  BoundedQueue<StereoFrame>& frames() { return frames_; }

  // Starts writing every captured frame to `writer` (ownership taken). Throws InputError if
  // already recording.
  void StartRecording(std::unique_ptr<SessionWriter> writer);
  // Drains the queued frames to disk, closes the session and returns its summary.
  SessionWriter::Summary StopRecording();
  bool recording() const;

  std::vector<CaptureEvent> TakeEvents();
  Stats stats() const;
  SourceInfo info() const;  // valid after kStarted

 private:
  void RunCapture();
  void RunRecorder();
  void Emit(const CaptureEvent& event);

  std::unique_ptr<StereoSource> source_;
  Options options_;
  EventCallback callback_;
  BoundedQueue<StereoFrame> frames_;
  std::thread capture_thread_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> running_{false};

  mutable std::mutex record_mutex_;  // guards writer_, record_queue_, recorder_thread_
  std::unique_ptr<SessionWriter> writer_;
  std::unique_ptr<BoundedQueue<StereoFrame>> record_queue_;
  std::thread recorder_thread_;
  std::atomic<bool> record_failed_{false};

  mutable std::mutex mutex_;  // guards the fields below
  std::vector<CaptureEvent> events_;
  Stats stats_;
  SourceInfo info_;
  std::condition_variable stopped_cv_;
};

}  // namespace facecap
