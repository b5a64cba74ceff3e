// The facecap main window: the 3-D viewport with the solved face in the centre; docks with the
// stereo camera views and their overlays, the DOF sliders and presets, and the expression chart;
// a transport bar (play/pause/scrub the source, play a muscle script, record); menus File,
// Capture, Tools, View, Help; a status bar with capture fps, processing time, frame-to-face
// latency, markers tracked and IK residual. The pipeline runs on a worker thread
// (pipeline_worker.h); the window only ever shows its latest result, so it never blocks.
//
// Other panels (the muscle editor, the tracking panel) plug in through AddEditorDock() and the
// accessors below.
#pragma once

#include <QAction>
#include <QComboBox>
#include <QDockWidget>
#include <QElapsedTimer>
#include <QFile>
#include <QLabel>
#include <QMainWindow>
#include <QSlider>
#include <QThread>
#include <QTimer>
#include <QToolButton>
#include <functional>
#include <memory>

#include "dof_panel.h"
#include "expression_chart.h"
#include "muscle/deformer.h"
#include "muscle/face_io.h"
#include "muscle/script.h"
#include "pipeline_worker.h"
#include "render/face_viewport.h"
#include "stereo_view.h"
#include "stream/live_link_face.h"
#include "stream/osc_streamer.h"
#include "stream/remote_control.h"
#include "util/latency_histogram.h"
#include "util/recent_values.h"

namespace facecap {

class MuscleEditor;
class PerformerCalibration;
class StickerCalibration;
class TrackingPanel;
// Frame-to-face figures since the source was opened (or since ResetMeasurement()).
struct LiveMeasurement {
  std::uint64_t frames_shown = 0;    // results taken from the worker and handed to the viewport
  std::uint64_t frames_painted = 0;  // of those, painted (a newer one may replace one unpainted)
  LatencyHistogram latency;          // painted − captured, ms
  // Where it goes, ms: capture → result published by the worker → taken by the GUI thread →
  // the viewport starts drawing → the frame is swapped to the screen.
  LatencyHistogram process, deliver, wait_paint, draw;
  WorkerStats worker;
};

class MainWindow : public QMainWindow {
  Q_OBJECT

 public:
  explicit MainWindow(QWidget* parent = nullptr);
  ~MainWindow() override;

  // Loads a face (spec as for facecap-cli --face); on failure shows the message and keeps the
  // current face. Returns whether it loaded. A running capture restarts on the new face.
  bool OpenFace(const QString& spec);
  void SetDofs(const Eigen::VectorXd& dofs);
  void ApplyPreset(const QString& name);
  // Plays the loaded muscle script (the six expressions until another is opened) on the face.
  void SetPlaying(bool playing);
  bool OpenScript(const QString& path);
  // Starts capturing from `request` (asynchronously; failures arrive as a message).
  void OpenSource(const SourceRequest& request);
  void StopSource();
  // The demo: the synthetic performer running the six expressions at 60 frames/s.
  void StartDemo();
  // Whether the viewport follows the capture (off while the user poses the face by hand).
  void SetFollowCapture(bool on);
  void RestoreSettings();
  void SaveSettings() const;
  // Closing the window saves the settings unless this is off (--no-settings, scripted runs).
  void SetSettingsEnabled(bool on) { settings_enabled_ = on; }
  // The face's mesh detail: "auto", "full" or "reduced" (FaceViewport::MeshDetail); false for
  // any other name. `remember`: the settings keep it (the menu's choice; a command-line one
  // holds for this run only).
  bool SetMeshDetail(const QString& name, bool remember = true);

  // Hook for other panels: docks it on the right, tabified with the DOF panel, and lists it in
  // View.
  void AddEditorDock(QDockWidget* dock);

  FaceViewport* viewport() const { return viewport_; }
  // The whole window as the user sees it, the 3-D view included (a plain widget grab leaves the
  // native viewport window blank).
  QImage Screenshot();
  DofPanel* dof_panel() const { return dof_panel_; }
  StereoView* stereo_view() const { return stereo_view_; }
  ExpressionChart* expression_chart() const { return chart_; }
  PipelineWorker* worker() const { return worker_; }
  const LoadedFace* face() const { return loaded_.get(); }
  LoadedFace* mutable_face() { return loaded_.get(); }
  const Eigen::VectorXd& dofs() const { return dofs_; }
  const Eigen::Matrix3Xd& positions() const { return positions_; }
  bool playing() const { return play_timer_.isActive(); }
  MuscleEditor* muscle_editor() const { return muscle_editor_; }
  TrackingPanel* tracking_panel() const { return tracking_panel_; }
  // The editing docks (muscle editor, tracking set-up), tabbed with the DOF dock.
  void AddEditDocks(QDockWidget* beside);

