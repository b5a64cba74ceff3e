// The GUI's glTF export and OSC streaming (app/gui/main_window.cpp) under a real X display
// (./facecap.sh test starts a private Xvfb; QOpenGLWidget needs OpenGL).
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <QApplication>
#include <QMessageBox>
#include <QSurfaceFormat>
#include <QTest>
#include <arpa/inet.h>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "gltf/gltf_export.h"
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
  EXPECT_EQ(glb.json["meshes"][0]["primitives"][0]["targets"].size(), window.face()->face.rig.muscles.size());
  ASSERT_EQ(glb.json["animations"].size(), 1u);
  // An unwritable path is a message, not a crash, and nothing is written.
  EXPECT_FALSE(window.ExportGltf("/nonexistent-dir/x.glb"));
  QApplication::processEvents();
  EXPECT_NE(window.findChild<QMessageBox*>("error_message"), nullptr);
}

TEST(GuiInterchange, StreamsThePlayedBackDofsOverOsc) {
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  socklen_t len = sizeof a;
  getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  timeval tv{2, 0};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);

  MainWindow window;
  ASSERT_TRUE(window.OpenFace("default"));
  window.show();
  ASSERT_TRUE(QTest::qWaitForWindowExposed(&window));
  EXPECT_FALSE(window.StartOscStream("127.0.0.1:0", false));
  ASSERT_TRUE(window.StartOscStream(QString("127.0.0.1:%1").arg(ntohs(a.sin_port)), true));
  window.ApplyPreset("surprise");
  window.SetPlaying(true);
  QTest::qWait(300);
  window.SetPlaying(false);
  const long frames = window.osc_stream()->summary().frames;
  EXPECT_GE(frames, 3);  // the start frame, the preset, playback ticks
  std::vector<char> buf(65536);
  long received = 0;
  bool saw_jaw_open = false;
  for (long i = 0; i < frames; ++i) {
    const ssize_t n = recv(fd, buf.data(), buf.size(), 0);
    if (n <= 0) break;
    ++received;
    const std::string text(buf.data(), static_cast<size_t>(n));
    EXPECT_EQ(text.rfind("#bundle", 0), 0u);
    saw_jaw_open = saw_jaw_open || text.find("jawOpen") != std::string::npos;
  }
  close(fd);
  EXPECT_EQ(received, frames);
  EXPECT_TRUE(saw_jaw_open);
  // Opening another face ends the stream (it referred to the old face).
  ASSERT_TRUE(window.OpenFace("default"));
  EXPECT_EQ(window.osc_stream(), nullptr);
}

}  // namespace
}  // namespace facecap

int main(int argc, char** argv) {
  if (!std::getenv("DISPLAY")) {
    std::fprintf(stderr,
                 "gui_interchange_test needs an X display with OpenGL (run it through "
                 "./facecap.sh test, which starts Xvfb, or set DISPLAY)\n");
    return 1;
  }
  QSurfaceFormat format;
  format.setVersion(3, 3);
  format.setProfile(QSurfaceFormat::CoreProfile);
  format.setDepthBufferSize(24);
  QSurfaceFormat::setDefaultFormat(format);
  QApplication app(argc, argv);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
