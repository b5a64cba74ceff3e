// Detection and the whole pipeline on synthetic 640×480 YUYV stereo frames of the default head
// (noise σ = 2, the six expressions, head motion), rendered once per process.
//
//   BM_DetectFullFrame         hand-written detector over both whole images
//   BM_DetectFullFrame_Baseline  OpenCV (cvtColor, LUT predicate, medianBlur,
//                                connectedComponentsWithStats) over both whole images
//   BM_DetectRoi               hand-written detector in the tracker's regions of interest
//                              (13 markers × 2 views, ±12 px around each) — tracking mode
//   BM_DetectRoi_Baseline      the same ROIs cut out and handed to the OpenCV formulation
//   BM_Pipeline                Pipeline::Process per stereo frame from memory (tracking, filter,
//                              head frame, RBF, IK, expression), the shipped configuration
//   BM_Pipeline_Baseline       the paper's configuration: full-frame detection every frame,
//                              3-frame mean filter, the anchor head frame, 200 transpose
//                              iterations of IK
//   BM_Triangulate / _Baseline  13 markers, linear + reprojection refinement vs cv::triangulatePoints
//   BM_HeadFrame / _Baseline    rigid fit of the 4 anchors vs Eigen::umeyama
//   BM_EyeStage                EyeTracker::Measure per stereo frame: both pupils in both views
//                              and the gaze (the pipeline's eye stage)
//   BM_EyeStage_Baseline       the same search windows through OpenCV: the luma plane cut out,
//                              cv::filter2D with the iris's disc-minus-ring kernel, minMaxLoc,
//                              and the pupil's cv::moments below the iris level
#include <benchmark/benchmark.h>

#include <Eigen/Core>
#include <cstring>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "pipeline/pipeline.h"
#include "synth/performer.h"
#include "synth/stereo_rig.h"
#include "tracking/head_frame.h"
#include "tracking/triangulation.h"

#include <Eigen/Geometry>
#include <memory>
#include <opencv2/imgproc.hpp>

