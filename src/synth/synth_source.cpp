#include "synth/synth_source.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <thread>

#include <opencv2/imgproc.hpp>

#include "capture/camera_stream.h"
#include "capture/yuv.h"
#include "util/error.h"

namespace facecap {

std::unique_ptr<IndexedStereoSource> MakeSynthStereoSource(std::unique_ptr<SyntheticPerformer> performer,
                                                           const SynthSourceOptions& options) {
  if (!performer) throw InputError("synthetic source: no performer given");
  const std::int64_t count = options.frames >= 0 ? options.frames : performer->NaturalFrameCount();
  SourceInfo info;
  info.kind = "synthetic";
  info.description = "synthetic performer (" + performer->face().name + ", " +
                     std::to_string(performer->options().rig.width) + "x" +
                     std::to_string(performer->options().rig.height) + ")";
  info.cameras = {"synthetic left", "synthetic right"};
  info.width = performer->options().rig.width;
  info.height = performer->options().rig.height;
  // Motion-JPEG arrives decoded, as BGR (synth/webcam.h).
  info.format = performer->options().webcam.jpeg_quality > 0 ? PixelFormat::kBgr : PixelFormat::kYuyv;
  const WebcamOptions& w = performer->options().webcam;
  std::string effects;
  auto add = [&effects](const std::string& e) { effects += (effects.empty() ? "" : ", ") + e; };
  auto ms = [](double v) { return std::to_string(static_cast<int>(std::lround(v))) + " ms"; };
  if (w.right_offset_ms != 0.0) add("right camera " + ms(w.right_offset_ms) + " ahead");
  if (w.jpeg_quality > 0) add("Motion-JPEG " + std::to_string(w.jpeg_quality));
  if (w.exposure_wander > 0.0 || w.white_balance_wander > 0.0) add("automatic exposure and white balance");
  if (w.readout_ms > 0.0) add("rolling shutter " + ms(w.readout_ms));
  if (w.exposure_ms > 0.0) add("exposure " + ms(w.exposure_ms));
  if (w.defocus_px[0] > 0.0 || w.defocus_px[1] > 0.0) add("defocus");
  if (!effects.empty()) info.description += " through webcams: " + effects;
  info.live = true;
  IndexedStereoSource::Options pacing = options.pacing;
  pacing.fps = performer->options().fps;
  // The performer is shared by the fetch function; one consumer thread renders (Render is not
  // thread-safe, and Next() is called from one thread).
  std::shared_ptr<SyntheticPerformer> shared(std::move(performer));
  auto frame_buffer = std::make_shared<SynthFrame>();
  auto fetch = [shared, frame_buffer](std::int64_t i, StereoFrame* out) {
    shared->Render(i, frame_buffer.get());
    *out = std::move(frame_buffer->stereo);
    frame_buffer->stereo = StereoFrame{};  // Render sizes its output afresh
    return true;
  };
  return std::make_unique<IndexedStereoSource>(count, std::move(fetch), std::move(info), pacing);
}

}  // namespace facecap

