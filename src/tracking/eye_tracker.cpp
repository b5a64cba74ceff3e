#include "tracking/eye_tracker.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <utility>

#include "tracking/triangulation.h"
#include "util/error.h"

namespace facecap {
namespace {

// Luma of the pixels of a rectangle (row-major floats), for every pixel format a camera sends.
// BGR is weighed as BT.601 luma; the level matters to no threshold here, only differences do.
struct LumaPatch {
  int x0 = 0, y0 = 0, w = 0, h = 0;
  // The luma of black: 16 in a camera's studio-range YUYV/UYVY, 0 in BGR and grey images.
  float black = 0.f;
  std::vector<float> y;
  float at(int x, int yy) const { return y[static_cast<size_t>(yy - y0) * w + (x - x0)]; }
};

void ReadLuma(const Image& image, int x0, int y0, int x1, int y1, LumaPatch* patch) {
  x0 = std::clamp(x0, 0, image.width);
  x1 = std::clamp(x1, 0, image.width);
  y0 = std::clamp(y0, 0, image.height);
  y1 = std::clamp(y1, 0, image.height);
  patch->x0 = x0;
  patch->y0 = y0;
  patch->w = std::max(0, x1 - x0);
  patch->h = std::max(0, y1 - y0);
  patch->y.resize(static_cast<size_t>(patch->w) * patch->h);
  patch->black = image.format == PixelFormat::kYuyv || image.format == PixelFormat::kUyvy ? 16.f : 0.f;
  for (int yy = y0; yy < y1; ++yy) {
    const std::uint8_t* row = image.row(yy);
    float* out = patch->y.data() + static_cast<size_t>(yy - y0) * patch->w;
    for (int x = x0; x < x1; ++x) {
      const auto i = static_cast<std::ptrdiff_t>(x);
      float v = 0.f;
      switch (image.format) {
        case PixelFormat::kYuyv:
          v = row[2 * i];
          break;
        case PixelFormat::kUyvy:
          v = row[2 * i + 1];
          break;
        case PixelFormat::kBgr:
          v = 0.114f * row[3 * i] + 0.587f * row[3 * i + 1] + 0.299f * row[3 * i + 2];
          break;
        case PixelFormat::kGrey:
          v = row[x];
          break;
      }
      out[x - x0] = v;
    }
  }
}

struct Offset {
  int dx, dy;
};

std::vector<Offset> DiscOffsets(double r_in, double r_out) {
  std::vector<Offset> out;
  const int n = static_cast<int>(std::ceil(r_out));
  for (int dy = -n; dy <= n; ++dy) {
    for (int dx = -n; dx <= n; ++dx) {
      const double d = std::hypot(dx, dy);
      if (d >= r_in && d <= r_out) out.push_back({dx, dy});
    }
  }
  return out;
}

// The integer centre whose disc of the iris radius is darkest against its ring, the contrast and
// the ring's mean level there.
bool FindIris(const LumaPatch& p, const Eigen::Vector2d& expected, double search_px, double iris_px, int* cx, int* cy,
              double* contrast, double* ring_level) {
  const std::vector<Offset> disc = DiscOffsets(0.0, iris_px);
  const std::vector<Offset> ring = DiscOffsets(iris_px + 0.5, 1.6 * iris_px + 0.5);
  if (disc.empty() || ring.empty()) return false;
  const int reach = static_cast<int>(std::ceil(1.6 * iris_px + 0.5));
  double best = -1e30;
  const int sx = static_cast<int>(std::ceil(search_px));
  // Candidate pixel (x, y) has its centre at (x + 0.5, y + 0.5).
  const int ex = static_cast<int>(std::floor(expected.x())), ey = static_cast<int>(std::floor(expected.y()));
  for (int y = ey - sx; y <= ey + sx; ++y) {
    for (int x = ex - sx; x <= ex + sx; ++x) {
      if (std::hypot(x + 0.5 - expected.x(), y + 0.5 - expected.y()) > search_px) continue;
      if (x - reach < p.x0 || y - reach < p.y0 || x + reach >= p.x0 + p.w || y + reach >= p.y0 + p.h) continue;
      double sd = 0.0, sr = 0.0;
      for (const Offset& o : disc) sd += p.at(x + o.dx, y + o.dy);
      for (const Offset& o : ring) sr += p.at(x + o.dx, y + o.dy);
      const double c = sr / ring.size() - sd / disc.size();
      if (c > best) {
        best = c;
        *cx = x;
        *cy = y;
        *ring_level = sr / ring.size();
      }
    }
  }
  *contrast = best;
  return best > -1e29;
}

// Coverage centroid of a dark disc of radius `radius` about `centre`: each pixel within
// radius + 1.5 weighs (bright − luma) / (bright − dark), clamped to [0, 1]. Three rounds, each
// about the last. Returns the weight sum (the disc's visible area, px²).
double CoverageCentroid(const LumaPatch& p, double bright, double dark, double radius, Eigen::Vector2d* centre) {
  double area = 0.0;
  for (int round = 0; round < 3; ++round) {
    const double reach = radius + 1.5;
    double sw = 0.0, sx = 0.0, sy = 0.0;
    const int x0 = std::max(p.x0, static_cast<int>(std::floor(centre->x() - reach)));
    const int x1 = std::min(p.x0 + p.w - 1, static_cast<int>(std::ceil(centre->x() + reach)));
    const int y0 = std::max(p.y0, static_cast<int>(std::floor(centre->y() - reach)));
    const int y1 = std::min(p.y0 + p.h - 1, static_cast<int>(std::ceil(centre->y() + reach)));
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) {
        if (std::hypot(x + 0.5 - centre->x(), y + 0.5 - centre->y()) > reach) continue;
        const double w = std::clamp((bright - p.at(x, y)) / (bright - dark), 0.0, 1.0);
        sw += w;
        sx += w * (x + 0.5);
        sy += w * (y + 0.5);
      }
    }
    if (sw <= 0.0) return 0.0;
    *centre = Eigen::Vector2d(sx / sw, sy / sw);
    area = sw;
  }
  return area;
}

