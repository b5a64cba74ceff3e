// The main() of the GUI test programs: refuses to run without an X display (with the way to get
// one), asks for a core-profile OpenGL 3.3 context with a depth buffer, keeps QSettings in Qt's
// test location, then runs the GoogleTest cases.
#pragma once

#include <gtest/gtest.h>

#include <QApplication>
#include <QStandardPaths>
#include <QSurfaceFormat>
#include <cstdio>
#include <cstdlib>

#include "test_tmp_cleanup.h"

namespace facecap::testing {

inline int RunGuiTests(int argc, char** argv, const char* program) {
  if (!std::getenv("DISPLAY")) {
    std::fprintf(stderr,
                 "%s needs an X display with OpenGL (run it through ./facecap.sh test, which starts "
                 "Xvfb, or set DISPLAY)\n",
                 program);
    return 1;
  }
  QSurfaceFormat format;
  format.setVersion(3, 3);
  format.setProfile(QSurfaceFormat::CoreProfile);
  format.setDepthBufferSize(24);
  QSurfaceFormat::setDefaultFormat(format);
  QApplication app(argc, argv);
  QStandardPaths::setTestModeEnabled(true);  // QSettings go to a test location
  ::testing::InitGoogleTest(&argc, argv);
  test_tmp::InstallTempDirCleanup();
  return RUN_ALL_TESTS();
}

}  // namespace facecap::testing
