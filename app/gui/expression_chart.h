// The distance of the current face to each expression preset over the last seconds (the
// paper's Fig. 12), one line per preset, with the current estimate (nearest preset and margin)
// above the chart. Points are appended per frame; the series are redrawn at most every 100 ms
// and scroll to the left under a fixed time axis (0 = the newest sample).
#pragma once

#include <QChartView>
#include <QElapsedTimer>
#include <QLabel>
#include <QLineSeries>
#include <QTimer>
#include <QValueAxis>
#include <QWidget>
#include <cstdint>
#include <deque>
#include <functional>
#include <string>
#include <vector>

namespace facecap {

class ExpressionChart : public QWidget {
  Q_OBJECT

 public:
  explicit ExpressionChart(QWidget* parent = nullptr);

  // Starts over with these preset names (the estimator's order); "neutral" is not plotted.
  void SetPresets(const std::vector<std::string>& names);
  // Forgets the samples (a new source): time starts again at 0.
  void Restart();
  // The curves are redrawn at up to 10 Hz, and only when `may_redraw` (the caller's frame has no
  // other repaint to make), though never less often than every 300 ms; a redraw held back and
  // followed by no sample (a pause, the end of a scrub) is made 150 ms later.
  void AddSample(double time_s, const std::vector<double>& distances, int nearest, double margin,
                 bool may_redraw = true);
  // The clock the redraw rate is measured on (milliseconds, steady): by default the wall clock;
  // a test drives its own, so that what it checks does not depend on how busy the machine is.
  void SetClock(std::function<qint64()> now_ms);
  // The span of time shown (seconds, finite and > 0; other values are ignored).
  void SetWindowSeconds(double seconds);
  int redraw_count() const { return redraws_; }
  int series_count() const { return static_cast<int>(series_.size()); }
  int points_in(int series) const;
  QString estimate_text() const { return estimate_->text(); }
  // The axes' current ranges (time in seconds before the newest sample; distance from 0).
  std::pair<double, double> time_range() const { return {x_axis_->min(), x_axis_->max()}; }
  // A plotted point of a series (x: seconds before the newest sample).
  QPointF point(int series, int i) const { return series_.at(series)->at(i); }
  double distance_top() const { return y_axis_->max(); }
  double distance_step() const { return y_axis_->tickInterval(); }
  // The smallest of 1, 2, 2.5, 5 × 10^k at or above `value` (1 for a non-positive or NaN value).
  static double NiceCeiling(double value);

 private:
  void Redraw();
  void RedrawNow();  // the estimate's label and the curves, now

  QChartView* view_ = nullptr;
  QChart* chart_ = nullptr;
  QValueAxis* x_axis_ = nullptr;
  QValueAxis* y_axis_ = nullptr;
  QLabel* estimate_ = nullptr;
  std::vector<std::string> names_;
  std::vector<int> plotted_;  // distance index per series
  std::vector<QLineSeries*> series_;
  struct Sample {
    double time_s = 0.0;  // since the first sample of the source
    std::int64_t sequence = 0;
    std::vector<double> distances;
  };
  std::deque<Sample> samples_;
  std::int64_t next_sequence_ = 0;
  std::int64_t thin_step_ = 0;  // every thin_step_-th sample is plotted (0: not chosen yet)
  double window_s_ = 10.0;
  double origin_s_ = -1.0;
  double y_top_ = 1.0;  // the distance axis' top, as last set
  QElapsedTimer wall_clock_;
  std::function<qint64()> now_ms_;
  qint64 last_redraw_ms_ = 0;
  QTimer held_redraw_;  // a redraw held back by may_redraw = false, made if no sample follows
  int redraws_ = 0;
  int nearest_ = -1;
  double margin_ = 0.0;
};

}  // namespace facecap
