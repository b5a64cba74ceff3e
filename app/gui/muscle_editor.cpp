#include "muscle_editor.h"

#include <QAction>
#include <QFileDialog>
#include <QFormLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QPushButton>
#include <QUndoCommand>
#include <QVBoxLayout>
#include <cmath>

#include "muscle/face_io.h"
#include "util/error.h"

namespace facecap {

// One undoable edit: the muscles it touched, before and after. Successive commands with the
// same merge key (one drag) collapse into one, keeping the first "before".
class MuscleEditCommand : public QUndoCommand {
 public:
  MuscleEditCommand(MuscleEditor* editor, std::vector<std::pair<int, Muscle>> before,
                    std::vector<std::pair<int, Muscle>> after, int merge_key, const QString& text)
      : QUndoCommand(text),
        editor_(editor),
        before_(std::move(before)),
        after_(std::move(after)),
        merge_key_(merge_key) {}

  void undo() override { editor_->SetMuscles(before_); }
  void redo() override { editor_->SetMuscles(after_); }
  int id() const override { return merge_key_ >= 0 ? 1 : -1; }
  bool mergeWith(const QUndoCommand* other) override {
    const auto* o = static_cast<const MuscleEditCommand*>(other);
    if (o->merge_key_ != merge_key_ || o->after_.size() != after_.size()) return false;
    for (size_t i = 0; i < after_.size(); ++i) {
      if (o->after_[i].first != after_[i].first) return false;
    }
    after_ = o->after_;
    return true;
  }

 private:
  MuscleEditor* editor_;
  std::vector<std::pair<int, Muscle>> before_, after_;
  int merge_key_;
};

namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

QDoubleSpinBox* MakeField(const QString& tooltip, double lo, double hi, int decimals) {
  auto* box = new QDoubleSpinBox;
  box->setRange(lo, hi);
  box->setDecimals(decimals);
  box->setKeyboardTracking(false);  // one edit per finished number, not per keystroke
  box->setToolTip(tooltip);
  box->setMinimumWidth(90);
  return box;
}

QString Vec(const Eigen::Vector3d& v) {
  return QString("(%1, %2, %3)").arg(v.x(), 0, 'f', 1).arg(v.y(), 0, 'f', 1).arg(v.z(), 0, 'f', 1);
}

}  // namespace

