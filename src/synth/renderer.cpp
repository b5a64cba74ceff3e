// CPU rasteriser (see renderer.h). No GPU or display is involved: every pixel is computed here.
#include "synth/renderer.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "util/error.h"

namespace facecap {
namespace {

constexpr double kNearMm = 10.0;       // geometry closer to a camera than this is not drawn
constexpr int kRimSamples = 32;        // points on a disc's rim for its image bounding box
constexpr int kDistractorSamples = 4;  // S×S sub-pixels for the wall discs
constexpr double kVisibleFraction = 0.99;
constexpr double kHiddenFraction = 0.01;

struct ProjectedVertex {
  double u, v, inv_z;
  float b, g, r;
  bool valid;
};

float Shade(const Lighting& light, const Eigen::Vector3d& normal) {
  return static_cast<float>(light.ambient + light.diffuse * std::max(0.0, normal.dot(light.to_light)));
}

// Two unit vectors spanning the plane orthogonal to unit `n`.
void PlaneBasis(const Eigen::Vector3d& n, Eigen::Vector3d* a, Eigen::Vector3d* b) {
  const Eigen::Vector3d helper = std::abs(n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  *a = n.cross(helper).normalized();
  *b = n.cross(*a);
}

// The raster's grid is K's, OpenCV's pixel convention: the buffer's pixel (x, y) has its centre
// at (x, y) there, which is facecap's pixel (x + ½, y + ½) (docs/method.md §0; the virtual
// cameras have no skew). What leaves the renderer, the stickers' truth, is in facecap's pixels.
Eigen::Vector2d RasterOf(const PinholeCamera& cam, const Eigen::Vector3d& point_in_cam) {
  return {cam.k(0, 0) * point_in_cam.x() / point_in_cam.z() + cam.k(0, 2),
          cam.k(1, 1) * point_in_cam.y() / point_in_cam.z() + cam.k(1, 2)};
}
// The ray (z = 1) through raster position (u, v).
Eigen::Vector3d RasterRay(const PinholeCamera& cam, double u, double v) {
  return {(u - cam.k(0, 2)) / cam.k(0, 0), (v - cam.k(1, 2)) / cam.k(1, 1), 1.0};
}
bool InRaster(const PinholeCamera& cam, const Eigen::Vector2d& uv) {
  return uv.x() >= -0.5 && uv.y() >= -0.5 && uv.x() < cam.width - 0.5 && uv.y() < cam.height - 0.5;
}
Eigen::Vector2d PixelOfRaster(const Eigen::Vector2d& uv) { return uv + Eigen::Vector2d(0.5, 0.5); }

struct PixelBox {
  int x0 = 0, y0 = 0, x1 = -1, y1 = -1;  // inclusive
  bool empty() const { return x1 < x0 || y1 < y0; }
};

// Pixels whose footprint may touch the image of the disc (centre, normal, radius) in the camera
// frame; `unclipped` is not limited to the image. Returns false when part lies behind the camera.
bool DiscBox(const PinholeCamera& cam, const Eigen::Vector3d& c, const Eigen::Vector3d& n, double radius,
             PixelBox* unclipped, PixelBox* clipped) {
  Eigen::Vector3d a, b;
  PlaneBasis(n, &a, &b);
  double umin = 1e300, umax = -1e300, vmin = 1e300, vmax = -1e300;
  for (int k = 0; k < kRimSamples; ++k) {
    const double phi = 2.0 * std::numbers::pi * k / kRimSamples;
    // The rim polygon lies inside the circle; the circle through it is 1/cos(π/N) larger.
    const Eigen::Vector3d p =
        c + radius / std::cos(std::numbers::pi / kRimSamples) * (std::cos(phi) * a + std::sin(phi) * b);
    if (p.z() <= kNearMm) return false;
    const Eigen::Vector2d uv = RasterOf(cam, p);
    umin = std::min(umin, uv.x());
    umax = std::max(umax, uv.x());
    vmin = std::min(vmin, uv.y());
    vmax = std::max(vmax, uv.y());
  }
  unclipped->x0 = static_cast<int>(std::floor(umin + 0.5)) - 1;
  unclipped->x1 = static_cast<int>(std::floor(umax + 0.5)) + 1;
  unclipped->y0 = static_cast<int>(std::floor(vmin + 0.5)) - 1;
  unclipped->y1 = static_cast<int>(std::floor(vmax + 0.5)) + 1;
  clipped->x0 = std::max(0, unclipped->x0);
  clipped->y0 = std::max(0, unclipped->y0);
  clipped->x1 = std::min(cam.width - 1, unclipped->x1);
  clipped->y1 = std::min(cam.height - 1, unclipped->y1);
  return true;
}

// An ellipsoid prepared for ray casting from the camera centre: a ray t·d (d.z = 1) hits where
// |o + t M d|² = 1.
struct PreparedEllipsoid {
  Eigen::Matrix3d m;       // unit-sphere-from-camera (linear part)
  Eigen::Vector3d o;       // camera centre in unit-sphere coordinates
  Eigen::Matrix3d axes_w;  // world axes (for normals)
  Eigen::Vector3d inv_semi;
  Eigen::Vector3f rgb;
  PixelBox box;
  bool whole_image = false;

  // Nearest hit distance along d (camera z, since d.z = 1), or a negative value.
  double Hit(const Eigen::Vector3d& d, Eigen::Vector3d* q) const {
    const Eigen::Vector3d dm = m * d;
    const double a = dm.squaredNorm();
    const double b = o.dot(dm);
    const double c = o.squaredNorm() - 1.0;
    const double disc = b * b - a * c;
    if (disc < 0.0) return -1.0;
    const double root = std::sqrt(disc);
    double t = (-b - root) / a;
    if (t <= kNearMm) t = (-b + root) / a;
    if (t <= kNearMm) return -1.0;
    if (q) *q = o + t * dm;
    return t;
  }
};

PreparedEllipsoid PrepareEllipsoid(const PinholeCamera& cam, const Ellipsoid& e) {
  PreparedEllipsoid p;
  const Eigen::Matrix3d cam_from_axes = cam.cam_from_world.linear() * e.axes;
  const Eigen::Vector3d centre = cam.cam_from_world * e.centre;
  p.inv_semi = e.semi_axes.cwiseInverse();
  p.m = p.inv_semi.asDiagonal() * cam_from_axes.transpose();
  p.o = p.m * (-centre);
  p.axes_w = e.axes;
  p.rgb = e.rgb;
  double umin = 1e300, umax = -1e300, vmin = 1e300, vmax = -1e300;
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector3d corner(k & 1 ? 1 : -1, k & 2 ? 1 : -1, k & 4 ? 1 : -1);
    const Eigen::Vector3d pc = centre + cam_from_axes * e.semi_axes.cwiseProduct(corner);
    if (pc.z() <= kNearMm) {
      p.whole_image = true;
      break;
    }
    const Eigen::Vector2d uv = RasterOf(cam, pc);
    umin = std::min(umin, uv.x());
    umax = std::max(umax, uv.x());
    vmin = std::min(vmin, uv.y());
    vmax = std::max(vmax, uv.y());
  }
  if (p.whole_image) {
    p.box = {0, 0, cam.width - 1, cam.height - 1};
  } else {
    p.box.x0 = std::max(0, static_cast<int>(std::floor(umin)));
    p.box.y0 = std::max(0, static_cast<int>(std::floor(vmin)));
    p.box.x1 = std::min(cam.width - 1, static_cast<int>(std::ceil(umax)));
    p.box.y1 = std::min(cam.height - 1, static_cast<int>(std::ceil(vmax)));
  }
  return p;
}

bool Overlap(const PixelBox& a, const PixelBox& b) {
  return !(a.x1 < b.x0 || b.x1 < a.x0 || a.y1 < b.y0 || b.y1 < a.y0);
}

class ViewRasteriser {
 public:
  ViewRasteriser(const PinholeCamera& cam, const Scene& scene, const RenderOptions& options, ViewBuffers* buffers)
      : cam_(cam), scene_(scene), options_(options), buf_(*buffers) {
    const size_t pixels = static_cast<size_t>(cam.width) * cam.height;
    if (buf_.width == cam.width && buf_.height == cam.height && buf_.inv_z.size() == pixels) {
      // The depth buffer is 0 outside the last foreground's region.
      const PixelRegion& d = buf_.drawn;
      for (int y = d.y0; y < d.y1; ++y) {
        std::fill_n(buf_.inv_z.begin() + static_cast<std::ptrdiff_t>(y) * cam.width + d.x0, d.x1 - d.x0, 0.0f);
      }
    } else {
      buf_.inv_z.assign(pixels, 0.0f);
    }
    buf_.width = cam.width;
    buf_.height = cam.height;
    buf_.bgr.resize(3 * pixels);
    buf_.drawn = {};
    for (const Ellipsoid& e : scene.occluders) occluders_.push_back(PrepareEllipsoid(cam, e));
  }

