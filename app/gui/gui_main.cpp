// facecap: the desktop application. `facecap --help` lists the options.
#include <QApplication>
#include <QCommandLineParser>
#include <QDockWidget>
#include <QElapsedTimer>
#include <QFile>
#include <QJsonArray>
#include <QJsonDocument>
#include <QJsonObject>
#include <QScreen>
#include <QSettings>
#include <QSurfaceFormat>
#include <QThread>
#include <QTimer>
#include <algorithm>
#include <cstdio>
#include <map>
#if defined(__GLIBC__)
#include <malloc.h>
#endif
#include <string>
#include <vector>

#include "calibration_wizard.h"
#include "main_window.h"
#include "muscle_editor.h"
#include "source_dialog.h"
#include "tracking_panel.h"
#include "util/process_stats.h"

namespace {

// --measure: the GUI thread's time per kind of event and receiver (paints of each widget class,
// the queued hand-over of a result, timers), to say which part of the window costs the live
// face its frame time. Times are inclusive: a window's UpdateRequest holds its widgets' paints.
class ProfilingApplication : public QApplication {
 public:
  using QApplication::QApplication;
  void EnableProfile() { profiling_ = true; }
  void ResetProfile() { costs_.clear(); }
  QJsonArray ProfileJson(double seconds) const {
    std::vector<std::pair<QString, Cost>> sorted(costs_.begin(), costs_.end());
    std::sort(sorted.begin(), sorted.end(), [](const auto& a, const auto& b) { return a.second.ms > b.second.ms; });
    QJsonArray out;
    for (size_t i = 0; i < sorted.size() && i < 12; ++i) {
      const auto& [name, c] = sorted[i];
      out.append(QJsonObject{{"event", name},
                             {"ms_per_s", c.ms / seconds},
                             {"per_s", static_cast<double>(c.count) / seconds},
                             {"max_ms", c.max_ms}});
    }
    return out;
  }

  bool notify(QObject* receiver, QEvent* event) override {
    // The GUI thread's events only (notify also runs in the pipeline thread, for its timer).
    if (!profiling_ || QThread::currentThread() != thread()) return QApplication::notify(receiver, event);
    const QEvent::Type type = event->type();
    const char* kind = type == QEvent::Paint           ? "Paint"
                       : type == QEvent::UpdateRequest ? "UpdateRequest"
                       : type == QEvent::MetaCall      ? "MetaCall"
                       : type == QEvent::Timer         ? "Timer"
                                                       : nullptr;
    if (!kind) return QApplication::notify(receiver, event);
    // Named before: handling the event may delete the receiver.
    const QString name = QString("%1 %2").arg(kind, receiver->metaObject()->className());
    QElapsedTimer clock;
    clock.start();
    const bool result = QApplication::notify(receiver, event);
    const double ms = static_cast<double>(clock.nsecsElapsed()) / 1e6;
    Cost& c = costs_[name];
    c.ms += ms;
    c.max_ms = std::max(c.max_ms, ms);
    ++c.count;
    return result;
  }