  // Writes the face and its expression performance as glTF 2.0 (src/gltf); on failure shows the
  // message. Returns whether it was written.
  bool ExportGltf(const QString& path);
  // Streams every displayed DOF vector (sliders, presets, playback) over OSC to HOST:PORT, with
  // the VMC blendshapes when `vmc` (blend map `mapping`, empty for the default). On bad input
  // shows the message and returns false. StopOscStream ends it.
  bool StartOscStream(const QString& to, bool vmc, const QString& mapping = {});
  // Unreal's Live Link Face source at HOST[:PORT] (port 11111 by default), as an iPhone running
  // the Live Link Face app would send; the ARKit names of `mapping` (default: the shipped map).
  bool StartLiveLink(const QString& to, const QString& mapping = {});
  // Takes started and stopped by a controller speaking the Live Link Face app's OSC (/RecordStart
  // SLATE TAKE, /RecordStop; stream/remote_control.h), listening on [ADDRESS:]PORT (loopback
  // unless an address is given); each take is recorded as a session in `takes`/SLATE_TAKE. On
  // bad input shows the message and returns false.
  bool StartRemoteControl(const QString& listen, const QString& takes);
  const RemoteControl* remote_control() const { return remote_.get(); }
  void StopOscStream();
  const OscStreamer* osc_stream() const { return osc_.get(); }

  bool capturing() const { return capturing_; }
  const SourceRequest& source_request() const { return request_; }  // the source last opened
  bool follow_capture() const { return follow_capture_; }
  const LiveMeasurement& measurement() const { return measurement_; }
  void ResetMeasurement();
  // From now on, one CSV line per painted live frame: its stage timestamps (steady clock, ns),
  // its latency and whether the camera views, the chart or the sliders repainted since the
  // previous face — to find what the slow frames have in common. False (and `error`) when the
  // file cannot be written; a write that fails later stops the trace with a message on stderr.
  bool StartFrameTrace(const QString& path, QString* error = nullptr);
  void StopFrameTrace();  // closes the file (also done when the window goes)
  const QString& last_source_error() const { return last_source_error_; }

  // Files of the running pipeline (blocking on the worker briefly); "" or the error.
  QString SaveTemplate(const QString& path);
  QString SaveRbf(const QString& path);
  QString LoadTemplate(const QString& path);
  QString ExportScript(const QString& path);

  // Capture ▸ Calibrate performer: the dialog (made on first use, performer_calibration.h). The
  // fitted performer is saved to performer_path(): performer.json beside the marker template last
  // saved or loaded, or where the user says when there is none.
  PerformerCalibration* OpenPerformerCalibration();
  // Tools ▸ Calibrate from the stickers (created on first use, fed the frames shown).
  StickerCalibration* OpenStickerCalibration();
  void SetPerformerPath(const QString& path) { performer_path_ = path; }
  // Solves with a performer file from now on (File ▸ Load performer…); "" or the error.
  QString LoadPerformer(const QString& path);
  const QString& performer_path() const { return performer_path_; }

 signals:
  void FrameShown(std::shared_ptr<const facecap::LiveFrame> frame);
  void SourceStatusChanged(bool capturing, const QString& message);

 protected:
  void closeEvent(QCloseEvent* event) override;

 private:
  void BuildUi();
  void BuildMenus();
  void BuildFileMenu();     // open/export/save/load files, record, quit
  void BuildCaptureMenu();  // source, demo, pause/stop, performer calibration
  void BuildToolsMenu();    // calibration wizard, sticker calibration
  void BuildViewMenu();     // camera overlays, brushing, zoom, mesh detail, dock toggles
  void BuildHelpMenu();     // about
  void BuildTransport();
  void Redeform();
  void Tick();
  void TakeResult();
  void OnPainted();
  void ShowFrameDetails();  // the last frame into the camera views and the timeline
  void UpdateStatus();
  void ChooseFaceFile();
  void ShowError(const QString& title, const QString& text);
  void ChooseGltfFile();
  void ChooseSource();
  void ToggleRecording(bool on);
  void StorePreset();
  // Runs `call` on the worker thread and waits for its answer (file saves: milliseconds).
  QString OnWorker(const std::function<QString()>& call);
  void FinishPerformerCalibration();
  QDockWidget* MakeDock(const QString& title, const QString& name, QWidget* body);