  void DrawWall();
  void DrawDistractors();
  void DrawMesh(const SceneMesh& mesh);
  void DrawStickers(std::vector<StickerView>* views);
  void DrawOccluders();
  void Blur(double sigma);

 private:
  float* Pixel(int x, int y) { return buf_.bgr.data() + 3 * (static_cast<size_t>(y) * buf_.width + x); }
  // Adds the inclusive box [x0, x1] × [y0, y1] (clipped to the image) to the drawn region.
  void Touch(int x0, int y0, int x1, int y1) {
    x0 = std::max(x0, 0);
    y0 = std::max(y0, 0);
    x1 = std::min(x1 + 1, buf_.width);
    y1 = std::min(y1 + 1, buf_.height);
    if (x1 <= x0 || y1 <= y0) return;
    PixelRegion& d = buf_.drawn;
    if (d.empty()) {
      d = {x0, y0, x1, y1};
    } else {
      d = {std::min(d.x0, x0), std::min(d.y0, y0), std::max(d.x1, x1), std::max(d.y1, y1)};
    }
  }
  float& InvZ(int x, int y) { return buf_.inv_z[static_cast<size_t>(y) * buf_.width + x]; }
  Eigen::Vector3f WallRgb(const Eigen::Vector3d& point_in_world) const;
  void FillTriangleFast(const ProjectedVertex& a, const ProjectedVertex& b, const ProjectedVertex& c);
  void FillTriangleReference(const ProjectedVertex& a, const ProjectedVertex& b, const ProjectedVertex& c);

