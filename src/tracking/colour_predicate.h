// The YUV colour predicate of method.md §5.1 (Barton & Delmas 2002): a look-up table over
// quantised (U, V) with a luminance window Ymin ≤ Y ≤ Ymax. A pixel is a marker pixel iff Y is in
// the window and the table says so. It runs directly on YUYV/UYVY camera data.
//
// The table is trained from labelled sample pixels (positive: marker; optional negative:
// background); an untrained default for blue stickers ships (DefaultBlue).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "capture/frame.h"

namespace facecap {

struct YuvSample {
  std::uint8_t y, u, v;
};

// One pixel's colour through capture/yuv.h's conversion (BT.601, studio range, as cameras
// deliver YUYV), rounded to 8 bits.
YuvSample BgrToYuv(std::uint8_t b, std::uint8_t g, std::uint8_t r);
void YuvToBgr(const YuvSample& yuv, std::uint8_t* b, std::uint8_t* g, std::uint8_t* r);

struct PredicateTrainingOptions {
  int min_count = 2;            // positive samples a cell needs
  double negative_ratio = 1.0;  // a cell is rejected if negatives > ratio × positives
  int dilate_cells = 1;         // grow the accepted region by this many cells (generalisation)
  void Validate() const;
};

class ColourPredicate {
 public:
  static constexpr int kBits = 6;  // 64 × 64 (U, V) cells of 4 levels each
  static constexpr int kCells = 1 << kBits;
  static constexpr std::size_t kTableSize = std::size_t{kCells} * kCells;  // one cell per (U, V)

  ColourPredicate();  // accepts nothing
  // Blue stickers under normal indoor light: chroma pointing toward +U (blue-difference) and
  // slightly −V, strong enough to be unlike skin, hair or grey background.
  static ColourPredicate DefaultBlue();

  // Builds the table from samples. Throws InputError with no positive sample.
  void Train(const std::vector<YuvSample>& positive, const std::vector<YuvSample>& negative,
             const PredicateTrainingOptions& options = {});

  void SetLumaWindow(int y_min, int y_max);
  int y_min() const { return y_min_; }
  int y_max() const { return y_max_; }

  bool Test(std::uint8_t y, std::uint8_t u, std::uint8_t v) const {
    return y >= y_min_ && y <= y_max_ && table_[Cell(u, v)] != 0;
  }
  bool TestChroma(std::uint8_t u, std::uint8_t v) const { return table_[Cell(u, v)] != 0; }
  bool TestLuma(std::uint8_t y) const { return y >= y_min_ && y <= y_max_; }
  int AcceptedCells() const;
  // The smallest (U, V) box holding every accepted cell (u_min > u_max when none is): a quick
  // reject before the table, which most pixels of a face fail.
  struct ChromaBox {
    std::uint8_t u_min = 255, u_max = 0, v_min = 255, v_max = 0;
  };
  ChromaBox ChromaBounds() const;
  // The predicate's hue: the mean direction about grey (U = V = 128) of its accepted cells,
  // radians (atan2(V − 128, U − 128)); NaN when it accepts no coloured cell.
  double MeanHue() const;
  // Colours that differ from a background's chroma (U, V) toward `hue` (radians) by at least
  // `min_contrast` levels, within `max_angle` (radians) of it; this predicate's luma window. A
  // sticker whose colour a webcam's compressed chroma has blurred into the skin around it is
  // still bluer than that skin, while a shadow on skin only scales the skin's own chroma.
  ColourPredicate RelativeTo(std::uint8_t u_background, std::uint8_t v_background, double hue, double min_contrast,
                             double max_angle) const;

  // Serialisation ("format": "facecap.predicate", version 1).
  std::string ToJson() const;
  static ColourPredicate FromJson(const std::string& text, const std::string& source);
  void Save(const std::filesystem::path& path) const;
  static ColourPredicate Load(const std::filesystem::path& path);

 private:
  static int Cell(std::uint8_t u, std::uint8_t v) { return ((u >> (8 - kBits)) << kBits) | (v >> (8 - kBits)); }

  int y_min_ = 25;
  int y_max_ = 235;
  std::array<std::uint8_t, kTableSize> table_{};
};

}  // namespace facecap