  std::unique_ptr<LoadedFace> loaded_;
  QString face_spec_ = "default";
  std::unique_ptr<FaceDeformer> deformer_;
  Eigen::VectorXd dofs_;
  Eigen::Matrix3Xd positions_;
  Script performance_;

  QThread worker_thread_;
  PipelineWorker* worker_ = nullptr;
  PerformerCalibration* performer_calibration_ = nullptr;
  StickerCalibration* sticker_calibration_ = nullptr;
  QString performer_path_;
  SourceRequest request_;
  bool capturing_ = false;
  bool follow_capture_ = true;
  QString last_source_error_;
  std::shared_ptr<const LiveFrame> last_frame_;
  std::int64_t pending_paint_capture_ns_ = -1;  // capture time of the frame awaiting paint
  std::int64_t pending_published_ns_ = -1, pending_taken_ns_ = -1, paint_started_ns_ = -1;
  LiveMeasurement measurement_;
  // The status bar's latency covers the last 10 s; measurement_ holds the whole run's (tooltip).
  RecentValues recent_latency_{10'000'000'000};
  void WriteTraceLine(std::int64_t swapped_ns);
  std::unique_ptr<QFile> trace_;
  static constexpr int kCameraViewsRepainted = 1, kChartRepainted = 2, kSlidersRepainted = 4;
  int repaints_before_paint_ = 0;  // since the last face was painted
  QElapsedTimer dof_panel_clock_;
  QTimer sliders_timer_;  // the sliders' update held back, made if no frame follows
  void ShowDofsOnSliders();
  bool settings_enabled_ = true;
  QString saved_mesh_detail_ = "auto";
  // The camera views and the timeline follow a live source at up to 30 Hz (ShowFrameDetails).
  static constexpr qint64 kDisplayIntervalMs = 33;
  static constexpr qint64 kDisplayGraceMs = 25;
  QElapsedTimer display_clock_;
  QElapsedTimer take_clock_;        // since the last result was taken
  double frame_interval_ms_ = 0.0;  // between results taken, smoothed (0: not known yet)
  QTimer display_timer_;

  QWidget* viewport_container_ = nullptr;
  FaceViewport* viewport_ = nullptr;
  DofPanel* dof_panel_ = nullptr;
  StereoView* stereo_view_ = nullptr;
  ExpressionChart* chart_ = nullptr;
  QDockWidget* dof_dock_ = nullptr;
  QDockWidget* stereo_dock_ = nullptr;
  QDockWidget* chart_dock_ = nullptr;
  QMenu* view_menu_ = nullptr;
  QWidget* preset_box_ = nullptr;
  QComboBox* face_combo_ = nullptr;
  QAction* play_action_ = nullptr;
  MuscleEditor* muscle_editor_ = nullptr;
  TrackingPanel* tracking_panel_ = nullptr;
  QTimer play_timer_;
  QElapsedTimer play_clock_;
  double play_offset_s_ = 0.0;
  std::unique_ptr<BlendMap> osc_map_;
  std::unique_ptr<OscStreamer> osc_;
  std::unique_ptr<LiveLinkFaceSender> livelink_;
  void PollRemoteControl();
  std::unique_ptr<RemoteControl> remote_;
  QTimer remote_timer_;
  QString remote_takes_;
  QString remote_take_;  // the take under way, once the worker records it
  QString remote_next_;  // a take asked for, until the worker records it (or cannot)
  QElapsedTimer osc_clock_;
  QAction* follow_action_ = nullptr;
  QAction* record_action_ = nullptr;
  QAction* pause_action_ = nullptr;
  QSlider* timeline_ = nullptr;
  QLabel* timeline_label_ = nullptr;
  QLabel* status_source_ = nullptr;
  QLabel* status_fps_ = nullptr;
  QLabel* status_process_ = nullptr;
  QLabel* status_latency_ = nullptr;
  QLabel* status_markers_ = nullptr;
  QLabel* status_ik_ = nullptr;
  QTimer status_timer_;
  bool scrubbing_ = false;
};

}  // namespace facecap
