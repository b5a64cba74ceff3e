#include "cli_synth.h"

#include <algorithm>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include "muscle/face_io.h"
#include "synth/performer.h"
#include "synth/synth_session.h"
#include "util/error.h"

namespace facecap::cli {
namespace {

struct SynthArgs {
  std::string face = "default";
  std::string performance = "all";
  std::int64_t frames = -1;
  std::string out;
  double noise = 0.0;
  std::uint64_t seed = 1;
  double fps = 30.0;
  std::string head_motion = "on";
  std::string gaze = "off";
  std::string blinks = "off";
  double blur = 0.0;
  bool hand = false;
  double hand_start = 1.0;
  int distractors = 0;
  std::string wall = "gradient";
  double skin_tone = 1.0;
  double lighting_change = -1.0;
  double skin_tone_after = -1.0;
  bool conforming = false;
  double distance = 1000.0;
  double elevation = 0.0;
  double baseline = 150.0;
  double focal = 770.0;
  int width = 640;
  int height = 480;
  bool horizontal = false;
  double marker_diameter = 8.0;
  bool raw = false;
  std::string range = "studio";
  std::string performer = "self";
  std::uint64_t performer_seed = 0;
  WebcamOptions webcam;
  std::vector<double> defocus;
  std::vector<double> distortion;
};

}  // namespace

void AddSynthCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("synth",
                                 "Render a synthetic performer (face with blue marker stickers) in a virtual stereo "
                                 "rig, with ground truth");
  auto a = std::make_shared<SynthArgs>();
  cmd->add_option("--face", a->face, "default | geoface | path to face.json")->capture_default_str();
  cmd->add_option("--performance", a->performance,
                  "A preset (neutral, happiness, sadness, surprise, fear, disgust, anger), all, "
                  "or a script (.fcs)")
      ->capture_default_str();
  cmd->add_option("--frames", a->frames, "Frames to render (default: the whole performance)");
  cmd->add_option("--out", a->out, "Output folder")->required();
  cmd->add_option("--noise", a->noise, "Sensor noise sigma, grey levels")->capture_default_str();
  cmd->add_option("--seed", a->seed, "Seed (head motion, distractors, noise)")->capture_default_str();
  cmd->add_option("--fps", a->fps, "Frame rate")->capture_default_str();
  cmd->add_option("--head-motion", a->head_motion, "on | off")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  cmd->add_option("--gaze", a->gaze,
                  "Eye movements: saccades between fixations (±20° yaw, ±12° pitch) from 1.5 s on; truth in "
                  "dofs_truth.csv")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  cmd->add_option("--blinks", a->blinks,
                  "Blinks every 1.5-5 s from 1.5 s on (a face with eyelids); truth in dofs_truth.csv")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  cmd->add_option("--blur", a->blur, "Gaussian blur sigma, pixels")->capture_default_str();
  cmd->add_flag("--hand", a->hand, "A hand passes in front of the face (1.5 s)");
  cmd->add_option("--hand-start", a->hand_start, "When the hand starts, s")->capture_default_str();
  cmd->add_option("--distractors", a->distractors, "Blue discs on the wall")->capture_default_str();
  cmd->add_option("--wall", a->wall, "gradient | plain")
      ->check(CLI::IsMember({"gradient", "plain"}))
      ->capture_default_str();
  cmd->add_option("--skin-tone", a->skin_tone, "Skin colour scale (0.5 darker … 1.2 lighter)")->capture_default_str();
  cmd->add_option("--lighting-change", a->lighting_change,
                  "Time (s) at which the light dims and turns (0.5 s ramp); < 0: never")
      ->capture_default_str();
  cmd->add_option("--skin-tone-after", a->skin_tone_after,
                  "Skin colour scale from --lighting-change on (the performer's skin looks different "
                  "under the new light); < 0: unchanged")
      ->capture_default_str();
  cmd->add_flag("--conforming-stickers", a->conforming,
                "Stickers bend to follow the skin (default: flat discs resting on it)");
  cmd->add_option("--distance", a->distance, "Face distance from the rig, mm")->capture_default_str();
  cmd->add_option("--elevation", a->elevation, "The rig sees the face from this many degrees below (negative: above)")
      ->capture_default_str();
  cmd->add_option("--baseline", a->baseline, "Stereo baseline, mm")->capture_default_str();
  cmd->add_option("--focal", a->focal, "Focal length, pixels")->capture_default_str();
  cmd->add_option("--width", a->width, "Image width")->capture_default_str();
  cmd->add_option("--height", a->height, "Image height")->capture_default_str();
  cmd->add_flag("--horizontal", a->horizontal, "Side-by-side cameras (default: one above the other)");
  cmd->add_option("--marker-diameter", a->marker_diameter, "Sticker diameter, mm")->capture_default_str();
  cmd->add_flag("--png", a->raw, "Also write left/ and right/ PNG previews of every frame");
  cmd->add_option("--yuv-range", a->range, "studio | full")
      ->check(CLI::IsMember({"studio", "full"}))
      ->capture_default_str();
  cmd->add_option("--performer", a->performer,
                  "self (the face itself) | random (a face of its own: other proportions, moved and "
                  "stronger or weaker muscles, skin motion no muscle makes) | synth_performer.json")
      ->capture_default_str();
  cmd->add_option("--performer-seed", a->performer_seed, "Seed of the random performer (default: --seed)");
  cmd->add_option("--distortion", a->distortion,
                  "Lens distortion K1[,K2,P1,P2,K3] (OpenCV's model, both cameras; a webcam's wide lens: -0.2); "
                  "written into calib.yml")
      ->delimiter(',')
      ->expected(1, 5);
  // The synthetic webcam (synth/webcam.h).
  cmd->add_option("--camera-offset-ms", a->webcam.right_offset_ms,
                  "The right camera's clock ahead of the left's, ms (unsynchronised webcams: up to half a frame)")
      ->capture_default_str();
  cmd->add_option("--camera-drift-ppm", a->webcam.right_drift_ppm, "How fast the right camera's clock runs ahead, ppm")
      ->capture_default_str();
  cmd->add_option("--rolling-shutter-ms", a->webcam.readout_ms,
                  "Rolling shutter: the rows are read out over this time, first to last (0: global shutter)")
      ->capture_default_str();
  cmd->add_option("--jpeg-quality", a->webcam.jpeg_quality,
                  "Motion-JPEG at this quality (1–100, 4:2:0 chroma; frames stored as the decoded BGR); 0: YUYV")
      ->capture_default_str();
  cmd->add_option("--exposure-wander", a->webcam.exposure_wander,
                  "Automatic exposure: relative size of its drift and jumps per camera (e.g. 0.15)")
      ->capture_default_str();
  cmd->add_option("--white-balance-wander", a->webcam.white_balance_wander,
                  "Automatic white balance: relative size of the blue and red gains' drift and jumps (e.g. 0.1)")
      ->capture_default_str();
  cmd->add_option("--exposure-ms", a->webcam.exposure_ms,
                  "Motion blur: the shutter stays open this long, centred on each frame's capture time (0: an instant)")
      ->capture_default_str();
  cmd->add_option("--defocus-px", a->defocus,
                  "Defocus: the radius of the disc each point spreads over, pixels, LEFT[,RIGHT] (one value: both)")
      ->delimiter(',')
      ->expected(1, 2);
  cmd->callback([a]() {
    if (!a->defocus.empty()) a->webcam.defocus_px = {a->defocus.front(), a->defocus.back()};
    const LoadedFace loaded = LoadFace(a->face);
    std::shared_ptr<const PerformerVariation> variation;
    if (a->performer == "random") {
      variation = std::make_shared<const PerformerVariation>(
          PerformerVariation::Random(loaded.face, a->performer_seed != 0 ? a->performer_seed : a->seed));
    } else if (a->performer != "self") {
      variation = std::make_shared<const PerformerVariation>(PerformerVariation::Load(a->performer));
    }
    SynthOptions o;
    o.rig.width = a->width;
    o.rig.height = a->height;
    o.rig.focal_px = a->focal;
    o.rig.baseline_mm = a->baseline;
    o.rig.vertical = !a->horizontal;
    for (size_t i = 0; i < a->distortion.size(); ++i) o.rig.distortion[i] = a->distortion[i];
    o.fps = a->fps;
    o.seed = a->seed;
    o.webcam = a->webcam;
    o.face_distance_mm = a->distance;
    o.view_elevation_deg = a->elevation;
    o.head_motion.enabled = a->head_motion == "on";
    o.gaze.enabled = a->gaze == "on";
    o.blinks.enabled = a->blinks == "on";
    o.render.blur_sigma_px = a->blur;
    o.render.conform_stickers = a->conforming;
    o.noise_sigma = a->noise;
    o.blue_distractors = a->distractors;
    o.wall.gradient = a->wall == "gradient";
    o.wall.distance_mm = std::max(o.wall.distance_mm, a->distance + 500.0);
    o.appearance.skin_tone = a->skin_tone;
    o.appearance_after = o.appearance;
    if (a->lighting_change >= 0.0) {
      o.DimAndTurnTheLight(a->lighting_change, a->skin_tone_after > 0.0 ? a->skin_tone_after : a->skin_tone);
    }
    o.hand.enabled = a->hand;
    o.hand.start_s = a->hand_start;
    o.marker_diameter_mm = a->marker_diameter;
    o.yuv_range = a->range == "studio" ? YuvRange::kStudio : YuvRange::kFull;
    o.keep_bgr = false;
    o.performer = variation;
    SyntheticPerformer performer(&loaded.face, PerformanceByName(loaded, a->performance), o);
    SynthSessionOptions so;
    so.frames = a->frames;
    so.png_previews = a->raw;
    so.face_spec = a->face;
    so.performance_name = a->performance;
    const SynthSessionSummary summary = WriteSynthSession(performer, so, a->out);
    // The performer's own face, to render it again or to study it (docs/formats.md).
    if (variation) variation->Save(std::filesystem::path(a->out) / "synth_performer.json");
    std::cout << "synth: " << summary.Report() << " -> " << a->out << "\n";
  });
}

}  // namespace facecap::cli
