#include "pipeline/camera_offset.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <vector>

#include "tracking/blob_detector.h"
#include "tracking/marker_tracker.h"
#include "util/error.h"
#include "util/stats.h"

namespace facecap {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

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
    << coarse_ms << " ms; epipolar RMS " << epipolar_px_before << " -> " << epipolar_px_after << " px over " << samples
    << " marker samples)";
  return s.str();
}

namespace {

// Each view's sticker motion per frame, and the videos' frame rate.
struct StickerMotion {
  std::vector<double> d[2][2];  // [view][x, y]: per frame, NaN where it cannot be measured
  double fps = 30.0;
};

StickerMotion MeasureStickerMotion(const SourceSpec& videos, const ColourPredicate& predicate) {
  const BlobDetector detector(&predicate);
  StickerMotion m;
  std::vector<Eigen::Vector2d> previous[2];
  Image scratch;
  std::unique_ptr<StereoSource> source = OpenStereoSource(videos);
  source->Start();
  m.fps = source->Info().fps > 0.0 ? source->Info().fps : 30.0;
  while (!source->AtEnd()) {
    const std::optional<StereoFrame> f = source->Next(std::chrono::milliseconds(5000));
    if (!f) continue;
    for (int v = 0; v < 2; ++v) {
      std::vector<Eigen::Vector2d> now;
      for (const Blob& b : DetectAsTracked(detector, v == 0 ? f->left.image : f->right.image, &scratch)) {
        now.emplace_back(b.x, b.y);
      }
      std::vector<double> dx, dy;
      for (const Eigen::Vector2d& p : now) {
        double best = 15.0 * 15.0;  // px: farther is another sticker, or a new one
        const Eigen::Vector2d* match = nullptr;
        for (const Eigen::Vector2d& q : previous[v]) {
          if ((p - q).squaredNorm() < best) best = (p - q).squaredNorm(), match = &q;
        }
        if (match != nullptr) dx.push_back(p.x() - match->x()), dy.push_back(p.y() - match->y());
      }
      const bool ok = dx.size() >= 3;
      m.d[v][0].push_back(ok ? Quantile(dx, 0.5) : kNan);
      m.d[v][1].push_back(ok ? Quantile(dy, 0.5) : kNan);
      previous[v] = std::move(now);
    }
  }
  return m;
}

// Refuses motion too short, too sparse or too still to correlate.
void CheckStickerMotion(const StickerMotion& m) {
  const int n = static_cast<int>(m.d[0][0].size());
  if (n < 30) throw InputError("offset between the videos: " + std::to_string(n) + " frame pairs, need at least 30");
  // The stickers must move for their motion to say anything: in a tenth of the frames at least
  // 0.3 px (sensor noise alone moves a centroid by a few hundredths).
  for (int v = 0; v < 2; ++v) {
    int measured = 0;
    for (int i = 0; i < n; ++i) measured += std::isfinite(m.d[v][0][i]) ? 1 : 0;
    if (measured < n / 2) {
      throw InputError(std::string("offset between the videos: the ") + (v == 0 ? "left" : "right") +
                       " video shows fewer than 3 stickers in most frames");
    }
    std::vector<double> step;
    for (int i = 0; i < n; ++i) {
      if (std::isfinite(m.d[v][0][i])) step.push_back(std::hypot(m.d[v][0][i], m.d[v][1][i]));
    }
    if (Quantile(step, 0.9) < 0.3) {
      throw InputError("offset between the videos: the stickers hardly move in the " +
                       std::string(v == 0 ? "left" : "right") +
                       " video; the performer must move the head during the take (or give --offset-ms)");
    }
  }
}

// The lag (to a fraction of a frame) at which the two views' motion correlates best: sets
// out->correlation and out->coarse_ms, or refuses a weak or out-of-range match.
void CoarseOffset(const StickerMotion& m, double max_offset_s, CameraOffsetEstimate* out) {
  const int n = static_cast<int>(m.d[0][0].size());
  const double fps = m.fps;
  const int max_lag = std::min(n / 2, static_cast<int>(std::lround(max_offset_s * fps)));
  auto correlation = [&](int lag) {
    // Σ dL(i) · dR(i − lag), normalised over the overlap.
    double sab = 0.0, saa = 0.0, sbb = 0.0;
    for (int i = 0; i < n; ++i) {
      const int j = i - lag;
      if (j < 0 || j >= n) continue;
      for (int c = 0; c < 2; ++c) {
        const double a = m.d[0][c][i], b = m.d[1][c][j];
        if (!std::isfinite(a) || !std::isfinite(b)) continue;
        sab += a * b, saa += a * a, sbb += b * b;
      }
    }
    return saa > 0.0 && sbb > 0.0 ? sab / std::sqrt(saa * sbb) : -1.0;
  };
  std::vector<double> corr(2 * static_cast<size_t>(max_lag) + 1);
  const auto at = [&](int lag) -> double& {
    const int index = lag + max_lag;
    return corr[static_cast<size_t>(index)];
  };
  int best = 0;
  for (int lag = -max_lag; lag <= max_lag; ++lag) {
    at(lag) = correlation(lag);
    if (at(lag) > at(best)) best = lag;
  }
  out->correlation = at(best);
  if (!(out->correlation > 0.3)) {
    throw InputError("offset between the videos: the two views' motion does not correlate (best " +
                     std::to_string(out->correlation) +
                     "); the performer must move the head during the take, and both videos must show the stickers");
  }
  if (std::abs(best) == max_lag) {
    throw InputError("offset between the videos: the best match lies at the search limit of " +
                     std::to_string(max_offset_s) + " s; give the offset roughly with --offset-ms");
  }
  double sub = 0.0;
  {
    const double cm = at(best - 1), c0 = at(best), cp = at(best + 1);
    const double den = cm - 2.0 * c0 + cp;
    if (den < 0.0) sub = std::clamp(0.5 * (cm - cp) / den, -0.5, 0.5);
  }
  out->coarse_ms = (best + sub) * 1000.0 / fps;
}

// What each tracked pass of the fine stage reads the videos with.
struct EpipolarPass {
  SourceSpec videos;  // right_offset_ms set by each pass
  const StereoRig& rig;
  const ColourPredicate& predicate;
  const MarkerTemplate& templ;
  Eigen::Matrix3d essential;
};

struct EpipolarSample {
  double d0 = 0.0, g = 0.0;  // distance at the current offset, and its change per second of δ
};

// Tracks the videos paired at `offset` (s) and samples every marker seen in two frames running.
std::vector<EpipolarSample> CollectEpipolarSamples(EpipolarPass* pass, double offset) {
  pass->videos.right_offset_ms = offset * 1e3;
  TrackerOptions to;
  to.align_views = true;
  MarkerTracker tracker(pass->rig, pass->predicate, pass->templ, to);
  std::vector<EpipolarSample> samples;
  std::unique_ptr<StereoSource> source = OpenStereoSource(pass->videos);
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
      const double d0 = SignedEpipolar(pass->rig, pass->essential, r.left[m], at);
      const double h = 1e-3;
      const double g = (SignedEpipolar(pass->rig, pass->essential, r.left[m], at - v * h) - d0) / h;
      samples.push_back({d0, g});
    }
    prev_right = r.right;
    prev_ok.assign(r.lost.size(), false);
    for (size_t m = 0; r.initialised && m < r.lost.size(); ++m) prev_ok[m] = !r.lost[m];
    prev_right_ns = f->right.timestamp_ns;
  }
  return samples;
}

