// The synthetic performer (architecture.md, `synth`): the face model, deformed by a performance
// (a muscle-parameter script or an expression preset, with seeded eye movements when asked) and
// moved by smooth rigid head motion, wearing round blue marker stickers, rendered on the CPU into
// a calibrated virtual stereo rig as YUYV StereoFrames, with exact ground truth for every frame.
// Deterministic: the same options and seed give the same bytes.
//
// Frames (method.md §0): world = the left camera's frame (OpenCV axes, mm). The head frame is the
// face's model frame scaled to mm (x toward the image right, y up, z toward the viewer, origin the
// model origin): point_in_head = mm_per_unit · model position. world_from_head is a rigid motion:
//   world_from_head(t) = Translation(face_centre + δ(t)) · R(t) · R_flip · Translation(−c_head)
// where c_head is the neutral markers' centroid in the head frame (the mesh's bounding-box centre
// when the face has no markers), R_flip = diag(1, −1, −1) (model y up → camera y down, model z
// toward the viewer → camera −z), face_centre = rig midpoint + face_distance_mm along the rig's
// mean optical axis, and (R(t), δ(t)) = HeadMotion (rotation about the face centre).
// (The tracker's anchor head frame, method.md §6, differs from this one by a fixed rigid motion.)
//
// Stickers: flat discs of `marker_diameter_mm` centred on each marker vertex of the deformed skin,
// in the plane orthogonal to the skin's mean normal under the sticker (the normalised sum of the
// deformed vertex normals within the sticker's radius of the marker vertex, the set taken on the
// neutral mesh): a flat sticker rests on the skin around it, and at a crease such as the
// subnasale the single vertex normal would be edge-on to the cameras; albedo `marker_rgb`, by default RGB (30, 60, 200)
// on the 8-bit scale, which BT.601 (studio range) maps to Y ≈ 74, U ≈ 194, V ≈ 105: well into the
// blue corner of the UV plane, far from skin (U ≈ 109, V ≈ 150). Ground truth per view: `uv`, the
// projection of the sticker centre (= the 3-D truth; what triangulation should recover) and
// `uv_disc`, the centre of the projected disc (its area centroid; what an unbiased blob centroid
// measures); renderer.h explains the supersampled coverage that makes the rendered centroid match.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "capture/frame.h"
#include "capture/yuv.h"
#include "muscle/deformer.h"
#include "muscle/eyes.h"
#include "muscle/face_io.h"
#include "muscle/script.h"
#include "synth/gaze_motion.h"
#include "synth/head_motion.h"
#include "synth/performer_variation.h"
#include "synth/renderer.h"
#include "synth/stereo_rig.h"
#include "synth/webcam.h"

namespace facecap {

// Lighting and skin tone; the performer can change from one to another mid-sequence.
struct Appearance {
  Lighting lighting;
  double skin_tone = 1.0;  // multiplies the face's skin_colour (e.g. 0.55 darker, 1.1 lighter)
};

// A hand passing in front of the face: an ellipsoid (palm ~85 × 190 × 32 mm) of the skin's
// colour moving in a straight line from `from_mm` to `to_mm` (offsets from the face centre at
// the base pose, world axes) during [start_s, start_s + duration_s].
struct HandOptions {
  bool enabled = false;
  double start_s = 1.0;
  double duration_s = 1.5;
  Eigen::Vector3d from_mm = Eigen::Vector3d(-280.0, 10.0, -120.0);
  Eigen::Vector3d to_mm = Eigen::Vector3d(280.0, 10.0, -120.0);
  Eigen::Vector3d semi_axes_mm = Eigen::Vector3d(42.0, 95.0, 16.0);
};

struct SynthOptions {
  StereoRigOptions rig;
  double fps = 30.0;
  std::uint64_t seed = 1;  // head motion, distractor placement and sensor noise
  double face_distance_mm = 1000.0;
  // The rig sees the face from this many degrees below its level (the cameras look up at it, as
  // from a desk below a monitor; negative: from above). The head stays on the rig's axis.
  double view_elevation_deg = 0.0;
  HeadMotionOptions head_motion;
  // Eye movements (synth/gaze_motion.h) over the script's gaze; off by default.
  GazeMotionOptions gaze;
  // Blinks (synth/gaze_motion.h) over the script's blink DOFs, for a face with eyelids; off by default.
  BlinkMotionOptions blinks;

