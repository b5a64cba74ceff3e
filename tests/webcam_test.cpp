// The synthetic webcam (synth/webcam.h) and the tracker's alignment of unsynchronised views
// (TrackerOptions::align_views).
#include "synth/webcam.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

#include "pipeline/offline.h"
#include "synth/performer.h"
#include "synth/stereo_rig.h"
#include "synth/synth_session.h"
#include "test_faces.h"
#include "tracking/blob_detector.h"
#include "tracking/colour_predicate.h"
#include "tracking/stereo_rig.h"
#include "util/error.h"

namespace facecap {
namespace {

TEST(Webcam, TheRightCameraCapturesAtItsOwnClock) {
  const LoadedFace face = LoadFace("default");
  SynthOptions o;
  o.head_motion.enabled = true;
  o.webcam.right_offset_ms = 16.0;
  o.webcam.right_drift_ppm = 500.0;
  SyntheticPerformer late(&face.face, PerformanceByName(face, "surprise"), o);
  SynthOptions sync_options = o;
  sync_options.webcam = WebcamOptions();
  SyntheticPerformer sync(&face.face, PerformanceByName(face, "surprise"), sync_options);

  const std::int64_t frame = 45;  // the jaw opening
  const double t = late.FrameTime(frame);
  const double t_right = t + 0.016 + 500e-6 * t;
  EXPECT_DOUBLE_EQ(o.webcam.CaptureTime(1, t), t_right);
  SynthFrame a, b;
  late.Render(frame, &a);
  EXPECT_EQ(a.stereo.left.timestamp_ns, std::llround(t * 1e9));
  EXPECT_EQ(a.stereo.right.timestamp_ns, std::llround(t_right * 1e9));
  // Each view shows the face at its camera's instant: the right one as the synchronised rig
  // would show the pose at t_right; the truth is the left camera's instant.
  sync.RenderPose(frame, sync.DofsAt(t_right), sync.WorldFromHeadAt(t_right), &b);
  double moved = 0.0;
  for (size_t k = 0; k < a.truth.markers.size(); ++k) {
    EXPECT_LT((a.truth.markers[k].views[1].uv - b.truth.markers[k].views[1].uv).norm(), 1e-9);
    moved = std::max(moved, (a.truth.markers[k].views[0].uv - b.truth.markers[k].views[0].uv).norm());
  }
  EXPECT_GT(moved, 0.3) << "the face must move within 16 ms for this test to mean anything";
  EXPECT_EQ(a.truth.time_s, t);
}

TEST(Webcam, AutomaticGainsWanderAndJumpWithinTheirSize) {
  WebcamOptions o;
  o.exposure_wander = 0.2;
  o.white_balance_wander = 0.1;
  double lo = 10.0, hi = 0.0, largest_step = 0.0, previous = 1.0;
  for (int i = 0; i < 3000; ++i) {
    const double t = i / 100.0;
    const ChannelGains g = AutoGains(o, 7, 0, t);
    lo = std::min({lo, g.g}), hi = std::max({hi, g.g});
    EXPECT_LE(std::abs(g.b / g.g - 1.0), 0.1 + 1e-12);
    EXPECT_LE(std::abs(g.r / g.g - 1.0), 0.1 + 1e-12);
    if (i > 0) largest_step = std::max(largest_step, std::abs(g.g - previous));
    previous = g.g;
  }
  EXPECT_GE(lo, 0.8 - 1e-12);
  EXPECT_LE(hi, 1.2 + 1e-12);
  EXPECT_GT(hi - lo, 0.1) << "over 30 s the exposure must move";
  EXPECT_GT(largest_step, 0.005) << "a jump moves the gain within a frame or two";
  // Seeded per camera, and the same again.
  EXPECT_NE(AutoGains(o, 7, 0, 5.0).r, AutoGains(o, 7, 1, 5.0).r);
  EXPECT_EQ(AutoGains(o, 7, 1, 5.0).r, AutoGains(o, 7, 1, 5.0).r);
  EXPECT_EQ(AutoGains(WebcamOptions(), 7, 0, 5.0).b, 1.0);

  Image bgr(4, 1, PixelFormat::kBgr);
  for (int i = 0; i < 12; ++i) bgr.data[i] = static_cast<std::uint8_t>(20 * i + 10);
  ApplyGains({2.0, 1.0, 0.5}, &bgr);
  EXPECT_EQ(bgr.data[0], 20);   // blue doubled
  EXPECT_EQ(bgr.data[1], 30);   // green kept
  EXPECT_EQ(bgr.data[2], 25);   // red halved
  EXPECT_EQ(bgr.data[9], 255);  // 190 · 2 saturates
}

TEST(Webcam, MotionJpegKeepsTheImageButSmearsItsColour) {
  Image bgr(64, 48, PixelFormat::kBgr);
  for (int y = 0; y < 48; ++y) {
    for (int x = 0; x < 64; ++x) {
      std::uint8_t* p = bgr.row(y) + 3 * x;
      const bool sticker = (x - 32) * (x - 32) + (y - 24) * (y - 24) <= 16;
      p[0] = sticker ? 200 : 120;
      p[1] = sticker ? 60 : 150;
      p[2] = sticker ? 30 : 200;
    }
  }
  Image jpeg = bgr;
  MotionJpegRoundTrip(75, &jpeg);
  ASSERT_EQ(jpeg.width, 64);
  double error = 0.0;
  for (size_t i = 0; i < bgr.data.size(); ++i) error += std::abs(int(jpeg.data[i]) - int(bgr.data[i]));
  error /= static_cast<double>(bgr.data.size());
  EXPECT_GT(error, 0.2) << "JPEG at quality 75 is lossy";
  EXPECT_LT(error, 8.0);
  EXPECT_THROW(MotionJpegRoundTrip(0, &jpeg), InputError);
  WebcamOptions bad;
  bad.jpeg_quality = 101;
  EXPECT_THROW(bad.Check(), InputError);
  bad = WebcamOptions();
  bad.right_offset_ms = 200.0;
  EXPECT_THROW(bad.Check(), InputError);
}

TEST(Webcam, ALensDistortsTheImagesAndTheTruthAlike) {
  const LoadedFace face = LoadFace("default");
  SynthOptions o;
  o.rig.distortion = {-0.6, 0.2, 0.002, -0.002, 0.0};  // strong, so that the face near the centre moves
  o.head_motion.enabled = true;
  SyntheticPerformer p(&face.face, PerformanceByName(face, "happiness"), o);
  EXPECT_TRUE(p.rig().left.Distorted());
  SynthFrame f;
  p.Render(40, &f);
  const ColourPredicate predicate = ColourPredicate::DefaultBlue();
  const BlobDetector detector(&predicate);
  const std::vector<Blob> blobs = detector.Detect(f.stereo.left.image);
  double worst = 0.0, moved = 0.0;
  for (const MarkerTruth& m : f.truth.markers) {
    const Eigen::Vector2d truth = m.views[0].uv_disc;
    double best = 1e9;
    for (const Blob& b : blobs) best = std::min(best, (Eigen::Vector2d(b.x, b.y) - truth).norm());
    worst = std::max(worst, best);
    const Eigen::Vector2d pinhole = p.rig().left.ProjectFromWorld(m.point_in_world);
    moved = std::max(moved, (pinhole - m.views[0].uv).norm());
  }
  std::cout << "lens: stickers moved up to " << moved << " px; detected within " << worst << " px of the truth\n";
  EXPECT_LT(worst, 0.25) << "every sticker is drawn where the distorted truth says";
  EXPECT_GT(moved, 1.0) << "the lens must move the stickers for this test to mean anything";
  EXPECT_EQ(CalibrationOf(p.rig()).left.distortion[0], -0.6);

  SynthOptions live = o;
  live.keep_bgr = false;
  live.background_noise_frames = 16;
  EXPECT_THROW(live.Check(), InputError);
}

// The surprise (the jaw opens 20 mm) with head motion, as a session of `frames`.
ProcessSummary Process(const LoadedFace& face, double offset_ms, bool align, const std::string& name, double k1 = 0.0,
                       const std::string& calib = "", double readout_ms = 0.0, double compensate_readout_ms = 0.0,
                       int jpeg_quality = 0, ChromaSampling decoded_chroma = ChromaSampling::kHalfBoth,
                       double exposure_ms = 0.0, double right_defocus_px = 0.0) {
  SynthOptions o;
  o.noise_sigma = 1.0;
  o.head_motion.enabled = true;
  o.seed = 4;
  o.rig.distortion[0] = k1;
  o.webcam.readout_ms = readout_ms;
  o.webcam.right_offset_ms = offset_ms;
  o.webcam.jpeg_quality = jpeg_quality;
  o.webcam.exposure_ms = exposure_ms;
  o.webcam.defocus_px[1] = right_defocus_px;
  SyntheticPerformer performer(&face.face, PerformanceByName(face, "surprise"), o);
  SynthSessionOptions so;
  so.frames = 100;
  so.face_spec = "default";
  const auto tmp = TestTempDir();
  WriteSynthSession(performer, so, tmp / name);
  ProcessOptions po;
  po.pipeline.tracker.align_views = align;
  po.pipeline.tracker.readout_ms = compensate_readout_ms;
  po.pipeline.tracker.decoded_chroma = decoded_chroma;
  if (!calib.empty()) {
    // The same rig without its distortion: a calibration that left the lens out.
    StereoRig rig = StereoRig::Load(tmp / name / "calib.yml");
    rig.left.distortion.setZero();
    rig.right.distortion.setZero();
    rig.Save(tmp / calib);
    po.calibration = tmp / calib;
  }
  return ProcessSession(tmp / name, tmp / (name + "_out"), po);
}

TEST(Webcam, UnsynchronisedCamerasAreTriangulatedAtOneInstant) {
  const LoadedFace face = LoadFace("default");
  const ProcessSummary sync = Process(face, 0.0, true, "sync");
  ASSERT_TRUE(sync.has_truth);
  for (double offset : {16.0, -16.0}) {
    const ProcessSummary raw = Process(face, offset, false, "raw");
    const ProcessSummary aligned = Process(face, offset, true, "aligned");
    std::cout << "offset " << offset << " ms: marker RMSE synchronised " << sync.marker_rmse_mm << ", as paired "
              << raw.marker_rmse_mm << ", aligned " << aligned.marker_rmse_mm << " mm\n";
    EXPECT_GE(aligned.tracked_fraction, 0.995);
    EXPECT_LE(aligned.marker_rmse_mm, 1.2 * sync.marker_rmse_mm) << offset;
    EXPECT_GT(raw.marker_rmse_mm, 1.5 * aligned.marker_rmse_mm) << "the offset must matter: " << offset;
  }
}

// Motion-JPEG at quality 75 (4:2:0 chroma): the stickers stay tracked, and placed by luma inside
// the chroma's footprint they are measured better than by each pixel pair's chroma, as for a
// YUYV camera (docs/method.md "Motion-JPEG").
TEST(Webcam, MotionJpegStickersArePlacedByTheirLuma) {
  const LoadedFace face = LoadFace("default");
  const ProcessSummary luma = Process(face, 0.0, true, "jpeg_luma", 0.0, "", 0.0, 0.0, 75);
  const ProcessSummary pairs =
      Process(face, 0.0, true, "jpeg_pairs", 0.0, "", 0.0, 0.0, 75, ChromaSampling::kHalfHorizontal);
  std::cout << "Motion-JPEG 75: tracked " << luma.tracked_fraction << ", marker RMSE " << luma.marker_rmse_mm
            << " mm, static jitter " << luma.static_jitter_mm << " mm (by pair chroma: tracked "
            << pairs.tracked_fraction << ", " << pairs.marker_rmse_mm << " mm, jitter " << pairs.static_jitter_mm
            << " mm)\n";
  EXPECT_GE(luma.tracked_fraction, 0.95);
  EXPECT_LT(luma.marker_rmse_mm, 0.8 * pairs.marker_rmse_mm);
}

TEST(Webcam, AWideLensIsUndistortedFromTheCalibration) {
  const LoadedFace face = LoadFace("default");
  const ProcessSummary sync = Process(face, 0.0, true, "plain");
  const ProcessSummary lens = Process(face, 0.0, true, "lens", -0.2);
  const ProcessSummary ignored = Process(face, 0.0, true, "ignored", -0.2, "no_distortion.yml");
  std::cout << "k1 = -0.2: marker RMSE " << lens.marker_rmse_mm << " mm (no lens " << sync.marker_rmse_mm
            << ", distortion left out of the calibration " << ignored.marker_rmse_mm << ")\n";
  EXPECT_GE(lens.tracked_fraction, 0.995);
  EXPECT_LE(lens.marker_rmse_mm, 0.6);
  EXPECT_GT(ignored.marker_rmse_mm, 2.0 * lens.marker_rmse_mm) << "the lens must matter";
}

TEST(Webcam, ARollingShutterReadsRowsOutInTurnAndTheTrackerUndoesIt) {
  const LoadedFace face = LoadFace("default");
  // The truth of each sticker is the band of rows that read it out: the detected centroids lie
  // on it, and the head has moved between the top and the bottom of the image.
  SynthOptions o;
  o.head_motion.enabled = true;
  o.webcam.readout_ms = 30.0;
  SyntheticPerformer p(&face.face, PerformanceByName(face, "surprise"), o);
  SynthOptions global = o;
  global.webcam.readout_ms = 0.0;
  SyntheticPerformer g(&face.face, PerformanceByName(face, "surprise"), global);
  SynthFrame f, fg;
  p.Render(45, &f);
  g.Render(45, &fg);
  const ColourPredicate predicate = ColourPredicate::DefaultBlue();
  const BlobDetector detector(&predicate);
  const std::vector<Blob> blobs = detector.Detect(f.stereo.left.image);
  double worst = 0.0, moved = 0.0;
  for (size_t k = 0; k < f.truth.markers.size(); ++k) {
    const Eigen::Vector2d truth = f.truth.markers[k].views[0].uv_disc;
    double best = 1e9;
    for (const Blob& b : blobs) best = std::min(best, (Eigen::Vector2d(b.x, b.y) - truth).norm());
    worst = std::max(worst, best);
    moved = std::max(moved, (truth - fg.truth.markers[k].views[0].uv_disc).norm());
    EXPECT_LT((f.truth.markers[k].point_in_world - fg.truth.markers[k].point_in_world).norm(), 1e-9)
        << "the 3-D truth is the frame's first row's instant";
  }
  std::cout << "rolling shutter: stickers moved up to " << moved << " px; detected within " << worst << " px\n";
  EXPECT_LT(worst, 0.25);
  EXPECT_GT(moved, 0.3) << "the face must move during the readout for this test to mean anything";

  // Through the pipeline: with the readout given, the markers are measured at the frame's instant.
  const ProcessSummary sync = Process(face, 0.0, true, "global");
  const ProcessSummary raw = Process(face, 0.0, true, "rolling", 0.0, "", 20.0, 0.0);
  const ProcessSummary undone = Process(face, 0.0, true, "undone", 0.0, "", 20.0, 20.0);
  std::cout << "20 ms rolling shutter: marker RMSE " << raw.marker_rmse_mm << " mm, with the readout "
            << undone.marker_rmse_mm << " (global shutter " << sync.marker_rmse_mm << ")\n";
  EXPECT_GE(undone.tracked_fraction, 0.995);
  EXPECT_LE(undone.marker_rmse_mm, 1.2 * sync.marker_rmse_mm);
  EXPECT_LT(undone.marker_rmse_mm, raw.marker_rmse_mm);
}

// The detected left-view centroid nearest each sticker's truth: the worst distance (px).
double WorstCentroidError(const SynthFrame& f, int view) {
  const ColourPredicate predicate = ColourPredicate::DefaultBlue();
  const BlobDetector detector(&predicate);
  const std::vector<Blob> blobs = detector.Detect(view == 0 ? f.stereo.left.image : f.stereo.right.image);
  double worst = 0.0;
  for (const MarkerTruth& m : f.truth.markers) {
    double best = 1e9;
    for (const Blob& b : blobs) best = std::min(best, (Eigen::Vector2d(b.x, b.y) - m.views[view].uv_disc).norm());
    worst = std::max(worst, best);
  }
  return worst;
}

TEST(Webcam, MotionBlurSmearsAboutTheCaptureTimeAndDefocusSpreadsOneCamera) {
  const LoadedFace face = LoadFace("default");
  SynthOptions o;
  o.head_motion.enabled = true;
  o.noise_sigma = 0.0;
  SyntheticPerformer sharp(&face.face, PerformanceByName(face, "surprise"), o);
  SynthOptions blurred_options = o;
  blurred_options.webcam.exposure_ms = 33.0;  // a 30 frames/s webcam in a dim room
  EXPECT_EQ(blurred_options.webcam.ExposureSamples(), 19);
  SyntheticPerformer blurred(&face.face, PerformanceByName(face, "surprise"), blurred_options);
  SynthOptions defocus_options = o;
  defocus_options.webcam.defocus_px = {0.0, 2.0};
  SyntheticPerformer defocused(&face.face, PerformanceByName(face, "surprise"), defocus_options);

  const std::int64_t frame = 45;  // the jaw opening, the head moving
  SynthFrame a, b, c;
  sharp.Render(frame, &a);
  blurred.Render(frame, &b);
  defocused.Render(frame, &c);
  // The truth is the capture time's, whatever the shutter and the lens do.
  for (size_t k = 0; k < a.truth.markers.size(); ++k) {
    for (int v = 0; v < 2; ++v) {
      EXPECT_LT((a.truth.markers[k].views[v].uv - b.truth.markers[k].views[v].uv).norm(), 1e-9);
      EXPECT_LT((a.truth.markers[k].views[v].uv - c.truth.markers[k].views[v].uv).norm(), 1e-9);
    }
  }
  // The shutter's time smears the moving face: the frames differ, and each sticker's smear is
  // centred on where it is at the capture time.
  EXPECT_NE(a.stereo.left.image.data, b.stereo.left.image.data);
  const double sharp_error = WorstCentroidError(a, 0), blur_error = WorstCentroidError(b, 0);
  std::cout << "33 ms exposure: centroids within " << blur_error << " px of the truth (instant: " << sharp_error
            << ")\n";
  EXPECT_LT(blur_error, 0.25);
  SynthFrame opened, closing;
  const double t = sharp.FrameTime(frame);
  sharp.RenderPose(frame, sharp.DofsAt(t - 0.0165), sharp.WorldFromHeadAt(t - 0.0165), &opened);
  sharp.RenderPose(frame, sharp.DofsAt(t + 0.0165), sharp.WorldFromHeadAt(t + 0.0165), &closing);
  double smear = 0.0;
  for (size_t k = 0; k < a.truth.markers.size(); ++k) {
    smear = std::max(smear, (opened.truth.markers[k].views[0].uv - closing.truth.markers[k].views[0].uv).norm());
  }
  EXPECT_GT(smear, 0.5) << "the face must move during the exposure for this test to mean anything";
  // The defocus is the right camera's only: the left view is the sharp one, byte for byte; the
  // right view's stickers spread and stay found. A disc is symmetric, but beside the open mouth
  // the blur mixes the dark lip line into the lower lip's sticker: measured 0.36 px off at a
  // 2 px radius (0.10 px sharp), the other stickers within 0.16 px.
  EXPECT_EQ(a.stereo.left.image.data, c.stereo.left.image.data);
  EXPECT_NE(a.stereo.right.image.data, c.stereo.right.image.data);
  std::cout << "right camera defocused by 2 px: centroids within " << WorstCentroidError(c, 1)
            << " px of the truth (sharp: " << WorstCentroidError(a, 1) << ")\n";
  EXPECT_LT(WorstCentroidError(c, 1), 0.5);

  // The disc itself: an impulse spreads over radius r (plus the pixel it partly covers) and its
  // sum is kept.
  std::vector<float> impulse(3 * 21 * 21, 0.0f);
  impulse[3 * (10 * 21 + 10) + 0] = 100.0f;
  DefocusDisc(3.0, 21, 21, &impulse);
  double sum = 0.0, beyond = 0.0;
  for (int y = 0; y < 21; ++y) {
    for (int x = 0; x < 21; ++x) {
      const float value = impulse[3 * (y * 21 + x)];
      sum += value;
      if (std::hypot(x - 10, y - 10) > 3.0 + 0.75) beyond += value;
    }
  }
  EXPECT_NEAR(sum, 100.0, 1e-3);
  EXPECT_EQ(beyond, 0.0);
  EXPECT_GT(impulse[3 * (10 * 21 + 13)], 0.0f) << "the disc reaches its radius";

  // Bad options are refused naming what: too long an exposure, a negative radius, and either
  // with the live demo's cycled noise.
  WebcamOptions bad;
  bad.exposure_ms = 200.0;
  EXPECT_THROW(bad.Check(), InputError);
  bad = WebcamOptions();
  bad.defocus_px[1] = -1.0;
  EXPECT_THROW(bad.Check(), InputError);
  SynthOptions live = blurred_options;
  live.keep_bgr = false;
  live.background_noise_frames = 16;
  EXPECT_THROW(live.Check(), InputError);
}

// Through the pipeline: a 33 ms exposure keeps every marker tracked and measured as well as an
// instant's shutter does; a right camera out of focus by 1.5 px keeps them tracked but measured
// worse (the lip stickers beside the open mouth, above; no compensation is made for it).
TEST(Webcam, BlurredCamerasAreTrackedAsWellAsSharpOnes) {
  const LoadedFace face = LoadFace("default");
  const ProcessSummary sharp = Process(face, 0.0, true, "sharp");
  const ProcessSummary blur = Process(face, 0.0, true, "blur", 0.0, "", 0.0, 0.0, 0, ChromaSampling::kHalfBoth, 33.0);
  const ProcessSummary defocus =
      Process(face, 0.0, true, "defocus", 0.0, "", 0.0, 0.0, 0, ChromaSampling::kHalfBoth, 0.0, 1.5);
  std::cout << "marker RMSE: sharp " << sharp.marker_rmse_mm << ", 33 ms exposure " << blur.marker_rmse_mm
            << ", right camera defocused by 1.5 px " << defocus.marker_rmse_mm << " mm\n";
  EXPECT_GE(blur.tracked_fraction, 0.995);
  EXPECT_LE(blur.marker_rmse_mm, 1.1 * sharp.marker_rmse_mm);
  EXPECT_GE(defocus.tracked_fraction, 0.995);
  EXPECT_LE(defocus.marker_rmse_mm, 1.6 * sharp.marker_rmse_mm);
}

}  // namespace
}  // namespace facecap
