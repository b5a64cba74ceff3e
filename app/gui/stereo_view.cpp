#include "stereo_view.h"

#include <QMouseEvent>
#include <QPainter>
#include <QPainterPath>
#include <algorithm>
#include <cmath>
#include <vector>

namespace facecap {
namespace {

constexpr double kGap = 4.0;

QSizeF FullSize(const LiveFrame& f) { return QSizeF(f.left.width() * f.decimation, f.left.height() * f.decimation); }

}  // namespace

StereoView::StereoView(QWidget* parent) : QWidget(parent) {
  setMinimumSize(240, 360);
  setSizePolicy(QSizePolicy::Expanding, QSizePolicy::Expanding);
  setMouseTracking(false);
}

void StereoView::SetFrame(std::shared_ptr<const LiveFrame> frame) {
  frame_ = std::move(frame);
  if (frame_ && zoom_to_face_) {
    const TrackingResult& t = frame_->record.tracking_result;
    for (int v = 0; v < 2; ++v) {
      const auto& points = v == 0 ? t.left : t.right;
      QRectF box;
      for (size_t i = 0; i < points.size(); ++i) {
        if (i < t.lost.size() && t.lost[i]) continue;
        const QPointF p(points[i].x(), points[i].y());
        box = box.isNull() ? QRectF(p, QSizeF(1, 1)) : box.united(QRectF(p, QSizeF(1, 1)));
      }
      if (box.width() < 8) continue;  // nothing tracked: keep the last crop
      // Margin for the head outline around the markers, then the views' aspect.
      const QPointF c = box.center();
      double w = box.width() * 1.9, h = box.height() * 1.6;
      const QSizeF full = FullSize(*frame_);
      const double aspect = full.width() / full.height();
      if (w / h < aspect)
        w = h * aspect;
      else
        h = w / aspect;
      QRectF target(c.x() - w / 2, c.y() - h / 2, w, h);
      QRectF& r = face_rect_[v];
      // Smoothed so head motion does not shake the crop.
      if (r.isNull()) {
        r = target;
      } else {
        const double a = 0.15;
        r = QRectF(r.x() + a * (target.x() - r.x()), r.y() + a * (target.y() - r.y()),
                   r.width() + a * (target.width() - r.width()), r.height() + a * (target.height() - r.height()));
      }
    }
  }
  update();
}

QRectF StereoView::SourceRect(int view) const {
  if (!frame_ || frame_->left.isNull()) return {};
  const QSizeF full = FullSize(*frame_);
  if (zoom_to_face_ && !face_rect_[view].isNull()) return face_rect_[view];
  return QRectF(QPointF(0, 0), full);
}

QRectF StereoView::ViewRect(int view) const {
  const QRectF source = SourceRect(view);
  const double aspect = source.isEmpty() ? 4.0 / 3.0 : source.width() / source.height();
  const double h_each = (height() - kGap) / 2.0;
  double w = width(), h = w / aspect;
  if (h > h_each) {
    h = h_each;
    w = h * aspect;
  }
  const double x = (width() - w) / 2.0;
  return QRectF(x, view == 0 ? 0.0 : h_each + kGap, w, h);
}

QPointF StereoView::ImageToWidget(int view, const QPointF& image_px) const {
  const QRectF s = SourceRect(view), r = ViewRect(view);
  if (s.isEmpty()) return {};
  return QPointF(r.x() + (image_px.x() - s.x()) * r.width() / s.width(),
                 r.y() + (image_px.y() - s.y()) * r.height() / s.height());
}

QPointF StereoView::WidgetToImage(int view, const QPointF& widget_pos) const {
  const QRectF s = SourceRect(view), r = ViewRect(view);
  if (r.isEmpty()) return {};
  return QPointF(s.x() + (widget_pos.x() - r.x()) * s.width() / r.width(),
                 s.y() + (widget_pos.y() - r.y()) * s.height() / r.height());
}

int StereoView::ViewAt(const QPointF& widget_pos) const {
  for (int v = 0; v < 2; ++v) {
    if (ViewRect(v).contains(widget_pos)) return v;
  }
  return -1;
}

void StereoView::paintEvent(QPaintEvent*) {
  QPainter p(this);
  p.fillRect(rect(), QColor(32, 32, 36));
  if (!frame_ || frame_->left.isNull()) {
    p.setPen(QColor(200, 200, 200));
    p.drawText(rect(), Qt::AlignCenter | Qt::TextWordWrap,
               tr("No camera images.\nCapture ▸ Source… picks cameras, a session or the "
                  "synthetic performer."));
    return;
  }
  p.setRenderHint(QPainter::Antialiasing);
  PaintView(p, 0);
  PaintView(p, 1);
}

void StereoView::PaintView(QPainter& p, int view) {
  const LiveFrame& f = *frame_;
  const QImage& image = view == 0 ? f.left : f.right;
  const QRectF target = ViewRect(view);
  const QRectF source = SourceRect(view);
  const double d = f.decimation;
  const QRectF source_display(source.x() / d, source.y() / d, source.width() / d, source.height() / d);
  p.save();
  p.setClipRect(target);
  p.setRenderHint(QPainter::SmoothPixmapTransform);
  p.drawImage(target, image, source_display);
  const QImage& mask = view == 0 ? f.left_mask : f.right_mask;
  if (overlays_.mask && !mask.isNull()) p.drawImage(target, mask, source_display);

  const TrackingResult& t = f.record.tracking_result;
  const double scale = target.width() / source.width();  // widget px per image px
  if (overlays_.candidates) {
    p.setPen(QPen(QColor(255, 210, 0), 1.0));
    p.setBrush(Qt::NoBrush);
    for (const Blob& b : view == 0 ? t.left_candidates : t.right_candidates) {
      const QPointF c = ImageToWidget(view, QPointF(b.x, b.y));
      const double r = std::max(3.0, std::sqrt(b.area / M_PI) * scale + 2.0);
      p.drawEllipse(c, r, r);
    }
  }
  const auto& points = view == 0 ? t.left : t.right;
  if (overlays_.markers) {
    QFont font = p.font();
    // Half-point steps, so that the labels are laid out again only when the size really changes.
    font.setPointSizeF(std::round(2.0 * std::clamp(scale * 2.0, 6.5, 8.5)) / 2.0);
    p.setFont(font);
    std::vector<Label>& labels = labels_[view];  // per view: the two crops may differ in scale
    if (overlays_.labels &&
        (font.pointSizeF() != labels_point_size_[view] || static_cast<int>(labels.size()) != template_.size())) {
      labels.clear();
      for (const auto& m : template_.markers) {
        QString name = QString::fromStdString(m.name);
        name.replace('_', ' ');
        Label label{QStaticText(name), QSizeF()};
        label.text.setTextFormat(Qt::PlainText);
        label.text.setPerformanceHint(QStaticText::AggressiveCaching);
        label.text.prepare(QTransform(), font);
        label.size = label.text.size();
        labels.push_back(std::move(label));
      }
      labels_point_size_[view] = font.pointSizeF();
    }
    std::vector<QRectF> placed;  // labels drawn so far: later ones go where they do not overlap
    for (size_t i = 0; i < points.size(); ++i) {
      const QPointF c = ImageToWidget(view, QPointF(points[i].x(), points[i].y()));
      const bool lost = i < t.lost.size() && t.lost[i];
      const bool anchor = static_cast<int>(i) < template_.size() && template_.markers[i].anchor;
      const bool selected = static_cast<int>(i) == selected_;
      const double r = selected ? 7.0 : 5.0;
      if (lost) {
        p.setPen(QPen(QColor(150, 150, 150), 1.5));
        p.drawLine(c + QPointF(-r, -r), c + QPointF(r, r));
        p.drawLine(c + QPointF(-r, r), c + QPointF(r, -r));
      } else {
        const QColor colour = anchor ? QColor(0, 230, 255) : QColor(60, 255, 90);
        p.setPen(QPen(selected ? QColor(255, 60, 60) : colour, selected ? 2.5 : 1.5));
        p.setBrush(Qt::NoBrush);
        if (anchor) {
          p.drawRect(QRectF(c.x() - r, c.y() - r, 2 * r, 2 * r));
        } else {
          p.drawEllipse(c, r, r);
        }
      }
      if (overlays_.labels && static_cast<int>(i) < template_.size()) {
        const Label& label = labels[i];
        const QSizeF size = label.size;
        // Right, left, above, below the marker: the first place free of other labels.
        const QPointF candidates[] = {
            c + QPointF(r + 2, -size.height() / 2), c + QPointF(-r - 2 - size.width(), -size.height() / 2),
            c + QPointF(-size.width() / 2, -r - 1 - size.height()), c + QPointF(-size.width() / 2, r + 1)};
        QRectF box;
        double least = 1e18;
        for (const QPointF& at : candidates) {
          const QRectF trial(at, size);
          double overlap = 0.0;
          for (const QRectF& o : placed) {
            const QRectF both = o.intersected(trial);
            if (!both.isEmpty()) overlap += both.width() * both.height();
          }
          if (overlap < least) {
            least = overlap;
            box = trial;
          }
          if (overlap == 0.0) break;
        }
        placed.push_back(box);
        p.fillRect(box.adjusted(-1, 0, 1, 0), QColor(0, 0, 0, 110));
        p.setPen(lost ? QColor(180, 180, 180) : QColor(255, 255, 255));
        p.drawStaticText(box.topLeft(), label.text);
      }
    }
  }
  // The pupils the eye stage found (docs/method.md "Gaze from the images"): magenta crosses.
  if (overlays_.markers) {
    p.setPen(QPen(QColor(255, 70, 255), 1.5));
    for (const EyeMeasurement& eye : f.record.gaze.eyes) {
      const PupilObservation& pupil = eye.views[static_cast<size_t>(view)];
      if (!pupil.found) continue;
      const QPointF c = ImageToWidget(view, QPointF(pupil.pixel.x(), pupil.pixel.y()));
      p.drawLine(c + QPointF(-4, 0), c + QPointF(4, 0));
      p.drawLine(c + QPointF(0, -4), c + QPointF(0, 4));
    }
  }
  // Epipolar line of the selected marker, seen from the other view.
  if (overlays_.epipolar && selected_ >= 0 && selected_ < static_cast<int>(t.left.size()) &&
      selected_ < static_cast<int>(t.right.size())) {
    const Eigen::Matrix3d fm = f.rig.Fundamental();  // x_rightᵀ F x_left = 0, OpenCV pixels
    const Eigen::Vector2d other = view == 0 ? t.right[selected_] : t.left[selected_];
    const Eigen::Vector3d x(other.x() - 0.5, other.y() - 0.5, 1.0);
    const Eigen::Vector3d line = view == 0 ? Eigen::Vector3d(fm.transpose() * x) : Eigen::Vector3d(fm * x);
    const QSizeF full = FullSize(f);
    QPolygonF ends;
    if (std::abs(line.y()) > std::abs(line.x())) {
      for (double u : {0.0, full.width()}) ends << QPointF(u + 0.5, -(line.x() * u + line.z()) / line.y() + 0.5);
    } else {
      for (double v : {0.0, full.height()}) ends << QPointF(-(line.y() * v + line.z()) / line.x() + 0.5, v + 0.5);
    }
    p.setPen(QPen(QColor(255, 60, 60, 200), 1.2, Qt::DashLine));
    p.drawLine(ImageToWidget(view, ends[0]), ImageToWidget(view, ends[1]));
  }
  p.restore();
  // Caption.
  p.setPen(QColor(230, 230, 230));
  QFont font = p.font();
  font.setPointSizeF(9.0);
  p.setFont(font);
  const QString caption = view == 0 ? tr("left (upper) camera") : tr("right (lower) camera");
  p.fillRect(QRectF(target.x(), target.y(), target.width(), 18), QColor(0, 0, 0, 120));
  p.drawText(QRectF(target.x() + 6, target.y(), target.width() - 12, 18), Qt::AlignVCenter | Qt::AlignLeft,
             caption + (zoom_to_face_ ? tr(" · face") : QString()));
}

void StereoView::AddBrush(int view, const QPointF& widget_pos) {
  const QPointF c = WidgetToImage(view, widget_pos);
  for (int dy = -brush_radius_; dy <= brush_radius_; ++dy) {
    for (int dx = -brush_radius_; dx <= brush_radius_; ++dx) {
      if (dx * dx + dy * dy > brush_radius_ * brush_radius_) continue;
      const QPoint px(static_cast<int>(std::floor(c.x())) + dx, static_cast<int>(std::floor(c.y())) + dy);
      if (frame_) {
        const QSizeF full = FullSize(*frame_);
        if (px.x() < 0 || px.y() < 0 || px.x() >= full.width() || px.y() >= full.height()) continue;
      }
      if (!brush_pixels_.contains(px)) brush_pixels_.push_back(px);
    }
  }
}

void StereoView::mousePressEvent(QMouseEvent* event) {
  const int view = ViewAt(event->position());
  if (view < 0 || !frame_) return;
  if (brush_mode_) {
    brush_view_ = view;
    brush_positive_ = event->button() != Qt::RightButton;
    brush_pixels_.clear();
    AddBrush(view, event->position());
    return;
  }
  // Select the nearest marker within 10 widget pixels.
  const TrackingResult& t = frame_->record.tracking_result;
  const auto& points = view == 0 ? t.left : t.right;
  int best = -1;
  double best_d = 10.0;
  for (size_t i = 0; i < points.size(); ++i) {
    const QPointF c = ImageToWidget(view, QPointF(points[i].x(), points[i].y()));
    const double d = std::hypot(c.x() - event->position().x(), c.y() - event->position().y());
    if (d < best_d) {
      best_d = d;
      best = static_cast<int>(i);
    }
  }
  selected_ = best;
  update();
  if (best >= 0) emit markerClicked(best);
}

void StereoView::mouseMoveEvent(QMouseEvent* event) {
  if (brush_mode_ && brush_view_ >= 0) AddBrush(brush_view_, event->position());
}

void StereoView::mouseReleaseEvent(QMouseEvent*) {
  if (brush_mode_ && brush_view_ >= 0) {
    if (!brush_pixels_.isEmpty()) emit brushed(brush_view_, brush_pixels_, brush_positive_);
    brush_view_ = -1;
    brush_pixels_.clear();
  }
}

}  // namespace facecap
