// BT.601 colour conversion between 8-bit BGR and packed 4:2:2 YUYV (Y0 U Y1 V), the cameras'
// native format (capture/frame.h). One place for the conversion so that the synthetic performer,
// the tracking's colour predicate and the tools agree on it.
//
// Coefficients: ITU-R BT.601 (Kr = 0.299, Kb = 0.114). Range: studio ("limited", Y 16–235,
// U/V 16–240 centred on 128) by default, which is what UVC/V4L2 cameras deliver; full range
// (JPEG: Y, U, V 0–255, U/V centred on 128) on request. BgrToYuyv averages the chroma of each
// horizontal pixel pair (a box filter, chroma sited between the two pixels); YuyvToBgr repeats
// it for both pixels (nearest). Values are rounded to nearest and clamped to 0–255.
#pragma once

#include <cstdint>

#include "capture/frame.h"

namespace facecap {

enum class YuvRange : std::uint8_t { kStudio, kFull };

struct YuvColour {
  double y = 0.0;
  double u = 0.0;
  double v = 0.0;
};

// One colour, 8-bit scale in and out, unrounded and unclamped (for documentation and look-up
// tables): e.g. RGB (30, 60, 200) → studio Y ≈ 73.5, U ≈ 193.9, V ≈ 104.8 (clearly blue).
YuvColour RgbToYuv(double r, double g, double b, YuvRange range = YuvRange::kStudio);
void YuvToRgb(const YuvColour& yuv, double* r, double* g, double* b, YuvRange range = YuvRange::kStudio);

// `bgr` must be PixelFormat::kBgr with an even width; `yuyv` is (re)allocated as kYuyv of the same
// size unless it already is. Throws InputError on a wrong format or odd width.
void BgrToYuyv(const Image& bgr, Image* yuyv, YuvRange range = YuvRange::kStudio);
// `yuyv` must be kYuyv or kUyvy; `bgr` is (re)allocated as kBgr of the same size.
void YuyvToBgr(const Image& yuyv, Image* bgr, YuvRange range = YuvRange::kStudio);

}  // namespace facecap
