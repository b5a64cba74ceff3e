// The synthetic performer's renders: sticker centroids against the ground truth, determinism,
// ground-truth consistency, occlusion flags, and the reference rasteriser.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <numbers>

#include "capture/yuv.h"
#include "muscle/presets.h"
#include "synth/performer.h"
#include "synth/synth_session.h"
#include "synth_test_util.h"

namespace facecap {
namespace {

using synth_test::DefaultFace;
using synth_test::MeasureBlueCentroid;

constexpr double kCentroidTolPx = 0.05;  // the bound at σ = 0

SynthOptions QuietOptions() {
  SynthOptions o;
  o.noise_sigma = 0.0;
  return o;
}

double StickerRadiusPx(const SyntheticPerformer& p, const MarkerTruth& m, int view) {
  const PinholeCamera& cam = view == 0 ? p.rig().left : p.rig().right;
  const double z = (cam.cam_from_world * m.point_in_world).z();
  return 0.5 * p.options().marker_diameter_mm * cam.k(0, 0) / z;
}

// b − k·r with k = skin b / skin r vanishes on the lit skin (a colour predicate trained on skin
// negatives learns the same direction).
double SkinNullingRedWeight(const FaceModel& face) {
  return static_cast<double>(face.skin_colour[2]) / face.skin_colour[0];
}

struct CentroidStats {
  int count = 0;
  double max_to_disc = 0.0, max_to_centre = 0.0, sum_to_disc = 0.0, max_bias = 0.0;
  double max_plate = 0.0;
  double max_yuyv = 0.0;  // the same measurement on the YUYV frame converted back (chroma 4:2:2)
  int touching = 0;
};

// A sticker whose image keeps a gap of at least kGapPx to every other sticker's image (the lip
// stickers of the default head nearly touch at neutral; a centroid of merged blobs is not the
// renderer's error).
bool Isolated(const SyntheticPerformer& p, const SynthFrame& frame, const MarkerTruth& m, int v) {
  constexpr double kGapPx = 2.5;
  for (const MarkerTruth& o : frame.truth.markers) {
    if (&o == &m || o.views[v].state == StickerVisibility::kOutside) continue;
    const double d = (o.views[v].uv - m.views[v].uv).norm();
    if (d < StickerRadiusPx(p, m, v) + StickerRadiusPx(p, o, v) + kGapPx) return false;
  }
  return true;
}

// The renderer's own coverage centroid: each pixel is cov · sticker + (1 − cov) · plate, where the
// plate is the same frame rendered without stickers, so cov = (β − β_plate) / (β_sticker −
// β_plate) exactly (β = b − r; β_sticker = the blob's peak, its fully covered interior).
Eigen::Vector2d PlateCentroid(const Image& with, const Image& plate, const Eigen::Vector2d& guess, double radius_px) {
  const int r = static_cast<int>(std::ceil(radius_px)) + 2;
  auto beta = [](const Image& im, int x, int y) {
    const std::uint8_t* p = im.row(y) + 3 * x;
    return static_cast<double>(p[0]) - static_cast<double>(p[2]);
  };
  double peak = -1e9;
  for (int y = static_cast<int>(guess.y()) - r; y <= static_cast<int>(guess.y()) + r + 1; ++y) {
    for (int x = static_cast<int>(guess.x()) - r; x <= static_cast<int>(guess.x()) + r + 1; ++x) {
      if (x < 0 || y < 0 || x >= with.width || y >= with.height) continue;
      if (std::hypot(x + 0.5 - guess.x(), y + 0.5 - guess.y()) > radius_px + 1.5) continue;  // facecap's pixels
      peak = std::max(peak, beta(with, x, y));
    }
  }
  double sw = 0, sx = 0, sy = 0;
  for (int y = static_cast<int>(guess.y()) - r; y <= static_cast<int>(guess.y()) + r + 1; ++y) {
    for (int x = static_cast<int>(guess.x()) - r; x <= static_cast<int>(guess.x()) + r + 1; ++x) {
      if (x < 0 || y < 0 || x >= with.width || y >= with.height) continue;
      if (std::hypot(x + 0.5 - guess.x(), y + 0.5 - guess.y()) > radius_px + 1.5) continue;
      const double bp = beta(plate, x, y);
      const double w = std::clamp((beta(with, x, y) - bp) / (peak - bp), 0.0, 1.0);
      sw += w;
      sx += w * (x + 0.5);
      sy += w * (y + 0.5);
    }
  }
  return {sx / sw, sy / sw};
}

void CheckCentroids(SyntheticPerformer& p, const SynthFrame& frame, CentroidStats* stats) {
  SynthOptions plate_options = p.options();
  plate_options.render.draw_stickers = false;
  SyntheticPerformer plate(&p.face(), p.script(), plate_options);
  SynthFrame plate_frame;
  plate.RenderPose(frame.truth.frame, frame.truth.dofs, frame.truth.world_from_head, &plate_frame);
  std::array<Image, 2> from_yuyv;
  YuyvToBgr(frame.stereo.left.image, &from_yuyv[0], p.options().yuv_range);
  YuyvToBgr(frame.stereo.right.image, &from_yuyv[1], p.options().yuv_range);
  for (const MarkerTruth& m : frame.truth.markers) {
    for (int v = 0; v < 2; ++v) {
      const StickerView& sv = m.views[v];
      if (sv.state != StickerVisibility::kVisible) continue;
      if (!Isolated(p, frame, m, v)) {
        ++stats->touching;
        continue;
      }
      const Eigen::Vector2d pc = PlateCentroid(frame.bgr[v], plate_frame.bgr[v], sv.uv_disc, StickerRadiusPx(p, m, v));
      stats->max_plate = std::max(stats->max_plate, (pc - sv.uv_disc).norm());
      const auto c =
          MeasureBlueCentroid(frame.bgr[v], sv.uv_disc, StickerRadiusPx(p, m, v), SkinNullingRedWeight(p.face()));
      const auto cy =
          MeasureBlueCentroid(from_yuyv[v], sv.uv_disc, StickerRadiusPx(p, m, v), SkinNullingRedWeight(p.face()));
      if (cy.found) stats->max_yuyv = std::max(stats->max_yuyv, (cy.uv - sv.uv_disc).norm());
      ASSERT_TRUE(c.found) << m.name << " view " << v << " frame " << frame.truth.frame;
      const double to_disc = (c.uv - sv.uv_disc).norm();
      const double to_centre = (c.uv - sv.uv).norm();
      EXPECT_LT(to_disc, kCentroidTolPx) << m.name << " view " << v << " frame " << frame.truth.frame;
      EXPECT_LT(to_centre, kCentroidTolPx) << m.name << " view " << v << " frame " << frame.truth.frame;
      ++stats->count;
      stats->max_to_disc = std::max(stats->max_to_disc, to_disc);
      stats->max_to_centre = std::max(stats->max_to_centre, to_centre);
      stats->sum_to_disc += to_disc;
      stats->max_bias = std::max(stats->max_bias, (sv.uv - sv.uv_disc).norm());
    }
  }
}

TEST(SynthRender, StickerCentroidsMatchTruthAcrossPerformance) {
  const LoadedFace& face = DefaultFace();
  SyntheticPerformer p(&face.face, PerformanceByName(face, "all"), QuietOptions());
  CentroidStats stats;
  SynthFrame frame;
  // Apexes and ramps of several expressions, each under a different head pose.
  for (std::int64_t f : {0, 45, 60, 105, 120, 165, 180, 240, 300, 345, 360}) {
    p.Render(f, &frame);
    CheckCentroids(p, frame, &stats);
  }
  std::printf("skipped %d touching stickers; from YUYV (4:2:2) max %.4f px\n", stats.touching, stats.max_yuyv);
  std::printf(
      "centroid vs disc truth: n=%d mean %.4f max %.4f px; vs centre projection max %.4f "
      "px; perspective bias max %.4f px; plate-difference max %.4f px\n",
      stats.count, stats.sum_to_disc / std::max(1, stats.count), stats.max_to_disc, stats.max_to_centre, stats.max_bias,
      stats.max_plate);
  EXPECT_GT(stats.count, 11 * 2 * 9);
}

TEST(SynthRender, StickerCentroidsAtExtremePoses) {
  const LoadedFace& face = DefaultFace();
  SyntheticPerformer p(&face.face, PerformanceByName(face, "surprise"), QuietOptions());
  const Eigen::Isometry3d base = p.WorldFromHeadAt(0.0);
  const Eigen::Vector3d pivot = base * Eigen::Vector3d(0, 0, 0);
  CentroidStats stats;
  SynthFrame frame;
  const double deg = std::numbers::pi / 180.0;
  for (const Eigen::Vector3d& angles :
       {Eigen::Vector3d(10, 0, 0), Eigen::Vector3d(-10, 0, 0), Eigen::Vector3d(0, 10, 0), Eigen::Vector3d(0, -10, 0),
        Eigen::Vector3d(0, 0, 10), Eigen::Vector3d(8, -8, 5)}) {
    const Eigen::Matrix3d r = (Eigen::AngleAxisd(angles.z() * deg, Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(angles.y() * deg, Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(angles.x() * deg, Eigen::Vector3d::UnitX()))
                                  .toRotationMatrix();
    const Eigen::Isometry3d pose =
        Eigen::Translation3d(pivot) * Eigen::Isometry3d(r) * Eigen::Translation3d(-pivot) * base;
    p.RenderPose(0, p.DofsAt(3.0), pose, &frame);
    CheckCentroids(p, frame, &stats);
  }
  std::printf("extreme poses: n=%d max %.4f px (plate %.4f)\n", stats.count, stats.max_to_disc, stats.max_plate);
  EXPECT_GT(stats.count, 6 * 2 * 9);
}

TEST(SynthRender, WritesPreview) {
  const LoadedFace& face = DefaultFace();
  SynthOptions o;
  o.noise_sigma = 2.0;
  o.blue_distractors = 3;
  SyntheticPerformer p(&face.face, PerformanceByName(face, "happiness"), o);
  SynthFrame frame;
  p.Render(60, &frame);
  const std::filesystem::path dir = synth_test::TestDir("synth_preview");
  Image bgr;
  YuyvToBgr(frame.stereo.left.image, &bgr);
  WritePng(bgr, dir / "left.png");
  YuyvToBgr(frame.stereo.right.image, &bgr);
  WritePng(bgr, dir / "right.png");
  EXPECT_TRUE(std::filesystem::exists(dir / "left.png"));
}

}  // namespace
}  // namespace facecap
