// The two camera images, live, stacked as the paper's vertical rig (left camera on top), with
// overlays that can be toggled: the colour predicate's mask, candidate blobs, template markers
// with labels (anchors as squares, lost markers as grey crosses at their predicted place), the
// pupils the eye stage found (magenta crosses), and the epipolar lines of the selected marker
// in both views. "Zoom to face" crops both views to the tracked markers. A brush mode lets another panel collect image
// pixels for training the predicate: left drag brushes positive samples, right drag negative ones. The epipolar lines
// use the calibration each frame was processed with (LiveFrame::rig).
#pragma once

#include <QImage>
#include <QStaticText>
#include <QVector>
#include <QWidget>
#include <memory>

#include "pipeline_worker.h"
#include "tracking/marker_template.h"
#include "tracking/stereo_rig.h"

namespace facecap {

class StereoView : public QWidget {
  Q_OBJECT

 public:
  struct Overlays {
    bool mask = false;
    bool candidates = true;
    bool markers = true;
    bool labels = true;
    bool epipolar = true;
  };

  explicit StereoView(QWidget* parent = nullptr);

  void SetFrame(std::shared_ptr<const LiveFrame> frame);
  void SetTemplate(const MarkerTemplate& marker_template) {
    template_ = marker_template;
    for (auto& l : labels_) l.clear();
    update();
  }
  void SetOverlays(const Overlays& overlays) {
    overlays_ = overlays;
    update();
  }
  const Overlays& overlays() const { return overlays_; }
  void SetZoomToFace(bool on) {
    zoom_to_face_ = on;
    update();
  }
  void SetSelectedMarker(int marker) {
    selected_ = marker;
    update();
  }
  int selected_marker() const { return selected_; }
  void SetBrushMode(bool on) {
    brush_mode_ = on;
    setCursor(on ? Qt::CrossCursor : Qt::ArrowCursor);
  }
  bool brush_mode() const { return brush_mode_; }
  void SetBrushRadius(int image_px) { brush_radius_ = image_px < 0 ? 0 : image_px; }
  const std::shared_ptr<const LiveFrame>& frame() const { return frame_; }

  // Widget ↔ image pixel coordinates of view 0 (left) or 1 (right); −1 when outside both.
  int ViewAt(const QPointF& widget_pos) const;
  QPointF ImageToWidget(int view, const QPointF& image_px) const;
  QPointF WidgetToImage(int view, const QPointF& widget_pos) const;

  QSize sizeHint() const override { return {420, 640}; }

 signals:
  // Image pixels (full resolution) under a brush stroke in one view.
  void brushed(int view, const QVector<QPoint>& image_pixels, bool positive);
  void markerClicked(int index);

 protected:
  void paintEvent(QPaintEvent* event) override;
  void mousePressEvent(QMouseEvent* event) override;
  void mouseMoveEvent(QMouseEvent* event) override;
  void mouseReleaseEvent(QMouseEvent* event) override;

 private:
  QRectF ViewRect(int view) const;    // where view `view` is drawn in the widget
  QRectF SourceRect(int view) const;  // the image region shown (full-resolution pixels)
  void PaintView(QPainter& p, int view);
  void AddBrush(int view, const QPointF& widget_pos);

  std::shared_ptr<const LiveFrame> frame_;
  MarkerTemplate template_;
  // The markers' name labels laid out once (QStaticText) for `labels_point_size_`: shaping and
  // laying out two dozen labels on every repaint was a tenth of the GUI thread at 60 frames/s.
  struct Label {
    QStaticText text;
    QSizeF size;
  };
  std::vector<Label> labels_[2];
  double labels_point_size_[2] = {-1.0, -1.0};
  Overlays overlays_;
  bool zoom_to_face_ = true;
  QRectF face_rect_[2];  // smoothed crop per view, image pixels
  int selected_ = -1;
  bool brush_mode_ = false;
  int brush_radius_ = 4;
  int brush_view_ = -1;
  bool brush_positive_ = true;
  QVector<QPoint> brush_pixels_;
};

}  // namespace facecap
