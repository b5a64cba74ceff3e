// OSC streaming (src/stream): a loopback UDP receiver in the test decodes every bundle the
// streamer sends (time tag, addresses, type tags, values) with liblo's deserialiser, plus the
// blend map's arithmetic, the default map's coverage and malformed maps and destinations.
#include "stream/osc_streamer.h"

#include <gtest/gtest.h>
#include <lo/lo.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <arpa/inet.h>
#include <cstring>
#include <string>
#include <vector>

#include "loopback_udp.h"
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
  float f = 0.0f;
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
// size-prefixed elements) and decodes each element with lo_message_deserialise.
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
    Message m;
    m.path = lo_get_path(data.data() + at, size);
    int result = 0;
    lo_message msg = lo_message_deserialise(data.data() + at, size, &result);
    EXPECT_NE(msg, nullptr) << "liblo error " << result;
    if (msg) {
      m.types = lo_message_get_types(msg);
      lo_arg** argv = lo_message_get_argv(msg);
      if (m.types == "sf") {
        // OSC arguments are 4-byte aligned, lo_arg is an 8-byte union: read through bytes.
        m.s = reinterpret_cast<const char*>(argv[0]);
        std::memcpy(&m.f, argv[1], sizeof m.f);
      }
      lo_message_free(msg);
    }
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
    EXPECT_NEAR(b.tag.Seconds() - streamer.start_timetag().Seconds(), times[i] - times[0],
                kTagTolS);
    ASSERT_EQ(b.messages.size(), names.size() + bound.blendshapes().size() + 1) << "frame " << i;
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
    EXPECT_EQ(b.messages.back().path, "/VMC/Ext/Blend/Apply");
    EXPECT_EQ(b.messages.back().types, "");
  }
  EXPECT_EQ(streamer.summary().frames, 3);
  EXPECT_EQ(streamer.summary().failed_sends, 0);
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
  EXPECT_EQ(bound.Evaluate(d),
            Eigen::VectorXd::Zero(static_cast<Eigen::Index>(bound.blendshapes().size())));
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
  EXPECT_NE(MapError(R"({"format":"facecap.presets","version":1,"entries":{}})").find("format"),
            std::string::npos);
  EXPECT_NE(MapError(R"({"format":"facecap.blendmap","version":9,"entries":{}})").find("version"),
            std::string::npos);
  EXPECT_NE(MapError(R"({"format":"facecap.blendmap","version":1})").find("entries"),
            std::string::npos);
  EXPECT_NE(MapError(R"({"format":"facecap.blendmap","version":1,"entries":[]})")
                .find("expected an object"),
            std::string::npos);
  EXPECT_NE(MapError(R"({"format":"facecap.blendmap","version":1,"entries":{}})").find("no DOF"),
            std::string::npos);
  EXPECT_NE(MapError(R"({"format":"facecap.blendmap","version":1,"entries":{"jaw":3}})")
                .find("entries.jaw"),
            std::string::npos);
  EXPECT_NE(
      MapError(R"({"format":"facecap.blendmap","version":1,"entries":{"jaw":[{"weight":1}]}})")
          .find("blendshape"),
      std::string::npos);
  EXPECT_NE(
      MapError(
          R"({"format":"facecap.blendmap","version":1,"entries":{"jaw":[{"blendshape":"jawOpen","weight":"x"}]}})")
          .find("weight"),
      std::string::npos);
  const LoadedFace loaded = LoadTestFace("default");
  const BlendMap other = ParseBlendMap(
      R"({"format":"facecap.blendmap","version":1,"entries":{"nose":[{"blendshape":"a"}]}})",
      "other.json");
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
  EXPECT_NE(DestinationError("no-such-host.invalid:9000").find("cannot resolve"),
            std::string::npos);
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