namespace facecap {
namespace {

struct Fixture {
  LoadedFace face = LoadFace("default");
  std::vector<StereoFrame> frames;
  std::vector<FrameTruth> truth;
  StereoRig rig;
  NeutralReference neutral;
  std::unique_ptr<EyeTracker> eyes;           // as the pipeline calibrated them
  std::vector<Eigen::Isometry3d> head_poses;  // world_from_head per frame (identity before one)
};

const Fixture& Data() {
  static const Fixture* data = [] {
    auto* f = new Fixture;
    SynthOptions o;
    o.fps = 60.0;
    o.noise_sigma = 2.0;
    o.head_motion.enabled = true;
    o.keep_bgr = false;
    SyntheticPerformer performer(&f->face.face, PerformanceByName(f->face, "all"), o);
    f->rig = CalibrationOf(performer.rig());
    // 4 s: the neutral second, then into the first expression.
    for (std::int64_t k = 0; k < 240; ++k) {
      SynthFrame frame;
      performer.Render(k, &frame);
      f->frames.push_back(std::move(frame.stereo));
      f->truth.push_back(std::move(frame.truth));
    }
    Pipeline pipeline(&f->face, f->rig, ColourPredicate::DefaultBlue(), TemplateForFace(f->face.face));
    for (const StereoFrame& frame : f->frames)
      f->head_poses.push_back(pipeline.Process(frame).head_from_world.inverse());
    f->neutral = pipeline.neutral();
    if (pipeline.eye_tracker()) f->eyes = std::make_unique<EyeTracker>(*pipeline.eye_tracker());
    if (!f->neutral.valid) throw std::runtime_error("benchmark fixture: no neutral reference captured");
    return f;
  }();
  return *data;
}

const ColourPredicate& Predicate() {
  static const ColourPredicate p = ColourPredicate::DefaultBlue();
  return p;
}

std::array<std::vector<PixelRect>, 2> TruthRois(const FrameTruth& truth, int half) {
  std::array<std::vector<PixelRect>, 2> rois;
  for (const MarkerTruth& m : truth.markers) {
    for (int v = 0; v < 2; ++v) {
      const Eigen::Vector2d& p = m.views[v].uv;
      const int x = static_cast<int>(p.x()), y = static_cast<int>(p.y());
      rois[v].push_back(PixelRect{x - half, y - half, x + half + 1, y + half + 1}.Clipped(640, 480));
    }
  }
  return rois;
}

void BM_DetectFullFrame(benchmark::State& state) {
  const Fixture& d = Data();
  BlobDetector detector(&Predicate());
  std::size_t k = 60, blobs = 0;
  for (auto _ : state) {
    const StereoFrame& f = d.frames[k++ % d.frames.size()];
    blobs += detector.Detect(f.left.image).size() + detector.Detect(f.right.image).size();
  }
  state.counters["blobs/frame"] = static_cast<double>(blobs) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_DetectFullFrame)->Unit(benchmark::kMicrosecond);

void BM_DetectFullFrame_Baseline(benchmark::State& state) {
  const Fixture& d = Data();
  std::size_t k = 60, blobs = 0;
  for (auto _ : state) {
    const StereoFrame& f = d.frames[k++ % d.frames.size()];
    blobs += DetectBlobsOpenCv(f.left.image, Predicate()).size() + DetectBlobsOpenCv(f.right.image, Predicate()).size();
  }
  state.counters["blobs/frame"] = static_cast<double>(blobs) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_DetectFullFrame_Baseline)->Unit(benchmark::kMicrosecond);

void BM_DetectRoi(benchmark::State& state) {
  const Fixture& d = Data();
  BlobDetector detector(&Predicate());
  std::vector<std::array<std::vector<PixelRect>, 2>> rois;
  for (const FrameTruth& t : d.truth) rois.push_back(TruthRois(t, 12));
  std::size_t k = 60, blobs = 0;
  for (auto _ : state) {
    const std::size_t i = k++ % d.frames.size();
    blobs += detector.Detect(d.frames[i].left.image, rois[i][0]).size() +
             detector.Detect(d.frames[i].right.image, rois[i][1]).size();
  }
  state.counters["blobs/frame"] = static_cast<double>(blobs) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_DetectRoi)->Unit(benchmark::kMicrosecond);

// The OpenCV formulation on the same regions: each ROI is cut out (a view, no copy) and detected.
void BM_DetectRoi_Baseline(benchmark::State& state) {
  const Fixture& d = Data();
  std::vector<std::array<std::vector<PixelRect>, 2>> rois;
  for (const FrameTruth& t : d.truth) rois.push_back(TruthRois(t, 12));
  std::size_t k = 60, blobs = 0;
  Image crop;
  for (auto _ : state) {
    const std::size_t i = k++ % d.frames.size();
    for (int v = 0; v < 2; ++v) {
      const Image& image = v == 0 ? d.frames[i].left.image : d.frames[i].right.image;
      for (const PixelRect& r : rois[i][v]) {
        // YUYV pairs: start on an even column.
        const int x0 = r.x0 & ~1, w = ((r.x1 - x0) + 1) & ~1, h = r.height();
        if (w <= 0 || h <= 0 || x0 + w > image.width) continue;
        crop.format = image.format;
        crop.width = w;
        crop.height = h;
        crop.stride = image.stride;
        crop.data.resize(static_cast<std::size_t>(image.stride) * h);
        // The crop keeps the source's stride so each row is one contiguous copy.
        for (int y = 0; y < h; ++y) {
          std::memcpy(crop.data.data() + static_cast<std::size_t>(y) * image.stride, image.row(r.y0 + y) + 2 * x0,
                      static_cast<std::size_t>(2 * w));
        }
        blobs += DetectBlobsOpenCv(crop, Predicate()).size();
      }
    }
  }
  state.counters["blobs/frame"] = static_cast<double>(blobs) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_DetectRoi_Baseline)->Unit(benchmark::kMicrosecond);

void RunPipeline(benchmark::State& state, const PipelineOptions& options) {
  const Fixture& d = Data();
  std::int64_t frames = 0;
  double tracked = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    Pipeline pipeline(&d.face, d.rig, ColourPredicate::DefaultBlue(), TemplateForFace(d.face.face), options);
    pipeline.SetNeutral(d.neutral);
    state.ResumeTiming();
    for (const StereoFrame& f : d.frames) {
      const FrameRecord r = pipeline.Process(f);
      tracked += r.tracking_result.found;
      ++frames;
    }
  }
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
  state.counters["us/frame"] =
      benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["markers/frame"] = tracked / static_cast<double>(frames);
}

void BM_Pipeline(benchmark::State& state) { RunPipeline(state, PipelineOptions{}); }
BENCHMARK(BM_Pipeline)->Unit(benchmark::kMillisecond);

void BM_Pipeline_Baseline(benchmark::State& state) {
  PipelineOptions o;
  o.tracker.full_frame = true;
  o.filter.kind = FilterKind::kMovingAverage;
  o.head_frame = HeadFrameMode::kPaper;
  o.ik.method = IkMethod::kJacobianTranspose;
  o.ik.max_iterations = 200;
  o.ik.tolerance = 0.0;
  o.filter_head_pose = false;  // the paper places the markers by each frame's own head frame
  RunPipeline(state, o);
}
BENCHMARK(BM_Pipeline_Baseline)->Unit(benchmark::kMillisecond);

std::pair<std::vector<Eigen::Vector2d>, std::vector<Eigen::Vector2d>> TruthPixels(const FrameTruth& t) {
  std::vector<Eigen::Vector2d> l, r;
  for (const MarkerTruth& m : t.markers) {
    l.push_back(m.views[0].uv);
    r.push_back(m.views[1].uv);
  }
  return {l, r};
}

void BM_Triangulate(benchmark::State& state) {
  const Fixture& d = Data();
  const auto [l, r] = TruthPixels(d.truth[100]);
  for (auto _ : state) {
    for (std::size_t i = 0; i < l.size(); ++i) benchmark::DoNotOptimize(Triangulate(d.rig, l[i], r[i]));
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(l.size()));
}
BENCHMARK(BM_Triangulate)->Unit(benchmark::kMicrosecond);

// OpenCV: undistortPoints then triangulatePoints (linear only) for the same markers.
void BM_Triangulate_Baseline(benchmark::State& state) {
  const Fixture& d = Data();
  const auto [l, r] = TruthPixels(d.truth[100]);
  std::vector<cv::Point2d> pl, pr;
  for (std::size_t i = 0; i < l.size(); ++i) {
    pl.emplace_back(l[i].x() - 0.5, l[i].y() - 0.5);  // OpenCV: pixel centres at integers
    pr.emplace_back(r[i].x() - 0.5, r[i].y() - 0.5);
  }
  cv::Mat k1, k2, d1, d2, rot, trans;
  cv::eigen2cv(d.rig.left.k, k1);
  cv::eigen2cv(d.rig.right.k, k2);
  cv::eigen2cv(d.rig.left.distortion, d1);
  cv::eigen2cv(d.rig.right.distortion, d2);
  cv::eigen2cv(d.rig.r, rot);
  cv::eigen2cv(d.rig.t, trans);
  cv::Mat rt;
  cv::hconcat(rot, trans, rt);
  const cv::Mat p1 = k1 * cv::Mat::eye(3, 4, CV_64F), p2 = k2 * rt;
  for (auto _ : state) {
    std::vector<cv::Point2d> ul, ur;
    cv::undistortPoints(pl, ul, k1, d1, cv::noArray(), k1);
    cv::undistortPoints(pr, ur, k2, d2, cv::noArray(), k2);
    cv::Mat x;
    cv::triangulatePoints(p1, p2, ul, ur, x);
    benchmark::DoNotOptimize(x.data);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(l.size()));
}
BENCHMARK(BM_Triangulate_Baseline)->Unit(benchmark::kMicrosecond);

// The head frame: the least-squares rigid fit of the 4 anchors (neutral → this frame).
std::pair<Eigen::Matrix3Xd, Eigen::Matrix3Xd> AnchorPairs() {
  const Fixture& d = Data();
  Eigen::Matrix3Xd src(3, 4), dst(3, 4);
  int k = 0;
  for (const MarkerTruth& m : d.truth[100].markers) {
    if (k == 4) break;
    src.col(k) = m.point_in_head;
    dst.col(k) = m.point_in_world;
    ++k;
  }
  return {src, dst};
}

void BM_HeadFrame(benchmark::State& state) {
  const auto [src, dst] = AnchorPairs();
  for (auto _ : state) benchmark::DoNotOptimize(FitRigid(src, dst).rms);
}
BENCHMARK(BM_HeadFrame)->Unit(benchmark::kMicrosecond);

void BM_HeadFrame_Baseline(benchmark::State& state) {
  const auto [src, dst] = AnchorPairs();
  for (auto _ : state) {
    const Eigen::Matrix4d t = Eigen::umeyama(src, dst, false);
    benchmark::DoNotOptimize(t.data());
  }
}
BENCHMARK(BM_HeadFrame_Baseline)->Unit(benchmark::kMicrosecond);

void BM_EyeStage(benchmark::State& state) {
  const Fixture& d = Data();
  if (!d.eyes) {
    state.SkipWithError("the fixture's pipeline placed no eyes");
    return;
  }
  std::int64_t frames = 0, found = 0;
  for (auto _ : state) {
    for (size_t k = 60; k < d.frames.size(); ++k) {
      const GazeMeasurement g = d.eyes->Measure(d.frames[k], d.head_poses[k]);
      found += g.valid;
      ++frames;
    }
  }
  state.counters["us/frame"] =
      benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["measured"] = static_cast<double>(found) / static_cast<double>(frames);
}
BENCHMARK(BM_EyeStage)->Unit(benchmark::kMillisecond);

void BM_EyeStage_Baseline(benchmark::State& state) {
  const Fixture& d = Data();
  if (!d.eyes) {
    state.SkipWithError("the fixture's pipeline placed no eyes");
    return;
  }
  const EyeTrackerOptions options;
  std::int64_t frames = 0;
  double sum = 0.0;
  for (auto _ : state) {
    for (size_t k = 60; k < d.frames.size(); ++k) {
      const StereoFrame& f = d.frames[k];
      for (const EyeGeometry& eye : d.eyes->eyes()) {
        const Eigen::Vector3d pupil0 = d.head_poses[k] * (eye.centre_in_head + eye.radius_mm * eye.ForwardInHead());
        for (int v = 0; v < 2; ++v) {
          const CameraIntrinsics& cam = v == 0 ? d.rig.left : d.rig.right;
          const Image& image = v == 0 ? f.left.image : f.right.image;
          const Eigen::Vector3d in_cam = v == 0 ? pupil0 : d.rig.RightFromWorld(pupil0);
          const double px_per_mm = cam.k(0, 0) / in_cam.z();
          const Eigen::Vector2d e = cam.Project(in_cam);
          const double iris = eye.iris_radius_mm * px_per_mm;
          const int reach = static_cast<int>(std::ceil(options.search_radius_mm * px_per_mm + 1.6 * iris + 2.0));
          const cv::Rect roi =
              cv::Rect(static_cast<int>(e.x()) - reach, static_cast<int>(e.y()) - reach, 2 * reach + 1, 2 * reach + 1) &
              cv::Rect(0, 0, image.width, image.height);
          const cv::Mat yuyv(image.height, image.width, CV_8UC2, const_cast<std::uint8_t*>(image.data.data()),
                             static_cast<size_t>(image.stride));
          cv::Mat luma, response;
          cv::extractChannel(yuyv(roi), luma, 0);
          luma.convertTo(luma, CV_32F);
          const int kr = static_cast<int>(std::ceil(1.6 * iris));
          cv::Mat kernel(2 * kr + 1, 2 * kr + 1, CV_32F, cv::Scalar(0));
          cv::circle(kernel, {kr, kr}, kr, cv::Scalar(1), cv::FILLED);
          cv::circle(kernel, {kr, kr}, static_cast<int>(iris), cv::Scalar(-1), cv::FILLED);
          cv::filter2D(luma, response, CV_32F, kernel);
          cv::Point best;
          double lo = 0.0, hi = 0.0;
          cv::minMaxLoc(response, &lo, &hi, nullptr, &best);
          cv::Mat pupil;
          cv::threshold(luma, pupil, luma.at<float>(best) * 0.5, 255, cv::THRESH_BINARY_INV);
          const cv::Moments m = cv::moments(pupil, true);
          sum += m.m00 > 0 ? m.m10 / m.m00 : 0.0;
        }
      }
      ++frames;
    }
  }
  benchmark::DoNotOptimize(sum);
  state.counters["us/frame"] =
      benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_EyeStage_Baseline)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace facecap