MuscleEditor::MuscleEditor(QWidget* parent) : QDockWidget(tr("Muscle editor"), parent) {
  setObjectName("muscle_editor");
  setFeatures(QDockWidget::DockWidgetMovable | QDockWidget::DockWidgetFloatable);
  auto* body = new QWidget;
  auto* layout = new QVBoxLayout(body);

  list_ = new QListWidget;
  list_->setObjectName("muscle_list");
  list_->setMinimumHeight(150);
  list_->setToolTip(tr("Pick a muscle (or press on its handle in the viewport)"));
  connect(list_, &QListWidget::currentRowChanged, this, &MuscleEditor::SelectMuscle);
  layout->addWidget(list_, 1);

  kind_ = new QLabel;
  kind_->setStyleSheet("font-weight: bold");
  where_ = new QLabel;
  where_->setWordWrap(true);
  where_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  layout->addWidget(kind_);
  layout->addWidget(where_);

  fields_[kZone] = MakeField(tr("Angular zone of influence ω"), 0.5, 89.5, 1);
  fields_[kZone]->setSuffix(QStringLiteral("°"));
  fields_[kRs] = MakeField(tr("Rs: distance from the origin where the fall-off starts"), 0.0, 1e5, 2);
  fields_[kRf] = MakeField(tr("Rf: distance from the origin where the influence ends"), 0.0, 1e5, 2);
  fields_[kLx] = MakeField(tr("Semi-axis along u"), 0.0, 1e5, 2);
  fields_[kLy] = MakeField(tr("Semi-axis along v"), 0.0, 1e5, 2);
  fields_[kLz] = MakeField(tr("Semi-axis along w"), 0.0, 1e5, 2);
  fields_[kFalloff] = MakeField(tr("Fraction of the ellipsoid where the fall-off starts"), 0.01, 0.99, 2);
  fields_[kFalloff]->setSingleStep(0.05);
  fields_[kMin] = MakeField(tr("Lowest contraction the solver may use"), -1e4, 1e4, 2);
  fields_[kMax] = MakeField(tr("Highest contraction the solver may use"), -1e4, 1e4, 2);
  for (int f = 0; f < kFieldCount; ++f) {
    fields_[f]->setObjectName(QStringLiteral("field_%1").arg(f));
    connect(fields_[f], &QDoubleSpinBox::valueChanged, this, [this, f] { FieldEdited(f); });
  }
  linear_box_ = new QWidget;
  auto* linear_form = new QFormLayout(linear_box_);
  linear_form->setContentsMargins(0, 0, 0, 0);
  linear_form->addRow(tr("Zone ω"), fields_[kZone]);
  linear_form->addRow(tr("Fall-off start Rs"), fields_[kRs]);
  linear_form->addRow(tr("Influence end Rf"), fields_[kRf]);
  ellipsoid_box_ = new QWidget;
  auto* ellipsoid_form = new QFormLayout(ellipsoid_box_);
  ellipsoid_form->setContentsMargins(0, 0, 0, 0);
  ellipsoid_form->addRow(tr("Semi-axis u"), fields_[kLx]);
  ellipsoid_form->addRow(tr("Semi-axis v"), fields_[kLy]);
  ellipsoid_form->addRow(tr("Semi-axis w"), fields_[kLz]);
  ellipsoid_form->addRow(tr("Fall-off start s"), fields_[kFalloff]);
  auto* params = new QGroupBox(tr("Parameters"));
  auto* params_layout = new QVBoxLayout(params);
  params_layout->addWidget(linear_box_);
  params_layout->addWidget(ellipsoid_box_);
  auto* bounds = new QFormLayout;
  bounds->addRow(tr("Contraction min"), fields_[kMin]);
  bounds->addRow(tr("Contraction max"), fields_[kMax]);
  params_layout->addLayout(bounds);
  layout->addWidget(params);

  auto* preview_row = new QHBoxLayout;
  preview_row->addWidget(new QLabel(tr("Try contraction")));
  preview_ = new QSlider(Qt::Horizontal);
  preview_->setObjectName("preview_slider");
  preview_->setRange(0, 100);
  preview_->setToolTip(
      tr("Contract the selected muscle (percent of its maximum) to see its "
         "effect while editing"));
  preview_value_ = new QLabel;
  preview_value_->setMinimumWidth(48);
  connect(preview_, &QSlider::valueChanged, this, &MuscleEditor::EmitPreview);
  preview_row->addWidget(preview_, 1);
  preview_row->addWidget(preview_value_);
  layout->addLayout(preview_row);

  mirror_ = new QCheckBox(tr("Mirror edits to the twin muscle"));
  mirror_->setObjectName("mirror_box");
  mirror_->setChecked(true);
  layout->addWidget(mirror_);

  auto* undo_action = undo_.createUndoAction(this, tr("Undo"));
  undo_action->setShortcut(QKeySequence::Undo);
  auto* redo_action = undo_.createRedoAction(this, tr("Redo"));
  QList<QKeySequence> redo_keys = QKeySequence::keyBindings(QKeySequence::Redo);
  const QKeySequence ctrl_shift_z(Qt::CTRL | Qt::SHIFT | Qt::Key_Z);
  if (!redo_keys.contains(ctrl_shift_z)) redo_keys.prepend(ctrl_shift_z);
  redo_action->setShortcuts(redo_keys);
  // On the window, so the shortcuts work while the dock is a hidden tab.
  for (QAction* a : {undo_action, redo_action}) {
    a->setShortcutContext(Qt::WindowShortcut);
    (parent ? parent : this)->addAction(a);
  }
  auto* buttons = new QHBoxLayout;
  auto* undo_button = new QPushButton(tr("Undo"));
  undo_button->setToolTip(tr("Undo the last edit (Ctrl+Z)"));
  connect(undo_button, &QPushButton::clicked, &undo_, &QUndoStack::undo);
  connect(&undo_, &QUndoStack::canUndoChanged, undo_button, &QPushButton::setEnabled);
  auto* redo_button = new QPushButton(tr("Redo"));
  redo_button->setToolTip(tr("Redo (Ctrl+Shift+Z)"));
  connect(redo_button, &QPushButton::clicked, &undo_, &QUndoStack::redo);
  connect(&undo_, &QUndoStack::canRedoChanged, redo_button, &QPushButton::setEnabled);
  undo_button->setEnabled(false);
  redo_button->setEnabled(false);
  auto* save = new QPushButton(tr("Save muscles…"));
  connect(save, &QPushButton::clicked, this, &MuscleEditor::Save);
  auto* load = new QPushButton(tr("Load…"));
  connect(load, &QPushButton::clicked, this, &MuscleEditor::Load);
  buttons->addWidget(undo_button);
  buttons->addWidget(redo_button);
  buttons->addStretch(1);
  buttons->addWidget(save);
  buttons->addWidget(load);
  layout->addLayout(buttons);

  message_ = new QLabel;
  message_->setObjectName("editor_message");
  message_->setWordWrap(true);
  // Long texts wrap instead of widening the dock (which would shrink the viewport mid-drag).
  for (QLabel* l : {message_, where_, kind_}) l->setSizePolicy(QSizePolicy::Ignored, QSizePolicy::Preferred);
  layout->addWidget(message_);
  connect(&undo_, &QUndoStack::cleanChanged, this, [this](bool clean) {
    setWindowTitle(clean ? tr("Muscle editor") : tr("Muscle editor*"));  // * = unsaved edits
  });

  setWidget(body);
  setMinimumWidth(340);
  RefreshFields();
}

