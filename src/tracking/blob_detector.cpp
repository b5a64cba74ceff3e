#include "tracking/blob_detector.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>

#include <Eigen/Core>
#include <Eigen/Dense>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "capture/yuv.h"
#include "util/error.h"

namespace facecap {
namespace {

// Reads the (Y, U, V) of pixel x of a row in any supported format.
inline YuvSample PixelYuv(const Image& image, const std::uint8_t* row, int x) {
  switch (image.format) {
    case PixelFormat::kYuyv: {
      const std::uint8_t* m = row + static_cast<std::ptrdiff_t>(x & ~1) * 2;
      return {m[(x & 1) ? 2 : 0], m[1], m[3]};
    }
    case PixelFormat::kUyvy: {
      const std::uint8_t* m = row + static_cast<std::ptrdiff_t>(x & ~1) * 2;
      return {m[(x & 1) ? 3 : 1], m[0], m[2]};
    }
    case PixelFormat::kBgr: {
      const std::uint8_t* p = row + static_cast<std::ptrdiff_t>(x) * 3;
      return BgrToYuv(p[0], p[1], p[2]);
    }
    case PixelFormat::kGrey:
      return {row[x], 128, 128};
  }
  return {0, 128, 128};
}

int Find(std::vector<int>& parent, int a) {
  while (parent[a] != a) {
    parent[a] = parent[parent[a]];
    a = parent[a];
  }
  return a;
}

struct Stats {
  int area = 0;
  PixelRect box{1 << 30, 1 << 30, -1, -1};
  void Add(int x0, int x1, int y) {
    area += x1 - x0;
    box.x0 = std::min(box.x0, x0);
    box.x1 = std::max(box.x1, x1);
    box.y0 = std::min(box.y0, y);
    box.y1 = std::max(box.y1, y + 1);
  }
  void Merge(const Stats& o) {
    area += o.area;
    box.x0 = std::min(box.x0, o.box.x0);
    box.x1 = std::max(box.x1, o.box.x1);
    box.y0 = std::min(box.y0, o.box.y0);
    box.y1 = std::max(box.y1, o.box.y1);
  }
};

// Centroid of a component. Weighted: each pixel near the component (within two pixels of its
// mask) counts with its sticker coverage α, found by linear unmixing between the local
// background and the sticker's own colour (the mean of the component's interior): YUV is linear
// in RGB, so an anti-aliased rim pixel is c = bg + α (sticker − bg). Binary: the mask alone.
//
// Two things bias a plain unmixing, and both are handled here (measured on the synthetic
// performer at σ = 0 with head motion: the bias of lip, cheek and eye-corner stickers fell from
// 0.1–0.45 px to a few hundredths):
//  * the background is not flat — the skin is shaded, and lips or an eye border lie beside some
//    stickers — so it is a plane per channel, fitted by least squares to a ring of pixels 3–5 px
//    outside the mask, refitted once without outliers;
//  * 4:2:2 chroma is shared by each horizontal pixel pair, so chroma alone cannot place an edge
//    inside a pair (an x bias that oscillates with a period of 2 px as the sticker moves). For
//    YUYV/UYVY the pair's coverage comes from its chroma (robust to shading) and the split
//    between the two pixels from their luma difference: α = α_C ± (α_Y,even − α_Y,odd) / 2.
struct PlaneFit {
  Eigen::Matrix3d coeff = Eigen::Matrix3d::Zero();  // column c: channel c = a + b·dx + c·dy
  double cx = 0.0, cy = 0.0;
  // Written out per channel: the product with a temporary Eigen::Vector3d(1, dx, dy) went through
  // the stack with a store-forwarding stall, the costliest instruction of ROI detection.
  Eigen::Vector3d At(double x, double y) const {
    const double dx = x - cx, dy = y - cy;
    return {coeff(0, 0) + coeff(1, 0) * dx + coeff(2, 0) * dy, coeff(0, 1) + coeff(1, 1) * dx + coeff(2, 1) * dy,
            coeff(0, 2) + coeff(1, 2) * dx + coeff(2, 2) * dy};
  }
};

struct RingSample {
  float x, y;
  Eigen::Vector3d c;
};

// Least-squares plane per channel; a constant where the ring is too thin to fix a slope. The
// normal equations are accumulated as scalar sums (Eigen's per-sample 3×3 outer products cost
// several times more here, and this runs twice for every blob of every frame).
PlaneFit FitPlane(const std::vector<RingSample>& samples, const std::vector<char>& use, double cx, double cy) {
  PlaneFit f;
  f.cx = cx;
  f.cy = cy;
  double n = 0.0, sx = 0.0, sy = 0.0, sxx = 0.0, sxy = 0.0, syy = 0.0;
  double c[3] = {0.0, 0.0, 0.0}, cx_sum[3] = {0.0, 0.0, 0.0}, cy_sum[3] = {0.0, 0.0, 0.0};
  for (size_t i = 0; i < samples.size(); ++i) {
    if (!use[i]) continue;
    const double dx = samples[i].x - cx, dy = samples[i].y - cy;
    n += 1.0;
    sx += dx;
    sy += dy;
    sxx += dx * dx;
    sxy += dx * dy;
    syy += dy * dy;
    for (int k = 0; k < 3; ++k) {
      const double v = samples[i].c[k];
      c[k] += v;
      cx_sum[k] += v * dx;
      cy_sum[k] += v * dy;
    }
  }
  if (n == 0.0) return f;
  Eigen::Matrix3d ata;
  ata << n, sx, sy, sx, sxx, sxy, sy, sxy, syy;
  Eigen::Matrix3d atb;
  atb << c[0], c[1], c[2], cx_sum[0], cx_sum[1], cx_sum[2], cy_sum[0], cy_sum[1], cy_sum[2];
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(ata);
  if (n >= 8.0 && ldlt.info() == Eigen::Success && sxx > 4.0 * n && syy > 4.0 * n && ldlt.rcond() > 1e-6) {
    f.coeff = ldlt.solve(atb);
  } else {
    f.coeff.row(0) = atb.row(0) / n;
  }
  return f;
}

// The median (the element of rank size/2, as nth_element gives it) of channel k of the ring's
// 8-bit samples, by counting: O(n + 256) instead of a partial sort of doubles.
double ByteMedian(const std::vector<RingSample>& ring, int k) {
  std::array<int, 256> count{};
  for (const RingSample& r : ring) ++count[static_cast<int>(r.c[k])];
  const auto rank = static_cast<int>(ring.size() / 2);
  int seen = 0;
  for (int b = 0; b < 256; ++b) {
    seen += count[b];
    if (seen > rank) return b;
  }
  return 255;
}

// The centroid of the component's mask pixels alone (the box's centre for an empty mask).
Blob BinaryCentroid(const Stats& s, const std::vector<std::uint8_t>* mask, const PixelRect& mask_rect, Blob b) {
  double n = 0.0, sx = 0.0, sy = 0.0;
  for (int y = std::max(s.box.y0, mask_rect.y0); y < std::min(s.box.y1, mask_rect.y1); ++y) {
    for (int x = std::max(s.box.x0, mask_rect.x0); x < std::min(s.box.x1, mask_rect.x1); ++x) {
      if ((*mask)[static_cast<size_t>(y - mask_rect.y0) * mask_rect.width() + (x - mask_rect.x0)] == 0) continue;
      n += 1.0;
      sx += x + 0.5;
      sy += y + 0.5;
    }
  }
  b.x = n > 0.0 ? sx / n : 0.5 * (s.box.x0 + s.box.x1);
  b.y = n > 0.0 ? sy / n : 0.5 * (s.box.y0 + s.box.y1);
  b.weight = n;
  return b;
}

// The window the weighted centroid works in: the component's box grown by 5 px, with the
// detector's mask over it (0 outside the mask's rect) and each pixel's Chebyshev distance from
// the component's mask pixels, capped at 3 (the background ring is everything 3 px or more
// away). Its arrays are thread-local buffers, valid until the thread's next MakeWindow.
struct CentroidWindow {
  PixelRect outer;
  int ow = 0, oh = 0;
  const std::uint8_t* win = nullptr;
  const std::uint8_t* dist = nullptr;
  bool InMask(int x, int y) const {
    return x >= outer.x0 && x < outer.x1 && y >= outer.y0 && y < outer.y1 &&
           win[static_cast<size_t>(y - outer.y0) * ow + (x - outer.x0)] != 0;
  }
  int Dist(int x, int y) const { return dist[static_cast<size_t>(y - outer.y0) * ow + (x - outer.x0)]; }
};

CentroidWindow MakeWindow(const Image& image, const Stats& s, const std::vector<std::uint8_t>* mask,
                          const PixelRect& mask_rect) {
  CentroidWindow w;
  w.outer = PixelRect{s.box.x0 - 5, s.box.y0 - 5, s.box.x1 + 5, s.box.y1 + 5}.Clipped(image.width, image.height);
  const PixelRect& outer = w.outer;
  const int ow = w.ow = outer.width(), oh = w.oh = outer.height();
  thread_local std::vector<std::uint8_t> dist, win, horizontal;
  win.assign(static_cast<size_t>(ow) * oh, 0);
  // Raw pointers into the thread-local buffers, so the loops below index plain arrays rather than
  // reload each vector (byte stores may alias its internals) through the thread-local address.
  std::uint8_t* const winp = win.data();
  for (int y = std::max(outer.y0, mask_rect.y0); y < std::min(outer.y1, mask_rect.y1); ++y) {
    const std::uint8_t* m = mask->data() + static_cast<size_t>(y - mask_rect.y0) * mask_rect.width();
    std::uint8_t* row = winp + static_cast<size_t>(y - outer.y0) * ow;
    for (int x = std::max(outer.x0, mask_rect.x0); x < std::min(outer.x1, mask_rect.x1); ++x) {
      row[x - outer.x0] = m[x - mask_rect.x0] != 0;
    }
  }
  // Separable Chebyshev distance from the mask pixels inside the component's box: per row the
  // horizontal distance to the nearest seed (|dx| ≤ 2, else 3), then d = min over |dy| ≤ 2 of
  // max(|dy|, horizontal).
  horizontal.assign(static_cast<size_t>(ow) * oh, 3);
  std::uint8_t* const horizontalp = horizontal.data();
  for (int y = s.box.y0; y < s.box.y1; ++y) {
    const std::uint8_t* row = winp + static_cast<size_t>(y - outer.y0) * ow;
    std::uint8_t* h = horizontalp + static_cast<size_t>(y - outer.y0) * ow;
    for (int x = s.box.x0; x < s.box.x1; ++x) {
      if (!row[x - outer.x0]) continue;
      for (int xx = std::max(outer.x0, x - 2); xx < std::min(outer.x1, x + 3); ++xx) {
        std::uint8_t& d = h[xx - outer.x0];
        d = std::min<std::uint8_t>(d, static_cast<std::uint8_t>(std::abs(xx - x)));
      }
    }
  }
  dist.assign(static_cast<size_t>(ow) * oh, 3);
  std::uint8_t* const distp = dist.data();
  for (int y = std::max(outer.y0, s.box.y0 - 2); y < std::min(outer.y1, s.box.y1 + 2); ++y) {
    std::uint8_t* d = distp + static_cast<size_t>(y - outer.y0) * ow;
    for (int yy = std::max(s.box.y0, y - 2); yy < std::min(s.box.y1, y + 3); ++yy) {
      const auto dy = static_cast<std::uint8_t>(std::abs(yy - y));
      const std::uint8_t* h = horizontalp + static_cast<size_t>(yy - outer.y0) * ow;
      for (int i = 0; i < ow; ++i) d[i] = std::min(d[i], std::max(dy, h[i]));
    }
  }
  w.win = winp;
  w.dist = distp;
  return w;
}

// The sticker's mean colour over the interior (mask pixels whose 4-neighbours are all in the
// mask) into `sticker`, returning how many pixels it has; the background ring's pixels into
// `ring`; the interior's lumas into `interior_luma` when it is given.
int GatherInteriorAndRing(const Image& image, const CentroidWindow& w, Eigen::Vector3d* sticker,
                          std::vector<RingSample>* ring, std::vector<std::uint8_t>* interior_luma) {
  *sticker = Eigen::Vector3d::Zero();
  int n_sticker = 0;
  ring->clear();
  for (int y = w.outer.y0; y < w.outer.y1; ++y) {
    const std::uint8_t* row = image.row(y);
    const std::uint8_t* m = w.win + static_cast<size_t>(y - w.outer.y0) * w.ow;
    for (int x = w.outer.x0; x < w.outer.x1; ++x) {
      const int d = w.Dist(x, y);
      const bool here = m[x - w.outer.x0] != 0;
      const bool core = d == 0 && w.InMask(x - 1, y) && w.InMask(x + 1, y) && w.InMask(x, y - 1) && w.InMask(x, y + 1);
      if (!core && (d < 3 || here)) continue;  // neither interior nor background ring
      const YuvSample p = PixelYuv(image, row, x);
      // Scalar stores: a temporary Eigen::Vector3d here was written and re-read through the
      // stack with a store-forwarding stall (10 % of the centroid's time).
      if (core) {
        if (interior_luma) interior_luma->push_back(p.y);
        (*sticker)[0] += p.y;
        (*sticker)[1] += p.u;
        (*sticker)[2] += p.v;
        ++n_sticker;
      } else {
        RingSample& r = ring->emplace_back();
        r.x = static_cast<float>(x + 0.5);
        r.y = static_cast<float>(y + 0.5);
        r.c[0] = p.y;
        r.c[1] = p.u;
        r.c[2] = p.v;
      }
    }
  }
  if (n_sticker > 0) *sticker /= n_sticker;
  return n_sticker;
}

// The background plane under the blob, fitted to the ring: from the ring pixels of the ring's
// dominant colour (a chroma within 10 levels and a luma within 40 of the medians: skin, not lip
// or the dark mouth), then refitted once without outliers of the plane.
PlaneFit FitBackground(const std::vector<RingSample>& ring, double cx, double cy) {
  thread_local std::vector<char> use;
  use.assign(ring.size(), 1);
  {
    const double ml = ByteMedian(ring, 0), mu = ByteMedian(ring, 1), mv = ByteMedian(ring, 2);
    int kept = 0;
    for (size_t i = 0; i < ring.size(); ++i) {
      const Eigen::Vector3d& c = ring[i].c;
      const double du = c.y() - mu, dv = c.z() - mv;
      kept += use[i] = du * du + dv * dv <= 100.0 && std::abs(c.x() - ml) <= 40.0;
    }
    if (kept < 4) use.assign(ring.size(), 1);
  }
  PlaneFit bg = FitPlane(ring, use, cx, cy);
  // Each used sample's residual (largest channel), computed once for the median and the refit.
  thread_local std::vector<double> residual, r;
  residual.assign(ring.size(), 0.0);
  r.clear();
  for (size_t i = 0; i < ring.size(); ++i) {
    if (!use[i]) continue;
    residual[i] = (ring[i].c - bg.At(ring[i].x, ring[i].y)).cwiseAbs().maxCoeff();
    r.push_back(residual[i]);
  }
  std::nth_element(r.begin(), r.begin() + r.size() / 2, r.end());
  const double limit = std::max(6.0, 3.0 * 1.4826 * r[r.size() / 2]);
  thread_local std::vector<char> refit;
  refit.assign(ring.size(), 0);
  int kept = 0;
  for (size_t i = 0; i < ring.size(); ++i) kept += refit[i] = use[i] && residual[i] <= limit;
  if (kept >= 4) bg = FitPlane(ring, refit, cx, cy);
  return bg;
}

// The coverage-weighted sums of the pixels near the blob.
struct CoverageSum {
  double sw = 0.0, sx = 0.0, sy = 0.0;
  void Add(int x, int y, double w) {
    w = std::clamp(w, 0.0, 1.0);
    sw += w;
    sx += w * (x + 0.5);
    sy += w * (y + 0.5);
  }
};

// Coverage of a colour on the background→sticker line; 0 for a colour far off that line (the
// dark mouth, a lip edge, an eyelid: not a mix of this background and this sticker).
constexpr double kOffLine = 20.0;  // grey levels
double FullAlpha(const Eigen::Vector3d& sticker, const Eigen::Vector3d& c, const Eigen::Vector3d& back) {
  const Eigen::Vector3d axis = sticker - back;
  const double a = (c - back).dot(axis) / axis.squaredNorm();
  return (c - back - a * axis).norm() > kOffLine ? 0.0 : a;
}

// Decoded JPEG or video: the chroma of a sticker a few pixels wide is blurred over twice its
// size and shaped by the 8×8 blocks, while the luma keeps its edge. Luma places the sticker,
// where the chroma says one is near (a fifth of the way from the background's chroma to the
// sticker's). The sticker's luma is that of the darkest quarter of the blob's interior (the
// blurred chroma's mask reaches over the skin around it, so its mean is too light). A pixel
// much darker than the sticker is something else beside it (the lip line, the mouth, a
// shadow's edge) and counts nothing. Adds nothing when the sticker differs too little from
// the background in chroma or luma for this.
void AddLumaCoverage(const Image& image, const CentroidWindow& w, const PixelRect& support,
                     const Eigen::Vector3d& sticker, const PlaneFit& bg, double cx, double cy,
                     std::vector<std::uint8_t>* interior_luma, CoverageSum* sum) {
  constexpr double kFootprint = 0.2, kDarker = 1.5;
  const auto quarter = static_cast<std::ptrdiff_t>(std::max<std::size_t>(1, interior_luma->size() / 4));
  std::partial_sort(interior_luma->begin(), interior_luma->begin() + quarter, interior_luma->end());
  double dark = 0.0;
  for (std::ptrdiff_t i = 0; i < quarter; ++i) dark += (*interior_luma)[static_cast<std::size_t>(i)];
  dark /= static_cast<double>(quarter);
  const Eigen::Vector3d back = bg.At(cx, cy);
  const Eigen::Vector2d chroma_axis = sticker.tail<2>() - back.tail<2>();
  if (chroma_axis.squaredNorm() < 100.0 || back.x() - dark < 15.0) return;
  for (int y = support.y0; y < support.y1; ++y) {
    const std::uint8_t* row = image.row(y);
    for (int x = support.x0; x < support.x1; ++x) {
      if (w.Dist(x, y) > 2) continue;
      const YuvSample p = PixelYuv(image, row, x);
      const Eigen::Vector3d b_here = bg.At(x + 0.5, y + 0.5);
      const double a_c = (Eigen::Vector2d(p.u, p.v) - b_here.tail<2>()).dot(chroma_axis) / chroma_axis.squaredNorm();
      if (a_c < kFootprint) continue;
      const double a_y = (p.y - b_here.x()) / (dark - b_here.x());
      if (a_y <= kDarker) sum->Add(x, y, a_y);
    }
  }
}

// Each pixel's coverage by linear unmixing. Packed 4:2:2 frames: the pair's coverage from its
// shared chroma, the split between its two pixels from their luma (the comment above PlaneFit).
void AddColourCoverage(const Image& image, const CentroidWindow& w, const PixelRect& support,
                       const Eigen::Vector3d& sticker, const PlaneFit& bg, bool packed, CoverageSum* sum) {
  for (int y = support.y0; y < support.y1; ++y) {
    const std::uint8_t* row = image.row(y);
    if (!packed) {
      for (int x = support.x0; x < support.x1; ++x) {
        if (w.Dist(x, y) > 2) continue;
        const YuvSample p = PixelYuv(image, row, x);
        sum->Add(x, y, FullAlpha(sticker, Eigen::Vector3d(p.y, p.u, p.v), bg.At(x + 0.5, y + 0.5)));
      }
      continue;
    }
    for (int x = support.x0 & ~1; x < support.x1; x += 2) {
      const bool near0 = x >= w.outer.x0 && w.Dist(x, y) <= 2;
      const bool near1 = x + 1 < w.outer.x1 && w.Dist(x + 1, y) <= 2;
      if ((!near0 && !near1) || x + 1 >= image.width) continue;
      const YuvSample p0 = PixelYuv(image, row, x), p1 = PixelYuv(image, row, x + 1);
      const Eigen::Vector3d b0 = bg.At(x + 0.5, y + 0.5), b1 = bg.At(x + 1.5, y + 0.5);
      const Eigen::Vector3d bm = 0.5 * (b0 + b1);
      const Eigen::Vector2d chroma_axis = sticker.tail<2>() - bm.tail<2>();
      const double luma0 = sticker.x() - b0.x(), luma1 = sticker.x() - b1.x();
      if (chroma_axis.squaredNorm() < 100.0 || std::abs(luma0) < 15.0 || std::abs(luma1) < 15.0) {
        sum->Add(x, y, FullAlpha(sticker, Eigen::Vector3d(p0.y, p0.u, p0.v), b0));
        sum->Add(x + 1, y, FullAlpha(sticker, Eigen::Vector3d(p1.y, p1.u, p1.v), b1));
        continue;
      }
      // The pair's mean colour must be a mix of background and sticker (its chroma is the mean).
      if (FullAlpha(sticker, Eigen::Vector3d(0.5 * (p0.y + p1.y), p0.u, p0.v), bm) == 0.0 &&
          (Eigen::Vector3d(0.5 * (p0.y + p1.y), p0.u, p0.v) - bm).norm() > kOffLine) {
        continue;
      }
      const double a_c = (Eigen::Vector2d(p0.u, p0.v) - bm.tail<2>()).dot(chroma_axis) / chroma_axis.squaredNorm();
      const double half_split = 0.5 * ((p0.y - b0.x()) / luma0 - (p1.y - b1.x()) / luma1);
      sum->Add(x, y, a_c + half_split);
      sum->Add(x + 1, y, a_c - half_split);
    }
  }
}

Blob Centroid(const Image& image, const Stats& s, const std::vector<std::uint8_t>* mask, const PixelRect& mask_rect,
              bool weighted, ChromaSampling sampling) {
  Blob b;
  b.area = s.area;
  b.bbox = s.box;
  if (!weighted) return BinaryCentroid(s, mask, mask_rect, b);
  const CentroidWindow w = MakeWindow(image, s, mask, mask_rect);
  const bool packed = image.format == PixelFormat::kYuyv || image.format == PixelFormat::kUyvy;
  // The interior's luma, for the coverage of decoded frames (ChromaSampling::kHalfBoth) only.
  const bool by_luma = packed && sampling == ChromaSampling::kHalfBoth;
  thread_local std::vector<RingSample> ring;
  thread_local std::vector<std::uint8_t> interior_luma;
  interior_luma.clear();
  Eigen::Vector3d sticker;
  const int n_sticker = GatherInteriorAndRing(image, w, &sticker, &ring, by_luma ? &interior_luma : nullptr);
  if (n_sticker == 0 || ring.size() < 4) return BinaryCentroid(s, mask, mask_rect, b);
  const double cx = 0.5 * (s.box.x0 + s.box.x1), cy = 0.5 * (s.box.y0 + s.box.y1);
  const PlaneFit bg = FitBackground(ring, cx, cy);
  if ((sticker - bg.At(cx, cy)).squaredNorm() <= 400.0) {
    return BinaryCentroid(s, mask, mask_rect, b);  // colours < 20 levels apart
  }
  const PixelRect support =
      PixelRect{s.box.x0 - 2, s.box.y0 - 2, s.box.x1 + 2, s.box.y1 + 2}.Clipped(image.width, image.height);
  CoverageSum sum;
  if (by_luma) AddLumaCoverage(image, w, support, sticker, bg, cx, cy, &interior_luma, &sum);
  if (!(sum.sw > 0.0)) {
    sum = CoverageSum{};
    AddColourCoverage(image, w, support, sticker, bg, packed, &sum);
  }
  if (!(sum.sw > 0.0)) return BinaryCentroid(s, mask, mask_rect, b);
  b.x = sum.sx / sum.sw;
  b.y = sum.sy / sum.sw;
  b.weight = sum.sw;
  return b;
}

// Merges blobs closer than `distance` (pieces of one sticker), then applies the area limits.
std::vector<Blob> MergeAndFilter(std::vector<Blob> blobs, const BlobDetectorOptions& o) {
  bool merged = true;
  while (merged) {
    merged = false;
    for (size_t i = 0; i < blobs.size() && !merged; ++i) {
      for (size_t j = i + 1; j < blobs.size() && !merged; ++j) {
        if (std::hypot(blobs[i].x - blobs[j].x, blobs[i].y - blobs[j].y) >= o.merge_distance) continue;
        Blob& a = blobs[i];
        const Blob& b = blobs[j];
        const double wa = std::max(a.weight, 1e-9), wb = std::max(b.weight, 1e-9);
        a.x = (a.x * wa + b.x * wb) / (wa + wb);
        a.y = (a.y * wa + b.y * wb) / (wa + wb);
        a.weight += b.weight;
        a.area += b.area;
        a.bbox = {std::min(a.bbox.x0, b.bbox.x0), std::min(a.bbox.y0, b.bbox.y0), std::max(a.bbox.x1, b.bbox.x1),
                  std::max(a.bbox.y1, b.bbox.y1)};
        blobs.erase(blobs.begin() + static_cast<std::ptrdiff_t>(j));
        merged = true;
      }
    }
  }
  std::vector<Blob> out;
  for (const Blob& b : blobs) {
    if (b.area >= o.min_area && b.area <= o.max_area) out.push_back(b);
  }
  return out;
}

}  // namespace

PixelRect PixelRect::Clipped(int w, int h) const {
  return {std::clamp(x0, 0, w), std::clamp(y0, 0, h), std::clamp(x1, 0, w), std::clamp(y1, 0, h)};
}

void BlobDetectorOptions::Validate() const {
  if (min_area < 1 || max_area < min_area) throw InputError("blob detector: need 1 <= min_area <= max_area");
  if (!(merge_distance >= 0.0)) throw InputError("blob detector: merge_distance must be >= 0");
}

BlobDetector::BlobDetector(const ColourPredicate* predicate, const BlobDetectorOptions& options)
    : predicate_(predicate), options_(options) {
  options_.Validate();
}

std::vector<Blob> BlobDetector::Detect(const Image& image, const std::vector<PixelRect>& rois,
                                       ChromaSampling sampling) const {
  if (image.empty()) throw InputError("blob detector: empty image");
  chroma_box_ = predicate_->ChromaBounds();  // the predicate may have been retrained
  std::vector<Blob> blobs;
  if (rois.empty()) {
    DetectInRect(image, {0, 0, image.width, image.height}, sampling, &blobs);
  } else {
    // Overlapping regions (neighbouring markers) are merged into their bounding boxes first, so
    // each sticker is labelled and measured once and none is cut by another region's edge.
    std::vector<PixelRect> merged;
    for (const PixelRect& roi : rois) {
      const PixelRect r = roi.Clipped(image.width, image.height);
      if (!r.empty()) merged.push_back(r);
    }
    for (bool again = true; again;) {
      again = false;
      for (size_t i = 0; i < merged.size() && !again; ++i) {
        for (size_t j = i + 1; j < merged.size(); ++j) {
          const PixelRect& a = merged[i];
          const PixelRect& b = merged[j];
          if (a.x0 <= b.x1 && b.x0 <= a.x1 && a.y0 <= b.y1 && b.y0 <= a.y1) {
            merged[i] = {std::min(a.x0, b.x0), std::min(a.y0, b.y0), std::max(a.x1, b.x1), std::max(a.y1, b.y1)};
            merged.erase(merged.begin() + static_cast<std::ptrdiff_t>(j));
            again = true;
            break;
          }
        }
      }
    }
    for (const PixelRect& r : merged) {
      std::vector<Blob> found;
      DetectInRect(image, r, sampling, &found);
      for (const Blob& b : found) {
        const bool duplicate = std::any_of(blobs.begin(), blobs.end(),
                                           [&](const Blob& o) { return std::hypot(o.x - b.x, o.y - b.y) < 0.5; });
        if (!duplicate) blobs.push_back(b);
      }
    }
  }
  return MergeAndFilter(std::move(blobs), options_);
}

bool MedianChroma(const Image& image, const PixelRect& rect_in, std::uint8_t* u, std::uint8_t* v) {
  const PixelRect rect = rect_in.Clipped(image.width, image.height);
  if (rect.empty()) return false;
  std::array<int, 256> cu{}, cv{};
  int n = 0;
  for (int y = rect.y0; y < rect.y1; ++y) {
    const std::uint8_t* row = image.row(y);
    for (int x = rect.x0; x < rect.x1; ++x) {
      const YuvSample p = PixelYuv(image, row, x);
      ++cu[p.u];
      ++cv[p.v];
      ++n;
    }
  }
  auto median = [n](const std::array<int, 256>& c) {
    int seen = 0;
    for (int b = 0; b < 256; ++b) {
      seen += c[b];
      if (2 * seen > n) return static_cast<std::uint8_t>(b);
    }
    return static_cast<std::uint8_t>(255);
  };
  *u = median(cu);
  *v = median(cv);
  return true;
}

const Image& AsTracked(const Image& image, Image* scratch, ChromaSampling decoded, ChromaSampling* sampling) {
  if (image.format != PixelFormat::kBgr || image.width % 2 != 0) {
    *sampling = ChromaSampling::kHalfHorizontal;
    return image;
  }
  BgrToYuyv(image, scratch);
  *sampling = decoded;
  return *scratch;
}

std::vector<Blob> DetectAsTracked(const BlobDetector& detector, const Image& image, Image* scratch,
                                  ChromaSampling decoded) {
  ChromaSampling sampling = ChromaSampling::kHalfHorizontal;
  const Image& tracked = AsTracked(image, scratch, decoded, &sampling);
  return detector.Detect(tracked, {}, sampling);
}

void BlobDetector::DetectInRect(const Image& image, const PixelRect& rect, ChromaSampling sampling,
                                std::vector<Blob>* out) const {
  const int w = rect.width(), h = rect.height();
  ThresholdIntoMask(image, rect);
  const std::vector<std::uint8_t>* mask = FilterMask(w, h);
  LabelRuns(mask, w, h);
  // 4. Statistics per component.
  std::vector<int> slot(parent_.size(), -1);
  std::vector<Stats> stats;
  for (const Run& run : runs_) {
    const int root = Find(parent_, run.label);
    if (slot[root] < 0) {
      slot[root] = static_cast<int>(stats.size());
      stats.emplace_back();
    }
    stats[slot[root]].Add(rect.x0 + run.x0, rect.x0 + run.x1, rect.y0 + run.y);
  }
  for (const Stats& s : stats) {
    if (s.area > options_.max_area * 4) continue;  // far too big even after merging (a wall)
    out->push_back(Centroid(image, s, mask, rect, options_.weighted_centroid, sampling));
  }
  // Back to all zero for the next call: only the spans were written.
  for (int y = 0; y < h; ++y) {
    const auto row = static_cast<std::ptrdiff_t>(y) * w;
    if (row_hi_[y] >= 0) std::fill(raw_.begin() + row + row_lo_[y], raw_.begin() + row + row_hi_[y] + 1, 0);
    if (span_hi_[y] >= 0) std::fill(mask_.begin() + row + span_lo_[y], mask_.begin() + row + span_hi_[y] + 1, 0);
  }
}

void BlobDetector::ThresholdIntoMask(const Image& image, const PixelRect& rect) const {
  const int w = rect.width(), h = rect.height();
  const ColourPredicate& pred = *predicate_;
  // 1. Predicate straight into the mask (one pass over the pixels). `raw_` and `mask_` are all
  // zero between calls (what this call sets is cleared at its end, within the spans below), so
  // only set pixels are written. YUYV/UYVY: four macropixels at a time are first tested against
  // the predicate's (U, V) box with SSE2 (most pixels of a face fail it), then the chroma cell is
  // looked up once per pixel pair and the luma window tested only where the chroma passes. The
  // mask is sparse, so each row's first and last set pixel are kept: the median and the
  // labeller visit only those spans.
  raw_.resize(static_cast<size_t>(w) * h);
  row_lo_.assign(static_cast<size_t>(h), w);
  row_hi_.assign(static_cast<size_t>(h), -1);
  const bool packed = image.format == PixelFormat::kYuyv || image.format == PixelFormat::kUyvy;
  const ColourPredicate::ChromaBox box = chroma_box_;
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* row = image.row(rect.y0 + y);
    std::uint8_t* m = raw_.data() + static_cast<size_t>(y) * w;
    int lo = w, hi = -1;
    if (packed) {
      const int yo = image.format == PixelFormat::kYuyv ? 0 : 1;  // offset of Y0 in a macropixel
      const int uo = image.format == PixelFormat::kYuyv ? 1 : 0;
      // Macropixel j holds image pixels 2j and 2j + 1; those inside the rect are tested.
      auto test_pair = [&](int j) {
        const int offset = 4 * j;  // an int offset (a row is far below 2³¹ bytes), as the loop wants it
        const std::uint8_t* mp = row + offset;
        const std::uint8_t u = mp[uo], v = mp[uo + 2];
        if (u < box.u_min || u > box.u_max || v < box.v_min || v > box.v_max || !pred.TestChroma(u, v)) return;
        for (int k = 0; k < 2; ++k) {
          const int x = 2 * j + k - rect.x0;
          if (x < 0 || x >= w || !pred.TestLuma(mp[yo + 2 * k])) continue;
          m[x] = 1;
          lo = std::min(lo, x);
          hi = std::max(hi, x);
        }
      };
      int j = rect.x0 >> 1;
      const int j_end = (rect.x1 + 1) >> 1;  // one past the last macropixel touching the rect
#if defined(__SSE2__)
      {
        // Per byte of a macropixel: U and V within the box, Y anything.
        alignas(16) std::uint8_t lo_bytes[16], hi_bytes[16];
        for (int b = 0; b < 16; ++b) {
          const int c = (b - uo) & 3;  // 0: U, 2: V, odd: Y
          lo_bytes[b] = c == 0 ? box.u_min : c == 2 ? box.v_min : 0;
          hi_bytes[b] = c == 0 ? box.u_max : c == 2 ? box.v_max : 255;
        }
        const __m128i lo_v = _mm_load_si128(reinterpret_cast<const __m128i*>(lo_bytes));
        const __m128i hi_v = _mm_load_si128(reinterpret_cast<const __m128i*>(hi_bytes));
        const __m128i ones = _mm_set1_epi32(-1);
        for (; j + 4 <= j_end; j += 4) {
          const __m128i px =
              _mm_loadu_si128(reinterpret_cast<const __m128i*>(row + 4 * static_cast<std::ptrdiff_t>(j)));
          const __m128i in =
              _mm_and_si128(_mm_cmpeq_epi8(_mm_max_epu8(px, lo_v), px), _mm_cmpeq_epi8(_mm_min_epu8(px, hi_v), px));
          int bits = _mm_movemask_ps(_mm_castsi128_ps(_mm_cmpeq_epi32(in, ones)));
          while (bits) {
            const int k = __builtin_ctz(static_cast<unsigned>(bits));
            test_pair(j + k);
            bits &= bits - 1;
          }
        }
      }
#endif
      for (; j < j_end; ++j) test_pair(j);
    } else {
      for (int x = 0; x < w; ++x) {
        const YuvSample p = PixelYuv(image, row, rect.x0 + x);
        if (!pred.Test(p.y, p.u, p.v)) continue;
        m[x] = 1;
        lo = std::min(lo, x);
        hi = x;
      }
    }
    row_lo_[y] = lo;
    row_hi_[y] = hi;
  }
}

