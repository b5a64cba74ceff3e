// GUI tests of the editing side under a real X display (Xvfb with Mesa's llvmpipe; ./facecap.sh
// test starts one): the muscle editor (drag, numeric edits, mirror, undo/redo, save/load) and the
// tracking panel (brush training, template editing and vertex binding, neutral capture, save/load
// of the template and the RBF coefficients).
#include <gtest/gtest.h>

#include "gui_test_main.h"

#include <Eigen/Geometry>
#include <QApplication>
#include <QElapsedTimer>
#include <QMouseEvent>
#include <QSignalSpy>
#include <QSurfaceFormat>
#include <QTest>
#include <cmath>
#include <cstdlib>
#include <fstream>

#include "main_window.h"
#include "muscle/face_io.h"
#include "muscle_editor.h"
#include "synth/performer.h"
#include "test_faces.h"
#include "tracking_panel.h"

namespace facecap {
namespace {

void Pump(int ms) {
  QTest::qWait(ms);
  QApplication::processEvents();
}

// On a widget or a window (the 3-D viewport is a native OpenGL window).
template <typename Target>
void Mouse(Target* w, QEvent::Type type, const QPointF& at, Qt::MouseButton button, Qt::MouseButtons buttons) {
  QMouseEvent e(type, at, w->mapToGlobal(at), button, buttons, Qt::NoModifier);
  QApplication::sendEvent(w, &e);
}

// Press at `from`, move in `steps` to `to`, release: a real drag as the user makes it.
template <typename Target>
void Drag(Target* w, const QPointF& from, const QPointF& to, int steps = 6) {
  Mouse(w, QEvent::MouseButtonPress, from, Qt::LeftButton, Qt::LeftButton);
  for (int i = 1; i <= steps; ++i) {
    Mouse(w, QEvent::MouseMove, from + (to - from) * (static_cast<double>(i) / steps), Qt::NoButton, Qt::LeftButton);
  }
  Mouse(w, QEvent::MouseButtonRelease, to, Qt::LeftButton, Qt::NoButton);
}

double MaxDiff(const Eigen::Matrix3Xd& a, const Eigen::Matrix3Xd& b) { return (a - b).colwise().norm().maxCoeff(); }

struct Window {
  MainWindow window;
  Window() {
    EXPECT_TRUE(window.OpenFace("default"));
    window.show();
    EXPECT_TRUE(QTest::qWaitForWindowExposed(&window));
    Pump(100);
  }
  FaceModel& face() { return const_cast<LoadedFace*>(window.face())->face; }
};

TEST(GuiEdit, DraggingAMuscleHandleChangesTheMuscleAndTheMeshAndUndoRestoresBoth) {
  Window w;
  MuscleEditor* editor = w.window.muscle_editor();
  FaceViewport* viewport = w.window.viewport();
  const int m = w.face().rig.MuscleIndex("zygomatic_major_L");
  const int twin = w.face().rig.MuscleIndex("zygomatic_major_R");
  ASSERT_GE(m, 0);
  ASSERT_EQ(editor->TwinOf(m), twin);
  editor->SelectMuscle(m);
  Pump(50);
  // Selecting a muscle contracts it (60 % of its range) so its edits show on the face.
  EXPECT_NEAR(w.window.dof_panel()->dofs()[m], 0.6 * w.face().rig.muscles[m].max, 1e-9);
  const Muscle before = w.face().rig.muscles[m];
  const Muscle twin_before = w.face().rig.muscles[twin];
  const Eigen::Matrix3Xd mesh_before = w.window.positions();

  const int width = viewport->width();
  const QPointF handle = viewport->Project(before.insertion);
  EXPECT_EQ(viewport->PickHandle(handle), std::make_pair(m, 1));
  QElapsedTimer clock;
  clock.start();
  Drag(viewport, handle, handle + QPointF(-30.0, 25.0));
  std::fprintf(stderr, "drag of 6 moves (pick, rebuild, deform each): %.1f ms per move\n", clock.elapsed() / 6.0);
  Pump(50);

  EXPECT_EQ(viewport->width(), width) << "the editor's dock must not resize the view mid-drag";
  const Muscle after = w.face().rig.muscles[m];
  EXPECT_LT((after.origin - before.origin).norm(), 1e-12) << "only the insertion was dragged";
  EXPECT_GT((after.insertion - before.insertion).norm(), 3.0) << "the insertion follows the cursor (mm)";
  // The handle now sits under the cursor's end point.
  EXPECT_LT(QLineF(viewport->Project(after.insertion), handle + QPointF(-30.0, 25.0)).length(), 3.0);
  // Mirrored onto the twin through x = 0.
  const Muscle& twin_after = w.face().rig.muscles[twin];
  EXPECT_LT(
      (twin_after.insertion - Eigen::Vector3d(-after.insertion.x(), after.insertion.y(), after.insertion.z())).norm(),
      1e-9);
  EXPECT_EQ(twin_after.name, "zygomatic_major_R");
  const double moved = MaxDiff(w.window.positions(), mesh_before);
  EXPECT_GT(moved, 0.5) << "the contracted muscle's new insertion moves the skin";
  EXPECT_EQ(editor->undo_stack()->count(), 1) << "one drag is one undo step";

  editor->undo_stack()->undo();
  Pump(20);
  EXPECT_EQ(w.face().rig.muscles[m].insertion, before.insertion);
  EXPECT_EQ(w.face().rig.muscles[twin].insertion, twin_before.insertion);
  EXPECT_LT(MaxDiff(w.window.positions(), mesh_before), 1e-9) << "undo restores the mesh";

  // Ctrl+Shift+Z redoes, Ctrl+Z undoes again (the editor's shortcuts, on the active window).
  w.window.activateWindow();
  ASSERT_TRUE(QTest::qWaitForWindowActive(&w.window));
  QTest::keyClick(&w.window, Qt::Key_Z, Qt::ControlModifier | Qt::ShiftModifier);
  Pump(20);
  EXPECT_EQ(w.face().rig.muscles[m].insertion, after.insertion);
  EXPECT_NEAR(MaxDiff(w.window.positions(), mesh_before), moved, 1e-9);
  QTest::keyClick(&w.window, Qt::Key_Z, Qt::ControlModifier);
  Pump(20);
  EXPECT_EQ(w.face().rig.muscles[m].insertion, before.insertion);
}

TEST(GuiEdit, DraggingAnEllipsoidCentreWithoutMirrorLeavesTheTwin) {
  Window w;
  MuscleEditor* editor = w.window.muscle_editor();
  const int m = w.face().rig.MuscleIndex("orbicularis_oculi_L");
  const int twin = w.face().rig.MuscleIndex("orbicularis_oculi_R");
  editor->mirror_box()->setChecked(false);
  editor->SelectMuscle(m);
  Pump(50);
  const Muscle before = w.face().rig.muscles[m];
  const Muscle twin_before = w.face().rig.muscles[twin];
  const Eigen::Matrix3Xd mesh_before = w.window.positions();
  const QPointF centre = w.window.viewport()->Project(before.centre);
  Drag(w.window.viewport(), centre, centre + QPointF(0.0, -20.0));
  Pump(50);
  EXPECT_GT(w.face().rig.muscles[m].centre.y() - before.centre.y(), 2.0) << "dragged up the face";
  EXPECT_EQ(w.face().rig.muscles[m].semi_axes, before.semi_axes);
  EXPECT_EQ(w.face().rig.muscles[twin].centre, twin_before.centre) << "mirror is off";
  EXPECT_GT(MaxDiff(w.window.positions(), mesh_before), 0.2);
  editor->undo_stack()->undo();
  Pump(20);
  EXPECT_EQ(w.face().rig.muscles[m].centre, before.centre);
  EXPECT_LT(MaxDiff(w.window.positions(), mesh_before), 1e-9);
}

TEST(GuiEdit, PressingAHandleInTheViewportPicksItsMuscleAndATipScalesAnEllipsoid) {
  Window w;
  MuscleEditor* editor = w.window.muscle_editor();
  FaceViewport* viewport = w.window.viewport();
  viewport->SetShowMuscles(true);
  Pump(20);
  // A muscle whose origin handle is not hidden behind another's.
  int m = -1;
  for (int i = 0; i < static_cast<int>(w.face().rig.muscles.size()) && m < 0; ++i) {
    const QPointF at = viewport->Project(MuscleHandles(w.face().rig.muscles[i])[0]);
    if (viewport->PickHandle(at) == std::make_pair(i, 0)) m = i;
  }
  ASSERT_GE(m, 0);
  const QPointF at = viewport->Project(MuscleHandles(w.face().rig.muscles[m])[0]);
  Mouse(viewport, QEvent::MouseButtonPress, at, Qt::LeftButton, Qt::LeftButton);
  Mouse(viewport, QEvent::MouseButtonRelease, at, Qt::LeftButton, Qt::NoButton);
  EXPECT_EQ(editor->selected(), m);
  EXPECT_EQ(editor->muscle_list()->currentRow(), m);
  EXPECT_EQ(viewport->selected_muscle(), m);
  EXPECT_EQ(editor->undo_stack()->count(), 0) << "a press without a drag edits nothing";

  // The u-axis tip of orbicularis_oris, dragged outward along u, lengthens that semi-axis only.
  viewport->SetShowMuscles(false);
  const int oris = w.face().rig.MuscleIndex("orbicularis_oris");
  editor->SelectMuscle(oris);
  Pump(20);
  const Muscle before = w.face().rig.muscles[oris];
  const QPointF tip = viewport->Project(MuscleHandles(before)[1]);
  ASSERT_EQ(viewport->PickHandle(tip), std::make_pair(oris, 1));
  Drag(viewport, tip, tip + QPointF(15.0, 0.0));
  const Muscle& after = w.face().rig.muscles[oris];
  EXPECT_GT(after.semi_axes.x(), before.semi_axes.x() + 2.0);
  EXPECT_EQ(after.semi_axes.y(), before.semi_axes.y());
  EXPECT_EQ(after.semi_axes.z(), before.semi_axes.z());
  EXPECT_EQ(after.centre, before.centre);
  editor->undo_stack()->undo();
  EXPECT_EQ(w.face().rig.muscles[oris].semi_axes, before.semi_axes);
}

TEST(GuiEdit, NumericEditsAreValidatedMirroredAndUndoable) {
  Window w;
  MuscleEditor* editor = w.window.muscle_editor();
  const int m = w.face().rig.MuscleIndex("frontalis_major_L");
  const int twin = editor->TwinOf(m);
  ASSERT_GE(twin, 0);
  editor->SelectMuscle(m);
  const Muscle before = w.face().rig.muscles[m];
  auto* rs = editor->findChild<QDoubleSpinBox*>("field_1");
  auto* rf = editor->findChild<QDoubleSpinBox*>("field_2");
  ASSERT_NE(rs, nullptr);
  ASSERT_NE(rf, nullptr);
  // Rs beyond Rf is refused with a message naming the muscle; nothing changes.
  rs->setValue(before.rf + 5.0);
  EXPECT_EQ(w.face().rig.muscles[m].rs, before.rs);
  EXPECT_TRUE(editor->message().contains("frontalis_major_L")) << editor->message().toStdString();
  EXPECT_EQ(rs->value(), before.rs) << "the field shows the muscle's value again";
  EXPECT_EQ(editor->undo_stack()->count(), 0);
  const Eigen::Matrix3Xd mesh_before = w.window.positions();
  rf->setValue(before.rf + 12.0);
  EXPECT_EQ(w.face().rig.muscles[m].rf, before.rf + 12.0);
  EXPECT_EQ(w.face().rig.muscles[twin].rf, before.rf + 12.0) << "mirrored to the twin";
  EXPECT_GT(MaxDiff(w.window.positions(), mesh_before), 0.05) << "a wider zone moves more skin";
  editor->undo_stack()->undo();
  EXPECT_EQ(w.face().rig.muscles[m].rf, before.rf);
  EXPECT_EQ(w.face().rig.muscles[twin].rf, before.rf);
  EXPECT_EQ(rf->value(), before.rf);
  EXPECT_LT(MaxDiff(w.window.positions(), mesh_before), 1e-9);
}

TEST(GuiEdit, SavingAndReopeningTheMuscleFileRoundTrips) {
  Window w;
  MuscleEditor* editor = w.window.muscle_editor();
  const int m = w.face().rig.MuscleIndex("labii_nasi_L");
  editor->SelectMuscle(m);
  Muscle edited = w.face().rig.muscles[m];
  edited.insertion += Eigen::Vector3d(1.25, -2.5, 0.75);
  edited.zone_rad = 0.41;
  ASSERT_TRUE(editor->ApplyEdit(m, edited));
  const std::string saved_text = FormatMuscleRig(w.face().rig);
  const auto path = TestTempDir() / "gui_edit_muscles.json";
  ASSERT_TRUE(editor->SaveMuscles(QString::fromStdString(path.string())));
  EXPECT_TRUE(editor->undo_stack()->isClean());
  // Edit further, then reopen the saved file: the rig is exactly what was saved.
  Muscle later = edited;
  later.rf *= 1.3;
  ASSERT_TRUE(editor->ApplyEdit(m, later));
  ASSERT_NE(FormatMuscleRig(w.face().rig), saved_text);
  ASSERT_TRUE(editor->LoadMuscles(QString::fromStdString(path.string())));
  EXPECT_EQ(FormatMuscleRig(w.face().rig), saved_text);
  EXPECT_EQ(w.face().rig.muscles[m].insertion, edited.insertion);
  EXPECT_EQ(editor->undo_stack()->count(), 0);
  EXPECT_EQ(editor->selected(), m);
  // The deformed face follows the reloaded rig: same as a fresh deformer on it.
  FaceDeformer fresh(&w.face());
  Eigen::Matrix3Xd expected;
  fresh.Deform(w.window.dof_panel()->dofs(), &expected);
  EXPECT_LT(MaxDiff(w.window.positions(), expected), 1e-9);

  // A malformed file is refused with its name in the message; the rig stays.
  const auto bad = TestTempDir() / "gui_edit_bad_muscles.json";
  std::ofstream(bad) << R"({"format": "facecap.muscles", "version": 1, "muscles": [{"name": 3}]})";
  EXPECT_FALSE(editor->LoadMuscles(QString::fromStdString(bad.string())));
  EXPECT_TRUE(editor->message().contains("gui_edit_bad_muscles.json")) << editor->message().toStdString();
  EXPECT_EQ(FormatMuscleRig(w.face().rig), saved_text);
}

// The panel's synthetic frame: the same performer and options give the same bytes, so the test
// knows where each sticker is.
SynthFrame PanelFrame(const LoadedFace& face) {
  SynthOptions o;
  o.noise_sigma = 1.5;
  SyntheticPerformer performer(&face.face, PerformanceByName(face, "neutral"), o);
  SynthFrame f;
  performer.Render(0, &f);
  return f;
}

TEST(GuiEdit, BrushingMarkerAndBackgroundPixelsTrainsThePredicate) {
  Window w;
  TrackingPanel* panel = w.window.tracking_panel();
  const SynthFrame truth = PanelFrame(*w.window.face());
  ASSERT_EQ(panel->frame().left.image.data, truth.stereo.left.image.data);
  // Brush every other sticker, over the whole face (5×5 around the centre, as the brush's radius
  // 2), and skin and wall as background.
  const int n = static_cast<int>(truth.truth.markers.size());
  QVector<QPoint> sticker, background;
  for (int i = 0; i < n; i += 2) {
    const Eigen::Vector2d uv = truth.truth.markers[i].views[0].uv;
    for (int dy = -2; dy <= 2; ++dy) {
      for (int dx = -2; dx <= 2; ++dx)
        sticker.push_back(QPoint(static_cast<int>(std::floor(uv.x())) + dx, static_cast<int>(std::floor(uv.y())) + dy));
    }
  }
  const Eigen::Vector2d cheek = truth.truth.markers[0].views[0].uv;
  for (int dy = -3; dy <= 3; ++dy) {
    for (int dx = 12; dx <= 18; ++dx)
      background.push_back(
          QPoint(static_cast<int>(std::floor(cheek.x())) + dx, static_cast<int>(std::floor(cheek.y())) + dy));
  }
  for (int y = 10; y < 40; ++y) {
    for (int x = 10; x < 40; ++x) background.push_back(QPoint(x, y));
  }
  panel->AddBrushSamples(0, background, false);  // background first: no predicate yet from it
  panel->AddBrushSamples(0, sticker, true);
  const Image& image = truth.stereo.left.image;
  auto accepted = [&](int x, int y) {
    const std::uint8_t* row = image.row(y);
    const int pair = (x & ~1) * 2;
    return panel->predicate().Test(row[2 * x], row[pair + 1], row[pair + 3]);
  };
  for (const QPoint& p : background) EXPECT_FALSE(accepted(p.x(), p.y())) << p.x() << "," << p.y();
  // It generalises to the stickers it was not shown.
  for (int i = 1; i < n; i += 2) {
    const Eigen::Vector2d uv = truth.truth.markers[i].views[0].uv;
    EXPECT_TRUE(accepted(static_cast<int>(std::floor(uv.x())), static_cast<int>(std::floor(uv.y()))))
        << truth.truth.markers[i].name << " is not accepted";
  }
  // Brushing every sticker in both views as the brush does (radius 2), and the skin around them
  // as background, lets the tracker find and label them all.
  for (int view = 0; view < 2; ++view) {
    QVector<QPoint> skin;
    Eigen::AlignedBox2d box;
    for (const MarkerTruth& mk : truth.truth.markers) box.extend(mk.views[view].uv);
    for (int y = static_cast<int>(box.min().y()); y <= box.max().y(); y += 2) {
      for (int x = static_cast<int>(box.min().x()); x <= box.max().x(); x += 2) {
        bool near = false;
        for (const MarkerTruth& mk : truth.truth.markers)
          near |= (mk.views[view].uv - Eigen::Vector2d(x, y)).norm() < 7.0;
        if (!near) skin.push_back(QPoint(x, y));
      }
    }
    panel->AddBrushSamples(view, skin, false);
    sticker.clear();
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector2d uv = truth.truth.markers[i].views[view].uv;
      for (int dy = -2; dy <= 2; ++dy) {
        for (int dx = -2; dx <= 2; ++dx) {
          if (dx * dx + dy * dy <= 4)
            sticker.push_back(
                QPoint(static_cast<int>(std::floor(uv.x())) + dx, static_cast<int>(std::floor(uv.y())) + dy));
        }
      }
    }
    panel->AddBrushSamples(view, sticker, true);
  }
  // And the template is found with it: every marker labelled in both views.
  EXPECT_EQ(panel->FindMarkers(), n) << panel->message().toStdString();
  // Brushing through the view widget reaches the same slot.
  QSignalSpy spy(panel->brush_view(), &BrushView::brushed);
  const QPointF at = panel->brush_view()->ToWidget(QPointF(cheek.x(), cheek.y()));
  Mouse(panel->brush_view(), QEvent::MouseButtonPress, at, Qt::LeftButton, Qt::LeftButton);
  Mouse(panel->brush_view(), QEvent::MouseButtonRelease, at, Qt::LeftButton, Qt::NoButton);
  ASSERT_EQ(spy.count(), 1);
  const auto pixels = spy.at(0).at(1).value<QVector<QPoint>>();
  EXPECT_FALSE(pixels.isEmpty());
  EXPECT_TRUE(spy.at(0).at(2).toBool());
  for (const QPoint& p : pixels)
    EXPECT_LE((p - QPoint(static_cast<int>(std::floor(cheek.x())), static_cast<int>(std::floor(cheek.y()))))
                  .manhattanLength(),
              8);
}

TEST(GuiEdit, NeutralCaptureThenTemplateAndRbfFilesRoundTrip) {
  Window w;
  TrackingPanel* panel = w.window.tracking_panel();
  QSignalSpy done(panel, &TrackingPanel::NeutralFinished);
  panel->StartNeutralCapture(0.3);
  EXPECT_TRUE(panel->capturing());
  ASSERT_TRUE(done.wait(120000)) << panel->neutral_status().toStdString();
  ASSERT_TRUE(done.at(0).at(0).toBool()) << panel->neutral_status().toStdString();
  std::fprintf(stderr, "%s\n", panel->neutral_status().toStdString().c_str());
  const MarkerTemplate captured = panel->marker_template();
  ASSERT_TRUE(captured.neutral.valid);
  // The pipeline's stillness check accepted it: no marker drifted more than its limit.
  EXPECT_LT(captured.neutral.spread_mm.maxCoeff(), PipelineOptions().neutral_max_spread_mm);
  const RbfFile rbf = panel->rbf();
  ASSERT_EQ(rbf.map.centre_count(), captured.size());
  // The map takes each neutral marker to its vertex.
  for (int j = 0; j < captured.size(); ++j) {
    const Eigen::Vector3d goal = rbf.map.Evaluate(Eigen::Vector3d(captured.neutral.in_head.col(j)));
    EXPECT_LT((goal - w.face().neutral.col(captured.markers[j].vertex)).norm(), 1e-6);
  }

  // The viewport shows the goals, on the bound vertices at the neutral.
  const Eigen::Matrix3Xd& goals = w.window.viewport()->marker_goals();
  ASSERT_EQ(goals.cols(), captured.size());
  for (int j = 0; j < captured.size(); ++j) {
    EXPECT_LT((goals.col(j) - w.face().neutral.col(captured.markers[j].vertex)).norm(), 1e-6);
  }

  const auto tpath = TestTempDir() / "gui_edit_template.json";
  const auto rpath = TestTempDir() / "gui_edit_rbf.json";
  ASSERT_TRUE(panel->SaveTemplate(QString::fromStdString(tpath.string())));
  ASSERT_TRUE(panel->SaveRbfFile(QString::fromStdString(rpath.string())));
  panel->InitialiseTemplate();
  ASSERT_FALSE(panel->marker_template().neutral.valid);
  ASSERT_TRUE(panel->rbf().map.empty());
  ASSERT_TRUE(panel->LoadTemplate(QString::fromStdString(tpath.string())));
  const MarkerTemplate& back = panel->marker_template();
  ASSERT_EQ(back.size(), captured.size());
  for (int j = 0; j < back.size(); ++j) {
    EXPECT_EQ(back.markers[j].name, captured.markers[j].name);
    EXPECT_EQ(back.markers[j].anchor, captured.markers[j].anchor);
    EXPECT_EQ(back.markers[j].vertex, captured.markers[j].vertex);
  }
  ASSERT_TRUE(back.neutral.valid);
  EXPECT_LT((back.neutral.in_head - captured.neutral.in_head).cwiseAbs().maxCoeff(), 1e-9);
  ASSERT_TRUE(panel->LoadRbfFile(QString::fromStdString(rpath.string())));
  EXPECT_LT((panel->rbf().map.weights() - rbf.map.weights()).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((panel->rbf().map.polynomial() - rbf.map.polynomial()).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_EQ(panel->rbf().marker_names, rbf.marker_names);
  const Eigen::Vector3d x(3.0, -20.0, 15.0);
  EXPECT_LT((panel->rbf().map.Evaluate(x) - rbf.map.Evaluate(x)).norm(), 1e-9);

  // Malformed and mismatched files are refused; what was loaded stays.
  const auto bad = TestTempDir() / "gui_edit_bad_template.json";
  std::ofstream(bad) << "{ not json";
  EXPECT_FALSE(panel->LoadTemplate(QString::fromStdString(bad.string())));
  EXPECT_TRUE(panel->message().contains("gui_edit_bad_template.json")) << panel->message().toStdString();
  EXPECT_FALSE(panel->LoadRbfFile(QString::fromStdString(bad.string())));
  EXPECT_TRUE(panel->marker_template().neutral.valid);
  EXPECT_FALSE(panel->rbf().map.empty());
}

TEST(GuiEdit, MarkersAreNamedAnchoredAndBoundByClickingTheFace) {
  Window w;
  TrackingPanel* panel = w.window.tracking_panel();
  FaceViewport* viewport = w.window.viewport();
  const MarkerTemplate initial = panel->marker_template();
  ASSERT_GE(initial.size(), 5);
  // Duplicate names and fewer than three anchors are refused.
  EXPECT_FALSE(panel->RenameMarker(1, QString::fromStdString(initial.markers[0].name)));
  EXPECT_EQ(panel->marker_template().markers[1].name, initial.markers[1].name);
  // Through the table, as the user types it.
  panel->table()->item(1, 0)->setText("left_eye_corner");
  EXPECT_EQ(panel->marker_template().markers[1].name, "left_eye_corner");
  EXPECT_EQ(panel->table()->item(1, 0)->text(), "left_eye_corner");
  panel->table()->item(2, 0)->setText(QString::fromStdString(initial.markers[0].name));
  EXPECT_EQ(panel->table()->item(2, 0)->text().toStdString(), initial.markers[2].name) << "refused, reverted";
  EXPECT_EQ(w.face().rig.markers[1].name, "left_eye_corner") << "the face's marker follows";
  const std::vector<int> anchors = initial.AnchorIndices();
  ASSERT_GE(anchors.size(), 3u);
  for (size_t a = 0; a + 3 < anchors.size(); ++a) EXPECT_TRUE(panel->SetAnchor(anchors[a], false));
  EXPECT_FALSE(panel->SetAnchor(anchors[anchors.size() - 3], false)) << "three anchors at least";
  EXPECT_TRUE(panel->message().contains("anchor")) << panel->message().toStdString();

  // Bind marker 4 by clicking the forehead beside marker 0: the vertex under the cursor.
  const QPointF at = viewport->Project(w.window.positions().col(w.face().rig.markers[0].vertex)) + QPointF(14.0, 9.0);
  const int picked = viewport->PickVertex(at);
  ASSERT_GE(picked, 0);
  EXPECT_LT(QLineF(viewport->Project(w.window.positions().col(picked)), at).length(), 4.0);
  panel->table()->setCurrentCell(4, 0);
  panel->findChild<QPushButton*>("bind_button")->setChecked(true);
  Mouse(viewport, QEvent::MouseButtonPress, at, Qt::LeftButton, Qt::LeftButton);
  Mouse(viewport, QEvent::MouseButtonRelease, at, Qt::LeftButton, Qt::NoButton);
  EXPECT_EQ(panel->marker_template().markers[4].vertex, picked);
  EXPECT_EQ(w.face().rig.markers[4].vertex, picked);
  EXPECT_EQ(panel->table()->item(4, 2)->text().toInt(), picked);
  EXPECT_FALSE(panel->BindMarker(4, w.face().VertexCount())) << "outside the mesh";
  EXPECT_EQ(panel->marker_template().markers[4].vertex, picked);
}

}  // namespace
}  // namespace facecap

int main(int argc, char** argv) { return facecap::testing::RunGuiTests(argc, argv, "gui_edit_test"); }