void MuscleEditor::SetFace(FaceModel* face, FaceViewport* viewport) {
  if (viewport_ != viewport) {
    if (viewport_) disconnect(viewport_, nullptr, this, nullptr);
    viewport_ = viewport;
    if (viewport_) {
      connect(viewport_, &FaceViewport::HandlePressed, this, [this](int m, int) {
        SelectMuscle(m);
        ++drag_serial_;
      });
      connect(viewport_, &FaceViewport::HandleDragged, this, [this](int m, int h, const Eigen::Vector3d& p) {
        if (!face_ || m < 0 || m >= static_cast<int>(face_->rig.muscles.size())) return;
        Muscle edited = face_->rig.muscles[m];
        MoveMuscleHandle(&edited, h, p);
        ApplyEdit(m, edited, drag_serial_);
      });
    }
  }
  face_ = face;
  undo_.clear();
  selected_ = -1;
  const QSignalBlocker block(list_);
  list_->clear();
  if (face_) {
    for (const Muscle& m : face_->rig.muscles) {
      list_->addItem(QString::fromStdString(m.name) +
                     (m.type == MuscleType::kEllipsoid ? tr("  (ellipsoid)") : QString()));
    }
  }
  if (viewport_) viewport_->SetSelectedMuscle(-1);
  RefreshFields();
}

void MuscleEditor::SelectMuscle(int muscle) {
  if (!face_ || muscle < 0 || muscle >= static_cast<int>(face_->rig.muscles.size())) muscle = -1;
  if (muscle == selected_) return;
  selected_ = muscle;
  {
    const QSignalBlocker block(list_);
    list_->setCurrentRow(muscle);
  }
  if (viewport_) viewport_->SetSelectedMuscle(muscle);
  RefreshFields();
  if (muscle >= 0) {
    // Show the muscle working: selecting one contracts it to 60 % so edits are visible at once.
    const QSignalBlocker block(preview_);
    preview_->setValue(60);
    EmitPreview();
  }
}

int MuscleEditor::TwinOf(int muscle) const {
  if (!face_ || muscle < 0) return -1;
  const Muscle& m = face_->rig.muscles[muscle];
  int twin = m.mirror.empty() ? -1 : face_->rig.MuscleIndex(m.mirror);
  if (twin < 0 && m.name.size() > 2) {
    std::string other = m.name;
    char& side = other[other.size() - 1];
    if (other[other.size() - 2] == '_') {
      if (side == 'L' || side == 'l')
        side = side == 'L' ? 'R' : 'r';
      else if (side == 'R' || side == 'r')
        side = side == 'R' ? 'L' : 'l';
      if (other != m.name) twin = face_->rig.MuscleIndex(other);
    }
  }
  if (twin == muscle || (twin >= 0 && face_->rig.muscles[twin].type != m.type)) return -1;
  return twin;
}