  double marker_diameter_mm = 8.0;
  Eigen::Vector3f marker_rgb = Eigen::Vector3f(30.f, 60.f, 200.f) / 255.f;
  bool draw_eyes = true;

  Appearance appearance;
  Appearance appearance_after;        // used from appearance_change_s on
  double appearance_change_s = -1.0;  // < 0: never change
  double appearance_ramp_s = 0.0;     // 0: a step change; else a linear blend over this time

  Wall wall;
  int blue_distractors = 0;  // blue discs on the wall, placed by the seed away from the head
  HandOptions hand;

  double noise_sigma = 0.0;  // Gaussian sensor noise per BGR channel, grey levels (0 = none)
  RenderOptions render;
  YuvRange yuv_range = YuvRange::kStudio;
  bool keep_bgr = true;  // also return the BGR images the YUYV frames were made from
  // > 0: the noise on the static background is drawn once for this many frames and cycled, and
  // only the pixels the face, stickers and hand cover get fresh noise each frame — a live camera
  // costs the machine next to nothing, and the full-frame noise made the synthetic one take
  // ~0.7 of a core at 60 frames/s (the live demo and the soak use 16). 0: fresh noise on every
  // pixel of every frame, as sessions with ground truth are made. Needs keep_bgr = false.
  int background_noise_frames = 0;

  // What two webcams do to the images and their timestamps (synth/webcam.h); nothing by default.
  WebcamOptions webcam;

  // A performer whose face is not the given one (synth/performer_variation.h); null: the face
  // itself (the "self" performer).
  std::shared_ptr<const PerformerVariation> performer;

  // Whether an effect is rendered over the whole image every frame (the webcams' rolling shutter,
  // motion blur or defocus, the lens's distortion): such options cannot take cycled background
  // noise (background_noise_frames must be 0).
  bool NeedsFreshNoise() const;
  // Throws InputError naming the option at fault.
  void Check() const;
  // From `at_s` on (a 0.5 s ramp) the light dims and turns to the face's other side, shading one
  // eye's socket, and the skin reads `skin_tone_after` times the face's (`--lighting-change`).
  void DimAndTurnTheLight(double at_s, double skin_tone_after);
};

struct MarkerTruth {
  std::string name;
  int vertex = -1;
  Eigen::Vector3d point_in_world = Eigen::Vector3d::Zero();  // mm
  Eigen::Vector3d point_in_head = Eigen::Vector3d::Zero();   // mm
  std::array<StickerView, 2> views;                          // left, right
};

struct FrameTruth {
  std::int64_t frame = 0;
  double time_s = 0.0;
  Eigen::Isometry3d world_from_head = Eigen::Isometry3d::Identity();
  Eigen::VectorXd dofs;  // the face's full DOF vector (FaceModel::Dofs order)
  std::vector<MarkerTruth> markers;
  bool hand_active = false;
};

struct SynthFrame {
  // YUYV (BGR, decoded, with the webcam's Motion-JPEG), each camera stamped with its
  // capture time (frame/fps for the left), sequence = frame index.
  StereoFrame stereo;
  std::array<Image, 2> bgr;  // left, right (when keep_bgr)
  FrameTruth truth;
};

// A lens's warp: per pixel of the distorted image, where in the pinhole image it looks.
struct LensWarp {
  std::vector<float> x, y;  // row-major, width × height
};

class SyntheticPerformer {
 public:
  // Keeps a pointer to `face` (not owned; it must outlive the performer). The script's DOFs are
  // mapped onto the face by name (InputError for a DOF the face lacks). With
  // `options.performer`, the performer renders its own face made from `face` (face() is that).
  SyntheticPerformer(const FaceModel* face, Script performance, const SynthOptions& options);

  const FaceModel& face() const { return *face_; }
  const Script& script() const { return script_; }
  const SynthOptions& options() const { return options_; }
  const VirtualStereoRig& rig() const { return rig_; }
  const BlinkMotion& blink_motion() const { return blink_motion_; }
  const std::vector<WallDisc>& distractors() const { return distractors_; }

