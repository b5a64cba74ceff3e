// The facecap main window: the 3-D viewport with the deformed face, a DOF panel with a slider per
// muscle, jaw and gaze, the expression presets, and demo playback of the expression performance.
#pragma once

#include <QAction>
#include <QComboBox>
#include <QDockWidget>
#include <QElapsedTimer>
#include <QLabel>
#include <QMainWindow>
#include <QTimer>
#include <memory>

#include "dof_panel.h"
#include "muscle/deformer.h"
#include "muscle/face_io.h"
#include "muscle/script.h"
#include "render/face_viewport.h"
#include "stream/osc_streamer.h"

namespace facecap {

class MuscleEditor;
class TrackingPanel;

class MainWindow : public QMainWindow {
  Q_OBJECT

 public:
  explicit MainWindow(QWidget* parent = nullptr);

  // Loads a face (spec as for facecap-cli --face); on failure shows the message and keeps the
  // current face. Returns whether it loaded.
  bool OpenFace(const QString& spec);
  void SetDofs(const Eigen::VectorXd& dofs);
  void ApplyPreset(const QString& name);
  void SetPlaying(bool playing);

  FaceViewport* viewport() const { return viewport_; }
  DofPanel* dof_panel() const { return dof_panel_; }
  const LoadedFace* face() const { return loaded_.get(); }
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
  void StopOscStream();
  const OscStreamer* osc_stream() const { return osc_.get(); }

 private:
  void BuildUi();
  void Redeform();
  void Tick();
  void ChooseFaceFile();
  void ShowError(const QString& title, const QString& text);
  void ChooseGltfFile();

  std::unique_ptr<LoadedFace> loaded_;
  std::unique_ptr<FaceDeformer> deformer_;
  Eigen::VectorXd dofs_;
  Eigen::Matrix3Xd positions_;
  Script performance_;

  FaceViewport* viewport_ = nullptr;
  DofPanel* dof_panel_ = nullptr;
  QWidget* preset_box_ = nullptr;
  QComboBox* face_combo_ = nullptr;
  QAction* play_action_ = nullptr;
  QLabel* status_face_ = nullptr;
  QLabel* status_time_ = nullptr;
  MuscleEditor* muscle_editor_ = nullptr;
  TrackingPanel* tracking_panel_ = nullptr;
  QTimer play_timer_;
  QElapsedTimer play_clock_;
  double play_offset_s_ = 0.0;
  std::unique_ptr<BlendMap> osc_map_;
  std::unique_ptr<OscStreamer> osc_;
  QElapsedTimer osc_clock_;
};

}  // namespace facecap
