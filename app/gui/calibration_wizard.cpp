#include "calibration_wizard.h"

#include <QFileDialog>
#include <QFormLayout>
#include <QHBoxLayout>
#include <QPainter>
#include <QProgressDialog>
#include <QThread>
#include <QVBoxLayout>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace facecap {

CalibrationWizard::CalibrationWizard(QWidget* parent) : QDialog(parent) {
  setWindowTitle(tr("Calibration wizard"));
  setObjectName("calibration_wizard");
  auto* layout = new QVBoxLayout(this);
  auto* intro =
      new QLabel(tr("1. Hold a printed chessboard in front of both cameras; corners found are drawn in "
                    "colour.  2. Capture views that together cover the images (the green cells).  "
                    "3. Calibrate, check the errors, save."));
  intro->setWordWrap(true);
  layout->addWidget(intro);

  auto* form = new QFormLayout;
  columns_ = new QSpinBox;
  columns_->setRange(3, 30);
  columns_->setValue(9);
  rows_ = new QSpinBox;
  rows_->setRange(3, 30);
  rows_->setValue(6);
  square_ = new QDoubleSpinBox;
  square_->setRange(1, 500);
  square_->setValue(25.0);
  square_->setSuffix(" mm");
  auto* pattern = new QWidget;
  auto* ph = new QHBoxLayout(pattern);
  ph->setContentsMargins(0, 0, 0, 0);
  ph->addWidget(columns_);
  ph->addWidget(new QLabel("×"));
  ph->addWidget(rows_);
  ph->addWidget(new QLabel(tr("inner corners, square")));
  ph->addWidget(square_);
  ph->addStretch(1);
  form->addRow(tr("Chessboard"), pattern);
  layout->addLayout(form);

  auto* images = new QHBoxLayout;
  for (int v = 0; v < 2; ++v) {
    image_labels_[v] = new QLabel;
    image_labels_[v]->setMinimumSize(320, 240);
    image_labels_[v]->setAlignment(Qt::AlignCenter);
    image_labels_[v]->setStyleSheet("background: #202024; color: #ccc");
    image_labels_[v]->setText(tr("no camera image"));
    images->addWidget(image_labels_[v]);
  }
  layout->addLayout(images);
  detection_ = new QLabel;
  detection_->setObjectName("detection_status");
  layout->addWidget(detection_);

  auto* buttons = new QHBoxLayout;
  capture_ = new QPushButton(tr("Capture view"));
  capture_->setObjectName("capture_view");
  capture_->setEnabled(false);
  calibrate_ = new QPushButton(tr("Calibrate"));
  calibrate_->setObjectName("calibrate");
  calibrate_->setEnabled(false);
  save_ = new QPushButton(tr("Save calibration…"));
  save_->setObjectName("save_calibration");
  save_->setEnabled(false);
  auto* close = new QPushButton(tr("Close"));
  buttons->addWidget(capture_);
  buttons->addWidget(calibrate_);
  buttons->addWidget(save_);
  buttons->addStretch(1);
  buttons->addWidget(close);
  layout->addLayout(buttons);
  report_ = new QTextEdit;
  report_->setReadOnly(true);
  report_->setObjectName("calibration_report");
  report_->setMinimumHeight(110);
  report_->setPlaceholderText(tr("The calibration's errors appear here."));
  layout->addWidget(report_);

  connect(close, &QPushButton::clicked, this, &QDialog::close);
  connect(capture_, &QPushButton::clicked, this, [this] {
    if (frame_) AddViewPair(frame_->left, frame_->right);
  });
  connect(calibrate_, &QPushButton::clicked, this, &CalibrationWizard::Calibrate);
  connect(save_, &QPushButton::clicked, this, [this] {
    if (!rig_) return;
    const QString path =
        QFileDialog::getSaveFileName(this, tr("Save calibration"), "calib.yml", tr("OpenCV YAML (*.yml *.yaml)"));
    if (path.isEmpty()) return;
    try {
      rig_->Save(path.toStdString());
      report_->append(tr("\nSaved to %1; give it in Capture ▸ Source… ▸ Calibration.").arg(path));
    } catch (const std::exception& e) {
      report_->append(tr("\nCannot save: %1").arg(QString::fromUtf8(e.what())));
    }
  });
  detect_timer_.setInterval(250);
  connect(&detect_timer_, &QTimer::timeout, this, &CalibrationWizard::Detect);
  detect_timer_.start();
  if (!dir_.isValid())
    report_->setPlainText(tr("Cannot create a temporary folder for the views: %1").arg(dir_.errorString()));
}