  // Frames covering the performance: floor(duration · fps) + 1.
  std::int64_t NaturalFrameCount() const;
  double FrameTime(std::int64_t frame) const { return static_cast<double>(frame) / options_.fps; }
  Eigen::VectorXd DofsAt(double t_s) const;
  Eigen::Isometry3d WorldFromHeadAt(double t_s) const;
  Appearance AppearanceAt(double t_s) const;
  // The hand at t, if it is in front of the face then.
  bool HandAt(double t_s, Ellipsoid* hand) const;

  // Renders frame `frame` (time frame / fps) with its ground truth. Not thread-safe (one
  // performer per thread); frames may be rendered in any order with identical results.
  void Render(std::int64_t frame, SynthFrame* out);
  // As Render, with the DOFs and head pose given instead of taken from the script and motion
  // (both cameras see that pose; their clocks still stamp the frames).
  void RenderPose(std::int64_t frame, const Eigen::VectorXd& dofs, const Eigen::Isometry3d& world_from_head,
                  SynthFrame* out);

 private:
  // Each view at its own pose (the pose at its camera's capture time).
  // With `timed` (Render only: the times are known), each view through the rolling shutter and
  // the exposure.
  void RenderViews(std::int64_t frame, const std::array<Eigen::VectorXd, 2>& dofs,
                   const std::array<Eigen::Isometry3d, 2>& world_from_head, SynthFrame* out, bool timed = false);
  // View `v` read out row band by row band from `t_view` on (one band with a global shutter),
  // each band the mean of the renders over its exposure, into timed_views_[v]; each sticker's
  // truth from the band that read it, at that band's capture time.
  void RenderTimedView(int v, double t_view, FrameTruth* truth);
  // The deformed face, eyes, stickers and hand at time t (fills the position workspaces).
  void BuildScene(double t, const Eigen::VectorXd& dofs, const Eigen::Isometry3d& world_from_head, Scene* scene,
                  bool* hand_active);
  void ApplyWebcamImage(int view, double t_view, Image* bgr) const;

  std::shared_ptr<const FaceModel> own_face_;  // the variation's face, when there is one
  const FaceModel* face_;
  Script script_;
  std::vector<int> mapping_;
  SynthOptions options_;
  VirtualStereoRig rig_;
  HeadMotion motion_;
  GazeMotion gaze_motion_;
  BlinkMotion blink_motion_;
  FaceDeformer deformer_;
  Eigen::Vector3d face_centre_world_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d centre_in_head_ = Eigen::Vector3d::Zero();
  std::vector<std::vector<int>> sticker_support_;  // per marker: vertices under the sticker
  std::vector<EyeMesh> eye_meshes_;
  std::vector<WallDisc> distractors_;
  std::array<ViewBuffers, 2> backgrounds_;
  // Workspaces.
  Eigen::Matrix3Xd model_positions_, model_normals_, world_positions_, world_normals_;
  std::vector<Eigen::Matrix3Xd> eye_positions_, eye_normals_;
  std::array<ViewBuffers, 2> views_;
  std::vector<std::array<Image, 2>> noisy_backgrounds_;  // YUYV, background_noise_frames of them
  std::array<LensWarp, 2> lens_maps_;                    // empty for an undistorted camera
  std::array<ViewBuffers, 2> lens_views_;                // the views through the lens
  std::array<ViewBuffers, 2> timed_views_;               // the views read out by a rolling shutter or exposed
  std::array<ViewBuffers, 2> defocus_views_;             // the views through a lens focused elsewhere
  Image region_bgr_, region_yuyv_;
};

// The performance named on the command line: one of the face's presets (neutral 1 s → apex over
// 1 s → hold 1 s → back over 1 s, ExpressionPerformance), `all` (every preset but neutral in
// turn), or a path to a muscle-parameter script (.fcs).
Script PerformanceByName(const LoadedFace& face, const std::string& name_or_path);

// Adds Gaussian noise (σ grey levels, seeded) to a float BGR buffer and rounds it into an 8-bit
// BGR image. The same (seed, stream) gives the same bytes.
void QuantiseWithNoise(const ViewBuffers& view, double sigma, std::uint64_t seed, std::uint64_t stream, Image* bgr);
// The same over `region` of the buffer only, into an image of the region's size (the whole
// buffer gives the bytes of the function above).
void QuantiseWithNoise(const ViewBuffers& view, const PixelRegion& region, double sigma, std::uint64_t seed,
                       std::uint64_t stream, Image* bgr);

}  // namespace facecap