  const PinholeCamera& cam_;
  const Scene& scene_;
  const RenderOptions& options_;
  ViewBuffers& buf_;
  std::vector<PreparedEllipsoid> occluders_;
  std::vector<ProjectedVertex> projected_;
};

Eigen::Vector3f ViewRasteriser::WallRgb(const Eigen::Vector3d& p) const {
  const Wall& w = scene_.wall;
  if (!w.gradient) return w.top_rgb;
  const double s = std::clamp((p.y() + w.half_height_mm) / (2.0 * w.half_height_mm), 0.0, 1.0);
  return (1.0f - static_cast<float>(s)) * w.top_rgb + static_cast<float>(s) * w.bottom_rgb;
}

void ViewRasteriser::DrawWall() {
  // The wall is unlit (a diffusely lit backdrop): its colour is the wall colour itself.
  const Eigen::Isometry3d world_from_cam = cam_.cam_from_world.inverse();
  const Eigen::Vector3d origin = world_from_cam.translation();
  const Eigen::Matrix3d rot = world_from_cam.linear();
  for (int y = 0; y < cam_.height; ++y) {
    for (int x = 0; x < cam_.width; ++x) {
      const Eigen::Vector3d dir = rot * RasterRay(cam_, x, y);
      Eigen::Vector3f rgb = scene_.wall.bottom_rgb;
      if (dir.z() > 1e-9) {
        const double t = (scene_.wall.distance_mm - origin.z()) / dir.z();
        rgb = WallRgb(origin + t * dir);
      }
      float* px = Pixel(x, y);
      px[0] = 255.0f * rgb[2];
      px[1] = 255.0f * rgb[1];
      px[2] = 255.0f * rgb[0];
    }
  }
}

void ViewRasteriser::DrawDistractors() {
  const int s = kDistractorSamples;
  for (const WallDisc& disc : scene_.distractors) {
    Eigen::Vector3d centre_w = disc.centre;
    centre_w.z() = scene_.wall.distance_mm;
    const Eigen::Vector3d c = cam_.cam_from_world * centre_w;
    const Eigen::Vector3d n = cam_.cam_from_world.linear() * Eigen::Vector3d(0, 0, -1);
    PixelBox full, box;
    if (!DiscBox(cam_, c, n, disc.radius_mm, &full, &box) || box.empty()) continue;
    const double plane = n.dot(c);
    const float b = 255.0f * disc.rgb[2], g = 255.0f * disc.rgb[1], r = 255.0f * disc.rgb[0];
    for (int y = box.y0; y <= box.y1; ++y) {
      for (int x = box.x0; x <= box.x1; ++x) {
        int hits = 0;
        for (int j = 0; j < s; ++j) {
          for (int i = 0; i < s; ++i) {
            const Eigen::Vector3d d = RasterRay(cam_, x + (i + 0.5) / s - 0.5, y + (j + 0.5) / s - 0.5);
            const double t = plane / n.dot(d);
            if ((t * d - c).squaredNorm() <= disc.radius_mm * disc.radius_mm) ++hits;
          }
        }
        if (hits == 0) continue;
        const float cov = static_cast<float>(hits) / (s * s);
        float* px = Pixel(x, y);
        px[0] += cov * (b - px[0]);
        px[1] += cov * (g - px[1]);
        px[2] += cov * (r - px[2]);
      }
    }
  }
}

void ViewRasteriser::DrawMesh(const SceneMesh& mesh) {
  const Eigen::Matrix3Xd& pos = *mesh.positions;
  const Eigen::Matrix3Xd& nrm = *mesh.normals;
  const bool per_vertex = mesh.colours && mesh.colours->cols() == pos.cols();
  const Lighting& light = scene_.lighting;
  projected_.resize(pos.cols());
  const Eigen::Matrix3d rot = cam_.cam_from_world.linear();
  const Eigen::Vector3d tr = cam_.cam_from_world.translation();
  for (Eigen::Index i = 0; i < pos.cols(); ++i) {
    ProjectedVertex& pv = projected_[i];
    const Eigen::Vector3d pc = rot * pos.col(i) + tr;
    pv.valid = pc.z() > kNearMm;
    if (!pv.valid) continue;
    pv.inv_z = 1.0 / pc.z();
    pv.u = cam_.k(0, 0) * pc.x() * pv.inv_z + cam_.k(0, 2);  // raster coordinates (RasterOf)
    pv.v = cam_.k(1, 1) * pc.y() * pv.inv_z + cam_.k(1, 2);
    const float shade = 255.0f * Shade(light, nrm.col(i));
    const Eigen::Vector3f albedo = per_vertex ? Eigen::Vector3f(mesh.colours->col(i)) : mesh.albedo;
    pv.r = shade * albedo[0] * light.colour[0];
    pv.g = shade * albedo[1] * light.colour[1];
    pv.b = shade * albedo[2] * light.colour[2];
  }
  const bool fast = options_.mode == RasterMode::kFast;
  const std::function<void()>& yield = options_.yield_point;
  int until_yield = RenderOptions::kTrianglesPerYield;
  for (const Eigen::Vector3i& t : *mesh.triangles) {
    if (yield && --until_yield == 0) {
      yield();
      until_yield = RenderOptions::kTrianglesPerYield;
    }
    const ProjectedVertex& a = projected_[t[0]];
    const ProjectedVertex& b = projected_[t[1]];
    const ProjectedVertex& c = projected_[t[2]];
    if (!a.valid || !b.valid || !c.valid) continue;
    if (fast) {
      FillTriangleFast(a, b, c);
    } else {
      FillTriangleReference(a, b, c);
    }
  }
}

// Pixel centres inside the triangle (edge functions ≥ 0), nearest 1/z wins. Model triangles are
// counter-clockwise seen from outside in a y-up frame, so front faces have negative signed area
// in the y-down image.
void ViewRasteriser::FillTriangleFast(const ProjectedVertex& a, const ProjectedVertex& b0, const ProjectedVertex& c0) {
  double area = (b0.u - a.u) * (c0.v - a.v) - (c0.u - a.u) * (b0.v - a.v);
  if (area == 0.0) return;
  if (options_.cull_back_faces && area > 0.0) return;
  const ProjectedVertex* pb = &b0;
  const ProjectedVertex* pc = &c0;
  if (area < 0.0) {
    std::swap(pb, pc);
    area = -area;
  }
  const ProjectedVertex& b = *pb;
  const ProjectedVertex& c = *pc;
  const int x0 = std::max(0, static_cast<int>(std::ceil(std::min({a.u, b.u, c.u}))));
  const int x1 = std::min(cam_.width - 1, static_cast<int>(std::floor(std::max({a.u, b.u, c.u}))));
  const int y0 = std::max(0, static_cast<int>(std::ceil(std::min({a.v, b.v, c.v}))));
  const int y1 = std::min(cam_.height - 1, static_cast<int>(std::floor(std::max({a.v, b.v, c.v}))));
  if (x1 < x0 || y1 < y0) return;
  Touch(x0, y0, x1, y1);
  // Edge function of p0→p1 at (x, y): (p1.u − p0.u)(y − p0.v) − (p1.v − p0.v)(x − p0.u).
  // w0 (edge b→c) weighs a, w1 (c→a) weighs b, w2 (a→b) weighs c.
  const double e0x = -(c.v - b.v), e0y = c.u - b.u;
  const double e1x = -(a.v - c.v), e1y = a.u - c.u;
  const double e2x = -(b.v - a.v), e2y = b.u - a.u;
  double w0_row = e0y * (y0 - b.v) + e0x * (x0 - b.u);
  double w1_row = e1y * (y0 - c.v) + e1x * (x0 - c.u);
  double w2_row = e2y * (y0 - a.v) + e2x * (x0 - a.u);
  const double inv_area = 1.0 / area;
  // Attributes are affine in the image: attr = (w0·A + w1·B + w2·C) / area.
  const double dz_dx = (e0x * a.inv_z + e1x * b.inv_z + e2x * c.inv_z) * inv_area;
  const float db_dx = static_cast<float>((e0x * a.b + e1x * b.b + e2x * c.b) * inv_area);
  const float dg_dx = static_cast<float>((e0x * a.g + e1x * b.g + e2x * c.g) * inv_area);
  const float dr_dx = static_cast<float>((e0x * a.r + e1x * b.r + e2x * c.r) * inv_area);
  for (int y = y0; y <= y1; ++y, w0_row += e0y, w1_row += e1y, w2_row += e2y) {
    double w0 = w0_row, w1 = w1_row, w2 = w2_row;
    int x = x0;
    // Skip to the first inside pixel of the row.
    while (x <= x1 && (w0 < 0.0 || w1 < 0.0 || w2 < 0.0)) {
      w0 += e0x;
      w1 += e1x;
      w2 += e2x;
      ++x;
    }
    if (x > x1) continue;
    double iz = (w0 * a.inv_z + w1 * b.inv_z + w2 * c.inv_z) * inv_area;
    float cb = static_cast<float>((w0 * a.b + w1 * b.b + w2 * c.b) * inv_area);
    float cg = static_cast<float>((w0 * a.g + w1 * b.g + w2 * c.g) * inv_area);
    float cr = static_cast<float>((w0 * a.r + w1 * b.r + w2 * c.r) * inv_area);
    float* px = Pixel(x, y);
    float* zb = &InvZ(x, y);
    for (; x <= x1 && w0 >= 0.0 && w1 >= 0.0 && w2 >= 0.0; ++x, px += 3, ++zb) {
      if (iz > *zb) {
        *zb = static_cast<float>(iz);
        px[0] = cb;
        px[1] = cg;
        px[2] = cr;
      }
      w0 += e0x;
      w1 += e1x;
      w2 += e2x;
      iz += dz_dx;
      cb += db_dx;
      cg += dg_dx;
      cr += dr_dx;
    }
  }
}

// The baseline: no culling, per-pixel barycentrics computed from scratch (same coverage rule).
void ViewRasteriser::FillTriangleReference(const ProjectedVertex& a, const ProjectedVertex& b,
                                           const ProjectedVertex& c) {
  const double area = (b.u - a.u) * (c.v - a.v) - (c.u - a.u) * (b.v - a.v);
  if (area == 0.0) return;
  const int x0 = std::max(0, static_cast<int>(std::ceil(std::min({a.u, b.u, c.u}))));
  const int x1 = std::min(cam_.width - 1, static_cast<int>(std::floor(std::max({a.u, b.u, c.u}))));
  const int y0 = std::max(0, static_cast<int>(std::ceil(std::min({a.v, b.v, c.v}))));
  const int y1 = std::min(cam_.height - 1, static_cast<int>(std::floor(std::max({a.v, b.v, c.v}))));
  Touch(x0, y0, x1, y1);
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x) {
      const double la = ((b.u - x) * (c.v - y) - (c.u - x) * (b.v - y)) / area;
      const double lb = ((c.u - x) * (a.v - y) - (a.u - x) * (c.v - y)) / area;
      const double lc = 1.0 - la - lb;
      if (la < 0.0 || lb < 0.0 || lc < 0.0) continue;
      const double iz = la * a.inv_z + lb * b.inv_z + lc * c.inv_z;
      if (iz <= InvZ(x, y)) continue;
      InvZ(x, y) = static_cast<float>(iz);
      float* px = Pixel(x, y);
      px[0] = static_cast<float>(la * a.b + lb * b.b + lc * c.b);
      px[1] = static_cast<float>(la * a.g + lb * b.g + lc * c.g);
      px[2] = static_cast<float>(la * a.r + lb * b.r + lc * c.r);
    }
  }
}

