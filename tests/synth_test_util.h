// Helpers shared by the synth tests: the default head, and an image-based sticker centroid.
#pragma once

#include <Eigen/Core>
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "capture/frame.h"
#include "capture/testing/test_tmp.h"
#include "muscle/face_io.h"

namespace facecap::synth_test {

inline const LoadedFace& DefaultFace() {
  static const LoadedFace face = LoadFace("default");
  return face;
}

inline std::filesystem::path TestDir(const std::string& name) {
  const char* env = std::getenv("FACECAP_TEST_TMPDIR");
  std::filesystem::path dir = std::filesystem::path(env ? env : "/tmp") / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  test_tmp::Register(dir);
  return dir;
}

// The centroid a blob detector measures from a BGR image alone: blueness β = b − k·r (k = 1 the
// plain b − r; k = skin b / skin r makes every shade of the skin's albedo β = 0, so a partly
// covered pixel's β is exactly coverage × the sticker's β, whatever the shading); a mask where
// β exceeds half-way from the local background to the blob's peak (the background is a plane
// fitted robustly to β on a ring around `guess`, since the skin is shaded); the blob's connected
// component, dilated by one pixel so partly covered edge pixels count; each pixel weighted by
// its coverage estimate clamp((β − background) / (peak − background), 0, 1). `guess` only places the
// search window; nothing of the truth enters the weights.
struct BlobCentroid {
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();
  double area = 0.0;  // Σ weights (pixels)
  bool found = false;
};

inline BlobCentroid MeasureBlueCentroid(const Image& bgr, const Eigen::Vector2d& guess, double radius_px,
                                        double red_weight = 1.0) {
  BlobCentroid out;
  const int half = static_cast<int>(std::ceil(radius_px)) + 6;
  // facecap's pixels: pixel (x, y) covers [x, x + 1) × [y, y + 1), its centre at + 0.5.
  const int cx = static_cast<int>(std::floor(guess.x())), cy = static_cast<int>(std::floor(guess.y()));
  const int x0 = std::max(0, cx - half), x1 = std::min(bgr.width - 1, cx + half);
  const int y0 = std::max(0, cy - half), y1 = std::min(bgr.height - 1, cy + half);
  const int w = x1 - x0 + 1, h = y1 - y0 + 1;
  if (w <= 0 || h <= 0) return out;
  std::vector<double> beta(static_cast<size_t>(w) * h);
  std::vector<double> ring;
  std::vector<Eigen::Vector3d> ring_xyb;  // x, y, β of the ring pixels
  double peak = -1e9;
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x) {
      const std::uint8_t* p = bgr.row(y) + 3 * x;
      const double b = static_cast<double>(p[0]) - red_weight * static_cast<double>(p[2]);
      beta[(y - y0) * w + (x - x0)] = b;
      const double d = std::hypot(x - guess.x(), y - guess.y());
      if (d > radius_px + 2.5) {
        ring.push_back(b);
        ring_xyb.emplace_back(x, y, b);
      }
      if (d <= radius_px + 1.0) peak = std::max(peak, b);
    }
  }
  if (ring.empty()) return out;
  std::nth_element(ring.begin(), ring.begin() + ring.size() / 2, ring.end());
  double bg = ring[ring.size() / 2];
  if (!(peak - bg > 20.0)) return out;
  double thr = bg + 0.5 * (peak - bg);
  // The skin under a sticker is shaded, not flat: fit a plane β = a + b·x + c·y to the ring
  // (without other stickers' pixels, then without outliers such as eye or lip edges).
  Eigen::Vector3d plane(bg, 0.0, 0.0);
  for (int pass = 0; pass < 2; ++pass) {
    Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
    Eigen::Vector3d atb = Eigen::Vector3d::Zero();
    int n = 0;
    for (const Eigen::Vector3d& p : ring_xyb) {
      if (p.z() >= thr) continue;
      const Eigen::Vector3d row(1.0, p.x() - guess.x(), p.y() - guess.y());
      const double fit = plane.dot(row);
      if (pass > 0 && std::abs(p.z() - fit) > 6.0) continue;
      ata += row * row.transpose();
      atb += row * p.z();
      ++n;
    }
    if (n < 8) break;
    plane = ata.ldlt().solve(atb);
  }
  auto background = [&](double x, double y) { return plane.dot(Eigen::Vector3d(1.0, x - guess.x(), y - guess.y())); };
  bg = plane[0];
  thr = bg + 0.5 * (peak - bg);
  // The mask's connected component (8-neighbour) nearest the guess, then dilated by one pixel.
  std::vector<char> mask(beta.size(), 0), grown(beta.size(), 0);
  int seed = -1;
  double seed_d = 1e9;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const double d = std::hypot(x + x0 - guess.x(), y + y0 - guess.y());
      if (beta[y * w + x] > thr && d < seed_d) {
        seed_d = d;
        seed = y * w + x;
      }
    }
  }
  if (seed < 0) return out;
  std::vector<int> stack = {seed};
  mask[seed] = 1;
  while (!stack.empty()) {
    const int i = stack.back();
    stack.pop_back();
    const int x = i % w, y = i / w;
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        const int xx = x + dx, yy = y + dy;
        if (xx < 0 || yy < 0 || xx >= w || yy >= h) continue;
        const int j = yy * w + xx;
        if (!mask[j] && beta[j] > thr) {
          mask[j] = 1;
          stack.push_back(j);
        }
      }
    }
  }
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      for (int dy = -1; dy <= 1 && !grown[y * w + x]; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const int xx = x + dx, yy = y + dy;
          if (xx >= 0 && yy >= 0 && xx < w && yy < h && mask[yy * w + xx]) {
            grown[y * w + x] = 1;
            break;
          }
        }
      }
    }
  }
  double sw = 0.0, sx = 0.0, sy = 0.0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (!grown[y * w + x]) continue;
      const double b0 = background(x + x0, y + y0);
      const double wt = std::clamp((beta[y * w + x] - b0) / (peak - b0), 0.0, 1.0);
      sw += wt;
      sx += wt * (x + x0 + 0.5);
      sy += wt * (y + y0 + 0.5);
    }
  }
  if (sw <= 0.0) return out;
  out.uv = Eigen::Vector2d(sx / sw, sy / sw);
  out.area = sw;
  out.found = true;
  return out;
}

}  // namespace facecap::synth_test
