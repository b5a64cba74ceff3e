#include "synth/synth_session.h"

#include "capture/session_writer.h"

#include <chrono>
#include <cstdio>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "muscle/performance.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/json_util.h"

namespace facecap {
namespace {

Json MatrixJson(const Eigen::MatrixXd& m) {
  Json rows = Json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    Json row = Json::array();
    for (Eigen::Index c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    rows.push_back(row);
  }
  return rows;
}

Json CameraJson(const char* name, const PinholeCamera& cam) {
  Json j;
  j["name"] = name;
  j["image_size"] = {cam.width, cam.height};
  j["K"] = MatrixJson(cam.k);
  j["distortion"] = Json(std::vector<double>(cam.distortion.data(), cam.distortion.data() + cam.distortion.size()));
  j["R"] = MatrixJson(cam.cam_from_world.linear());
  j["T"] = FromVec3(cam.cam_from_world.translation());
  return j;
}

Json LightingJson(const Appearance& a) {
  Json j;
  j["to_light"] = FromVec3(a.lighting.to_light.normalized());
  j["ambient"] = a.lighting.ambient;
  j["diffuse"] = a.lighting.diffuse;
  j["colour"] = FromVec3(a.lighting.colour.cast<double>());
  j["skin_tone"] = a.skin_tone;
  return j;
}

Json SynthJson(const SyntheticPerformer& p, const SynthSessionOptions& o, std::int64_t frames) {
  const SynthOptions& so = p.options();
  const VirtualStereoRig& rig = p.rig();
  Json j;
  j["format"] = "facecap.synth";
  j["version"] = 1;
  j["face"] = o.face_spec.empty() ? p.face().name : o.face_spec;
  j["performance"] = o.performance_name;
  j["fps"] = so.fps;
  j["frames"] = frames;
  j["seed"] = so.seed;
  j["rig"] = {{"world", "left camera (OpenCV axes, mm)"},
              {"baseline_mm", rig.Baseline()},
              {"vertical", so.rig.vertical},
              {"cameras", {CameraJson("left", rig.left), CameraJson("right", rig.right)}}};
  j["yuv"] = {{"layout", "YUYV (Y0 U Y1 V)"},
              {"standard", "BT.601"},
              {"range", so.yuv_range == YuvRange::kStudio ? "studio" : "full"}};
  j["frames_file"] = "frames.bin";
  j["calibration"] = "calib.yml";
  if (o.png_previews) j["previews"] = {{"left", "left/%06d.png"}, {"right", "right/%06d.png"}};
  j["ground_truth"] = "ground_truth.csv";
  j["dofs"] = "dofs_truth.csv";
  j["head_pose"] = "head_pose_truth.csv";
  j["sticker"] = {{"diameter_mm", so.marker_diameter_mm},
                  {"rgb", FromVec3((255.0 * so.marker_rgb.cast<double>()).eval())},
                  {"ground_truth_2d",
                   "uv: projection of the sticker centre; disc_uv: centre "
                   "(area centroid) of the projected disc"}};
  Json markers = Json::array();
  for (const MarkerSpec& m : p.face().rig.markers) markers.push_back(m.name);
  j["markers"] = markers;
  j["dof_names"] = p.face().DofNames();
  Json opt;
  opt["face_distance_mm"] = so.face_distance_mm;
  opt["head_motion"] = {{"enabled", so.head_motion.enabled},
                        {"max_rotation_deg", so.head_motion.max_rotation_deg},
                        {"max_translation_mm", so.head_motion.max_translation_mm}};
  opt["gaze"] = {{"enabled", so.gaze.enabled},
                 {"start_s", so.gaze.start_s},
                 {"max_yaw_deg", so.gaze.max_yaw_deg},
                 {"max_pitch_deg", so.gaze.max_pitch_deg},
                 {"min_fixation_s", so.gaze.min_fixation_s},
                 {"max_fixation_s", so.gaze.max_fixation_s},
                 {"saccade_speed_deg_s", so.gaze.saccade_speed_deg_s}};
  opt["blinks"] = {{"enabled", so.blinks.enabled},
                   {"start_s", so.blinks.start_s},
                   {"min_interval_s", so.blinks.min_interval_s},
                   {"max_interval_s", so.blinks.max_interval_s},
                   {"close_s", so.blinks.close_s},
                   {"closed_s", so.blinks.closed_s},
                   {"open_s", so.blinks.open_s}};
  opt["noise_sigma"] = so.noise_sigma;
  opt["blur_sigma_px"] = so.render.blur_sigma_px;
  opt["sticker_supersampling"] = so.render.sticker_supersampling;
  opt["appearance"] = LightingJson(so.appearance);
  if (so.appearance_change_s >= 0.0) {
    opt["appearance_after"] = LightingJson(so.appearance_after);
    opt["appearance_change_s"] = so.appearance_change_s;
    opt["appearance_ramp_s"] = so.appearance_ramp_s;
  }
  opt["wall"] = {{"distance_mm", so.wall.distance_mm}, {"gradient", so.wall.gradient}};
  Json discs = Json::array();
  for (const WallDisc& d : p.distractors()) {
    discs.push_back({{"centre", FromVec3(d.centre)}, {"radius_mm", d.radius_mm}});
  }
  opt["blue_distractors"] = discs;
  if (so.hand.enabled) {
    opt["hand"] = {{"start_s", so.hand.start_s},
                   {"duration_s", so.hand.duration_s},
                   {"from_mm", FromVec3(so.hand.from_mm)},
                   {"to_mm", FromVec3(so.hand.to_mm)},
                   {"semi_axes_mm", FromVec3(so.hand.semi_axes_mm)}};
  }
  const WebcamOptions& w = so.webcam;
  opt["webcam"] = {{"right_offset_ms", w.right_offset_ms},
                   {"right_drift_ppm", w.right_drift_ppm},
                   {"jpeg_quality", w.jpeg_quality},
                   {"exposure_wander", w.exposure_wander},
                   {"white_balance_wander", w.white_balance_wander},
                   {"jump_interval_s", w.jump_interval_s},
                   {"readout_ms", w.readout_ms},
                   {"readout_bands", w.readout_bands},
                   {"exposure_ms", w.exposure_ms},
                   {"exposure_samples", w.ExposureSamples()},
                   {"defocus_px", {w.defocus_px[0], w.defocus_px[1]}}};
  j["options"] = opt;
  return j;
}

std::string FrameName(std::int64_t frame, const char* ext) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%06lld.%s", static_cast<long long>(frame), ext);
  return buf;
}

class CsvFile {
 public:
  explicit CsvFile(std::filesystem::path path) : path_(std::move(path)), out_(path_) {
    if (!out_) throw InputError(path_.string() + ": cannot open for writing");
  }
  std::ofstream& out() { return out_; }
  void Close() {
    out_.close();
    if (!out_) throw InputError(path_.string() + ": write failed");
  }

