// The tracking panel (a dock): everything set up before a take.
//  - Colour predicate (method.md §5.1): brush over marker pixels in a camera view (left drag) and
//    over background to exclude (right drag); the predicate is retrained from all samples after
//    each stroke and its accepted pixels are tinted in the preview.
//  - Marker template (§5.3): initialise it from the face's markers, find it in the current frame,
//    name markers, mark anchors, bind a marker to a mesh vertex by clicking the face.
//  - Neutral reference (§6–7): after a countdown, frames are run through the pipeline, which
//    collects the neutral and rejects it when the markers move (its stillness check); the
//    neutral gives the marker → model RBF map.
//  - Save/load the predicate, the template (with its neutral) and the RBF coefficients.
//
// Frames come from SetFrame (the live side's camera views; they emit `brushed` with the same
// signature as AddBrushSamples) or, with no camera, from a synthetic performer of the face.
#pragma once

#include <QCheckBox>
#include <QComboBox>
#include <QDockWidget>
#include <QDoubleSpinBox>
#include <QGroupBox>
#include <QImage>
#include <QLabel>
#include <QPushButton>
#include <QSpinBox>
#include <QTableWidget>
#include <QTimer>
#include <QVector>
#include <array>
#include <functional>
#include <memory>

#include "capture/frame.h"
#include "muscle/face_io.h"
#include "pipeline/pipeline.h"
#include "rbf/rbf.h"
#include "render/face_viewport.h"
#include "tracking/colour_predicate.h"
#include "tracking/marker_template.h"
#include "tracking/stereo_rig.h"

namespace facecap {

class SyntheticPerformer;

// A camera image to brush on: shows `image` scaled to fit with the predicate's accepted pixels
// tinted and labelled marker positions; left drag = marker, right drag = background.
class BrushView : public QWidget {
  Q_OBJECT

 public:
  explicit BrushView(QWidget* parent = nullptr);
  void SetImage(const QImage& image, const QImage& mask);
  void SetLabels(const std::vector<std::pair<QPointF, QString>>& labels);
  void SetBrushRadius(int pixels) { brush_radius_ = pixels; }
  int view() const { return view_; }
  void SetView(int view) { view_ = view; }
  // The part of the image shown (image pixels); a null rect shows all. The wheel zooms.
  void SetVisibleRect(const QRectF& rect);
  // Image pixel under a widget position (may be outside the image).
  QPoint ToImage(const QPointF& widget) const;
  QPointF ToWidget(const QPointF& image) const;
  QSize sizeHint() const override { return QSize(400, 300); }

 signals:
  void brushed(int view, const QVector<QPoint>& pixels, bool positive);

 protected:
  void paintEvent(QPaintEvent* event) override;
  void mousePressEvent(QMouseEvent* event) override;
  void mouseMoveEvent(QMouseEvent* event) override;
  void mouseReleaseEvent(QMouseEvent* event) override;
  void wheelEvent(QWheelEvent* event) override;

 private:
  QRectF Visible() const;
  QRectF ImageRect() const;  // where Visible() lands in the widget
  void Stroke(const QPointF& at);

  QImage image_, mask_;
  QRectF visible_;
  std::vector<std::pair<QPointF, QString>> labels_;
  QVector<QPoint> stroke_;
  bool positive_ = true;
  bool brushing_ = false;
  int brush_radius_ = 3;
  int view_ = 0;
};

class TrackingPanel : public QDockWidget {
  Q_OBJECT

 public:
  explicit TrackingPanel(QWidget* parent = nullptr);
  ~TrackingPanel() override;

  // Works on `face` (not owned, may be null; marker names, roles and vertices are edited in
  // place) drawn by `viewport`. Starts a fresh template and, with no camera, a synthetic frame.
  void SetFace(LoadedFace* face, FaceViewport* viewport);
  // A camera frame (YUYV, UYVY, BGR or grey) and its rig: brushing samples it and the neutral
  // capture then takes frames from `next` (null: only this one frame is shown).
  void SetFrame(const StereoFrame& frame);
  void SetRig(const StereoRig& rig) { rig_ = rig; }
  void SetFrameSource(std::function<bool(StereoFrame*)> next) { next_frame_ = std::move(next); }

