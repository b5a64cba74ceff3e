#include "sticker_calibration.h"

#include <Eigen/Geometry>
#include <QButtonGroup>
#include <QFileDialog>
#include <QFormLayout>
#include <QHBoxLayout>
#include <QThread>
#include <QVBoxLayout>
#include <cmath>
#include <numbers>

namespace facecap {
namespace {

// Widgets side by side on one form row, left-aligned.
QWidget* Row(std::initializer_list<QWidget*> widgets) {
  auto* row = new QWidget;
  auto* h = new QHBoxLayout(row);
  h->setContentsMargins(0, 0, 0, 0);
  for (QWidget* w : widgets) h->addWidget(w);
  h->addStretch(1);
  return row;
}

}  // namespace

StickerCalibration::StickerCalibration(MarkerTemplate templ, ColourPredicate predicate, QWidget* parent)
    : QDialog(parent), template_(std::move(templ)), predicate_(std::move(predicate)) {
  setWindowTitle(tr("Calibrate from the stickers"));
  setObjectName("sticker_calibration");
  auto* layout = new QVBoxLayout(this);
  auto* intro =
      new QLabel(tr("No chessboard needed: with the stickers on, sit where you will perform and, once started, "
                    "turn and nod your head slowly (left and right, up and down) until the bar is full. The "
                    "pose between the cameras is fitted from the stickers both cameras see."));
  intro->setWordWrap(true);
  layout->addWidget(intro);

  auto* form = new QFormLayout;
  seconds_ = new QDoubleSpinBox;
  seconds_->setRange(3.0, 120.0);
  seconds_->setValue(20.0);
  seconds_->setSuffix(tr(" s of frames"));
  form->addRow(tr("Take"), seconds_);

  current_intrinsics_ = new QRadioButton(tr("the current calibration's"));
  typed_focal_ = new QRadioButton(tr("a focal length of"));
  current_intrinsics_->setChecked(true);
  focal_ = new QDoubleSpinBox;
  focal_->setRange(50.0, 10000.0);
  focal_->setValue(770.0);
  focal_->setSuffix(" px");
  auto* intrinsics_group = new QButtonGroup(this);
  intrinsics_group->addButton(current_intrinsics_);
  intrinsics_group->addButton(typed_focal_);
  form->addRow(tr("Intrinsics"), Row({current_intrinsics_, typed_focal_, focal_}));

  by_stickers_ = new QRadioButton(tr("between"));
  by_baseline_ = new QRadioButton(tr("or the lenses"));
  by_stickers_->setChecked(true);
  sticker_a_ = new QComboBox;
  sticker_b_ = new QComboBox;
  for (const TemplateMarker& m : template_.markers) {
    sticker_a_->addItem(QString::fromStdString(m.name));
    sticker_b_->addItem(QString::fromStdString(m.name));
  }
  sticker_a_->setCurrentText("left_outer_eye");
  sticker_b_->setCurrentText("right_outer_eye");
  sticker_mm_ = new QDoubleSpinBox;
  sticker_mm_->setRange(5.0, 500.0);
  sticker_mm_->setValue(95.0);
  sticker_mm_->setSuffix(" mm");
  baseline_ = new QDoubleSpinBox;
  baseline_->setRange(10.0, 2000.0);
  baseline_->setValue(150.0);
  baseline_->setSuffix(" mm apart");
  auto* scale_group = new QButtonGroup(this);
  scale_group->addButton(by_stickers_);
  scale_group->addButton(by_baseline_);
  form->addRow(tr("Scale: measured"), Row({by_stickers_, sticker_a_, new QLabel(tr("and")), sticker_b_, sticker_mm_,
                                           by_baseline_, baseline_}));
  layout->addLayout(form);

  progress_ = new QProgressBar;
  progress_->setObjectName("sticker_progress");
  progress_->setRange(0, 1);
  progress_->setValue(0);
  layout->addWidget(progress_);
  report_ = new QLabel(tr("Open a camera source, then Start."));
  report_->setObjectName("sticker_report");
  report_->setWordWrap(true);
  report_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  layout->addWidget(report_);

  auto* buttons = new QHBoxLayout;
  start_ = new QPushButton(tr("Start"));
  save_ = new QPushButton(tr("Save calibration…"));
  save_->setEnabled(false);
  auto* close = new QPushButton(tr("Close"));
  buttons->addWidget(start_);
  buttons->addStretch(1);
  buttons->addWidget(save_);
  buttons->addWidget(close);
  layout->addLayout(buttons);
  connect(start_, &QPushButton::clicked, this, &StickerCalibration::Start);
  connect(close, &QPushButton::clicked, this, &QDialog::close);
  connect(save_, &QPushButton::clicked, this, [this] {
    const QString path =
        QFileDialog::getSaveFileName(this, tr("Save calibration"), "calib.yml", tr("OpenCV YAML (*.yml *.yaml)"));
    if (path.isEmpty()) return;
    const QString error = SaveTo(path);
    report_->setText(error.isEmpty() ? report_->text() + tr("\nSaved to %1").arg(path) : error);
  });
}

void StickerCalibration::SetSeconds(double seconds) { seconds_->setValue(seconds); }

void StickerCalibration::SetTypedFocal(double focal_px) {
  typed_focal_->setChecked(true);
  focal_->setValue(focal_px);
}

void StickerCalibration::SetBaseline(double baseline_mm) {
  by_baseline_->setChecked(true);
  baseline_->setValue(baseline_mm);
}

void StickerCalibration::SetStickerDistance(const QString& a, const QString& b, double mm) {
  by_stickers_->setChecked(true);
  sticker_a_->setCurrentText(a);
  sticker_b_->setCurrentText(b);
  sticker_mm_->setValue(mm);
}

void StickerCalibration::Start() {
  if (fitting_) return;
  frames_.clear();
  rig_.reset();
  save_->setEnabled(false);
  wanted_ = 0;  // set from the first frame's rate
  collecting_ = true;
  start_->setEnabled(false);
  report_->setText(tr("Turn and nod your head slowly…"));
  emit CollectingChanged(true);
}

void StickerCalibration::SetFrame(std::shared_ptr<const LiveFrame> frame) {
  if (!collecting_ || !frame || !frame->raw) return;
  if (wanted_ == 0) {
    const double fps = frame->fps > 0.0 ? frame->fps : 30.0;
    wanted_ = static_cast<int>(std::ceil(seconds_->value() * fps));
    progress_->setRange(0, wanted_);
  }
  // The tracker's blobs, but decoded frames read by pair chroma (docs/method.md "Calibration
  // from the stickers"), as facecap-cli calibrate-markers reads them.
  const BlobDetector detector(&predicate_);
  Image scratch;
  StereoBlobs b;
  for (const Blob& blob :
       DetectAsTracked(detector, frame->raw->left.image, &scratch, ChromaSampling::kHalfHorizontal)) {
    b.left.emplace_back(blob.x, blob.y);
  }
  for (const Blob& blob :
       DetectAsTracked(detector, frame->raw->right.image, &scratch, ChromaSampling::kHalfHorizontal)) {
    b.right.emplace_back(blob.x, blob.y);
  }
  frames_.push_back(std::move(b));
  current_rig_ = frame->rig;
  width_ = frame->raw->left.image.width;
  height_ = frame->raw->left.image.height;
  progress_->setValue(static_cast<int>(frames_.size()));
  if (static_cast<int>(frames_.size()) >= wanted_) {
    collecting_ = false;
    emit CollectingChanged(false);
    Fit();
  }
}

void StickerCalibration::Fit() {
  fitting_ = true;
  report_->setText(tr("Fitting the pose from %1 frames…").arg(frames_.size()));
  CameraIntrinsics left, right;
  if (typed_focal_->isChecked() || !current_rig_) {
    left.width = width_;
    left.height = height_;
    left.k << focal_->value(), 0, 0.5 * width_ - 0.5, 0, focal_->value(), 0.5 * height_ - 0.5, 0, 0, 1;
    right = left;
  } else {
    left = current_rig_->left;
    right = current_rig_->right;
  }
  MarkerCalibrationOptions o;
  if (by_baseline_->isChecked()) {
    o.baseline_mm = baseline_->value();
  } else {
    o.sticker_a = sticker_a_->currentText().toStdString();
    o.sticker_b = sticker_b_->currentText().toStdString();
    o.sticker_distance_mm = sticker_mm_->value();
  }
  struct Outcome {
    std::optional<StereoRig> rig;
    MarkerCalibrationSummary summary;
    QString error;
  };
  auto outcome = std::make_shared<Outcome>();
  QThread* thread = QThread::create([outcome, frames = frames_, left, right, templ = template_, o] {
    try {
      o.Validate();
      outcome->rig = CalibrateRigFromMarkers(frames, left, right, templ, o, &outcome->summary);
    } catch (const std::exception& e) {
      outcome->error = QString::fromUtf8(e.what());
    }
  });
  connect(thread, &QThread::finished, this, [this, thread, outcome] {
    thread->deleteLater();
    fitting_ = false;
    start_->setEnabled(true);
    if (!outcome->rig) {
      report_->setText(tr("No calibration: %1").arg(outcome->error));
      emit Calibrated(false);
      return;
    }
    rig_ = outcome->rig;
    QString text = QString::fromStdString(outcome->summary.BriefReport());
    if (current_rig_) {
      const double turn = Eigen::AngleAxisd(rig_->r * current_rig_->r.transpose()).angle() * 180.0 / std::numbers::pi;
      text += tr("\nAgainst the calibration in use: turned %1°, baseline %2 mm (was %3 mm).")
                  .arg(turn, 0, 'f', 2)
                  .arg(rig_->baseline_mm(), 0, 'f', 1)
                  .arg(current_rig_->baseline_mm(), 0, 'f', 1);
    }
    report_->setText(text);
    save_->setEnabled(true);
    emit Calibrated(true);
  });
  thread->start();
}

QString StickerCalibration::SaveTo(const QString& path) const {
  if (!rig_) return tr("Nothing to save: no calibration has been fitted.");
  try {
    rig_->Save(path.toStdString());
    return {};
  } catch (const std::exception& e) {
    return tr("Cannot save: %1").arg(QString::fromUtf8(e.what()));
  }
}

}  // namespace facecap
