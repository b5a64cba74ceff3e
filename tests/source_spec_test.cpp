// Source specs (capture/source_factory.h): the accepted forms, and messages that list them.
#include <gtest/gtest.h>

#include <string>

#include "capture/source_factory.h"
#include "util/error.h"

namespace facecap {
namespace {

TEST(SourceSpec, ParsesAndRejectsWithTheAcceptedForms) {
  EXPECT_EQ(SourceSpec::Parse("v4l2:/dev/video0,/dev/video2").right, "/dev/video2");
  EXPECT_EQ(SourceSpec::Parse("dc1394").kind, SourceSpec::Kind::kDc1394);
  EXPECT_EQ(SourceSpec::Parse("dc1394:0x1,0x2").left, "0x1");
  EXPECT_EQ(SourceSpec::Parse("session:/a/b,c").left, "/a/b,c");
  try {
    SourceSpec::Parse("webcam:0");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("v4l2:DEV,DEV"), std::string::npos);
  }
  EXPECT_THROW(SourceSpec::Parse("v4l2:/dev/video0"), InputError);
  EXPECT_THROW(SourceSpec::Parse("dc1394:zz,0x2"), InputError);
}

}  // namespace
}  // namespace facecap
