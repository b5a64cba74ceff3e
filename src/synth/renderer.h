// The synthetic performer's renderer: a hand-written CPU rasteriser (no GPU, no display, no
// OpenGL) that draws one camera view of a scene in world coordinates (mm, the rig's frame):
//   wall (plain or vertical gradient, a plane facing the rig) → blue distractor discs on it →
//   skin and eyeball triangles (z-buffer, Gouraud-shaded Lambert + ambient) → marker stickers →
//   occluder ellipsoids (a passing hand) → optional Gaussian blur.
// Output is a float BGR buffer (0–255 scale) and, per marker sticker, its ground truth in this
// view. Deterministic: no threads, no randomness (noise is added later, seeded).
//
// Stickers are flat discs (centre, unit normal, radius) rendered by supersampling: every pixel of
// the disc's image bounding box is split into S×S sub-pixels on a regular grid (symmetric about
// the pixel centre), each sub-pixel ray is intersected with the disc's plane, and the pixel's
// colour is the coverage-weighted blend of sticker and what lies beneath. The coverage-weighted
// centroid is therefore the disc image's area centroid up to the sub-pixel quantisation. The
// area centroid of a projected disc is the centre of its image ellipse (a circle projects to an
// ellipse, which is centrally symmetric), which is *not* exactly the projection of the disc's
// centre under perspective; both are reported: `uv` (projected centre, what triangulation
// recovers) and `uv_disc` (image-ellipse centre, what an ideal blob centroid measures). For an
// 8 mm sticker at 1 m they differ by ≲ 0.01 px. Stickers can instead conform to the skin
// (RenderOptions::conform_stickers): the same supersampling, with the coverage test made on the
// visible skin point under each sub-pixel.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <functional>
#include <vector>

#include "synth/stereo_rig.h"

namespace facecap {

// Lambert + ambient, colours linear in [0, 1] on the 8-bit scale: a surface of albedo a with unit
// normal n is drawn as 255 · a ⊙ colour · (ambient + diffuse · max(0, n·l)).
struct Lighting {
  Eigen::Vector3d to_light = Eigen::Vector3d(-0.3, -0.5, -1.0).normalized();  // world, unit
  double ambient = 0.35;
  double diffuse = 0.7;
  Eigen::Vector3f colour = Eigen::Vector3f::Ones();  // RGB
};

// A wall parallel to the left camera's image plane at `distance_mm`; with `gradient` its RGB
// goes from `top_rgb` at world y = −half_height_mm to `bottom_rgb` at +half_height_mm.
struct Wall {
  double distance_mm = 2000.0;
  bool gradient = true;
  Eigen::Vector3f top_rgb = Eigen::Vector3f(0.78f, 0.80f, 0.76f);
  Eigen::Vector3f bottom_rgb = Eigen::Vector3f(0.45f, 0.47f, 0.46f);
  double half_height_mm = 900.0;
};

// A flat disc on the wall (a blue object in the background), facing the rig.
struct WallDisc {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  // world; its z is replaced by the wall's
  double radius_mm = 10.0;
  Eigen::Vector3f rgb = Eigen::Vector3f(0.12f, 0.24f, 0.78f);
};

// An ellipsoid (a hand, a finger): centre, axes (columns of `axes`, a rotation), semi-axes.
struct Ellipsoid {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();
  Eigen::Vector3d semi_axes = Eigen::Vector3d::Ones();
  Eigen::Vector3f rgb = Eigen::Vector3f(0.87f, 0.69f, 0.58f);
};

// A coloured, lit triangle mesh in world coordinates. Per-vertex albedo when `colours` has the
// vertices' count of columns, else the uniform `albedo`.
struct SceneMesh {
  const Eigen::Matrix3Xd* positions = nullptr;  // world, mm (not owned)
  const Eigen::Matrix3Xd* normals = nullptr;    // world, unit (not owned)
  const std::vector<Eigen::Vector3i>* triangles = nullptr;
  const Eigen::Matrix3Xf* colours = nullptr;  // optional per-vertex albedo (not owned)
  Eigen::Vector3f albedo = Eigen::Vector3f(0.87f, 0.69f, 0.58f);
};

struct Sticker {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();   // world, mm
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // world, unit, out of the skin
  double radius_mm = 4.0;
};

struct Scene {
  Lighting lighting;
  Wall wall;
  std::vector<WallDisc> distractors;
  std::vector<SceneMesh> meshes;  // skin, eyes…
  std::vector<Sticker> stickers;
  Eigen::Vector3f sticker_rgb = Eigen::Vector3f(30.f, 60.f, 200.f) / 255.f;
  std::vector<Ellipsoid> occluders;
};

enum class StickerVisibility : std::uint8_t {
  kVisible,  // ≥ 99 % of the disc's image drawn
  kPartial,  // partly hidden (by the skin, an occluder or the image border)
  kHidden,   // < 1 % drawn, or seen from behind
  kOutside,  // centre outside the image or behind the camera
};
const char* StickerVisibilityName(StickerVisibility v);

// Pixels are facecap's (centres at integer + 0.5), as the tracker's.
struct StickerView {
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();  // projection of the disc centre
  // Area centroid of its image (flat disc: the image ellipse's centre; conforming sticker: the
  // centroid of its footprint on the visible skin, the hand ignored).
  Eigen::Vector2d uv_disc = Eigen::Vector2d::Zero();
  double visible_fraction = 0.0;  // drawn / unoccluded coverage
  StickerVisibility state = StickerVisibility::kOutside;
};

enum class RasterMode : std::uint8_t {
  kFast,       // bounding boxes clipped to the image, back-face culling, incremental edges
  kReference,  // the baseline: every triangle, per-pixel barycentrics from scratch, no culling
};

struct RenderOptions {
  int sticker_supersampling = 8;            // S: S×S sub-pixels per sticker pixel
  double sticker_depth_tolerance_mm = 3.0;  // flat stickers show through skin this close behind it
  // Stickers follow the skin (a real paper sticker bends to the face): the skin point seen at a
  // sub-pixel is covered when its projection along the sticker's normal lies inside the disc.
  // false: rigid flat discs, which in a concave spot (the philtrum) sink into the skin at their
  // rim and in a convex one stand off it. Measured on `synth --performance all --noise 2
  // --head-motion on --seed 1`: conforming stickers give mesh_rmse 0.57 mm against 0.61 but
  // marker_rmse 2.0 mm against 1.8 — a sticker wrapped round a lip has its image centroid up to
  // 1.3 px from the projection of its centre vertex, differently in each view — so flat stays the
  // default.
  bool conform_stickers = false;
  bool cull_back_faces = true;  // needs outward (counter-clockwise) winding
  bool draw_stickers = true;    // false: a clean plate (sticker truth still computed)
  double blur_sigma_px = 0.0;   // Gaussian blur of the finished view (0 = none)
  RasterMode mode = RasterMode::kFast;
  // Called between chunks of a view's rendering: after every kTrianglesPerYield triangles of
  // each mesh (culled ones count), before each sticker but the first, and (by
  // SyntheticPerformer) before and after each view. Empty: not called. The GUI's live demo
  // passes sched_yield: a thread of the viewport or of the X server that the kernel queued
  // behind the camera's thread then runs at the next yield point rather than at the
  // scheduler's next tick, 4 ms later on the 2-core machine of docs/performance.md "Frame-to-face latency",
  // while the other core may sit idle. A camera is hardware and holds up none of the
  // threads its frames are shown with; the synthetic one should hold them up as little as it can.
  std::function<void()> yield_point;
  static constexpr int kTrianglesPerYield = 512;

