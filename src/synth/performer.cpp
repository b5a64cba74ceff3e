#include "synth/performer.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <numbers>
#include <random>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "capture/yuv.h"
#include "muscle/presets.h"
#include "util/error.h"

namespace facecap {
namespace {

std::uint64_t SplitMix64(std::uint64_t* state) {
  std::uint64_t z = (*state += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// xoshiro256** (Blackman & Vigna): fast, and its output is fully specified, so noise bytes do not
// depend on the standard library.
class Xoshiro256 {
 public:
  explicit Xoshiro256(std::uint64_t seed) {
    for (auto& word : s_) word = SplitMix64(&seed);
  }
  std::uint64_t Next() {
    const std::uint64_t result = Rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = Rotl(s_[3], 45);
    return result;
  }

 private:
  static std::uint64_t Rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::uint64_t s_[4];
};

// Standard normal quantiles Φ⁻¹((i + ½) / 65536): a 16-bit uniform index gives an exact
// equal-probability discretisation of N(0, 1) (tails cut at ±4.3σ). Newton on Φ from the
// previous quantile converges monotonically since Φ is concave for x > 0.
const std::vector<float>& NormalQuantiles() {
  static const std::vector<float> table = [] {
    constexpr int kN = 65536;
    std::vector<float> t(kN);
    double x = 0.0;
    for (int i = kN / 2; i < kN; ++i) {
      const double p = (i + 0.5) / kN;
      for (int it = 0; it < 8; ++it) {
        const double cdf = 0.5 * std::erfc(-x / std::sqrt(2.0));
        const double pdf = std::exp(-0.5 * x * x) / std::sqrt(2.0 * std::numbers::pi);
        x += (p - cdf) / pdf;
      }
      t[i] = static_cast<float>(x);
      t[kN - 1 - i] = static_cast<float>(-x);
    }
    return t;
  }();
  return table;
}

Eigen::Vector3f Lerp(const Eigen::Vector3f& a, const Eigen::Vector3f& b, double s) {
  return a + static_cast<float>(s) * (b - a);
}

}  // namespace

namespace {

LensWarp LensMap(const PinholeCamera& cam) {
  // For every pixel of the distorted image, where the pinhole image holds what it shows: OpenCV's
  // iterative undistortion of the pixel grid, once per camera.
  std::vector<cv::Point2f> grid;
  grid.reserve(static_cast<size_t>(cam.width) * cam.height);
  for (int y = 0; y < cam.height; ++y) {
    for (int x = 0; x < cam.width; ++x) grid.emplace_back(static_cast<float>(x), static_cast<float>(y));
  }
  // The grid in K's pixel convention (OpenCV's), as the renderer's raster (synth/renderer.cpp).
  cv::Mat k(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) k.at<double>(r, c) = cam.k(r, c);
  }
  cv::Mat d(1, 5, CV_64F);
  for (int i = 0; i < 5; ++i) d.at<double>(0, i) = cam.distortion[i];
  std::vector<cv::Point2f> undistorted;
  cv::undistortPoints(grid, undistorted, k, d, cv::noArray(), k,
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 20, 1e-6));
  LensWarp w;
  w.x.resize(undistorted.size());
  w.y.resize(undistorted.size());
  for (size_t i = 0; i < undistorted.size(); ++i) {
    w.x[i] = undistorted[i].x;
    w.y[i] = undistorted[i].y;
  }
  return w;
}

void ApplyLens(const LensWarp& w, const ViewBuffers& pinhole, ViewBuffers* out) {
  out->width = pinhole.width;
  out->height = pinhole.height;
  out->bgr.resize(pinhole.bgr.size());
  out->inv_z.clear();
  out->drawn = PixelRegion{0, 0, pinhole.width, pinhole.height};
  const cv::Mat src(pinhole.height, pinhole.width, CV_32FC3, const_cast<float*>(pinhole.bgr.data()));
  cv::Mat dst(pinhole.height, pinhole.width, CV_32FC3, out->bgr.data());
  const cv::Mat mx(pinhole.height, pinhole.width, CV_32FC1, const_cast<float*>(w.x.data()));
  const cv::Mat my(pinhole.height, pinhole.width, CV_32FC1, const_cast<float*>(w.y.data()));
  cv::remap(src, dst, mx, my, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
}

}  // namespace

void QuantiseWithNoise(const ViewBuffers& view, double sigma, std::uint64_t seed, std::uint64_t stream, Image* bgr) {
  QuantiseWithNoise(view, PixelRegion{0, 0, view.width, view.height}, sigma, seed, stream, bgr);
}

void QuantiseWithNoise(const ViewBuffers& view, const PixelRegion& region, double sigma, std::uint64_t seed,
                       std::uint64_t stream, Image* bgr) {
  if (region.x0 < 0 || region.y0 < 0 || region.x1 > view.width || region.y1 > view.height || region.empty()) {
    throw InputError("QuantiseWithNoise: the region is empty or leaves the " + std::to_string(view.width) + "x" +
                     std::to_string(view.height) + " buffer");
  }
  const int rw = region.x1 - region.x0, rh = region.y1 - region.y0;
  if (bgr->format != PixelFormat::kBgr || bgr->width != rw || bgr->height != rh) {
    *bgr = Image(rw, rh, PixelFormat::kBgr);
  }
  const size_t row_floats = 3 * static_cast<size_t>(view.width);
  const float* in = view.bgr.data() + static_cast<size_t>(region.y0) * row_floats + 3 * static_cast<size_t>(region.x0);
  if (!(sigma > 0.0)) {
    for (int y = 0; y < rh; ++y, in += row_floats) {
      std::uint8_t* out = bgr->row(y);
      for (int i = 0; i < 3 * rw; ++i) {
        out[i] = static_cast<std::uint8_t>(std::clamp(in[i] + 0.5f, 0.0f, 255.0f));
      }
    }
    return;
  }
  const std::vector<float>& table = NormalQuantiles();
  std::uint64_t mix = seed ^ (0xd1b54a32d192ed03ULL * (stream + 1));
  Xoshiro256 rng(SplitMix64(&mix));
  const float s = static_cast<float>(sigma);
  std::uint64_t bits = 0;
  int left = 0;
  // Two passes a row: the noise draws (a table look-up per 16 random bits, scalar), then the
  // add-and-quantise, which the compiler vectorises. The same numbers as one fused loop, about a
  // quarter faster (perf, relative to the renderer); it runs on every sample of every frame.
  const int n = 3 * rw;
  std::vector<float> noise(static_cast<size_t>(n));
  for (int y = 0; y < rh; ++y, in += row_floats) {
    for (int i = 0; i < n; ++i) {
      if (left == 0) {
        bits = rng.Next();
        left = 4;
      }
      noise[i] = table[bits & 0xffff];
      bits >>= 16;
      --left;
    }
    std::uint8_t* out = bgr->row(y);
    const float* nz = noise.data();
    for (int i = 0; i < n; ++i) {
      out[i] = static_cast<std::uint8_t>(std::clamp(in[i] + s * nz[i] + 0.5f, 0.0f, 255.0f));
    }
  }
}

bool SynthOptions::NeedsFreshNoise() const {
  const bool lens = std::any_of(rig.distortion.begin(), rig.distortion.end(), [](double d) { return d != 0.0; });
  return lens || webcam.readout_ms > 0.0 || webcam.exposure_ms > 0.0 || webcam.defocus_px[0] > 0.0 ||
         webcam.defocus_px[1] > 0.0;
}

void SynthOptions::DimAndTurnTheLight(double at_s, double skin_tone_after) {
  appearance_after = appearance;
  appearance_change_s = at_s;
  appearance_ramp_s = 0.5;
  appearance_after.lighting.diffuse = 0.45;
  appearance_after.lighting.ambient = 0.3;
  appearance_after.lighting.to_light = Eigen::Vector3d(0.5, -0.3, -1.0).normalized();
  appearance_after.skin_tone = skin_tone_after;
}

void SynthOptions::Check() const {
  rig.Check();
  head_motion.Check();
  gaze.Check();
  blinks.Check();
  render.Check();
  webcam.Check();
  if (NeedsFreshNoise() && background_noise_frames > 0) {
    throw InputError(
        "synth: a rolling shutter, motion blur, defocus and lens distortion need fresh noise on every frame "
        "(background_noise_frames = 0)");
  }
  if (!(fps > 0.0 && fps <= 10000.0)) throw InputError("synth: fps must be in (0, 10000]");
  if (!(std::abs(view_elevation_deg) <= 45.0)) throw InputError("synth: view elevation must be in [-45, 45] degrees");
  if (!(face_distance_mm > 100.0) || !std::isfinite(face_distance_mm)) {
    throw InputError("synth: face distance must be > 100 mm");
  }
  if (!(marker_diameter_mm > 0.0 && marker_diameter_mm < 100.0)) {
    throw InputError("synth: marker diameter must be in (0, 100) mm");
  }
  if (!(noise_sigma >= 0.0 && noise_sigma <= 100.0)) {
    throw InputError("synth: noise sigma must be in [0, 100] grey levels");
  }
  if (background_noise_frames < 0 || background_noise_frames > 256) {
    throw InputError("synth: background noise frames must be in [0, 256]");
  }
  if (background_noise_frames > 0 && keep_bgr) {
    throw InputError(
        "synth: cycled background noise (background_noise_frames > 0) returns no BGR images; "
        "set keep_bgr = false");
  }
  if (blue_distractors < 0 || blue_distractors > 100) {
    throw InputError("synth: blue distractors must be in [0, 100]");
  }
  for (const Appearance* a : {&appearance, &appearance_after}) {
    if (!(a->skin_tone > 0.0 && a->skin_tone <= 2.0)) {
      throw InputError("synth: skin tone must be in (0, 2]");
    }
    if (!(a->lighting.ambient >= 0.0 && a->lighting.diffuse >= 0.0) || !(a->lighting.to_light.norm() > 0.0)) {
      throw InputError("synth: lighting needs ambient, diffuse >= 0 and a light direction");
    }
  }
  if (!(appearance_ramp_s >= 0.0)) throw InputError("synth: appearance ramp must be >= 0 s");
  if (hand.enabled && !(hand.duration_s > 0.0 && (hand.semi_axes_mm.array() > 0.0).all())) {
    throw InputError("synth: the hand needs a duration > 0 s and positive semi-axes");
  }
  if (!(wall.distance_mm > face_distance_mm)) {
    throw InputError("synth: the wall must be farther than the face");
  }
}

SyntheticPerformer::SyntheticPerformer(const FaceModel* face, Script performance, const SynthOptions& options)
    : own_face_(options.performer ? std::make_shared<const FaceModel>(options.performer->Apply(*face)) : nullptr),
      face_(own_face_ ? own_face_.get() : face),
      script_(std::move(performance)),
      options_(options),
      rig_(MakeStereoRig((options.Check(), options.rig))),
      motion_(options.head_motion, options.seed),
      gaze_motion_(options.gaze, options.seed),
      blink_motion_(options.blinks, options.seed),
      deformer_(face_) {
  face = face_;  // from here on the performer's own face (the given one without a variation)
  script_.Validate();
  mapping_ = MapScriptDofs(script_, face->DofNames());
  const double s = face->mm_per_unit;
  if (!face->rig.markers.empty()) {
    for (const MarkerSpec& m : face->rig.markers) centre_in_head_ += s * face->neutral.col(m.vertex);
    centre_in_head_ /= static_cast<double>(face->rig.markers.size());
  } else {
    centre_in_head_ = 0.5 * s * (face->neutral.rowwise().minCoeff() + face->neutral.rowwise().maxCoeff());
  }
  const Eigen::Vector3d axis =
      (rig_.left.cam_from_world.linear().row(2).transpose() + rig_.right.cam_from_world.linear().row(2).transpose())
          .normalized();
  face_centre_world_ = rig_.Midpoint() + options_.face_distance_mm * axis;
  for (int v = 0; v < 2; ++v) {
    const PinholeCamera& cam = v == 0 ? rig_.left : rig_.right;
    if (cam.Distorted()) lens_maps_[v] = LensMap(cam);
  }
  const double radius_units = 0.5 * options_.marker_diameter_mm / s;
  for (const MarkerSpec& m : face->rig.markers) {
    std::vector<int> support;
    const Eigen::Vector3d c = face->neutral.col(m.vertex);
    for (int v = 0; v < face->VertexCount(); ++v) {
      if ((face->neutral.col(v) - c).norm() <= radius_units) support.push_back(v);
    }
    sticker_support_.push_back(support);
  }
  if (options_.draw_eyes) {
    for (const EyeSpec& e : face->rig.eyes) eye_meshes_.push_back(MakeEyeMesh(e));
  }
  eye_positions_.resize(eye_meshes_.size());
  eye_normals_.resize(eye_meshes_.size());

  // Distractors: on the wall, inside the left view, not behind the head.
  std::mt19937_64 rng(options_.seed ^ 0xbb67ae8584caa73bULL);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double wall_z = options_.wall.distance_mm;
  const double half_w = 0.5 * rig_.left.width / rig_.left.k(0, 0) * wall_z * 0.9;
  const double half_h = 0.5 * rig_.left.height / rig_.left.k(1, 1) * wall_z * 0.9;
  const double head_half_w = 0.5 * (face->neutral.row(0).maxCoeff() - face->neutral.row(0).minCoeff()) * s * wall_z /
                                 options_.face_distance_mm +
                             80.0;
  for (int i = 0, tries = 0; i < options_.blue_distractors && tries < 10000; ++tries) {
    WallDisc d;
    d.centre = Eigen::Vector3d(face_centre_world_.x() + (2.0 * unit(rng) - 1.0) * half_w,
                               rig_.Midpoint().y() + (2.0 * unit(rng) - 1.0) * half_h, wall_z);
    d.radius_mm = 8.0 + 30.0 * unit(rng);
    if (std::abs(d.centre.x() - face_centre_world_.x()) < head_half_w + d.radius_mm) continue;
    d.rgb = options_.marker_rgb;
    distractors_.push_back(d);
    ++i;
  }
  // The background (unlit wall and its discs) never changes: draw it once per view.
  Scene background;
  background.wall = options_.wall;
  background.distractors = distractors_;
  RenderBackground(rig_.left, background, &backgrounds_[0]);
  RenderBackground(rig_.right, background, &backgrounds_[1]);
  // Its noisy YUYV frames, cycled when asked for (streams apart from the per-frame ones).
  noisy_backgrounds_.resize(static_cast<size_t>(options_.background_noise_frames));
  for (size_t k = 0; k < noisy_backgrounds_.size(); ++k) {
    for (int v = 0; v < 2; ++v) {
      QuantiseWithNoise(backgrounds_[v], options_.noise_sigma, options_.seed,
                        (std::uint64_t{1} << 62) + 2 * k + static_cast<std::uint64_t>(v), &region_bgr_);
      BgrToYuyv(region_bgr_, &noisy_backgrounds_[k][v], options_.yuv_range);
    }
  }
}

std::int64_t SyntheticPerformer::NaturalFrameCount() const {
  return static_cast<std::int64_t>(std::floor(script_.Duration() * options_.fps + 1e-9)) + 1;
}

Eigen::VectorXd SyntheticPerformer::DofsAt(double t_s) const {
  Eigen::VectorXd dofs = SampleFaceDofs(script_, mapping_, face_->DofCount(), t_s);
  if (options_.gaze.enabled && face_->HasGaze()) {
    const Eigen::Vector2d gaze = gaze_motion_.YawPitchAt(t_s);  // radians, as the gaze DOFs
    dofs[face_->GazeYawDof()] += gaze.x();
    dofs[face_->GazePitchDof()] += gaze.y();
  }
  if (options_.blinks.enabled) {
    const double closure = blink_motion_.ClosureAt(t_s);
    for (int e = 0; e < static_cast<int>(face_->rig.eyes.size()); ++e) {
      if (face_->LidDof(e) >= 0) dofs[face_->LidDof(e)] += closure;
    }
  }
  return face_->ClampDofs(dofs);
}

Eigen::Isometry3d SyntheticPerformer::WorldFromHeadAt(double t_s) const {
  const Eigen::Isometry3d motion = motion_.MotionAt(t_s);
  Eigen::Isometry3d flip = Eigen::Isometry3d::Identity();
  flip.linear() = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
  // Seen from below by θ: the face turns about the rig's x axis, chin (world +y) toward the rig.
  const Eigen::AngleAxisd elevation(-options_.view_elevation_deg * std::numbers::pi / 180.0, Eigen::Vector3d::UnitX());
  return Eigen::Translation3d(face_centre_world_ + motion.translation()) *
         Eigen::Isometry3d(motion.linear() * elevation.toRotationMatrix()) * flip *
         Eigen::Translation3d(-centre_in_head_);
}

Appearance SyntheticPerformer::AppearanceAt(double t_s) const {
  if (options_.appearance_change_s < 0.0 || t_s < options_.appearance_change_s) {
    return options_.appearance;
  }
  const double s = options_.appearance_ramp_s > 0.0
                       ? std::min(1.0, (t_s - options_.appearance_change_s) / options_.appearance_ramp_s)
                       : 1.0;
  const Appearance& a = options_.appearance;
  const Appearance& b = options_.appearance_after;
  Appearance out;
  out.skin_tone = a.skin_tone + s * (b.skin_tone - a.skin_tone);
  out.lighting.to_light =
      ((1.0 - s) * a.lighting.to_light.normalized() + s * b.lighting.to_light.normalized()).normalized();
  out.lighting.ambient = a.lighting.ambient + s * (b.lighting.ambient - a.lighting.ambient);
  out.lighting.diffuse = a.lighting.diffuse + s * (b.lighting.diffuse - a.lighting.diffuse);
  out.lighting.colour = Lerp(a.lighting.colour, b.lighting.colour, s);
  return out;
}

bool SyntheticPerformer::HandAt(double t_s, Ellipsoid* hand) const {
  const HandOptions& h = options_.hand;
  if (!h.enabled || t_s < h.start_s || t_s > h.start_s + h.duration_s) return false;
  const double s = (t_s - h.start_s) / h.duration_s;
  hand->centre = face_centre_world_ + h.from_mm + s * (h.to_mm - h.from_mm);
  hand->axes = Eigen::Matrix3d::Identity();
  hand->semi_axes = h.semi_axes_mm;
  const Appearance a = AppearanceAt(t_s);
  hand->rgb = (face_->skin_colour * static_cast<float>(a.skin_tone)).cwiseMin(1.0f);
  return true;
}

void SyntheticPerformer::Render(std::int64_t frame, SynthFrame* out) {
  const double t = FrameTime(frame);
  const double t_right = options_.webcam.CaptureTime(1, t);
  const bool timed = options_.webcam.readout_ms > 0.0 || options_.webcam.exposure_ms > 0.0;
  if (t_right == t && !timed) {
    RenderPose(frame, DofsAt(t), WorldFromHeadAt(t), out);
  } else {
    RenderViews(frame, {DofsAt(t), DofsAt(t_right)}, {WorldFromHeadAt(t), WorldFromHeadAt(t_right)}, out, timed);
  }
}

void SyntheticPerformer::RenderPose(std::int64_t frame, const Eigen::VectorXd& dofs,
                                    const Eigen::Isometry3d& world_from_head, SynthFrame* out) {
  RenderViews(frame, {dofs, dofs}, {world_from_head, world_from_head}, out);
}

void SyntheticPerformer::BuildScene(double t, const Eigen::VectorXd& dofs, const Eigen::Isometry3d& world_from_head,
                                    Scene* scene, bool* hand_active) {
  const FaceModel& face = *face_;
  const double s = face.mm_per_unit;
  const Eigen::Matrix3d rot = world_from_head.linear();
  const Eigen::Vector3d tr = world_from_head.translation();

  if (options_.performer) {
    deformer_.Deform(options_.performer->DrivenDofs(face, dofs), &model_positions_);
    options_.performer->AddSkinMotion(face, dofs, &model_positions_);
  } else {
    deformer_.Deform(dofs, &model_positions_);
  }
  ComputeVertexNormals(model_positions_, face.triangles, &model_normals_);
  world_positions_ = (rot * (s * model_positions_)).colwise() + tr;
  world_normals_ = rot * model_normals_;

  const Appearance appearance = AppearanceAt(t);
  *scene = Scene();
  scene->lighting = appearance.lighting;
  scene->lighting.to_light.normalize();
  scene->sticker_rgb = options_.marker_rgb;
  SceneMesh skin;
  skin.positions = &world_positions_;
  skin.normals = &world_normals_;
  skin.triangles = &face.triangles;
  skin.albedo = (face.skin_colour * static_cast<float>(appearance.skin_tone)).cwiseMin(1.0f);
  scene->meshes.push_back(skin);
  for (size_t e = 0; e < eye_meshes_.size(); ++e) {
    const Eigen::Isometry3d eye_from_neutral = deformer_.EyeFromNeutral(dofs, static_cast<int>(e));
    const Eigen::Matrix3d eye_rot = rot * eye_from_neutral.linear();
    const Eigen::Vector3d eye_tr = rot * (s * eye_from_neutral.translation()) + tr;
    eye_positions_[e] = (eye_rot * (s * eye_meshes_[e].positions)).colwise() + eye_tr;
    eye_normals_[e] = eye_rot * eye_meshes_[e].normals;
    SceneMesh eye;
    eye.positions = &eye_positions_[e];
    eye.normals = &eye_normals_[e];
    eye.triangles = &eye_meshes_[e].triangles;
    eye.colours = &eye_meshes_[e].colours;
    scene->meshes.push_back(eye);
  }
  for (size_t k = 0; k < face.rig.markers.size(); ++k) {
    Sticker st;
    st.centre = world_positions_.col(face.rig.markers[k].vertex);
    Eigen::Vector3d normal = Eigen::Vector3d::Zero();
    for (int v : sticker_support_[k]) normal += world_normals_.col(v);
    st.normal = normal.norm() > 1e-9 ? normal.normalized() : rot * Eigen::Vector3d::UnitZ();
    st.radius_mm = 0.5 * options_.marker_diameter_mm;
    scene->stickers.push_back(st);
  }
  Ellipsoid hand;
  *hand_active = HandAt(t, &hand);
  if (*hand_active) scene->occluders.push_back(hand);
}

void SyntheticPerformer::RenderViews(std::int64_t frame, const std::array<Eigen::VectorXd, 2>& dofs_in,
                                     const std::array<Eigen::Isometry3d, 2>& world_from_head, SynthFrame* out,
                                     bool timed) {
  const FaceModel& face = *face_;
  const double t = FrameTime(frame);
  const double s = face.mm_per_unit;
  const WebcamOptions& webcam = options_.webcam;
  const std::array<Eigen::VectorXd, 2> dofs = {face.ClampDofs(dofs_in[0]), face.ClampDofs(dofs_in[1])};
  const bool same_pose = dofs[0] == dofs[1] && world_from_head[0].matrix() == world_from_head[1].matrix();

  // The truth is the left camera's instant (the world frame's camera); each view's sticker truth
  // is its own camera's.
  FrameTruth& truth = out->truth;
  truth.frame = frame;
  truth.time_s = t;
  truth.world_from_head = world_from_head[0];
  truth.dofs = dofs[0];
  truth.markers.resize(face.rig.markers.size());
  Scene scene;
  std::vector<StickerView> sticker_views;
  for (int v = 0; v < 2; ++v) {
    const double t_view = webcam.CaptureTime(v, t);
    bool hand_active = false;
    // v = 0 always (the truth is its instant); the right view only when it sees another pose and is
    // not rendered over time (RenderTimedView builds its own scenes).
    if (v == 0 || (!same_pose && !timed)) BuildScene(t_view, dofs[v], world_from_head[v], &scene, &hand_active);
    if (v == 0) {
      truth.hand_active = hand_active;
      for (size_t k = 0; k < truth.markers.size(); ++k) {
        MarkerTruth& mt = truth.markers[k];
        mt.name = face.rig.markers[k].name;
        mt.vertex = face.rig.markers[k].vertex;
        mt.point_in_head = s * model_positions_.col(mt.vertex);
        mt.point_in_world = world_positions_.col(mt.vertex);
      }
    }
    const PinholeCamera& cam = v == 0 ? rig_.left : rig_.right;
    const std::function<void()>& yield = options_.render.yield_point;
    if (yield) yield();
    if (!timed) {
      RestoreBackground(backgrounds_[v], &views_[v]);
      RenderForeground(cam, scene, options_.render, &views_[v], &sticker_views);
      for (size_t k = 0; k < truth.markers.size(); ++k) truth.markers[k].views[v] = sticker_views[k];
    } else {
      RenderTimedView(v, t_view, &truth);
    }
    if (yield) yield();
    const ViewBuffers& pinhole = timed ? timed_views_[v] : views_[v];
    // The lens: the pinhole image warped by the camera's distortion, and the truth with it.
    const bool lens = !lens_maps_[v].x.empty();
    if (lens) {
      ApplyLens(lens_maps_[v], pinhole, &lens_views_[v]);
      for (MarkerTruth& mt : truth.markers) {
        mt.views[v].uv = cam.Distort(mt.views[v].uv);
        mt.views[v].uv_disc = cam.Distort(mt.views[v].uv_disc);
      }
    }
    const ViewBuffers* seen = lens ? &lens_views_[v] : &pinhole;
    if (webcam.defocus_px[v] > 0.0) {
      ViewBuffers& d = defocus_views_[v];
      d = *seen;
      d.drawn = PixelRegion{0, 0, d.width, d.height};
      DefocusDisc(webcam.defocus_px[v], d.width, d.height, &d.bgr);
      seen = &d;
    }
    CameraFrame& cf = v == 0 ? out->stereo.left : out->stereo.right;
    const std::uint64_t stream = 2 * static_cast<std::uint64_t>(frame) + v;
    const bool webcam_image =
        webcam.jpeg_quality > 0 || webcam.exposure_wander > 0.0 || webcam.white_balance_wander > 0.0;
    if (noisy_backgrounds_.empty()) {
      Image& bgr = out->bgr[v];
      QuantiseWithNoise(*seen, options_.noise_sigma, options_.seed, stream, &bgr);
      if (webcam_image) ApplyWebcamImage(v, t_view, &bgr);
      // Motion-JPEG arrives decoded, as BGR; a camera's own exposure and white balance act before
      // it sends YUYV.
      if (webcam.jpeg_quality > 0) {
        cf.image = bgr;
      } else {
        BgrToYuyv(bgr, &cf.image, options_.yuv_range);
      }
      if (!options_.keep_bgr) bgr = Image();
    } else {
      // A cycled noisy background, then fresh noise over what the foreground drew (whole YUYV
      // pairs: x from an even column).
      const auto k = static_cast<size_t>(((frame % static_cast<std::int64_t>(noisy_backgrounds_.size())) +
                                          static_cast<std::int64_t>(noisy_backgrounds_.size())) %
                                         static_cast<std::int64_t>(noisy_backgrounds_.size()));
      const Image& cached = noisy_backgrounds_[k][v];
      if (cf.image.format == cached.format && cf.image.width == cached.width && cf.image.height == cached.height &&
          cf.image.data.size() == cached.data.size()) {
        std::copy(cached.data.begin(), cached.data.end(), cf.image.data.begin());
      } else {
        cf.image = cached;
      }
      PixelRegion r = views_[v].drawn;
      r.x0 &= ~1;
      r.x1 = std::min(views_[v].width, (r.x1 + 1) & ~1);
      if (!r.empty()) {
        QuantiseWithNoise(views_[v], r, options_.noise_sigma, options_.seed, stream, &region_bgr_);
        BgrToYuyv(region_bgr_, &region_yuyv_, options_.yuv_range);
        for (int y = 0; y < region_yuyv_.height; ++y) {
          std::copy_n(region_yuyv_.row(y), 2 * region_yuyv_.width,
                      cf.image.row(r.y0 + y) + 2 * static_cast<std::ptrdiff_t>(r.x0));
        }
      }
      if (webcam_image) {
        YuyvToBgr(cf.image, &region_bgr_, options_.yuv_range);
        ApplyWebcamImage(v, t_view, &region_bgr_);
        if (webcam.jpeg_quality > 0) {
          cf.image = region_bgr_;
        } else {
          BgrToYuyv(region_bgr_, &cf.image, options_.yuv_range);
        }
      }
      out->bgr[v] = Image();
    }
    cf.timestamp_ns = std::llround(t_view * 1e9);
    cf.sequence = static_cast<std::uint64_t>(frame);
  }
  out->stereo.sequence = static_cast<std::uint64_t>(frame);
}

void SyntheticPerformer::RenderTimedView(int v, double t_view, FrameTruth* truth) {
  const PinholeCamera& cam = v == 0 ? rig_.left : rig_.right;
  const WebcamOptions& webcam = options_.webcam;
  const int bands = webcam.readout_ms > 0.0 ? std::min(webcam.readout_bands, cam.height) : 1;
  const int samples = webcam.ExposureSamples();
  ViewBuffers& composed = timed_views_[v];
  Scene scene;
  std::vector<StickerView> stickers;
  std::vector<double> nearest(truth->markers.size(), std::numeric_limits<double>::infinity());
  for (int b = 0; b < bands; ++b) {
    const int y0 = b * cam.height / bands, y1 = (b + 1) * cam.height / bands;
    const double t_band = t_view + 1e-3 * webcam.readout_ms * (0.5 * (y0 + y1)) / cam.height;
    const size_t row = 3 * static_cast<size_t>(cam.width);
    const auto begin = static_cast<std::ptrdiff_t>(row * y0), end = static_cast<std::ptrdiff_t>(row * y1);
    for (int s = 0; s < samples; ++s) {
      // Spread evenly over the exposure, centred on the band's capture time.
      const double t_s = t_band + 1e-3 * webcam.exposure_ms * ((s + 0.5) / samples - 0.5);
      bool hand_active = false;
      BuildScene(t_s, face_->ClampDofs(DofsAt(t_s)), WorldFromHeadAt(t_s), &scene, &hand_active);
      RestoreBackground(backgrounds_[v], &views_[v]);
      RenderForeground(cam, scene, options_.render, &views_[v], &stickers);
      if (b == 0 && s == 0) {
        composed.width = views_[v].width;
        composed.height = views_[v].height;
        composed.bgr.assign(views_[v].bgr.size(), 0.0f);
        composed.inv_z.clear();
        composed.drawn = PixelRegion{0, 0, composed.width, composed.height};
      }
      const float w = 1.0f / static_cast<float>(samples);
      for (std::ptrdiff_t i = begin; i < end; ++i) composed.bgr[i] += w * views_[v].bgr[i];
      if (2 * s + 1 != samples) continue;  // the truth is the middle render's: the band's own time
      // A sticker's truth is the band that read out the row its image centre lies on (pixel row
      // y covers [y, y + 1)).
      for (size_t k = 0; k < stickers.size(); ++k) {
        const double y = stickers[k].uv.y();
        const double off = y < y0 ? y0 - y : (y >= y1 ? y - y1 : 0.0);
        if (off < nearest[k]) {
          nearest[k] = off;
          truth->markers[k].views[v] = stickers[k];
        }
      }
    }
  }
}

void SyntheticPerformer::ApplyWebcamImage(int view, double t_view, Image* bgr) const {
  const WebcamOptions& webcam = options_.webcam;
  ApplyGains(AutoGains(webcam, options_.seed, view, t_view), bgr);
  if (webcam.jpeg_quality > 0) MotionJpegRoundTrip(webcam.jpeg_quality, bgr);
}

Script PerformanceByName(const LoadedFace& loaded, const std::string& name_or_path) {
  if (name_or_path == "all") return ExpressionPerformance(loaded.face, loaded.presets);
  if (loaded.presets.Index(name_or_path) >= 0) {
    return ExpressionPerformance(loaded.face, loaded.presets, {name_or_path});
  }
  const std::filesystem::path path(name_or_path);
  if (std::filesystem::exists(path)) return LoadScript(path);
  std::string known;
  for (const std::string& n : loaded.presets.names) known += n + ", ";
  throw InputError("performance '" + name_or_path + "': not a preset of face '" + loaded.face.name + "' (" + known +
                   "or all) and no such script file");
}

}  // namespace facecap