namespace facecap {

void ChessboardSourceOptions::Check() const {
  rig.Check();
  pacing.Check();
  if (columns < 2 || rows < 2) {
    throw InputError("chessboard: " + std::to_string(columns) + "x" + std::to_string(rows) +
                     " inner corners; give at least 2x2");
  }
  if (!(square_mm > 0.0)) throw InputError("chessboard: square size must be positive (mm)");
  if (poses < 1) throw InputError("chessboard: at least one pose is needed");
}

std::unique_ptr<IndexedStereoSource> MakeChessboardSource(const ChessboardSourceOptions& options) {
  options.Check();
  const VirtualStereoRig rig = MakeStereoRig(options.rig);
  // The board texture: squares of `kSquarePx`, a white margin of one square all round.
  constexpr int kSquarePx = 24;
  const int squares_x = options.columns + 1, squares_y = options.rows + 1;
  auto texture = std::make_shared<cv::Mat>((squares_y + 2) * kSquarePx, (squares_x + 2) * kSquarePx, CV_8UC3,
                                           cv::Scalar(235, 235, 235));
  for (int y = 0; y < squares_y; ++y) {
    for (int x = 0; x < squares_x; ++x) {
      if ((x + y) % 2 == 0) {
        cv::rectangle(*texture, cv::Rect((x + 1) * kSquarePx, (y + 1) * kSquarePx, kSquarePx, kSquarePx),
                      cv::Scalar(25, 25, 25), cv::FILLED);
      }
    }
  }
  // Texture pixel → board plane (mm), board centred on its origin.
  const double mm_per_px = options.square_mm / kSquarePx;
  Eigen::Matrix3d board_from_texture;
  board_from_texture << mm_per_px, 0, -0.5 * texture->cols * mm_per_px, 0, mm_per_px, -0.5 * texture->rows * mm_per_px,
      0, 0, 1;
  const Eigen::Vector3d centre = rig.Midpoint();
  const int poses = options.poses;
  auto fetch = [rig, texture, board_from_texture, centre, poses](std::int64_t i, StereoFrame* frame) {
    // Deterministic spread of poses over the view: a golden-angle spiral of offsets and tilts.
    const double k = static_cast<double>(i) + 0.5;
    const double a = 2.39996 * k;
    const double radius = std::sqrt(k / poses);
    const Eigen::Vector3d offset(120.0 * radius * std::cos(a), 90.0 * radius * std::sin(a),
                                 650.0 + 300.0 * std::fmod(0.618 * k, 1.0));
    const double tilt = 25.0 * M_PI / 180.0;
    const Eigen::Matrix3d r = (Eigen::AngleAxisd(tilt * std::sin(a + 1.0), Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(tilt * std::cos(a * 1.3), Eigen::Vector3d::UnitX()))
                                  .toRotationMatrix();
    const Eigen::Vector3d t = centre + offset;
    for (int v = 0; v < 2; ++v) {
      const PinholeCamera& cam = v == 0 ? rig.left : rig.right;
      const Eigen::Matrix3d cam_r = cam.cam_from_world.linear() * r;
      const Eigen::Vector3d cam_t = cam.cam_from_world * t;
      Eigen::Matrix3d plane;
      plane.col(0) = cam_r.col(0);
      plane.col(1) = cam_r.col(1);
      plane.col(2) = cam_t;
      const Eigen::Matrix3d h = cam.k * plane * board_from_texture;  // OpenCV's pixels, as cv::warpPerspective
      cv::Mat hm(3, 3, CV_64F);
      for (int row = 0; row < 3; ++row) {
        for (int col = 0; col < 3; ++col) hm.at<double>(row, col) = h(row, col);
      }
      Image bgr(cam.width, cam.height, PixelFormat::kBgr);
      cv::Mat out(cam.height, cam.width, CV_8UC3, bgr.data.data(), static_cast<size_t>(bgr.stride));
      cv::warpPerspective(*texture, out, hm, out.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT,
                          cv::Scalar(110, 115, 120));
      CameraFrame& cf = v == 0 ? frame->left : frame->right;
      BgrToYuyv(bgr, &cf.image);
      cf.timestamp_ns = 0;
      cf.sequence = static_cast<std::uint64_t>(i);
    }
    return true;
  };
  SourceInfo info;
  info.kind = "synthetic";
  info.description = "synthetic chessboard (" + std::to_string(options.columns) + "x" + std::to_string(options.rows) +
                     " corners, " + std::to_string(options.poses) + " poses)";
  info.cameras = {"synthetic left", "synthetic right"};
  info.width = options.rig.width;
  info.height = options.rig.height;
  info.format = PixelFormat::kYuyv;
  info.live = true;
  return std::make_unique<IndexedStereoSource>(options.poses, std::move(fetch), std::move(info), options.pacing);
}

}  // namespace facecap