void ViewRasteriser::DrawStickers(std::vector<StickerView>* views) {
  const int s = options_.sticker_supersampling;
  const double tol = options_.sticker_depth_tolerance_mm;
  const Lighting& light = scene_.lighting;
  views->assign(scene_.stickers.size(), StickerView{});
  std::vector<const PreparedEllipsoid*> near_occluders;
  for (size_t k = 0; k < scene_.stickers.size(); ++k) {
    if (k > 0 && options_.yield_point) options_.yield_point();
    const Sticker& st = scene_.stickers[k];
    StickerView& view = (*views)[k];
    const Eigen::Vector3d c = cam_.cam_from_world * st.centre;
    const Eigen::Vector3d n = cam_.cam_from_world.linear() * st.normal;
    if (c.z() <= kNearMm) continue;  // kOutside
    const Eigen::Vector2d raster = RasterOf(cam_, c);
    view.uv = PixelOfRaster(raster);
    const bool facing = n.dot(c) < 0.0;
    view.uv_disc = facing ? ProjectedDiscCentre(cam_, st) : view.uv;
    if (!InRaster(cam_, raster)) continue;  // kOutside
    view.state = StickerVisibility::kHidden;
    PixelBox full, box;
    if (!facing || !DiscBox(cam_, c, n, st.radius_mm, &full, &box)) continue;
    near_occluders.clear();
    for (const PreparedEllipsoid& e : occluders_) {
      if (Overlap(e.box, full)) near_occluders.push_back(&e);
    }
    const float shade = 255.0f * Shade(light, st.normal);
    const float sb = shade * scene_.sticker_rgb[2] * light.colour[2];
    const float sg = shade * scene_.sticker_rgb[1] * light.colour[1];
    const float sr = shade * scene_.sticker_rgb[0] * light.colour[0];
    const double plane = n.dot(c);
    const double r2 = st.radius_mm * st.radius_mm;
    long total = 0, drawn = 0;
    double cover_w = 0.0, cover_u = 0.0, cover_v = 0.0;  // conforming: footprint centroid
    const bool conform = options_.conform_stickers;
    if (conform) {  // the footprint on curved skin can reach a little past the flat disc's box
      full.x0 -= 2;
      full.y0 -= 2;
      full.x1 += 2;
      full.y1 += 2;
    }
    if (options_.draw_stickers) Touch(full.x0, full.y0, full.x1, full.y1);
    for (int y = full.y0; y <= full.y1; ++y) {
      for (int x = full.x0; x <= full.x1; ++x) {
        const bool in_image = x >= 0 && y >= 0 && x < cam_.width && y < cam_.height;
        const float iz = in_image ? InvZ(x, y) : 0.0f;
        const double skin_z = iz > 0.0f ? 1.0 / iz : 1e300;
        int inside = 0, shown = 0;
        for (int j = 0; j < s; ++j) {
          for (int i = 0; i < s; ++i) {
            const double su = x + (i + 0.5) / s - 0.5, sv = y + (j + 0.5) / s - 0.5;
            const Eigen::Vector3d d = RasterRay(cam_, su, sv);
            const double t = plane / n.dot(d);
            const bool in_disc = t > kNearMm && (t * d - c).squaredNorm() <= r2;
            inside += in_disc;
            double depth = t;
            if (conform) {
              // A sticker printed on the skin: the visible skin point under this sub-pixel is
              // covered when its projection along the normal falls inside the disc (and it lies
              // within a radius of the disc's plane: the nose in front of a sticker is not).
              if (!in_image || !(iz > 0.0f)) continue;
              const Eigen::Vector3d q = skin_z * d - c;
              const double h = q.dot(n);
              if (std::abs(h) > st.radius_mm || (q - h * n).squaredNorm() > r2) continue;
              depth = skin_z;
              cover_w += 1.0;
              cover_u += su;
              cover_v += sv;
            } else if (!in_disc || !in_image || t > skin_z + tol) {
              continue;
            }
            bool occluded = false;
            for (const PreparedEllipsoid* e : near_occluders) {
              const double te = e->Hit(d, nullptr);
              if (te > 0.0 && te < depth) {
                occluded = true;
                break;
              }
            }
            if (!occluded) ++shown;
          }
        }
        total += inside;
        drawn += shown;
        if (shown == 0 || !options_.draw_stickers) continue;
        const float cov = static_cast<float>(shown) / (s * s);
        float* px = Pixel(x, y);
        px[0] += cov * (sb - px[0]);
        px[1] += cov * (sg - px[1]);
        px[2] += cov * (sr - px[2]);
      }
    }
    if (conform && cover_w > 0.0) view.uv_disc = PixelOfRaster(Eigen::Vector2d(cover_u / cover_w, cover_v / cover_w));
    view.visible_fraction = total > 0 ? std::min(1.0, static_cast<double>(drawn) / total) : 0.0;
    view.state = view.visible_fraction >= kVisibleFraction ? StickerVisibility::kVisible
                 : view.visible_fraction < kHiddenFraction ? StickerVisibility::kHidden
                                                           : StickerVisibility::kPartial;
  }
}