  void Check() const;
};

// A pixel rectangle, half-open: [x0, x1) × [y0, y1).
struct PixelRegion {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  bool empty() const { return x1 <= x0 || y1 <= y0; }
};

// Float BGR image (0–255 scale) with its inverse-depth buffer.
struct ViewBuffers {
  int width = 0;
  int height = 0;
  std::vector<float> bgr;    // 3 × width × height
  std::vector<float> inv_z;  // 1 / camera z of the nearest surface, 0 where only the wall
  // What the last RenderForeground wrote (empty: nothing, or a fresh background): outside it
  // `bgr` holds the background it drew over and `inv_z` is 0.
  PixelRegion drawn;
};

// Makes `view` the background again: copies only the region the last foreground drew when
// `view` already holds this background (the face covers a tenth of a 640×480 view, and the
// whole copy was 4 % of a live demo's CPU), else all of it.
void RestoreBackground(const ViewBuffers& background, ViewBuffers* view);

// Renders `scene` as seen by `camera` into `buffers` (resized as needed) and writes one
// StickerView per scene sticker into `stickers` (resized).
void RenderView(const PinholeCamera& camera, const Scene& scene, const RenderOptions& options, ViewBuffers* buffers,
                std::vector<StickerView>* stickers);

// The two halves of RenderView, so a static background (wall and distractors, which are unlit
// and never move) can be drawn once and copied: RenderBackground draws it (resizing `buffers`);
// RenderForeground draws meshes, stickers, occluders and blur over whatever `buffers` holds
// (which must have the camera's size) after clearing the depth buffer (only `drawn` when the
// buffer is already sized: it is 0 elsewhere), and sets `drawn`.
void RenderBackground(const PinholeCamera& camera, const Scene& scene, ViewBuffers* buffers);
void RenderForeground(const PinholeCamera& camera, const Scene& scene, const RenderOptions& options,
                      ViewBuffers* buffers, std::vector<StickerView>* stickers);

// Centre of the image ellipse of a disc (the camera-frame disc must face the camera and lie in
// front of it). Exposed for tests.
Eigen::Vector2d ProjectedDiscCentre(const PinholeCamera& camera, const Sticker& sticker_in_world);

}  // namespace facecap