  // Template editing (the table drives these too). Each returns false, showing why, when the
  // edit is refused (duplicate name, fewer than 3 anchors, vertex outside the mesh).
  void InitialiseTemplate();
  bool RenameMarker(int marker, const QString& name);
  bool SetAnchor(int marker, bool anchor);
  bool BindMarker(int marker, int vertex);
  // Finds the template's markers in the current frame (the tracker's initialisation).
  int FindMarkers();

  // Neutral capture: after `countdown_s` (0: at once) frames are processed until the pipeline
  // accepts a neutral or `max_frames` pass. Emits NeutralFinished.
  void StartNeutralCapture(double countdown_s, int max_frames = 150);
  bool capturing() const { return capture_timer_.isActive() || countdown_timer_.isActive(); }

  bool SavePredicate(const QString& path);
  bool LoadPredicate(const QString& path);
  bool SaveTemplate(const QString& path);
  bool LoadTemplate(const QString& path);
  bool SaveRbfFile(const QString& path);
  bool LoadRbfFile(const QString& path);

  const ColourPredicate& predicate() const { return predicate_; }
  const MarkerTemplate& marker_template() const { return template_; }
  const RbfFile& rbf() const { return rbf_; }
  const StereoFrame& frame() const { return frame_; }
  BrushView* brush_view() const { return brush_; }
  QTableWidget* table() const { return table_; }
  QString message() const { return message_->text(); }
  QString neutral_status() const { return neutral_status_->text(); }

 public slots:
  // Adds the colours of `pixels` (image coordinates of view 0 = left, 1 = right of the current
  // frame; outside ones are skipped) as marker (positive) or background samples and retrains.
  void AddBrushSamples(int view, const QVector<QPoint>& pixels, bool positive);

 signals:
  void PredicateChanged(const ColourPredicate& predicate);
  void MarkersEdited();  // face marker names/roles/vertices changed
  void NeutralFinished(bool ok);

 private:
  void BuildUi();
  // Marker colour group: camera choice, brush view, predicate status, save/load.
  QGroupBox* BuildPredicateGroup();
  // Marker template group: initialise/find/bind buttons, the marker table, save/load.
  QGroupBox* BuildTemplateGroup();
  // Neutral reference group: countdown, capture button, neutral status, RBF save/load.
  QGroupBox* BuildNeutralGroup();
  void RefreshTable();
  void RefreshPreview();
  void RefreshPredicateStatus();
  void TemplateChanged(const QString& what);  // drops the neutral and RBF made for the old one
  void CaptureStep();
  void FitRbfFromNeutral();
  void ShowMessage(const QString& text, bool error);
  bool SyntheticFrame(std::int64_t index, StereoFrame* out);
  const Image& ViewImage(int view) const { return view == 0 ? frame_.left.image : frame_.right.image; }

  LoadedFace* face_ = nullptr;
  FaceViewport* viewport_ = nullptr;
  ColourPredicate predicate_;
  std::vector<YuvSample> positive_, negative_;
  MarkerTemplate template_;
  RbfFile rbf_;
  StereoFrame frame_;
  StereoRig rig_;
  std::function<bool(StereoFrame*)> next_frame_;
  std::unique_ptr<SyntheticPerformer> performer_;
  std::int64_t synthetic_index_ = 0;
  TrackingResult last_found_;
  std::array<QRectF, 2> crops_;  // per view: the part of the image the preview shows
  bool refreshing_ = false;

  std::unique_ptr<Pipeline> capture_;
  int capture_frames_ = 0, capture_max_frames_ = 0;
  double countdown_left_s_ = 0.0;
  QTimer countdown_timer_, capture_timer_;

  BrushView* brush_ = nullptr;
  QComboBox* view_combo_ = nullptr;
  QLabel* predicate_status_ = nullptr;
  QTableWidget* table_ = nullptr;
  QPushButton* bind_button_ = nullptr;
  QDoubleSpinBox* countdown_ = nullptr;
  QPushButton* capture_button_ = nullptr;
  QLabel* neutral_status_ = nullptr;
  QLabel* message_ = nullptr;
};

}  // namespace facecap