const std::vector<std::uint8_t>* BlobDetector::FilterMask(int w, int h) const {
  // 2. 3×3 median of a binary mask = at least 5 of the 9 set (borders: of those present), only
  // within a pixel of the set spans of the row and its neighbours.
  const std::vector<std::uint8_t>* mask = &raw_;
  mask_.resize(raw_.size());
  if (options_.median) {
    for (int y = 0; y < h; ++y) {
      const int ya = std::max(0, y - 1), yb = std::min(h - 1, y + 1);
      int lo = w, hi = -1;
      for (int yy = ya; yy <= yb; ++yy) {
        lo = std::min(lo, row_lo_[yy]);
        hi = std::max(hi, row_hi_[yy]);
      }
      if (hi < 0) continue;
      lo = std::max(0, lo - 1);
      hi = std::min(w - 1, hi + 1);
      const int rows = yb - ya + 1;
      std::uint8_t* m = mask_.data() + static_cast<size_t>(y) * w;
      auto column = [&](int x) {
        int c = 0;
        for (int yy = ya; yy <= yb; ++yy) c += raw_[static_cast<size_t>(yy) * w + x];
        return c;
      };
      // Sliding window of three column sums.
      int left = lo > 0 ? column(lo - 1) : 0, centre = column(lo);
      for (int x = lo; x <= hi; ++x) {
        const int right = x + 1 < w ? column(x + 1) : 0;
        const int n = rows * ((x > 0) + 1 + (x + 1 < w));
        m[x] = 2 * (left + centre + right) > n ? 1 : 0;
        left = centre;
        centre = right;
      }
    }
    mask = &mask_;
    // The spans of the filtered mask (within those of the raw mask's neighbourhood).
    for (int y = 0; y < h; ++y) {
      const int ya = std::max(0, y - 1), yb = std::min(h - 1, y + 1);
      int lo = w, hi = -1;
      for (int yy = ya; yy <= yb; ++yy) {
        lo = std::min(lo, row_lo_[yy]);
        hi = std::max(hi, row_hi_[yy]);
      }
      span_lo_.resize(static_cast<size_t>(h));
      span_hi_.resize(static_cast<size_t>(h));
      span_lo_[y] = std::max(0, lo - 1);
      span_hi_[y] = hi < 0 ? -1 : std::min(w - 1, hi + 1);
    }
  } else {
    for (int y = 0; y < h; ++y) {
      const int lo = row_lo_[y], hi = row_hi_[y];
      if (hi >= 0) {
        std::copy(raw_.begin() + static_cast<std::ptrdiff_t>(y) * w + lo,
                  raw_.begin() + static_cast<std::ptrdiff_t>(y) * w + hi + 1,
                  mask_.begin() + static_cast<std::ptrdiff_t>(y) * w + lo);
      }
    }
    mask = &mask_;
    span_lo_ = row_lo_;
    span_hi_ = row_hi_;
  }
  return mask;
}