void ViewRasteriser::DrawOccluders() {
  const Lighting& light = scene_.lighting;
  for (const PreparedEllipsoid& e : occluders_) {
    if (e.box.empty()) continue;
    Touch(e.box.x0, e.box.y0, e.box.x1, e.box.y1);
    for (int y = e.box.y0; y <= e.box.y1; ++y) {
      for (int x = e.box.x0; x <= e.box.x1; ++x) {
        Eigen::Vector3d q;
        const double t = e.Hit(RasterRay(cam_, x, y), &q);
        if (t <= 0.0) continue;
        float& zb = InvZ(x, y);
        const float iz = static_cast<float>(1.0 / t);
        if (iz <= zb) continue;
        zb = iz;
        const Eigen::Vector3d normal_w = (e.axes_w * q.cwiseProduct(e.inv_semi)).normalized();
        const float shade = 255.0f * Shade(light, normal_w);
        float* px = Pixel(x, y);
        px[0] = shade * e.rgb[2] * light.colour[2];
        px[1] = shade * e.rgb[1] * light.colour[1];
        px[2] = shade * e.rgb[0] * light.colour[0];
      }
    }
  }
}

void ViewRasteriser::Blur(double sigma) {
  const int radius = static_cast<int>(std::ceil(3.0 * sigma));
  std::vector<float> kernel(2 * radius + 1);
  float sum = 0.0f;
  for (int i = -radius; i <= radius; ++i) {
    kernel[i + radius] = static_cast<float>(std::exp(-0.5 * i * i / (sigma * sigma)));
    sum += kernel[i + radius];
  }
  for (float& k : kernel) k /= sum;
  const int w = buf_.width, h = buf_.height;
  Touch(0, 0, w - 1, h - 1);
  std::vector<float> tmp(buf_.bgr.size());
  // Horizontal then vertical, borders clamped to the edge.
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      float acc[3] = {0, 0, 0};
      for (int i = -radius; i <= radius; ++i) {
        const int xs = std::clamp(x + i, 0, w - 1);
        const float* p = Pixel(xs, y);
        const float k = kernel[i + radius];
        acc[0] += k * p[0];
        acc[1] += k * p[1];
        acc[2] += k * p[2];
      }
      float* o = tmp.data() + 3 * (static_cast<size_t>(y) * w + x);
      o[0] = acc[0];
      o[1] = acc[1];
      o[2] = acc[2];
    }
  }
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      float acc[3] = {0, 0, 0};
      for (int i = -radius; i <= radius; ++i) {
        const int ys = std::clamp(y + i, 0, h - 1);
        const float* p = tmp.data() + 3 * (static_cast<size_t>(ys) * w + x);
        const float k = kernel[i + radius];
        acc[0] += k * p[0];
        acc[1] += k * p[1];
        acc[2] += k * p[2];
      }
      float* o = Pixel(x, y);
      o[0] = acc[0];
      o[1] = acc[1];
      o[2] = acc[2];
    }
  }
}

}  // namespace