bool MuscleEditor::ApplyEdit(int muscle, const Muscle& edited, int merge_key) {
  if (!face_ || muscle < 0 || muscle >= static_cast<int>(face_->rig.muscles.size())) return false;
  try {
    edited.Validate();
  } catch (const std::exception& e) {
    ShowMessage(QString::fromUtf8(e.what()), true);
    RefreshFields();
    return false;
  }
  std::vector<std::pair<int, Muscle>> before = {{muscle, face_->rig.muscles[muscle]}};
  std::vector<std::pair<int, Muscle>> after = {{muscle, edited}};
  const int twin = mirror_->isChecked() ? TwinOf(muscle) : -1;
  if (twin >= 0) {
    Muscle mirrored = MirroredMuscle(edited);
    mirrored.name = face_->rig.muscles[twin].name;
    mirrored.mirror = face_->rig.muscles[twin].mirror;
    before.emplace_back(twin, face_->rig.muscles[twin]);
    after.emplace_back(twin, mirrored);
  }
  const QString text = twin >= 0 ? tr("edit %1 and its twin").arg(QString::fromStdString(edited.name))
                                 : tr("edit %1").arg(QString::fromStdString(edited.name));
  undo_.push(new MuscleEditCommand(this, std::move(before), std::move(after), merge_key, text));
  ShowMessage(twin >= 0
                  ? tr("Edited %1 and, mirrored, %2.")
                        .arg(QString::fromStdString(edited.name), QString::fromStdString(face_->rig.muscles[twin].name))
                  : tr("Edited %1.").arg(QString::fromStdString(edited.name)),
              false);
  return true;
}

void MuscleEditor::SetMuscles(const std::vector<std::pair<int, Muscle>>& muscles) {
  if (!face_) return;
  std::vector<int> changed;
  for (const auto& [index, m] : muscles) {
    face_->rig.muscles[index] = m;
    changed.push_back(index);
  }
  RefreshFields();
  if (viewport_) viewport_->RigChanged();
  emit RigEdited(changed);
}

void MuscleEditor::RefreshFields() {
  refreshing_ = true;
  const bool have = face_ && selected_ >= 0;
  for (QDoubleSpinBox* f : fields_) f->setEnabled(have);
  preview_->setEnabled(have);
  if (!have) {
    kind_->setText(face_ ? tr("No muscle selected") : tr("No face"));
    where_->setText(tr("Pick a muscle in the list, or show the muscles and press on a handle."));
    linear_box_->setVisible(true);
    ellipsoid_box_->setVisible(false);
    refreshing_ = false;
    return;
  }
  const Muscle& m = face_->rig.muscles[selected_];
  const bool linear = m.type == MuscleType::kLinear;
  const int twin = TwinOf(selected_);
  kind_->setText(
      QStringLiteral("%1 — %2").arg(QString::fromStdString(m.name), linear ? tr("linear") : tr("ellipsoid")));
  const QString twin_text =
      twin >= 0 ? tr("Twin: %1").arg(QString::fromStdString(face_->rig.muscles[twin].name)) : tr("No twin");
  where_->setText(linear
                      ? tr("Origin %1 (red), insertion %2 (yellow). %3").arg(Vec(m.origin), Vec(m.insertion), twin_text)
                      : tr("Centre %1 (red), axis tips yellow. %2").arg(Vec(m.centre), twin_text));
  linear_box_->setVisible(linear);
  ellipsoid_box_->setVisible(!linear);
  const double scale = linear ? m.rf : m.semi_axes.mean();
  for (int f : {kRs, kRf, kLx, kLy, kLz}) fields_[f]->setSingleStep(std::max(0.01, 0.02 * scale));
  fields_[kZone]->setValue(m.zone_rad * kRadToDeg);
  fields_[kRs]->setValue(m.rs);
  fields_[kRf]->setValue(m.rf);
  fields_[kLx]->setValue(m.semi_axes.x());
  fields_[kLy]->setValue(m.semi_axes.y());
  fields_[kLz]->setValue(m.semi_axes.z());
  fields_[kFalloff]->setValue(m.falloff_start);
  fields_[kMin]->setValue(m.min);
  fields_[kMax]->setValue(m.max);
  refreshing_ = false;
}

