#include "tracking/colour_predicate.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "capture/yuv.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/json_util.h"

namespace facecap {
namespace {

std::uint8_t Clamp8(double x) { return static_cast<std::uint8_t>(std::clamp(std::lround(x), 0L, 255L)); }

}  // namespace

YuvSample BgrToYuv(std::uint8_t b, std::uint8_t g, std::uint8_t r) {
  const YuvColour c = RgbToYuv(r, g, b);
  return {Clamp8(c.y), Clamp8(c.u), Clamp8(c.v)};
}

void YuvToBgr(const YuvSample& p, std::uint8_t* b, std::uint8_t* g, std::uint8_t* r) {
  double rr, gg, bb;
  YuvToRgb(YuvColour{static_cast<double>(p.y), static_cast<double>(p.u), static_cast<double>(p.v)}, &rr, &gg, &bb);
  *r = Clamp8(rr);
  *g = Clamp8(gg);
  *b = Clamp8(bb);
}

void PredicateTrainingOptions::Validate() const {
  if (min_count < 1) throw InputError("predicate training: min_count must be >= 1");
  if (!(negative_ratio > 0.0)) throw InputError("predicate training: negative_ratio must be > 0");
  if (dilate_cells < 0 || dilate_cells > 8) throw InputError("predicate training: dilate_cells in 0..8");
}

ColourPredicate::ColourPredicate() = default;

ColourPredicate ColourPredicate::DefaultBlue() {
  ColourPredicate p;
  // Blue direction in the (U−128, V−128) plane: pure blue (0, 0, 255) maps to (+127, −21).
  const double blue_angle = std::atan2(-21.0, 127.0);
  for (int cu = 0; cu < kCells; ++cu) {
    for (int cv = 0; cv < kCells; ++cv) {
      const double du = (cu + 0.5) * (256.0 / kCells) - 128.0;
      const double dv = (cv + 0.5) * (256.0 / kCells) - 128.0;
      const double chroma = std::hypot(du, dv);
      double diff = std::atan2(dv, du) - blue_angle;
      diff = std::remainder(diff, 2.0 * std::numbers::pi);
      // Weak chroma is accepted when its hue is clearly blue: a sticker seen obliquely (mouth
      // corners, the side of the nose) blends with the skin and loses saturation.
      // Weaker still when the hue is close to blue: a Motion-JPEG webcam's 4:2:0 chroma blurs a
      // small sticker into the skin around it.
      const bool accept = (chroma >= 16.0 && std::abs(diff) <= 40.0 * std::numbers::pi / 180.0) ||
                          (chroma >= 8.0 && std::abs(diff) <= 30.0 * std::numbers::pi / 180.0);
      p.table_[(cu << kBits) | cv] = accept ? 1 : 0;
    }
  }
  return p;
}

void ColourPredicate::Train(const std::vector<YuvSample>& positive, const std::vector<YuvSample>& negative,
                            const PredicateTrainingOptions& options) {
  options.Validate();
  if (positive.empty()) {
    throw InputError("predicate training: no marker pixels given; brush over the stickers first");
  }
  std::vector<int> pos(kTableSize, 0), neg(kTableSize, 0);
  int y_lo = 255, y_hi = 0;
  for (const YuvSample& s : positive) {
    ++pos[Cell(s.u, s.v)];
    y_lo = std::min<int>(y_lo, s.y);
    y_hi = std::max<int>(y_hi, s.y);
  }
  for (const YuvSample& s : negative) ++neg[Cell(s.u, s.v)];
  std::array<std::uint8_t, kTableSize> core{};
  for (std::size_t c = 0; c < kTableSize; ++c) {
    core[c] = pos[c] >= options.min_count && neg[c] <= options.negative_ratio * pos[c] ? 1 : 0;
  }
  table_ = core;
  for (int cu = 0; cu < kCells; ++cu) {
    for (int cv = 0; cv < kCells; ++cv) {
      if (!core[(cu << kBits) | cv]) continue;
      for (int du = -options.dilate_cells; du <= options.dilate_cells; ++du) {
        for (int dv = -options.dilate_cells; dv <= options.dilate_cells; ++dv) {
          const int u = cu + du, v = cv + dv;
          if (u < 0 || v < 0 || u >= kCells || v >= kCells) continue;
          const int c = (u << kBits) | v;
          if (neg[c] <= options.negative_ratio * pos[c] || pos[c] > 0) table_[c] = 1;
          if (neg[c] > options.negative_ratio * std::max(pos[c], 1)) table_[c] = 0;
        }
      }
    }
  }
  // Luminance window from the samples, with a margin for lighting changes.
  y_min_ = std::max(0, y_lo - 20);
  y_max_ = std::min(255, y_hi + 20);
}

void ColourPredicate::SetLumaWindow(int y_min, int y_max) {
  if (y_min < 0 || y_max > 255 || y_min > y_max) {
    throw InputError("predicate: luminance window must satisfy 0 <= Ymin <= Ymax <= 255");
  }
  y_min_ = y_min;
  y_max_ = y_max;
}

int ColourPredicate::AcceptedCells() const { return static_cast<int>(std::count(table_.begin(), table_.end(), 1)); }

ColourPredicate::ChromaBox ColourPredicate::ChromaBounds() const {
  ChromaBox b;
  constexpr int kLevels = 1 << (8 - kBits);  // chroma levels per cell
  for (int cu = 0; cu < kCells; ++cu) {
    for (int cv = 0; cv < kCells; ++cv) {
      if (!table_[(cu << kBits) | cv]) continue;
      b.u_min = std::min<std::uint8_t>(b.u_min, static_cast<std::uint8_t>(cu * kLevels));
      b.u_max = std::max<std::uint8_t>(b.u_max, static_cast<std::uint8_t>(cu * kLevels + kLevels - 1));
      b.v_min = std::min<std::uint8_t>(b.v_min, static_cast<std::uint8_t>(cv * kLevels));
      b.v_max = std::max<std::uint8_t>(b.v_max, static_cast<std::uint8_t>(cv * kLevels + kLevels - 1));
    }
  }
  return b;
}

double ColourPredicate::MeanHue() const {
  double su = 0.0, sv = 0.0;
  for (int cu = 0; cu < kCells; ++cu) {
    for (int cv = 0; cv < kCells; ++cv) {
      if (!table_[(cu << kBits) | cv]) continue;
      const double du = (cu + 0.5) * (256.0 / kCells) - 128.0, dv = (cv + 0.5) * (256.0 / kCells) - 128.0;
      const double r = std::hypot(du, dv);
      if (r < 4.0) continue;  // grey: no direction
      su += du / r;
      sv += dv / r;
    }
  }
  if (su == 0.0 && sv == 0.0) return std::numeric_limits<double>::quiet_NaN();
  return std::atan2(sv, su);
}

ColourPredicate ColourPredicate::RelativeTo(std::uint8_t u_background, std::uint8_t v_background, double hue,
                                            double min_contrast, double max_angle) const {
  ColourPredicate p;
  p.y_min_ = y_min_;
  p.y_max_ = y_max_;
  for (int cu = 0; cu < kCells; ++cu) {
    for (int cv = 0; cv < kCells; ++cv) {
      const double du = (cu + 0.5) * (256.0 / kCells) - u_background;
      const double dv = (cv + 0.5) * (256.0 / kCells) - v_background;
      const double diff = std::remainder(std::atan2(dv, du) - hue, 2.0 * std::numbers::pi);
      p.table_[(cu << kBits) | cv] = std::hypot(du, dv) >= min_contrast && std::abs(diff) <= max_angle ? 1 : 0;
    }
  }
  return p;
}

std::string ColourPredicate::ToJson() const {
  Json doc;
  doc["format"] = "facecap.predicate";
  doc["version"] = 1;
  doc["uv_bits"] = kBits;
  doc["y_min"] = y_min_;
  doc["y_max"] = y_max_;
  // Rows of U, one character per V cell: '1' accepted, '0' not.
  Json rows = Json::array();
  for (int cu = 0; cu < kCells; ++cu) {
    std::string row(kCells, '0');
    for (int cv = 0; cv < kCells; ++cv) row[cv] = table_[(cu << kBits) | cv] ? '1' : '0';
    rows.push_back(row);
  }
  doc["table"] = rows;
  return doc.dump(1) + "\n";
}

ColourPredicate ColourPredicate::FromJson(const std::string& text, const std::string& source) {
  const Json doc = ParseJson(text, source);
  CheckFormat(doc, "facecap.predicate", 1, source);
  if (GetInt(doc, "uv_bits", source) != kBits) {
    throw InputError(source + ".uv_bits: only " + std::to_string(kBits) + " is supported");
  }
  ColourPredicate p;
  try {
    p.SetLumaWindow(GetInt(doc, "y_min", source), GetInt(doc, "y_max", source));
  } catch (const InputError& e) {
    throw InputError(source + ".y_min/y_max: " + e.what());
  }
  const Json& rows = Field(doc, "table", source);
  if (!rows.is_array() || rows.size() != kCells) {
    throw InputError(source + ".table: expected " + std::to_string(kCells) + " rows");
  }
  for (int cu = 0; cu < kCells; ++cu) {
    if (!rows[cu].is_string() || rows[cu].get<std::string>().size() != kCells) {
      throw InputError(source + ".table[" + std::to_string(cu) + "]: expected " + std::to_string(kCells) +
                       " characters of 0/1");
    }
    const std::string row = rows[cu].get<std::string>();
    for (int cv = 0; cv < kCells; ++cv) {
      if (row[cv] != '0' && row[cv] != '1') {
        throw InputError(source + ".table[" + std::to_string(cu) + "]: only 0 and 1 allowed");
      }
      p.table_[(cu << kBits) | cv] = row[cv] == '1';
    }
  }
  return p;
}

void ColourPredicate::Save(const std::filesystem::path& path) const { WriteFileAtomic(path, ToJson()); }

ColourPredicate ColourPredicate::Load(const std::filesystem::path& path) {
  return FromJson(ReadTextFile(path), path.string());
}

}  // namespace facecap
