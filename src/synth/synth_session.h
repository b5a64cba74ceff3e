// Writes a synthetic performance as a facecap session (capture/session_writer.h: session.json,
// frames.bin, frames.idx) with its exact calibration and ground truth beside it. Layout (all
// paths relative to DIR):
//   session.json, frames.bin, frames.idx   the YUYV stereo frames, as a camera recording
//   calib.yml             the virtual rig as an OpenCV YAML calibration (CalibrationOf)
//   synth.json            "facecap.synth" v1: rig (per camera K, distortion (zero), R, T =
//                         cam_from_world, image size), baseline, world frame, fps, frame count,
//                         face, performance, seed, YUV conversion, marker colour/size, options
//   left/%06d.png         with `png_previews`: BGR PNGs of the frames converted back, to look at
//   right/%06d.png
//   ground_truth.csv      one row per frame and marker: frame, time_s, marker (index), name,
//                         world_x/y/z, head_x/y/z (mm), left_u/v, right_u/v (projections of the
//                         sticker centre, px), left_disc_u/v, right_disc_u/v (centroids of the
//                         projected discs), left_visible, right_visible (visible fraction of each
//                         sticker's image), left_state, right_state (visible | partial | hidden |
//                         outside), occluded (1 unless visible in both views)
//   dofs_truth.csv        frame, time_s, then one column per face DOF (FaceModel::Dofs order)
//   head_pose_truth.csv   frame, time_s, r00 … r22 (row-major), tx, ty, tz: world_from_head (mm)
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "synth/performer.h"

namespace facecap {

struct SynthSessionOptions {
  std::int64_t frames = -1;      // < 0: the performance's natural frame count
  bool png_previews = false;     // also write left/ and right/ PNGs of every frame
  std::string face_spec;         // recorded in synth.json
  std::string performance_name;  // recorded in synth.json
};

struct SynthSessionSummary {
  std::int64_t frames = 0;
  double render_seconds = 0.0;  // rendering alone, excluding file writes
  double total_seconds = 0.0;
  std::string Report() const;
};

// Creates `dir` (and its subfolders) and writes the session; throws InputError naming the file
// that could not be written.
SynthSessionSummary WriteSynthSession(SyntheticPerformer& performer, const SynthSessionOptions& options,
                                      const std::filesystem::path& dir);

// The face a synthetic session in `dir` was made with (synth.json's "face": a face spec as
// LoadFace takes it, or the face's name); empty when `dir` holds no synth.json or it does not
// say (InputError when it is not JSON).
std::string SyntheticSessionFace(const std::filesystem::path& dir);

// Writes an 8-bit BGR image as PNG through OpenCV (InputError on failure).
void WritePng(const Image& bgr, const std::filesystem::path& path);

}  // namespace facecap
