// GUI smoke tests under a real X display (Xvfb with Mesa's llvmpipe; ./facecap.sh test starts
// one). QOpenGLWidget needs OpenGL, so QT_QPA_PLATFORM=offscreen is not enough.
#include <gtest/gtest.h>

#include <QApplication>
#include <QMessageBox>
#include <QSlider>
#include <QSurfaceFormat>
#include <QTest>
#include <cstdlib>

#include "main_window.h"
#include "test_faces.h"

namespace facecap {
namespace {

void Pump(int ms) {
  QTest::qWait(ms);
  QApplication::processEvents();
}

TEST(Gui, StartsOnTheDefaultHeadAndDrawsIt) {
  MainWindow window;
  ASSERT_TRUE(window.OpenFace("default"));
  window.show();
  ASSERT_TRUE(QTest::qWaitForWindowExposed(&window));
  Pump(300);
  EXPECT_GT(window.viewport()->frames_drawn(), 0) << "the OpenGL viewport never painted";
  EXPECT_EQ(window.positions().cols(), window.face()->face.VertexCount());
  // The image is not blank: the face covers part of the viewport.
  const QImage image = window.viewport()->grabFramebuffer();
  ASSERT_FALSE(image.isNull());
  const QRgb background = image.pixel(2, 2);
  int differing = 0;
  for (int y = 0; y < image.height(); y += 8) {
    for (int x = 0; x < image.width(); x += 8) differing += image.pixel(x, y) != background;
  }
  EXPECT_GT(differing, (image.width() / 8) * (image.height() / 8) / 10);
  const auto path = TestTempDir() / "gui_default.png";
  EXPECT_TRUE(window.grab().save(QString::fromStdString(path.string())));
}

TEST(Gui, MovingADofSliderChangesTheMesh) {
  MainWindow window;
  ASSERT_TRUE(window.OpenFace("default"));
  window.show();
  ASSERT_TRUE(QTest::qWaitForWindowExposed(&window));
  const Eigen::Matrix3Xd before = window.positions();
  const int jaw = window.face()->face.JawDof();
  QSlider* slider = window.dof_panel()->slider(jaw);
  slider->setValue(slider->maximum());
  Pump(50);
  const double moved = (window.positions() - before).colwise().norm().maxCoeff();
  EXPECT_GT(moved, 5.0) << "opening the jaw fully must move the chin by millimetres";
  EXPECT_NEAR(window.dof_panel()->dofs()[jaw], window.face()->face.rig.jaw.max_rad, 1e-9);
}

TEST(Gui, PresetsAndPlaybackDriveTheFace) {
  MainWindow window;
  ASSERT_TRUE(window.OpenFace("default"));
  window.show();
  ASSERT_TRUE(QTest::qWaitForWindowExposed(&window));
  const Eigen::Matrix3Xd neutral = window.positions();
  window.ApplyPreset("surprise");
  EXPECT_GT((window.positions() - neutral).colwise().norm().maxCoeff(), 1.0);
  window.ApplyPreset("neutral");
  EXPECT_LT((window.positions() - neutral).colwise().norm().maxCoeff(), 1e-9);
  window.SetPlaying(true);
  Pump(1800);  // past the first neutral second into the first expression
  EXPECT_TRUE(window.playing());
  EXPECT_GT((window.positions() - neutral).colwise().norm().maxCoeff(), 0.1);
}

TEST(Gui, AFaceThatCannotBeOpenedShowsAMessageAndKeepsTheCurrentFace) {
  MainWindow window;
  ASSERT_TRUE(window.OpenFace("default"));
  window.show();
  EXPECT_FALSE(window.OpenFace("/nonexistent/face.json"));
  Pump(50);
  auto* box = window.findChild<QMessageBox*>("error_message");
  ASSERT_NE(box, nullptr);
  EXPECT_TRUE(box->text().contains("nonexistent"));
  EXPECT_EQ(window.face()->face.name, "default");
  box->close();
}

}  // namespace
}  // namespace facecap

int main(int argc, char** argv) {
  if (!std::getenv("DISPLAY")) {
    std::fprintf(stderr,
                 "gui_test needs an X display with OpenGL (run it through ./facecap.sh test, "
                 "which starts Xvfb, or set DISPLAY)\n");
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
