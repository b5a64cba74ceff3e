// OSC streaming (src/stream): a loopback UDP receiver in the test decodes every bundle the
// streamer sends (time tag, addresses, type tags, values) with liblo's deserialiser, plus the
// blend map's arithmetic, the default map's coverage and malformed maps and destinations.
#include "stream/live_link_face.h"
#include "stream/osc_streamer.h"

#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <arpa/inet.h>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "loopback_udp.h"
#include "osc_message.h"
#include "test_faces.h"
#include "util/error.h"

namespace facecap {
namespace {

constexpr double kTagTolS = 1e-6;  // time tags are 2^-32 s fixed point; offsets rounded once
constexpr float kValueTol = 0.0f;  // floats travel bit-exact

struct Message {
  std::string path;
  std::string types;
  std::string s;
  float f = 0.0f;             // the first float
  std::vector<float> floats;  // every float, in order
  std::int32_t i = 0;         // the first int
};

struct Bundle {
  OscTimetag tag;
  std::vector<Message> messages;
};

std::uint32_t BigEndian32(const std::uint8_t* p) {
  std::uint32_t v;
  std::memcpy(&v, p, 4);
  return ntohl(v);
}

// Splits an OSC bundle by hand (the format is 8 bytes "#bundle\0", an 8-byte time tag, then
// size-prefixed elements) and decodes each element as a message (osc_message.h).
Bundle Decode(std::vector<std::uint8_t> data) {
  Bundle b;
  EXPECT_GE(data.size(), 16u);
  if (data.size() < 16) return b;
  EXPECT_EQ(std::memcmp(data.data(), "#bundle\0", 8), 0);
  b.tag.sec = BigEndian32(data.data() + 8);
  b.tag.frac = BigEndian32(data.data() + 12);
  size_t at = 16;
  while (at + 4 <= data.size()) {
    const std::uint32_t size = BigEndian32(data.data() + at);
    at += 4;
    EXPECT_LE(at + size, data.size());
    if (at + size > data.size()) break;
    const OscReply r = DecodeOsc(std::vector<std::uint8_t>(data.begin() + static_cast<std::ptrdiff_t>(at),
                                                           data.begin() + static_cast<std::ptrdiff_t>(at + size)));
    EXPECT_TRUE(r.valid) << "liblo cannot decode the element at byte " << at;
    Message m;
    m.path = r.path;
    m.types = r.types;
    if (!r.strings.empty()) m.s = r.strings.front();
    m.floats = r.floats;
    if (!m.floats.empty()) m.f = m.floats.front();
    if (!r.ints.empty()) m.i = r.ints.front();
    b.messages.push_back(m);
    at += size;
  }
  EXPECT_EQ(at, data.size());
  return b;
}

TEST(OscStream, LoopbackReceiverDecodesEveryDofBlendshapeAndTimetag) {
  const LoadedFace loaded = LoadTestFace("default");
  const FaceModel& face = loaded.face;
  const BlendMap map = LoadBlendMap(DefaultBlendMapPath());
  LoopbackReceiver rx;
  OscStreamOptions o;
  o.to = ParseOscDestination("127.0.0.1:" + std::to_string(rx.port()));
  o.vmc = true;
  OscStreamer streamer(&face, o, &map);

  const std::vector<double> times = {10.0, 10.5, 12.25};
  std::vector<Eigen::VectorXd> frames;
  for (size_t i = 0; i < times.size(); ++i) {
    Eigen::VectorXd d = face.NeutralDofs();
    d[0] = 2.5 * static_cast<double>(i);  // zygomatic_major_L
    d[face.JawDof()] = 0.1 * static_cast<double>(i);
    d[face.GazeYawDof()] = -0.2 * static_cast<double>(i);
    frames.push_back(d);
    ASSERT_TRUE(streamer.SendFrame(times[i], d));
  }
  const BoundBlendMap& bound = *streamer.blend_map();
  const std::vector<std::string> names = face.DofNames();
  for (size_t i = 0; i < times.size(); ++i) {
    const Bundle b = Decode(rx.Receive());
    EXPECT_NEAR(b.tag.Seconds() - streamer.start_timetag().Seconds(), times[i] - times[0], kTagTolS);
    // DOFs, blendshapes, Apply, the two eyes' bones, OK and T (no head pose was given).
    ASSERT_EQ(b.messages.size(), names.size() + bound.blendshapes().size() + 5) << "frame " << i;
    for (size_t d = 0; d < names.size(); ++d) {
      const Message& m = b.messages[d];
      EXPECT_EQ(m.path, "/facecap/dof");
      EXPECT_EQ(m.types, "sf");
      EXPECT_EQ(m.s, names[d]);
      EXPECT_NEAR(m.f, static_cast<float>(frames[i][static_cast<Eigen::Index>(d)]), kValueTol);
    }
    const Eigen::VectorXd w = bound.Evaluate(frames[i]);
    for (size_t s = 0; s < bound.blendshapes().size(); ++s) {
      const Message& m = b.messages[names.size() + s];
      EXPECT_EQ(m.path, "/VMC/Ext/Blend/Val");
      EXPECT_EQ(m.types, "sf");
      EXPECT_EQ(m.s, bound.blendshapes()[s]);
      EXPECT_NEAR(m.f, static_cast<float>(w[static_cast<Eigen::Index>(s)]), kValueTol);
      if (m.s == "mouthSmileLeft") {
        EXPECT_FLOAT_EQ(m.f, static_cast<float>(0.25 * static_cast<double>(i)));  // 2.5 i of max 10
      }
      if (m.s == "eyeLookOutLeft" && i > 0) {
        EXPECT_GT(m.f, 0.0f);  // looking toward −x
      }
    }
    const size_t apply = names.size() + bound.blendshapes().size();
    EXPECT_EQ(b.messages[apply].path, "/VMC/Ext/Blend/Apply");
    EXPECT_EQ(b.messages[apply].types, "");
    EXPECT_EQ(b.messages[apply + 1].s, "LeftEye");
    EXPECT_EQ(b.messages[apply + 2].s, "RightEye");
    EXPECT_EQ(b.messages[apply + 3].path, "/VMC/Ext/OK");
    EXPECT_EQ(b.messages[apply + 3].types, "i");
    EXPECT_EQ(b.messages[apply + 3].i, 1);
    EXPECT_EQ(b.messages[apply + 4].path, "/VMC/Ext/T");
    EXPECT_EQ(b.messages[apply + 4].types, "f");
    EXPECT_FLOAT_EQ(b.messages[apply + 4].f, static_cast<float>(times[i] - times[0]));
  }
  EXPECT_EQ(streamer.summary().frames, 3);
  EXPECT_EQ(streamer.summary().failed_sends, 0);
}

// The rotation a decoded quaternion (x, y, z, w floats from `at`) stands for.
Eigen::Matrix3d RotationOf(const std::vector<float>& f, size_t at) {
  return Eigen::Quaterniond(f[at + 3], f[at], f[at + 1], f[at + 2]).normalized().toRotationMatrix();
}

const Message& Find(const Bundle& b, const std::string& path, const std::string& name = "") {
  for (const Message& m : b.messages) {
    if (m.path == path && (name.empty() || m.s == name)) return m;
  }
  ADD_FAILURE() << "no " << path << " " << name;
  static const Message kNone;
  return kNone;
}

// The head pose as /facecap/head (absolute, in the rig) and as VMC's root and Head bone
// (from the first pose, Unity's axes mirrored), the eyes from the gaze, decoded from the bytes.
TEST(OscStream, HeadPoseAndEyesReachFacecapAndVmcReceivers) {
  const LoadedFace loaded = LoadTestFace("default");
  const FaceModel& face = loaded.face;
  const BlendMap map = LoadBlendMap(DefaultBlendMapPath());
  LoopbackReceiver rx;
  OscStreamOptions o;
  o.to = {"127.0.0.1", rx.port()};
  o.vmc = true;
  OscStreamer streamer(&face, o, &map);

  Eigen::Isometry3d rest = Eigen::Isometry3d::Identity();
  rest.linear() = Eigen::AngleAxisd(0.1, Eigen::Vector3d(0.3, 1.0, 0.2).normalized()).toRotationMatrix();
  rest.translation() = Eigen::Vector3d(10.0, -20.0, 1000.0);
  // The performer turns 0.4 rad about the camera's y (toward the image's left), and moves
  // 5 mm to the image's right, 3 mm down and 20 mm toward the cameras.
  Eigen::Isometry3d turned = rest;
  turned.linear() = Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitY()).toRotationMatrix() * rest.linear();
  turned.translation() += Eigen::Vector3d(5.0, 3.0, -20.0);
  Eigen::VectorXd dofs = face.NeutralDofs();
  dofs[face.GazeYawDof()] = 0.3;
  ASSERT_TRUE(streamer.SendFrame(1.0, face.NeutralDofs(), &rest));
  ASSERT_TRUE(streamer.SendFrame(1.5, dofs, &turned));