 private:
  struct Cost {
    double ms = 0.0, max_ms = 0.0;
    std::uint64_t count = 0;
  };
  bool profiling_ = false;
  std::map<QString, Cost> costs_;
};

bool SaveImage(const QImage& image, const QString& path) {
  if (image.save(path)) return true;
  std::fprintf(stderr, "facecap: cannot save the screenshot to %s\n", qPrintable(path));
  return false;
}

void SetDefaultSurfaceFormat() {
  QSurfaceFormat format;
  format.setVersion(3, 3);
  format.setProfile(QSurfaceFormat::CoreProfile);
  format.setDepthBufferSize(24);
  // Multisampling quadruples the fragment work, which a software rasteriser (Mesa's llvmpipe
  // under Xvfb) pays on the CPU the pipeline needs; it is kept for hardware OpenGL only.
  format.setSamples(qEnvironmentVariableIsSet("LIBGL_ALWAYS_SOFTWARE") ? 0 : 4);
  QSurfaceFormat::setDefaultFormat(format);
}

// The command line's options (they must outlive the parser's use of them).
struct CommandLineOptions {
  QCommandLineOption face{"face", "Face: default, geoface, geoface:DIR or a face path.", "FACE", "default"};
  QCommandLineOption demo{"demo",
                          "Start on the built-in default: the default head and the synthetic "
                          "performer running the six expressions at 60 frames/s."};
  QCommandLineOption source{"source",
                            "Capture from SPEC (v4l2:/dev/video0,/dev/video2 | dc1394 | "
                            "session:DIR | videos:L,R | images:L,R).",
                            "SPEC"};
  QCommandLineOption calib{"calib", "Stereo calibration (OpenCV YAML) for --source.", "FILE"};
  QCommandLineOption fps{"fps", "Rate of the synthetic performer in --demo.", "FPS", "60"};
  QCommandLineOption webcam{"webcam-effects",
                            "With --demo: what the synthetic performer's webcams do, KEY=VALUE,… (right_offset_ms, "
                            "jpeg_quality, exposure_wander, white_balance_wander, readout_ms, exposure_ms, "
                            "defocus_right_px, …; docs/method.md \"Synthetic webcams\").",
                            "LIST"};
  QCommandLineOption expression{"expression", "Show this expression preset.", "NAME"};
  QCommandLineOption view{"view", "Camera: front, three-quarter or side.", "VIEW", "front"};
  QCommandLineOption muscles{"muscles", "Draw the muscles."};
  QCommandLineOption wire{"wireframe", "Draw the wireframe."};
  QCommandLineOption detail{"mesh-detail",
                            "Face mesh detail: auto (a reduced mesh when OpenGL runs in software), "
                            "full or reduced.",
                            "DETAIL"};
  QCommandLineOption shot{"screenshot", "Save the whole window (or --panel) to FILE before quitting.", "FILE"};
  QCommandLineOption panel{"panel",
                           "What --screenshot saves: window, cameras, expressions, muscles, "
                           "source (the source dialog) or calibration (the wizard).",
                           "NAME", "window"};
  QCommandLineOption overlays{"overlays", "Camera overlays on: any of mask,candidates,markers,labels,epipolar.",
                              "LIST"};
  QCommandLineOption select{"select-marker", "Select marker INDEX (its epipolar lines are drawn).", "INDEX"};
  QCommandLineOption quit{"quit-after", "Quit after SECONDS.", "SECONDS"};
  QCommandLineOption measure{"measure",
                             "Measure frame-to-face latency, drops and queue depth for SECONDS "
                             "(after 3 s of warm-up), write --report and quit.",
                             "SECONDS"};
  QCommandLineOption report{"report", "JSON report of --measure.", "FILE", "facecap-measure.json"};
  QCommandLineOption trace{"trace",
                           "With --measure: one CSV line per painted frame (stage timestamps, latency, "
                           "whether the camera views, the chart or the sliders repainted before it).",
                           "FILE"};
  QCommandLineOption size{"size", "Window size WxH.", "WxH", "1600x1000"};
  QCommandLineOption no_settings{"no-settings", "Neither restore nor save the window layout and settings."};
  QCommandLineOption dock{"dock", "Bring a dock to the front: muscles or tracking.", "DOCK"};
  QCommandLineOption edit{"edit-muscle", "Select this muscle in the muscle editor.", "NAME"};
  QCommandLineOption motion{"motion", "Draw motion vectors from the neutral face."};
  QCommandLineOption find{"find-markers", "Find and label the markers in the tracking preview."};
  QCommandLineOption osc{"osc", "Stream the DOFs over OSC (UDP) to HOST:PORT.", "HOST:PORT"};
  QCommandLineOption vmc{"vmc", "With --osc: also send VMC blendshapes (/VMC/Ext/Blend/*)."};
  QCommandLineOption map{"osc-mapping", "With --vmc or --livelink: DOF -> blendshape map (JSON).", "FILE"};
  QCommandLineOption livelink{"livelink", "Stream to Unreal's Live Link Face source at HOST[:PORT] (port 11111).",
                              "HOST[:PORT]"};
  QCommandLineOption remote{"remote-control",
                            "Record takes when told, as the Live Link Face app: OSC /RecordStart SLATE TAKE and "
                            "/RecordStop on [ADDRESS:]PORT (loopback unless an address is given; the app's port "
                            "is 8000).",
                            "[ADDRESS:]PORT"};
  QCommandLineOption takes{"takes", "With --remote-control: the folder of the takes (each a session).", "DIR",
                           "facecap-takes"};
};

// Gives `parser` the options (and --help, --version) and processes the command line.
void ParseCommandLine(const CommandLineOptions& o, const QCoreApplication& app, QCommandLineParser* parser) {
  parser->setApplicationDescription("Live stereo marker capture and muscle-driven face animation.");
  parser->addHelpOption();
  parser->addVersionOption();
  parser->addOptions({o.face,    o.demo,   o.source, o.calib, o.fps,         o.webcam,   o.expression, o.view,
                      o.muscles, o.wire,   o.detail, o.shot,  o.panel,       o.overlays, o.select,     o.quit,
                      o.measure, o.report, o.trace,  o.size,  o.no_settings, o.dock,     o.edit,       o.motion,
                      o.find,    o.osc,    o.vmc,    o.map,   o.livelink,    o.remote,   o.takes});
  parser->process(app);
}

// --size, when scripted or when no saved geometry is restored.
void ApplyWindowSize(const QCommandLineParser& parser, const CommandLineOptions& o, bool scripted,
                     facecap::MainWindow& window) {
  if (scripted || !QSettings().contains("window/geometry")) {
    const QStringList size = parser.value(o.size).split('x');
    if (size.size() == 2) window.resize(size[0].toInt(), size[1].toInt());
  }
}

// The face and how the viewport shows it (--face, --expression, --view, --muscles, --wireframe,
// --mesh-detail, --motion); false (after saying why) for an unknown mesh detail.
bool ApplyViewOptions(const QCommandLineParser& parser, const CommandLineOptions& o, facecap::MainWindow& window) {
  if (!window.OpenFace(parser.value(o.face)) && parser.value(o.face) != "default") {
    window.OpenFace("default");
  }
  if (parser.isSet(o.expression)) window.ApplyPreset(parser.value(o.expression));
  const QString view = parser.value(o.view);
  window.viewport()->SetView(view == "side"            ? facecap::FaceViewport::View::kSide
                             : view == "three-quarter" ? facecap::FaceViewport::View::kThreeQuarter
                                                       : facecap::FaceViewport::View::kFront);
  window.viewport()->SetShowMuscles(parser.isSet(o.muscles));
  window.viewport()->SetWireframe(parser.isSet(o.wire));
  if (parser.isSet(o.detail) && !window.SetMeshDetail(parser.value(o.detail), /*remember=*/false)) {
    std::fprintf(stderr, "facecap: --mesh-detail %s: give auto, full or reduced\n", qPrintable(parser.value(o.detail)));
    return false;
  }
  window.viewport()->SetShowMotion(parser.isSet(o.motion));
  return true;
}

// The docks and the camera views (--dock, --find-markers, --edit-muscle, --overlays,
// --select-marker).
void ApplyDockOptions(const QCommandLineParser& parser, const CommandLineOptions& o, facecap::MainWindow& window) {
  if (parser.value(o.dock) == "muscles") window.muscle_editor()->raise();
  if (parser.value(o.dock) == "tracking") window.tracking_panel()->raise();
  if (parser.isSet(o.find)) window.tracking_panel()->FindMarkers();
  if (parser.isSet(o.edit) && window.face()) {
    window.muscle_editor()->raise();
    window.muscle_editor()->SelectMuscle(window.face()->face.rig.MuscleIndex(parser.value(o.edit).toStdString()));
  }
  if (parser.isSet(o.overlays)) {
    const QStringList on = parser.value(o.overlays).split(',');
    for (const char* name : {"mask", "candidates", "markers", "labels", "epipolar"}) {
      if (auto* a = window.findChild<QAction*>(QString("overlay_") + name)) a->setChecked(on.contains(name));
    }
  }
  if (parser.isSet(o.select)) window.stereo_view()->SetSelectedMarker(parser.value(o.select).toInt());
}

// --osc, --livelink and --remote-control.
void StartStreams(const QCommandLineParser& parser, const CommandLineOptions& o, facecap::MainWindow& window) {
  if (parser.isSet(o.osc)) {
    window.StartOscStream(parser.value(o.osc), parser.isSet(o.vmc), parser.value(o.map));
  }
  if (parser.isSet(o.livelink)) window.StartLiveLink(parser.value(o.livelink), parser.value(o.map));
  if (parser.isSet(o.remote)) window.StartRemoteControl(parser.value(o.remote), parser.value(o.takes));
}

// Opens the source asked for: --source, the synthetic chessboard for --panel calibration, or the
// synthetic performer (--demo, --measure); false (after saying why) for bad --webcam-effects.
bool OpenRequestedSource(const QCommandLineParser& parser, const CommandLineOptions& o, facecap::MainWindow& window) {
  if (parser.isSet(o.source)) {
    facecap::SourceRequest r;
    r.kind = facecap::SourceRequest::Kind::kSpec;
    r.spec = parser.value(o.source);
    r.calibration = parser.value(o.calib);
    r.face = parser.value(o.face);
    window.OpenSource(r);
  } else if (parser.value(o.panel) == "calibration") {
    facecap::SourceRequest r;  // the wizard is shown on the synthetic chessboard
    r.kind = facecap::SourceRequest::Kind::kChessboard;
    r.fps = 4.0;
    window.OpenSource(r);
  } else if (parser.isSet(o.demo) || parser.isSet(o.measure)) {
    facecap::SourceRequest r;
    r.fps = parser.value(o.fps).toDouble();
    try {
      r.webcam = facecap::WebcamOptions::Parse(parser.value(o.webcam).toStdString());
    } catch (const std::exception& e) {
      std::fprintf(stderr, "facecap: --webcam-effects: %s\n", e.what());
      return false;
    }
    r.face = parser.value(o.face);
    window.OpenSource(r);
  }
  return true;
}

// The dialog --panel opened over the window, if any (at most one of them is set).
struct Panels {
  facecap::SourceDialog* source_dialog = nullptr;
  facecap::CalibrationWizard* wizard = nullptr;
};

// Opens the source dialog (--panel source) or the calibration wizard (--panel calibration).
Panels OpenPanel(const QString& panel, facecap::MainWindow& window) {
  Panels panels;
  if (panel == "source") {
    panels.source_dialog = new facecap::SourceDialog(window.source_request(), &window);
    panels.source_dialog->show();
  } else if (panel == "calibration") {
    facecap::CalibrationWizard* wizard = new facecap::CalibrationWizard(&window);
    panels.wizard = wizard;
    QObject::connect(&window, &facecap::MainWindow::FrameShown, wizard, &facecap::CalibrationWizard::SetFrame);
    // Scripted: capture each chessboard pose once, then calibrate.
    auto* last_pose = new std::int64_t(-1);
    QObject::connect(&window, &facecap::MainWindow::FrameShown, wizard,
                     [wizard, last_pose](std::shared_ptr<const facecap::LiveFrame> f) {
                       if (f->position <= *last_pose || wizard->views() >= 10) return;
                       *last_pose = f->position;
                       wizard->AddViewPair(f->left, f->right);
                       if (wizard->views() == 10) wizard->Calibrate();
                     });
    wizard->show();
  }
  return panels;
}

// The --measure report over `seconds`: frames, drops, queues, latencies and their stages, the GUI
// thread's events, memory and sizes.
QJsonObject MeasurementReport(facecap::MainWindow& window, const ProfilingApplication& app, double seconds,
                              long rss_start_kb) {
  const facecap::LiveMeasurement& m = window.measurement();
  const facecap::WorkerStats w = window.worker()->stats();
  QJsonObject o;
  o["seconds"] = seconds;
  o["source"] = "synthetic performer, default head, six expressions";
  o["frames_processed"] = static_cast<double>(w.frames);
  o["frames_shown"] = static_cast<double>(m.frames_shown);
  o["frames_painted"] = static_cast<double>(m.frames_painted);
  o["viewport_draws_total"] = static_cast<double>(window.viewport()->frames_drawn());  // since start
  o["results_dropped"] = static_cast<double>(w.dropped_results);
  o["source_frames_skipped"] = static_cast<double>(w.source_overrun);
  o["queue_depth_max"] = w.mailbox_depth_max;
  o["queue_depth_final"] = w.mailbox_depth;
  o["capture_fps"] = w.capture_fps;
  o["latency_ms_p50"] = m.latency.Percentile(0.5);
  o["latency_ms_p99"] = m.latency.Percentile(0.99);
  o["latency_ms_max"] = m.latency.max_ms();
  o["latency_samples"] = static_cast<double>(m.latency.count());
  const std::pair<const char*, const facecap::LatencyHistogram*> stages[] = {
      {"process", &m.process}, {"deliver", &m.deliver}, {"wait_paint", &m.wait_paint}, {"draw", &m.draw}};
  QJsonObject breakdown;
  for (const auto& [name, h] : stages) {
    breakdown[name] = QJsonObject{{"p50", h->Percentile(0.5)}, {"p99", h->Percentile(0.99)}};
  }
  o["latency_stages_ms"] = breakdown;
  o["gui_thread_events"] = app.ProfileJson(seconds);
  o["rss_kb_start"] = static_cast<double>(rss_start_kb);
  o["rss_kb_end"] = static_cast<double>(facecap::ResidentSetKb());
  o["window_size"] = QString("%1x%2").arg(window.width()).arg(window.height());
  o["viewport_size"] = QString("%1x%2").arg(window.viewport()->width()).arg(window.viewport()->height());
  o["gl_renderer"] = window.viewport()->renderer();
  o["skin_triangles_drawn"] = window.viewport()->skin_triangles_drawn();
  return o;
}

// --measure: after 3 s of warm-up, measures for SECONDS, then writes and prints the report and
// quits.
void ScheduleMeasurement(const QCommandLineParser& parser, const CommandLineOptions& o, facecap::MainWindow& window,
                         ProfilingApplication& app) {
  const double seconds = parser.value(o.measure).toDouble();
  const QString report = parser.value(o.report);
  auto* rss_start = new long(0);
  app.EnableProfile();
  const QString trace = parser.value(o.trace);
  QTimer::singleShot(3000, &window, [&window, &app, rss_start, trace] {
    window.ResetMeasurement();
    QString error;
    if (!trace.isEmpty() && !window.StartFrameTrace(trace, &error)) {
      std::fprintf(stderr, "facecap: %s (the measurement goes on without it)\n", qPrintable(error));
    }
    app.ResetProfile();
    *rss_start = facecap::ResidentSetKb();
  });
  QTimer::singleShot(static_cast<int>((3.0 + seconds) * 1000.0), &window, [&window, &app, rss_start, seconds, report] {
    window.StopFrameTrace();  // its lines end with the frames the report counts
    const QJsonObject result = MeasurementReport(window, app, seconds, *rss_start);
    QFile file(report);
    if (!file.open(QIODevice::WriteOnly) || file.write(QJsonDocument(result).toJson()) < 0) {
      std::fprintf(stderr, "facecap: cannot write the report %s\n", qPrintable(report));
      QApplication::exit(1);
      return;
    }
    std::printf("%s", QJsonDocument(result).toJson().constData());
    QApplication::quit();
  });
}

// What --screenshot saves: the --panel dialog or dock, or the whole window; false (after saying
// so) for a panel that does not exist.
bool GrabScreenshot(facecap::MainWindow& window, const QString& panel, const Panels& panels, QImage* image) {
  if (panels.source_dialog) {
    *image = panels.source_dialog->grab().toImage();
  } else if (panels.wizard) {
    *image = panels.wizard->grab().toImage();
  } else if (panel == "window") {
    *image = window.Screenshot();
  } else {
    const QString name = panel == "cameras" ? "stereo_dock" : panel == "expressions" ? "chart_dock" : "dof_dock";
    auto* dock = window.findChild<QDockWidget*>(name);
    if (!dock) {
      std::fprintf(stderr, "facecap: --panel %s: no such panel\n", qPrintable(panel));
      return false;
    }
    *image = dock->grab().toImage();
  }
  return true;
}

// --quit-after: quits after SECONDS, saving --screenshot first.
void ScheduleQuit(const QCommandLineParser& parser, const CommandLineOptions& o, facecap::MainWindow& window,
                  const QString& panel, const Panels& panels) {
  const int ms = static_cast<int>(parser.value(o.quit).toDouble() * 1000.0);
  const QString shot = parser.value(o.shot);
  QTimer::singleShot(ms, &window, [&window, shot, panel, panels] {
    if (!shot.isEmpty()) {
      QImage image;
      if (!GrabScreenshot(window, panel, panels, &image)) {
        QApplication::exit(2);
        return;
      }
      if (!SaveImage(image, shot)) {
        QApplication::exit(1);
        return;
      }
    }
    QApplication::quit();
  });
}

}  // namespace