void MuscleEditor::FieldEdited(int field) {
  if (refreshing_ || !face_ || selected_ < 0) return;
  Muscle m = face_->rig.muscles[selected_];
  const double v = fields_[field]->value();
  switch (field) {
    case kZone:
      m.zone_rad = v / kRadToDeg;
      break;
    case kRs:
      m.rs = v;
      break;
    case kRf:
      m.rf = v;
      break;
    case kLx:
      m.semi_axes.x() = v;
      break;
    case kLy:
      m.semi_axes.y() = v;
      break;
    case kLz:
      m.semi_axes.z() = v;
      break;
    case kFalloff:
      m.falloff_start = v;
      break;
    case kMin:
      m.min = v;
      break;
    case kMax:
      m.max = v;
      break;
    default:
      return;
  }
  if (m.min > m.max) {
    ShowMessage(tr("The contraction minimum (%1) must not exceed the maximum (%2).").arg(m.min).arg(m.max), true);
    RefreshFields();
    return;
  }
  if (ApplyEdit(selected_, m) && (field == kMin || field == kMax)) {
    emit RigReplaced();  // the DOF bounds changed: the window re-reads them
    EmitPreview();
  }
}

void MuscleEditor::EmitPreview() {
  if (!face_ || selected_ < 0) {
    preview_value_->clear();
    return;
  }
  const Muscle& m = face_->rig.muscles[selected_];
  const double k = m.min + (m.max - m.min) * preview_->value() / 100.0;
  preview_value_->setText(QString::number(k, 'f', 2));
  emit PreviewContraction(selected_, k);
}

void MuscleEditor::ShowMessage(const QString& text, bool error) {
  message_->setStyleSheet(error ? "color: #e05040" : "color: palette(mid)");
  message_->setText(text);
}

bool MuscleEditor::SaveMuscles(const QString& path) {
  if (!face_) return false;
  try {
    SaveMuscleRig(face_->rig, path.toStdString());
  } catch (const std::exception& e) {
    ShowMessage(tr("Cannot save the muscles: %1").arg(QString::fromUtf8(e.what())), true);
    return false;
  }
  undo_.setClean();
  ShowMessage(tr("Saved %1 muscles to %2.").arg(face_->rig.muscles.size()).arg(path), false);
  return true;
}

bool MuscleEditor::LoadMuscles(const QString& path) {
  if (!face_) return false;
  try {
    MuscleRig rig = LoadMuscleRig(path.toStdString(), face_->VertexCount());
    face_->rig = std::move(rig);
  } catch (const std::exception& e) {
    ShowMessage(tr("Cannot load the muscles (the current ones stay): %1").arg(QString::fromUtf8(e.what())), true);
    return false;
  }
  const int keep = selected_;
  SetFace(face_, viewport_);
  emit RigReplaced();
  SelectMuscle(keep);
  ShowMessage(tr("Loaded %1 muscles from %2.").arg(face_->rig.muscles.size()).arg(path), false);
  return true;
}

void MuscleEditor::Save() {
  QString start;
  if (face_ && !face_->source_dir.empty())
    start = QString::fromStdString((face_->source_dir / "muscles.json").string());
  const QString path =
      QFileDialog::getSaveFileName(this, tr("Save muscles"), start, tr("Muscles (*.json);;All files (*)"));
  if (!path.isEmpty()) SaveMuscles(path);
}

void MuscleEditor::Load() {
  const QString path =
      QFileDialog::getOpenFileName(this, tr("Load muscles"), QString(), tr("Muscles (*.json);;All files (*)"));
  if (!path.isEmpty()) LoadMuscles(path);
}

}  // namespace facecap
