#include "main_window.h"

#include <QActionGroup>
#include <QApplication>
#include <QCloseEvent>
#include <QDir>
#include <QFileDialog>
#include <QFileInfo>
#include <QGridLayout>
#include <QInputDialog>
#include <QMenuBar>
#include <QMessageBox>
#include <QPainter>
#include <QPushButton>
#include <QScrollArea>
#include <QSettings>
#include <QStatusBar>
#include <QStyle>
#include <QToolBar>
#include <QVBoxLayout>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "calibration_wizard.h"
#include "capture/camera_stream.h"
#include "gltf/gltf_export.h"
#include "muscle/presets.h"
#include "muscle_editor.h"
#include "performer_calibration.h"
#include "source_dialog.h"
#include "sticker_calibration.h"
#include "tracking_panel.h"
#include "util/error.h"

namespace facecap {

MainWindow::MainWindow(QWidget* parent) : QMainWindow(parent) {
  setWindowTitle(tr("facecap"));
  resize(1600, 1000);
  worker_ = new PipelineWorker;
  worker_->moveToThread(&worker_thread_);
  connect(&worker_thread_, &QThread::finished, worker_, &QObject::deleteLater);
  worker_thread_.setObjectName("pipeline");
  worker_thread_.start();
  connect(worker_, &PipelineWorker::ResultReady, this, &MainWindow::TakeResult, Qt::QueuedConnection);
  connect(worker_, &PipelineWorker::SourceOpened, this,
          [this](const QString& description, const QStringList& warnings) {
            capturing_ = true;
            last_source_error_.clear();
            status_source_->setText(description);
            for (const QString& w : warnings) statusBar()->showMessage(w, 10000);
            emit SourceStatusChanged(true, description);
          });
  connect(worker_, &PipelineWorker::SourceFailed, this, [this](const QString& message) {
    capturing_ = false;
    last_source_error_ = message;
    status_source_->setText(tr("no capture"));
    ShowError(tr("Capture source"), tr("%1\n\nThe application keeps running; pick another source with "
                                       "Capture ▸ Source…")
                                        .arg(message));
    emit SourceStatusChanged(false, message);
  });
  connect(worker_, &PipelineWorker::Notice, this,
          [this](const QString& message) { statusBar()->showMessage(message, 6000); });
  connect(worker_, &PipelineWorker::RecordingChanged, this, [this](bool recording, const QString& message) {
    const QSignalBlocker block(record_action_);
    record_action_->setChecked(recording);
    statusBar()->showMessage(message, 10000);
    // A take the remote controller asked for is confirmed once it records, and when it ends.
    if (remote_ && recording && !remote_next_.isEmpty()) {
      remote_take_ = remote_next_;
      remote_next_.clear();
      remote_->ConfirmRecordStart();
    } else if (remote_ && !recording && !remote_take_.isEmpty()) {
      remote_->ConfirmRecordStop(remote_take_.toStdString());
      remote_take_.clear();
    } else if (!recording && message.startsWith(tr("Cannot"))) {
      remote_next_.clear();  // the asked-for take could not start; the controller hears nothing
    }
    if (!recording && message.startsWith(tr("Cannot"))) ShowError(tr("Recording"), message);
  });

  BuildUi();
  play_timer_.setInterval(16);
  connect(&play_timer_, &QTimer::timeout, this, &MainWindow::Tick);
  status_timer_.setInterval(250);
  connect(&status_timer_, &QTimer::timeout, this, &MainWindow::UpdateStatus);
  display_timer_.setSingleShot(true);
  connect(&display_timer_, &QTimer::timeout, this, &MainWindow::ShowFrameDetails);
  sliders_timer_.setSingleShot(true);
  connect(&sliders_timer_, &QTimer::timeout, this, &MainWindow::ShowDofsOnSliders);
  status_timer_.start();
  dof_panel_clock_.start();
}

MainWindow::~MainWindow() {
  QMetaObject::invokeMethod(worker_, &PipelineWorker::Close, Qt::BlockingQueuedConnection);
  worker_thread_.quit();
  worker_thread_.wait();
}

QImage MainWindow::Screenshot() {
  QImage image = grab().toImage();
  const QImage view = viewport_->Grab();
  if (!view.isNull() && viewport_container_->isVisible()) {
    QPainter painter(&image);
    painter.drawImage(viewport_container_->mapTo(this, QPoint(0, 0)), view);
  }
  return image;
}

QDockWidget* MainWindow::MakeDock(const QString& title, const QString& name, QWidget* body) {
  auto* dock = new QDockWidget(title, this);
  dock->setObjectName(name);
  dock->setWidget(body);
  return dock;
}

void MainWindow::BuildUi() {
  // The viewport is a native OpenGL window in a container (see face_viewport.h for why).
  viewport_ = new FaceViewport;
  viewport_container_ = QWidget::createWindowContainer(viewport_, this);
  viewport_container_->setObjectName("viewport");
  viewport_container_->setMinimumSize(320, 240);
  viewport_container_->setFocusPolicy(Qt::StrongFocus);
  setCentralWidget(viewport_container_);
  connect(viewport_, &QOpenGLWindow::frameSwapped, this, &MainWindow::OnPainted);
  connect(viewport_, &FaceViewport::PaintStarted, this, [this] { paint_started_ns_ = MonotonicNowNs(); });
  setDockOptions(QMainWindow::AnimatedDocks | QMainWindow::AllowTabbedDocks);

  auto* tools = addToolBar(tr("View"));
  tools->setObjectName("view_toolbar");
  tools->setMovable(false);
  face_combo_ = new QComboBox;
  face_combo_->addItem(tr("Default head"), "default");
  face_combo_->addItem(tr("GeoFace"), "geoface");
  face_combo_->addItem(tr("Open face…"), "");
  face_combo_->setToolTip(tr("The face model to animate"));
  connect(face_combo_, &QComboBox::activated, this, [this](int index) {
    const QString spec = face_combo_->itemData(index).toString();
    if (spec.isEmpty()) {
      ChooseFaceFile();
    } else {
      OpenFace(spec);
    }
  });
  tools->addWidget(face_combo_);
  tools->addSeparator();
  auto* front = tools->addAction(tr("Front"));
  connect(front, &QAction::triggered, this, [this] { viewport_->SetView(FaceViewport::View::kFront); });
  auto* three_quarter = tools->addAction(tr("¾"));
  three_quarter->setToolTip(tr("Three-quarter view"));
  connect(three_quarter, &QAction::triggered, this, [this] { viewport_->SetView(FaceViewport::View::kThreeQuarter); });
  auto* side = tools->addAction(tr("Side"));
  connect(side, &QAction::triggered, this, [this] { viewport_->SetView(FaceViewport::View::kSide); });
  tools->addSeparator();
  auto* wire = tools->addAction(tr("Wireframe"));
  wire->setCheckable(true);
  wire->setObjectName("wireframe_action");
  connect(wire, &QAction::toggled, viewport_, &FaceViewport::SetWireframe);
  auto* markers = tools->addAction(tr("Markers"));
  markers->setCheckable(true);
  markers->setChecked(true);
  connect(markers, &QAction::toggled, viewport_, &FaceViewport::SetShowMarkers);
  auto* muscles = tools->addAction(tr("Muscles"));
  muscles->setCheckable(true);
  muscles->setObjectName("muscles_action");
  connect(muscles, &QAction::toggled, viewport_, &FaceViewport::SetShowMuscles);
  tools->addSeparator();
  play_action_ = tools->addAction(tr("▶ Play expressions"));
  play_action_->setCheckable(true);
  play_action_->setToolTip(tr("Play the six expressions in turn on this face"));
  connect(play_action_, &QAction::toggled, this, &MainWindow::SetPlaying);
  tools->addSeparator();
  auto* gltf = tools->addAction(tr("Export glTF…"));
  gltf->setObjectName("export_gltf_action");
  gltf->setToolTip(tr("Save the face, its muscles as morph targets, jaw, eyes and the expression performance as .glb"));
  connect(gltf, &QAction::triggered, this, &MainWindow::ChooseGltfFile);
  follow_action_ = tools->addAction(tr("● Follow capture"));
  follow_action_->setCheckable(true);
  follow_action_->setChecked(true);
  follow_action_->setObjectName("follow_action");
  follow_action_->setToolTip(
      tr("Show the solved face of the live capture (moving a slider poses "
         "the face by hand and turns this off)"));
  connect(follow_action_, &QAction::toggled, this, &MainWindow::SetFollowCapture);

  // Right: presets above the DOF sliders.
  auto* dock_body = new QWidget;
  auto* dock_layout = new QVBoxLayout(dock_body);
  dock_layout->setContentsMargins(4, 4, 4, 4);
  preset_box_ = new QWidget;
  new QGridLayout(preset_box_);
  dock_layout->addWidget(preset_box_);
  dof_panel_ = new DofPanel;
  auto* scroll = new QScrollArea;
  scroll->setWidget(dof_panel_);
  scroll->setWidgetResizable(true);
  scroll->setFrameShape(QFrame::NoFrame);
  dock_layout->addWidget(scroll, 1);
  dof_dock_ = MakeDock(tr("Expression and muscles"), "dof_dock", dock_body);
  dof_dock_->setMinimumWidth(360);
  addDockWidget(Qt::RightDockWidgetArea, dof_dock_);
  connect(dof_panel_, &DofPanel::DofsChanged, this, [this](const Eigen::VectorXd& d) {
    SetPlaying(false);
    SetFollowCapture(false);
    dofs_ = d;
    Redeform();
  });

  AddEditDocks(dof_dock_);
  auto* motion = tools->addAction(tr("Motion"));
  motion->setCheckable(true);
  motion->setToolTip(tr("Motion vectors from the neutral face"));
  connect(motion, &QAction::toggled, viewport_, &FaceViewport::SetShowMotion);

  // Left: the two camera views.
  stereo_view_ = new StereoView;
  stereo_view_->setObjectName("stereo_view");
  stereo_dock_ = MakeDock(tr("Cameras"), "stereo_dock", stereo_view_);
  addDockWidget(Qt::LeftDockWidgetArea, stereo_dock_);

  // Bottom: the expression chart.
  chart_ = new ExpressionChart;
  auto* chart_body = new QWidget;
  auto* chart_layout = new QVBoxLayout(chart_body);
  chart_layout->setContentsMargins(0, 0, 0, 0);
  chart_layout->addWidget(chart_, 1);
  auto* store = new QPushButton(tr("Store current DOFs as preset…"));
  store->setObjectName("store_preset");
  connect(store, &QPushButton::clicked, this, &MainWindow::StorePreset);
  chart_layout->addWidget(store, 0, Qt::AlignLeft);
  chart_dock_ = MakeDock(tr("Expressions"), "chart_dock", chart_body);
  addDockWidget(Qt::BottomDockWidgetArea, chart_dock_);
  resizeDocks({stereo_dock_, dof_dock_}, {430, 380}, Qt::Horizontal);
  resizeDocks({chart_dock_}, {250}, Qt::Vertical);

  BuildTransport();
  BuildMenus();

  status_source_ = new QLabel(tr("no capture"));
  status_fps_ = new QLabel;
  status_process_ = new QLabel;
  status_latency_ = new QLabel;
  status_latency_->setObjectName("status_latency");
  status_markers_ = new QLabel;
  status_ik_ = new QLabel;
  statusBar()->addWidget(status_source_, 1);
  for (QLabel* l : {status_fps_, status_process_, status_latency_, status_markers_, status_ik_}) {
    statusBar()->addPermanentWidget(l);
  }
}

void MainWindow::BuildTransport() {
  auto* bar = new QToolBar(tr("Transport"));
  bar->setObjectName("transport_toolbar");
  addToolBar(Qt::BottomToolBarArea, bar);
  bar->setToolButtonStyle(Qt::ToolButtonTextBesideIcon);
  pause_action_ = bar->addAction(style()->standardIcon(QStyle::SP_MediaPause), tr("Pause"));
  pause_action_->setCheckable(true);
  pause_action_->setObjectName("pause_action");
  pause_action_->setToolTip(tr("Pause or resume a session or the synthetic performer"));
  connect(pause_action_, &QAction::toggled, this, [this](bool paused) {
    worker_->SetPaused(paused);
    pause_action_->setText(paused ? tr("Resume") : tr("Pause"));
    pause_action_->setIcon(style()->standardIcon(paused ? QStyle::SP_MediaPlay : QStyle::SP_MediaPause));
  });
  timeline_ = new QSlider(Qt::Horizontal);
  timeline_->setObjectName("timeline");
  timeline_->setMinimumWidth(400);
  timeline_->setEnabled(false);
  connect(timeline_, &QSlider::sliderPressed, this, [this] { scrubbing_ = true; });
  connect(timeline_, &QSlider::sliderReleased, this, [this] { scrubbing_ = false; });
  connect(timeline_, &QSlider::sliderMoved, this, [this](int frame) { worker_->Seek(frame); });
  bar->addWidget(timeline_);
  timeline_label_ = new QLabel("  —  ");
  timeline_label_->setMinimumWidth(130);
  bar->addWidget(timeline_label_);
  bar->addSeparator();
  record_action_ = bar->addAction(tr("● Record"));
  record_action_->setCheckable(true);
  record_action_->setObjectName("record_action");
  record_action_->setToolTip(tr("Record the capture as a session"));
  connect(record_action_, &QAction::toggled, this, &MainWindow::ToggleRecording);
  bar->addSeparator();
  play_action_ = bar->addAction(tr("▶ Play script"));
  play_action_->setCheckable(true);
  play_action_->setObjectName("play_script_action");
  play_action_->setToolTip(tr("Play the muscle script (the six expressions until you open one) on the face"));
  connect(play_action_, &QAction::toggled, this, &MainWindow::SetPlaying);
}

void MainWindow::BuildMenus() {
  BuildFileMenu();
  BuildCaptureMenu();
  BuildToolsMenu();
  BuildViewMenu();
  BuildHelpMenu();
}

void MainWindow::BuildFileMenu() {
  QMenu* file = menuBar()->addMenu(tr("&File"));
  file->addAction(tr("Open &face…"), this, &MainWindow::ChooseFaceFile);
  file->addAction(tr("Open &session…"), this, [this] {
    const QString dir = QFileDialog::getExistingDirectory(this, tr("Open session"));
    if (dir.isEmpty()) return;
    SourceRequest r;
    r.kind = SourceRequest::Kind::kSpec;
    r.face = face_spec_;
    r.spec = "session:" + dir;
    OpenSource(r);
  });
  file->addAction(tr("Open s&cript…"), this, [this] {
    const QString path = QFileDialog::getOpenFileName(this, tr("Open muscle script"), QString(),
                                                      tr("Muscle scripts (*.fcs);;All files (*)"));
    if (!path.isEmpty() && OpenScript(path)) SetPlaying(true);
  });
  file->addAction(tr("&Export script…"), this, [this] {
    const QString path =
        QFileDialog::getSaveFileName(this, tr("Export muscle script"), "performance.fcs", tr("Muscle scripts (*.fcs)"));
    if (path.isEmpty()) return;
    const QString error = ExportScript(path);
    if (error.isEmpty()) {
      statusBar()->showMessage(tr("Wrote %1").arg(path), 6000);
    } else {
      ShowError(tr("Export script"), error);
    }
  });
  file->addAction(record_action_);
  file->addSeparator();
  file->addAction(tr("Save marker &template…"), this, [this] {
    const QString path =
        QFileDialog::getSaveFileName(this, tr("Save marker template"), "template.json", tr("Templates (*.json)"));
    if (path.isEmpty()) return;
    const QString error = SaveTemplate(path);
    if (!error.isEmpty()) ShowError(tr("Save template"), error);
  });
  file->addAction(tr("Load marker template…"), this, [this] {
    const QString path =
        QFileDialog::getOpenFileName(this, tr("Load marker template"), QString(), tr("Templates (*.json)"));
    if (path.isEmpty()) return;
    const QString error = LoadTemplate(path);
    if (!error.isEmpty()) ShowError(tr("Load template"), error);
  });
  file->addAction(tr("Load &performer…"), this, [this] {
    const QString path = QFileDialog::getOpenFileName(this, tr("Load performer"), QString(), tr("Performer (*.json)"));
    if (path.isEmpty()) return;
    const QString error = LoadPerformer(path);
    if (error.isEmpty()) {
      statusBar()->showMessage(tr("Solving with the performer of %1").arg(path), 8000);
    } else {
      ShowError(tr("Load performer"), error);
    }
  });
  file->addAction(tr("Save &RBF coefficients…"), this, [this] {
    const QString path = QFileDialog::getSaveFileName(this, tr("Save RBF coefficients"), "markers.rbf.json",
                                                      tr("RBF coefficients (*.json)"));
    if (path.isEmpty()) return;
    const QString error = SaveRbf(path);
    if (!error.isEmpty()) ShowError(tr("Save RBF coefficients"), error);
  });
  file->addAction(tr("Save &presets…"), this, [this] {
    if (!loaded_) return;
    const QString path = QFileDialog::getSaveFileName(this, tr("Save presets"), "presets.json", tr("Presets (*.json)"));
    if (path.isEmpty()) return;
    try {
      SavePresets(loaded_->presets, loaded_->face, path.toStdString());
    } catch (const std::exception& e) {
      ShowError(tr("Save presets"), QString::fromUtf8(e.what()));
    }
  });
  file->addSeparator();
  file->addAction(tr("&Quit"), QKeySequence::Quit, this, &QWidget::close);
}

void MainWindow::BuildCaptureMenu() {
  QMenu* capture = menuBar()->addMenu(tr("&Capture"));
  capture->addAction(tr("&Source…"), this, &MainWindow::ChooseSource);
  capture->addAction(tr("Synthetic &demo"), this, &MainWindow::StartDemo);
  capture->addAction(pause_action_);
  capture->addAction(tr("S&top"), this, &MainWindow::StopSource);
  capture->addSeparator();
  capture->addAction(tr("Calibrate &performer…"), this, [this] { OpenPerformerCalibration()->show(); });
}

void MainWindow::BuildToolsMenu() {
  QMenu* tools = menuBar()->addMenu(tr("&Tools"));
  tools->addAction(tr("&Calibration wizard…"), this, [this] {
    auto* wizard = new CalibrationWizard(this);
    wizard->setAttribute(Qt::WA_DeleteOnClose);
    connect(this, &MainWindow::FrameShown, wizard, &CalibrationWizard::SetFrame);
    wizard->show();
  });
  tools->addAction(tr("Calibrate from the &stickers…"), this, [this] { OpenStickerCalibration()->show(); });
}

void MainWindow::BuildViewMenu() {
  view_menu_ = menuBar()->addMenu(tr("&View"));
  auto overlay = [this](const QString& label, bool StereoView::Overlays::*field, const char* name) {
    QAction* a = view_menu_->addAction(label);
    a->setCheckable(true);
    a->setObjectName(name);
    a->setChecked(stereo_view_->overlays().*field);
    connect(a, &QAction::toggled, this, [this, field](bool on) {
      StereoView::Overlays o = stereo_view_->overlays();
      o.*field = on;
      stereo_view_->SetOverlays(o);
      if (field == &StereoView::Overlays::mask) worker_->SetMaskWanted(on);
    });
  };
  overlay(tr("Predicate &mask"), &StereoView::Overlays::mask, "overlay_mask");
  overlay(tr("Candidate &blobs"), &StereoView::Overlays::candidates, "overlay_candidates");
  overlay(tr("Template m&arkers"), &StereoView::Overlays::markers, "overlay_markers");
  overlay(tr("Marker &labels"), &StereoView::Overlays::labels, "overlay_labels");
  overlay(tr("&Epipolar lines (selected marker)"), &StereoView::Overlays::epipolar, "overlay_epipolar");
  // Brushing on the live camera views trains the tracking dock's colour predicate on the frame
  // shown (left drag: sticker, right drag: background).
  QAction* brush = view_menu_->addAction(tr("&Brush colour samples on the cameras"));
  brush->setCheckable(true);
  brush->setObjectName("brush_cameras");
  connect(brush, &QAction::toggled, this, [this](bool on) {
    stereo_view_->SetBrushMode(on);
    worker_->SetRawWanted(on || (sticker_calibration_ != nullptr && sticker_calibration_->collecting()));
    if (on) {
      tracking_panel_->raise();
      statusBar()->showMessage(tr("Brush on a camera view: left-drag over a sticker, right-drag over "
                                  "background; the tracking dock retrains its colour predicate."),
                               8000);
    }
  });
  connect(stereo_view_, &StereoView::brushed, this, [this](int view, const QVector<QPoint>& pixels, bool positive) {
    const std::shared_ptr<const LiveFrame> shown = stereo_view_->frame();
    if (!shown || !shown->raw) {
      statusBar()->showMessage(tr("No camera frame to brush on yet: wait for the next frame."), 5000);
      return;
    }
    tracking_panel_->SetFrame(*shown->raw);
    tracking_panel_->AddBrushSamples(view, pixels, positive);
  });
  QAction* zoom = view_menu_->addAction(tr("&Zoom cameras to the face"));
  zoom->setCheckable(true);
  zoom->setChecked(true);
  connect(zoom, &QAction::toggled, stereo_view_, &StereoView::SetZoomToFace);
  // Dense faces on software OpenGL are drawn through a reduced mesh (FaceViewport::MeshDetail).
  QMenu* detail = view_menu_->addMenu(tr("Face mesh &detail"));
  auto* detail_group = new QActionGroup(this);
  for (auto [label, name] : {std::pair{tr("&Automatic (reduced on software OpenGL)"), QString("auto")},
                             std::pair{tr("&Full"), QString("full")}, std::pair{tr("&Reduced"), QString("reduced")}}) {
    QAction* a = detail->addAction(label);
    a->setCheckable(true);
    a->setObjectName("mesh_detail_" + name);
    a->setChecked(name == "auto");
    detail_group->addAction(a);
    connect(a, &QAction::triggered, this, [this, name = name] { SetMeshDetail(name); });
  }
  view_menu_->addSeparator();
  for (QDockWidget* d : {stereo_dock_, dof_dock_, chart_dock_}) view_menu_->addAction(d->toggleViewAction());
}

void MainWindow::BuildHelpMenu() {
  QMenu* help = menuBar()->addMenu(tr("&Help"));
  help->addAction(tr("&About facecap"), this, [this] {
    QMessageBox::about(
        this, tr("About facecap"),
        tr("<b>facecap %1</b><p>Live stereo marker capture and muscle-driven face "
           "animation, after Woodward et al. 2017.</p><p>Capture ▸ Source… picks "
           "the cameras; the synthetic performer runs without any.</p>"
           "<p>OpenGL: %2; the face is drawn with %3 triangles.</p>")
            .arg(QApplication::applicationVersion(),
                 viewport_->renderer().isEmpty() ? tr("not started") : viewport_->renderer().toHtmlEscaped())
            .arg(viewport_->skin_triangles_drawn()));
  });
}

void MainWindow::AddEditorDock(QDockWidget* dock) {
  addDockWidget(Qt::RightDockWidgetArea, dock);
  tabifyDockWidget(dof_dock_, dock);
  view_menu_->addAction(dock->toggleViewAction());
}

bool MainWindow::OpenFace(const QString& spec) {
  std::unique_ptr<LoadedFace> loaded;
  try {
    loaded = std::make_unique<LoadedFace>(LoadFace(spec.toStdString()));
  } catch (const std::exception& e) {
    ShowError(tr("Cannot open face"),
              tr("The face \"%1\" could not be opened:\n\n%2\n\nThe current face stays open.").arg(spec, e.what()));
    return false;
  }
  SetPlaying(false);
  StopOscStream();  // the streamer points at the face being replaced
  loaded_ = std::move(loaded);
  face_spec_ = spec;
  deformer_ = std::make_unique<FaceDeformer>(&loaded_->face);
  dofs_ = loaded_->face.NeutralDofs();
  performance_ = ExpressionPerformance(loaded_->face, loaded_->presets);
  viewport_->SetFace(&loaded_->face);
  dof_panel_->SetFace(&loaded_->face);
  muscle_editor_->SetFace(&loaded_->face, viewport_);
  tracking_panel_->SetFace(loaded_.get(), viewport_);
  stereo_view_->SetTemplate(TemplateForFace(loaded_->face));
  chart_->SetPresets(loaded_->presets.names);  // the estimator's order (ik/expression.h)
  last_frame_.reset();

  auto* grid = static_cast<QGridLayout*>(preset_box_->layout());
  while (QLayoutItem* item = grid->takeAt(0)) {
    delete item->widget();
    delete item;
  }
  int column = 0, row = 0;
  for (const std::string& name : loaded_->presets.names) {
    QString label = QString::fromStdString(name);
    label[0] = label[0].toUpper();
    auto* button = new QPushButton(label);
    button->setObjectName(QString::fromStdString("preset_" + name));
    const QString qname = QString::fromStdString(name);
    connect(button, &QPushButton::clicked, this, [this, qname] { ApplyPreset(qname); });
    grid->addWidget(button, row, column);
    if (++column == 4) {
      column = 0;
      ++row;
    }
  }
  auto* reset = new QPushButton(tr("Reset"));
  reset->setToolTip(tr("All DOFs back to neutral"));
  connect(reset, &QPushButton::clicked, this, [this] { ApplyPreset("neutral"); });
  grid->addWidget(reset, row, column);

  const int combo = face_combo_->findData(spec);
  if (combo >= 0) face_combo_->setCurrentIndex(combo);
  const FaceModel& f = loaded_->face;
  setWindowTitle(tr("facecap — %1 (%2 vertices, %3 muscles, %4 markers)")
                     .arg(QString::fromStdString(f.name))
                     .arg(f.VertexCount())
                     .arg(f.rig.muscles.size())
                     .arg(f.rig.markers.size()));
  Redeform();
  if (capturing_) {
    request_.face = spec;
    OpenSource(request_);
  }
  return true;
}

void MainWindow::AddEditDocks(QDockWidget* beside) {
  muscle_editor_ = new MuscleEditor(this);
  tracking_panel_ = new TrackingPanel(this);
  // Both panels are taller than a laptop screen leaves them: they scroll, so the window still
  // fits the screen (unscrolled, they made its minimum height 1139 px).
  for (QDockWidget* dock : {static_cast<QDockWidget*>(muscle_editor_), static_cast<QDockWidget*>(tracking_panel_)}) {
    QWidget* body = dock->widget();
    auto* scroll = new QScrollArea;
    scroll->setWidgetResizable(true);
    scroll->setFrameShape(QFrame::NoFrame);
    scroll->setHorizontalScrollBarPolicy(Qt::ScrollBarAlwaysOff);
    dock->setWidget(scroll);
    scroll->setWidget(body);
  }
  addDockWidget(Qt::RightDockWidgetArea, muscle_editor_);
  addDockWidget(Qt::RightDockWidgetArea, tracking_panel_);
  tabifyDockWidget(beside, muscle_editor_);
  tabifyDockWidget(muscle_editor_, tracking_panel_);
  beside->raise();
  // Muscle edits: rebuild the forward model and redraw; bounds or a loaded rig: re-read the DOFs.
  connect(muscle_editor_, &MuscleEditor::RigEdited, this, [this](const std::vector<int>& muscles) {
    if (!loaded_) return;
    deformer_->RebuildMuscles(muscles);
    Redeform();
  });
  connect(muscle_editor_, &MuscleEditor::RigReplaced, this, [this] {
    if (!loaded_) return;
    const FaceModel& f = loaded_->face;
    deformer_->Rebuild();
    dofs_ = dofs_.size() == f.DofCount() ? f.ClampDofs(dofs_) : f.NeutralDofs();
    dof_panel_->SetFace(&f);
    dof_panel_->SetDofs(dofs_);
    Redeform();
  });
  connect(muscle_editor_, &MuscleEditor::PreviewContraction, this, [this](int dof, double k) {
    if (!loaded_ || dof < 0 || dof >= dofs_.size()) return;
    SetPlaying(false);
    Eigen::VectorXd d = dofs_;
    d[dof] = k;
    SetDofs(d);
  });
}

void MainWindow::ShowError(const QString& title, const QString& text) {
  // Window-modal and non-blocking: the app (and the capture) keeps running behind it.
  auto* box = new QMessageBox(QMessageBox::Warning, title, text, QMessageBox::Ok, this);
  box->setObjectName("error_message");
  box->setAttribute(Qt::WA_DeleteOnClose);
  box->open();
  statusBar()->showMessage(title + ": " + text.section('\n', 0, 0), 10000);
}

void MainWindow::ChooseFaceFile() {
  const QString path = QFileDialog::getOpenFileName(this, tr("Open face"), QString(),
                                                    tr("Faces (face.json *.obj *.ply *.off);;All files (*)"));
  if (!path.isEmpty()) OpenFace(path);
}

void MainWindow::ChooseGltfFile() {
  const QString path = QFileDialog::getSaveFileName(this, tr("Export glTF"), QString(), tr("Binary glTF (*.glb)"));
  if (!path.isEmpty()) ExportGltf(path.endsWith(".glb") ? path : path + ".glb");
}

bool MainWindow::ExportGltf(const QString& path) {
  if (!loaded_) return false;
  try {
    const Performance p = PerformanceFromScript(performance_, loaded_->face);
    const GltfSummary s = facecap::ExportGltf(*loaded_, &p, path.toStdString());
    statusBar()->showMessage(tr("Wrote %1: %2").arg(path, QString::fromStdString(s.Report())), 8000);
    return true;
  } catch (const std::exception& e) {
    ShowError(tr("Cannot export glTF"), tr("%1 could not be written:\n\n%2").arg(path, e.what()));
    return false;
  }
}

bool MainWindow::StartOscStream(const QString& to, bool vmc, const QString& mapping) {
  if (!loaded_) return false;
  try {
    OscStreamOptions options;
    options.to = ParseOscDestination(to.toStdString());
    options.vmc = vmc;
    std::unique_ptr<BlendMap> map;
    if (vmc) {
      map = std::make_unique<BlendMap>(
          LoadBlendMap(mapping.isEmpty() ? DefaultBlendMapPath() : std::filesystem::path(mapping.toStdString())));
    }
    auto streamer = std::make_unique<OscStreamer>(&loaded_->face, options, map.get());
    osc_map_ = std::move(map);
    osc_ = std::move(streamer);
    if (!osc_clock_.isValid()) osc_clock_.start();  // a Live Link stream may run on it already
    osc_->SendFrame(osc_clock_.nsecsElapsed() * 1e-9, dofs_);
    statusBar()->showMessage(tr("Streaming DOFs over OSC to %1").arg(to), 8000);
    return true;
  } catch (const std::exception& e) {
    ShowError(tr("Cannot stream over OSC"), tr("%1").arg(e.what()));
    return false;
  }
}

bool MainWindow::StartLiveLink(const QString& to, const QString& mapping) {
  if (!loaded_) return false;
  try {
    LiveLinkFaceOptions options;
    options.to = ParseLiveLinkDestination(to.toStdString());
    livelink_ = std::make_unique<LiveLinkFaceSender>(
        &loaded_->face, options,
        LoadBlendMap(mapping.isEmpty() ? DefaultBlendMapPath() : std::filesystem::path(mapping.toStdString())));
    if (!osc_clock_.isValid()) osc_clock_.start();
    livelink_->SendFrame(osc_clock_.nsecsElapsed() * 1e-9, dofs_);
    statusBar()->showMessage(tr("Streaming to Unreal's Live Link Face source at %1").arg(to), 8000);
    return true;
  } catch (const std::exception& e) {
    ShowError(tr("Cannot stream to Live Link"), tr("%1").arg(e.what()));
    return false;
  }
}

bool MainWindow::StartRemoteControl(const QString& listen, const QString& takes) {
  try {
    auto remote = std::make_unique<RemoteControl>(ParseRemoteControl(listen.toStdString()));
    remote_ = std::move(remote);  // a listener already running stays when another cannot start
    remote_takes_ = takes.isEmpty() ? QStringLiteral("facecap-takes") : takes;
    remote_timer_.setInterval(20);
    connect(&remote_timer_, &QTimer::timeout, this, &MainWindow::PollRemoteControl, Qt::UniqueConnection);
    remote_timer_.start();
    statusBar()->showMessage(tr("Remote control: takes on /RecordStart and /RecordStop at %1, recorded to %2")
                                 .arg(QString::fromStdString(remote_->Describe()), remote_takes_),
                             10000);
    return true;
  } catch (const std::exception& e) {
    ShowError(tr("Cannot listen for remote control"), tr("%1").arg(e.what()));
    return false;
  }
}

void MainWindow::PollRemoteControl() {
  if (!remote_) return;
  for (const RemoteCommand& c : remote_->Take()) {
    // A /RecordStop, or a new take: the recording under way ends first (StopRecording does
    // nothing when there is none).
    QMetaObject::invokeMethod(worker_, &PipelineWorker::StopRecording, Qt::QueuedConnection);
    if (c.kind != RemoteCommand::Kind::kRecordStart) continue;
    // Not over a take on disk, nor over the ones under way or asked for (not yet on disk).
    const QString folder =
        QString::fromStdString(NewTakeFolder(std::filesystem::absolute(remote_takes_.toStdString()), c.slate, c.take,
                                             {remote_take_.toStdString(), remote_next_.toStdString()})
                                   .string());
    remote_next_ = folder;
    // The worker records once the stop above has run: the queue keeps their order.
    QMetaObject::invokeMethod(
        worker_, [w = worker_, folder] { w->StartRecording(folder); }, Qt::QueuedConnection);
  }
  for (const std::string& n : remote_->Notices()) statusBar()->showMessage(QString::fromStdString(n), 6000);
}

void MainWindow::ChooseSource() {
  request_.face = face_spec_;
  SourceDialog dialog(request_, this);
  if (dialog.exec() == QDialog::Accepted) OpenSource(dialog.request());
}

void MainWindow::OpenSource(const SourceRequest& request) {
  request_ = request;
  request_.face = face_spec_;
  ResetMeasurement();
  status_latency_->clear();  // the last source's figures are not this one's
  frame_interval_ms_ = 0.0;  // the new source's rate is measured afresh
  take_clock_.invalidate();
  last_frame_.reset();
  chart_->Restart();
  status_source_->setText(
      tr("opening %1…")
          .arg(request.kind == SourceRequest::Kind::kSynthetic ? tr("the synthetic performer") : request.spec));
  if (pause_action_->isChecked()) pause_action_->setChecked(false);
  SetFollowCapture(true);
  SetPlaying(false);
  const SourceRequest copy = request_;
  QMetaObject::invokeMethod(
      worker_, [w = worker_, copy] { w->Open(copy); }, Qt::QueuedConnection);
}

void MainWindow::StopSource() {
  QMetaObject::invokeMethod(worker_, &PipelineWorker::Close, Qt::QueuedConnection);
  capturing_ = false;
  status_source_->setText(tr("no capture"));
  timeline_->setEnabled(false);
}

void MainWindow::StartDemo() {
  SourceRequest r;
  r.kind = SourceRequest::Kind::kSynthetic;
  r.fps = 60.0;
  r.performance = "all";
  OpenSource(r);
}

void MainWindow::SetFollowCapture(bool on) {
  follow_capture_ = on;
  if (!on) sliders_timer_.stop();  // the sliders are the user's now
  if (follow_action_->isChecked() != on) {
    const QSignalBlocker block(follow_action_);
    follow_action_->setChecked(on);
  }
}

void MainWindow::ResetMeasurement() {
  measurement_ = LiveMeasurement{};
  recent_latency_.Clear();
  pending_paint_capture_ns_ = -1;
}

void MainWindow::TakeResult() {
  std::shared_ptr<const LiveFrame> frame = worker_->TakeLatest();
  if (!frame) return;
  last_frame_ = frame;
  const FrameRecord& r = frame->record;
  // How often results arrive here (not the source's nominal rate: a 60 Hz source taken at 30 Hz
  // leaves the gaps of a 30 Hz one), smoothed over about ten frames; a pause is not a rate.
  if (take_clock_.isValid()) {
    const double dt = static_cast<double>(take_clock_.nsecsElapsed()) / 1e6;
    if (dt < 250.0) frame_interval_ms_ = frame_interval_ms_ > 0.0 ? 0.9 * frame_interval_ms_ + 0.1 * dt : dt;
  }
  take_clock_.start();
  // What repaints follow the face in this slot. The camera views and the timeline follow at up
  // to 30 Hz: they are for watching, and repainting them for every frame of a 60 Hz source held
  // the face's next frame back; they are due when the next frame would come after the 33 ms
  // (so every other frame at 60 Hz, every frame at 30 Hz). With more than 40 frames a second
  // the chart and the sliders (10 Hz each) repaint only in slots the camera views leave free,
  // and the sliders not with the chart: two repaints in one gap between frames held the next
  // face back by up to 17 ms (seen in `facecap --measure --trace`).
  const double since = display_clock_.isValid() ? static_cast<double>(display_clock_.nsecsElapsed()) / 1e6 : 1e9;
  const bool details_now = since + std::min(0.5 * frame_interval_ms_, 8.0) >= kDisplayIntervalMs;
  const bool crowded = frame_interval_ms_ > 0.0 && frame_interval_ms_ < 25.0;
  const bool free_slot = !details_now || !crowded;
  const bool followed = follow_capture_ && loaded_ && frame->positions.cols() == loaded_->face.VertexCount();
  if (followed) {
    dofs_ = r.dofs;
    positions_ = frame->positions;
    ++measurement_.frames_shown;
    pending_paint_capture_ns_ = frame->live ? frame->capture_ns : -1;  // a recording has no latency
    pending_published_ns_ = frame->published_ns;
    pending_taken_ns_ = MonotonicNowNs();
    // The face first, painted now: the rest of this frame's display can wait for it.
    viewport_->SetDeformation(positions_, frame->eyes, /*paint_now=*/true);
    if ((osc_ || livelink_) && r.neutral_ready) {  // the solved face and its head pose, as shown
      const Eigen::Isometry3d world_from_head = r.head_from_world.inverse();
      const double t = osc_clock_.nsecsElapsed() * 1e-9;
      if (osc_) osc_->SendFrame(t, dofs_, &world_from_head);
      if (livelink_) livelink_->SendFrame(t, dofs_, &world_from_head);
    }
  }
  bool chart_redrawn = false;
  if (!r.expression.distances.empty()) {
    const int redraws = chart_->redraw_count();
    chart_->AddSample(r.time_s, r.expression.distances, r.expression.nearest, r.expression.margin, free_slot);
    chart_redrawn = chart_->redraw_count() != redraws;
    if (chart_redrawn) repaints_before_paint_ |= kChartRepainted;
  }
  // Sliders follow at 10 Hz, in a slot of their own when frames crowd: they are for reading, and
  // 30 sliders at 60 Hz cost the GUI.
  const qint64 since_sliders = dof_panel_clock_.elapsed();
  if (followed && ((free_slot && !(crowded && chart_redrawn) && since_sliders >= 100) || since_sliders >= 300)) {
    ShowDofsOnSliders();
  } else if (followed && !sliders_timer_.isActive()) {
    sliders_timer_.start(150);  // the last DOFs reach the sliders even if no frame follows
  }
  if (details_now) {
    ShowFrameDetails();
  } else if (!display_timer_.isActive()) {
    // Only for a frame no other follows (the last of a scrub, a paused source): while frames
    // flow, a later slot shows the details right after its face, in the gap between frames. A
    // timer due when the 33 ms were up could fire just before a frame, which then waited for
    // the camera views to repaint; this one waits half a frame longer than the next should take.
    const double grace = std::clamp(1.5 * frame_interval_ms_, static_cast<double>(kDisplayGraceMs), 100.0);
    display_timer_.start(static_cast<int>(std::ceil(kDisplayIntervalMs - since + grace)));
  }
  emit FrameShown(frame);
}

void MainWindow::ShowDofsOnSliders() {
  sliders_timer_.stop();
  dof_panel_->SetDofs(dofs_);
  dof_panel_clock_.restart();
  repaints_before_paint_ |= kSlidersRepainted;
}

void MainWindow::ShowFrameDetails() {
  repaints_before_paint_ |= kCameraViewsRepainted;
  display_timer_.stop();
  display_clock_.start();
  if (!last_frame_) return;
  const std::shared_ptr<const LiveFrame>& frame = last_frame_;
  stereo_view_->SetFrame(frame);
  if (frame->length > 0 && !scrubbing_) {
    timeline_->setEnabled(true);
    if (timeline_->maximum() != frame->length - 1) timeline_->setRange(0, static_cast<int>(frame->length - 1));
    const QSignalBlocker block(timeline_);
    timeline_->setValue(static_cast<int>(frame->position));
    const double fps = frame->fps > 0 ? frame->fps : 30.0;
    timeline_label_->setText(
        tr("  %1 / %2 s  ").arg(frame->position / fps, 0, 'f', 1).arg(frame->length / fps, 0, 'f', 1));
  } else if (frame->length == 0) {
    timeline_->setEnabled(false);
    timeline_label_->setText(tr("  live  "));
  }
}

void MainWindow::OnPainted() {
  if (pending_paint_capture_ns_ < 0) return;
  const std::int64_t now = MonotonicNowNs();
  const auto ms = [](std::int64_t from, std::int64_t to) { return static_cast<double>(to - from) / 1e6; };
  measurement_.latency.Add(ms(pending_paint_capture_ns_, now));
  recent_latency_.Add(now, ms(pending_paint_capture_ns_, now));
  if (pending_published_ns_ > 0 && paint_started_ns_ >= pending_taken_ns_) {
    measurement_.process.Add(ms(pending_paint_capture_ns_, pending_published_ns_));
    measurement_.deliver.Add(ms(pending_published_ns_, pending_taken_ns_));
    measurement_.wait_paint.Add(ms(pending_taken_ns_, paint_started_ns_));
    measurement_.draw.Add(ms(paint_started_ns_, now));
  }
  ++measurement_.frames_painted;
  if (trace_) WriteTraceLine(now);
  repaints_before_paint_ = 0;
  pending_paint_capture_ns_ = -1;
}

namespace {
constexpr char kTraceHeader[] =
    "capture_ns,published_ns,taken_ns,paint_started_ns,swapped_ns,latency_ms,camera_views_before,chart_before,"
    "sliders_before\n";
}  // namespace

void MainWindow::StopFrameTrace() { trace_.reset(); }

bool MainWindow::StartFrameTrace(const QString& path, QString* error) {
  auto file = std::make_unique<QFile>(path);
  if (!file->open(QIODevice::WriteOnly | QIODevice::Truncate | QIODevice::Unbuffered) ||
      file->write(kTraceHeader) != static_cast<qint64>(std::strlen(kTraceHeader))) {
    if (error) *error = tr("cannot write the frame trace %1: %2").arg(path, file->errorString());
    return false;
  }
  trace_ = std::move(file);
  repaints_before_paint_ = 0;
  return true;
}

void MainWindow::WriteTraceLine(std::int64_t swapped_ns) {
  const QByteArray line = QStringLiteral("%1,%2,%3,%4,%5,%6,%7,%8,%9\n")
                              .arg(pending_paint_capture_ns_)
                              .arg(pending_published_ns_)
                              .arg(pending_taken_ns_)
                              .arg(paint_started_ns_)
                              .arg(swapped_ns)
                              .arg(static_cast<double>(swapped_ns - pending_paint_capture_ns_) / 1e6, 0, 'f', 3)
                              .arg((repaints_before_paint_ & kCameraViewsRepainted) ? 1 : 0)
                              .arg((repaints_before_paint_ & kChartRepainted) ? 1 : 0)
                              .arg((repaints_before_paint_ & kSlidersRepainted) ? 1 : 0)
                              .toLatin1();
  if (trace_->write(line) != line.size()) {
    // A full disk stops the trace, not the measurement or the capture.
    std::fprintf(stderr, "facecap: the frame trace %s stopped: %s\n", qPrintable(trace_->fileName()),
                 qPrintable(trace_->errorString()));
    trace_.reset();
  }
}

void MainWindow::UpdateStatus() {
  measurement_.worker = worker_->stats();
  const WorkerStats& w = measurement_.worker;
  if (!capturing_) {
    for (QLabel* l : {status_fps_, status_process_, status_latency_, status_markers_, status_ik_}) l->clear();
    return;
  }
  status_fps_->setText(tr("capture %1 fps · skew %2 ms · dropped %3")
                           .arg(w.capture_fps, 0, 'f', 1)
                           .arg(w.skew_ms, 0, 'f', 1)
                           .arg(w.source_overrun + w.dropped_camera + w.dropped_results));
  status_process_->setText(tr("process %1 ms").arg(w.process_ms, 0, 'f', 1));
  // The last 10 s: a slow start (the full mesh drawn until the reduced one is ready) would
  // otherwise stay in the p99 for minutes. A paused source keeps the last figures shown.
  recent_latency_.Expire(MonotonicNowNs());
  if (last_frame_ && !last_frame_->live) {
    status_latency_->setText(tr("recording: no latency"));
  } else if (recent_latency_.size() > 0) {
    status_latency_->setText(tr("frame→face p50 %1 / p99 %2 ms")
                                 .arg(recent_latency_.Quantile(0.5), 0, 'f', 1)
                                 .arg(recent_latency_.Quantile(0.99), 0, 'f', 1));
  }
  status_latency_->setToolTip(tr("From the end of a camera frame to its face on the screen, over the last 10 s.\n"
                                 "Since the source opened: p50 %1 / p99 %2 / max %3 ms over %4 frames.")
                                  .arg(measurement_.latency.Percentile(0.5), 0, 'f', 1)
                                  .arg(measurement_.latency.Percentile(0.99), 0, 'f', 1)
                                  .arg(measurement_.latency.max_ms(), 0, 'f', 1)
                                  .arg(measurement_.latency.count()));
  if (last_frame_) {
    const FrameRecord& r = last_frame_->record;
    const int total = static_cast<int>(r.lost.size());
    int tracked = 0;
    for (bool lost : r.lost) tracked += !lost;
    status_markers_->setText(tr("markers %1/%2").arg(tracked).arg(total));
    status_ik_->setText(r.neutral_ready ? tr("IK %1 mm").arg(r.ik.residual_mm, 0, 'f', 2) : tr("capturing neutral…"));
  }
}

void MainWindow::ToggleRecording(bool on) {
  if (!on) {
    QMetaObject::invokeMethod(worker_, &PipelineWorker::StopRecording, Qt::QueuedConnection);
    return;
  }
  const QString dir = QFileDialog::getSaveFileName(this, tr("Record session to a new folder"), "session");
  if (dir.isEmpty()) {
    const QSignalBlocker block(record_action_);
    record_action_->setChecked(false);
    return;
  }
  QMetaObject::invokeMethod(
      worker_, [w = worker_, dir] { w->StartRecording(dir); }, Qt::QueuedConnection);
}

void MainWindow::StorePreset() {
  if (!loaded_) return;
  bool ok = false;
  const QString name = QInputDialog::getText(this, tr("Store preset"), tr("Name of the preset:"), QLineEdit::Normal,
                                             tr("my_expression"), &ok)
                           .trimmed();
  if (!ok || name.isEmpty()) return;
  if (name.contains(' ')) {
    ShowError(tr("Store preset"), tr("\"%1\": preset names have no spaces (use _).").arg(name));
    return;
  }
  loaded_->presets.Set(name.toStdString(), dofs_);
  statusBar()->showMessage(tr("Stored the current DOFs as preset \"%1\" (File ▸ Save presets… writes them)").arg(name),
                           8000);
}

QString MainWindow::OnWorker(const std::function<QString()>& call) {
  QString result;
  QMetaObject::invokeMethod(
      worker_, [&] { result = call(); }, Qt::BlockingQueuedConnection);
  return result;
}

QString MainWindow::SaveTemplate(const QString& path) {
  const QString error = OnWorker([&] { return worker_->SaveTemplate(path); });
  if (error.isEmpty()) performer_path_ = QFileInfo(path).dir().filePath("performer.json");
  return error;
}

StickerCalibration* MainWindow::OpenStickerCalibration() {
  if (sticker_calibration_ == nullptr) {
    sticker_calibration_ = new StickerCalibration(TemplateForFace(loaded_->face), tracking_panel_->predicate(), this);
    connect(this, &MainWindow::FrameShown, sticker_calibration_, &StickerCalibration::SetFrame);
    // The dialog reads the frames as captured while it collects (as brushing does).
    connect(sticker_calibration_, &StickerCalibration::CollectingChanged, this, [this](bool on) {
      const QAction* brush = findChild<QAction*>("brush_cameras");
      worker_->SetRawWanted(on || (brush != nullptr && brush->isChecked()));
    });
  }
  return sticker_calibration_;
}

PerformerCalibration* MainWindow::OpenPerformerCalibration() {
  if (performer_calibration_ == nullptr) {
    performer_calibration_ = new PerformerCalibration(this);
    connect(this, &MainWindow::FrameShown, performer_calibration_, &PerformerCalibration::SetFrame);
    connect(performer_calibration_, &PerformerCalibration::TakeFinished, this, &MainWindow::FinishPerformerCalibration);
  }
  return performer_calibration_;
}

void MainWindow::FinishPerformerCalibration() {
  PerformerCalibration* dialog = performer_calibration_;
  const QStringList missing = dialog->MissingPoses();
  if (!missing.isEmpty()) {
    dialog->ShowResult(tr("No frame was solved while these poses were held: %1. Capture the neutral face first and "
                          "keep every sticker in view of both cameras, then press Restart. (A recording in progress "
                          "goes on.)")
                           .arg(missing.join(", ")),
                       false);
    return;
  }
  QString path = performer_path_;
  if (path.isEmpty()) {
    path = QFileDialog::getSaveFileName(this, tr("Save the performer"), "performer.json", tr("Performer (*.json)"));
    if (path.isEmpty()) {
      dialog->ShowResult(tr("Not saved: press Restart to calibrate again."), false);
      return;
    }
  }
  QString report;
  const TakeGoals take = dialog->take();
  const QString error = OnWorker([&] { return worker_->CalibratePerformer(take, path, &report); });
  if (!error.isEmpty()) {
    dialog->ShowResult(tr("Calibration failed: %1").arg(error), false);
    return;
  }
  performer_path_ = path;
  dialog->ShowResult(report + " " + tr("Saved to %1; facecap solves with it from now on.").arg(path), true);
  statusBar()->showMessage(tr("Performer calibrated: %1").arg(path), 8000);
}

QString MainWindow::SaveRbf(const QString& path) {
  return OnWorker([&] { return worker_->SaveRbf(path); });
}

QString MainWindow::LoadTemplate(const QString& path) {
  const QString error = OnWorker([&] { return worker_->LoadTemplate(path); });
  if (!error.isEmpty()) return error;
  // The performer calibrated with this template travels with it.
  performer_path_ = QFileInfo(path).dir().filePath("performer.json");
  if (QFileInfo::exists(performer_path_)) {
    const QString performer_error = LoadPerformer(performer_path_);
    statusBar()->showMessage(
        performer_error.isEmpty()
            ? tr("Loaded the template and the performer beside it (%1)").arg(performer_path_)
            : tr("Loaded the template; the performer beside it was not used: %1").arg(performer_error),
        10000);
  }
  return {};
}

QString MainWindow::LoadPerformer(const QString& path) {
  const QString error = OnWorker([&] { return worker_->LoadPerformer(path); });
  if (error.isEmpty()) performer_path_ = path;
  return error;
}

QString MainWindow::ExportScript(const QString& path) {
  return OnWorker([&] { return worker_->ExportScript(path); });
}

bool MainWindow::OpenScript(const QString& path) {
  if (!loaded_) return false;
  try {
    Script s = LoadScript(path.toStdString());
    MapScriptDofs(s, loaded_->face.DofNames());  // throws for a DOF the face lacks
    performance_ = std::move(s);
    play_offset_s_ = 0.0;
    return true;
  } catch (const std::exception& e) {
    ShowError(tr("Open script"), QString::fromUtf8(e.what()));
    return false;
  }
}

void MainWindow::StopOscStream() {
  osc_.reset();
  osc_map_.reset();
  livelink_.reset();
}

void MainWindow::SetDofs(const Eigen::VectorXd& dofs) {
  if (!loaded_ || dofs.size() != loaded_->face.DofCount()) return;
  dofs_ = loaded_->face.ClampDofs(dofs);
  dof_panel_->SetDofs(dofs_);
  Redeform();
}

void MainWindow::ApplyPreset(const QString& name) {
  if (!loaded_) return;
  const int p = loaded_->presets.Index(name.toStdString());
  if (p < 0) return;
  SetPlaying(false);
  SetFollowCapture(false);
  SetDofs(loaded_->presets.dofs[p]);
}

void MainWindow::SetPlaying(bool playing) {
  if (playing == play_timer_.isActive()) return;
  if (playing) {
    SetFollowCapture(false);
    play_clock_.start();
    play_timer_.start();
  } else {
    play_offset_s_ += play_clock_.isValid() ? play_clock_.elapsed() / 1000.0 : 0.0;
    play_clock_.invalidate();
    play_timer_.stop();
  }
  if (play_action_->isChecked() != playing) {
    const QSignalBlocker block(play_action_);
    play_action_->setChecked(playing);
  }
}

void MainWindow::Tick() {
  if (!loaded_ || performance_.times.empty()) return;
  const double duration = performance_.Duration();
  double t = play_offset_s_ + play_clock_.elapsed() / 1000.0;
  if (duration > 0.0) t = std::fmod(t, duration);
  const std::vector<int> mapping = MapScriptDofs(performance_, loaded_->face.DofNames());
  SetDofs(SampleFaceDofs(performance_, mapping, loaded_->face.DofCount(), t));
  timeline_label_->setText(tr("  script %1 / %2 s  ").arg(t, 0, 'f', 1).arg(duration, 0, 'f', 1));
}

void MainWindow::Redeform() {
  if (!loaded_) return;
  deformer_->Deform(dofs_, &positions_);
  std::vector<Eigen::Isometry3d> eyes;
  for (size_t e = 0; e < loaded_->face.rig.eyes.size(); ++e) {
    eyes.push_back(deformer_->EyeFromNeutral(dofs_, static_cast<int>(e)));
  }
  viewport_->SetDeformation(positions_, eyes);
  if (osc_) osc_->SendFrame(osc_clock_.nsecsElapsed() * 1e-9, dofs_);
  if (livelink_) livelink_->SendFrame(osc_clock_.nsecsElapsed() * 1e-9, dofs_);
}

void MainWindow::RestoreSettings() {
  QSettings s;
  if (s.contains("window/geometry")) restoreGeometry(s.value("window/geometry").toByteArray());
  if (s.contains("window/state")) restoreState(s.value("window/state").toByteArray());
  StereoView::Overlays o = stereo_view_->overlays();
  o.mask = s.value("overlays/mask", o.mask).toBool();
  o.candidates = s.value("overlays/candidates", o.candidates).toBool();
  o.markers = s.value("overlays/markers", o.markers).toBool();
  o.labels = s.value("overlays/labels", o.labels).toBool();
  o.epipolar = s.value("overlays/epipolar", o.epipolar).toBool();
  for (auto [name, on] : {std::pair{"overlay_mask", o.mask}, std::pair{"overlay_candidates", o.candidates},
                          std::pair{"overlay_markers", o.markers}, std::pair{"overlay_labels", o.labels},
                          std::pair{"overlay_epipolar", o.epipolar}}) {
    if (auto* a = findChild<QAction*>(name)) a->setChecked(on);
  }
  request_.calibration = s.value("capture/calibration").toString();
  SetMeshDetail(s.value("view/mesh_detail", "auto").toString());
}

bool MainWindow::SetMeshDetail(const QString& name, bool remember) {
  FaceViewport::MeshDetail detail;
  if (name == "auto") {
    detail = FaceViewport::MeshDetail::kAutomatic;
  } else if (name == "full") {
    detail = FaceViewport::MeshDetail::kFull;
  } else if (name == "reduced") {
    detail = FaceViewport::MeshDetail::kReduced;
  } else {
    return false;
  }
  viewport_->SetMeshDetail(detail);
  if (auto* a = findChild<QAction*>("mesh_detail_" + name)) a->setChecked(true);
  if (remember) saved_mesh_detail_ = name;
  return true;
}

void MainWindow::SaveSettings() const {
  QSettings s;
  s.setValue("window/geometry", saveGeometry());
  s.setValue("window/state", saveState());
  const StereoView::Overlays& o = stereo_view_->overlays();
  s.setValue("overlays/mask", o.mask);
  s.setValue("overlays/candidates", o.candidates);
  s.setValue("overlays/markers", o.markers);
  s.setValue("overlays/labels", o.labels);
  s.setValue("overlays/epipolar", o.epipolar);
  s.setValue("capture/calibration", request_.calibration);
  s.setValue("view/mesh_detail", saved_mesh_detail_);
}

void MainWindow::closeEvent(QCloseEvent* event) {
  if (settings_enabled_) SaveSettings();
  event->accept();
}

}  // namespace facecap
