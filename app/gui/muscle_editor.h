// The muscle editor, the animator's main tool (a dock): pick a muscle from the list or by its
// handle in the viewport, drag its origin and insertion (an ellipsoid's centre and axis tips)
// along the face, edit ω, Rs, Rf, the ellipsoid's semi-axes and fall-off and the contraction
// bounds numerically, mirror every edit to the twin muscle, undo/redo (one step per drag or
// field edit), try the muscle at a contraction so the face deforms live while editing, and save
// or load the muscles file (docs/formats.md, "facecap.muscles").
//
// It edits the face's rig in place and says so (RigEdited: these muscles' parameters changed;
// RigReplaced: a different rig was loaded or bounds changed, the DOFs may differ); the window
// rebuilds its deformer.
#pragma once

#include <QCheckBox>
#include <QDockWidget>
#include <QDoubleSpinBox>
#include <QLabel>
#include <QListWidget>
#include <QSlider>
#include <QUndoStack>
#include <array>

#include "muscle/face_model.h"
#include "render/face_viewport.h"

namespace facecap {

class MuscleEditor : public QDockWidget {
  Q_OBJECT

 public:
  explicit MuscleEditor(QWidget* parent = nullptr);

  // Edits `face` (not owned, may be null) drawn by `viewport`; clears the undo history.
  void SetFace(FaceModel* face, FaceViewport* viewport);
  void SelectMuscle(int muscle);
  int selected() const { return selected_; }

  // Replaces muscle `muscle` by `edited` (and its twin by the mirror image when mirroring is
  // on) as one undoable step. Steps with the same merge key ≥ 0 in a row merge into one (a drag).
  // Returns false, showing why, when `edited` is not a valid muscle.
  bool ApplyEdit(int muscle, const Muscle& edited, int merge_key = -1);
  // The twin muscle of `muscle` (by its `mirror` name, else the _L/_R name), or −1.
  int TwinOf(int muscle) const;

  bool SaveMuscles(const QString& path);  // shows the error and returns false on failure
  bool LoadMuscles(const QString& path);

  QUndoStack* undo_stack() { return &undo_; }
  QCheckBox* mirror_box() const { return mirror_; }
  QListWidget* muscle_list() const { return list_; }
  QSlider* preview_slider() const { return preview_; }
  QString message() const { return message_->text(); }

 signals:
  void RigEdited(const std::vector<int>& muscles);
  void RigReplaced();
  // Try muscle DOF `dof` at contraction `value` (the window sets it on the current DOFs).
  void PreviewContraction(int dof, double value);

 private:
  friend class MuscleEditCommand;
  void SetMuscles(const std::vector<std::pair<int, Muscle>>& muscles);  // applies, refreshes
  void RefreshFields();
  void FieldEdited(int field);
  void Save();
  void Load();
  void ShowMessage(const QString& text, bool error);
  void EmitPreview();

  FaceModel* face_ = nullptr;
  FaceViewport* viewport_ = nullptr;
  int selected_ = -1;
  int drag_serial_ = 0;
  bool refreshing_ = false;
  QUndoStack undo_;

  QListWidget* list_ = nullptr;
  QLabel* kind_ = nullptr;
  QLabel* where_ = nullptr;
  QCheckBox* mirror_ = nullptr;
  QSlider* preview_ = nullptr;
  QLabel* preview_value_ = nullptr;
  QLabel* message_ = nullptr;
  QWidget* linear_box_ = nullptr;
  QWidget* ellipsoid_box_ = nullptr;
  // Fields: ω (deg), Rs, Rf, lx, ly, lz, fall-off s, min, max.
  enum Field { kZone, kRs, kRf, kLx, kLy, kLz, kFalloff, kMin, kMax, kFieldCount };
  std::array<QDoubleSpinBox*, kFieldCount> fields_{};
};

}  // namespace facecap
