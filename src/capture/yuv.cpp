#include "capture/yuv.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "util/error.h"

namespace facecap {
namespace {

constexpr double kKr = 0.299;
constexpr double kKb = 0.114;
constexpr double kKg = 1.0 - kKr - kKb;

// Scale of Y and of U/V per unit of the [0, 1] signal, and the Y offset, for each range.
struct RangeScale {
  double y_offset, y_scale, c_scale;
};
RangeScale ScaleOf(YuvRange range) {
  if (range == YuvRange::kStudio) return {16.0, 219.0 / 255.0, 224.0 / 255.0};
  return {0.0, 1.0, 1.0};
}

std::uint8_t ToByte(double x) { return static_cast<std::uint8_t>(std::clamp(std::lround(x), 0L, 255L)); }

}  // namespace

YuvColour RgbToYuv(double r, double g, double b, YuvRange range) {
  const RangeScale s = ScaleOf(range);
  const double y = kKr * r + kKg * g + kKb * b;
  YuvColour out;
  out.y = s.y_offset + s.y_scale * y;
  out.u = 128.0 + s.c_scale * 0.5 * (b - y) / (1.0 - kKb);
  out.v = 128.0 + s.c_scale * 0.5 * (r - y) / (1.0 - kKr);
  return out;
}

void YuvToRgb(const YuvColour& yuv, double* r, double* g, double* b, YuvRange range) {
  const RangeScale s = ScaleOf(range);
  const double y = (yuv.y - s.y_offset) / s.y_scale;
  const double pb = (yuv.u - 128.0) / s.c_scale;  // = 0.5 (b − y) / (1 − Kb)
  const double pr = (yuv.v - 128.0) / s.c_scale;
  *b = y + 2.0 * (1.0 - kKb) * pb;
  *r = y + 2.0 * (1.0 - kKr) * pr;
  *g = (y - kKr * *r - kKb * *b) / kKg;
}

void BgrToYuyv(const Image& bgr, Image* yuyv, YuvRange range) {
  if (bgr.format != PixelFormat::kBgr) {
    throw InputError("BgrToYuyv: expected a BGR image, got " + std::string(PixelFormatName(bgr.format)));
  }
  if (yuyv->format != PixelFormat::kYuyv || yuyv->width != bgr.width || yuyv->height != bgr.height) {
    *yuyv = Image(bgr.width, bgr.height, PixelFormat::kYuyv);
  }
  const RangeScale s = ScaleOf(range);
  // Fixed-point (16 fractional bits) coefficients folded with the range scale. The chroma of a
  // pair is that of its mean colour (the conversion is linear, so this equals the mean of the
  // two pixels' chroma): U = 128 + ku/2 · ((1 − Kb)(b0 + b1) − Kr(r0 + r1) − Kg(g0 + g1)).
  constexpr double kOne = 65536.0;
  const auto fix = [&](double c) { return static_cast<std::int32_t>(std::lround(c * kOne)); };
  const std::int32_t yr = fix(s.y_scale * kKr), yg = fix(s.y_scale * kKg), yb = fix(s.y_scale * kKb);
  const double ku = s.c_scale * 0.25 / (1.0 - kKb), kv = s.c_scale * 0.25 / (1.0 - kKr);
  const std::int32_t ub = fix(ku * (1.0 - kKb)), ur = fix(-ku * kKr), ug = fix(-ku * kKg);
  const std::int32_t vr = fix(kv * (1.0 - kKr)), vg = fix(-kv * kKg), vb = fix(-kv * kKb);
  const std::int32_t y_base = fix(s.y_offset) + (1 << 15);
  const std::int32_t c_base = fix(128.0) + (1 << 15);
  const auto clamp_byte = [](std::int32_t x) { return static_cast<std::uint8_t>(std::clamp(x >> 16, 0, 255)); };
  for (int y = 0; y < bgr.height; ++y) {
    const std::uint8_t* in = bgr.row(y);
    std::uint8_t* out = yuyv->row(y);
    for (int x = 0; x < bgr.width; x += 2, in += 6, out += 4) {
      const std::int32_t b0 = in[0], g0 = in[1], r0 = in[2], b1 = in[3], g1 = in[4], r1 = in[5];
      const std::int32_t bs = b0 + b1, gs = g0 + g1, rs = r0 + r1;
      out[0] = clamp_byte(y_base + yr * r0 + yg * g0 + yb * b0);
      out[1] = clamp_byte(c_base + ub * bs + ur * rs + ug * gs);
      out[2] = clamp_byte(y_base + yr * r1 + yg * g1 + yb * b1);
      out[3] = clamp_byte(c_base + vr * rs + vg * gs + vb * bs);
    }
  }
}

void YuyvToBgr(const Image& yuyv, Image* bgr, YuvRange range) {
  if (yuyv.format != PixelFormat::kYuyv && yuyv.format != PixelFormat::kUyvy) {
    throw InputError("YuyvToBgr: expected a YUYV or UYVY image, got " + std::string(PixelFormatName(yuyv.format)));
  }
  if (bgr->format != PixelFormat::kBgr || bgr->width != yuyv.width || bgr->height != yuyv.height) {
    *bgr = Image(yuyv.width, yuyv.height, PixelFormat::kBgr);
  }
  const bool uyvy = yuyv.format == PixelFormat::kUyvy;
  for (int y = 0; y < yuyv.height; ++y) {
    const std::uint8_t* in = yuyv.row(y);
    std::uint8_t* out = bgr->row(y);
    for (int x = 0; x < yuyv.width; x += 2, in += 4, out += 6) {
      const double y0 = uyvy ? in[1] : in[0], u = uyvy ? in[0] : in[1];
      const double y1 = uyvy ? in[3] : in[2], v = uyvy ? in[2] : in[3];
      for (int k = 0; k < 2; ++k) {
        double r, g, b;
        YuvToRgb({k == 0 ? y0 : y1, u, v}, &r, &g, &b, range);
        out[3 * k + 0] = ToByte(b);
        out[3 * k + 1] = ToByte(g);
        out[3 * k + 2] = ToByte(r);
      }
    }
  }
}

}  // namespace facecap