const char* StickerVisibilityName(StickerVisibility v) {
  switch (v) {
    case StickerVisibility::kVisible:
      return "visible";
    case StickerVisibility::kPartial:
      return "partial";
    case StickerVisibility::kHidden:
      return "hidden";
    case StickerVisibility::kOutside:
      return "outside";
  }
  return "unknown";
}

void RenderOptions::Check() const {
  if (sticker_supersampling < 1 || sticker_supersampling > 64) {
    throw InputError("render options: sticker_supersampling must be in [1, 64]");
  }
  if (!(sticker_depth_tolerance_mm >= 0.0)) {
    throw InputError("render options: sticker_depth_tolerance_mm must be >= 0");
  }
  if (!(blur_sigma_px >= 0.0 && blur_sigma_px <= 20.0)) {
    throw InputError("render options: blur sigma must be in [0, 20] px");
  }
}

Eigen::Vector2d ProjectedDiscCentre(const PinholeCamera& camera, const Sticker& sticker) {
  const Eigen::Vector3d c = camera.cam_from_world * sticker.centre;
  const Eigen::Vector3d n = camera.cam_from_world.linear() * sticker.normal;
  Eigen::Vector3d a, b;
  PlaneBasis(n, &a, &b);
  // H maps the unit disc's plane coordinates (x, y, 1) to the image; the image conic of the unit
  // circle diag(1, 1, −1) is H⁻ᵀ diag(1, 1, −1) H⁻¹, and its centre solves Q₂ₓ₂ x = −q.
  Eigen::Matrix3d h;
  h.col(0) = sticker.radius_mm * a;
  h.col(1) = sticker.radius_mm * b;
  h.col(2) = c;
  h = camera.k * h;
  const Eigen::Matrix3d hinv = h.inverse();
  const Eigen::Matrix3d q = hinv.transpose() * Eigen::Vector3d(1, 1, -1).asDiagonal() * hinv;
  return PixelOfRaster(q.topLeftCorner<2, 2>().partialPivLu().solve(-q.topRightCorner<2, 1>()));
}