void BlobDetector::LabelRuns(const std::vector<std::uint8_t>* mask, int w, int h) const {
  // 3. Runs, 8-connected union-find between consecutive rows.
  runs_.clear();
  parent_.clear();
  size_t prev_begin = 0, prev_end = 0;
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* m = mask->data() + static_cast<size_t>(y) * w;
    const size_t row_begin = runs_.size();
    int x = span_lo_[y];
    const int x_end = span_hi_[y] + 1;
    while (x < x_end) {
      while (x < x_end && !m[x]) ++x;
      if (x >= x_end) break;
      const int x0 = x;
      while (x < x_end && m[x]) ++x;
      const int label = static_cast<int>(parent_.size());
      parent_.push_back(label);
      runs_.push_back({x0, x, y, label});
    }
    size_t p = prev_begin;
    for (size_t r = row_begin; r < runs_.size(); ++r) {
      while (p < prev_end && runs_[p].x1 < runs_[r].x0) ++p;  // ends left of r (8-connected: x1 ≥ x0)
      for (size_t q = p; q < prev_end && runs_[q].x0 <= runs_[r].x1; ++q) {
        const int a = Find(parent_, runs_[q].label), b = Find(parent_, runs_[r].label);
        if (a != b) parent_[std::max(a, b)] = std::min(a, b);
      }
    }
    prev_begin = row_begin;
    prev_end = runs_.size();
  }
}

}  // namespace facecap
