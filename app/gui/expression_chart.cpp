#include "expression_chart.h"

#include <QGraphicsLayout>
#include <QVBoxLayout>
#include <algorithm>
#include <cmath>

namespace facecap {
namespace {

// Distinct colours per expression, fixed so the legend reads the same every run.
QColor PresetColour(const std::string& name) {
  if (name == "happiness") return QColor(230, 160, 0);
  if (name == "sadness") return QColor(40, 100, 220);
  if (name == "surprise") return QColor(0, 170, 170);
  if (name == "fear") return QColor(140, 60, 200);
  if (name == "disgust") return QColor(60, 160, 40);
  if (name == "anger") return QColor(220, 40, 40);
  return QColor(120, 120, 120);
}

}  // namespace

ExpressionChart::ExpressionChart(QWidget* parent) : QWidget(parent) {
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(4, 2, 4, 2);
  estimate_ = new QLabel(tr("Estimate: —"));
  estimate_->setObjectName("expression_estimate");
  QFont f = estimate_->font();
  f.setBold(true);
  estimate_->setFont(f);
  layout->addWidget(estimate_);
  chart_ = new QChart;
  chart_->legend()->setAlignment(Qt::AlignRight);
  chart_->setMargins(QMargins(2, 2, 2, 2));
  chart_->layout()->setContentsMargins(0, 0, 0, 0);
  chart_->setBackgroundRoundness(0);
  // Time runs to the left of now (0): the axis stays put while the curves scroll under it. An
  // axis that moved with the samples laid out and shaped its tick labels again each time, and
  // once a second that redraw held the next face of a 60 Hz source back by up to 15 ms.
  x_axis_ = new QValueAxis;
  x_axis_->setTitleText(tr("seconds before now"));
  x_axis_->setLabelFormat("%.0f");
  // Ticks on whole multiples of 2 s (and of a round distance step below).
  x_axis_->setTickType(QValueAxis::TicksDynamic);
  x_axis_->setTickAnchor(0.0);
  x_axis_->setTickInterval(2.0);
  y_axis_ = new QValueAxis;
  y_axis_->setTitleText(tr("distance"));
  y_axis_->setLabelFormat("%g");
  y_axis_->setTickType(QValueAxis::TicksDynamic);
  y_axis_->setTickAnchor(0.0);
  y_axis_->setTickInterval(0.25);
  chart_->addAxis(x_axis_, Qt::AlignBottom);
  chart_->addAxis(y_axis_, Qt::AlignLeft);
  view_ = new QChartView(chart_);
  view_->setRenderHint(QPainter::Antialiasing);
  view_->setMinimumHeight(160);
  layout->addWidget(view_, 1);
  wall_clock_.start();
  now_ms_ = [this] { return wall_clock_.elapsed(); };
  held_redraw_.setSingleShot(true);
  connect(&held_redraw_, &QTimer::timeout, this, &ExpressionChart::RedrawNow);
}

void ExpressionChart::SetPresets(const std::vector<std::string>& names) {
  names_ = names;
  for (QLineSeries* s : series_) {
    chart_->removeSeries(s);
    delete s;
  }
  series_.clear();
  plotted_.clear();
  Restart();
  for (size_t i = 0; i < names.size(); ++i) {
    if (names[i] == "neutral") continue;
    auto* s = new QLineSeries;
    QString label = QString::fromStdString(names[i]);
    if (!label.isEmpty()) label[0] = label[0].toUpper();
    s->setName(label);
    QPen pen(PresetColour(names[i]));
    pen.setWidthF(2.0);
    s->setPen(pen);
    chart_->addSeries(s);
    s->attachAxis(x_axis_);
    s->attachAxis(y_axis_);
    series_.push_back(s);
    plotted_.push_back(static_cast<int>(i));
  }
  x_axis_->setRange(-window_s_, 0.0);
  y_axis_->setRange(0, 1);
  y_top_ = 1.0;
  y_axis_->setTickInterval(0.25);
}

void ExpressionChart::AddSample(double time_s, const std::vector<double>& distances, int nearest, double margin,
                                bool may_redraw) {
  if (distances.size() != names_.size()) return;
  // Seconds since the first sample of this source (frame times are steady-clock seconds).
  if (origin_s_ < 0.0 || time_s < origin_s_) {
    origin_s_ = time_s;
    samples_.clear();
  }
  time_s -= origin_s_;
  if (!samples_.empty() && time_s < samples_.back().time_s) samples_.clear();
  samples_.push_back({time_s, next_sequence_++, distances});
  while (!samples_.empty() && samples_.front().time_s < time_s - window_s_) samples_.pop_front();
  nearest_ = nearest;
  margin_ = margin;
  const qint64 since = now_ms_() - last_redraw_ms_;
  if ((may_redraw && since >= 100) || since >= 300) {
    RedrawNow();
  } else if (since >= 100 && !held_redraw_.isActive()) {
    held_redraw_.start(150);
  }
}

void ExpressionChart::RedrawNow() {
  held_redraw_.stop();
  if (nearest_ >= 0 && nearest_ < static_cast<int>(names_.size())) {
    QString name = QString::fromStdString(names_[nearest_]);
    if (!name.isEmpty()) name[0] = name[0].toUpper();
    estimate_->setText(tr("Estimate: %1   (margin %2)").arg(name).arg(margin_, 0, 'f', 2));
  }
  Redraw();
  ++redraws_;
  last_redraw_ms_ = now_ms_();
}

void ExpressionChart::SetClock(std::function<qint64()> now_ms) {
  now_ms_ = std::move(now_ms);
  last_redraw_ms_ = now_ms_();
}

void ExpressionChart::SetWindowSeconds(double seconds) {
  if (!(seconds > 0.0) || !std::isfinite(seconds)) return;
  window_s_ = seconds;
  x_axis_->setRange(-window_s_, 0.0);
  thin_step_ = 0;
}

void ExpressionChart::Restart() {
  held_redraw_.stop();
  samples_.clear();
  thin_step_ = 0;
  nearest_ = -1;
  origin_s_ = -1.0;
  for (QLineSeries* s : series_) s->clear();
  estimate_->setText(tr("Estimate: —"));
}

int ExpressionChart::points_in(int series) const { return static_cast<int>(series_.at(series)->count()); }

double ExpressionChart::NiceCeiling(double value) {
  if (!(value > 0.0) || !std::isfinite(value)) return 1.0;
  const double decade = std::pow(10.0, std::floor(std::log10(value)));
  for (double m : {1.0, 2.0, 2.5, 5.0, 10.0}) {
    if (m * decade >= value * (1.0 - 1e-12)) return m * decade;
  }
  return 10.0 * decade;
}

void ExpressionChart::Redraw() {
  if (samples_.empty()) return;
  // A point per four pixels of the plot: a 60 Hz source fills the 10-s window with 600 samples
  // per curve, and QtCharts strokes every curve twice per update (its hover shape, then the
  // paint), which held the face's next frame back. The curves are smooth at this scale, so every
  // k-th sample (and the newest) draws the same picture. The k-th by sequence number, not by
  // place in the window, so that a sample plotted once stays plotted while it scrolls.
  const auto n = static_cast<qsizetype>(samples_.size());
  const qreal plot_width = chart_->plotArea().width() > 0 ? chart_->plotArea().width() : view_->width();
  const qsizetype wanted = std::max<qsizetype>(60, static_cast<qsizetype>(plot_width / 4));
  // The step follows from the rate of samples, not their count, so it holds while the window
  // fills, and changes only when the rate moves the points per curve 25 % off the wanted count.
  const double span = samples_.back().time_s - samples_.front().time_s;
  const double expected = span > 0.0 ? static_cast<double>(n - 1) / span * window_s_ : static_cast<double>(n);
  const double per_curve = thin_step_ > 0 ? expected / static_cast<double>(thin_step_) : 0.0;
  if (thin_step_ <= 0 || per_curve > 1.25 * static_cast<double>(wanted) ||
      per_curve < 0.75 * static_cast<double>(wanted)) {
    thin_step_ =
        std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil(expected / static_cast<double>(wanted))));
  }
  const std::int64_t step = thin_step_;
  const double now = samples_.back().time_s;
  double y_max = 0.0;
  for (const Sample& sample : samples_) {
    for (int p : plotted_) y_max = std::max(y_max, sample.distances[p]);
  }
  for (size_t s = 0; s < series_.size(); ++s) {
    QList<QPointF> points;
    points.reserve(n / step + 2);
    for (const Sample& sample : samples_) {
      if (sample.sequence % step == 0 || &sample == &samples_.back()) {
        points.append(QPointF(sample.time_s - now, sample.distances[plotted_[s]]));
      }
    }
    series_[s]->replace(points);
  }
  // The distance axis ends on a multiple of a round step, grows at once and shrinks only when
  // the curves use less than half of it (a new range lays its labels out again).
  const double needed = std::max(0.1, y_max * 1.05);
  if (needed > y_top_ || needed < 0.5 * y_top_) {
    const double step_y = NiceCeiling(needed / 4.0);  // two to four intervals
    y_top_ = std::ceil(needed / step_y - 1e-9) * step_y;
    y_axis_->setTickInterval(step_y);
    y_axis_->setRange(0.0, y_top_);
  }
}

}  // namespace facecap
