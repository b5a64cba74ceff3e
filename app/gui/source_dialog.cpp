#include "source_dialog.h"

#include <algorithm>
#include <initializer_list>

#include <QDialogButtonBox>
#include <QFileDialog>
#include <QFormLayout>
#include <QGridLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QPushButton>
#include <QRadioButton>
#include <QVBoxLayout>

#include "capture/dc1394_stereo_source.h"
#include "capture/v4l2_devices.h"

namespace facecap {
namespace {
enum Kind { kSynthetic, kChessboard, kV4l2, kDc1394, kSession, kVideos };
}

QLineEdit* SourceDialog::PathEdit(const QString& object_name, bool folder, const QString& filter, QWidget** row) {
  *row = new QWidget;
  auto* h = new QHBoxLayout(*row);
  h->setContentsMargins(0, 0, 0, 0);
  auto* edit = new QLineEdit;
  edit->setObjectName(object_name);
  auto* browse = new QPushButton(tr("Browse…"));
  h->addWidget(edit, 1);
  h->addWidget(browse);
  connect(browse, &QPushButton::clicked, this, [this, edit, folder, filter] {
    const QString path = folder ? QFileDialog::getExistingDirectory(this, tr("Choose a folder"), edit->text())
                                : QFileDialog::getOpenFileName(this, tr("Choose a file"), edit->text(), filter);
    if (!path.isEmpty()) edit->setText(path);
  });
  return edit;
}

SourceDialog::SourceDialog(const SourceRequest& current, QWidget* parent) : QDialog(parent), face_(current.face) {
  setWindowTitle(tr("Capture source"));
  setObjectName("source_dialog");
  auto* layout = new QVBoxLayout(this);
  kinds_ = new QButtonGroup(this);
  auto* grid = new QGridLayout;
  int row = 0;
  auto add_kind = [&](int id, const QString& label, QWidget* body) {
    auto* radio = new QRadioButton(label);
    radio->setObjectName(QString("kind_%1").arg(id));
    kinds_->addButton(radio, id);
    grid->addWidget(radio, row, 0, Qt::AlignTop);
    grid->addWidget(body, row, 1);
    ++row;
  };

  auto* synth = new QWidget;
  auto* synth_form = new QFormLayout(synth);
  synth_form->setContentsMargins(0, 0, 0, 0);
  synth_fps_ = new QDoubleSpinBox;
  synth_fps_->setRange(1, 240);
  synth_fps_->setValue(current.fps);
  synth_fps_->setSuffix(tr(" frames/s"));
  synth_noise_ = new QDoubleSpinBox;
  synth_noise_->setRange(0, 40);
  synth_noise_->setValue(current.noise);
  synth_noise_->setSuffix(tr(" grey levels"));
  performance_ = new QComboBox;
  performance_->addItem(tr("the six expressions in turn"), "all");
  for (const char* name : {"happiness", "sadness", "surprise", "fear", "disgust", "anger"}) {
    performance_->addItem(QString(name), QString(name));
  }
  synth_form->addRow(tr("Rate"), synth_fps_);
  synth_form->addRow(tr("Sensor noise"), synth_noise_);
  synth_form->addRow(tr("Performance"), performance_);
  eye_movements_ = new QCheckBox(tr("saccades between fixations (±20° yaw, ±12° pitch) and blinks"));
  eye_movements_->setObjectName("eye_movements");
  eye_movements_->setChecked(current.eye_movements);
  eye_movements_->setToolTip(
      tr("The performer looks about and blinks from 1.5 s on; the pipeline measures both from the images"));
  synth_form->addRow(tr("Eye movements"), eye_movements_);
  // What two USB webcams do (docs/method.md "Synthetic webcams"), each off at 0.
  auto spin = [](const char* name, double lo, double hi, double value, const QString& suffix, int decimals) {
    auto* box = new QDoubleSpinBox;
    box->setObjectName(name);
    box->setRange(lo, hi);
    box->setDecimals(decimals);
    box->setValue(value);
    box->setSuffix(suffix);
    box->setSpecialValueText(QObject::tr("off"));
    return box;
  };
  const WebcamOptions& w = current.webcam;
  camera_offset_ = spin("camera_offset", -50.0, 50.0, w.right_offset_ms, tr(" ms"), 1);
  camera_offset_->setSpecialValueText({});
  camera_offset_->setToolTip(
      tr("The right camera's clock ahead of the left's (unsynchronised webcams: up to "
         "half a frame)"));
  jpeg_quality_ = new QSpinBox;
  jpeg_quality_->setObjectName("jpeg_quality");
  jpeg_quality_->setRange(0, 100);
  jpeg_quality_->setValue(w.jpeg_quality);
  jpeg_quality_->setSpecialValueText(tr("off (YUYV)"));
  jpeg_quality_->setToolTip(tr("Motion-JPEG at this quality, 4:2:0 chroma, as most webcams send"));
  auto_controls_ = spin("auto_controls", 0.0, 0.5, std::max(w.exposure_wander, w.white_balance_wander), {}, 2);
  auto_controls_->setSingleStep(0.05);
  auto_controls_->setToolTip(tr("Automatic exposure and white balance: the relative size of their drift and jumps"));
  readout_ = spin("readout", 0.0, 50.0, w.readout_ms, tr(" ms"), 1);
  readout_->setToolTip(tr("Rolling shutter: first to last row (renders slower)"));
  exposure_ = spin("exposure", 0.0, 50.0, w.exposure_ms, tr(" ms"), 1);
  exposure_->setToolTip(tr("Motion blur: how long the shutter stays open (renders slower)"));
  defocus_ = spin("defocus", 0.0, 5.0, w.defocus_px[1], tr(" px"), 1);
  defocus_->setToolTip(tr("The right camera focused elsewhere: the radius each point spreads over"));
  lens_k1_ = spin("lens_k1", -0.5, 0.5, current.lens_k1, {}, 2);
  lens_k1_->setSingleStep(0.05);
  lens_k1_->setSpecialValueText({});
  lens_k1_->setToolTip(
      tr("Radial lens distortion k1 (OpenCV's model; a webcam's wide lens: -0.2), in the rig's "
         "calibration too"));
  synth_form->addRow(tr("Webcams: clock offset"), camera_offset_);
  synth_form->addRow(tr("Motion-JPEG quality"), jpeg_quality_);
  synth_form->addRow(tr("Auto exposure / white balance"), auto_controls_);
  synth_form->addRow(tr("Rolling shutter"), readout_);
  synth_form->addRow(tr("Exposure (motion blur)"), exposure_);
  synth_form->addRow(tr("Right camera defocus"), defocus_);
  synth_form->addRow(tr("Lens distortion k1"), lens_k1_);
  add_kind(kSynthetic, tr("Synthetic performer"), synth);
  auto* board_note = new QLabel(tr("a 9×6 chessboard in 12 poses, for the calibration wizard"));
  add_kind(kChessboard, tr("Synthetic chessboard"), board_note);

  auto* v4l2 = new QWidget;
  auto* v4l2_form = new QFormLayout(v4l2);
  v4l2_form->setContentsMargins(0, 0, 0, 0);
  v4l2_left_ = new QComboBox;
  v4l2_left_->setEditable(true);
  v4l2_left_->setObjectName("v4l2_left");
  v4l2_right_ = new QComboBox;
  v4l2_right_->setEditable(true);
  v4l2_right_->setObjectName("v4l2_right");
  v4l2_form->addRow(tr("Left (upper)"), v4l2_left_);
  v4l2_form->addRow(tr("Right (lower)"), v4l2_right_);
  add_kind(kV4l2, tr("V4L2 cameras"), v4l2);

  dc1394_ = new QComboBox;
  add_kind(kDc1394, tr("IEEE-1394 cameras"), dc1394_);

  QWidget* session_row = nullptr;
  session_ = PathEdit("session_path", true, {}, &session_row);
  add_kind(kSession, tr("Recorded session"), session_row);

  auto* videos = new QWidget;
  auto* video_form = new QFormLayout(videos);
  video_form->setContentsMargins(0, 0, 0, 0);
  QWidget* left_row = nullptr;
  QWidget* right_row = nullptr;
  const QString video_filter = tr("Videos (*.avi *.mp4 *.mkv *.mov);;All files (*)");
  video_left_ = PathEdit("video_left", false, video_filter, &left_row);
  video_right_ = PathEdit("video_right", false, video_filter, &right_row);
  video_form->addRow(tr("Left"), left_row);
  video_form->addRow(tr("Right"), right_row);
  add_kind(kVideos, tr("Video pair"), videos);

  auto* box = new QGroupBox(tr("Source"));
  box->setLayout(grid);
  layout->addWidget(box);
  device_note_ = new QLabel;
  device_note_->setWordWrap(true);
  device_note_->setStyleSheet("color: #666");
  layout->addWidget(device_note_);

  auto* calib_form = new QFormLayout;
  QWidget* calib_row = nullptr;
  calibration_ = PathEdit("calibration_path", false, tr("Calibrations (*.yml *.yaml);;All files (*)"), &calib_row);
  calibration_->setPlaceholderText(tr("the session's own, or the paper's rig"));
  calibration_->setText(current.calibration);
  calib_form->addRow(tr("Calibration"), calib_row);
  layout->addLayout(calib_form);

  auto* buttons = new QDialogButtonBox(QDialogButtonBox::Ok | QDialogButtonBox::Cancel);
  buttons->button(QDialogButtonBox::Ok)->setText(tr("Start capture"));
  connect(buttons, &QDialogButtonBox::accepted, this, &QDialog::accept);
  connect(buttons, &QDialogButtonBox::rejected, this, &QDialog::reject);
  layout->addWidget(buttons);

  ListDevices();
  int kind = current.kind == SourceRequest::Kind::kChessboard ? kChessboard : kSynthetic;
  if (current.kind == SourceRequest::Kind::kSpec) {
    const QString& s = current.spec;
    kind = s.startsWith("v4l2")       ? kV4l2
           : s.startsWith("dc1394")   ? kDc1394
           : s.startsWith("session:") ? kSession
                                      : kVideos;
    if (kind == kSession) session_->setText(s.mid(8));
  }
  kinds_->button(kind)->setChecked(true);
  connect(kinds_, &QButtonGroup::idClicked, this, [this] { UpdateEnabled(); });
  UpdateEnabled();
}

void SourceDialog::ListDevices() {
  QStringList notes;
  const std::vector<V4l2DeviceInfo> devices = EnumerateV4l2Devices();
  for (const V4l2DeviceInfo& d : devices) {
    if (!d.error.empty()) {
      notes << tr("%1: %2").arg(QString::fromStdString(d.path), QString::fromStdString(d.error));
      continue;
    }
    if (!d.can_capture) continue;
    const QString label = QString::fromStdString(d.path + "  " + d.card);
    v4l2_left_->addItem(label, QString::fromStdString(d.path));
    v4l2_right_->addItem(label, QString::fromStdString(d.path));
  }
  if (v4l2_left_->count() == 0) {
    notes << tr("No V4L2 capture device found (type a path such as /dev/video0 to try one).");
    v4l2_left_->setEditText("/dev/video0");
    v4l2_right_->setEditText("/dev/video2");
  } else if (v4l2_right_->count() > 1) {
    v4l2_right_->setCurrentIndex(1);
  }
  try {
    for (const Dc1394CameraId& c : EnumerateDc1394Cameras()) {
      dc1394_->addItem(QString::fromStdString(c.vendor + " " + c.model) +
                       QString(" (0x%1)").arg(c.guid, 16, 16, QChar('0')));
    }
  } catch (const std::exception& e) {
    notes << tr("IEEE-1394: %1").arg(QString::fromUtf8(e.what()));
  }
  if (dc1394_->count() == 0) dc1394_->addItem(tr("the first two cameras on the bus"));
  device_note_->setText(notes.join("\n"));
}

void SourceDialog::UpdateEnabled() {
  const int id = kinds_->checkedId();
  synth_fps_->setEnabled(id == kSynthetic);
  synth_noise_->setEnabled(id == kSynthetic);
  performance_->setEnabled(id == kSynthetic);
  eye_movements_->setEnabled(id == kSynthetic);
  for (QWidget* w : std::initializer_list<QWidget*>{camera_offset_, jpeg_quality_, auto_controls_, readout_, exposure_,
                                                    defocus_, lens_k1_}) {
    w->setEnabled(id == kSynthetic);
  }
  v4l2_left_->setEnabled(id == kV4l2);
  v4l2_right_->setEnabled(id == kV4l2);
  dc1394_->setEnabled(id == kDc1394);
  session_->parentWidget()->setEnabled(id == kSession);
  video_left_->parentWidget()->setEnabled(id == kVideos);
  video_right_->parentWidget()->setEnabled(id == kVideos);
}

SourceRequest SourceDialog::request() const {
  SourceRequest r;
  r.face = face_;
  r.calibration = calibration_->text().trimmed();
  auto device = [](const QComboBox* c) {
    const int i = c->findText(c->currentText());
    return i >= 0 && !c->itemData(i).isNull() ? c->itemData(i).toString() : c->currentText().trimmed();
  };
  switch (kinds_->checkedId()) {
    case kSynthetic:
      r.kind = SourceRequest::Kind::kSynthetic;
      r.fps = synth_fps_->value();
      r.noise = synth_noise_->value();
      r.performance = performance_->currentData().toString();
      r.eye_movements = eye_movements_->isChecked();
      r.webcam.right_offset_ms = camera_offset_->value();
      r.webcam.jpeg_quality = jpeg_quality_->value();
      r.webcam.exposure_wander = auto_controls_->value();
      r.webcam.white_balance_wander = 2.0 / 3.0 * auto_controls_->value();  // the balance moves less
      r.webcam.readout_ms = readout_->value();
      r.webcam.exposure_ms = exposure_->value();
      r.webcam.defocus_px = {0.0, defocus_->value()};
      r.lens_k1 = lens_k1_->value();
      break;
    case kChessboard:
      r.kind = SourceRequest::Kind::kChessboard;
      r.fps = 2.0;
      break;
    case kV4l2:
      r.kind = SourceRequest::Kind::kSpec;
      r.spec = "v4l2:" + device(v4l2_left_) + "," + device(v4l2_right_);
      break;
    case kDc1394:
      r.kind = SourceRequest::Kind::kSpec;
      r.spec = "dc1394";
      break;
    case kSession:
      r.kind = SourceRequest::Kind::kSpec;
      r.spec = "session:" + session_->text().trimmed();
      break;
    default:
      r.kind = SourceRequest::Kind::kSpec;
      r.spec = "videos:" + video_left_->text().trimmed() + "," + video_right_->text().trimmed();
      break;
  }
  return r;
}

}  // namespace facecap
