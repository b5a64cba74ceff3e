#include "synth/webcam.h"

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

#include "util/csv.h"
#include "util/error.h"

namespace facecap {
namespace {

// A smooth wander in [-1, 1] (three slow sines of seeded phases, periods 7–23 s) plus a step
// process in [-1, 1] (a new seeded level about every `interval` s, reached over 0.3 s as a
// camera's control loop settles): each half of the amplitude.
double Wander(std::uint64_t seed, double t, double interval) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> phase(0.0, 2.0 * M_PI);
  double smooth = 0.0;
  for (double period : {23.0, 11.0, 7.0}) smooth += std::sin(2.0 * M_PI * t / period + phase(rng)) / 3.0;
  // Steps: level k holds over [k·interval, (k+1)·interval), its start jittered by the seed.
  const double ramp = 0.3;
  auto level = [&](std::int64_t k) {
    if (k <= 0) return 0.0;  // the controls start settled
    std::mt19937_64 r(seed ^ (0x9e3779b97f4a7c15ULL * static_cast<std::uint64_t>(k)));
    return std::uniform_real_distribution<double>(-1.0, 1.0)(r);
  };
  const double u = std::max(0.0, t) / interval;
  const auto k = static_cast<std::int64_t>(std::floor(u));
  const double into = (u - static_cast<double>(k)) * interval;
  const double s = std::min(1.0, into / ramp);
  const double step = level(k - 1) + s * (level(k) - level(k - 1));
  return 0.5 * smooth + 0.5 * step;
}

}  // namespace

double WebcamOptions::CaptureTime(int view, double t_s) const {
  if (view == 0) return t_s;
  return t_s + right_offset_ms * 1e-3 + right_drift_ppm * 1e-6 * t_s;
}

void WebcamOptions::Check() const {
  if (!(std::abs(right_offset_ms) <= 100.0)) throw InputError("synth: camera offset must be in [-100, 100] ms");
  if (!(std::abs(right_drift_ppm) <= 1000.0)) throw InputError("synth: camera drift must be in [-1000, 1000] ppm");
  if (jpeg_quality < 0 || jpeg_quality > 100) throw InputError("synth: JPEG quality must be in 1–100 (0: no JPEG)");
  if (!(exposure_wander >= 0.0 && exposure_wander <= 0.5))
    throw InputError("synth: exposure wander must be in [0, 0.5]");
  if (!(white_balance_wander >= 0.0 && white_balance_wander <= 0.5)) {
    throw InputError("synth: white-balance wander must be in [0, 0.5]");
  }
  if (!(readout_ms >= 0.0 && readout_ms <= 100.0))
    throw InputError("synth: rolling-shutter readout must be in [0, 100] ms");
  if (readout_bands < 1 || readout_bands > 480) throw InputError("synth: rolling-shutter bands must be in 1–480");
  if (!(exposure_ms >= 0.0 && exposure_ms <= 100.0)) throw InputError("synth: exposure time must be in [0, 100] ms");
  for (double r : defocus_px) {
    if (!(r >= 0.0 && r <= 10.0)) throw InputError("synth: defocus radius must be in [0, 10] px");
  }
  if (!(jump_interval_s >= 0.5 && std::isfinite(jump_interval_s))) {
    throw InputError("synth: the automatic controls' jump interval must be >= 0.5 s");
  }
}

WebcamOptions WebcamOptions::Parse(const std::string& text) {
  WebcamOptions o;
  for (const std::string& field : SplitFields(text, ',')) {
    const std::string item = Trim(field);
    if (item.empty()) continue;
    const size_t eq = item.find('=');
    const std::string key = Trim(item.substr(0, eq));
    double value = 0.0;
    if (eq == std::string::npos || !ParseDouble(Trim(item.substr(eq + 1)), &value)) {
      throw InputError("webcam effects: '" + item + "' is not KEY=NUMBER");
    }
    if (key == "right_offset_ms")
      o.right_offset_ms = value;
    else if (key == "right_drift_ppm")
      o.right_drift_ppm = value;
    else if (key == "jpeg_quality")
      o.jpeg_quality = static_cast<int>(std::lround(value));
    else if (key == "exposure_wander")
      o.exposure_wander = value;
    else if (key == "white_balance_wander")
      o.white_balance_wander = value;
    else if (key == "jump_interval_s")
      o.jump_interval_s = value;
    else if (key == "readout_ms")
      o.readout_ms = value;
    else if (key == "exposure_ms")
      o.exposure_ms = value;
    else if (key == "defocus_px")
      o.defocus_px = {value, value};
    else if (key == "defocus_left_px")
      o.defocus_px[0] = value;
    else if (key == "defocus_right_px")
      o.defocus_px[1] = value;
    else {
      throw InputError("webcam effects: unknown key '" + key +
                       "' (right_offset_ms, right_drift_ppm, jpeg_quality, exposure_wander, white_balance_wander, "
                       "jump_interval_s, readout_ms, exposure_ms, defocus_px, defocus_left_px, defocus_right_px)");
    }
  }
  o.Check();
  return o;
}

