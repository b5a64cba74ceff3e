// Live Link Face (stream/live_link_face.h): Unreal's packet decoded from its bytes, and refusals.
#include "stream/live_link_face.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "loopback_udp.h"
#include "test_faces.h"
#include "util/error.h"

namespace facecap {
namespace {

// Live Link Face, decoded here from the layout (src/stream/live_link_face.h), every read
// bounds-checked: a wrong size, order or endianness fails it.
struct LiveLinkPacket {
  int version = -1;
  std::string device_id, subject;
  std::int32_t frame = 0, numerator = 0, denominator = 0;
  float sub_frame = 0.0f;
  int count = 0;
  std::vector<float> values;
};

LiveLinkPacket DecodeLiveLink(const std::vector<std::uint8_t>& b) {
  LiveLinkPacket p;
  size_t at = 0;
  auto u32 = [&]() -> std::uint32_t {
    EXPECT_LE(at + 4, b.size());
    if (at + 4 > b.size()) return 0;
    const std::uint32_t v =
        (std::uint32_t{b[at]} << 24) | (std::uint32_t{b[at + 1]} << 16) | (std::uint32_t{b[at + 2]} << 8) | b[at + 3];
    at += 4;
    return v;
  };
  auto f32 = [&]() {
    const std::uint32_t bits = u32();
    float f;
    std::memcpy(&f, &bits, sizeof f);
    return f;
  };
  auto text = [&]() {
    const std::uint32_t n = u32();
    EXPECT_LE(at + n, b.size());
    if (at + n > b.size()) return std::string();
    std::string s(b.begin() + static_cast<long>(at), b.begin() + static_cast<long>(at + n));
    at += n;
    return s;
  };
  EXPECT_GE(b.size(), 264u) << "Unreal's smallest packet";
  EXPECT_LE(b.size(), 774u) << "Unreal's largest packet";
  if (b.empty()) return p;
  p.version = b[at++];
  p.device_id = text();
  p.subject = text();
  p.frame = static_cast<std::int32_t>(u32());
  p.sub_frame = f32();
  p.numerator = static_cast<std::int32_t>(u32());
  p.denominator = static_cast<std::int32_t>(u32());
  EXPECT_LT(at, b.size());
  if (at >= b.size()) return p;
  p.count = b[at++];
  for (int i = 0; i < p.count; ++i) p.values.push_back(f32());
  EXPECT_EQ(at, b.size()) << "nothing after the values";
  return p;
}

TEST(LiveLinkFace, UnrealsPacketCarriesTheBlendshapesHeadAndEyes) {
  const LoadedFace loaded = LoadTestFace("default");
  const FaceModel& face = loaded.face;
  LoopbackReceiver rx;
  LiveLinkFaceOptions o;
  o.to = {"127.0.0.1", rx.port()};
  o.subject = "performer-1";
  LiveLinkFaceSender sender(&face, o, LoadBlendMap(DefaultBlendMapPath()));

  Eigen::Isometry3d rest = Eigen::Isometry3d::Identity();
  rest.linear() = Eigen::AngleAxisd(0.15, Eigen::Vector3d(1.0, 0.4, 0.1).normalized()).toRotationMatrix();
  rest.translation() = Eigen::Vector3d(0.0, 10.0, 950.0);
  Eigen::VectorXd dofs = face.NeutralDofs();
  dofs[face.DofIndex("zygomatic_major_L")] = 2.5;  // a quarter of its range
  dofs[face.JawDof()] = face.Dofs()[static_cast<size_t>(face.JawDof())].max;
  dofs[face.GazeYawDof()] = 0.2;
  dofs[face.GazePitchDof()] = -0.1;
  ASSERT_TRUE(sender.SendFrame(2.0, face.NeutralDofs(), &rest));
  // The face turns 0.3 rad toward the image's right (the forward, −z of the camera, toward +x),
  // then it also looks up 0.2 rad.
  Eigen::Isometry3d turned = rest;
  turned.linear() = Eigen::AngleAxisd(-0.3, Eigen::Vector3d::UnitY()).toRotationMatrix() * rest.linear();
  Eigen::Isometry3d up = rest;
  up.linear() = Eigen::AngleAxisd(-0.2, Eigen::Vector3d::UnitX()).toRotationMatrix() * rest.linear();
  ASSERT_TRUE(sender.SendFrame(2.51, dofs, &turned));
  ASSERT_TRUE(sender.SendFrame(3.0, face.NeutralDofs(), &up));

  const LiveLinkPacket first = DecodeLiveLink(rx.Receive());
  EXPECT_EQ(first.version, 6);
  EXPECT_EQ(first.subject, "performer-1");
  EXPECT_EQ(first.device_id, sender.device_id());
  EXPECT_EQ(first.device_id.size(), 36u);
  EXPECT_EQ(first.device_id[8], '-');
  EXPECT_EQ(first.device_id[14], '4') << "a version-4 UUID";
  EXPECT_EQ(first.frame, 0) << "frames count from the first";
  EXPECT_EQ(first.numerator, 30);
  EXPECT_EQ(first.denominator, 1);
  ASSERT_EQ(first.count, 61);
  for (float v : first.values) EXPECT_NEAR(v, 0.0f, 1e-6f) << "the neutral face at its rest pose";

  const LiveLinkPacket second = DecodeLiveLink(rx.Receive());
  ASSERT_EQ(second.values.size(), 61u);
  EXPECT_EQ(second.frame, 15);  // 0.51 s later at 30 frames/s: frame 15 and three tenths
  EXPECT_NEAR(second.sub_frame, 0.3f, 1e-4f);
  const std::vector<std::string>& names = ArkitBlendshapeNames();
  auto value = [&](const std::string& name) {
    return second.values[static_cast<size_t>(std::find(names.begin(), names.end(), name) - names.begin())];
  };
  EXPECT_FLOAT_EQ(value("mouthSmileLeft"), 0.25f);
  EXPECT_FLOAT_EQ(value("mouthSmileRight"), 0.0f);
  EXPECT_FLOAT_EQ(value("jawOpen"), 1.0f);
  EXPECT_FLOAT_EQ(value("eyeLookInLeft"),
                  static_cast<float>(0.2 / face.Dofs()[static_cast<size_t>(face.GazeYawDof())].max));
  EXPECT_NEAR(second.values[52], 0.3f, 1e-6f) << "head yaw toward the image's right";
  EXPECT_NEAR(second.values[53], 0.0f, 1e-6f);
  EXPECT_NEAR(second.values[54], 0.0f, 1e-6f);
  for (int eye = 0; eye < 2; ++eye) {
    EXPECT_NEAR(second.values[static_cast<size_t>(55 + 3 * eye)], 0.2f, 1e-6f);
    EXPECT_NEAR(second.values[static_cast<size_t>(56 + 3 * eye)], -0.1f, 1e-6f);
    EXPECT_EQ(second.values[static_cast<size_t>(57 + 3 * eye)], 0.0f);
  }
  const LiveLinkPacket third = DecodeLiveLink(rx.Receive());
  ASSERT_EQ(third.values.size(), 61u);
  EXPECT_NEAR(third.values[53], 0.2f, 1e-6f) << "head pitch up";
  EXPECT_NEAR(third.values[52], 0.0f, 1e-6f);
  EXPECT_EQ(sender.summary().frames, 3);
  EXPECT_EQ(sender.summary().failed_sends, 0);
}

TEST(LiveLinkFace, RefusesWhatUnrealCouldNotTake) {
  const LoadedFace loaded = LoadTestFace("default");
  LiveLinkFaceOptions o;
  o.to = {"127.0.0.1", 11111};
  const BlendMap arkit = LoadBlendMap(DefaultBlendMapPath());
  const BlendMap vrm = ParseBlendMap(
      R"({"format": "facecap.blendmap", "version": 1, "entries": {"jaw": [{"blendshape": "A"}]}})", "vrm.json");
  EXPECT_THROW(LiveLinkFaceSender(&loaded.face, o, vrm), InputError);
  try {
    LiveLinkFaceSender s(&loaded.face, o, vrm);
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("vrm.json"), std::string::npos) << e.what();
  }
  LiveLinkFaceOptions bad = o;
  bad.subject = "";
  EXPECT_THROW(LiveLinkFaceSender(&loaded.face, bad, arkit), InputError);
  bad = o;
  bad.fps = 0.0;
  EXPECT_THROW(LiveLinkFaceSender(&loaded.face, bad, arkit), InputError);
  LiveLinkFaceFrame f;
  f.subject.assign(600, 'x');
  EXPECT_THROW(EncodeLiveLinkFace(f), InputError);
  f.subject.assign(504, 'x');
  EXPECT_EQ(EncodeLiveLinkFace(f).size(), 774u) << "the largest packet Unreal takes";
  LiveLinkFaceSender sender(&loaded.face, o, arkit);
  EXPECT_THROW(sender.SendFrame(0.0, Eigen::VectorXd::Zero(3)), InputError);
  // A camera clock that counts from 1970 (IEEE-1394): frames still count from the first.
  LiveLinkFaceSender epoch(&loaded.face, o, arkit);
  EXPECT_EQ(epoch.Frame(1.7e9, loaded.face.NeutralDofs(), nullptr).frame, 0);
  const LiveLinkFaceFrame later = epoch.Frame(1.7e9 + 100.5, loaded.face.NeutralDofs(), nullptr);
  EXPECT_EQ(later.frame, 3015);
  EXPECT_NEAR(later.sub_frame, 0.0f, 1e-3f);
}

}  // namespace
}  // namespace facecap