// The centre of a dark disc of known radius from the pixels no lid covers: a lid is skin, far
// brighter than the iris (`lid_level` and above), and it is the lid's edge that would pull a
// centroid toward the visible part. Over the other pixels within radius + 1.5, the coverage w
// (as CoverageCentroid) is fitted by a disc whose edge ramps over one pixel,
// D = clamp(radius + 0.5 − |p − c|, 0, 1), by Gauss–Newton on c. Pixels beside a lid pixel are
// left out too (they are part lid). The fit is pulled toward the centroid it starts from by
// kCentroidPull (coverage² per px²), so that a direction no clear pixel constrains (a small
// pupil whose one side lies beside the lid or the sclera) keeps the centroid's place instead of
// leaving the fit singular. Returns false when too few pixels remain to fit (`centre` is then the
// centroid).
constexpr double kCentroidPull = 0.05;
bool FitDiscClearOfLids(const LumaPatch& p, double bright, double dark, double lid_level, double radius,
                        Eigen::Vector2d* centre) {
  const double reach = radius + 1.5;
  const int x0 = std::max(p.x0 + 1, static_cast<int>(std::floor(centre->x() - reach - 1.0)));
  const int x1 = std::min(p.x0 + p.w - 2, static_cast<int>(std::ceil(centre->x() + reach + 1.0)));
  const int y0 = std::max(p.y0 + 1, static_cast<int>(std::floor(centre->y() - reach - 1.0)));
  const int y1 = std::min(p.y0 + p.h - 2, static_cast<int>(std::ceil(centre->y() + reach + 1.0)));
  struct Sample {
    double x, y, w;
  };
  std::vector<Sample> samples;
  bool any_lid = false;
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x) {
      if (std::hypot(x + 0.5 - centre->x(), y + 0.5 - centre->y()) > reach) continue;
      bool lid = false;
      for (int dy = -1; dy <= 1 && !lid; ++dy) {
        for (int dx = -1; dx <= 1 && !lid; ++dx) lid = p.at(x + dx, y + dy) >= lid_level;
      }
      any_lid = any_lid || lid;
      if (lid) continue;
      samples.push_back({x + 0.5, y + 0.5, std::clamp((bright - p.at(x, y)) / (bright - dark), 0.0, 1.0)});
    }
  }
  if (!any_lid) return true;  // the centroid is the fit
  if (samples.size() < 6) return false;
  const Eigen::Vector2d start = *centre;
  Eigen::Vector2d c = start;
  for (int it = 0; it < 8; ++it) {
    Eigen::Matrix2d jtj = kCentroidPull * Eigen::Matrix2d::Identity();
    Eigen::Vector2d jtr = -kCentroidPull * (c - start);
    for (const Sample& s : samples) {
      const Eigen::Vector2d d(s.x - c.x(), s.y - c.y());
      const double dist = d.norm();
      const double ramp = radius + 0.5 - dist;
      const double model = std::clamp(ramp, 0.0, 1.0);
      if (ramp > 0.0 && ramp < 1.0 && dist > 1e-9) {
        const Eigen::Vector2d j = d / dist;  // ∂model/∂c
        jtj += j * j.transpose();
        jtr += j * (s.w - model);
      }
    }
    const Eigen::Vector2d step = jtj.ldlt().solve(jtr);
    c += step.cwiseMax(-1.0).cwiseMin(1.0);
    if (step.norm() < 1e-4) break;
  }
  *centre = c;
  return c.allFinite();
}

