#include "main_window.h"

#include <QActionGroup>
#include <QApplication>
#include <QDockWidget>
#include <QFileDialog>
#include <QGridLayout>
#include <QMessageBox>
#include <QPushButton>
#include <QScrollArea>
#include <QStatusBar>
#include <QToolBar>
#include <QVBoxLayout>
#include <chrono>
#include <cmath>

#include "gltf/gltf_export.h"
#include "muscle/presets.h"
#include "muscle_editor.h"
#include "tracking_panel.h"
#include "util/error.h"

namespace facecap {

MainWindow::MainWindow(QWidget* parent) : QMainWindow(parent) {
  setWindowTitle(tr("facecap"));
  resize(1400, 900);
  BuildUi();
  play_timer_.setInterval(16);
  connect(&play_timer_, &QTimer::timeout, this, &MainWindow::Tick);
}

void MainWindow::BuildUi() {
  viewport_ = new FaceViewport;
  setCentralWidget(viewport_);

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
  connect(three_quarter, &QAction::triggered, this,
          [this] { viewport_->SetView(FaceViewport::View::kThreeQuarter); });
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

  // Right dock: presets above the DOF sliders.
  auto* dock = new QDockWidget(tr("Expression and muscles"), this);
  dock->setObjectName("dof_dock");
  dock->setFeatures(QDockWidget::DockWidgetMovable | QDockWidget::DockWidgetFloatable);
  auto* dock_body = new QWidget;
  auto* dock_layout = new QVBoxLayout(dock_body);
  preset_box_ = new QWidget;
  new QGridLayout(preset_box_);
  dock_layout->addWidget(preset_box_);
  dof_panel_ = new DofPanel;
  auto* scroll = new QScrollArea;
  scroll->setWidget(dof_panel_);
  scroll->setWidgetResizable(true);
  scroll->setFrameShape(QFrame::NoFrame);
  dock_layout->addWidget(scroll, 1);
  dock->setWidget(dock_body);
  dock->setMinimumWidth(380);
  addDockWidget(Qt::RightDockWidgetArea, dock);
  connect(dof_panel_, &DofPanel::DofsChanged, this, [this](const Eigen::VectorXd& d) {
    SetPlaying(false);
    dofs_ = d;
    Redeform();
  });

  AddEditDocks(dock);
  auto* motion = tools->addAction(tr("Motion"));
  motion->setCheckable(true);
  motion->setToolTip(tr("Motion vectors from the neutral face"));
  connect(motion, &QAction::toggled, viewport_, &FaceViewport::SetShowMotion);

  status_face_ = new QLabel;
  status_time_ = new QLabel;
  statusBar()->addWidget(status_face_, 1);
  statusBar()->addPermanentWidget(status_time_);
}

bool MainWindow::OpenFace(const QString& spec) {
  std::unique_ptr<LoadedFace> loaded;
  try {
    loaded = std::make_unique<LoadedFace>(LoadFace(spec.toStdString()));
  } catch (const std::exception& e) {
    ShowError(tr("Cannot open face"),
              tr("The face \"%1\" could not be opened:\n\n%2\n\nThe current face stays open.")
                  .arg(spec, e.what()));
    return false;
  }
  SetPlaying(false);
  StopOscStream();  // the streamer points at the face being replaced
  loaded_ = std::move(loaded);
  deformer_ = std::make_unique<FaceDeformer>(&loaded_->face);
  dofs_ = loaded_->face.NeutralDofs();
  performance_ = ExpressionPerformance(loaded_->face, loaded_->presets);
  viewport_->SetFace(&loaded_->face);
  dof_panel_->SetFace(&loaded_->face);
  muscle_editor_->SetFace(&loaded_->face, viewport_);
  tracking_panel_->SetFace(loaded_.get(), viewport_);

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
  status_face_->setText(tr("%1 — %2 vertices, %3 triangles, %4 muscles, %5 markers")
                            .arg(QString::fromStdString(f.name))
                            .arg(f.VertexCount())
                            .arg(f.TriangleCount())
                            .arg(f.rig.muscles.size())
                            .arg(f.rig.markers.size()));
  setWindowTitle(tr("facecap — %1").arg(QString::fromStdString(f.name)));
  Redeform();
  return true;
}

void MainWindow::AddEditDocks(QDockWidget* beside) {
  muscle_editor_ = new MuscleEditor(this);
  tracking_panel_ = new TrackingPanel(this);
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
  // Window-modal and non-blocking: the app (and any playback) keeps running behind it.
  auto* box = new QMessageBox(QMessageBox::Warning, title, text, QMessageBox::Ok, this);
  box->setObjectName("error_message");
  box->setAttribute(Qt::WA_DeleteOnClose);
  box->open();
  statusBar()->showMessage(title, 8000);
}

void MainWindow::ChooseFaceFile() {
  const QString path = QFileDialog::getOpenFileName(
      this, tr("Open face"), QString(),
      tr("Faces (face.json *.obj *.ply *.off);;All files (*)"));
  if (!path.isEmpty()) OpenFace(path);
}

void MainWindow::ChooseGltfFile() {
  const QString path = QFileDialog::getSaveFileName(this, tr("Export glTF"), QString(),
                                                    tr("Binary glTF (*.glb)"));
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
    osc_clock_.start();
    osc_->SendFrame(0.0, dofs_);
    statusBar()->showMessage(tr("Streaming DOFs over OSC to %1").arg(to), 8000);
    return true;
  } catch (const std::exception& e) {
    ShowError(tr("Cannot stream over OSC"), tr("%1").arg(e.what()));
    return false;
  }
}

void MainWindow::StopOscStream() {
  osc_.reset();
  osc_map_.reset();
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
  SetDofs(loaded_->presets.dofs[p]);
}

void MainWindow::SetPlaying(bool playing) {
  if (playing == play_timer_.isActive()) return;
  if (playing) {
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
}

void MainWindow::Redeform() {
  if (!loaded_) return;
  const auto start = std::chrono::steady_clock::now();
  deformer_->Deform(dofs_, &positions_);
  const double us =
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count();
  std::vector<Eigen::Isometry3d> eyes;
  for (size_t e = 0; e < loaded_->face.rig.eyes.size(); ++e) {
    eyes.push_back(deformer_->EyeFromNeutral(dofs_, static_cast<int>(e)));
  }
  viewport_->SetDeformation(positions_, eyes);
  if (osc_) osc_->SendFrame(osc_clock_.nsecsElapsed() * 1e-9, dofs_);
  status_time_->setText(tr("forward model %1 µs").arg(us, 0, 'f', 0));
}

}  // namespace facecap