  const Bundle first = Decode(rx.Receive());
  const Message& head0 = Find(first, "/facecap/head");
  EXPECT_EQ(head0.types, "fffffff");
  ASSERT_EQ(head0.floats.size(), 7u);
  EXPECT_NEAR(head0.floats[2], 1000.0f, 1e-3f);
  EXPECT_TRUE(RotationOf(head0.floats, 3).isApprox(rest.linear(), 1e-6));
  const Message& vmc_head0 = Find(first, "/VMC/Ext/Bone/Pos", "Head");
  EXPECT_EQ(vmc_head0.types, "sfffffff");
  EXPECT_TRUE(RotationOf(vmc_head0.floats, 3).isIdentity(1e-6)) << "the first pose is the rest";

  const Bundle second = Decode(rx.Receive());
  const Message& head = Find(second, "/facecap/head");
  ASSERT_EQ(head.floats.size(), 7u);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(head.floats[static_cast<size_t>(k)], turned.translation()[k], 1e-3);
  EXPECT_TRUE(RotationOf(head.floats, 3).isApprox(turned.linear(), 1e-6));
  // Mirrored, as a webcam preview: the avatar turns toward its left (Unity −x), its forward
  // (Unity +z) going to (−sin, 0, cos).
  const Message& vmc_head = Find(second, "/VMC/Ext/Bone/Pos", "Head");
  ASSERT_EQ(vmc_head.floats.size(), 7u);
  EXPECT_EQ(vmc_head.floats[0], 0.0f);
  const Eigen::Vector3d forward = RotationOf(vmc_head.floats, 3) * Eigen::Vector3d::UnitZ();
  EXPECT_TRUE(forward.isApprox(Eigen::Vector3d(-std::sin(0.4), 0.0, std::cos(0.4)), 1e-6)) << forward.transpose();
  const Message& root = Find(second, "/VMC/Ext/Root/Pos", "root");
  ASSERT_EQ(root.floats.size(), 7u);
  EXPECT_NEAR(root.floats[0], 0.005f, 1e-6f);   // right, in metres
  EXPECT_NEAR(root.floats[1], -0.003f, 1e-6f);  // down is −y
  EXPECT_NEAR(root.floats[2], 0.020f, 1e-6f);   // toward the camera is +z
  // The eyes look toward the image's right (yaw > 0 looks toward +x).
  for (const char* eye : {"LeftEye", "RightEye"}) {
    const Message& m = Find(second, "/VMC/Ext/Bone/Pos", eye);
    ASSERT_EQ(m.floats.size(), 7u) << eye;
    const Eigen::Vector3d look = RotationOf(m.floats, 3) * Eigen::Vector3d::UnitZ();
    EXPECT_TRUE(look.isApprox(Eigen::Vector3d(std::sin(0.3), 0.0, std::cos(0.3)), 1e-6))
        << eye << " " << look.transpose();
  }
  EXPECT_FLOAT_EQ(Find(second, "/VMC/Ext/T").f, 0.5f);
  EXPECT_EQ(Find(second, "/VMC/Ext/OK").i, 1);
}

TEST(OscStream, RateLeavesOutFramesSoonerThanItsPeriod) {
  const LoadedFace loaded = LoadTestFace("geoface");
  LoopbackReceiver rx;
  OscStreamOptions o;
  o.to = {"127.0.0.1", rx.port()};
  o.max_rate_hz = 10.0;
  OscStreamer streamer(&loaded.face, o);
  std::vector<bool> sent;
  for (int k = 0; k <= 6; ++k) sent.push_back(streamer.SendFrame(0.05 * k, loaded.face.NeutralDofs()));
  EXPECT_EQ(sent, (std::vector<bool>{true, false, true, false, true, false, true}));
  EXPECT_EQ(streamer.summary().frames, 4);
  EXPECT_EQ(streamer.summary().skipped, 3);
  for (int k = 0; k < 4; ++k)
    EXPECT_NEAR(Decode(rx.Receive()).tag.Seconds() - streamer.start_timetag().Seconds(), 0.1 * k, kTagTolS);
  o.max_rate_hz = -1.0;
  EXPECT_THROW(OscStreamer(&loaded.face, o), InputError);
  Eigen::Isometry3d bad = Eigen::Isometry3d::Identity();
  bad.translation().x() = std::nan("");
  o.max_rate_hz = 0.0;
  OscStreamer plain(&loaded.face, o);
  EXPECT_THROW(plain.SendFrame(0.0, loaded.face.NeutralDofs(), &bad), InputError);
}

TEST(OscStream, DofsOnlyWithoutVmc) {
  const LoadedFace loaded = LoadTestFace("geoface");
  LoopbackReceiver rx;
  OscStreamOptions o;
  o.to = {"127.0.0.1", rx.port()};
  OscStreamer streamer(&loaded.face, o);
  ASSERT_TRUE(streamer.SendFrame(0.0, loaded.face.NeutralDofs()));
  const Bundle b = Decode(rx.Receive());
  ASSERT_EQ(static_cast<int>(b.messages.size()), loaded.face.DofCount());
  for (const Message& m : b.messages) EXPECT_EQ(m.path, "/facecap/dof");
}

// Every ARKit channel of the default map on the default head, one test each: the pose or preset
// that drives it (and not its other side), or, for what 13 markers cannot measure, 0 whatever the
// face does (docs/formats.md, "ARKit blendshapes").
struct ArkitCase {
  const char* blendshape;
  enum Kind { kPreset, kPose, kNone } kind;
  const char* source = "";  // preset name, or the DOF set to a bound
  double bound = 1.0;       // +1: the DOF's max, −1: its min
  double at_least = 0.0;
};

const std::vector<ArkitCase>& ArkitCases() {
  using K = ArkitCase;
  static const std::vector<ArkitCase> kCases = {{"eyeBlinkLeft", K::kPose, "orbicularis_oculi_L", 1, 0.3},
                                                {"eyeLookDownLeft", K::kPose, "gaze_pitch", -1, 1},
                                                {"eyeLookInLeft", K::kPose, "gaze_yaw", 1, 1},
                                                {"eyeLookOutLeft", K::kPose, "gaze_yaw", -1, 1},
                                                {"eyeLookUpLeft", K::kPose, "gaze_pitch", 1, 1},
                                                {"eyeSquintLeft", K::kPreset, "anger", 1, 0.4},
                                                {"eyeWideLeft", K::kNone},
                                                {"eyeBlinkRight", K::kPose, "orbicularis_oculi_R", 1, 0.3},
                                                {"eyeLookDownRight", K::kPose, "gaze_pitch", -1, 1},
                                                {"eyeLookInRight", K::kPose, "gaze_yaw", -1, 1},
                                                {"eyeLookOutRight", K::kPose, "gaze_yaw", 1, 1},
                                                {"eyeLookUpRight", K::kPose, "gaze_pitch", 1, 1},
                                                {"eyeSquintRight", K::kPreset, "anger", 1, 0.4},
                                                {"eyeWideRight", K::kNone},
                                                {"jawForward", K::kNone},
                                                {"jawLeft", K::kNone},
                                                {"jawRight", K::kNone},
                                                {"jawOpen", K::kPreset, "surprise", 1, 0.4},
                                                {"mouthClose", K::kNone},
                                                {"mouthFunnel", K::kPose, "orbicularis_oris", 1, 0.4},
                                                {"mouthPucker", K::kPreset, "anger", 1, 0.45},
                                                {"mouthLeft", K::kNone},
                                                {"mouthRight", K::kNone},
                                                {"mouthSmileLeft", K::kPreset, "happiness", 1, 0.9},
                                                {"mouthSmileRight", K::kPreset, "happiness", 1, 0.9},
                                                {"mouthFrownLeft", K::kPreset, "sadness", 1, 0.6},
                                                {"mouthFrownRight", K::kPreset, "sadness", 1, 0.6},
                                                {"mouthDimpleLeft", K::kNone},
                                                {"mouthDimpleRight", K::kNone},
                                                {"mouthStretchLeft", K::kNone},
                                                {"mouthStretchRight", K::kNone},
                                                {"mouthRollLower", K::kNone},
                                                {"mouthRollUpper", K::kNone},
                                                {"mouthShrugLower", K::kNone},
                                                {"mouthShrugUpper", K::kNone},
                                                {"mouthPressLeft", K::kNone},
                                                {"mouthPressRight", K::kNone},
                                                {"mouthLowerDownLeft", K::kNone},
                                                {"mouthLowerDownRight", K::kNone},
                                                {"mouthUpperUpLeft", K::kPreset, "disgust", 1, 0.9},
                                                {"mouthUpperUpRight", K::kPreset, "disgust", 1, 0.9},
                                                {"browDownLeft", K::kPreset, "anger", 1, 0.85},
                                                {"browDownRight", K::kPreset, "anger", 1, 0.85},
                                                {"browInnerUp", K::kPreset, "surprise", 1, 0.99},
                                                {"browOuterUpLeft", K::kPreset, "surprise", 1, 0.99},
                                                {"browOuterUpRight", K::kPreset, "surprise", 1, 0.99},
                                                {"cheekPuff", K::kNone},
                                                {"cheekSquintLeft", K::kPreset, "happiness", 1, 0.35},
                                                {"cheekSquintRight", K::kPreset, "happiness", 1, 0.35},
                                                {"noseSneerLeft", K::kPreset, "disgust", 1, 0.75},
                                                {"noseSneerRight", K::kPreset, "disgust", 1, 0.75},
                                                {"tongueOut", K::kNone}};
  return kCases;
}

class ArkitChannel : public ::testing::TestWithParam<int> {};

TEST_P(ArkitChannel, IsDrivenByItsPoseOrPresetOrIsZero) {
  static const LoadedFace loaded = LoadTestFace("default");
  const FaceModel& face = loaded.face;
  static const BoundBlendMap bound(LoadBlendMap(DefaultBlendMapPath()), face);
  const ArkitCase& c = ArkitCases()[static_cast<size_t>(GetParam())];
  const std::vector<std::string>& names = bound.blendshapes();
  ASSERT_EQ(names, ArkitBlendshapeNames()) << "the 52 channels in ARKit's order";
  const auto at = std::find(names.begin(), names.end(), c.blendshape);
  ASSERT_NE(at, names.end());
  const auto k = static_cast<Eigen::Index>(at - names.begin());
  // The other side's channel (Left ↔ Right), for one-sided poses.
  std::string other = c.blendshape;
  if (other.find("Left") != std::string::npos)
    other.replace(other.find("Left"), 4, "Right");
  else if (other.find("Right") != std::string::npos)
    other.replace(other.find("Right"), 5, "Left");
  const auto other_k = static_cast<Eigen::Index>(std::find(names.begin(), names.end(), other) - names.begin());

  EXPECT_EQ(bound.Evaluate(face.NeutralDofs())[k], 0.0) << "the neutral face drives nothing";
  if (c.kind == ArkitCase::kPreset) {
    const int p = loaded.presets.Index(c.source);
    ASSERT_GE(p, 0);
    EXPECT_GE(bound.Evaluate(loaded.presets.dofs[static_cast<size_t>(p)])[k], c.at_least) << c.source;
  } else if (c.kind == ArkitCase::kPose) {
    const int d = face.DofIndex(c.source);
    ASSERT_GE(d, 0);
    Eigen::VectorXd dofs = face.NeutralDofs();
    const Dof dof = face.Dofs()[static_cast<size_t>(d)];
    dofs[d] = c.bound > 0 ? dof.max : dof.min;
    const Eigen::VectorXd w = bound.Evaluate(dofs);
    EXPECT_NEAR(w[k], c.at_least, 1e-12) << c.source;
    const std::string dof_name = c.source;
    if (dof_name.size() > 2 && (dof_name.ends_with("_L") || dof_name.ends_with("_R")) && other != c.blendshape) {
      EXPECT_EQ(w[other_k], 0.0) << other << " is the other side's";
    }
  } else {
    // What 13 markers cannot measure: 0 at every preset and with any one DOF at either bound.
    for (const Eigen::VectorXd& preset : loaded.presets.dofs) EXPECT_EQ(bound.Evaluate(preset)[k], 0.0);
    const std::vector<Dof> dofs = face.Dofs();
    for (size_t d = 0; d < dofs.size(); ++d) {
      for (double v : {dofs[d].min, dofs[d].max}) {
        Eigen::VectorXd x = face.NeutralDofs();
        x[static_cast<Eigen::Index>(d)] = v;
        EXPECT_EQ(bound.Evaluate(x)[k], 0.0) << dofs[d].name;
      }
    }
  }
  // In [0, 1] whatever the DOFs (beyond their bounds too).
  std::mt19937 rng(static_cast<unsigned>(GetParam()));
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  for (int trial = 0; trial < 50; ++trial) {
    Eigen::VectorXd x(face.DofCount());
    const std::vector<Dof> dofs = face.Dofs();
    for (Eigen::Index d = 0; d < x.size(); ++d)
      x[d] = u(rng) * std::max(std::abs(dofs[static_cast<size_t>(d)].max), 1.0);
    const double w = bound.Evaluate(x)[k];
    EXPECT_GE(w, 0.0);
    EXPECT_LE(w, 1.0);
  }
}

INSTANTIATE_TEST_SUITE_P(AllFiftyTwo, ArkitChannel, ::testing::Range(0, 52), [](const auto& info) {
  return std::string(ArkitCases()[static_cast<size_t>(info.param)].blendshape);
});

TEST(BlendMap, ArkitNamesAreTheFiftyTwoOfArkitSpeltAsArkitSpellsThem) {
  const std::vector<std::string>& names = ArkitBlendshapeNames();
  EXPECT_EQ(names.size(), 52u);
  EXPECT_EQ(std::set<std::string>(names.begin(), names.end()).size(), 52u);
  ASSERT_EQ(ArkitCases().size(), 52u);
  for (size_t i = 0; i < names.size(); ++i) EXPECT_EQ(names[i], ArkitCases()[i].blendshape);
  // Every name the default map sends is one of them.
  const BlendMap map = LoadBlendMap(DefaultBlendMapPath());
  for (const auto& [dof, entries] : map.entries) {
    for (const BlendMapEntry& e : entries) EXPECT_TRUE(IsArkitBlendshape(e.blendshape)) << e.blendshape;
  }
  EXPECT_FALSE(IsArkitBlendshape("mouthSmile"));
  EXPECT_FALSE(IsArkitBlendshape("EyeBlinkLeft"));
}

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

TEST(BlendMap, NormalisesByTheDofBoundsAndClampsTheSum) {
  const LoadedFace loaded = LoadTestFace("default");
  const FaceModel& face = loaded.face;
  const BoundBlendMap bound(LoadBlendMap(DefaultBlendMapPath()), face);
  auto weight = [&](const Eigen::VectorXd& w, const std::string& name) {
    const auto& n = bound.blendshapes();
    const auto it = std::find(n.begin(), n.end(), name);
    EXPECT_NE(it, n.end()) << name;
    return it == n.end() ? -1.0 : w[it - n.begin()];
  };
  Eigen::VectorXd d = face.NeutralDofs();
  EXPECT_EQ(bound.Evaluate(d), Eigen::VectorXd::Zero(static_cast<Eigen::Index>(bound.blendshapes().size())));
  d[face.DofIndex("zygomatic_major_L")] = 5.0;  // max 10
  d[face.DofIndex("frontalis_inner_L")] = 7.0;  // all at max: 0.5 + 0.5 + 0.3 + 0.3 > 1
  d[face.DofIndex("frontalis_inner_R")] = 7.0;
  d[face.DofIndex("frontalis_major_L")] = 7.0;
  d[face.DofIndex("frontalis_major_R")] = 7.0;
  d[face.GazePitchDof()] = face.rig.gaze.pitch_min_rad / 2.0;
  const Eigen::VectorXd w = bound.Evaluate(d);
  EXPECT_DOUBLE_EQ(weight(w, "mouthSmileLeft"), 0.5);
  EXPECT_DOUBLE_EQ(weight(w, "cheekSquintLeft"), 0.2);
  EXPECT_DOUBLE_EQ(weight(w, "mouthSmileRight"), 0.0);
  EXPECT_DOUBLE_EQ(weight(w, "browInnerUp"), 1.0);
  EXPECT_DOUBLE_EQ(weight(w, "eyeLookDownLeft"), 0.5);
  EXPECT_DOUBLE_EQ(weight(w, "eyeLookUpLeft"), 0.0);
  EXPECT_TRUE((w.array() >= 0.0).all() && (w.array() <= 1.0).all());
}

TEST(BlendMap, DefaultMapCoversEveryDofOfBothFaces) {
  const BlendMap map = LoadBlendMap(DefaultBlendMapPath());
  for (const std::string name : {"default", "geoface"}) {
    const LoadedFace loaded = LoadTestFace(name);
    for (const std::string& dof : loaded.face.DofNames()) {
      EXPECT_TRUE(map.entries.count(dof)) << name << ": " << dof << " has no blendshape";
    }
    const BoundBlendMap bound(map, loaded.face);
    EXPECT_GE(bound.blendshapes().size(), 20u);
  }
}

std::string MapError(const std::string& text) {
  try {
    ParseBlendMap(text, "map.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(BlendMap, MalformedMapsAreRejectedWithTheField) {
  EXPECT_NE(MapError("{").find("map.json"), std::string::npos);
  EXPECT_NE(MapError(R"({"format":"facecap.presets","version":1,"entries":{}})").find("format"), std::string::npos);
  EXPECT_NE(MapError(R"({"format":"facecap.blendmap","version":9,"entries":{}})").find("version"), std::string::npos);
  EXPECT_NE(MapError(R"({"format":"facecap.blendmap","version":1})").find("entries"), std::string::npos);
  EXPECT_NE(MapError(R"({"format":"facecap.blendmap","version":1,"entries":[]})").find("expected an object"),
            std::string::npos);
  EXPECT_NE(MapError(R"({"format":"facecap.blendmap","version":1,"entries":{}})").find("no DOF"), std::string::npos);
  EXPECT_NE(MapError(R"({"format":"facecap.blendmap","version":1,"entries":{"jaw":3}})").find("entries.jaw"),
            std::string::npos);
  EXPECT_NE(
      MapError(R"({"format":"facecap.blendmap","version":1,"entries":{"jaw":[{"weight":1}]}})").find("blendshape"),
      std::string::npos);
  EXPECT_NE(
      MapError(R"({"format":"facecap.blendmap","version":1,"entries":{"jaw":[{"blendshape":"jawOpen","weight":"x"}]}})")
          .find("weight"),
      std::string::npos);
  const LoadedFace loaded = LoadTestFace("default");
  const BlendMap other = ParseBlendMap(
      R"({"format":"facecap.blendmap","version":1,"entries":{"nose":[{"blendshape":"a"}]}})", "other.json");
  try {
    BoundBlendMap bound(other, loaded.face);
    ADD_FAILURE() << "a map naming none of the face's DOFs was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no entry names a DOF"), std::string::npos);
  }
  EXPECT_THROW(LoadBlendMap("/nonexistent/map.json"), InputError);
}

std::string DestinationError(const std::string& text) {
  try {
    ParseOscDestination(text);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(OscStream, BadDestinationsAreRejected) {
  EXPECT_EQ(ParseOscDestination("127.0.0.1:39539").port, 39539);
  EXPECT_EQ(ParseOscDestination("[::1]:9000").host, "::1");
  EXPECT_NE(DestinationError("localhost").find("HOST:PORT"), std::string::npos);
  EXPECT_NE(DestinationError(":9000").find("no host"), std::string::npos);
  EXPECT_NE(DestinationError("127.0.0.1:0").find("1..65535"), std::string::npos);
  EXPECT_NE(DestinationError("127.0.0.1:70000").find("1..65535"), std::string::npos);
  EXPECT_NE(DestinationError("127.0.0.1:abc").find("1..65535"), std::string::npos);
  EXPECT_NE(DestinationError("no-such-host.invalid:9000").find("cannot resolve"), std::string::npos);
}

TEST(OscStream, BadStreamerUseIsRejected) {
  const LoadedFace loaded = LoadTestFace("default");
  OscStreamOptions o;
  EXPECT_THROW(OscStreamer(&loaded.face, o), InputError);  // no destination
  o.to = {"127.0.0.1", 9};
  o.vmc = true;
  EXPECT_THROW(OscStreamer(&loaded.face, o), InputError);  // VMC without a map
  o.vmc = false;
  o.facecap_dofs = false;
  EXPECT_THROW(OscStreamer(&loaded.face, o), InputError);  // nothing to send
  o.facecap_dofs = true;
  OscStreamer s(&loaded.face, o);
  EXPECT_THROW(s.SendFrame(0.0, Eigen::VectorXd::Zero(2)), InputError);
}

}  // namespace
}  // namespace facecap