// The share of a dark disc's upper half (above its centre's row) that shows: the coverage
// clamp((bright − Y) / (bright − dark), 0, 1) of the pixels within radius + 1, each by the part of
// it above the centre, over half the disc's area. A closing upper lid hides this half first; a lower lid the other.
double UpperHalfCoverage(const LumaPatch& p, double bright, double dark, double radius, const Eigen::Vector2d& c) {
  const double reach = radius + 1.0;
  double sum = 0.0;
  const int x0 = std::max(p.x0, static_cast<int>(std::floor(c.x() - reach)));
  const int x1 = std::min(p.x0 + p.w - 1, static_cast<int>(std::ceil(c.x() + reach)));
  const int y0 = std::max(p.y0, static_cast<int>(std::floor(c.y() - reach)));
  const int y1 = std::min(p.y0 + p.h - 1, static_cast<int>(std::floor(c.y())));
  for (int y = y0; y <= y1; ++y) {
    const double above = std::clamp(c.y() - y, 0.0, 1.0);  // the part of the row above the centre
    for (int x = x0; x <= x1; ++x) {
      if (std::hypot(x + 0.5 - c.x(), y + 0.5 - c.y()) > reach) continue;
      sum += above * std::clamp((bright - p.at(x, y)) / (bright - dark), 0.0, 1.0);
    }
  }
  return sum / (0.5 * std::numbers::pi * radius * radius);
}

double Median(std::vector<float> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

// Levels of the pixels of `p` at distances [r_in, r_out] from (cx, cy) (pixel centres).
std::vector<float> LevelsBetween(const LumaPatch& p, const Eigen::Vector2d& c, double r_in, double r_out) {
  std::vector<float> out;
  const int n = static_cast<int>(std::ceil(r_out)) + 1;
  const int cx = static_cast<int>(std::floor(c.x())), cy = static_cast<int>(std::floor(c.y()));
  for (int y = std::max(p.y0, cy - n); y <= std::min(p.y0 + p.h - 1, cy + n); ++y) {
    for (int x = std::max(p.x0, cx - n); x <= std::min(p.x0 + p.w - 1, cx + n); ++x) {
      const double d = std::hypot(x + 0.5 - c.x(), y + 0.5 - c.y());
      if (d >= r_in && d <= r_out) out.push_back(p.at(x, y));
    }
  }
  return out;
}

}  // namespace

