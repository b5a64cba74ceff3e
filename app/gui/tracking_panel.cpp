#include "tracking_panel.h"

#include <QFileDialog>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QMouseEvent>
#include <QPainter>
#include <QVBoxLayout>
#include <QWheelEvent>
#include <algorithm>
#include <cmath>

#include "capture/yuv.h"
#include "synth/performer.h"
#include "tracking/marker_tracker.h"
#include "util/error.h"

namespace facecap {
namespace {

// One pixel of a camera image as YUV (YUYV/UYVY share chroma between pixel pairs).
YuvSample PixelYuv(const Image& image, int x, int y) {
  const std::uint8_t* row = image.row(y);
  const int pair = (x & ~1) * 2;
  switch (image.format) {
    case PixelFormat::kYuyv:
      return {row[2 * x], row[pair + 1], row[pair + 3]};
    case PixelFormat::kUyvy:
      return {row[2 * x + 1], row[pair], row[pair + 2]};
    case PixelFormat::kBgr:
      return BgrToYuv(row[3 * x], row[3 * x + 1], row[3 * x + 2]);
    case PixelFormat::kGrey:
      return {row[x], 128, 128};
  }
  return {0, 128, 128};
}

QImage ToQImage(const Image& image) {
  if (image.empty()) return {};
  QImage out(image.width, image.height, QImage::Format_RGB888);
  for (int y = 0; y < image.height; ++y) {
    uchar* dst = out.scanLine(y);
    for (int x = 0; x < image.width; ++x) {
      std::uint8_t b, g, r;
      if (image.format == PixelFormat::kBgr) {
        b = image.row(y)[3 * x];
        g = image.row(y)[3 * x + 1];
        r = image.row(y)[3 * x + 2];
      } else {
        YuvToBgr(PixelYuv(image, x, y), &b, &g, &r);
      }
      dst[3 * x] = r;
      dst[3 * x + 1] = g;
      dst[3 * x + 2] = b;
    }
  }
  return out;
}

// Accepted pixels as a translucent magenta layer.
QImage PredicateMask(const Image& image, const ColourPredicate& predicate) {
  if (image.empty()) return {};
  QImage mask(image.width, image.height, QImage::Format_ARGB32);
  mask.fill(Qt::transparent);
  for (int y = 0; y < image.height; ++y) {
    auto* dst = reinterpret_cast<QRgb*>(mask.scanLine(y));
    for (int x = 0; x < image.width; ++x) {
      const YuvSample s = PixelYuv(image, x, y);
      if (predicate.Test(s.y, s.u, s.v)) dst[x] = qRgba(255, 0, 220, 170);
    }
  }
  return mask;
}

QString Error(const std::exception& e) { return QString::fromUtf8(e.what()); }

}  // namespace

// ---------------------------------------------------------------------------------------------

BrushView::BrushView(QWidget* parent) : QWidget(parent) {
  setMinimumSize(300, 200);
  setCursor(Qt::CrossCursor);
  setToolTip(tr("Left-drag over marker stickers, right-drag over background to exclude it"));
}

void BrushView::SetImage(const QImage& image, const QImage& mask) {
  image_ = image;
  mask_ = mask;
  update();
}

void BrushView::SetLabels(const std::vector<std::pair<QPointF, QString>>& labels) {
  labels_ = labels;
  update();
}

void BrushView::SetVisibleRect(const QRectF& rect) {
  visible_ = rect;
  update();
}

QRectF BrushView::Visible() const {
  const QRectF all(0, 0, image_.width(), image_.height());
  return visible_.isNull() ? all : visible_.intersected(all);
}

QRectF BrushView::ImageRect() const {
  const QRectF v = Visible();
  if (image_.isNull() || v.isEmpty()) return QRectF(rect());
  const double s = std::min(width() / v.width(), height() / v.height());
  const double w = s * v.width(), h = s * v.height();
  return QRectF(0.5 * (width() - w), 0.5 * (height() - h), w, h);
}

QPoint BrushView::ToImage(const QPointF& widget) const {
  const QRectF r = ImageRect(), v = Visible();
  if (image_.isNull() || r.width() <= 0) return QPoint(-1, -1);
  return QPoint(static_cast<int>(std::floor(v.x() + (widget.x() - r.x()) * v.width() / r.width())),
                static_cast<int>(std::floor(v.y() + (widget.y() - r.y()) * v.height() / r.height())));
}

QPointF BrushView::ToWidget(const QPointF& image) const {
  const QRectF r = ImageRect(), v = Visible();
  if (image_.isNull()) return image;
  return QPointF(r.x() + (image.x() + 0.5 - v.x()) * r.width() / v.width(),
                 r.y() + (image.y() + 0.5 - v.y()) * r.height() / v.height());
}

void BrushView::wheelEvent(QWheelEvent* event) {
  if (image_.isNull()) return;
  const QRectF v = Visible();
  const double factor = std::pow(0.85, event->angleDelta().y() / 120.0);
  const QPoint c = ToImage(event->position());
  const double w = std::clamp(v.width() * factor, 40.0, static_cast<double>(image_.width()));
  const double h = w * v.height() / v.width();
  const double fx = (c.x() - v.x()) / v.width(), fy = (c.y() - v.y()) / v.height();
  SetVisibleRect(QRectF(c.x() - fx * w, c.y() - fy * h, w, h));
}

void BrushView::paintEvent(QPaintEvent*) {
  QPainter p(this);
  p.fillRect(rect(), QColor(40, 42, 46));
  if (image_.isNull()) {
    p.setPen(Qt::lightGray);
    p.drawText(rect(), Qt::AlignCenter, tr("No camera frame"));
    return;
  }
  const QRectF r = ImageRect();
  p.setRenderHint(QPainter::SmoothPixmapTransform);
  p.drawImage(r, image_, Visible());
  if (!mask_.isNull()) p.drawImage(r, mask_, Visible());
  QFont font = p.font();
  font.setPointSizeF(std::max(7.0, font.pointSizeF() - 1.0));
  p.setFont(font);
  for (const auto& [at, text] : labels_) {
    const QPointF w = ToWidget(at);
    const bool named = text.contains(' ');
    p.setPen(QPen(named ? QColor(255, 215, 30) : QColor(60, 255, 90), named ? 2.0 : 1.5));
    p.setBrush(Qt::NoBrush);
    p.drawEllipse(w, 5.0, 5.0);
    if (!text.isEmpty()) {
      // Dark halo under the text so it reads on skin and wall alike.
      const QPointF at = w + QPointF(6.0, -5.0);
      p.setPen(QColor(0, 0, 0, 200));
      for (const QPointF& d : {QPointF(1, 0), QPointF(-1, 0), QPointF(0, 1), QPointF(0, -1)}) p.drawText(at + d, text);
      p.setPen(named ? QColor(255, 230, 90) : QColor(230, 255, 230));
      p.drawText(at, text);
    }
  }
}

void BrushView::Stroke(const QPointF& at) {
  const QPoint c = ToImage(at);
  for (int dy = -brush_radius_; dy <= brush_radius_; ++dy) {
    for (int dx = -brush_radius_; dx <= brush_radius_; ++dx) {
      if (dx * dx + dy * dy > brush_radius_ * brush_radius_) continue;
      const QPoint q = c + QPoint(dx, dy);
      if (q.x() >= 0 && q.y() >= 0 && q.x() < image_.width() && q.y() < image_.height()) {
        stroke_.push_back(q);
      }
    }
  }
}

void BrushView::mousePressEvent(QMouseEvent* event) {
  if (image_.isNull()) return;
  brushing_ = true;
  positive_ = event->button() == Qt::LeftButton && !(event->modifiers() & Qt::ShiftModifier);
  stroke_.clear();
  Stroke(event->position());
}

void BrushView::mouseMoveEvent(QMouseEvent* event) {
  if (brushing_) Stroke(event->position());
}

void BrushView::mouseReleaseEvent(QMouseEvent* event) {
  if (!brushing_) return;
  brushing_ = false;
  Stroke(event->position());
  std::sort(stroke_.begin(), stroke_.end(),
            [](const QPoint& a, const QPoint& b) { return a.y() != b.y() ? a.y() < b.y() : a.x() < b.x(); });
  stroke_.erase(std::unique(stroke_.begin(), stroke_.end()), stroke_.end());
  if (!stroke_.isEmpty()) emit brushed(view_, stroke_, positive_);
  stroke_.clear();
}

// ---------------------------------------------------------------------------------------------

TrackingPanel::TrackingPanel(QWidget* parent)
    : QDockWidget(tr("Tracking set-up"), parent),
      predicate_(ColourPredicate::DefaultBlue()),
      rig_(StereoRig::PaperDefault()) {
  setObjectName("tracking_panel");
  setFeatures(QDockWidget::DockWidgetMovable | QDockWidget::DockWidgetFloatable);
  countdown_timer_.setInterval(100);
  connect(&countdown_timer_, &QTimer::timeout, this, [this] {
    countdown_left_s_ -= 0.1;
    if (countdown_left_s_ > 1e-6) {
      neutral_status_->setText(tr("Hold a still, neutral face… %1").arg(std::ceil(countdown_left_s_ - 1e-6)));
      return;
    }
    countdown_timer_.stop();
    capture_timer_.start();
  });
  capture_timer_.setInterval(0);
  connect(&capture_timer_, &QTimer::timeout, this, &TrackingPanel::CaptureStep);
  BuildUi();
}

TrackingPanel::~TrackingPanel() = default;

void TrackingPanel::BuildUi() {
  auto* body = new QWidget;
  auto* layout = new QVBoxLayout(body);
  layout->addWidget(BuildPredicateGroup(), 5);
  layout->addWidget(BuildTemplateGroup(), 3);
  layout->addWidget(BuildNeutralGroup());

  message_ = new QLabel;
  message_->setObjectName("tracking_message");
  message_->setWordWrap(true);
  for (QLabel* l : {message_, neutral_status_, predicate_status_}) {
    l->setSizePolicy(QSizePolicy::Ignored, QSizePolicy::Preferred);
  }
  layout->addWidget(message_);
  setWidget(body);
  setMinimumWidth(380);
  RefreshPredicateStatus();
}

QGroupBox* TrackingPanel::BuildPredicateGroup() {
  auto* predicate_box = new QGroupBox(tr("Marker colour"));
  auto* pl = new QVBoxLayout(predicate_box);
  auto* view_row = new QHBoxLayout;
  view_combo_ = new QComboBox;
  view_combo_->addItems({tr("Left (upper) camera"), tr("Right (lower) camera")});
  connect(view_combo_, &QComboBox::currentIndexChanged, this, [this](int v) {
    brush_->SetView(v);
    brush_->SetVisibleRect(crops_[v]);
    RefreshPreview();
  });
  auto* radius = new QSpinBox;
  radius->setRange(1, 12);
  radius->setValue(3);
  radius->setPrefix(tr("brush "));
  radius->setSuffix(tr(" px"));
  connect(radius, &QSpinBox::valueChanged, this, [this](int r) { brush_->SetBrushRadius(r); });
  view_row->addWidget(view_combo_, 1);
  view_row->addWidget(radius);
  pl->addLayout(view_row);
  brush_ = new BrushView;
  brush_->setObjectName("brush_view");
  connect(brush_, &BrushView::brushed, this, &TrackingPanel::AddBrushSamples);
  pl->addWidget(brush_, 1);
  auto* help =
      new QLabel(tr("Left-drag: sticker colour · right-drag: exclude · wheel: zoom. "
                    "Accepted pixels are magenta."));
  help->setWordWrap(true);
  pl->addWidget(help);
  predicate_status_ = new QLabel;
  predicate_status_->setObjectName("predicate_status");
  predicate_status_->setWordWrap(true);
  pl->addWidget(predicate_status_);
  auto* prow = new QHBoxLayout;
  auto* reset = new QPushButton(tr("Default blue"));
  reset->setToolTip(tr("Forget the samples and use the built-in blue-sticker predicate"));
  connect(reset, &QPushButton::clicked, this, [this] {
    positive_.clear();
    negative_.clear();
    predicate_ = ColourPredicate::DefaultBlue();
    RefreshPredicateStatus();
    RefreshPreview();
    emit PredicateChanged(predicate_);
  });
  auto* psave = new QPushButton(tr("Save…"));
  connect(psave, &QPushButton::clicked, this, [this] {
    const QString p =
        QFileDialog::getSaveFileName(this, tr("Save colour predicate"), "predicate.json", tr("Predicate (*.json)"));
    if (!p.isEmpty()) SavePredicate(p);
  });
  auto* pload = new QPushButton(tr("Load…"));
  connect(pload, &QPushButton::clicked, this, [this] {
    const QString p =
        QFileDialog::getOpenFileName(this, tr("Load colour predicate"), QString(), tr("Predicate (*.json)"));
    if (!p.isEmpty()) LoadPredicate(p);
  });
  prow->addWidget(reset);
  prow->addStretch(1);
  prow->addWidget(psave);
  prow->addWidget(pload);
  pl->addLayout(prow);
  return predicate_box;
}

QGroupBox* TrackingPanel::BuildTemplateGroup() {
  auto* template_box = new QGroupBox(tr("Marker template"));
  auto* tl = new QVBoxLayout(template_box);
  auto* trow = new QHBoxLayout;
  auto* init = new QPushButton(tr("Initialise from face"));
  init->setToolTip(tr("One marker per marker vertex of the face, anchors as the face marks them"));
  connect(init, &QPushButton::clicked, this, &TrackingPanel::InitialiseTemplate);
  auto* find = new QPushButton(tr("Find in frame"));
  find->setToolTip(tr("Detect and label the template's markers in the current frame"));
  connect(find, &QPushButton::clicked, this, [this] { FindMarkers(); });
  bind_button_ = new QPushButton(tr("Bind: click the face"));
  bind_button_->setCheckable(true);
  bind_button_->setObjectName("bind_button");
  bind_button_->setToolTip(
      tr("Then click a vertex on the face in the 3-D view to bind the selected "
         "marker to it"));
  trow->addWidget(init);
  trow->addWidget(find);
  trow->addWidget(bind_button_);
  tl->addLayout(trow);
  table_ = new QTableWidget(0, 3);
  table_->setObjectName("marker_table");
  table_->setHorizontalHeaderLabels({tr("Marker"), tr("Anchor"), tr("Vertex")});
  table_->horizontalHeader()->setSectionResizeMode(0, QHeaderView::Stretch);
  table_->horizontalHeader()->setSectionResizeMode(1, QHeaderView::ResizeToContents);
  table_->horizontalHeader()->setSectionResizeMode(2, QHeaderView::ResizeToContents);
  table_->verticalHeader()->setVisible(true);  // row numbers label the preview's rings
  table_->verticalHeader()->setDefaultSectionSize(22);
  table_->setSelectionBehavior(QAbstractItemView::SelectRows);
  table_->setSelectionMode(QAbstractItemView::SingleSelection);
  connect(table_, &QTableWidget::itemChanged, this, [this](QTableWidgetItem* item) {
    if (refreshing_) return;
    const int row = item->row();
    if (item->column() == 0) RenameMarker(row, item->text());
    if (item->column() == 1) SetAnchor(row, item->checkState() == Qt::Checked);
  });
  connect(table_, &QTableWidget::currentCellChanged, this, [this](int row, int, int, int) {
    if (viewport_) viewport_->SetHighlightedMarker(row);
    RefreshPreview();
  });
  table_->setMinimumHeight(150);
  tl->addWidget(table_, 1);
  auto* tsave_row = new QHBoxLayout;
  auto* tsave = new QPushButton(tr("Save template…"));
  connect(tsave, &QPushButton::clicked, this, [this] {
    const QString p =
        QFileDialog::getSaveFileName(this, tr("Save marker template"), "template.json", tr("Template (*.json)"));
    if (!p.isEmpty()) SaveTemplate(p);
  });
  auto* tload = new QPushButton(tr("Load template…"));
  connect(tload, &QPushButton::clicked, this, [this] {
    const QString p =
        QFileDialog::getOpenFileName(this, tr("Load marker template"), QString(), tr("Template (*.json)"));
    if (!p.isEmpty()) LoadTemplate(p);
  });
  tsave_row->addStretch(1);
  tsave_row->addWidget(tsave);
  tsave_row->addWidget(tload);
  tl->addLayout(tsave_row);
  return template_box;
}

QGroupBox* TrackingPanel::BuildNeutralGroup() {
  auto* neutral_box = new QGroupBox(tr("Neutral reference"));
  auto* nl = new QVBoxLayout(neutral_box);
  auto* nrow = new QHBoxLayout;
  countdown_ = new QDoubleSpinBox;
  countdown_->setRange(0.0, 10.0);
  countdown_->setValue(3.0);
  countdown_->setDecimals(0);
  countdown_->setPrefix(tr("countdown "));
  countdown_->setSuffix(tr(" s"));
  capture_button_ = new QPushButton(tr("Capture neutral"));
  capture_button_->setToolTip(
      tr("After the countdown, hold a neutral face still; captures with "
         "too much marker motion are rejected and restarted"));
  connect(capture_button_, &QPushButton::clicked, this, [this] { StartNeutralCapture(countdown_->value()); });
  nrow->addWidget(countdown_);
  nrow->addWidget(capture_button_, 1);
  nl->addLayout(nrow);
  neutral_status_ = new QLabel(tr("No neutral reference yet"));
  neutral_status_->setObjectName("neutral_status");
  neutral_status_->setWordWrap(true);
  nl->addWidget(neutral_status_);
  auto* rrow = new QHBoxLayout;
  auto* rsave = new QPushButton(tr("Save RBF…"));
  connect(rsave, &QPushButton::clicked, this, [this] {
    const QString p =
        QFileDialog::getSaveFileName(this, tr("Save RBF coefficients"), "rbf.json", tr("RBF coefficients (*.json)"));
    if (!p.isEmpty()) SaveRbfFile(p);
  });
  auto* rload = new QPushButton(tr("Load RBF…"));
  connect(rload, &QPushButton::clicked, this, [this] {
    const QString p =
        QFileDialog::getOpenFileName(this, tr("Load RBF coefficients"), QString(), tr("RBF coefficients (*.json)"));
    if (!p.isEmpty()) LoadRbfFile(p);
  });
  rrow->addStretch(1);
  rrow->addWidget(rsave);
  rrow->addWidget(rload);
  nl->addLayout(rrow);
  return neutral_box;
}

void TrackingPanel::SetFace(LoadedFace* face, FaceViewport* viewport) {
  capture_timer_.stop();
  countdown_timer_.stop();
  capture_.reset();
  if (viewport_ != viewport) {
    if (viewport_) disconnect(viewport_, nullptr, this, nullptr);
    viewport_ = viewport;
    if (viewport_) {
      connect(viewport_, &FaceViewport::VertexClicked, this, [this](int vertex, const Eigen::Vector3d&) {
        if (!bind_button_->isChecked()) return;
        const int row = table_->currentRow();
        if (row < 0) {
          ShowMessage(tr("Select the marker to bind in the table first."), true);
          return;
        }
        BindMarker(row, vertex);
      });
    }
  }
  face_ = face;
  performer_.reset();
  next_frame_ = nullptr;
  frame_ = StereoFrame{};
  crops_ = {};
  last_found_ = TrackingResult{};
  InitialiseTemplate();
  brush_->SetVisibleRect(QRectF());
  if (face_ && !face_->face.rig.markers.empty()) {
    // No camera yet: show the synthetic performer wearing this face's markers.
    try {
      SynthOptions o;
      o.noise_sigma = 1.5;
      performer_ = std::make_unique<SyntheticPerformer>(&face_->face, PerformanceByName(*face_, "neutral"), o);
      rig_ = CalibrationOf(performer_->rig());
      synthetic_index_ = 0;
      next_frame_ = [this](StereoFrame* out) { return SyntheticFrame(synthetic_index_++, out); };
      SynthFrame f;
      performer_->Render(0, &f);
      frame_ = std::move(f.stereo);
      // Show the face, not the whole room: the markers' box, padded.
      for (int v = 0; v < 2; ++v) {
        QRectF box;
        for (const MarkerTruth& m : f.truth.markers) {
          const QPointF uv(m.views[v].uv.x(), m.views[v].uv.y());
          box = box.isNull() ? QRectF(uv, QSizeF(1, 1)) : box.united(QRectF(uv, QSizeF(1, 1)));
        }
        const double side = 1.4 * std::max(box.width(), box.height());
        crops_[v] = box.isNull()
                        ? QRectF()
                        : QRectF(box.center().x() - 0.65 * side, box.center().y() - 0.5 * side, 1.3 * side, side);
      }
    } catch (const std::exception& e) {
      ShowMessage(tr("No synthetic preview: %1").arg(Error(e)), true);
    }
  }
  brush_->SetVisibleRect(crops_[view_combo_->currentIndex()]);
  RefreshPreview();
}

bool TrackingPanel::SyntheticFrame(std::int64_t index, StereoFrame* out) {
  if (!performer_) return false;
  SynthFrame f;
  performer_->Render(index, &f);
  *out = std::move(f.stereo);
  return true;
}

void TrackingPanel::SetFrame(const StereoFrame& frame) {
  frame_ = frame;
  if (performer_) {
    performer_.reset();
    next_frame_ = nullptr;
    crops_ = {};
    brush_->SetVisibleRect(QRectF());
  }
  RefreshPreview();
}

void TrackingPanel::AddBrushSamples(int view, const QVector<QPoint>& pixels, bool positive) {
  if (view < 0 || view > 1) return;
  const Image& image = ViewImage(view);
  if (image.empty()) {
    ShowMessage(tr("No camera frame to brush on."), true);
    return;
  }
  int added = 0;
  for (const QPoint& p : pixels) {
    if (p.x() < 0 || p.y() < 0 || p.x() >= image.width || p.y() >= image.height) continue;
    (positive ? positive_ : negative_).push_back(PixelYuv(image, p.x(), p.y()));
    ++added;
  }
  if (positive_.empty()) {
    ShowMessage(tr("Brush over a marker sticker first (left drag); background samples alone "
                   "cannot make a predicate."),
                false);
    RefreshPredicateStatus();
    return;
  }
  try {
    ColourPredicate trained = predicate_;
    trained.Train(positive_, negative_);
    predicate_ = trained;
  } catch (const std::exception& e) {
    ShowMessage(tr("Training failed: %1").arg(Error(e)), true);
    return;
  }
  ShowMessage(tr("Added %1 %2 samples.").arg(added).arg(positive ? tr("marker") : tr("background")), false);
  RefreshPredicateStatus();
  RefreshPreview();
  emit PredicateChanged(predicate_);
}

void TrackingPanel::RefreshPredicateStatus() {
  // How well the predicate separates what was brushed: the share of marker samples it accepts
  // and of background samples it rejects.
  auto share = [this](const std::vector<YuvSample>& s, bool want) {
    if (s.empty()) return QString("–");
    int ok = 0;
    for (const YuvSample& y : s) ok += predicate_.Test(y.y, y.u, y.v) == want;
    return QString::number(100.0 * ok / static_cast<double>(s.size()), 'f', 1) + "%";
  };
  if (positive_.empty() && negative_.empty()) {
    predicate_status_->setText(tr("Untrained predicate (%1 colour cells). Brush to train it on these "
                                  "stickers and this light.")
                                   .arg(predicate_.AcceptedCells()));
    return;
  }
  predicate_status_->setText(tr("%1 marker / %2 background samples; %3 colour cells; accepts %4 of "
                                "marker, rejects %5 of background samples")
                                 .arg(positive_.size())
                                 .arg(negative_.size())
                                 .arg(predicate_.AcceptedCells())
                                 .arg(share(positive_, true), share(negative_, false)));
}

void TrackingPanel::RefreshPreview() {
  const int view = view_combo_->currentIndex();
  const Image& image = ViewImage(view);
  brush_->SetView(view);
  brush_->SetImage(ToQImage(image), PredicateMask(image, predicate_));
  // Found markers are ringed with their row number; the selected row's also with its name.
  std::vector<std::pair<QPointF, QString>> labels;
  const auto& points = view == 0 ? last_found_.left : last_found_.right;
  const int selected = table_->currentRow();
  for (size_t i = 0; i < points.size() && i < last_found_.lost.size(); ++i) {
    if (last_found_.lost[i] || i >= template_.markers.size()) continue;
    QString text = QString::number(i + 1);
    if (static_cast<int>(i) == selected) text += " " + QString::fromStdString(template_.markers[i].name);
    labels.emplace_back(QPointF(points[i].x(), points[i].y()), text);
  }
  brush_->SetLabels(labels);
}

void TrackingPanel::InitialiseTemplate() {
  template_ = MarkerTemplate{};
  rbf_ = RbfFile{};
  last_found_ = TrackingResult{};
  if (viewport_) viewport_->SetMarkerGoals(Eigen::Matrix3Xd());
  if (face_) {
    try {
      template_ = TemplateForFace(face_->face);
      ShowMessage(tr("Template of %1 markers (%2 anchors) from face %3.")
                      .arg(template_.size())
                      .arg(template_.AnchorIndices().size())
                      .arg(QString::fromStdString(face_->face.name)),
                  false);
    } catch (const std::exception& e) {
      ShowMessage(tr("This face's markers cannot make a template: %1").arg(Error(e)), true);
    }
  }
  neutral_status_->setText(tr("No neutral reference yet"));
  RefreshTable();
  RefreshPreview();
}

void TrackingPanel::RefreshTable() {
  refreshing_ = true;
  const int current = table_->currentRow();
  table_->setRowCount(template_.size());
  // Items are updated in place, never replaced: this runs from the table's own itemChanged.
  for (int i = 0; i < template_.size(); ++i) {
    const TemplateMarker& m = template_.markers[i];
    if (!table_->item(i, 0)) {
      table_->setItem(i, 0, new QTableWidgetItem);
      auto* anchor = new QTableWidgetItem;
      anchor->setFlags(Qt::ItemIsUserCheckable | Qt::ItemIsEnabled | Qt::ItemIsSelectable);
      table_->setItem(i, 1, anchor);
      auto* vertex = new QTableWidgetItem;
      vertex->setFlags(Qt::ItemIsEnabled | Qt::ItemIsSelectable);
      vertex->setTextAlignment(Qt::AlignRight | Qt::AlignVCenter);
      table_->setItem(i, 2, vertex);
    }
    table_->item(i, 0)->setText(QString::fromStdString(m.name));
    table_->item(i, 1)->setCheckState(m.anchor ? Qt::Checked : Qt::Unchecked);
    table_->item(i, 2)->setText(QString::number(m.vertex));
  }
  if (current >= 0 && current < template_.size()) table_->setCurrentCell(current, 0);
  refreshing_ = false;
}

void TrackingPanel::TemplateChanged(const QString& what) {
  const bool had = template_.neutral.valid || !rbf_.map.empty();
  template_.neutral = NeutralReference{};
  rbf_ = RbfFile{};
  if (viewport_) viewport_->SetMarkerGoals(Eigen::Matrix3Xd());
  RefreshTable();
  if (viewport_) viewport_->RigChanged();
  emit MarkersEdited();
  ShowMessage(
      had ? tr("%1; capture the neutral again (the old one was made for the old template).").arg(what) : what + ".",
      false);
  if (had) neutral_status_->setText(tr("No neutral reference yet"));
}

bool TrackingPanel::RenameMarker(int marker, const QString& name) {
  if (!face_ || marker < 0 || marker >= template_.size()) return false;
  MarkerTemplate edited = template_;
  const std::string old = edited.markers[marker].name;
  edited.markers[marker].name = name.trimmed().toStdString();
  try {
    if (edited.markers[marker].name.empty()) throw InputError("a marker needs a name");
    edited.Validate();
  } catch (const std::exception& e) {
    ShowMessage(tr("Cannot rename '%1': %2").arg(QString::fromStdString(old), Error(e)), true);
    RefreshTable();
    return false;
  }
  template_.markers[marker].name = edited.markers[marker].name;
  face_->face.rig.markers[marker].name = edited.markers[marker].name;
  TemplateChanged(tr("Renamed '%1' to '%2'").arg(QString::fromStdString(old), name.trimmed()));
  return true;
}

bool TrackingPanel::SetAnchor(int marker, bool anchor) {
  if (!face_ || marker < 0 || marker >= template_.size()) return false;
  MarkerTemplate edited = template_;
  edited.markers[marker].anchor = anchor;
  try {
    edited.Validate();
  } catch (const std::exception& e) {
    ShowMessage(tr("Cannot change the anchors: %1").arg(Error(e)), true);
    RefreshTable();
    return false;
  }
  template_.markers[marker].anchor = anchor;
  face_->face.rig.markers[marker].role = anchor ? MarkerRole::kAnchor : MarkerRole::kExpression;
  TemplateChanged(tr("'%1' is %2")
                      .arg(QString::fromStdString(template_.markers[marker].name),
                           anchor ? tr("an anchor") : tr("an expression marker")));
  return true;
}

bool TrackingPanel::BindMarker(int marker, int vertex) {
  if (!face_ || marker < 0 || marker >= template_.size()) return false;
  if (vertex < 0 || vertex >= face_->face.VertexCount()) {
    ShowMessage(tr("Vertex %1 is not on the face (it has %2 vertices).").arg(vertex).arg(face_->face.VertexCount()),
                true);
    return false;
  }
  TemplateMarker& m = template_.markers[marker];
  m.vertex = vertex;
  const Eigen::Vector3d p = face_->face.neutral.col(vertex) * face_->face.mm_per_unit;
  m.layout = Eigen::Vector3d(p.x(), -p.y(), -p.z());  // as TemplateForFace lays it out
  face_->face.rig.markers[marker].vertex = vertex;
  TemplateChanged(tr("Bound '%1' to vertex %2").arg(QString::fromStdString(m.name)).arg(vertex));
  return true;
}

int TrackingPanel::FindMarkers() {
  if (template_.size() == 0 || frame_.left.image.empty()) {
    ShowMessage(tr("Need a template and a camera frame to find markers in."), true);
    return 0;
  }
  try {
    MarkerTracker tracker(rig_, predicate_, template_);
    last_found_ = tracker.Track(frame_);
  } catch (const std::exception& e) {
    ShowMessage(tr("Cannot track: %1").arg(Error(e)), true);
    return 0;
  }
  RefreshPreview();
  const int found = last_found_.initialised ? last_found_.found : 0;
  ShowMessage(last_found_.initialised ? tr("Found and labelled %1 of %2 markers.").arg(found).arg(template_.size())
                                      : tr("Template not found: %1").arg(QString::fromStdString(last_found_.status)),
              !last_found_.initialised);
  return found;
}

void TrackingPanel::StartNeutralCapture(double countdown_s, int max_frames) {
  if (!face_ || template_.size() == 0 || !next_frame_) {
    ShowMessage(tr("Need a face, a template and a frame source to capture the neutral."), true);
    return;
  }
  try {
    PipelineOptions options;
    capture_ = std::make_unique<Pipeline>(face_, rig_, predicate_, template_, options);
  } catch (const std::exception& e) {
    ShowMessage(tr("Cannot start the capture: %1").arg(Error(e)), true);
    return;
  }
  capture_frames_ = 0;
  capture_max_frames_ = max_frames;
  capture_button_->setEnabled(false);
  countdown_left_s_ = countdown_s;
  if (countdown_s > 0.0) {
    neutral_status_->setText(tr("Hold a still, neutral face… %1").arg(std::ceil(countdown_s)));
    countdown_timer_.start();
  } else {
    capture_timer_.start();
  }
}

void TrackingPanel::CaptureStep() {
  StereoFrame frame;
  if (!capture_ || !next_frame_ || !next_frame_(&frame)) {
    capture_timer_.stop();
    capture_button_->setEnabled(true);
    neutral_status_->setText(tr("Capture stopped: no more frames."));
    emit NeutralFinished(false);
    return;
  }
  const FrameRecord r = capture_->Process(frame);
  ++capture_frames_;
  frame_ = frame;
  last_found_ = r.tracking_result;
  if (capture_frames_ % 5 == 0) RefreshPreview();
  if (r.neutral_ready) {
    capture_timer_.stop();
    capture_button_->setEnabled(true);
    template_.neutral = capture_->neutral();
    rbf_.map = capture_->marker_map();
    rbf_.face = face_->face.name;
    rbf_.marker_names.clear();
    for (const TemplateMarker& m : template_.markers) rbf_.marker_names.push_back(m.name);
    const double spread = template_.neutral.spread_mm.size() ? template_.neutral.spread_mm.maxCoeff() : 0.0;
    neutral_status_->setText(tr("Neutral captured from %1 frames; largest marker spread %2 mm; "
                                "RBF of %3 centres ready.")
                                 .arg(template_.neutral.frames)
                                 .arg(spread, 0, 'f', 2)
                                 .arg(rbf_.map.centre_count()));
    capture_.reset();
    RefreshPreview();
    // The RBF's goals for the neutral markers, drawn on the face: they sit on the bound vertices.
    if (viewport_) viewport_->SetMarkerGoals(rbf_.map.Evaluate(template_.neutral.in_head));
    emit NeutralFinished(true);
    return;
  }
  neutral_status_->setText(QString::fromStdString(r.status.empty() ? "capturing…" : r.status));
  if (capture_frames_ >= capture_max_frames_) {
    capture_timer_.stop();
    capture_button_->setEnabled(true);
    neutral_status_->setText(tr("No neutral after %1 frames (last: %2). Check the markers are found "
                                "and hold still.")
                                 .arg(capture_frames_)
                                 .arg(QString::fromStdString(r.status)));
    capture_.reset();
    emit NeutralFinished(false);
  }
}

void TrackingPanel::FitRbfFromNeutral() {
  // The pipeline's map: neutral markers (head frame, mm) → their vertices (model units).
  rbf_ = RbfFile{};
  if (!face_ || !template_.neutral.valid) return;
  Eigen::Matrix3Xd values(3, template_.size());
  for (int j = 0; j < template_.size(); ++j) values.col(j) = face_->face.neutral.col(template_.markers[j].vertex);
  rbf_.map = RbfMap::Fit(template_.neutral.in_head, values, PipelineOptions().rbf);
  rbf_.face = face_->face.name;
  for (const TemplateMarker& m : template_.markers) rbf_.marker_names.push_back(m.name);
}

bool TrackingPanel::SavePredicate(const QString& path) {
  try {
    predicate_.Save(path.toStdString());
  } catch (const std::exception& e) {
    ShowMessage(tr("Cannot save the predicate: %1").arg(Error(e)), true);
    return false;
  }
  ShowMessage(tr("Saved the colour predicate to %1.").arg(path), false);
  return true;
}

bool TrackingPanel::LoadPredicate(const QString& path) {
  try {
    predicate_ = ColourPredicate::Load(path.toStdString());
  } catch (const std::exception& e) {
    ShowMessage(tr("Cannot load the predicate (the current one stays): %1").arg(Error(e)), true);
    return false;
  }
  positive_.clear();
  negative_.clear();
  RefreshPredicateStatus();
  RefreshPreview();
  emit PredicateChanged(predicate_);
  ShowMessage(tr("Loaded the colour predicate from %1.").arg(path), false);
  return true;
}

bool TrackingPanel::SaveTemplate(const QString& path) {
  try {
    template_.Save(path.toStdString());
  } catch (const std::exception& e) {
    ShowMessage(tr("Cannot save the template: %1").arg(Error(e)), true);
    return false;
  }
  ShowMessage(tr("Saved the template (%1 markers%2) to %3.")
                  .arg(template_.size())
                  .arg(template_.neutral.valid ? tr(", with its neutral") : QString())
                  .arg(path),
              false);
  return true;
}

bool TrackingPanel::LoadTemplate(const QString& path) {
  if (!face_) return false;
  MarkerTemplate loaded;
  try {
    loaded = MarkerTemplate::Load(path.toStdString());
    const FaceModel& f = face_->face;
    if (loaded.size() != static_cast<int>(f.rig.markers.size())) {
      throw InputError(path.toStdString() + ": the template has " + std::to_string(loaded.size()) +
                       " markers but face '" + f.name + "' has " + std::to_string(f.rig.markers.size()) +
                       "; load a template made for this face");
    }
    if (!loaded.face.empty() && loaded.face != f.name) {
      throw InputError(path.toStdString() + ": the template was made for face '" + loaded.face + "', not '" + f.name +
                       "'");
    }
    for (const TemplateMarker& m : loaded.markers) {
      if (m.vertex < 0 || m.vertex >= f.VertexCount()) {
        throw InputError(path.toStdString() + ": marker '" + m.name + "' is bound to vertex " +
                         std::to_string(m.vertex) + ", outside the face's " + std::to_string(f.VertexCount()) +
                         " vertices");
      }
    }
  } catch (const std::exception& e) {
    ShowMessage(tr("Cannot load the template (the current one stays): %1").arg(Error(e)), true);
    return false;
  }
  template_ = std::move(loaded);
  for (int j = 0; j < template_.size(); ++j) {
    MarkerSpec& spec = face_->face.rig.markers[j];
    spec.name = template_.markers[j].name;
    spec.vertex = template_.markers[j].vertex;
    spec.role = template_.markers[j].anchor ? MarkerRole::kAnchor : MarkerRole::kExpression;
  }
  QString rbf_error;
  try {
    FitRbfFromNeutral();
  } catch (const std::exception& e) {
    template_.neutral = NeutralReference{};
    rbf_error = Error(e);
  }
  last_found_ = TrackingResult{};
  RefreshTable();
  RefreshPreview();
  if (viewport_) {
    viewport_->SetMarkerGoals(rbf_.map.empty() ? Eigen::Matrix3Xd()
                                               : Eigen::Matrix3Xd(rbf_.map.Evaluate(template_.neutral.in_head)));
    viewport_->RigChanged();
  }
  emit MarkersEdited();
  neutral_status_->setText(template_.neutral.valid
                               ? tr("Neutral reference from the template (%1 frames).").arg(template_.neutral.frames)
                               : tr("No neutral reference yet"));
  if (rbf_error.isEmpty()) {
    ShowMessage(tr("Loaded the template (%1 markers) from %2.").arg(template_.size()).arg(path), false);
  } else {
    ShowMessage(
        tr("Loaded the template from %1, but its neutral cannot make an RBF map (dropped): %2").arg(path, rbf_error),
        true);
  }
  return true;
}

bool TrackingPanel::SaveRbfFile(const QString& path) {
  if (rbf_.map.empty()) {
    ShowMessage(tr("No RBF map yet: capture the neutral reference first."), true);
    return false;
  }
  try {
    SaveRbf(rbf_, path.toStdString());
  } catch (const std::exception& e) {
    ShowMessage(tr("Cannot save the RBF coefficients: %1").arg(Error(e)), true);
    return false;
  }
  ShowMessage(tr("Saved the RBF coefficients (%1 centres) to %2.").arg(rbf_.map.centre_count()).arg(path), false);
  return true;
}

bool TrackingPanel::LoadRbfFile(const QString& path) {
  RbfFile loaded;
  try {
    loaded = LoadRbf(path.toStdString());
    if (face_ && !loaded.face.empty() && loaded.face != face_->face.name) {
      throw InputError(path.toStdString() + ": the map was made for face '" + loaded.face + "', not '" +
                       face_->face.name + "'");
    }
    if (loaded.map.centre_count() != template_.size() || loaded.map.dimensions() != 3) {
      throw InputError(path.toStdString() + ": the map has " + std::to_string(loaded.map.centre_count()) +
                       " centres of dimension " + std::to_string(loaded.map.dimensions()) + ", the template " +
                       std::to_string(template_.size()) + " markers in 3-D");
    }
  } catch (const std::exception& e) {
    ShowMessage(tr("Cannot load the RBF coefficients (the current ones stay): %1").arg(Error(e)), true);
    return false;
  }
  rbf_ = std::move(loaded);
  ShowMessage(tr("Loaded the RBF coefficients (%1 centres) from %2.").arg(rbf_.map.centre_count()).arg(path), false);
  return true;
}

void TrackingPanel::ShowMessage(const QString& text, bool error) {
  message_->setStyleSheet(error ? "color: #e05040" : QString());
  message_->setText(text);
}

}  // namespace facecap
