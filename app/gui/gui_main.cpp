// facecap: the desktop application. `facecap --help` lists the options.
#include <QApplication>
#include <QCommandLineParser>
#include <QScreen>
#include <QSurfaceFormat>
#include <QTimer>
#include <cstdio>

#include "main_window.h"
#include "muscle_editor.h"
#include "tracking_panel.h"

int main(int argc, char** argv) {
  QSurfaceFormat format;
  format.setVersion(3, 3);
  format.setProfile(QSurfaceFormat::CoreProfile);
  format.setDepthBufferSize(24);
  format.setSamples(4);
  QSurfaceFormat::setDefaultFormat(format);
  QApplication app(argc, argv);
  QApplication::setApplicationName("facecap");
  QApplication::setOrganizationName("facecap");
  QApplication::setApplicationVersion(FACECAP_VERSION);

  QCommandLineParser parser;
  parser.setApplicationDescription("Live stereo marker capture and muscle-driven face animation.");
  parser.addHelpOption();
  parser.addVersionOption();
  QCommandLineOption face_opt("face", "Face: default, geoface, geoface:DIR or a face path.", "FACE",
                              "default");
  QCommandLineOption demo_opt("demo", "Start on the built-in default, playing the expressions.");
  QCommandLineOption expression_opt("expression", "Show this expression preset.", "NAME");
  QCommandLineOption view_opt("view", "Camera: front, three-quarter or side.", "VIEW", "front");
  QCommandLineOption muscles_opt("muscles", "Draw the muscles.");
  QCommandLineOption wire_opt("wireframe", "Draw the wireframe.");
  QCommandLineOption shot_opt("screenshot", "Save the whole window to FILE before quitting.", "FILE");
  QCommandLineOption quit_opt("quit-after", "Quit after SECONDS.", "SECONDS");
  QCommandLineOption size_opt("size", "Window size WxH.", "WxH", "1400x900");
  QCommandLineOption dock_opt("dock", "Bring a dock to the front: muscles or tracking.", "DOCK");
  QCommandLineOption edit_opt("edit-muscle", "Select this muscle in the muscle editor.", "NAME");
  QCommandLineOption motion_opt("motion", "Draw motion vectors from the neutral face.");
  QCommandLineOption find_opt("find-markers", "Find and label the markers in the tracking preview.");
  QCommandLineOption osc_opt("osc", "Stream the DOFs over OSC (UDP) to HOST:PORT.", "HOST:PORT");
  QCommandLineOption vmc_opt("vmc", "With --osc: also send VMC blendshapes (/VMC/Ext/Blend/*).");
  QCommandLineOption map_opt("osc-mapping", "With --vmc: DOF -> blendshape map (JSON).", "FILE");
  parser.addOptions({face_opt, demo_opt, expression_opt, view_opt, muscles_opt, wire_opt, shot_opt,
                     quit_opt, size_opt, dock_opt, edit_opt, motion_opt, find_opt, osc_opt, vmc_opt,
                     map_opt});
  parser.process(app);

  facecap::MainWindow window;
  const QStringList size = parser.value(size_opt).split('x');
  if (size.size() == 2) window.resize(size[0].toInt(), size[1].toInt());
  if (!window.OpenFace(parser.value(face_opt)) && parser.value(face_opt) != "default") {
    window.OpenFace("default");
  }
  if (parser.isSet(expression_opt)) window.ApplyPreset(parser.value(expression_opt));
  if (parser.isSet(osc_opt)) {
    window.StartOscStream(parser.value(osc_opt), parser.isSet(vmc_opt), parser.value(map_opt));
  }
  const QString view = parser.value(view_opt);
  window.viewport()->SetView(view == "side"            ? facecap::FaceViewport::View::kSide
                             : view == "three-quarter" ? facecap::FaceViewport::View::kThreeQuarter
                                                       : facecap::FaceViewport::View::kFront);
  window.viewport()->SetShowMuscles(parser.isSet(muscles_opt));
  window.viewport()->SetWireframe(parser.isSet(wire_opt));
  window.viewport()->SetShowMotion(parser.isSet(motion_opt));
  if (parser.value(dock_opt) == "muscles") window.muscle_editor()->raise();
  if (parser.value(dock_opt) == "tracking") window.tracking_panel()->raise();
  if (parser.isSet(find_opt)) window.tracking_panel()->FindMarkers();
  if (parser.isSet(edit_opt) && window.face()) {
    window.muscle_editor()->raise();
    window.muscle_editor()->SelectMuscle(window.face()->face.rig.MuscleIndex(parser.value(edit_opt).toStdString()));
  }
  window.show();
  if (parser.isSet(demo_opt)) window.SetPlaying(true);

  if (parser.isSet(quit_opt)) {
    const int ms = static_cast<int>(parser.value(quit_opt).toDouble() * 1000.0);
    const QString shot = parser.value(shot_opt);
    QTimer::singleShot(ms, &window, [&window, shot] {
      if (!shot.isEmpty()) {
        if (!window.grab().save(shot)) {
          std::fprintf(stderr, "facecap: cannot save the screenshot to %s\n", qPrintable(shot));
          QApplication::exit(1);
          return;
        }
      }
      QApplication::quit();
    });
  }
  return app.exec();
}