void EyeTrackerOptions::Validate() const {
  if (!(search_radius_mm > 0.0) || !std::isfinite(search_radius_mm)) {
    throw InputError("eye tracker: search_radius_mm must be > 0");
  }
  if (!(min_iris_contrast >= 0.0) || !(min_pupil_contrast >= 0.0) || !(min_dark_iris_contrast >= 0.0)) {
    throw InputError("eye tracker: the minimum contrasts must be ≥ 0 grey levels");
  }
  if (!(min_visible_fraction >= 0.0 && min_visible_fraction <= 1.0)) {
    throw InputError("eye tracker: min_visible_fraction must be in [0, 1]");
  }
  if (!(min_lid_swing_s >= 0.0) || !std::isfinite(min_lid_swing_s)) {
    throw InputError("eye tracker: min_lid_swing_s must be ≥ 0 seconds (0: no limit)");
  }
}

PupilObservation FindPupil(const Image& image, const Eigen::Vector2d& expected_px, double search_radius_px,
                           double iris_radius_px, double pupil_radius_px, const EyeTrackerOptions& options) {
  PupilObservation out;
  if (image.empty() || !expected_px.allFinite() || !(iris_radius_px > 0.5) || !(pupil_radius_px > 0.0)) return out;
  const double reach = search_radius_px + 1.6 * iris_radius_px + 2.0;
  LumaPatch patch;
  ReadLuma(image, static_cast<int>(std::floor(expected_px.x() - reach)),
           static_cast<int>(std::floor(expected_px.y() - reach)), static_cast<int>(std::ceil(expected_px.x() + reach)),
           static_cast<int>(std::ceil(expected_px.y() + reach)), &patch);
  if (patch.w == 0 || patch.h == 0) return out;
  int ix = 0, iy = 0;
  double iris_contrast = 0.0, ring_level = 0.0;
  if (!FindIris(patch, expected_px, search_radius_px, iris_radius_px, &ix, &iy, &iris_contrast, &ring_level)) {
    return out;
  }
  out.iris_contrast = iris_contrast;
  const double lit_ring = ring_level - patch.black;  // what the light puts on the ring
  out.iris_relative_contrast = lit_ring > 0.0 ? iris_contrast / lit_ring : 0.0;
  if (iris_contrast < options.min_iris_contrast) return out;
  const Eigen::Vector2d iris_centre(ix + 0.5, iy + 0.5);

  // The iris level from the iris between the pupil and the limbus, the pupil's from the darkest
  // pixel inside; the band is taken again about the first centroid, where no pixel of it can
  // hold the pupil's or the sclera's edge.
  constexpr double pi = std::numbers::pi;
  Eigen::Vector2d centre = iris_centre;
  bool placed = true;
  const double band_in = pupil_radius_px + 0.9, band_out = std::max(band_in + 0.5, iris_radius_px - 1.0);
  double iris_level = Median(LevelsBetween(patch, iris_centre, band_in, band_out));
  std::vector<float> inner = LevelsBetween(patch, iris_centre, 0.0, pupil_radius_px + 1.0);
  const double pupil_level = inner.empty() ? iris_level : *std::min_element(inner.begin(), inner.end());
  out.pupil_to_ring = lit_ring > 0.0 ? (pupil_level - patch.black) / lit_ring : 1.0;
  if (iris_level - pupil_level >= options.min_pupil_contrast) {
    CoverageCentroid(patch, iris_level, pupil_level, pupil_radius_px, &centre);
    iris_level = Median(LevelsBetween(patch, centre, band_in, band_out));
  }
  if (iris_level - pupil_level >= options.min_pupil_contrast) {
    out.pupil_contrast = iris_level - pupil_level;
    const double area = CoverageCentroid(patch, iris_level, pupil_level, pupil_radius_px, &centre);
    out.visible_fraction = area / (pi * pupil_radius_px * pupil_radius_px);
    // Skin is brighter than the iris by more than the iris's own texture and noise.
    const double lid_level = iris_level + std::max(options.min_pupil_contrast, 0.3 * (iris_level - pupil_level));
    placed = FitDiscClearOfLids(patch, iris_level, pupil_level, lid_level, pupil_radius_px, &centre);
    out.upper_visible = UpperHalfCoverage(patch, iris_level, pupil_level, pupil_radius_px, centre);
  } else if (iris_contrast >= options.min_dark_iris_contrast) {
    // A dark iris hides its pupil: the iris is placed by its own coverage against the ring.
    centre = iris_centre;
    const double ring_level = Median(LevelsBetween(patch, iris_centre, iris_radius_px + 0.5, 1.6 * iris_radius_px));
    const double dark = Median(LevelsBetween(patch, iris_centre, 0.0, iris_radius_px - 1.0));
    const double area = CoverageCentroid(patch, ring_level, dark, iris_radius_px, &centre);
    out.visible_fraction = area / (pi * iris_radius_px * iris_radius_px);
    out.upper_visible = UpperHalfCoverage(patch, ring_level, dark, iris_radius_px, centre);
  }
  out.pixel = centre;
  out.found = placed && out.visible_fraction >= options.min_visible_fraction && centre.allFinite() &&
              (centre - iris_centre).norm() <= iris_radius_px;
  return out;
}

