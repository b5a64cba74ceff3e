// The synthetic performer's colour conversion (capture/yuv.h): sticker blue, ranges, round trips.
#include <gtest/gtest.h>

#include <cmath>

#include "capture/yuv.h"
#include "util/error.h"

namespace facecap {
namespace {

TEST(SynthYuv, StickerBlueIsClearlyBlue) {
  const YuvColour blue = RgbToYuv(30, 60, 200);
  EXPECT_NEAR(blue.y, 73.5, 0.5);
  EXPECT_GT(blue.u, 185.0);
  EXPECT_LT(blue.v, 110.0);
  Image bgr(4, 2, PixelFormat::kBgr), yuyv;
  for (size_t i = 0; i < bgr.data.size(); i += 3) {
    bgr.data[i] = 200;
    bgr.data[i + 1] = 60;
    bgr.data[i + 2] = 30;
  }
  BgrToYuyv(bgr, &yuyv);
  EXPECT_EQ(yuyv.data[0], std::lround(blue.y));
  EXPECT_EQ(yuyv.data[1], std::lround(blue.u));
  EXPECT_EQ(yuyv.data[3], std::lround(blue.v));
  const YuvColour skin = RgbToYuv(0.87 * 255, 0.69 * 255, 0.58 * 255);
  EXPECT_LT(skin.u, 115.0);
  EXPECT_GT(skin.v, 145.0);
}

TEST(SynthYuv, RangesMapBlackAndWhite) {
  EXPECT_NEAR(RgbToYuv(0, 0, 0).y, 16.0, 1e-12);
  EXPECT_NEAR(RgbToYuv(255, 255, 255).y, 235.0, 1e-12);
  EXPECT_NEAR(RgbToYuv(255, 255, 255).u, 128.0, 1e-12);
  EXPECT_NEAR(RgbToYuv(0, 0, 255).u, 240.0, 1e-9);
  EXPECT_NEAR(RgbToYuv(255, 0, 0).v, 240.0, 1e-9);
  EXPECT_NEAR(RgbToYuv(255, 255, 255, YuvRange::kFull).y, 255.0, 1e-12);
  EXPECT_NEAR(RgbToYuv(0, 0, 255, YuvRange::kFull).u, 255.5, 1e-9);
}

TEST(SynthYuv, RoundTripOfPairsOfEqualColour) {
  for (YuvRange range : {YuvRange::kStudio, YuvRange::kFull}) {
    Image bgr(64, 4, PixelFormat::kBgr);
    for (int y = 0; y < 4; ++y) {
      for (int x = 0; x < 64; ++x) {
        std::uint8_t* p = bgr.row(y) + 3 * x;
        const int pair = x / 2;
        p[0] = static_cast<std::uint8_t>(20 + 7 * pair);
        p[1] = static_cast<std::uint8_t>(200 - 5 * pair + 10 * y);
        p[2] = static_cast<std::uint8_t>(40 + 3 * pair);
      }
    }
    Image yuyv, back;
    BgrToYuyv(bgr, &yuyv, range);
    EXPECT_EQ(yuyv.format, PixelFormat::kYuyv);
    YuyvToBgr(yuyv, &back, range);
    for (size_t i = 0; i < bgr.data.size(); ++i) {
      ASSERT_NEAR(bgr.data[i], back.data[i], 2) << "byte " << i;
    }
  }
}

TEST(SynthYuv, RejectsWrongFormats) {
  Image grey(4, 4, PixelFormat::kGrey), out;
  EXPECT_THROW(BgrToYuyv(grey, &out), InputError);
  EXPECT_THROW(YuyvToBgr(grey, &out), InputError);
}

}  // namespace
}  // namespace facecap
