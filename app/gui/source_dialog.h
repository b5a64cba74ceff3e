// Capture ▸ Source…: pick V4L2 cameras, IEEE-1394 cameras, a recorded session, a video pair or
// the synthetic performer, with an optional calibration file. Devices are listed when the
// dialog opens (a device that cannot be queried shows why).
#pragma once

#include <QButtonGroup>
#include <QCheckBox>
#include <QComboBox>
#include <QDialog>
#include <QDoubleSpinBox>
#include <QLabel>
#include <QLineEdit>
#include <QSpinBox>

#include "pipeline_worker.h"

namespace facecap {

class SourceDialog : public QDialog {
  Q_OBJECT

 public:
  explicit SourceDialog(const SourceRequest& current, QWidget* parent = nullptr);
  SourceRequest request() const;

 private:
  void ListDevices();
  void UpdateEnabled();
  QLineEdit* PathEdit(const QString& object_name, bool folder, const QString& filter, QWidget** row);

  QButtonGroup* kinds_ = nullptr;
  QDoubleSpinBox* synth_fps_ = nullptr;
  QDoubleSpinBox* synth_noise_ = nullptr;
  QComboBox* performance_ = nullptr;
  QCheckBox* eye_movements_ = nullptr;
  // The synthetic performer's webcams (synth/webcam.h).
  QDoubleSpinBox* camera_offset_ = nullptr;
  QSpinBox* jpeg_quality_ = nullptr;
  QDoubleSpinBox* auto_controls_ = nullptr;
  QDoubleSpinBox* readout_ = nullptr;
  QDoubleSpinBox* exposure_ = nullptr;
  QDoubleSpinBox* defocus_ = nullptr;
  QDoubleSpinBox* lens_k1_ = nullptr;
  QComboBox* v4l2_left_ = nullptr;
  QComboBox* v4l2_right_ = nullptr;
  QComboBox* dc1394_ = nullptr;
  QLabel* device_note_ = nullptr;
  QLineEdit* session_ = nullptr;
  QLineEdit* video_left_ = nullptr;
  QLineEdit* video_right_ = nullptr;
  QLineEdit* calibration_ = nullptr;
  QString face_;
};

}  // namespace facecap