double OpenPupilShares::At(double yaw, double pitch) const {
  if (yaws < 1 || pitches < 1 || share.size() != static_cast<size_t>(yaws) * static_cast<size_t>(pitches) ||
      !(step > 0.0) || !std::isfinite(yaw) || !std::isfinite(pitch)) {
    return 1.0;
  }
  const double fy = std::clamp((yaw - yaw_min) / step, 0.0, yaws - 1.0);
  const double fp = std::clamp((pitch - pitch_min) / step, 0.0, pitches - 1.0);
  const int y0 = std::min(static_cast<int>(fy), yaws - 1), p0 = std::min(static_cast<int>(fp), pitches - 1);
  const int y1 = std::min(y0 + 1, yaws - 1), p1 = std::min(p0 + 1, pitches - 1);
  const double ty = fy - y0, tp = fp - p0;
  auto at = [&](int p, int y) {
    return share[static_cast<size_t>(p) * static_cast<size_t>(yaws) + static_cast<size_t>(y)];
  };
  return (1.0 - tp) * ((1.0 - ty) * at(p0, y0) + ty * at(p0, y1)) + tp * ((1.0 - ty) * at(p1, y0) + ty * at(p1, y1));
}

double CombineViewClosures(const std::vector<ViewClosure>& views) {
  double sum = 0.0;
  int showing = 0;
  for (const ViewClosure& v : views) {
    if (v.shut) continue;
    sum += v.closure;
    ++showing;
  }
  if (showing > 0) return sum / showing;
  return views.empty() ? std::nan("") : 1.0;
}

double LimitLidSwing(double previous, double measured, double dt_s, double min_swing_s) {
  if (!(dt_s > 0.0) || !(min_swing_s > 0.0) || !std::isfinite(previous)) return measured;
  const double step = dt_s / min_swing_s;
  return std::clamp(measured, previous - step, previous + step);
}

Eigen::Vector2d GazeAnglesOf(const Eigen::Vector3d& direction_in_model) {
  const Eigen::Vector3d d = direction_in_model.normalized();
  return {std::atan2(d.x(), d.z()), std::asin(std::clamp(d.y(), -1.0, 1.0))};
}

EyeTracker::EyeTracker(const StereoRig& rig, std::vector<EyeGeometry> eyes, const EyeTrackerOptions& options)
    : rig_(rig), eyes_(std::move(eyes)), options_(options) {
  options_.Validate();
  neutral_sum_.assign(eyes_.size(), Eigen::Vector3d::Zero());
  neutral_count_.assign(eyes_.size(), 0);
  neutral_pupil_sum_.assign(eyes_.size(), 0.0);
  neutral_pupil_count_.assign(eyes_.size(), 0);
  open_pupil_.assign(eyes_.size(), 1.0);
  neutral_contrast_sum_.assign(eyes_.size(), 0.0);
  open_contrast_.assign(eyes_.size(), 0.0);
}

