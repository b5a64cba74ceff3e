// Tools ▸ Calibration wizard: live chessboard detection on both camera images with a coverage
// indicator (the image cells the captured views have covered), capture of views, stereo
// calibration (tracking/calibration.h, on a background thread with a cancellable progress
// dialog), the errors per view, and saving the calibration as OpenCV YAML.
#pragma once

#include <QDialog>
#include <QDoubleSpinBox>
#include <QLabel>
#include <QPushButton>
#include <QSpinBox>
#include <QTemporaryDir>
#include <QTextEdit>
#include <QTimer>
#include <array>
#include <memory>
#include <optional>
#include <vector>

#include "pipeline_worker.h"
#include "tracking/calibration.h"

namespace facecap {

class CalibrationWizard : public QDialog {
  Q_OBJECT

 public:
  static constexpr int kCells = 4;  // coverage grid per view

  explicit CalibrationWizard(QWidget* parent = nullptr);

  // The newest camera frame (connected to MainWindow::FrameShown).
  void SetFrame(std::shared_ptr<const facecap::LiveFrame> frame);
  // Adds a view pair from images (any format), as the Capture button does; false when the pattern
  // is not found in both.
  bool AddViewPair(const QImage& left, const QImage& right);
  // Calibrates from the captured views on a background thread; the result lands in
  // calibration() and the report text.
  void Calibrate();
  int views() const { return static_cast<int>(pairs_.size()); }
  const std::optional<StereoRig>& calibration() const { return rig_; }
  QString report() const { return report_->toPlainText(); }
  double coverage(int view) const;  // fraction of cells covered, 0..1
  CalibrationOptions options() const;

 signals:
  void Calibrated(bool ok);

 private:
  void Detect();
  void Redraw();
  bool Find(const QImage& image, std::vector<QPointF>* corners) const;

  QSpinBox* columns_ = nullptr;
  QSpinBox* rows_ = nullptr;
  QDoubleSpinBox* square_ = nullptr;
  std::array<QLabel*, 2> image_labels_{};
  QLabel* detection_ = nullptr;
  QPushButton* capture_ = nullptr;
  QPushButton* calibrate_ = nullptr;
  QPushButton* save_ = nullptr;
  QTextEdit* report_ = nullptr;
  QTimer detect_timer_;

  std::shared_ptr<const LiveFrame> frame_;
  std::array<std::vector<QPointF>, 2> corners_;  // of the current frame (image pixels)
  std::array<std::array<int, kCells * kCells>, 2> covered_{};
  QTemporaryDir dir_;
  std::vector<CalibrationImagePair> pairs_;
  std::optional<StereoRig> rig_;
  bool busy_ = false;
};

}  // namespace facecap
