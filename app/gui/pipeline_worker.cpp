#include "pipeline_worker.h"

#include <sched.h>

#include <QDir>
#include <opencv2/imgproc.hpp>

#include "capture/camera_stream.h"
#include "capture/capture_error.h"
#include "capture/session_reader.h"
#include "capture/source_factory.h"
#include "muscle/script.h"
#include "util/error.h"

namespace facecap {
namespace {

// The frame as 32-bit RGB for display, `d` times smaller (area-averaged), through OpenCV.
QImage ToDisplay(const Image& image, int d) {
  // 32-bit (QImage::Format_RGB32 is B, G, R, 0xff in memory, OpenCV's BGRA): the raster paint
  // engine draws it without converting every frame, which it must do for 24-bit RGB.
  if (image.empty()) return {};
  cv::Mat bgra;
  switch (image.format) {
    case PixelFormat::kYuyv:
    case PixelFormat::kUyvy: {
      const cv::Mat src(image.height, image.width, CV_8UC2, const_cast<std::uint8_t*>(image.data.data()),
                        static_cast<size_t>(image.stride));
      cv::cvtColor(src, bgra, image.format == PixelFormat::kYuyv ? cv::COLOR_YUV2BGRA_YUYV : cv::COLOR_YUV2BGRA_UYVY);
      break;
    }
    case PixelFormat::kBgr: {
      const cv::Mat src(image.height, image.width, CV_8UC3, const_cast<std::uint8_t*>(image.data.data()),
                        static_cast<size_t>(image.stride));
      cv::cvtColor(src, bgra, cv::COLOR_BGR2BGRA);
      break;
    }
    case PixelFormat::kGrey: {
      const cv::Mat src(image.height, image.width, CV_8UC1, const_cast<std::uint8_t*>(image.data.data()),
                        static_cast<size_t>(image.stride));
      cv::cvtColor(src, bgra, cv::COLOR_GRAY2BGRA);
      break;
    }
  }
  if (d > 1) cv::resize(bgra, bgra, cv::Size(image.width / d, image.height / d), 0, 0, cv::INTER_AREA);
  QImage out(bgra.cols, bgra.rows, QImage::Format_RGB32);
  for (int y = 0; y < bgra.rows; ++y) {
    std::memcpy(out.scanLine(y), bgra.ptr(y), static_cast<size_t>(bgra.cols) * 4);
  }
  return out;
}

// Pixels the colour predicate accepts, sampled every `d` pixels, as translucent magenta.
QImage PredicateMask(const Image& image, const ColourPredicate& predicate, int d) {
  if (image.format != PixelFormat::kYuyv && image.format != PixelFormat::kUyvy) return {};
  const bool yuyv = image.format == PixelFormat::kYuyv;
  QImage mask(image.width / d, image.height / d, QImage::Format_ARGB32_Premultiplied);
  mask.fill(Qt::transparent);
  const QRgb on = qRgba(200, 0, 200, 200);
  for (int my = 0; my < mask.height(); ++my) {
    const std::uint8_t* row = image.row(my * d);
    auto* out = reinterpret_cast<QRgb*>(mask.scanLine(my));
    for (int mx = 0; mx < mask.width(); ++mx) {
      const int x = mx * d;
      const std::uint8_t* pair = row + (x / 2) * 4;
      const std::uint8_t y = yuyv ? pair[(x & 1) * 2] : pair[1 + (x & 1) * 2];
      const std::uint8_t u = yuyv ? pair[1] : pair[0];
      const std::uint8_t v = yuyv ? pair[3] : pair[2];
      if (predicate.Test(y, u, v)) out[mx] = on;
    }
  }
  return mask;
}

}  // namespace

PipelineWorker::PipelineWorker(QObject* parent) : QObject(parent) {
  qRegisterMetaType<facecap::SourceRequest>();
  timer_ = new QTimer(this);
  timer_->setInterval(0);
  connect(timer_, &QTimer::timeout, this, &PipelineWorker::Step);
}

PipelineWorker::~PipelineWorker() {
  if (writer_) writer_->Close();
  if (source_) source_->Stop();
}

std::shared_ptr<const LiveFrame> PipelineWorker::TakeLatest() {
  const std::lock_guard lock(mutex_);
  signal_pending_ = false;
  stats_.mailbox_depth = 0;
  return std::exchange(mailbox_, nullptr);
}

WorkerStats PipelineWorker::stats() const {
  const std::lock_guard lock(mutex_);
  return stats_;
}

void PipelineWorker::Seek(std::int64_t frame) {
  const std::lock_guard lock(mutex_);
  if (seekable_) seekable_->Seek(frame);
}

void PipelineWorker::SetPaused(bool paused) {
  const std::lock_guard lock(mutex_);
  if (seekable_) seekable_->SetPaused(paused);
}

void PipelineWorker::Open(const SourceRequest& request) {
  Close();
  try {
    face_ = std::make_unique<LoadedFace>(LoadFace(request.face.toStdString()));
    std::unique_ptr<StereoSource> source;
    IndexedStereoSource* seekable = nullptr;
    QStringList warnings;
    if (request.kind == SourceRequest::Kind::kSynthetic) {
      SynthOptions o;
      o.fps = request.fps;
      o.noise_sigma = request.noise;
      o.keep_bgr = false;
      o.webcam = request.webcam;
      o.gaze.enabled = request.eye_movements;
      o.blinks.enabled = request.eye_movements;
      o.rig.distortion[0] = request.lens_k1;  // the rig's calibration below carries it
      // The camera should not take the CPU the app needs: noise cycled over 16 frames, unless an
      // effect renders the whole image every frame.
      o.background_noise_frames = o.NeedsFreshNoise() ? 0 : 16;
      // Nor hold up the viewport's threads: they run at the camera's next yield point, not the
      // scheduler's next tick (RenderOptions::yield_point; docs/performance.md, "Frame-to-face latency").
      o.render.yield_point = [] { sched_yield(); };
      auto performer = std::make_unique<SyntheticPerformer>(
          &face_->face, PerformanceByName(*face_, request.performance.toStdString()), o);
      rig_ = CalibrationOf(performer->rig());
      auto synth = MakeSynthStereoSource(std::move(performer));
      seekable = synth.get();
      source = std::move(synth);
    } else if (request.kind == SourceRequest::Kind::kChessboard) {
      ChessboardSourceOptions o;
      o.pacing.fps = request.fps;
      rig_ = CalibrationOf(MakeStereoRig(o.rig));
      auto board = MakeChessboardSource(o);
      seekable = board.get();
      source = std::move(board);
    } else {
      const SourceSpec spec = SourceSpec::Parse(request.spec.toStdString());
      std::filesystem::path calibration = request.calibration.toStdString();
      if (spec.kind == SourceSpec::Kind::kSession && calibration.empty()) {
        const SessionMetadata meta = ReadSessionMetadata(spec.left);
        if (!meta.calibration.empty()) calibration = std::filesystem::path(spec.left) / meta.calibration;
      }
      // Recordings (sessions, image folders, videos) are replayed through a seekable source, so
      // the timeline can scrub them; live cameras as they come.
      if (auto recording = OpenSeekableRecording(spec)) {
        seekable = recording.get();
        source = std::move(recording);
      } else {
        source = OpenStereoSource(spec);
      }
      if (calibration.empty()) {
        rig_ = StereoRig::PaperDefault();
        warnings << tr(
            "No calibration given: using the paper's rig (640×480, f = 770 px, 150 mm "
            "vertical baseline). Calibrate with Tools ▸ Calibration wizard.");
      } else {
        rig_ = StereoRig::Load(calibration);
      }
    }
    source->Start();
    const SourceInfo info = source->Info();
    for (const std::string& w : info.warnings) warnings << QString::fromStdString(w);
    PipelineOptions po;
    if (info.fps > 0.0) po.fps = info.fps;
    // The synthetic webcams' rolling shutter is known: the tracker brings each row back to the
    // frame's instant (docs/method.md "Unsynchronised cameras").
    if (request.kind == SourceRequest::Kind::kSynthetic) po.tracker.readout_ms = request.webcam.readout_ms;
    pipeline_ =
        std::make_unique<Pipeline>(face_.get(), rig_, ColourPredicate::DefaultBlue(), TemplateForFace(face_->face), po);
    {
      const std::lock_guard lock(mutex_);
      source_ = std::move(source);
      seekable_ = seekable;
      synthetic_ = request.kind == SourceRequest::Kind::kSynthetic;
      stats_ = WorkerStats{};
    }
    fps_window_start_ns_ = MonotonicNowNs();
    fps_window_frames_ = 0;
    ResetScript();
    timer_->start();
    emit SourceOpened(QString::fromStdString(info.description), warnings);
  } catch (const std::exception& e) {
    Fail(QString::fromUtf8(e.what()));
  }
}

void PipelineWorker::Close() {
  timer_->stop();
  if (writer_) StopRecording();
  const std::lock_guard lock(mutex_);
  if (source_) source_->Stop();
  seekable_ = nullptr;
  source_.reset();
  pipeline_.reset();
}

void PipelineWorker::Fail(const QString& message) {
  Close();
  emit SourceFailed(message);
}

void PipelineWorker::Step() {
  if (!source_ || !pipeline_) {
    timer_->stop();
    return;
  }
  std::optional<StereoFrame> frame;
  try {
    frame = source_->Next(std::chrono::milliseconds(5));
    for (const std::string& n : source_->TakeNotices()) emit Notice(QString::fromStdString(n));
  } catch (const std::exception& e) {
    Fail(tr("The capture stopped: %1").arg(QString::fromUtf8(e.what())));
    return;
  }
  if (!frame) {
    if (source_->AtEnd()) {
      timer_->stop();
      emit Notice(tr("The source has ended."));
    }
    return;
  }
  if (writer_) {
    try {
      writer_->Append(*frame);
      recorded_frames_ = static_cast<long>(writer_->summary().frames);
    } catch (const std::exception& e) {
      const auto summary = writer_->Close();
      writer_.reset();
      emit RecordingChanged(
          false, tr("Recording stopped: %1 (%2 frames kept)").arg(QString::fromUtf8(e.what())).arg(summary.frames));
    }
  }
  FrameRecord record;
  try {
    record = pipeline_->Process(*frame);
  } catch (const std::exception& e) {  // e.g. frames of another size than the calibration
    Fail(QString::fromUtf8(e.what()));
    return;
  }
  KeepDofs(frame->left.timestamp_ns, record);
  // The synthetic performer holds its neutral face (the performance's first second) until the
  // neutral reference is captured, as a performer is asked to: on a slow machine the frames of
  // that second alone may not be enough.
  if (synthetic_ && seekable_ && !record.neutral_ready &&
      static_cast<double>(seekable_->position()) > 0.8 * seekable_->fps()) {
    seekable_->Seek(0);
  }
  Publish(*frame, std::move(record));
}

void PipelineWorker::Publish(const StereoFrame& frame, FrameRecord record) {
  auto live = std::make_shared<LiveFrame>();
  live->capture_ns = frame.left.timestamp_ns;
  live->rig = rig_;
  const int d = decimation_;
  live->decimation = d;
  live->left = ToDisplay(frame.left.image, d);
  live->right = ToDisplay(frame.right.image, d);
  if (raw_wanted_) live->raw = std::make_shared<const StereoFrame>(frame);
  if (mask_wanted_) {
    const ColourPredicate predicate = ColourPredicate::DefaultBlue();
    live->left_mask = PredicateMask(frame.left.image, predicate, d);
    live->right_mask = PredicateMask(frame.right.image, predicate, d);
  }
  if (record.dofs.size() == face_->face.DofCount()) {
    pipeline_->deformer().Deform(record.dofs, &live->positions);
    for (size_t e = 0; e < face_->face.rig.eyes.size(); ++e) {
      live->eyes.push_back(pipeline_->deformer().EyeFromNeutral(record.dofs, static_cast<int>(e)));
    }
  }
  const SourceInfo info = source_->Info();
  const SourceStats s = source_->Stats();
  live->fps = info.fps;
  live->live = info.live;
  if (seekable_) {
    live->position = seekable_->position();
    live->length = seekable_->length();
  }
  const double process_ms = record.times.total_us / 1000.0;
  live->record = std::move(record);
  const std::int64_t now = MonotonicNowNs();
  live->published_ns = now;
  ++fps_window_frames_;
  bool notify = false;
  {
    const std::lock_guard lock(mutex_);
    ++stats_.frames;
    ++stats_.published;
    if (mailbox_) ++stats_.dropped_results;
    mailbox_ = std::move(live);
    stats_.mailbox_depth = 1;
    stats_.mailbox_depth_max = std::max(stats_.mailbox_depth_max, 1);
    stats_.process_ms = process_ms;
    stats_.source_overrun = s.overrun;
    stats_.skew_ms = static_cast<double>(s.last_skew_ns) / 1e6;
    stats_.dropped_camera = s.dropped_left + s.dropped_right + s.unpaired_left + s.unpaired_right;
    if (now - fps_window_start_ns_ >= 1'000'000'000) {
      stats_.capture_fps =
          static_cast<double>(fps_window_frames_) * 1e9 / static_cast<double>(now - fps_window_start_ns_);
      fps_window_start_ns_ = now;
      fps_window_frames_ = 0;
    }
    notify = !signal_pending_.exchange(true);
  }
  if (notify) emit ResultReady();
}

void PipelineWorker::KeepDofs(std::int64_t capture_ns, const FrameRecord& record) {
  if (!record.neutral_ready || record.dofs.size() != face_->face.DofCount()) return;
  if (script_origin_ns_ < 0) script_origin_ns_ = capture_ns;
  const double t = static_cast<double>(capture_ns - script_origin_ns_) / 1e9;
  if (!solved_.times.empty() && t <= solved_.times.back()) return;
  solved_.AddKey(t, record.dofs);
  // Outside a recording only the last five minutes are kept, so memory stays flat.
  if (!keep_all_ && t - solved_.times.front() > 330.0) {
    size_t cut = 0;
    while (cut < solved_.times.size() && solved_.times[cut] < t - 300.0) ++cut;
    solved_.times.erase(solved_.times.begin(), solved_.times.begin() + static_cast<std::ptrdiff_t>(cut));
    solved_.values.erase(solved_.values.begin(), solved_.values.begin() + static_cast<std::ptrdiff_t>(cut));
  }
}

void PipelineWorker::ResetScript() {
  solved_ = Script{};
  solved_.fps = source_ ? source_->Info().fps : 30.0;
  if (!(solved_.fps > 0.0)) solved_.fps = 30.0;
  solved_.face = face_ ? face_->face.name : std::string();
  if (face_) solved_.dof_names = face_->face.DofNames();
  script_origin_ns_ = -1;
  keep_all_ = false;
}

QString PipelineWorker::ExportScript(const QString& path) {
  if (solved_.times.empty()) {
    return tr(
        "No solved DOFs yet: capture a performer (the DOFs are solved once the neutral "
        "reference has been captured).");
  }
  try {
    Script out = solved_;
    const double t0 = out.times.front();
    for (double& t : out.times) t -= t0;
    SaveScript(out, path.toStdString());
    return {};
  } catch (const std::exception& e) {
    return QString::fromUtf8(e.what());
  }
}

void PipelineWorker::StartRecording(const QString& folder) {
  if (!source_) {
    emit RecordingChanged(false, tr("Nothing to record: open a capture source first."));
    return;
  }
  try {
    const SessionMetadata meta = MetadataForRecording(source_->Info(), nullptr, 30.0, true);
    const std::filesystem::path dir = folder.toStdString();
    writer_ = std::make_unique<SessionWriter>(dir, meta);
    recorded_frames_ = 0;
    rig_.Save(dir / "calib.yml");
    ResetScript();
    keep_all_ = true;  // the script of a recording is kept whole until another source opens
    emit RecordingChanged(true, tr("Recording to %1").arg(folder));
  } catch (const std::exception& e) {
    writer_.reset();
    emit RecordingChanged(false, tr("Cannot record: %1").arg(QString::fromUtf8(e.what())));
  }
}

void PipelineWorker::StopRecording() {
  if (!writer_) return;
  const SessionWriter::Summary summary = writer_->Close();
  const QString folder = QString::fromStdString(writer_->folder().string());
  writer_.reset();
  emit RecordingChanged(false, summary.failed
                                   ? tr("Recording ended with an error: %1").arg(QString::fromStdString(summary.error))
                                   : tr("Recorded %1 frames to %2").arg(summary.frames).arg(folder));
}

QString PipelineWorker::SaveTemplate(const QString& path) {
  if (!pipeline_) return tr("No pipeline is running: open a capture source first.");
  try {
    MarkerTemplate t = pipeline_->marker_template();
    t.neutral = pipeline_->neutral();
    t.Save(path.toStdString());
    return {};
  } catch (const std::exception& e) {
    return QString::fromUtf8(e.what());
  }
}

QString PipelineWorker::CalibratePerformer(const TakeGoals& take, const QString& path, QString* report) {
  if (!pipeline_) return tr("No pipeline is running: open a capture source first.");
  try {
    PerformerFitOptions fit;
    fit.presets = &face_->presets;
    const PerformerModel model =
        FitPerformer(pipeline_->ik_solver(), take, PipelineOptions().ik, fit, "the calibration take");
    // Saved before it is applied: a file that cannot be written leaves the solve as it was.
    model.Save(path.toStdString(), face_->face.mm_per_unit);
    pipeline_->SetPerformer(model);
    if (report != nullptr) {
      if (model.explained_by_face) {
        *report = tr("The face model already explains this performer (IK residual median %1 mm over %2 frames): "
                     "nothing to correct.")
                      .arg(model.residual_mm_median_before, 0, 'f', 2)
                      .arg(model.frames);
      } else {
        QStringList gains;
        for (std::size_t k = 0; k < model.dof_names.size(); ++k) {
          const double g = model.gain[static_cast<Eigen::Index>(k)];
          if (g != 1.0) gains << QString("%1 ×%2").arg(QString::fromStdString(model.dof_names[k])).arg(g, 0, 'f', 2);
        }
        *report = tr("Fitted from %1 frames: IK residual median %2 → %3 mm. Gains: %4.")
                      .arg(model.frames)
                      .arg(model.residual_mm_median_before, 0, 'f', 2)
                      .arg(model.residual_mm_median_after, 0, 'f', 2)
                      .arg(gains.isEmpty() ? tr("none") : gains.join(", "));
      }
    }
    return {};
  } catch (const std::exception& e) {
    return QString::fromUtf8(e.what());
  }
}

QString PipelineWorker::LoadPerformer(const QString& path) {
  if (!pipeline_) return tr("No pipeline is running: open a capture source first.");
  try {
    const PerformerModel model = PerformerModel::Load(path.toStdString());
    model.CheckFor(face_->face, pipeline_->ik_solver().bindings(), path.toStdString());
    pipeline_->SetPerformer(model);
    return {};
  } catch (const std::exception& e) {
    return QString::fromUtf8(e.what());
  }
}

QString PipelineWorker::SaveRbf(const QString& path) {
  if (!pipeline_) return tr("No pipeline is running: open a capture source first.");
  if (pipeline_->marker_map().empty()) {
    return tr(
        "No RBF map yet: the neutral reference is captured during the first second of "
        "tracking; wait until the status bar says the DOFs are solved.");
  }
  try {
    RbfFile file{pipeline_->marker_map(), face_->face.name, {}};
    for (const TemplateMarker& m : pipeline_->marker_template().markers) file.marker_names.push_back(m.name);
    facecap::SaveRbf(file, path.toStdString());
    return {};
  } catch (const std::exception& e) {
    return QString::fromUtf8(e.what());
  }
}

QString PipelineWorker::LoadTemplate(const QString& path) {
  if (!pipeline_) return tr("No pipeline is running: open a capture source first.");
  try {
    const MarkerTemplate t = MarkerTemplate::Load(path.toStdString());
    if (t.size() != pipeline_->marker_template().size()) {
      return tr("%1 has %2 markers but the face %3 has %4; use a template made for this face.")
          .arg(path)
          .arg(t.size())
          .arg(QString::fromStdString(face_->face.name))
          .arg(pipeline_->marker_template().size());
    }
    if (!t.neutral.valid) return tr("%1 holds no neutral reference; save it after the neutral is captured.").arg(path);
    pipeline_->SetNeutral(t.neutral);
    return {};
  } catch (const std::exception& e) {
    return QString::fromUtf8(e.what());
  }
}

}  // namespace facecap