EyeMeasurement EyeTracker::MeasureEye(const StereoFrame& frame, int e, const Eigen::Isometry3d& world_from_head) const {
  const EyeGeometry& eye = eyes_[static_cast<size_t>(e)];
  EyeMeasurement m;
  const Eigen::Vector3d centre = world_from_head * eye.centre_in_head;
  const Eigen::Vector3d forward = world_from_head.linear() * eye.ForwardInHead();
  const Eigen::Vector3d pupil0 = centre + eye.radius_mm * forward;  // the pupil at gaze 0
  // Each view: where the pupil sits at gaze 0, the sizes at the eye's depth, the search.
  const std::array<const Image*, 2> images{&frame.left.image, &frame.right.image};
  const std::array<const CameraIntrinsics*, 2> cams{&rig_.left, &rig_.right};
  const Eigen::Matrix3d right_to_world = rig_.r.transpose();
  const std::array<Eigen::Vector3d, 2> origins{Eigen::Vector3d::Zero(), -right_to_world * rig_.t};
  Eigen::Vector3d dir_sum = Eigen::Vector3d::Zero();
  int rays = 0;
  std::vector<ViewClosure> lids;
  for (int v = 0; v < 2; ++v) {
    const Eigen::Vector3d in_cam = v == 0 ? pupil0 : rig_.RightFromWorld(pupil0);
    if (!(in_cam.z() > 0.0)) continue;
    const double px_per_mm = cams[v]->k(0, 0) / in_cam.z();
    const Eigen::Vector2d expected = cams[v]->Project(in_cam);
    m.views[v] = FindPupil(*images[v], expected, options_.search_radius_mm * px_per_mm, eye.iris_radius_mm * px_per_mm,
                           eye.pupil_radius_mm * px_per_mm, options_);
    // An iris stands out of its ring (sclera and lids) about as much as at the neutral: a dark
    // disc standing out by less than 0.65 of that is a shut lid's crease or shading. Both are
    // taken relative to the ring's light, which a lamp turned down scales as it scales the
    // contrast. A light that turns shades one eye's socket, the ring darkening toward the iris,
    // while the pupil stays black: a pupil that is black against the ring shows an open eye.
    PupilObservation& seen = m.views[v];
    const bool shut = seen.iris_relative_contrast < kShutIrisContrast * open_contrast_[static_cast<size_t>(e)] &&
                      !(seen.pupil_to_ring <= kBlackPupil);
    if (shut) {
      seen.found = false;
      seen.visible_fraction = seen.upper_visible = 0.0;
    }
    // The pupil's ray met with the eyeball (the near side); a ray that misses it, at its closest.
    // A pupil that shows but could not be placed (jammed between the lids) still says roughly
    // where the eye looks, which is all its lids' reading needs.
    const bool shows = m.views[v].found || (seen.upper_visible > 0.0 && seen.pixel.allFinite());
    Eigen::Vector3d dir = forward;
    if (shows) {
      const Eigen::Vector2d n = cams[v]->Normalise(seen.pixel);
      Eigen::Vector3d d(n.x(), n.y(), 1.0);
      if (v == 1) d = right_to_world * d;
      d.normalize();
      const Eigen::Vector3d oc = centre - origins[v];
      const double along = d.dot(oc);
      const double miss2 = oc.squaredNorm() - along * along;
      const double r2 = eye.radius_mm * eye.radius_mm;
      const Eigen::Vector3d p = miss2 <= r2 ? Eigen::Vector3d(origins[v] + (along - std::sqrt(r2 - miss2)) * d)
                                            : Eigen::Vector3d(origins[v] + along * d);
      dir = (p - centre).normalized();
    }
    // The lids: from a view that sees the eye from within 60° of its front, inside the image,
    // against what the open eye shows at the gaze this view measures.
    const double margin = (options_.search_radius_mm + 2.0 * eye.iris_radius_mm) * px_per_mm;
    const bool inside = expected.x() > margin && expected.y() > margin && expected.x() < images[v]->width - margin &&
                        expected.y() < images[v]->height - margin;
    if (inside && (origins[v] - centre).normalized().dot(forward) > 0.5) {
      const Eigen::Vector2d angles = GazeAnglesOf(eye.model_from_head * (world_from_head.linear().transpose() * dir));
      const double open =
          open_pupil_[static_cast<size_t>(e)] * std::max(kLeastOpenShare, eye.open_shares.At(angles.x(), angles.y()));
      lids.push_back({1.0 - std::clamp(seen.upper_visible / open, 0.0, 1.0), shut});
    }
    if (!m.views[v].found) continue;
    dir_sum += dir;
    ++rays;
  }
  if (!lids.empty()) {
    m.closure_valid = true;
    m.closure = CombineViewClosures(lids);
  }
  if (rays == 0) return m;
  m.found = true;
  const Eigen::Vector3d dir_world = dir_sum.normalized();
  m.pupil_in_world = centre + eye.radius_mm * dir_world;
  const Eigen::Vector2d angles = GazeAnglesOf(eye.model_from_head * (world_from_head.linear().transpose() * dir_world));
  m.yaw = angles.x();
  m.pitch = angles.y();
  return m;
}

