// The colour predicate (tracking/colour_predicate.h): the default blue, training, its file.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <numbers>
#include <random>
#include <utility>

#include "test_faces.h"
#include "tracking/colour_predicate.h"
#include "util/error.h"

namespace facecap {
namespace {

TEST(ColourPredicate, DefaultBlueAcceptsStickersNotSkinOrGrey) {
  const ColourPredicate p = ColourPredicate::DefaultBlue();
  const YuvSample blue = BgrToYuv(200, 60, 30), skin = BgrToYuv(150, 175, 220), grey = BgrToYuv(128, 128, 128);
  EXPECT_TRUE(p.Test(blue.y, blue.u, blue.v));
  EXPECT_FALSE(p.Test(skin.y, skin.u, skin.v));
  EXPECT_FALSE(p.Test(grey.y, grey.u, grey.v));
  EXPECT_FALSE(p.Test(5, blue.u, blue.v)) << "too dark: outside the luminance window";
}

// A sticker that compressed chroma has blurred into the skin (measured at Motion-JPEG 75: chroma
// 7 within 25° of blue, beside skin of chroma 18 at 140°) is not blue enough for the default
// predicate but is bluer than the skin; shadowed skin (its chroma scaled down) and grey wall are
// not.
TEST(ColourPredicate, RelativeToTheSkinAcceptsAFadedStickerNotAShadow) {
  const ColourPredicate p = ColourPredicate::DefaultBlue();
  const double blue = std::atan2(-21.0, 127.0);
  EXPECT_NEAR(p.MeanHue(), blue, 0.1) << "within a few degrees (the table ends at the chroma range)";
  EXPECT_TRUE(std::isnan(ColourPredicate().MeanHue())) << "accepting nothing, it has no hue";
  auto at = [&](double chroma, double from_blue_deg) {
    const double a = blue + from_blue_deg * std::numbers::pi / 180.0;
    return std::pair<std::uint8_t, std::uint8_t>(static_cast<std::uint8_t>(std::lround(128 + chroma * std::cos(a))),
                                                 static_cast<std::uint8_t>(std::lround(128 + chroma * std::sin(a))));
  };
  const auto [su, sv] = at(18.0, 140.0);  // skin
  const auto [fu, fv] = at(7.0, 25.0);    // the faded sticker
  const auto [hu, hv] = at(9.0, 140.0);   // the skin in a shadow: half its chroma
  EXPECT_FALSE(p.Test(60, fu, fv)) << "too faint for the default predicate";
  const ColourPredicate relative = p.RelativeTo(su, sv, p.MeanHue(), 12.0, 30.0 * std::numbers::pi / 180.0);
  EXPECT_TRUE(relative.Test(60, fu, fv));
  EXPECT_FALSE(relative.Test(60, hu, hv)) << "a shadow only scales the skin's chroma";
  EXPECT_FALSE(relative.Test(100, su, sv)) << "the skin itself";
  const YuvSample grey = BgrToYuv(194, 204, 199);  // the synthetic wall
  EXPECT_FALSE(relative.Test(grey.y, grey.u, grey.v));
  EXPECT_FALSE(relative.Test(5, fu, fv)) << "the luma window stays";
}

TEST(ColourPredicate, TrainingLearnsAColourAndExcludesNegatives) {
  std::mt19937 rng(1);
  std::normal_distribution<double> n(0.0, 3.0);
  std::vector<YuvSample> pos, neg;
  for (int i = 0; i < 500; ++i) {
    pos.push_back(BgrToYuv(40 + n(rng), 180 + n(rng), 40 + n(rng)));  // green stickers
    neg.push_back(BgrToYuv(150 + n(rng), 175 + n(rng), 220 + n(rng)));
  }
  ColourPredicate p;
  EXPECT_EQ(p.AcceptedCells(), 0);
  p.Train(pos, neg);
  const YuvSample g = BgrToYuv(40, 180, 40), s = BgrToYuv(150, 175, 220);
  EXPECT_TRUE(p.Test(g.y, g.u, g.v));
  EXPECT_FALSE(p.Test(s.y, s.u, s.v));
  EXPECT_THROW(p.Train({}, neg), InputError);
}

TEST(ColourPredicate, SaveLoadRoundTripAndBadFiles) {
  const ColourPredicate p = ColourPredicate::DefaultBlue();
  const auto dir = TestTempDir();
  p.Save(dir / "p.json");
  const ColourPredicate q = ColourPredicate::Load(dir / "p.json");
  EXPECT_EQ(q.AcceptedCells(), p.AcceptedCells());
  EXPECT_EQ(q.y_min(), p.y_min());
  EXPECT_EQ(q.ToJson(), p.ToJson());
  std::ofstream(dir / "bad.json") << R"({"format": "facecap.predicate", "version": 1, "uv_bits": 6,
    "y_min": 10, "y_max": 200, "table": ["01"]})";
  try {
    ColourPredicate::Load(dir / "bad.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("table"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace facecap
