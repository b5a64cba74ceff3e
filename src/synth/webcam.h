// The synthetic webcam (docs/method.md "Synthetic webcams"): what two USB webcams do to the
// synthetic performer's images and timestamps, each effect off by default.
//  - Clocks: each camera runs on its own clock. The right camera captures at
//      t_right(t) = t + offset + drift · t        (t the left camera's capture time, s)
//    and stamps its frame with t_right; the two images of a pair are then up to half a frame
//    apart, as unsynchronised cameras deliver them.
//  - Automatic exposure and white balance: per camera, a gain on each BGR channel that wanders
//    smoothly (a sum of slow sines) and jumps (a step every few seconds, as a camera's control
//    loop settles on a new value), seeded per camera:
//      gain_c(t) = (1 + exposure(t)) · (1 + balance_c(t))
//    exposure and balance each the sum of the wander and the jumps, of relative size
//    `exposure_wander` and `white_balance_wander`.
//  - Rolling shutter: the rows of an image are read out one after another over `readout_ms`,
//    row y at t_view + readout · y / height; rendered in `readout_bands` bands of rows, each at
//    its band's middle time.
//  - Motion blur: the shutter stays open `exposure_ms`, centred on the capture time; the image is
//    the mean of `ExposureSamples()` renders spread evenly over it (an odd count: the middle one is
//    at the capture time itself, where the truth is taken). With a rolling shutter, each band of
//    rows is exposed so around its own read-out time.
//  - Defocus: a lens focused off the face spreads each point over a disc, its circle of
//    confusion, of radius `defocus_px[view]` (pixels), per camera (one of two webcams is often
//    focused elsewhere).
//  - Motion-JPEG: each image is encoded at `jpeg_quality` with 4:2:0 chroma (what a webcam sends)
//    and decoded to BGR, as the V4L2 source decodes it (capture/v4l2_camera.h): the frames are
//    then BGR, not YUYV.
// Truth stays exact: every view's sticker truth is taken at that camera's own capture time.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include <vector>

#include "capture/frame.h"

namespace facecap {

struct WebcamOptions {
  double right_offset_ms = 0.0;                   // the right camera's clock ahead of the left's (−100 … 100 ms)
  double right_drift_ppm = 0.0;                   // and how fast it runs ahead (parts per million, |·| ≤ 1000)
  int jpeg_quality = 0;                           // 1–100: Motion-JPEG at that quality; 0: raw YUYV frames
  double exposure_wander = 0.0;                   // relative size of the exposure gain's wander and jumps (0 … 0.5)
  double white_balance_wander = 0.0;              // the same for each colour channel's gain (0 … 0.5)
  double jump_interval_s = 3.0;                   // the automatic controls jump about this often
  double readout_ms = 0.0;                        // rolling shutter: first to last row (0: a global shutter)
  int readout_bands = 16;                         // bands of rows the rolling shutter is rendered in
  double exposure_ms = 0.0;                       // motion blur: how long the shutter stays open (0: an instant)
  std::array<double, 2> defocus_px = {0.0, 0.0};  // defocus disc radius per camera (left, right)

  // Renders averaged per exposure: odd, about one per 2 ms of shutter time (1 without blur).
  int ExposureSamples() const;

  // Reads "key=value,…" with the keys of synth.json's options.webcam (docs/formats.md):
  // right_offset_ms, right_drift_ppm, jpeg_quality, exposure_wander, white_balance_wander,
  // jump_interval_s, readout_ms, exposure_ms, defocus_px (both cameras), defocus_left_px,
  // defocus_right_px. Throws InputError naming an unknown key or a value that is not a number
  // or out of range.
  static WebcamOptions Parse(const std::string& text);

  // The capture time of `view` (0 left, 1 right) for the left camera's time `t_s`.
  double CaptureTime(int view, double t_s) const;
  void Check() const;  // throws InputError naming the option at fault
};

// Per camera gains of the automatic exposure and white balance at time `t_s`: B, G, R.
struct ChannelGains {
  double b = 1.0, g = 1.0, r = 1.0;
};
ChannelGains AutoGains(const WebcamOptions& options, std::uint64_t seed, int view, double t_s);

// Multiplies an 8-bit BGR image by `gains` (saturating).
void ApplyGains(const ChannelGains& gains, Image* bgr);

// Convolves a float BGR image (3 × width × height, interleaved) with the disc of `radius_px`
// (each tap weighted by the part of its pixel the disc covers), the image's edge repeated:
// OpenCV's filter2D. Nothing for a radius ≤ 0.
void DefocusDisc(double radius_px, int width, int height, std::vector<float>* bgr);

// Encodes an 8-bit BGR image as JPEG at `quality` (4:2:0 chroma) through OpenCV and decodes it
// back into `bgr`. Throws InputError when OpenCV cannot.
void MotionJpegRoundTrip(int quality, Image* bgr);

}  // namespace facecap