void RenderBackground(const PinholeCamera& camera, const Scene& scene, ViewBuffers* buffers) {
  const RenderOptions options;
  ViewRasteriser r(camera, scene, options, buffers);
  r.DrawWall();
  r.DrawDistractors();
  buffers->drawn = {};  // a background: nothing drawn over it
}

void RestoreBackground(const ViewBuffers& background, ViewBuffers* view) {
  const size_t pixels = static_cast<size_t>(background.width) * background.height;
  if (view->width != background.width || view->height != background.height ||
      view->bgr.size() != background.bgr.size() || view->inv_z.size() != pixels) {
    view->width = background.width;
    view->height = background.height;
    view->bgr = background.bgr;
    view->inv_z.assign(pixels, 0.0f);
    view->drawn = {};
    return;
  }
  const PixelRegion& d = view->drawn;
  for (int y = d.y0; y < d.y1; ++y) {
    const size_t at = 3 * (static_cast<size_t>(y) * background.width + d.x0);
    std::copy_n(background.bgr.begin() + static_cast<std::ptrdiff_t>(at), 3 * (d.x1 - d.x0),
                view->bgr.begin() + static_cast<std::ptrdiff_t>(at));
    std::fill_n(view->inv_z.begin() + static_cast<std::ptrdiff_t>(y) * background.width + d.x0, d.x1 - d.x0, 0.0f);
  }
  view->drawn = {};
}

void RenderForeground(const PinholeCamera& camera, const Scene& scene, const RenderOptions& options,
                      ViewBuffers* buffers, std::vector<StickerView>* stickers) {
  options.Check();
  if (buffers->width != camera.width || buffers->height != camera.height ||
      buffers->bgr.size() != 3 * static_cast<size_t>(camera.width) * camera.height) {
    throw InputError("RenderForeground: the buffers do not hold a " + std::to_string(camera.width) + "x" +
                     std::to_string(camera.height) + " background");
  }
  ViewRasteriser r(camera, scene, options, buffers);
  for (const SceneMesh& mesh : scene.meshes) r.DrawMesh(mesh);
  r.DrawStickers(stickers);
  r.DrawOccluders();
  if (options.blur_sigma_px > 0.0) r.Blur(options.blur_sigma_px);
}

void RenderView(const PinholeCamera& camera, const Scene& scene, const RenderOptions& options, ViewBuffers* buffers,
                std::vector<StickerView>* stickers) {
  RenderBackground(camera, scene, buffers);
  RenderForeground(camera, scene, options, buffers, stickers);
}

}  // namespace facecap
