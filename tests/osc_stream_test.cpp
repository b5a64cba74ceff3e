// OSC streaming (stream/osc_streamer.h): bundles decoded by a loopback receiver, bad destinations.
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
#include <string>
#include <vector>

#include "loopback_udp.h"
#include "osc_message.h"
#include "stream/blend_map.h"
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
