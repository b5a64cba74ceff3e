// Tools ▸ Calibrate from the stickers: the rig's pose between the cameras without a board
// (tracking/marker_calibration.h, docs/method.md "Calibration from the stickers"). The performer
// turns and nods the head for a few seconds; the dialog collects both views' sticker blobs from
// the frames shown (counted in the source's frames, not wall time), fits the pose on a
// background thread, reports it and saves it as OpenCV YAML. The intrinsics are the current
// calibration's or a typed focal length; the scale a typed baseline or a measured distance
// between two stickers.
#pragma once

#include <QComboBox>
#include <QDialog>
#include <QDoubleSpinBox>
#include <QLabel>
#include <QProgressBar>
#include <QPushButton>
#include <QRadioButton>
#include <memory>
#include <optional>
#include <vector>

#include "pipeline_worker.h"
#include "tracking/blob_detector.h"
#include "tracking/marker_calibration.h"
#include "tracking/marker_template.h"

namespace facecap {

class StickerCalibration : public QDialog {
  Q_OBJECT

 public:
  // The template names the stickers (and labels them for a sticker distance); the predicate is
  // the one the tracking dock trained (or the default blue).
  StickerCalibration(MarkerTemplate templ, ColourPredicate predicate, QWidget* parent = nullptr);

  // The newest processed frame (MainWindow::FrameShown); collected while a take runs. Frames
  // without the captured images (LiveFrame::raw) are not counted.
  void SetFrame(std::shared_ptr<const facecap::LiveFrame> frame);
  // Starts collecting `seconds` of frames; the fit follows on its own.
  void Start();
  // Settings, as the widgets set them.
  void SetSeconds(double seconds);
  void SetTypedFocal(double focal_px);  // else the current calibration's intrinsics
  void SetBaseline(double baseline_mm);
  void SetStickerDistance(const QString& a, const QString& b, double mm);
  // Writes the fitted calibration; an error message or "".
  QString SaveTo(const QString& path) const;

  bool collecting() const { return collecting_; }
  int collected() const { return static_cast<int>(frames_.size()); }
  const std::optional<StereoRig>& calibration() const { return rig_; }
  QString report() const { return report_->text(); }

 signals:
  void CollectingChanged(bool on);  // MainWindow asks the worker for the captured frames meanwhile
  void Calibrated(bool ok);

 private:
  void Fit();

  MarkerTemplate template_;
  QDoubleSpinBox* seconds_ = nullptr;
  QRadioButton* current_intrinsics_ = nullptr;
  QRadioButton* typed_focal_ = nullptr;
  QDoubleSpinBox* focal_ = nullptr;
  QRadioButton* by_baseline_ = nullptr;
  QRadioButton* by_stickers_ = nullptr;
  QDoubleSpinBox* baseline_ = nullptr;
  QComboBox* sticker_a_ = nullptr;
  QComboBox* sticker_b_ = nullptr;
  QDoubleSpinBox* sticker_mm_ = nullptr;
  QPushButton* start_ = nullptr;
  QPushButton* save_ = nullptr;
  QProgressBar* progress_ = nullptr;
  QLabel* report_ = nullptr;

  ColourPredicate predicate_;
  bool collecting_ = false;
  bool fitting_ = false;
  int wanted_ = 0;
  std::vector<StereoBlobs> frames_;
  std::optional<StereoRig> current_rig_;  // the calibration the frames were processed with
  int width_ = 0, height_ = 0;
  std::optional<StereoRig> rig_;
};

}  // namespace facecap