// δ and a constant c (the calibration's and the centroids' own epipolar bias) by least squares
// of d₀ + g δ + c, twice, the second time without samples beyond 3 robust σ.
double SolveOffsetDelta(const std::vector<EpipolarSample>& samples) {
  double delta = 0.0, bias = 0.0;
  std::vector<char> use(samples.size(), 1);
  for (int round = 0; round < 2; ++round) {
    Eigen::Matrix2d a = Eigen::Matrix2d::Zero();
    Eigen::Vector2d b = Eigen::Vector2d::Zero();
    for (size_t i = 0; i < samples.size(); ++i) {
      if (!use[i]) continue;
      const Eigen::Vector2d row(samples[i].g, 1.0);
      a += row * row.transpose();
      b -= row * samples[i].d0;
    }
    if (!(a.determinant() > 1e-12 * a.trace() * a.trace())) return 0.0;
    const Eigen::Vector2d x = a.ldlt().solve(b);
    delta = x[0], bias = x[1];
    std::vector<double> abs_res;
    abs_res.reserve(samples.size());
    for (const EpipolarSample& s : samples) abs_res.push_back(std::abs(s.d0 + s.g * delta + bias));
    const double limit = 3.0 * 1.4826 * Quantile(abs_res, 0.5);
    for (size_t i = 0; i < samples.size(); ++i) use[i] = std::abs(samples[i].d0 + samples[i].g * delta + bias) <= limit;
  }
  return delta;
}

