// The pipeline on a worker thread (docs/style.md "Threads at the edge"): a PipelineWorker lives on
// its own QThread, owns the StereoSource and the Pipeline, and hands the GUI only the latest
// result through a one-slot mailbox: a new result replaces one the GUI has not taken yet (counted
// as dropped), and at most one notification signal is in flight, so nothing queues up between
// the threads however slow the GUI is. Device errors end the source and arrive as a message;
// the worker and the GUI keep running.
#pragma once

#include <QImage>
#include <QObject>
#include <QString>
#include <QTimer>
#include <atomic>
#include <memory>
#include <mutex>

#include "capture/session_writer.h"
#include "capture/stereo_source.h"
#include "muscle/face_io.h"
#include "muscle/script.h"
#include "pipeline/pipeline.h"
#include "synth/synth_source.h"

namespace facecap {

// What to capture from.
struct SourceRequest {
  enum class Kind { kSynthetic, kChessboard, kSpec };
  Kind kind = Kind::kSynthetic;
  QString face = "default";  // face spec the pipeline solves for
  // kSynthetic (fps also for kChessboard: poses a second)
  double fps = 60.0;
  double noise = 2.0;
  QString performance = "all";
  bool eye_movements = true;  // the performer looks about and blinks (synth/gaze_motion.h)
  WebcamOptions webcam;       // what the synthetic performer's two webcams do (synth/webcam.h)
  double lens_k1 = 0.0;       // and their lenses' radial distortion (OpenCV's k1; a wide lens: −0.2)
  // kSpec: a source_factory.h spec (v4l2:…, dc1394, session:DIR, videos:L,R, images:L,R)
  QString spec;
  QString calibration;  // OpenCV YAML; "" = the session's own, else the paper's rig
};

// One processed frame as the GUI shows it.
struct LiveFrame {
  std::int64_t capture_ns = 0;  // steady clock (MonotonicNowNs) when the frame was captured
  std::int64_t published_ns = 0;
  std::int64_t position = -1;  // frame index in a seekable source, else −1
  std::int64_t length = 0;     // frames in a seekable source, else 0
  double fps = 0.0;            // the source's nominal rate (for the timeline)
  // A live source (cameras, the synthetic performer): its frames are stamped on the steady clock
  // when captured, so frame→face is a latency. A recording's stamps are its own: no latency.
  bool live = false;
  QImage left, right;  // RGB32 for display, `decimation` × smaller than the frames
  int decimation = 1;
  QImage left_mask, right_mask;            // the colour predicate (when asked for), same size
  std::shared_ptr<const StereoFrame> raw;  // the frame as captured (when asked for: brushing)
  FrameRecord record;
  StereoRig rig;               // the calibration the frame was processed with
  Eigen::Matrix3Xd positions;  // the solved face, deformed
  std::vector<Eigen::Isometry3d> eyes;
};

struct WorkerStats {
  std::uint64_t frames = 0;           // processed
  std::uint64_t published = 0;        // results put in the mailbox
  std::uint64_t dropped_results = 0;  // replaced in the mailbox before the GUI took them
  std::uint64_t source_overrun = 0;   // frames the source skipped because the worker was late
  int mailbox_depth = 0;              // results waiting for the GUI (0 or 1 by construction)
  int mailbox_depth_max = 0;
  double capture_fps = 0.0;  // measured over the last second
  double process_ms = 0.0;   // pipeline time of the last frame
  double skew_ms = 0.0;
  std::uint64_t dropped_camera = 0;  // dropped / unpaired by the cameras
};

class PipelineWorker : public QObject {
  Q_OBJECT

 public:
  explicit PipelineWorker(QObject* parent = nullptr);
  ~PipelineWorker() override;

  // GUI thread: the newest result, or nothing when there is none since the last call.
  std::shared_ptr<const LiveFrame> TakeLatest();
  WorkerStats stats() const;
  // Overlays the worker prepares (any thread).
  void SetMaskWanted(bool on) { mask_wanted_ = on; }
  // Publish each frame as captured too (LiveFrame::raw), for brushing colour samples on it.
  void SetRawWanted(bool on) { raw_wanted_ = on; }
  void SetDisplayDecimation(int d) { decimation_ = d < 1 ? 1 : d; }

  // Seekable sources (synthetic, sessions): any thread.
  void Seek(std::int64_t frame);
  void SetPaused(bool paused);
  // Pairs written to the recording under way (0 when none); safe from any thread.
  long recorded_frames() const { return recorded_frames_; }

 public slots:  // called through queued connections; they run on the worker thread
  void Open(const facecap::SourceRequest& request);
  void Close();
  void StartRecording(const QString& folder);
  void StopRecording();
  // Blocking-queued from the GUI: files of the running pipeline. Return "" or the error.
  QString SaveTemplate(const QString& path);
  QString SaveRbf(const QString& path);
  QString LoadTemplate(const QString& path);  // uses its neutral reference from now on
  // The solved DOFs as a muscle-parameter script: everything since recording started, else the
  // last five minutes.
  QString ExportScript(const QString& path);
  // Fits the performer from `take` (PerformerCalibration) for the running pipeline's face and
  // markers, solves with it from now on and saves it to `path`; "" or the error. `report` gets
  // a line for the user (what was fitted).
  QString CalibratePerformer(const facecap::TakeGoals& take, const QString& path, QString* report);
  // Solves with the performer of `path` (performer.json) from now on; "" or the error (a file
  // made for another face or markers is refused by name, and the solve stays as it was).
  QString LoadPerformer(const QString& path);

 signals:
  void ResultReady();  // a result is in the mailbox (at most one of these pending)
  void SourceOpened(const QString& description, const QStringList& warnings);
  void SourceFailed(const QString& message);  // the source stopped; the app keeps running
  void Notice(const QString& message);
  void RecordingChanged(bool recording, const QString& message);

 private:
  void Step();
  void Publish(const StereoFrame& frame, FrameRecord record);
  void Fail(const QString& message);
  void KeepDofs(std::int64_t capture_ns, const FrameRecord& record);
  void ResetScript();

  QTimer* timer_ = nullptr;
  std::unique_ptr<LoadedFace> face_;
  std::unique_ptr<StereoSource> source_;
  IndexedStereoSource* seekable_ = nullptr;  // source_ when it is seekable
  bool synthetic_ = false;
  std::unique_ptr<Pipeline> pipeline_;
  StereoRig rig_;
  std::unique_ptr<SessionWriter> writer_;
  Script solved_;  // solved DOFs, for ExportScript
  std::int64_t script_origin_ns_ = -1;
  bool keep_all_ = false;

  std::atomic<long> recorded_frames_{0};
  std::atomic<bool> mask_wanted_{false};
  std::atomic<bool> raw_wanted_{false};
  std::atomic<int> decimation_{1};

  mutable std::mutex mutex_;  // mailbox_, stats_
  std::shared_ptr<const LiveFrame> mailbox_;
  WorkerStats stats_;
  std::atomic<bool> signal_pending_{false};
  std::int64_t fps_window_start_ns_ = 0;
  std::uint64_t fps_window_frames_ = 0;
};

}  // namespace facecap

Q_DECLARE_METATYPE(facecap::SourceRequest)
