// A slider per DOF of a face (muscles, jaw, gaze), grouped, with live values; emits the whole
// DOF vector whenever the user moves one. SetDofs() updates the sliders without emitting.
#pragma once

#include <Eigen/Core>
#include <QLabel>
#include <QSlider>
#include <QWidget>
#include <vector>

#include "muscle/face_model.h"

namespace facecap {

class DofPanel : public QWidget {
  Q_OBJECT

 public:
  explicit DofPanel(QWidget* parent = nullptr);
  void SetFace(const FaceModel* face);
  void SetDofs(const Eigen::VectorXd& dofs);
  const Eigen::VectorXd& dofs() const { return dofs_; }
  QSlider* slider(int dof) const { return sliders_.at(dof); }

 signals:
  void DofsChanged(const Eigen::VectorXd& dofs);

 private:
  static constexpr int kSteps = 1000;
  void UpdateLabel(int dof);

  const FaceModel* face_ = nullptr;
  std::vector<Dof> dof_info_;
  std::vector<QSlider*> sliders_;
  std::vector<QLabel*> values_;
  Eigen::VectorXd dofs_;
  bool updating_ = false;
};

}  // namespace facecap