double EpipolarRms(const std::vector<EpipolarSample>& samples, double delta) {
  double se = 0.0;
  for (const EpipolarSample& s : samples) se += std::pow(s.d0 + s.g * delta, 2);
  return samples.empty() ? 0.0 : std::sqrt(se / samples.size());
}

// From out->coarse_ms, re-pairs and solves until the offset settles: sets out->offset_ms, the
// epipolar RMS before and after and the sample count, or refuses too few samples.
void RefineOffset(EpipolarPass* pass, double fps, CameraOffsetEstimate* out) {
  double offset_s = out->coarse_ms * 1e-3;
  std::vector<EpipolarSample> samples = CollectEpipolarSamples(pass, offset_s);
  out->epipolar_px_before = EpipolarRms(samples, 0.0);
  for (int iteration = 0; iteration < 6; ++iteration) {
    const double delta = std::clamp(SolveOffsetDelta(samples), -1.5 / fps, 1.5 / fps);
    offset_s += delta;
    samples = CollectEpipolarSamples(pass, offset_s);
    if (std::abs(delta) < 2e-4) break;
  }
  out->samples = static_cast<int>(samples.size());
  out->epipolar_px_after = EpipolarRms(samples, 0.0);
  if (samples.size() < 30) {
    throw InputError("offset between the videos: only " + std::to_string(samples.size()) +
                     " tracked marker samples at the estimated offset; check the calibration and the stickers");
  }
  out->offset_ms = offset_s * 1e3;
}

}  // namespace

CameraOffsetEstimate EstimateCameraOffset(const SourceSpec& videos_in, const StereoRig& rig,
                                          const ColourPredicate& predicate, const MarkerTemplate& templ,
                                          double max_offset_s) {
  if (videos_in.kind != SourceSpec::Kind::kVideos) throw InputError("the offset is estimated between two videos");
  SourceSpec videos = videos_in;
  videos.right_offset_ms = 0.0;
  CameraOffsetEstimate out;

  // 1. Coarse: each view's image motion on its own, frame by frame: the median displacement of
  // its stickers from their nearest blob in the previous frame (robust to a sticker missed in
  // one frame, which would make a median position jump).
  const StickerMotion motion = MeasureStickerMotion(videos, predicate);
  CheckStickerMotion(motion);
  CoarseOffset(motion, max_offset_s, &out);

  // 2. Fine: paired at the offset so far, tracked; the signed epipolar distance of the right view
  // brought to the left's instant is linear in what is left of the offset. Re-paired and solved
  // again until it moves by less than 0.2 ms (the coarse stage can be a frame off: the head's
  // motion is slow against the frame rate).
  EpipolarPass pass{std::move(videos), rig, predicate, templ, rig.Essential()};
  RefineOffset(&pass, motion.fps, &out);
  return out;
}

}  // namespace facecap