int WebcamOptions::ExposureSamples() const {
  if (exposure_ms <= 0.0) return 1;
  return 2 * static_cast<int>(std::ceil(exposure_ms / 4.0)) + 1;
}

ChannelGains AutoGains(const WebcamOptions& o, std::uint64_t seed, int view, double t_s) {
  ChannelGains g;
  if (o.exposure_wander <= 0.0 && o.white_balance_wander <= 0.0) return g;
  const std::uint64_t base = seed * 1000003ULL + 17ULL * static_cast<std::uint64_t>(view + 1);
  const double exposure = 1.0 + o.exposure_wander * Wander(base + 1, t_s, o.jump_interval_s);
  // White balance moves blue and red against green (what a camera's balance does).
  const double blue = 1.0 + o.white_balance_wander * Wander(base + 2, t_s, o.jump_interval_s);
  const double red = 1.0 + o.white_balance_wander * Wander(base + 3, t_s, o.jump_interval_s);
  g.b = exposure * blue;
  g.g = exposure;
  g.r = exposure * red;
  return g;
}

void ApplyGains(const ChannelGains& gains, Image* bgr) {
  if (bgr->format != PixelFormat::kBgr) throw InputError("ApplyGains needs a BGR image");
  if (gains.b == 1.0 && gains.g == 1.0 && gains.r == 1.0) return;
  std::uint8_t lut[3][256];
  const double k[3] = {gains.b, gains.g, gains.r};
  for (int c = 0; c < 3; ++c) {
    for (int v = 0; v < 256; ++v) lut[c][v] = static_cast<std::uint8_t>(std::clamp(std::lround(k[c] * v), 0L, 255L));
  }
  for (int y = 0; y < bgr->height; ++y) {
    std::uint8_t* p = bgr->row(y);
    for (int x = 0; x < bgr->width; ++x, p += 3) {
      p[0] = lut[0][p[0]];
      p[1] = lut[1][p[1]];
      p[2] = lut[2][p[2]];
    }
  }
}

void DefocusDisc(double radius_px, int width, int height, std::vector<float>* bgr) {
  if (radius_px <= 0.0) return;
  if (bgr->size() != 3 * static_cast<size_t>(width) * static_cast<size_t>(height))
    throw InputError("DefocusDisc: the image's size");
  // The kernel: each tap the area of its pixel inside the disc, by 8 × 8 sub-samples.
  const int h = static_cast<int>(std::ceil(radius_px - 0.5)) + 1;
  cv::Mat kernel(2 * h + 1, 2 * h + 1, CV_32F, cv::Scalar(0));
  const int sub = 8;
  for (int y = -h; y <= h; ++y) {
    for (int x = -h; x <= h; ++x) {
      int inside = 0;
      for (int j = 0; j < sub; ++j) {
        for (int i = 0; i < sub; ++i) {
          const double px = x - 0.5 + (i + 0.5) / sub, py = y - 0.5 + (j + 0.5) / sub;
          inside += px * px + py * py <= radius_px * radius_px ? 1 : 0;
        }
      }
      kernel.at<float>(y + h, x + h) = static_cast<float>(inside);
    }
  }
  kernel /= cv::sum(kernel)[0];
  cv::Mat image(height, width, CV_32FC3, bgr->data());
  cv::Mat blurred;
  cv::filter2D(image, blurred, -1, kernel, cv::Point(-1, -1), 0.0, cv::BORDER_REPLICATE);
  blurred.copyTo(image);
}

void MotionJpegRoundTrip(int quality, Image* bgr) {
  if (bgr->format != PixelFormat::kBgr) throw InputError("MotionJpegRoundTrip needs a BGR image");
  if (quality < 1 || quality > 100) throw InputError("JPEG quality must be in 1–100");
  const cv::Mat mat(bgr->height, bgr->width, CV_8UC3, bgr->data.data(), static_cast<size_t>(bgr->stride));
  std::vector<std::uint8_t> bytes;
  cv::Mat decoded;
  try {
    // libjpeg's default sampling, which OpenCV keeps: 4:2:0, as webcams send.
    if (!cv::imencode(".jpg", mat, bytes, {cv::IMWRITE_JPEG_QUALITY, quality})) {
      throw InputError("cannot encode a JPEG image");
    }
    decoded = cv::imdecode(bytes, cv::IMREAD_COLOR);
  } catch (const cv::Exception& e) {
    throw InputError(std::string("JPEG round trip failed: ") + e.what());
  }
  if (decoded.rows != bgr->height || decoded.cols != bgr->width || decoded.type() != CV_8UC3) {
    throw InputError("JPEG round trip returned another image");
  }
  for (int y = 0; y < bgr->height; ++y) std::copy_n(decoded.ptr<std::uint8_t>(y), 3 * bgr->width, bgr->row(y));
}

}  // namespace facecap
