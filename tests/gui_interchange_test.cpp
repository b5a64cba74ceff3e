// The GUI's glTF export and OSC streaming (app/gui/main_window.cpp) under a real X display
// (./facecap.sh test starts a private Xvfb; the OpenGL viewport needs a display).
#include <gtest/gtest.h>

#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>
#include "gui_test_main.h"

#include <arpa/inet.h>
#include <QApplication>
#include <QMessageBox>
#include <QSurfaceFormat>
#include <QTest>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "gltf/gltf_export.h"
#include "loopback_udp.h"
#include "main_window.h"
#include "test_faces.h"

namespace facecap {
namespace {

TEST(GuiInterchange, ExportsTheFaceAndItsPerformanceAsGlb) {
  MainWindow window;
  ASSERT_TRUE(window.OpenFace(QString::fromStdString("geoface:" + GeoFaceTestDir().string())));
  const auto path = TestTempDir() / "gui.glb";
  ASSERT_TRUE(window.ExportGltf(QString::fromStdString(path.string())));
  const Glb glb = ReadGlb(path);
  EXPECT_EQ(glb.json["meshes"][0]["primitives"][0]["targets"].size(), MorphChannels(window.face()->face).size());
  ASSERT_EQ(glb.json["animations"].size(), 1u);
  // An unwritable path is a message, not a crash, and nothing is written.
  EXPECT_FALSE(window.ExportGltf("/nonexistent-dir/x.glb"));
  QApplication::processEvents();
  EXPECT_NE(window.findChild<QMessageBox*>("error_message"), nullptr);
}

TEST(GuiInterchange, StreamsThePlayedBackDofsOverOsc) {
  LoopbackReceiver rx;
  MainWindow window;
  ASSERT_TRUE(window.OpenFace("default"));
  window.show();
  ASSERT_TRUE(QTest::qWaitForWindowExposed(&window));
  EXPECT_FALSE(window.StartOscStream("127.0.0.1:0", false));
  ASSERT_TRUE(window.StartOscStream(QString("127.0.0.1:%1").arg(rx.port()), true));
  window.ApplyPreset("surprise");
  window.SetPlaying(true);
  // Wait for a few playback ticks (bounded, so a broken timer fails instead of hanging).
  for (int i = 0; i < 200 && window.osc_stream()->summary().frames < 5; ++i) QTest::qWait(50);
  window.SetPlaying(false);
  const long frames = window.osc_stream()->summary().frames;
  EXPECT_GE(frames, 5);  // the start frame, the preset, playback ticks
  long received = 0;
  bool saw_jaw_open = false;
  for (long i = 0; i < frames; ++i) {
    const std::vector<std::uint8_t> b = rx.Receive();
    if (b.empty()) break;
    ++received;
    const std::string text(b.begin(), b.end());
    EXPECT_EQ(text.rfind("#bundle", 0), 0u);
    saw_jaw_open = saw_jaw_open || text.find("jawOpen") != std::string::npos;
  }
  EXPECT_EQ(received, frames);
  EXPECT_TRUE(saw_jaw_open);
  // Opening another face ends the stream (it referred to the old face).
  ASSERT_TRUE(window.OpenFace("default"));
  EXPECT_EQ(window.osc_stream(), nullptr);
}

// --livelink: each face the window shows goes to Unreal as a Live Link Face packet (no waiting:
// applying a preset sends at once).
TEST(GuiInterchange, SendsTheShownFaceToUnrealsLiveLinkFaceSource) {
  LoopbackReceiver rx;
  MainWindow window;
  ASSERT_TRUE(window.OpenFace("default"));
  EXPECT_FALSE(window.StartLiveLink("127.0.0.1:0"));
  ASSERT_TRUE(window.StartLiveLink(QString("127.0.0.1:%1").arg(rx.port())));
  window.ApplyPreset("happiness");
  std::vector<std::vector<std::uint8_t>> packets;
  for (std::vector<std::uint8_t> b = rx.Receive(); !b.empty(); b = rx.Receive()) packets.push_back(b);
  ASSERT_GE(packets.size(), 2u) << "the face at the start, then the preset";
  const std::vector<std::uint8_t>& last = packets.back();
  ASSERT_EQ(last.size(), 270u + 36u + 7u) << "a UUID and the subject 'facecap'";
  EXPECT_EQ(last[0], 6);
  // mouthSmileLeft is the 24th of the 61 big-endian floats that end the packet.
  const size_t at = last.size() - 61 * 4 + 23 * 4;
  const std::uint32_t bits = (std::uint32_t{last[at]} << 24) | (std::uint32_t{last[at + 1]} << 16) |
                             (std::uint32_t{last[at + 2]} << 8) | last[at + 3];
  float smile;
  std::memcpy(&smile, &bits, sizeof smile);
  EXPECT_GT(smile, 0.9f);
}

}  // namespace
}  // namespace facecap

int main(int argc, char** argv) { return facecap::testing::RunGuiTests(argc, argv, "gui_interchange_test"); }
