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
  QSurfaceFormat format;
  format.setVersion(3, 3);
  format.setProfile(QSurfaceFormat::CoreProfile);
  format.setDepthBufferSize(24);
  // Multisampling quadruples the fragment work, which a software rasteriser (Mesa's llvmpipe
  // under Xvfb) pays on the CPU the pipeline needs; it is kept for hardware OpenGL only.
  format.setSamples(qEnvironmentVariableIsSet("LIBGL_ALWAYS_SOFTWARE") ? 0 : 4);
  QSurfaceFormat::setDefaultFormat(format);
  ProfilingApplication app(argc, argv);
  QApplication::setApplicationName("facecap");
  QApplication::setOrganizationName("facecap");
  QApplication::setApplicationVersion(FACECAP_VERSION);

  QCommandLineParser parser;
  parser.setApplicationDescription("Live stereo marker capture and muscle-driven face animation.");
  parser.addHelpOption();
  parser.addVersionOption();
  QCommandLineOption face_opt("face", "Face: default, geoface, geoface:DIR or a face path.", "FACE", "default");
  QCommandLineOption demo_opt("demo",
                              "Start on the built-in default: the default head and the synthetic "
                              "performer running the six expressions at 60 frames/s.");
  QCommandLineOption source_opt("source",
                                "Capture from SPEC (v4l2:/dev/video0,/dev/video2 | dc1394 | "
                                "session:DIR | videos:L,R | images:L,R).",
                                "SPEC");
  QCommandLineOption calib_opt("calib", "Stereo calibration (OpenCV YAML) for --source.", "FILE");
  QCommandLineOption fps_opt("fps", "Rate of the synthetic performer in --demo.", "FPS", "60");
  QCommandLineOption webcam_opt("webcam-effects",
                                "With --demo: what the synthetic performer's webcams do, KEY=VALUE,… (right_offset_ms, "
                                "jpeg_quality, exposure_wander, white_balance_wander, readout_ms, exposure_ms, "
                                "defocus_right_px, …; docs/method.md \"Synthetic webcams\").",
                                "LIST");
  QCommandLineOption expression_opt("expression", "Show this expression preset.", "NAME");
  QCommandLineOption view_opt("view", "Camera: front, three-quarter or side.", "VIEW", "front");
  QCommandLineOption muscles_opt("muscles", "Draw the muscles.");
  QCommandLineOption wire_opt("wireframe", "Draw the wireframe.");
  QCommandLineOption detail_opt("mesh-detail",
                                "Face mesh detail: auto (a reduced mesh when OpenGL runs in software), "
                                "full or reduced.",
                                "DETAIL");
  QCommandLineOption shot_opt("screenshot", "Save the whole window (or --panel) to FILE before quitting.", "FILE");
  QCommandLineOption panel_opt("panel",
                               "What --screenshot saves: window, cameras, expressions, muscles, "
                               "source (the source dialog) or calibration (the wizard).",
                               "NAME", "window");
  QCommandLineOption overlays_opt("overlays", "Camera overlays on: any of mask,candidates,markers,labels,epipolar.",
                                  "LIST");
  QCommandLineOption select_opt("select-marker", "Select marker INDEX (its epipolar lines are drawn).", "INDEX");
  QCommandLineOption quit_opt("quit-after", "Quit after SECONDS.", "SECONDS");
  QCommandLineOption measure_opt("measure",
                                 "Measure frame-to-face latency, drops and queue depth for SECONDS "
                                 "(after 3 s of warm-up), write --report and quit.",
                                 "SECONDS");
  QCommandLineOption report_opt("report", "JSON report of --measure.", "FILE", "facecap-measure.json");
  QCommandLineOption trace_opt("trace",
                               "With --measure: one CSV line per painted frame (stage timestamps, latency, "
                               "whether the camera views, the chart or the sliders repainted before it).",
                               "FILE");
  QCommandLineOption size_opt("size", "Window size WxH.", "WxH", "1600x1000");
  QCommandLineOption no_settings_opt("no-settings", "Neither restore nor save the window layout and settings.");
  QCommandLineOption dock_opt("dock", "Bring a dock to the front: muscles or tracking.", "DOCK");
  QCommandLineOption edit_opt("edit-muscle", "Select this muscle in the muscle editor.", "NAME");
  QCommandLineOption motion_opt("motion", "Draw motion vectors from the neutral face.");
  QCommandLineOption find_opt("find-markers", "Find and label the markers in the tracking preview.");
  QCommandLineOption osc_opt("osc", "Stream the DOFs over OSC (UDP) to HOST:PORT.", "HOST:PORT");
  QCommandLineOption vmc_opt("vmc", "With --osc: also send VMC blendshapes (/VMC/Ext/Blend/*).");
  QCommandLineOption map_opt("osc-mapping", "With --vmc or --livelink: DOF -> blendshape map (JSON).", "FILE");
  QCommandLineOption livelink_opt("livelink", "Stream to Unreal's Live Link Face source at HOST[:PORT] (port 11111).",
                                  "HOST[:PORT]");
  QCommandLineOption remote_opt("remote-control",
                                "Record takes when told, as the Live Link Face app: OSC /RecordStart SLATE TAKE and "
                                "/RecordStop on [ADDRESS:]PORT (loopback unless an address is given; the app's port "
                                "is 8000).",
                                "[ADDRESS:]PORT");
  QCommandLineOption takes_opt("takes", "With --remote-control: the folder of the takes (each a session).", "DIR",
                               "facecap-takes");
  parser.addOptions({face_opt,     demo_opt,    source_opt,  calib_opt,  fps_opt,   webcam_opt, expression_opt,
                     view_opt,     muscles_opt, wire_opt,    detail_opt, shot_opt,  panel_opt,  overlays_opt,
                     select_opt,   quit_opt,    measure_opt, report_opt, trace_opt, size_opt,   no_settings_opt,
                     dock_opt,     edit_opt,    motion_opt,  find_opt,   osc_opt,   vmc_opt,    map_opt,
                     livelink_opt, remote_opt,  takes_opt});
  parser.process(app);

  const bool scripted = parser.isSet(shot_opt) || parser.isSet(measure_opt) || parser.isSet(no_settings_opt);
  facecap::MainWindow window;
  if (!scripted) window.RestoreSettings();
  window.SetSettingsEnabled(!scripted);
  if (scripted || !QSettings().contains("window/geometry")) {
    const QStringList size = parser.value(size_opt).split('x');
    if (size.size() == 2) window.resize(size[0].toInt(), size[1].toInt());
  }
  if (!window.OpenFace(parser.value(face_opt)) && parser.value(face_opt) != "default") {
    window.OpenFace("default");
  }
  if (parser.isSet(expression_opt)) window.ApplyPreset(parser.value(expression_opt));
  const QString view = parser.value(view_opt);
  window.viewport()->SetView(view == "side"            ? facecap::FaceViewport::View::kSide
                             : view == "three-quarter" ? facecap::FaceViewport::View::kThreeQuarter
                                                       : facecap::FaceViewport::View::kFront);
  window.viewport()->SetShowMuscles(parser.isSet(muscles_opt));
  window.viewport()->SetWireframe(parser.isSet(wire_opt));
  if (parser.isSet(detail_opt) && !window.SetMeshDetail(parser.value(detail_opt), /*remember=*/false)) {
    std::fprintf(stderr, "facecap: --mesh-detail %s: give auto, full or reduced\n",
                 qPrintable(parser.value(detail_opt)));
    return 2;
  }
  window.viewport()->SetShowMotion(parser.isSet(motion_opt));
  if (parser.value(dock_opt) == "muscles") window.muscle_editor()->raise();
  if (parser.value(dock_opt) == "tracking") window.tracking_panel()->raise();
  if (parser.isSet(find_opt)) window.tracking_panel()->FindMarkers();
  if (parser.isSet(edit_opt) && window.face()) {
    window.muscle_editor()->raise();
    window.muscle_editor()->SelectMuscle(window.face()->face.rig.MuscleIndex(parser.value(edit_opt).toStdString()));
  }
  if (parser.isSet(overlays_opt)) {
    const QStringList on = parser.value(overlays_opt).split(',');
    for (const char* name : {"mask", "candidates", "markers", "labels", "epipolar"}) {
      if (auto* a = window.findChild<QAction*>(QString("overlay_") + name)) a->setChecked(on.contains(name));
    }
  }
  if (parser.isSet(select_opt)) window.stereo_view()->SetSelectedMarker(parser.value(select_opt).toInt());
  window.show();
  // After show(): their status-bar messages then hide the bar's source label as they should
  // (shown before the window, the label came back over them).
  if (parser.isSet(osc_opt)) {
    window.StartOscStream(parser.value(osc_opt), parser.isSet(vmc_opt), parser.value(map_opt));
  }
  if (parser.isSet(livelink_opt)) window.StartLiveLink(parser.value(livelink_opt), parser.value(map_opt));
  if (parser.isSet(remote_opt)) window.StartRemoteControl(parser.value(remote_opt), parser.value(takes_opt));
  if (parser.isSet(source_opt)) {
    facecap::SourceRequest r;
    r.kind = facecap::SourceRequest::Kind::kSpec;
    r.spec = parser.value(source_opt);
    r.calibration = parser.value(calib_opt);
    r.face = parser.value(face_opt);
    window.OpenSource(r);
  } else if (parser.value(panel_opt) == "calibration") {
    facecap::SourceRequest r;  // the wizard is shown on the synthetic chessboard
    r.kind = facecap::SourceRequest::Kind::kChessboard;
    r.fps = 4.0;
    window.OpenSource(r);
  } else if (parser.isSet(demo_opt) || parser.isSet(measure_opt)) {
    facecap::SourceRequest r;
    r.fps = parser.value(fps_opt).toDouble();
    try {
      r.webcam = facecap::WebcamOptions::Parse(parser.value(webcam_opt).toStdString());
    } catch (const std::exception& e) {
      std::fprintf(stderr, "facecap: --webcam-effects: %s\n", e.what());
      return 2;
    }
    r.face = parser.value(face_opt);
    window.OpenSource(r);
  }

  const QString panel = parser.value(panel_opt);
  facecap::SourceDialog* source_dialog = nullptr;
  facecap::CalibrationWizard* wizard = nullptr;
  if (panel == "source") {
    source_dialog = new facecap::SourceDialog(window.source_request(), &window);
    source_dialog->show();
  } else if (panel == "calibration") {
    wizard = new facecap::CalibrationWizard(&window);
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

  if (parser.isSet(trace_opt) && !parser.isSet(measure_opt)) {
    std::fprintf(stderr, "facecap: --trace is written during --measure; add --measure SECONDS\n");
  }
  if (parser.isSet(measure_opt)) {
    const double seconds = parser.value(measure_opt).toDouble();
    const QString report = parser.value(report_opt);
    auto* rss_start = new long(0);
    app.EnableProfile();
    const QString trace = parser.value(trace_opt);
    QTimer::singleShot(3000, &window, [&window, &app, rss_start, trace] {
      window.ResetMeasurement();
      QString error;
      if (!trace.isEmpty() && !window.StartFrameTrace(trace, &error)) {
        std::fprintf(stderr, "facecap: %s (the measurement goes on without it)\n", qPrintable(error));
      }
      app.ResetProfile();
      *rss_start = facecap::ResidentSetKb();
    });
    QTimer::singleShot(
        static_cast<int>((3.0 + seconds) * 1000.0), &window, [&window, &app, rss_start, seconds, report] {
          window.StopFrameTrace();  // its lines end with the frames the report counts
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
          o["rss_kb_start"] = static_cast<double>(*rss_start);
          o["rss_kb_end"] = static_cast<double>(facecap::ResidentSetKb());
          o["window_size"] = QString("%1x%2").arg(window.width()).arg(window.height());
          o["viewport_size"] = QString("%1x%2").arg(window.viewport()->width()).arg(window.viewport()->height());
          o["gl_renderer"] = window.viewport()->renderer();
          o["skin_triangles_drawn"] = window.viewport()->skin_triangles_drawn();
          QFile file(report);
          if (!file.open(QIODevice::WriteOnly) || file.write(QJsonDocument(o).toJson()) < 0) {
            std::fprintf(stderr, "facecap: cannot write the report %s\n", qPrintable(report));
            QApplication::exit(1);
            return;
          }
          std::printf("%s", QJsonDocument(o).toJson().constData());
          QApplication::quit();
        });
  }

  if (parser.isSet(quit_opt)) {
    const int ms = static_cast<int>(parser.value(quit_opt).toDouble() * 1000.0);
    const QString shot = parser.value(shot_opt);
    QTimer::singleShot(ms, &window, [&window, shot, panel, source_dialog, wizard] {
      if (!shot.isEmpty()) {
        QImage image;
        if (source_dialog) {
          image = source_dialog->grab().toImage();
        } else if (wizard) {
          image = wizard->grab().toImage();
        } else if (panel == "window") {
          image = window.Screenshot();
        } else {
          const QString name = panel == "cameras" ? "stereo_dock" : panel == "expressions" ? "chart_dock" : "dof_dock";
          auto* dock = window.findChild<QDockWidget*>(name);
          if (!dock) {
            std::fprintf(stderr, "facecap: --panel %s: no such panel\n", qPrintable(panel));
            QApplication::exit(2);
            return;
          }
          image = dock->grab().toImage();
        }
        if (!SaveImage(image, shot)) {
          QApplication::exit(1);
          return;
        }
      }
      QApplication::quit();
    });
  }
  const int status = app.exec();
  if (!scripted) window.SaveSettings();
  return status;
}