 private:
  std::filesystem::path path_;
  std::ofstream out_;
};

}  // namespace

std::string SyntheticSessionFace(const std::filesystem::path& dir) {
  const std::filesystem::path path = dir / "synth.json";
  if (!std::filesystem::is_regular_file(path)) return "";
  const Json j = ParseJson(ReadTextFile(path), path.string());
  return j.is_object() && j.contains("face") && j["face"].is_string() ? j["face"].get<std::string>() : "";
}

void WritePng(const Image& bgr, const std::filesystem::path& path) {
  if (bgr.format != PixelFormat::kBgr) throw InputError(path.string() + ": WritePng needs BGR");
  const cv::Mat mat(bgr.height, bgr.width, CV_8UC3, const_cast<std::uint8_t*>(bgr.data.data()),
                    static_cast<size_t>(bgr.stride));
  bool ok = false;
  try {
    ok = cv::imwrite(path.string(), mat);
  } catch (const cv::Exception& e) {
    throw InputError(path.string() + ": cannot write PNG (" + e.what() + ")");
  }
  if (!ok) throw InputError(path.string() + ": cannot write PNG");
}

std::string SynthSessionSummary::Report() const {
  std::ostringstream s;
  s << frames << " stereo frames in " << total_seconds << " s (rendering "
    << (frames > 0 ? 1000.0 * render_seconds / frames : 0.0) << " ms/frame)";
  return s.str();
}

