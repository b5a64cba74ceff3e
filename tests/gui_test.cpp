// GUI smoke tests under a real X display (Xvfb with Mesa's llvmpipe; ./facecap.sh test starts
// one). The OpenGL viewport needs a display, so QT_QPA_PLATFORM=offscreen is not enough.
#include <gtest/gtest.h>

#include "gui_test_main.h"

#include <QApplication>
#include <QListWidget>
#include <QMessageBox>
#include <QSignalSpy>
#include <QSlider>
#include <QStandardPaths>
#include <QSurfaceFormat>
#include <QTest>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <opencv2/imgcodecs.hpp>

#include "calibration_wizard.h"
#include "expression_chart.h"
#include "loopback_udp.h"
#include "main_window.h"
#include "osc_message.h"
#include "performer_calibration.h"
#include "rbf/rbf.h"
#include "source_dialog.h"
#include "sticker_calibration.h"
#include "synth/performer.h"
#include "synth/stereo_rig.h"
#include "test_faces.h"
#include "tracking/marker_template.h"
#include "tracking_panel.h"
#include "util/error.h"

namespace facecap {
namespace {

void Pump(int ms) {
  QTest::qWait(ms);
  QApplication::processEvents();
}

// Pumps events until `done` holds or `seconds` pass; returns whether it held.
bool WaitFor(const std::function<bool()>& done, double seconds) {
  QElapsedTimer clock;
  clock.start();
  while (!done()) {
    if (clock.elapsed() > seconds * 1000.0) return false;
    QTest::qWait(20);
  }
  return true;
}

// The demo running until the neutral reference is captured and DOFs are solved.
::testing::AssertionResult WaitForSolvedFrames(MainWindow& window, double seconds = 90.0) {
  const bool ok = WaitFor(
      [&] {
        const auto& f = window.stereo_view()->frame();
        return f && f->record.neutral_ready && window.measurement().frames_painted > 5;
      },
      seconds);
  if (ok) return ::testing::AssertionSuccess();
  const auto& f = window.stereo_view()->frame();
  return ::testing::AssertionFailure() << "no solved frame reached the viewport; source error \""
                                       << window.last_source_error().toStdString() << "\", pipeline status \""
                                       << (f ? f->record.status : std::string("no frame")) << "\"";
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
  const QImage image = window.viewport()->Grab();
  ASSERT_FALSE(image.isNull());
  const QRgb background = image.pixel(2, 2);
  int differing = 0;
  for (int y = 0; y < image.height(); y += 8) {
    for (int x = 0; x < image.width(); x += 8) differing += image.pixel(x, y) != background;
  }
  EXPECT_GT(differing, (image.width() / 8) * (image.height() / 8) / 10);
  // The viewport is a native OpenGL window, which a widget grab leaves blank: the window's
  // screenshot must show the face where the viewport is.
  const QImage shot = window.Screenshot();
  const QPoint origin = window.centralWidget()->mapTo(&window, QPoint(0, 0));
  int samples = 0, same = 0;
  for (int y = 0; y < image.height(); y += 8) {
    for (int x = 0; x < image.width(); x += 8) {
      ++samples;
      same += shot.pixel(origin + QPoint(x, y)) == image.pixel(x, y);
    }
  }
  EXPECT_GT(same, samples * 95 / 100) << "the screenshot does not show the 3-D view";
  const auto path = TestTempDir() / "gui_default.png";
  EXPECT_TRUE(shot.save(QString::fromStdString(path.string())));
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

TEST(Gui, SoftwareRenderersAreRecognisedByName) {
  for (const char* name : {"llvmpipe (LLVM 15.0.6, 256 bits)", "softpipe", "Software Rasterizer", "Google SwiftShader",
                           "Microsoft Basic Render Driver", "GDI Generic"}) {
    EXPECT_TRUE(FaceViewport::IsSoftwareRenderer(name)) << name;
  }
  for (const char* name : {"NVIDIA GeForce RTX 3060/PCIe/SSE2", "Mesa Intel(R) UHD Graphics 620 (KBL GT2)",
                           "AMD Radeon RX 6600 (radeonsi, navi23, LLVM 15.0.6, DRM 3.49)", ""}) {
    EXPECT_FALSE(FaceViewport::IsSoftwareRenderer(name)) << name;
  }
}

// Mean absolute difference of two same-sized images over the pixels either draws (not the
// background colour of both), in grey levels per channel.
double MeanDifferenceOnFace(const QImage& a, const QImage& b) {
  const QRgb background = a.pixel(2, 2);
  double sum = 0.0;
  long count = 0;
  for (int y = 0; y < a.height(); ++y) {
    for (int x = 0; x < a.width(); ++x) {
      const QRgb p = a.pixel(x, y), q = b.pixel(x, y);
      if (p == background && q == background) continue;
      sum += (std::abs(qRed(p) - qRed(q)) + std::abs(qGreen(p) - qGreen(q)) + std::abs(qBlue(p) - qBlue(q))) / 3.0;
      ++count;
    }
  }
  return count > 0 ? sum / count : 1e9;
}

TEST(Gui, ADenseFaceIsDrawnThroughAReducedMeshOnSoftwareOpenGLAndInFullOnRequest) {
  MainWindow window;
  ASSERT_TRUE(window.OpenFace("default"));
  window.show();
  ASSERT_TRUE(QTest::qWaitForWindowExposed(&window));
  FaceViewport* viewport = window.viewport();
  const int full = window.face()->face.TriangleCount();
  ASSERT_GT(full, FaceViewport::kReducedSkinTriangles);
  ASSERT_TRUE(WaitFor([&] { return !viewport->renderer().isEmpty(); }, 10.0));
  // Automatic: reduced exactly when OpenGL runs in software (Xvfb's llvmpipe here).
  const bool software = FaceViewport::IsSoftwareRenderer(viewport->renderer());
  if (software) {
    // The reduced mesh is built in the background; the full one is drawn meanwhile.
    ASSERT_TRUE(WaitFor([&] { return viewport->drawing_reduced_skin(); }, 60.0))
        << "the reduced skin was never drawn on " << viewport->renderer().toStdString();
  } else {
    Pump(2000);
    EXPECT_FALSE(viewport->drawing_reduced_skin()) << viewport->renderer().toStdString();
    EXPECT_EQ(viewport->skin_triangles_drawn(), full);
  }
  // Reduced on request, whatever the renderer.
  ASSERT_TRUE(window.SetMeshDetail("reduced"));
  ASSERT_TRUE(WaitFor([&] { return viewport->drawing_reduced_skin(); }, 60.0));
  const QImage reduced = viewport->Grab();
  EXPECT_LE(viewport->skin_triangles_drawn(), FaceViewport::kReducedSkinTriangles);
  EXPECT_GE(viewport->skin_triangles_drawn(), FaceViewport::kReducedSkinTriangles * 8 / 10);
  // The markers' vertices are kept, so the markers lie on the surface drawn.
  ASSERT_NE(viewport->reduced_skin(), nullptr);
  const std::vector<int>& kept = viewport->reduced_skin()->vertices;
  for (const MarkerSpec& mk : window.face()->face.rig.markers) {
    EXPECT_TRUE(std::binary_search(kept.begin(), kept.end(), mk.vertex)) << mk.name;
  }
  // Full on request: the same picture to within a few grey levels where the face is.
  ASSERT_TRUE(window.SetMeshDetail("full"));
  const QImage whole = viewport->Grab();
  EXPECT_FALSE(viewport->drawing_reduced_skin());
  EXPECT_EQ(viewport->skin_triangles_drawn(), full);
  ASSERT_EQ(reduced.size(), whole.size());
  const double difference = MeanDifferenceOnFace(reduced, whole);
  std::printf("reduced %d / full %d triangles: mean difference %.2f grey levels on the face\n",
              FaceViewport::kReducedSkinTriangles, full, difference);
  EXPECT_LT(difference, 3.0) << "the reduced face does not look like the full one";
  // The wireframe always shows the full mesh.
  ASSERT_TRUE(window.SetMeshDetail("reduced"));
  viewport->SetWireframe(true);
  viewport->Grab();
  EXPECT_FALSE(viewport->drawing_reduced_skin());
  EXPECT_EQ(viewport->skin_triangles_drawn(), full);
  viewport->SetWireframe(false);
  viewport->Grab();
  EXPECT_TRUE(viewport->drawing_reduced_skin());
  EXPECT_FALSE(window.SetMeshDetail("medium"));
  // Another face while a build runs: the next one drawn belongs to the face now shown.
  ASSERT_TRUE(window.OpenFace("default"));
  ASSERT_TRUE(window.OpenFace("default"));
  ASSERT_TRUE(WaitFor([&] { return viewport->drawing_reduced_skin(); }, 60.0));
  for (const int v : viewport->reduced_skin()->vertices) ASSERT_LT(v, window.face()->face.VertexCount());
}

TEST(Gui, TheExpressionChartScrollsThinnedPointsUnderFixedAxes) {
  EXPECT_EQ(ExpressionChart::NiceCeiling(1.0), 1.0);
  EXPECT_EQ(ExpressionChart::NiceCeiling(1.01), 2.0);
  EXPECT_EQ(ExpressionChart::NiceCeiling(2.2), 2.5);
  EXPECT_EQ(ExpressionChart::NiceCeiling(3.0), 5.0);
  EXPECT_EQ(ExpressionChart::NiceCeiling(7.0), 10.0);
  EXPECT_NEAR(ExpressionChart::NiceCeiling(0.031), 0.05, 1e-12);
  EXPECT_EQ(ExpressionChart::NiceCeiling(std::nan("")), 1.0);
  EXPECT_EQ(ExpressionChart::NiceCeiling(-2.0), 1.0);

  ExpressionChart chart;
  chart.resize(900, 300);
  chart.show();
  ASSERT_TRUE(QTest::qWaitForWindowExposed(&chart));
  chart.SetPresets({"neutral", "happiness", "sadness"});
  // The redraw rate is the chart's own clock's, here the test's: no wait below depends on how
  // busy the machine is.
  qint64 now_ms = 0;
  chart.SetClock([&now_ms] { return now_ms; });
  auto wait = [&now_ms](qint64 ms) {
    now_ms += ms;
    QApplication::processEvents();
  };
  ASSERT_EQ(chart.series_count(), 2);
  // 25 s of a 60 Hz source; the chart redraws at most every 100 ms of its clock, so each
  // simulated second ends with a pause.
  double peak = 0.0;
  std::vector<double> plotted_before;  // times of the last redraw's points (not its newest)
  for (int second = 0; second < 25; ++second) {
    for (int k = 0; k < 60; ++k) {
      const double t = second + k / 60.0;
      const double d = 3.0 + 2.0 * std::sin(0.4 * t);
      peak = std::max(peak, d);
      // A frame that has other repaints to make does not redraw the chart.
      chart.AddSample(t, {0.0, d, 1.0}, 1, 0.5, /*may_redraw=*/false);
    }
    wait(110);
    const double last = second + 59 / 60.0;
    const int redraws = chart.redraw_count();
    chart.AddSample(last + 1e-3, {0.0, 3.0 + 2.0 * std::sin(0.4 * last), 1.0}, 1, 0.5);
    // The time axis does not move: 10 s up to now; the curves end at now.
    const auto [t0, t1] = chart.time_range();
    EXPECT_EQ(t0, -10.0) << "second " << second;
    EXPECT_EQ(t1, 0.0);
    const int count = chart.points_in(0);
    ASSERT_GT(count, 1);
    EXPECT_EQ(chart.redraw_count(), redraws + 1) << "second " << second;
    EXPECT_EQ(chart.point(0, count - 1).x(), 0.0);
    EXPECT_GE(chart.point(0, 0).x(), -10.0 - 1e-9);
    // A point plotted once stays plotted (at the same sample) while it is in the window: the
    // thinning does not shimmer as the curves scroll.
    std::vector<double> plotted;
    for (int i = 0; i + 1 < count; ++i) plotted.push_back(chart.point(0, i).x() + last + 1e-3);
    for (double t : plotted_before) {
      if (t < last + 1e-3 - 10.0 + 0.05) continue;  // scrolled out of the window
      const bool kept = std::any_of(plotted.begin(), plotted.end(), [t](double u) { return std::abs(u - t) < 1e-6; });
      EXPECT_TRUE(kept) << "the sample at " << t << " s was dropped, second " << second;
    }
    plotted_before = plotted;
    // A top above every curve on a round step, two to four steps high.
    const double top = chart.distance_top();
    const double step = chart.distance_step();
    EXPECT_EQ(step, ExpressionChart::NiceCeiling(step));
    EXPECT_NEAR(top / step, std::round(top / step), 1e-9);
    EXPECT_GE(top / step, 2.0 - 1e-9);
    EXPECT_LE(top / step, 4.0 + 1e-9);
    EXPECT_GE(top, peak * 0.999);
    EXPECT_LE(top, 2.0 * peak * 1.05);
  }
  // About 610 samples in the window, thinned to about one point per four pixels of the plot.
  EXPECT_LE(chart.points_in(0), 900 / 4 + 2);
  EXPECT_GE(chart.points_in(0), 60);
  // Held back for longer than 300 ms, the chart redraws anyway.
  wait(110);
  chart.AddSample(25.05, {0.0, 1.0, 1.0}, 1, 0.5);  // a redraw (more than 100 ms since the last)
  const int redraws = chart.redraw_count();
  chart.AddSample(25.1, {0.0, 1.0, 1.0}, 1, 0.5, /*may_redraw=*/false);
  EXPECT_EQ(chart.redraw_count(), redraws);
  wait(320);
  chart.AddSample(25.5, {0.0, 1.0, 1.0}, 1, 0.5, /*may_redraw=*/false);
  EXPECT_EQ(chart.redraw_count(), redraws + 1);
  // A redraw held back by the caller and followed by no sample is made shortly after.
  wait(110);
  chart.AddSample(25.6, {0.0, 2.0, 1.0}, 2, 0.25, /*may_redraw=*/false);
  EXPECT_EQ(chart.redraw_count(), redraws + 1);
  EXPECT_TRUE(WaitFor([&] { return chart.redraw_count() == redraws + 2; }, 2.0));
  EXPECT_TRUE(chart.estimate_text().contains("Sadness")) << chart.estimate_text().toStdString();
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

TEST(Gui, DemoModeProcessesFramesAndDrawsTheSolvedFace) {
  MainWindow window;
  ASSERT_TRUE(window.OpenFace("default"));
  window.show();
  ASSERT_TRUE(QTest::qWaitForWindowExposed(&window));
  const Eigen::Matrix3Xd neutral = window.positions();
  window.StartDemo();
  ASSERT_TRUE(WaitForSolvedFrames(window));
  EXPECT_TRUE(window.capturing());
  const auto frame = window.stereo_view()->frame();
  ASSERT_TRUE(frame);
  EXPECT_EQ(frame->left.width() * frame->decimation, 640);
  EXPECT_EQ(frame->left.height() * frame->decimation, 480);
  EXPECT_FALSE(frame->right.isNull());
  // The tracker labelled the face's markers and most are found.
  const TrackingResult& t = frame->record.tracking_result;
  EXPECT_EQ(t.left.size(), window.face()->face.rig.markers.size());
  int found = 0;
  for (bool lost : t.lost) found += !lost;
  EXPECT_GT(found, static_cast<int>(t.lost.size()) * 3 / 4);
  EXPECT_GE(t.left_candidates.size(), static_cast<size_t>(found));
  // The viewport shows the solved face (the performer is past neutral within a few seconds).
  ASSERT_TRUE(WaitFor([&] { return (window.positions() - neutral).colwise().norm().maxCoeff() > 0.5; }, 30.0))
      << "the solved face never left neutral although the performer makes expressions";
  EXPECT_EQ(window.positions().cols(), neutral.cols());
  // Latency was measured for painted frames, and the mailbox never held more than one result.
  EXPECT_GT(window.measurement().latency.count(), 0u);
  EXPECT_GT(window.measurement().latency.Percentile(0.5), 0.0);
  const WorkerStats w = window.worker()->stats();
  EXPECT_GT(w.frames, 5u);
  EXPECT_LE(w.mailbox_depth_max, 1);
  // Each live frame is drawn once: over the next 20 frames shown the viewport draws no more
  // often than frames are shown (a stray update() drew every live frame twice, halving the frame
  // rate the software rasteriser could keep), give or take an expose.
  const int drawn_before = window.viewport()->frames_drawn();
  const std::uint64_t shown_before = window.measurement().frames_shown;
  ASSERT_TRUE(WaitFor([&] { return window.measurement().frames_shown >= shown_before + 20; }, 120.0));
  const int drawn = window.viewport()->frames_drawn() - drawn_before;
  const auto shown = static_cast<int>(window.measurement().frames_shown - shown_before);
  EXPECT_LE(drawn, shown + 3) << drawn << " draws for " << shown << " frames shown";
  // The status bar shows the latency of the last 10 s, and its tooltip that of the whole run.
  const auto* latency = window.findChild<QLabel*>("status_latency");
  ASSERT_NE(latency, nullptr);
  EXPECT_TRUE(latency->text().startsWith(QString::fromUtf8("frame→face p50 "))) << latency->text().toStdString();
  EXPECT_TRUE(latency->toolTip().contains("over the last 10 s")) << latency->toolTip().toStdString();
  EXPECT_TRUE(latency->toolTip().contains("Since the source opened: p50 ")) << latency->toolTip().toStdString();
  // The expression chart has one line per expression (neutral is not plotted) with points.
  ASSERT_TRUE(WaitFor([&] { return window.expression_chart()->points_in(0) > 2; }, 10.0));
  EXPECT_EQ(window.expression_chart()->series_count(), 6);
  EXPECT_TRUE(window.expression_chart()->estimate_text().startsWith("Estimate: "));
  EXPECT_FALSE(window.expression_chart()->estimate_text().contains(QChar(0x2014)));
}

// Capture ▸ Source… offers the synthetic webcams' effects, and the synthetic performer seen
// through them (Motion-JPEG 75, the right camera 16 ms ahead, a 20 ms rolling shutter, the
// automatic controls wandering, a wide lens undistorted from the rig's calibration) is tracked
// and solved: its frames arrive as the decoded JPEG's
// BGR, each camera stamped by its own clock.
TEST(Gui, TheSyntheticPerformerIsSeenThroughWebcams) {
  SourceRequest current;
  current.fps = 30.0;
  current.webcam.right_offset_ms = 16.0;
  current.webcam.jpeg_quality = 75;
  current.webcam.readout_ms = 20.0;
  current.webcam.exposure_wander = 0.15;
  current.webcam.white_balance_wander = 0.1;
  current.lens_k1 = -0.2;
  SourceDialog dialog(current);
  const SourceRequest r = dialog.request();
  EXPECT_EQ(r.kind, SourceRequest::Kind::kSynthetic);
  EXPECT_EQ(r.webcam.jpeg_quality, 75);
  EXPECT_DOUBLE_EQ(r.webcam.right_offset_ms, 16.0);
  EXPECT_DOUBLE_EQ(r.webcam.readout_ms, 20.0);
  EXPECT_NEAR(r.webcam.exposure_wander, 0.15, 1e-9);
  EXPECT_NEAR(r.webcam.white_balance_wander, 0.1, 1e-9);
  EXPECT_EQ(r.webcam.exposure_ms, 0.0);
  EXPECT_EQ(r.webcam.defocus_px[1], 0.0);
  EXPECT_DOUBLE_EQ(r.lens_k1, -0.2);
  EXPECT_THROW(WebcamOptions::Parse("jpeg_quality=75,shutter=3"), InputError) << "an unknown key is named";
  EXPECT_THROW(WebcamOptions::Parse("readout_ms=fast"), InputError);
  EXPECT_EQ(WebcamOptions::Parse("jpeg_quality=75, defocus_right_px=1.5").defocus_px[1], 1.5);

  MainWindow window;
  ASSERT_TRUE(window.OpenFace("default"));
  window.show();
  ASSERT_TRUE(QTest::qWaitForWindowExposed(&window));
  window.worker()->SetRawWanted(true);
  window.OpenSource(r);
  ASSERT_TRUE(WaitForSolvedFrames(window, 180.0));
  const auto frame = window.stereo_view()->frame();
  ASSERT_TRUE(frame && frame->raw);
  EXPECT_EQ(frame->raw->left.image.format, PixelFormat::kBgr);
  EXPECT_NEAR(1e-6 * static_cast<double>(frame->raw->right.timestamp_ns - frame->raw->left.timestamp_ns), 16.0, 0.1);
  const TrackingResult& t = frame->record.tracking_result;
  int found = 0;
  for (bool lost : t.lost) found += !lost;
  EXPECT_GE(found, static_cast<int>(t.lost.size()) - 1) << "Motion-JPEG 75 loses at most a sticker now and then";
  EXPECT_TRUE(window.last_source_error().isEmpty()) << window.last_source_error().toStdString();
}

TEST(Gui, TheSyntheticPerformerLooksAboutAndTheGazeIsMeasured) {
  SourceRequest current;
  EXPECT_TRUE(current.eye_movements) << "the demo's performer moves its eyes by default";
  current.eye_movements = false;
  EXPECT_FALSE(SourceDialog(current).request().eye_movements);
  current.eye_movements = true;
  current.fps = 30.0;
  const SourceRequest r = SourceDialog(current).request();
  ASSERT_TRUE(r.eye_movements);

  MainWindow window;
  ASSERT_TRUE(window.OpenFace("default"));
  window.show();
  ASSERT_TRUE(QTest::qWaitForWindowExposed(&window));
  window.OpenSource(r);
  ASSERT_TRUE(WaitForSolvedFrames(window, 180.0));
  // The eyes leave straight ahead 1.5 s in: wait for a frame whose measured gaze is off centre.
  ASSERT_NE(window.face(), nullptr);
  const FaceModel& face = window.face()->face;
  std::shared_ptr<const LiveFrame> frame;
  ASSERT_TRUE(WaitFor(
      [&] {
        frame = window.stereo_view()->frame();
        return frame && frame->record.gaze.valid &&
               std::hypot(frame->record.gaze.yaw, frame->record.gaze.pitch) > 3.0 * M_PI / 180.0;
      },
      120.0));
  for (const EyeMeasurement& eye : frame->record.gaze.eyes) {
    EXPECT_TRUE(eye.views[0].found || eye.views[1].found);
  }
  EXPECT_NEAR(frame->record.dofs[face.GazeYawDof()], frame->record.gaze.yaw, 1e-12);
  EXPECT_TRUE(window.last_source_error().isEmpty()) << window.last_source_error().toStdString();
}

TEST(Gui, PerformerCalibrationPromptsEachPoseFitsAndSavesThePerformer) {
  MainWindow window;
  ASSERT_TRUE(window.OpenFace("default"));
  window.show();
  ASSERT_TRUE(QTest::qWaitForWindowExposed(&window));
  const auto dir = TestTempDir();
  window.SetPerformerPath(QString::fromStdString((dir / "performer.json").string()));
  PerformerCalibration* dialog = window.OpenPerformerCalibration();
  // Short poses (counted in the source's frames, so the same on any machine).
  dialog->SetTiming(0.1, 0.25);
  dialog->show();
  ASSERT_TRUE(QTest::qWaitForWindowExposed(dialog));

  // Started before the neutral is captured, the first poses see no solved frame: refused, naming
  // them, and nothing is written.
  window.StartDemo();
  dialog->Start();
  ASSERT_TRUE(WaitFor([&] { return dialog->finished(); }, 120.0));
  const QStringList missing = dialog->MissingPoses();
  ASSERT_FALSE(missing.isEmpty());
  EXPECT_EQ(missing.front(), "neutral");
  const auto* result = dialog->findChild<QLabel*>("performer_result");
  ASSERT_NE(result, nullptr);
  EXPECT_TRUE(result->text().contains("No frame was solved while these poses were held: neutral"))
      << result->text().toStdString();
  EXPECT_FALSE(std::filesystem::exists(dir / "performer.json"));

  // After the neutral capture every pose is held over solved frames; the take is fitted and saved.
  ASSERT_TRUE(WaitForSolvedFrames(window));
  dialog->Start();
  ASSERT_TRUE(WaitFor([&] { return dialog->pose() >= 4; }, 120.0));
  // Restarting cleared the first take's ticks: only the poses held so far carry one.
  const auto* list = dialog->findChild<QListWidget*>();
  ASSERT_NE(list, nullptr);
  EXPECT_TRUE(list->item(0)->text().startsWith(QString::fromUtf8("✓")));
  EXPECT_FALSE(list->item(11)->text().startsWith(QString::fromUtf8("✓")));
  if (const char* shots = std::getenv("FACECAP_SCREENSHOT_DIR"); shots && *shots) {
    dialog->grab().save(QString(shots) + "/gui_performer_calibration.png");
  }
  ASSERT_TRUE(WaitFor([&] { return dialog->finished(); }, 120.0));
  EXPECT_TRUE(dialog->MissingPoses().isEmpty()) << dialog->MissingPoses().join(", ").toStdString();
  ASSERT_TRUE(WaitFor([&] { return result->text().contains("Saved to"); }, 30.0)) << result->text().toStdString();
  ASSERT_TRUE(std::filesystem::exists(dir / "performer.json"));
  const PerformerModel performer = PerformerModel::Load(dir / "performer.json");
  EXPECT_EQ(performer.face, "default");
  EXPECT_EQ(performer.marker_names.size(), window.face()->face.rig.markers.size());
  EXPECT_GE(performer.frames, 12 * 20) << "every pose's frames are in the take";
  // The window says what was fitted; a fitted model explains the take at least as well or
  // frees the bounds the face model pinned (which take the poses make depends on the frames
  // the live source delivered).
  EXPECT_TRUE(performer.residual_mm_median_after <= performer.residual_mm_median_before ||
              performer.pinned_fraction_after < performer.pinned_fraction_before)
      << "residual " << performer.residual_mm_median_before << " -> " << performer.residual_mm_median_after
      << " mm, pinned " << performer.pinned_fraction_before << " -> " << performer.pinned_fraction_after;
  EXPECT_TRUE(result->text().contains(performer.explained_by_face ? "already explains this performer" : "Fitted from"))
      << result->text().toStdString();
  // The file loads again; one for another face is refused by name and the solve goes on.
  EXPECT_EQ(window.LoadPerformer(QString::fromStdString((dir / "performer.json").string())), QString());
  PerformerModel other = performer;
  other.face = "geoface";
  other.Save(dir / "other.json", 1.0);
  const QString refused = window.LoadPerformer(QString::fromStdString((dir / "other.json").string()));
  EXPECT_TRUE(refused.contains("made for face 'geoface'")) << refused.toStdString();
  const std::uint64_t shown = window.measurement().frames_shown;
  EXPECT_TRUE(WaitFor([&] { return window.measurement().frames_shown > shown + 5; }, 30.0));
}

TEST(Gui, MovingADofSliderDuringCaptureStopsFollowingAndPosesTheFace) {
  MainWindow window;
  ASSERT_TRUE(window.OpenFace("default"));
  window.show();
  window.StartDemo();
  ASSERT_TRUE(WaitForSolvedFrames(window));
  const int jaw = window.face()->face.JawDof();
  QSlider* slider = window.dof_panel()->slider(jaw);
  slider->setValue(slider->maximum());
  Pump(300);  // frames keep arriving; the hand-posed face must stay
  EXPECT_FALSE(window.follow_capture());
  EXPECT_NEAR(window.dofs()[jaw], window.face()->face.rig.jaw.max_rad, 1e-9);
  Eigen::Matrix3Xd posed;
  FaceDeformer(&window.face()->face).Deform(window.dofs(), &posed);
  EXPECT_LT((window.positions() - posed).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Gui, SavedTemplateAndRbfCoefficientsRoundTrip) {
  MainWindow window;
  ASSERT_TRUE(window.OpenFace("default"));
  window.show();
  window.StartDemo();
  ASSERT_TRUE(WaitForSolvedFrames(window));
  const auto dir = TestTempDir() / "gui_roundtrip";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const QString templ = QString::fromStdString((dir / "template.json").string());
  const QString rbf = QString::fromStdString((dir / "markers.rbf.json").string());
  ASSERT_EQ(window.SaveTemplate(templ).toStdString(), "");
  ASSERT_EQ(window.SaveRbf(rbf).toStdString(), "");

  const MarkerTemplate t = MarkerTemplate::Load(templ.toStdString());
  ASSERT_TRUE(t.neutral.valid);
  EXPECT_EQ(t.size(), static_cast<int>(window.face()->face.rig.markers.size()));
  const RbfFile first = LoadRbf(rbf.toStdString());
  EXPECT_EQ(first.face, window.face()->face.name);
  ASSERT_EQ(first.marker_names.size(), static_cast<size_t>(t.size()));
  EXPECT_EQ(first.marker_names[0], t.markers[0].name);
  // The RBF's centres are the template's neutral markers.
  EXPECT_LT((first.map.centres() - t.neutral.in_head).cwiseAbs().maxCoeff(), 1e-9);
  // The map reproduces the face's marker vertices at its centres.
  for (int j = 0; j < t.size(); ++j) {
    const Eigen::Vector3d at = first.map.Evaluate(Eigen::Vector3d(t.neutral.in_head.col(j)));
    const Eigen::Vector3d vertex = window.face()->face.neutral.col(window.face()->face.rig.markers[j].vertex);
    EXPECT_LT((at - vertex).norm(), 1e-6) << t.markers[j].name;
  }
  // Reopening the template in the pipeline gives the same coefficients again.
  ASSERT_EQ(window.LoadTemplate(templ).toStdString(), "");
  const QString rbf2 = QString::fromStdString((dir / "again.rbf.json").string());
  ASSERT_EQ(window.SaveRbf(rbf2).toStdString(), "");
  const RbfFile second = LoadRbf(rbf2.toStdString());
  EXPECT_LT((second.map.weights() - first.map.weights()).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((second.map.polynomial() - first.map.polynomial()).cwiseAbs().maxCoeff(), 1e-9);
  // A template for another face is refused with a message naming the file.
  MarkerTemplate other = t;
  other.markers.pop_back();
  other.neutral.in_head.conservativeResize(3, other.size());
  const QString bad = QString::fromStdString((dir / "short.json").string());
  other.Save(bad.toStdString());
  const QString error = window.LoadTemplate(bad);
  EXPECT_TRUE(error.contains("short.json")) << error.toStdString();
}

TEST(Gui, AMissingCameraShowsAMessageAndTheAppKeepsRunning) {
  MainWindow window;
  ASSERT_TRUE(window.OpenFace("default"));
  window.show();
  SourceRequest r;
  r.kind = SourceRequest::Kind::kSpec;
  r.spec = "v4l2:/dev/facecap-missing-left,/dev/facecap-missing-right";
  QSignalSpy status(&window, &MainWindow::SourceStatusChanged);
  window.OpenSource(r);
  ASSERT_TRUE(WaitFor([&] { return !status.isEmpty(); }, 20.0));
  EXPECT_FALSE(status.first().at(0).toBool());
  EXPECT_FALSE(window.capturing());
  auto* box = window.findChild<QMessageBox*>("error_message");
  ASSERT_NE(box, nullptr);
  EXPECT_TRUE(box->text().contains("facecap-missing-left")) << box->text().toStdString();
  box->close();
  // The window still works: the demo starts and frames arrive.
  window.StartDemo();
  EXPECT_TRUE(WaitFor([&] { return window.measurement().frames_painted > 3; }, 30.0));
}

TEST(Gui, TheFrameTraceHasALinePerPaintedFrame) {
  const auto path = TestTempDir() / "gui_frames.csv";
  std::filesystem::remove(path);
  std::uint64_t painted = 0;
  {
    MainWindow window;
    ASSERT_TRUE(window.OpenFace("default"));
    window.show();
    QString error;
    EXPECT_FALSE(window.StartFrameTrace("/nonexistent-facecap-dir/frames.csv", &error));
    EXPECT_TRUE(error.contains("/nonexistent-facecap-dir/frames.csv")) << error.toStdString();
    window.StartDemo();
    ASSERT_TRUE(WaitForSolvedFrames(window));  // the chart plots solved frames only
    window.ResetMeasurement();
    ASSERT_TRUE(window.StartFrameTrace(QString::fromStdString(path.string()), &error)) << error.toStdString();
    ASSERT_TRUE(WaitFor([&] { return window.measurement().frames_painted >= 40; }, 30.0));
    window.StopSource();
    Pump(300);
    painted = window.measurement().frames_painted;
  }  // the window closes the trace
  std::FILE* f = std::fopen(path.c_str(), "r");
  ASSERT_NE(f, nullptr);
  char header[256] = {};
  ASSERT_NE(std::fgets(header, sizeof header, f), nullptr);
  EXPECT_STREQ(header,
               "capture_ns,published_ns,taken_ns,paint_started_ns,swapped_ns,latency_ms,camera_views_before,"
               "chart_before,sliders_before\n");
  long long capture = 0, published = 0, taken = 0, started = 0, swapped = 0;
  double latency = 0.0;
  int views = 0, chart = 0, sliders = 0;
  int with_views = 0, with_chart = 0, with_sliders = 0;
  std::uint64_t lines = 0;
  long long previous_capture = 0;
  while (std::fscanf(f, "%lld,%lld,%lld,%lld,%lld,%lf,%d,%d,%d", &capture, &published, &taken, &started, &swapped,
                     &latency, &views, &chart, &sliders) == 9) {
    ++lines;
    // The stages in order on one clock, and the latency their span.
    EXPECT_LE(capture, published);
    EXPECT_LE(published, taken);
    EXPECT_LE(taken, started);
    EXPECT_LE(started, swapped);
    EXPECT_GT(capture, previous_capture);
    previous_capture = capture;
    EXPECT_NEAR(latency, static_cast<double>(swapped - capture) / 1e6, 1e-3);
    with_views += views;
    with_chart += chart;
    with_sliders += sliders;
  }
  EXPECT_TRUE(std::feof(f)) << "a malformed line after " << lines;
  std::fclose(f);
  EXPECT_EQ(lines, painted);
  // In 40 solved frames or more (two thirds of a second at 60 Hz) the camera views (30 Hz), the
  // chart and the sliders (10 Hz each) each repainted before some frame.
  EXPECT_GT(with_views, 0);
  EXPECT_GT(with_chart, 0);
  EXPECT_GT(with_sliders, 0);
}

TEST(Gui, RecordedSessionReopensWithATimeline) {
  MainWindow window;
  ASSERT_TRUE(window.OpenFace("default"));
  window.show();
  window.StartDemo();
  ASSERT_TRUE(WaitFor([&] { return window.measurement().frames_shown > 3; }, 30.0));
  const auto dir = TestTempDir() / "gui_session";
  std::filesystem::remove_all(dir);
  const QString folder = QString::fromStdString(dir.string());
  QMetaObject::invokeMethod(
      window.worker(), [&] { window.worker()->StartRecording(folder); }, Qt::BlockingQueuedConnection);
  // A given number of frames, however fast the machine delivers them.
  ASSERT_TRUE(WaitFor([&] { return window.worker()->recorded_frames() >= 12; }, 60.0));
  QMetaObject::invokeMethod(
      window.worker(), [&] { window.worker()->StopRecording(); }, Qt::BlockingQueuedConnection);
  ASSERT_TRUE(std::filesystem::exists(dir / "session.json"));
  ASSERT_TRUE(std::filesystem::exists(dir / "calib.yml"));
  SourceRequest r;
  r.kind = SourceRequest::Kind::kSpec;
  r.spec = "session:" + folder;
  QSignalSpy status(&window, &MainWindow::SourceStatusChanged);
  window.OpenSource(r);
  ASSERT_TRUE(WaitFor([&] { return !status.isEmpty(); }, 20.0));
  ASSERT_TRUE(status.first().at(0).toBool()) << status.first().at(1).toString().toStdString();
  EXPECT_TRUE(status.first().at(1).toString().startsWith("session")) << status.first().at(1).toString().toStdString();
  const std::uint64_t before = window.measurement().frames_shown;
  ASSERT_TRUE(WaitFor([&] { return window.measurement().frames_shown > before + 2; }, 20.0));
  const auto frame = window.stereo_view()->frame();
  EXPECT_GE(frame->length, 12);
  // A recording's frame stamps are its own: no frame→face latency is shown for it.
  EXPECT_FALSE(frame->live);
  const auto* latency = window.findChild<QLabel*>("status_latency");
  ASSERT_NE(latency, nullptr);
  EXPECT_TRUE(WaitFor([&] { return latency->text() == "recording: no latency"; }, 10.0))
      << latency->text().toStdString();
  // Pausing and seeking shows the frame asked for.
  window.worker()->SetPaused(true);
  window.worker()->Seek(3);
  EXPECT_TRUE(WaitFor([&] { return window.stereo_view()->frame()->position == 3; }, 10.0));
  Pump(200);
  EXPECT_EQ(window.stereo_view()->frame()->position, 3);
  // Two seeks in quick succession, as a scrub makes: the views end on the last one, though it
  // came sooner than their 30-Hz refresh allows and no frame follows it.
  window.worker()->Seek(7);
  Pump(5);
  window.worker()->Seek(9);
  EXPECT_TRUE(WaitFor([&] { return window.stereo_view()->frame()->position == 9; }, 10.0));
  Pump(200);
  EXPECT_EQ(window.stereo_view()->frame()->position, 9);
}

// Tools ▸ Calibrate from the stickers: the performer's head motion over a take (counted in
// frames shown) gives the pose between the cameras; fitted, reported against the calibration in
// use, saved.
TEST(Gui, CalibrationFromTheStickersFitsTheRigAndSavesIt) {
  MainWindow window;
  ASSERT_TRUE(window.OpenFace("default"));
  window.show();
  ASSERT_TRUE(QTest::qWaitForWindowExposed(&window));
  window.StartDemo();
  ASSERT_TRUE(WaitFor([&] { return window.measurement().frames_shown > 3; }, 30.0));
  StickerCalibration* dialog = window.OpenStickerCalibration();
  dialog->show();
  dialog->SetSeconds(8.0);
  dialog->SetBaseline(150.0);
  QSignalSpy done(dialog, &StickerCalibration::Calibrated);
  dialog->Start();
  EXPECT_TRUE(dialog->collecting());
  ASSERT_TRUE(WaitFor([&] { return !done.isEmpty(); }, 240.0)) << dialog->collected() << " frames collected";
  ASSERT_TRUE(done.first().at(0).toBool()) << dialog->report().toStdString();
  ASSERT_TRUE(dialog->calibration().has_value());
  const StereoRig truth = window.stereo_view()->frame()->rig;
  const StereoRig& rig = *dialog->calibration();
  const double turn_deg = Eigen::AngleAxisd(rig.r * truth.r.transpose()).angle() * 180.0 / 3.14159265358979;
  EXPECT_LT(turn_deg, 0.5) << dialog->report().toStdString();
  EXPECT_NEAR(rig.baseline_mm(), 150.0, 1e-6);
  EXPECT_TRUE(dialog->report().contains("Against the calibration in use")) << dialog->report().toStdString();
  if (const char* shots = std::getenv("FACECAP_SCREENSHOT_DIR"); shots && *shots) {
    dialog->grab().save(QString(shots) + "/gui_sticker_calibration.png");
  }
  const auto path = TestTempDir() / "stickers.yml";
  EXPECT_EQ(dialog->SaveTo(QString::fromStdString(path.string())), QString());
  EXPECT_NEAR(StereoRig::Load(path).baseline_mm(), 150.0, 1e-6);
  EXPECT_FALSE(dialog->SaveTo(QString::fromStdString((TestTempDir() / "no" / "such" / "x.yml").string())).isEmpty());
}

// Two image folders from another recorder replay as a session does: the timeline scrubs them and
// no latency is shown for them.
TEST(Gui, ImageFoldersReplayWithATimeline) {
  const LoadedFace face = LoadFace("default");
  SynthOptions o;
  o.keep_bgr = true;
  SyntheticPerformer performer(&face.face, PerformanceByName(face, "happiness"), o);
  const auto dir = TestTempDir() / "gui_images";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir / "left");
  std::filesystem::create_directories(dir / "right");
  SynthFrame f;
  for (int k = 0; k < 20; ++k) {
    performer.Render(k, &f);
    char name[32];
    std::snprintf(name, sizeof name, "%04d.png", k);
    for (int v = 0; v < 2; ++v) {
      const Image& bgr = f.bgr[v];
      const cv::Mat mat(bgr.height, bgr.width, CV_8UC3, const_cast<std::uint8_t*>(bgr.data.data()), bgr.stride);
      ASSERT_TRUE(cv::imwrite((dir / (v == 0 ? "left" : "right") / name).string(), mat));
    }
  }
  CalibrationOf(performer.rig()).Save(dir / "calib.yml");

  MainWindow window;
  ASSERT_TRUE(window.OpenFace("default"));
  window.show();
  SourceRequest r;
  r.kind = SourceRequest::Kind::kSpec;
  r.spec = QString::fromStdString("images:" + (dir / "left").string() + "," + (dir / "right").string());
  r.calibration = QString::fromStdString((dir / "calib.yml").string());
  QSignalSpy status(&window, &MainWindow::SourceStatusChanged);
  window.OpenSource(r);
  ASSERT_TRUE(WaitFor([&] { return !status.isEmpty(); }, 20.0));
  ASSERT_TRUE(status.first().at(0).toBool()) << status.first().at(1).toString().toStdString();
  ASSERT_TRUE(WaitFor([&] { return window.measurement().frames_shown > 2; }, 20.0));
  const auto frame = window.stereo_view()->frame();
  EXPECT_EQ(frame->length, 20);
  EXPECT_FALSE(frame->live);
  const auto* timeline = window.findChild<QSlider*>("timeline");
  ASSERT_NE(timeline, nullptr);
  EXPECT_TRUE(WaitFor([&] { return timeline->isEnabled() && timeline->maximum() == 19; }, 10.0));
  const auto* latency = window.findChild<QLabel*>("status_latency");
  ASSERT_NE(latency, nullptr);
  EXPECT_TRUE(WaitFor([&] { return latency->text() == "recording: no latency"; }, 10.0))
      << latency->text().toStdString();
  window.worker()->SetPaused(true);
  window.worker()->Seek(12);
  EXPECT_TRUE(WaitFor([&] { return window.stereo_view()->frame()->position == 12; }, 10.0));
  EXPECT_TRUE(WaitFor([&] { return timeline->value() == 12; }, 10.0));
  if (const char* shots = std::getenv("FACECAP_SCREENSHOT_DIR"); shots && *shots) {
    Pump(300);
    window.Screenshot().save(QString(shots) + "/gui_image_folders.png");
  }
}

TEST(Gui, RemoteControlRecordsATakeBetweenRecordStartAndRecordStop) {
  MainWindow window;
  ASSERT_TRUE(window.OpenFace("default"));
  window.show();
  window.StartDemo();
  ASSERT_TRUE(WaitFor([&] { return window.measurement().frames_shown > 3; }, 30.0));
  const auto takes = TestTempDir() / "gui_takes";
  std::filesystem::remove_all(takes);
  ASSERT_TRUE(window.StartRemoteControl("127.0.0.1:0", QString::fromStdString(takes.string())));
  ASSERT_NE(window.remote_control(), nullptr);
  const int port = window.remote_control()->port();
  auto* record = window.findChild<QAction*>("record_action");
  ASSERT_NE(record, nullptr);
  LoopbackReceiver controller;
  controller.SendTo(port, EncodeOsc("/RecordStart", "si", {"Demo"}, {3}));
  ASSERT_TRUE(WaitFor([&] { return record->isChecked() && window.worker()->recorded_frames() >= 5; }, 60.0));
  EXPECT_EQ(DecodeOsc(controller.Receive()).path, "/RecordStartConfirm");
  controller.SendTo(port, EncodeOsc("/RecordStop"));
  ASSERT_TRUE(WaitFor([&] { return !record->isChecked(); }, 30.0));
  Pump(50);  // the confirmation is sent from the same handler
  EXPECT_EQ(DecodeOsc(controller.Receive()).path, "/RecordStopConfirm");
  EXPECT_TRUE(std::filesystem::exists(takes / "Demo_003" / "session.json"));
  EXPECT_TRUE(std::filesystem::exists(takes / "Demo_003" / "calib.yml"));
  // The same slate and take again: a new folder beside it, never over it.
  controller.SendTo(port, EncodeOsc("/RecordStart", "si", {"Demo"}, {3}));
  ASSERT_TRUE(WaitFor([&] { return record->isChecked(); }, 30.0));
  controller.SendTo(port, EncodeOsc("/RecordStop"));
  ASSERT_TRUE(WaitFor([&] { return !record->isChecked(); }, 30.0));
  EXPECT_TRUE(std::filesystem::exists(takes / "Demo_003_2" / "session.json"));
  // A port in use is refused with the message shown; the listener already running stays.
  LoopbackReceiver busy;
  EXPECT_FALSE(window.StartRemoteControl("127.0.0.1:" + QString::number(busy.port()), {}));
  Pump(50);
  auto* box = window.findChild<QMessageBox*>("error_message");
  ASSERT_NE(box, nullptr);
  EXPECT_TRUE(box->text().contains("another port")) << box->text().toStdString();
  box->close();
  EXPECT_EQ(window.remote_control()->port(), port);
}

TEST(Gui, StereoViewBrushesPixelsAndSelectsMarkers) {
  MainWindow window;
  ASSERT_TRUE(window.OpenFace("default"));
  window.show();
  window.StartDemo();
  ASSERT_TRUE(WaitForSolvedFrames(window));
  window.worker()->SetPaused(true);
  Pump(300);  // a frame in flight lands; then the views stay still
  StereoView* view = window.stereo_view();
  // Clicking on a tracked marker selects it.
  const auto frame = view->frame();
  const TrackingResult& t = frame->record.tracking_result;
  int marker = 0;
  while (marker < static_cast<int>(t.lost.size()) && t.lost[marker]) ++marker;
  ASSERT_LT(marker, static_cast<int>(t.lost.size()));
  QSignalSpy clicked(view, &StereoView::markerClicked);
  const QPointF at = view->ImageToWidget(0, QPointF(t.left[marker].x(), t.left[marker].y()));
  QTest::mouseClick(view, Qt::LeftButton, Qt::NoModifier, at.toPoint());
  ASSERT_EQ(clicked.count(), 1);
  const int picked = clicked.first().at(0).toInt();
  // The nearest marker to the click (markers can sit a few pixels apart).
  const Eigen::Vector2d a = t.left[picked];
  EXPECT_LT((view->ImageToWidget(0, QPointF(a.x(), a.y())) - at).manhattanLength(), 20.0);
  EXPECT_EQ(view->selected_marker(), picked);
  // In brush mode a right-button stroke gives negative samples: pixels inside the image around
  // the stroke, in image coordinates.
  view->SetBrushMode(true);
  view->SetBrushRadius(2);
  QSignalSpy brushed(view, &StereoView::brushed);
  const QPointF from = view->ImageToWidget(1, QPointF(300, 240));
  const QPointF to = view->ImageToWidget(1, QPointF(310, 240));
  QTest::mousePress(view, Qt::RightButton, Qt::NoModifier, from.toPoint());
  QMouseEvent move(QEvent::MouseMove, QPointF(to.toPoint()), view->mapToGlobal(QPointF(to.toPoint())), Qt::NoButton,
                   Qt::RightButton, Qt::NoModifier);
  QApplication::sendEvent(view, &move);
  QTest::mouseRelease(view, Qt::RightButton, Qt::NoModifier, to.toPoint());
  ASSERT_EQ(brushed.count(), 1);
  EXPECT_EQ(brushed.first().at(0).toInt(), 1);
  EXPECT_FALSE(brushed.first().at(2).toBool());
  const auto pixels = brushed.first().at(1).value<QVector<QPoint>>();
  ASSERT_FALSE(pixels.isEmpty());
  const QPointF start_px = view->WidgetToImage(1, QPointF(from.toPoint()));
  const QPointF end_px = view->WidgetToImage(1, QPointF(to.toPoint()));
  for (const QPoint& p : pixels) {
    EXPECT_GE(p.x(), static_cast<int>(std::floor(std::min(start_px.x(), end_px.x()))) - 2);
    EXPECT_LE(p.x(), static_cast<int>(std::floor(std::max(start_px.x(), end_px.x()))) + 2);
    EXPECT_NEAR(p.y(), start_px.y(), 3.0);
  }
}

TEST(Gui, BrushingTheCameraViewsTrainsTheTrackingPredicate) {
  MainWindow window;
  ASSERT_TRUE(window.OpenFace("default"));
  window.show();
  window.StartDemo();
  auto* brush = window.findChild<QAction*>("brush_cameras");
  ASSERT_NE(brush, nullptr);
  brush->setChecked(true);
  ASSERT_TRUE(WaitForSolvedFrames(window));
  ASSERT_TRUE(WaitFor([&] { return window.stereo_view()->frame() && window.stereo_view()->frame()->raw; }, 20.0));
  window.worker()->SetPaused(true);
  Pump(300);
  StereoView* view = window.stereo_view();
  const auto shown = view->frame();
  ASSERT_TRUE(shown->raw);
  const TrackingResult& t = shown->record.tracking_result;
  int marker = 0;
  while (marker < static_cast<int>(t.lost.size()) && t.lost[marker]) ++marker;
  ASSERT_LT(marker, static_cast<int>(t.lost.size()));
  // A short left-drag across the sticker's centre in the left view.
  view->SetBrushRadius(1);
  const QPointF c(t.left[marker].x(), t.left[marker].y());
  const QPointF from = view->ImageToWidget(0, c - QPointF(1.0, 0.0));
  const QPointF to = view->ImageToWidget(0, c + QPointF(1.0, 0.0));
  QTest::mousePress(view, Qt::LeftButton, Qt::NoModifier, from.toPoint());
  QMouseEvent move(QEvent::MouseMove, QPointF(to.toPoint()), view->mapToGlobal(QPointF(to.toPoint())), Qt::NoButton,
                   Qt::LeftButton, Qt::NoModifier);
  QApplication::sendEvent(view, &move);
  QTest::mouseRelease(view, Qt::LeftButton, Qt::NoModifier, to.toPoint());
  // The tracking dock now holds the frame brushed on and a predicate trained on the sticker.
  TrackingPanel* panel = window.tracking_panel();
  const Image& left = panel->frame().left.image;
  ASSERT_EQ(left.width, shown->raw->left.image.width);
  ASSERT_EQ(left.height, shown->raw->left.image.height);
  EXPECT_TRUE(std::equal(left.data.begin(), left.data.end(), shown->raw->left.image.data.begin()));
  const ColourPredicate& p = panel->predicate();
  EXPECT_GT(p.AcceptedCells(), 0);
  EXPECT_NE(p.AcceptedCells(), ColourPredicate::DefaultBlue().AcceptedCells());
  const int x = static_cast<int>(std::floor(c.x())), y = static_cast<int>(std::floor(c.y()));
  const std::uint8_t* m = left.row(y) + (x & ~1) * 2;
  EXPECT_TRUE(p.Test(m[(x & 1) ? 2 : 0], m[1], m[3])) << "the brushed sticker colour is accepted";
  // Off again: frames are no longer copied for brushing.
  brush->setChecked(false);
  window.worker()->SetPaused(false);
  EXPECT_TRUE(WaitFor([&] { return view->frame() && view->frame() != shown && !view->frame()->raw; }, 20.0));
}

TEST(Gui, CalibrationWizardCalibratesTheSyntheticChessboard) {
  MainWindow window;
  ASSERT_TRUE(window.OpenFace("default"));
  window.show();
  CalibrationWizard wizard(&window);
  std::shared_ptr<const LiveFrame> latest;
  QObject::connect(&window, &MainWindow::FrameShown, &wizard, [&](std::shared_ptr<const LiveFrame> f) { latest = f; });
  SourceRequest r;
  r.kind = SourceRequest::Kind::kChessboard;
  r.fps = 8.0;
  window.OpenSource(r);
  ASSERT_TRUE(WaitFor([&] { return latest != nullptr; }, 30.0)) << window.last_source_error().toStdString();
  // Every pose of the board once, in order, whatever the machine's speed.
  window.worker()->SetPaused(true);
  for (int pose = 0; pose < 10; ++pose) {
    window.worker()->Seek(pose);
    ASSERT_TRUE(WaitFor([&] { return latest->position == pose; }, 30.0)) << "pose " << pose;
    ASSERT_TRUE(wizard.AddViewPair(latest->left, latest->right)) << "the board was not found in pose " << pose;
  }
  EXPECT_EQ(wizard.views(), 10);
  EXPECT_GT(wizard.coverage(0), 0.3);
  EXPECT_GT(wizard.coverage(1), 0.3);
  QSignalSpy done(&wizard, &CalibrationWizard::Calibrated);
  wizard.Calibrate();
  ASSERT_TRUE(WaitFor([&] { return !done.isEmpty(); }, 120.0));
  ASSERT_TRUE(done.first().at(0).toBool()) << wizard.report().toStdString();
  ASSERT_TRUE(wizard.calibration().has_value());
  // The virtual rig: f = 770 px, 150 mm vertical baseline (right camera below the left).
  const StereoRig& rig = *wizard.calibration();
  EXPECT_NEAR(rig.baseline_mm(), 150.0, 2.0);
  // Ten poses 650–950 mm away, ±25° tilt, with the five distortion terms free, pin the focal
  // length to about 1 % (778 px measured): the tolerance is 2 %.
  EXPECT_NEAR(rig.left.k(0, 0), 770.0, 0.02 * 770.0) << wizard.report().toStdString();
  EXPECT_NEAR(rig.right.k(1, 1), 770.0, 0.02 * 770.0);
  EXPECT_NEAR(std::abs(rig.t.y()), 150.0, 3.0);
  EXPECT_TRUE(wizard.report().contains("RMS reprojection error")) << wizard.report().toStdString();
  // A view without the board is refused.
  QImage blank(640, 480, QImage::Format_RGB888);
  blank.fill(Qt::gray);
  EXPECT_FALSE(wizard.AddViewPair(blank, blank));
  EXPECT_EQ(wizard.views(), 10);
}

}  // namespace
}  // namespace facecap

int main(int argc, char** argv) { return facecap::testing::RunGuiTests(argc, argv, "gui_test"); }