CalibrationOptions CalibrationWizard::options() const {
  CalibrationOptions o;
  o.columns = columns_->value();
  o.rows = rows_->value();
  o.square_mm = square_->value();
  return o;
}

void CalibrationWizard::SetFrame(std::shared_ptr<const LiveFrame> frame) { frame_ = std::move(frame); }

bool CalibrationWizard::Find(const QImage& image, std::vector<QPointF>* corners) const {
  corners->clear();
  if (image.isNull()) return false;
  const QImage rgb = image.convertToFormat(QImage::Format_RGB888);
  const cv::Mat mat(rgb.height(), rgb.width(), CV_8UC3, const_cast<uchar*>(rgb.constBits()),
                    static_cast<size_t>(rgb.bytesPerLine()));
  cv::Mat grey;
  cv::cvtColor(mat, grey, cv::COLOR_RGB2GRAY);
  std::vector<cv::Point2f> found;
  const bool ok =
      cv::findChessboardCorners(grey, cv::Size(columns_->value(), rows_->value()), found,
                                cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_FAST_CHECK);
  if (!ok) return false;
  for (const cv::Point2f& p : found) corners->push_back(QPointF(p.x, p.y));
  return true;
}

void CalibrationWizard::Detect() {
  if (!frame_ || busy_) return;
  const bool left = Find(frame_->left, &corners_[0]);
  const bool right = Find(frame_->right, &corners_[1]);
  capture_->setEnabled(left && right && dir_.isValid());
  detection_->setText(tr("Chessboard: left %1, right %2 · %3 views captured · coverage left %4%, right %5%")
                          .arg(left ? tr("found") : tr("not found"), right ? tr("found") : tr("not found"))
                          .arg(pairs_.size())
                          .arg(static_cast<int>(coverage(0) * 100))
                          .arg(static_cast<int>(coverage(1) * 100)));
  Redraw();
}

double CalibrationWizard::coverage(int view) const {
  int n = 0;
  for (int c : covered_[view]) n += c > 0;
  return static_cast<double>(n) / (kCells * kCells);
}

void CalibrationWizard::Redraw() {
  if (!frame_) return;
  for (int v = 0; v < 2; ++v) {
    const QImage& image = v == 0 ? frame_->left : frame_->right;
    if (image.isNull()) continue;
    QImage shown = image.convertToFormat(QImage::Format_RGB32);
    QPainter p(&shown);
    const double cw = shown.width() / static_cast<double>(kCells);
    const double ch = shown.height() / static_cast<double>(kCells);
    for (int c = 0; c < kCells * kCells; ++c) {
      const QRectF cell((c % kCells) * cw, (c / kCells) * ch, cw, ch);
      if (covered_[v][c] > 0) p.fillRect(cell, QColor(0, 200, 0, 60));
      p.setPen(QColor(255, 255, 255, 60));
      p.drawRect(cell);
    }
    p.setRenderHint(QPainter::Antialiasing);
    const double d = frame_->decimation;
    for (size_t i = 0; i < corners_[v].size(); ++i) {
      p.setPen(QPen(QColor::fromHsv(static_cast<int>(i * 300 / std::max<size_t>(1, corners_[v].size())), 255, 255), 2));
      p.drawEllipse(corners_[v][i] / d * 1.0, 3, 3);
    }
    p.end();
    image_labels_[v]->setPixmap(
        QPixmap::fromImage(shown).scaled(image_labels_[v]->size(), Qt::KeepAspectRatio, Qt::SmoothTransformation));
  }
}