GazeMeasurement EyeTracker::Measure(const StereoFrame& frame, const Eigen::Isometry3d& world_from_head) const {
  GazeMeasurement g;
  double yaw = 0.0, pitch = 0.0;
  int found = 0;
  for (int e = 0; e < static_cast<int>(eyes_.size()); ++e) {
    g.eyes.push_back(MeasureEye(frame, e, world_from_head));
    if (g.eyes.back().found) {
      yaw += g.eyes.back().yaw;
      pitch += g.eyes.back().pitch;
      ++found;
    }
  }
  if (found > 0) {
    g.valid = true;
    g.yaw = yaw / found;
    g.pitch = pitch / found;
  }
  return g;
}

void EyeTracker::AddNeutralFrame(const StereoFrame& frame, const Eigen::Isometry3d& world_from_head) {
  const GazeMeasurement g = Measure(frame, world_from_head);
  const Eigen::Isometry3d head_from_world = world_from_head.inverse();
  for (size_t e = 0; e < eyes_.size(); ++e) {
    const EyeMeasurement& m = g.eyes[e];
    for (const PupilObservation& view : m.views) {
      if (!view.found) continue;
      neutral_pupil_sum_[e] += view.upper_visible;
      neutral_contrast_sum_[e] += view.iris_relative_contrast;
      ++neutral_pupil_count_[e];
    }
    if (!m.views[0].found || !m.views[1].found) continue;
    const TriangulatedPoint t = Triangulate(rig_, m.views[0].pixel, m.views[1].pixel);
    if (!t.valid) continue;
    neutral_sum_[e] += head_from_world * t.point_in_world;
    ++neutral_count_[e];
  }
}

std::string EyeTracker::FinishNeutral(int min_frames) {
  std::ostringstream msg;
  for (size_t e = 0; e < eyes_.size(); ++e) {
    EyeGeometry& eye = eyes_[e];
    if (neutral_count_[e] >= min_frames) {
      const Eigen::Vector3d pupil = neutral_sum_[e] / neutral_count_[e];
      eye.centre_in_head = pupil - eye.radius_mm * eye.ForwardInHead();
    } else {
      msg << (msg.tellp() > 0 ? "; " : "") << "the " << eye.name << " eye's pupil was seen by both cameras in "
          << neutral_count_[e] << " neutral frames: its centre is the face model's";
    }
    if (neutral_pupil_count_[e] >= min_frames && neutral_pupil_sum_[e] > 0.0) {
      open_pupil_[e] = neutral_pupil_sum_[e] / neutral_pupil_count_[e];
      open_contrast_[e] = neutral_contrast_sum_[e] / neutral_pupil_count_[e];
    }
    neutral_sum_[e].setZero();
    neutral_count_[e] = 0;
    neutral_pupil_sum_[e] = 0.0;
    neutral_contrast_sum_[e] = 0.0;
    neutral_pupil_count_[e] = 0;
  }
  return msg.str();
}

}  // namespace facecap