int main(int argc, char** argv) {
#if defined(__GLIBC__)
  // Every frame, the software rasteriser (Mesa's llvmpipe: vertex outputs, bins) and the frame
  // images allocate and free buffers of a megabyte or so. glibc maps each such block from the
  // kernel and unmaps it on free, so every frame faulted all of that memory in again: a tenth of
  // the CPU in page faults, measured under perf. Serve them from the heap and keep it.
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
#endif
  SetDefaultSurfaceFormat();
  ProfilingApplication app(argc, argv);
  QApplication::setApplicationName("facecap");
  QApplication::setOrganizationName("facecap");
  QApplication::setApplicationVersion(FACECAP_VERSION);

  const CommandLineOptions o;
  QCommandLineParser parser;
  ParseCommandLine(o, app, &parser);

  const bool scripted = parser.isSet(o.shot) || parser.isSet(o.measure) || parser.isSet(o.no_settings);
  facecap::MainWindow window;
  if (!scripted) window.RestoreSettings();
  window.SetSettingsEnabled(!scripted);
  ApplyWindowSize(parser, o, scripted, window);
  if (!ApplyViewOptions(parser, o, window)) return 2;
  ApplyDockOptions(parser, o, window);
  window.show();
  // After show(): their status-bar messages then hide the bar's source label as they should
  // (shown before the window, the label came back over them).
  StartStreams(parser, o, window);
  if (!OpenRequestedSource(parser, o, window)) return 2;

  const QString panel = parser.value(o.panel);
  const Panels panels = OpenPanel(panel, window);

  if (parser.isSet(o.trace) && !parser.isSet(o.measure)) {
    std::fprintf(stderr, "facecap: --trace is written during --measure; add --measure SECONDS\n");
  }
  if (parser.isSet(o.measure)) ScheduleMeasurement(parser, o, window, app);
  if (parser.isSet(o.quit)) ScheduleQuit(parser, o, window, panel, panels);
  const int status = app.exec();
  if (!scripted) window.SaveSettings();
  return status;
}
