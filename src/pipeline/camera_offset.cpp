#include "pipeline/camera_offset.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <vector>

#include "tracking/blob_detector.h"
#include "tracking/marker_tracker.h"
#include "util/error.h"

namespace facecap {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

double MedianOf(std::vector<double> v) {
  if (v.empty()) return kNan;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

// The stickers' median image position in each frame of one view (NaN where fewer than 3 are
// seen).
struct ViewMotion {
  std::vector<double> x, y;
};

// The signed distance (px) of the right pixel from the left pixel's epipolar line.
double SignedEpipolar(const StereoRig& rig, const Eigen::Matrix3d& essential, const Eigen::Vector2d& l,
                      const Eigen::Vector2d& r) {
  const Eigen::Vector2d a = rig.left.Normalise(l), b = rig.right.Normalise(r);
  const Eigen::Vector3d line = essential * Eigen::Vector3d(a.x(), a.y(), 1.0);
  return line.dot(Eigen::Vector3d(b.x(), b.y(), 1.0)) / line.head<2>().norm() * rig.right.k(0, 0);
}

}  // namespace

std::string CameraOffsetEstimate::Report() const {
  std::ostringstream s;
  s.precision(4);
  s << "right video starts " << offset_ms << " ms after the left (motion correlation " << correlation << " at "
    << coarse_ms << " ms; epipolar RMS " << epipolar_px_before << " -> " << epipolar_px_after << " px over "
    << samples << " marker samples)";
  return s.str();
}

CameraOffsetEstimate EstimateCameraOffset(const SourceSpec& videos_in, const StereoRig& rig,
                                          const ColourPredicate& predicate, const MarkerTemplate& templ,
                                          double max_offset_s) {
  if (videos_in.kind != SourceSpec::Kind::kVideos) throw InputError("the offset is estimated between two videos");
  SourceSpec videos = videos_in;
  videos.right_offset_ms = 0.0;
  CameraOffsetEstimate out;

  // 1. Coarse: each view's motion on its own, frame by frame.
  const BlobDetector detector(&predicate);
  ViewMotion motion[2];
  double fps = 30.0;
  {
    std::unique_ptr<StereoSource> source = OpenStereoSource(videos);
    source->Start();
    fps = source->Info().fps > 0.0 ? source->Info().fps : 30.0;
    while (!source->AtEnd()) {
      const std::optional<StereoFrame> f = source->Next(std::chrono::milliseconds(5000));
      if (!f) continue;
      for (int v = 0; v < 2; ++v) {
        const std::vector<Blob> blobs = detector.Detect(v == 0 ? f->left.image : f->right.image);
        std::vector<double> xs, ys;
        for (const Blob& b : blobs) xs.push_back(b.x), ys.push_back(b.y);
        const bool ok = blobs.size() >= 3;
        motion[v].x.push_back(ok ? MedianOf(xs) : kNan);
        motion[v].y.push_back(ok ? MedianOf(ys) : kNan);
      }
    }
  }
  const int n = static_cast<int>(motion[0].x.size());
  if (n < 30) throw InputError("offset between the videos: " + std::to_string(n) + " frame pairs, need at least 30");
  // The stickers must move across the image for their motion to say anything: a range (5th to
  // 95th percentile) of their median position of at least 2 px in each view.
  for (int v = 0; v < 2; ++v) {
    double extent = 0.0;
    for (const std::vector<double>* s : {&motion[v].x, &motion[v].y}) {
      std::vector<double> finite;
      for (double x : *s) {
        if (std::isfinite(x)) finite.push_back(x);
      }
      if (finite.size() < 30) {
        throw InputError(std::string("offset between the videos: the ") + (v == 0 ? "left" : "right") +
                         " video shows fewer than 3 stickers in most frames");
      }
      std::sort(finite.begin(), finite.end());
      extent = std::max(extent, finite[finite.size() * 95 / 100] - finite[finite.size() * 5 / 100]);
    }
    if (extent < 2.0) {
      throw InputError("offset between the videos: the stickers hardly move in the " + std::string(v == 0 ? "left" : "right") +
                       " video; the performer must move the head during the take (or give --offset-ms)");
    }
  }
  // Frame-to-frame motion (NaN where either frame lacks stickers).
  std::vector<double> d[2][2];
  for (int v = 0; v < 2; ++v) {
    for (int c = 0; c < 2; ++c) {
      const std::vector<double>& s = c == 0 ? motion[v].x : motion[v].y;
      d[v][c].assign(static_cast<size_t>(n), kNan);
      for (int i = 1; i < n; ++i) d[v][c][i] = s[i] - s[i - 1];
    }
  }
  const int max_lag = std::min(n / 2, static_cast<int>(std::lround(max_offset_s * fps)));
  auto correlation = [&](int lag) {
    // Σ dL(i) · dR(i − lag), normalised over the overlap.
    double sab = 0.0, saa = 0.0, sbb = 0.0;
    for (int i = 0; i < n; ++i) {
      const int j = i - lag;
      if (j < 0 || j >= n) continue;
      for (int c = 0; c < 2; ++c) {
        const double a = d[0][c][i], b = d[1][c][j];
        if (!std::isfinite(a) || !std::isfinite(b)) continue;
        sab += a * b, saa += a * a, sbb += b * b;
      }
    }
    return saa > 0.0 && sbb > 0.0 ? sab / std::sqrt(saa * sbb) : -1.0;
  };
  std::vector<double> corr(static_cast<size_t>(2 * max_lag + 1));
  int best = 0;
  for (int lag = -max_lag; lag <= max_lag; ++lag) {
    corr[static_cast<size_t>(lag + max_lag)] = correlation(lag);
    if (corr[static_cast<size_t>(lag + max_lag)] > corr[static_cast<size_t>(best + max_lag)]) best = lag;
  }
  out.correlation = corr[static_cast<size_t>(best + max_lag)];
  if (!(out.correlation > 0.3)) {
    throw InputError("offset between the videos: the two views' motion does not correlate (best " +
                     std::to_string(out.correlation) +
                     "); the performer must move the head during the take, and both videos must show the stickers");
  }
  if (std::abs(best) == max_lag) {
    throw InputError("offset between the videos: the best match lies at the search limit of " +
                     std::to_string(max_offset_s) + " s; give the offset roughly with --offset-ms");
  }
  double sub = 0.0;
  {
    const double cm = corr[static_cast<size_t>(best - 1 + max_lag)], c0 = corr[static_cast<size_t>(best + max_lag)],
                 cp = corr[static_cast<size_t>(best + 1 + max_lag)];
    const double den = cm - 2.0 * c0 + cp;
    if (den < 0.0) sub = std::clamp(0.5 * (cm - cp) / den, -0.5, 0.5);
  }
  out.coarse_ms = (best + sub) * 1000.0 / fps;

  // 2. Fine: paired at the offset so far, tracked; the signed epipolar distance of the right view
  // brought to the left's instant is linear in what is left of the offset. Re-paired and solved
  // again until it moves by less than 0.2 ms (the coarse stage can be a frame off: the head's
  // motion is slow against the frame rate).
  const Eigen::Matrix3d essential = rig.Essential();
  struct Sample {
    double d0 = 0.0, g = 0.0;  // distance at the current offset, and its change per second of δ
  };
  double offset_s = out.coarse_ms * 1e-3;
  auto collect = [&](double offset) {
    videos.right_offset_ms = offset * 1e3;
    TrackerOptions to;
    to.align_views = true;
    MarkerTracker tracker(rig, predicate, templ, to);
    std::vector<Sample> samples;
    std::unique_ptr<StereoSource> source = OpenStereoSource(videos);
    source->Start();
    std::vector<Eigen::Vector2d> prev_right;
    std::vector<bool> prev_ok;
    std::int64_t prev_right_ns = 0;
    while (!source->AtEnd()) {
      const std::optional<StereoFrame> f = source->Next(std::chrono::milliseconds(5000));
      if (!f) continue;
      const TrackingResult r = tracker.Track(*f);
      const double skew_s = 1e-9 * static_cast<double>(f->right.timestamp_ns - f->left.timestamp_ns);
      const double step_s = 1e-9 * static_cast<double>(f->right.timestamp_ns - prev_right_ns);
      for (size_t m = 0; r.initialised && m < r.lost.size() && !prev_ok.empty() && step_s > 0.0; ++m) {
        if (r.lost[m] || !prev_ok[m]) continue;
        const Eigen::Vector2d v = (r.right[m] - prev_right[m]) / step_s;  // px/s
        // The right marker at the left's instant if the true skew were skew + δ: r − v (skew + δ).
        const Eigen::Vector2d at = r.right[m] - v * skew_s;
        const double d0 = SignedEpipolar(rig, essential, r.left[m], at);
        const double h = 1e-3;
        const double g = (SignedEpipolar(rig, essential, r.left[m], at - v * h) - d0) / h;
        samples.push_back({d0, g});
      }
      prev_right = r.right;
      prev_ok.assign(r.lost.size(), false);
      for (size_t m = 0; r.initialised && m < r.lost.size(); ++m) prev_ok[m] = !r.lost[m];
      prev_right_ns = f->right.timestamp_ns;
    }
    return samples;
  };
  auto solve = [](const std::vector<Sample>& samples) {
    double delta = 0.0;
    std::vector<char> use(samples.size(), 1);
    for (int round = 0; round < 2; ++round) {
      double sgg = 0.0, sgd = 0.0;
      for (size_t i = 0; i < samples.size(); ++i) {
        if (!use[i]) continue;
        sgg += samples[i].g * samples[i].g;
        sgd += samples[i].g * samples[i].d0;
      }
      if (!(sgg > 0.0)) return 0.0;
      delta = -sgd / sgg;
      std::vector<double> abs_res;
      for (const Sample& s : samples) abs_res.push_back(std::abs(s.d0 + s.g * delta));
      const double limit = 3.0 * 1.4826 * MedianOf(abs_res);
      for (size_t i = 0; i < samples.size(); ++i) use[i] = std::abs(samples[i].d0 + samples[i].g * delta) <= limit;
    }
    return delta;
  };
  auto rms = [](const std::vector<Sample>& samples, double delta) {
    double se = 0.0;
    for (const Sample& s : samples) se += std::pow(s.d0 + s.g * delta, 2);
    return samples.empty() ? 0.0 : std::sqrt(se / samples.size());
  };
  std::vector<Sample> samples = collect(offset_s);
  out.epipolar_px_before = rms(samples, 0.0);
  for (int iteration = 0; iteration < 6; ++iteration) {
    const double delta = std::clamp(solve(samples), -1.5 / fps, 1.5 / fps);
    offset_s += delta;
    samples = collect(offset_s);
    if (std::abs(delta) < 2e-4) break;
  }
  out.samples = static_cast<int>(samples.size());
  out.epipolar_px_after = rms(samples, 0.0);
  if (samples.size() < 30) {
    throw InputError("offset between the videos: only " + std::to_string(samples.size()) +
                     " tracked marker samples at the estimated offset; check the calibration and the stickers");
  }
  out.offset_ms = offset_s * 1e3;
  return out;
}

}  // namespace facecap