bool CalibrationWizard::AddViewPair(const QImage& left, const QImage& right) {
  std::array<std::vector<QPointF>, 2> corners;
  if (!Find(left, &corners[0]) || !Find(right, &corners[1]) || !dir_.isValid()) return false;
  const int k = static_cast<int>(pairs_.size());
  CalibrationImagePair pair;
  pair.left_name = QString("left_%1.png").arg(k, 3, 10, QChar('0')).toStdString();
  pair.right_name = QString("right_%1.png").arg(k, 3, 10, QChar('0')).toStdString();
  pair.left_path = (dir_.path() + "/" + QString::fromStdString(pair.left_name)).toStdString();
  pair.right_path = (dir_.path() + "/" + QString::fromStdString(pair.right_name)).toStdString();
  if (!left.save(QString::fromStdString(pair.left_path.string())) ||
      !right.save(QString::fromStdString(pair.right_path.string()))) {
    report_->setPlainText(tr("Cannot write the view images to %1").arg(dir_.path()));
    return false;
  }
  pairs_.push_back(pair);
  for (int v = 0; v < 2; ++v) {
    const QImage& image = v == 0 ? left : right;
    for (const QPointF& c : corners[v]) {
      const int cx = std::clamp(static_cast<int>(c.x() * kCells / image.width()), 0, kCells - 1);
      const int cy = std::clamp(static_cast<int>(c.y() * kCells / image.height()), 0, kCells - 1);
      ++covered_[v][cy * kCells + cx];
    }
  }
  calibrate_->setEnabled(static_cast<int>(pairs_.size()) >= options().min_pairs);
  detection_->setText(tr("%1 views captured (%2 needed)").arg(pairs_.size()).arg(options().min_pairs));
  return true;
}

void CalibrationWizard::Calibrate() {
  if (busy_) return;
  busy_ = true;
  calibrate_->setEnabled(false);
  struct Outcome {
    std::optional<StereoRig> rig;
    CalibrationSummary summary;
    QString error;
  };
  auto outcome = std::make_shared<Outcome>();
  const auto pairs = pairs_;
  const CalibrationOptions o = options();
  QThread* thread = QThread::create([outcome, pairs, o] {
    try {
      outcome->rig = CalibrateStereo(pairs, o, &outcome->summary);
    } catch (const std::exception& e) {
      outcome->error = QString::fromUtf8(e.what());
    }
  });
  auto* progress = new QProgressDialog(tr("Calibrating %1 view pairs…").arg(pairs.size()), tr("Cancel"), 0, 0, this);
  progress->setWindowModality(Qt::WindowModal);
  progress->setMinimumDuration(300);
  auto cancelled = std::make_shared<bool>(false);
  connect(progress, &QProgressDialog::canceled, this, [this, cancelled] {
    // OpenCV cannot be interrupted; the result is discarded when it arrives.
    *cancelled = true;
    busy_ = false;
    calibrate_->setEnabled(true);
    report_->setPlainText(tr("Calibration cancelled."));
  });
  connect(thread, &QThread::finished, this, [this, thread, progress, outcome, cancelled] {
    thread->deleteLater();
    progress->deleteLater();
    if (*cancelled) return;
    busy_ = false;
    calibrate_->setEnabled(true);
    if (!outcome->rig) {
      report_->setPlainText(tr("Calibration failed: %1").arg(outcome->error));
      emit Calibrated(false);
      return;
    }
    rig_ = outcome->rig;
    const CalibrationSummary& s = outcome->summary;
    QString text = tr("RMS reprojection error %1 px, epipolar error %2 px, baseline %3 mm, %4 views used\n")
                       .arg(s.rms_px, 0, 'f', 3)
                       .arg(s.epipolar_error_px, 0, 'f', 3)
                       .arg(s.baseline_mm, 0, 'f', 1)
                       .arg(s.pairs_used);
    for (const CalibrationView& v : s.views) {
      text += tr("  %1: %2 %3\n")
                  .arg(QString::fromStdString(v.left_name))
                  .arg(v.used ? tr("%1 px").arg(v.error_px, 0, 'f', 3) : tr("not used"))
                  .arg(QString::fromStdString(v.note));
    }
    report_->setPlainText(text);
    save_->setEnabled(true);
    emit Calibrated(true);
  });
  thread->start();
}

}  // namespace facecap