SynthSessionSummary WriteSynthSession(SyntheticPerformer& performer, const SynthSessionOptions& options,
                                      const std::filesystem::path& dir) {
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  const std::int64_t frames = options.frames >= 0 ? options.frames : performer.NaturalFrameCount();
  {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) throw InputError(dir.string() + ": cannot create folder (" + ec.message() + ")");
  }
  if (options.png_previews) {
    for (const char* sub : {"left", "right"}) {
      std::error_code ec;
      std::filesystem::create_directories(dir / sub, ec);
      if (ec) throw InputError((dir / sub).string() + ": cannot create folder (" + ec.message() + ")");
    }
  }
  WriteFileAtomic(dir / "synth.json", SynthJson(performer, options, frames).dump(2) + "\n");
  CalibrationOf(performer.rig()).Save(dir / "calib.yml");
  SessionMetadata metadata;
  metadata.source = "synthetic performer (" + options.performance_name + ")";
  metadata.cameras = {{"left", "synthetic"}, {"right", "synthetic"}};
  metadata.width = performer.rig().left.width;
  metadata.height = performer.rig().left.height;
  metadata.pixel_format = PixelFormat::kYuyv;
  metadata.fps = performer.options().fps;
  metadata.calibration = "calib.yml";
  metadata.extra["ground_truth"] = "ground_truth.csv";
  metadata.extra["synth"] = "synth.json";
  SessionWriter writer(dir, metadata);

  CsvFile truth(dir / "ground_truth.csv");
  CsvFile dofs(dir / "dofs_truth.csv");
  CsvFile poses(dir / "head_pose_truth.csv");
  truth.out() << "frame,time_s,marker,name,world_x,world_y,world_z,head_x,head_y,head_z,"
                 "left_u,left_v,right_u,right_v,left_disc_u,left_disc_v,right_disc_u,right_disc_v,"
                 "left_visible,right_visible,left_state,right_state,occluded\n";
  dofs.out() << DofsCsvHeader(performer.face().DofNames(), /*with_residual=*/false);
  poses.out() << "frame,time_s,r00,r01,r02,r10,r11,r12,r20,r21,r22,tx,ty,tz\n";

  SynthSessionSummary summary;
  SynthFrame frame;
  Image bgr;
  char line[512];
  for (std::int64_t f = 0; f < frames; ++f) {
    const auto t0 = Clock::now();
    performer.Render(f, &frame);
    summary.render_seconds += std::chrono::duration<double>(Clock::now() - t0).count();
    const FrameTruth& t = frame.truth;
    writer.Append(frame.stereo);
    for (int v = 0; options.png_previews && v < 2; ++v) {
      const Image& image = v == 0 ? frame.stereo.left.image : frame.stereo.right.image;
      if (image.format == PixelFormat::kBgr) {
        WritePng(image, dir / (v == 0 ? "left" : "right") / FrameName(f, "png"));  // the webcam's decoded JPEG
      } else {
        YuyvToBgr(image, &bgr, performer.options().yuv_range);
        WritePng(bgr, dir / (v == 0 ? "left" : "right") / FrameName(f, "png"));
      }
    }
    for (size_t k = 0; k < t.markers.size(); ++k) {
      const MarkerTruth& m = t.markers[k];
      const StickerView& l = m.views[0];
      const StickerView& r = m.views[1];
      const bool occluded = l.state != StickerVisibility::kVisible || r.state != StickerVisibility::kVisible;
      std::snprintf(line, sizeof line,
                    "%lld,%.6f,%zu,%s,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,"
                    "%.6f,%.6f,%.4f,%.4f,%s,%s,%d\n",
                    static_cast<long long>(f), t.time_s, k, m.name.c_str(), m.point_in_world.x(), m.point_in_world.y(),
                    m.point_in_world.z(), m.point_in_head.x(), m.point_in_head.y(), m.point_in_head.z(), l.uv.x(),
                    l.uv.y(), r.uv.x(), r.uv.y(), l.uv_disc.x(), l.uv_disc.y(), r.uv_disc.x(), r.uv_disc.y(),
                    l.visible_fraction, r.visible_fraction, StickerVisibilityName(l.state),
                    StickerVisibilityName(r.state), occluded ? 1 : 0);
      truth.out() << line;
    }
    dofs.out() << DofsCsvRow(static_cast<long>(f), t.time_s, t.dofs);
    std::snprintf(line, sizeof line, "%lld,%.6f", static_cast<long long>(f), t.time_s);
    poses.out() << line;
    const Eigen::Matrix3d& rot = t.world_from_head.linear();
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) {
        std::snprintf(line, sizeof line, ",%.12g", rot(r, c));
        poses.out() << line;
      }
    }
    for (int c = 0; c < 3; ++c) {
      std::snprintf(line, sizeof line, ",%.9f", t.world_from_head.translation()[c]);
      poses.out() << line;
    }
    poses.out() << "\n";
  }
  truth.Close();
  dofs.Close();
  poses.Close();
  const SessionWriter::Summary written = writer.Close();
  if (written.failed) throw InputError(dir.string() + ": " + written.error);
  summary.frames = frames;
  summary.total_seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return summary;
}

}  // namespace facecap
