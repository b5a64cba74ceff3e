#include "dof_panel.h"

#include <QFormLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QVBoxLayout>
#include <cmath>

namespace facecap {

DofPanel::DofPanel(QWidget* parent) : QWidget(parent) { new QVBoxLayout(this); }

void DofPanel::SetFace(const FaceModel* face) {
  face_ = face;
  QLayout* outer = layout();
  while (QLayoutItem* item = outer->takeAt(0)) {
    delete item->widget();
    delete item;
  }
  sliders_.clear();
  values_.clear();
  dof_info_ = face->Dofs();
  dofs_ = face->NeutralDofs();

  auto* muscles = new QGroupBox(tr("Muscles"));
  auto* muscle_form = new QFormLayout(muscles);
  auto* other = new QGroupBox(tr("Jaw and gaze"));
  auto* other_form = new QFormLayout(other);
  for (int i = 0; i < static_cast<int>(dof_info_.size()); ++i) {
    const Dof& d = dof_info_[i];
    auto* row = new QWidget;
    auto* h = new QHBoxLayout(row);
    h->setContentsMargins(0, 0, 0, 0);
    auto* slider = new QSlider(Qt::Horizontal);
    slider->setRange(0, kSteps);
    slider->setObjectName(QString::fromStdString("dof_" + d.name));
    auto* value = new QLabel;
    value->setMinimumWidth(52);
    value->setAlignment(Qt::AlignRight | Qt::AlignVCenter);
    h->addWidget(slider, 1);
    h->addWidget(value);
    sliders_.push_back(slider);
    values_.push_back(value);
    const bool is_muscle = d.type == DofType::kLinear || d.type == DofType::kEllipsoid;
    QString label = QString::fromStdString(d.name);
    label.replace('_', ' ');
    (is_muscle ? muscle_form : other_form)->addRow(label, row);
    connect(slider, &QSlider::valueChanged, this, [this, i](int step) {
      if (updating_) return;
      const Dof& info = dof_info_[i];
      dofs_[i] = info.min + (info.max - info.min) * step / kSteps;
      UpdateLabel(i);
      emit DofsChanged(dofs_);
    });
  }
  outer->addWidget(muscles);
  outer->addWidget(other);
  static_cast<QVBoxLayout*>(outer)->addStretch(1);
  SetDofs(dofs_);
}

void DofPanel::SetDofs(const Eigen::VectorXd& dofs) {
  if (dofs.size() != static_cast<Eigen::Index>(dof_info_.size())) return;
  updating_ = true;
  dofs_ = dofs;
  for (int i = 0; i < static_cast<int>(sliders_.size()); ++i) {
    const Dof& d = dof_info_[i];
    const double t = d.max > d.min ? (dofs[i] - d.min) / (d.max - d.min) : 0.0;
    sliders_[i]->setValue(static_cast<int>(std::lround(t * kSteps)));
    UpdateLabel(i);
  }
  updating_ = false;
}

void DofPanel::UpdateLabel(int dof) {
  const Dof& d = dof_info_[dof];
  const bool angle = d.type == DofType::kJaw || d.type == DofType::kGaze;
  values_[dof]->setText(angle ? QString::number(dofs_[dof] * 180.0 / M_PI, 'f', 1) + QChar(0x00B0)
                              : QString::number(dofs_[dof], 'f', 2));
}

}  // namespace facecap
