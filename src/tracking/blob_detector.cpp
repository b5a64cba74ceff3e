#include "tracking/blob_detector.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <Eigen/Core>

#include "util/error.h"

namespace facecap {
namespace {

// Reads the (Y, U, V) of pixel x of a row in any supported format.
inline YuvSample PixelYuv(const Image& image, const std::uint8_t* row, int x) {
  switch (image.format) {
    case PixelFormat::kYuyv: {
      const std::uint8_t* m = row + (x & ~1) * 2;
      return {m[(x & 1) ? 2 : 0], m[1], m[3]};
    }
    case PixelFormat::kUyvy: {
      const std::uint8_t* m = row + (x & ~1) * 2;
      return {m[(x & 1) ? 3 : 1], m[0], m[2]};
    }
    case PixelFormat::kBgr: {
      const std::uint8_t* p = row + x * 3;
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

// Centroid of a component. Weighted: each pixel of the box grown by one pixel counts with its
// sticker coverage α, found by linear unmixing of its (Y, U, V) between the local background
// (the ring two pixels outside the box) and the sticker's own colour (the component's mean):
// YUV is linear in RGB, so an anti-aliased rim pixel c = bg + α (sticker − bg). This keeps the
// centroid unbiased to a few hundredths of a pixel. Binary: the mask alone.
// (Unmixing on the full-resolution luma alone was tried against 4:2:2 chroma sharing: on
// synthetic sessions it came out slightly worse, shading across the sticker biasing it.)
Blob Centroid(const Image& image, const Stats& s, const std::vector<std::uint8_t>* mask,
              const PixelRect& mask_rect, bool weighted) {
  Blob b;
  b.area = s.area;
  b.bbox = s.box;
  auto in_mask = [&](int x, int y) {
    return x >= mask_rect.x0 && x < mask_rect.x1 && y >= mask_rect.y0 && y < mask_rect.y1 &&
           (*mask)[static_cast<size_t>(y - mask_rect.y0) * mask_rect.width() + (x - mask_rect.x0)] != 0;
  };
  const PixelRect inner = PixelRect{s.box.x0 - 1, s.box.y0 - 1, s.box.x1 + 1, s.box.y1 + 1}
                              .Clipped(image.width, image.height);
  Eigen::Vector3d sticker = Eigen::Vector3d::Zero(), background = Eigen::Vector3d::Zero();
  int n_sticker = 0, n_background = 0;
  if (weighted) {
    const PixelRect outer = PixelRect{s.box.x0 - 2, s.box.y0 - 2, s.box.x1 + 2, s.box.y1 + 2}
                                .Clipped(image.width, image.height);
    for (int y = outer.y0; y < outer.y1; ++y) {
      const std::uint8_t* row = image.row(y);
      for (int x = outer.x0; x < outer.x1; ++x) {
        const bool ring = x < inner.x0 || x >= inner.x1 || y < inner.y0 || y >= inner.y1;
        const bool core = !ring && in_mask(x, y) && in_mask(x - 1, y) && in_mask(x + 1, y) &&
                          in_mask(x, y - 1) && in_mask(x, y + 1);
        if (!ring && !core) continue;
        const YuvSample p = PixelYuv(image, row, x);
        const Eigen::Vector3d c(p.y, p.u, p.v);
        if (ring) {
          background += c;
          ++n_background;
        } else {
          sticker += c;
          ++n_sticker;
        }
      }
    }
  }
  const bool unmix = weighted && n_sticker > 0 && n_background > 0;
  Eigen::Vector3d axis = Eigen::Vector3d::Zero();
  double axis2 = 0.0;
  if (unmix) {
    sticker /= n_sticker;
    background /= n_background;
    axis = sticker - background;
    axis2 = axis.squaredNorm();
  }
  const bool use_alpha = unmix && axis2 > 400.0;  // colours at least 20 levels apart
  double sw = 0.0, sx = 0.0, sy = 0.0;
  for (int y = inner.y0; y < inner.y1; ++y) {
    const std::uint8_t* row = image.row(y);
    for (int x = inner.x0; x < inner.x1; ++x) {
      double w;
      if (use_alpha) {
        const YuvSample p = PixelYuv(image, row, x);
        const Eigen::Vector3d c(p.y, p.u, p.v);
        w = std::clamp((c - background).dot(axis) / axis2, 0.0, 1.0);
      } else {
        w = in_mask(x, y) ? 1.0 : 0.0;
      }
      sw += w;
      sx += w * (x + 0.5);
      sy += w * (y + 0.5);
    }
  }
  if (sw > 0.0) {
    b.x = sx / sw;
    b.y = sy / sw;
  } else {
    b.x = 0.5 * (s.box.x0 + s.box.x1);
    b.y = 0.5 * (s.box.y0 + s.box.y1);
  }
  b.weight = sw;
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
        a.bbox = {std::min(a.bbox.x0, b.bbox.x0), std::min(a.bbox.y0, b.bbox.y0),
                  std::max(a.bbox.x1, b.bbox.x1), std::max(a.bbox.y1, b.bbox.y1)};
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

std::vector<Blob> BlobDetector::Detect(const Image& image, const std::vector<PixelRect>& rois) const {
  if (image.empty()) throw InputError("blob detector: empty image");
  std::vector<Blob> blobs;
  if (rois.empty()) {
    DetectInRect(image, {0, 0, image.width, image.height}, &blobs);
  } else {
    for (const PixelRect& roi : rois) {
      const PixelRect r = roi.Clipped(image.width, image.height);
      if (r.empty()) continue;
      std::vector<Blob> found;
      DetectInRect(image, r, &found);
      for (const Blob& b : found) {
        const bool duplicate = std::any_of(blobs.begin(), blobs.end(), [&](const Blob& o) {
          return std::hypot(o.x - b.x, o.y - b.y) < 0.5;
        });
        if (!duplicate) blobs.push_back(b);
      }
    }
  }
  return MergeAndFilter(std::move(blobs), options_);
}

void BlobDetector::DetectInRect(const Image& image, const PixelRect& rect,
                                std::vector<Blob>* out) const {
  const int w = rect.width(), h = rect.height();
  const ColourPredicate& pred = *predicate_;
  // 1. Predicate straight into the mask (one pass over the pixels).
  raw_.assign(static_cast<size_t>(w) * h, 0);
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* row = image.row(rect.y0 + y);
    std::uint8_t* m = raw_.data() + static_cast<size_t>(y) * w;
    if (image.format == PixelFormat::kYuyv || image.format == PixelFormat::kUyvy) {
      const bool yuyv = image.format == PixelFormat::kYuyv;
      for (int x = 0; x < w; ++x) {
        const int ix = rect.x0 + x;
        const std::uint8_t* mp = row + (ix & ~1) * 2;
        const std::uint8_t u = yuyv ? mp[1] : mp[0];
        const std::uint8_t v = yuyv ? mp[3] : mp[2];
        const std::uint8_t luma = yuyv ? mp[(ix & 1) ? 2 : 0] : mp[(ix & 1) ? 3 : 1];
        m[x] = pred.Test(luma, u, v);
      }
    } else {
      for (int x = 0; x < w; ++x) {
        const YuvSample p = PixelYuv(image, row, rect.x0 + x);
        m[x] = pred.Test(p.y, p.u, p.v);
      }
    }
  }
  // 2. 3×3 median of a binary mask = at least 5 of the 9 set (borders: of those present).
  const std::vector<std::uint8_t>* mask = &raw_;
  if (options_.median) {
    mask_.assign(raw_.size(), 0);
    std::vector<int> col(static_cast<size_t>(w));
    for (int y = 0; y < h; ++y) {
      const int ya = std::max(0, y - 1), yb = std::min(h - 1, y + 1);
      const int rows = yb - ya + 1;
      for (int x = 0; x < w; ++x) {
        int s = 0;
        for (int yy = ya; yy <= yb; ++yy) s += raw_[static_cast<size_t>(yy) * w + x];
        col[x] = s;
      }
      std::uint8_t* m = mask_.data() + static_cast<size_t>(y) * w;
      for (int x = 0; x < w; ++x) {
        const int xa = std::max(0, x - 1), xb = std::min(w - 1, x + 1);
        int s = 0;
        for (int xx = xa; xx <= xb; ++xx) s += col[xx];
        const int n = rows * (xb - xa + 1);
        m[x] = 2 * s > n ? 1 : 0;
      }
    }
    mask = &mask_;
  } else {
    mask_ = raw_;
  }
  // 3. Runs, 8-connected union-find between consecutive rows.
  runs_.clear();
  parent_.clear();
  size_t prev_begin = 0, prev_end = 0;
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* m = mask->data() + static_cast<size_t>(y) * w;
    const size_t row_begin = runs_.size();
    int x = 0;
    while (x < w) {
      while (x < w && !m[x]) ++x;
      if (x >= w) break;
      const int x0 = x;
      while (x < w && m[x]) ++x;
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
    out->push_back(Centroid(image, s, mask, rect, options_.weighted_centroid));
  }
}

}  // namespace facecap
