// Driving the face from external trajectories: the synthetic performer's true 3-D markers,
// written to C3D with gaps, imported through a marker map, must recover the DOFs at least as well
// as the camera pipeline does on the same session; the import's bad inputs are refused; export
// writes a processed session's markers with lost samples as gaps.
#include "pipeline/import.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "interchange/c3d.h"
#include "pipeline/offline.h"
#include "synth/performer.h"
#include "synth/synth_session.h"
#include "test_faces.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/json_util.h"

namespace facecap {
namespace {

constexpr int kFrames = 150;   // 5 s at 30 fps: a neutral second, then a smile and back
constexpr int kGapMarker = 6;  // left_cheek: missing for frames 60–79
constexpr int kGapAnchor = 1;  // left_outer_eye: missing for frames 90–99

std::vector<std::vector<std::string>> ReadCsv(const std::filesystem::path& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << path;
  std::vector<std::vector<std::string>> rows;
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream s(line);
    std::string field;
    while (std::getline(s, field, ',')) f.push_back(field);
    if (!line.empty() && line.back() == ',') f.emplace_back();
    rows.push_back(f);
  }
  return rows;
}

// DOFs per frame from a dofs.csv (process / import) or dofs_truth.csv, in the face's order.
std::map<long, Eigen::VectorXd> ReadDofs(const std::filesystem::path& path, const FaceModel& face) {
  const auto rows = ReadCsv(path);
  std::map<long, Eigen::VectorXd> out;
  for (size_t i = 1; i < rows.size(); ++i) {
    Eigen::VectorXd v = face.NeutralDofs();
    for (size_t c = 2; c < rows[0].size() && c < rows[i].size(); ++c) {
      const int k = face.DofIndex(rows[0][c]);
      if (k >= 0) v[k] = std::stod(rows[i][c]);
    }
    out[std::stol(rows[i][0])] = v;
  }
  return out;
}

// RMS over the muscles and the jaw of (solved − true) / range, as ProcessSummary::dof_rmse,
// over the frames of `frames`.
double DofRmse(const std::map<long, Eigen::VectorXd>& solved, const std::map<long, Eigen::VectorXd>& truth,
               const std::map<long, Eigen::VectorXd>& frames, const FaceModel& face) {
  const std::vector<Dof> dofs = face.Dofs();
  double se = 0.0;
  long n = 0;
  for (const auto& [f, unused] : frames) {
    const auto s = solved.find(f);
    const auto t = truth.find(f);
    EXPECT_TRUE(s != solved.end() && t != truth.end()) << "frame " << f;
    if (s == solved.end() || t == truth.end()) continue;
    for (int k = 0; k <= face.JawDof(); ++k) {
      se += std::pow((s->second[k] - t->second[k]) / (dofs[k].max - dofs[k].min), 2);
      ++n;
    }
  }
  return n ? std::sqrt(se / n) : 1e9;
}

// The session's true world markers as trajectories named EXT_<facecap name>, with two gaps.
MarkerTrajectories TruthTrajectories(const std::filesystem::path& session, double fps) {
  const auto rows = ReadCsv(session / "ground_truth.csv");
  const auto& h = rows.at(0);
  auto col = [&](const std::string& name) {
    const auto it = std::find(h.begin(), h.end(), name);
    EXPECT_NE(it, h.end()) << name;
    return static_cast<size_t>(it - h.begin());
  };
  const size_t c_frame = col("frame"), c_marker = col("marker"), c_name = col("name"), c_x = col("world_x");
  std::map<long, std::map<int, Eigen::Vector3d>> by_frame;
  std::map<int, std::string> names;
  for (size_t i = 1; i < rows.size(); ++i) {
    const int m = std::stoi(rows[i][c_marker]);
    names[m] = "EXT_" + rows[i][c_name];
    by_frame[std::stol(rows[i][c_frame])][m] =
        Eigen::Vector3d(std::stod(rows[i][c_x]), std::stod(rows[i][c_x + 1]), std::stod(rows[i][c_x + 2]));
  }
  MarkerTrajectories t;
  for (const auto& [m, name] : names) t.names.push_back(name);
  t.rate_hz = fps;
  const int n = t.markers();
  for (const auto& [f, markers] : by_frame) {
    Eigen::Matrix3Xd p(3, n);
    std::vector<bool> valid(static_cast<size_t>(n), true);
    for (const auto& [m, x] : markers) p.col(m) = x;
    if (f >= 60 && f < 80) valid[kGapMarker] = false;
    if (f >= 90 && f < 100) valid[kGapAnchor] = false;
    t.AddFrame(static_cast<double>(f) / fps, p, valid);
  }
  return t;
}

MarkerMap ExtMap(const FaceModel& face) {
  MarkerMap map;
  for (const MarkerSpec& m : face.rig.markers) map.facecap_to_external.emplace_back(m.name, "EXT_" + m.name);
  return map;
}

std::filesystem::path MakeSession(const std::filesystem::path& dir) {
  const LoadedFace face = LoadFace("default");
  SynthOptions o;
  o.noise_sigma = 1.0;
  o.head_motion.enabled = true;
  o.seed = 3;
  SyntheticPerformer performer(&face.face, PerformanceByName(face, "happiness"), o);
  SynthSessionOptions so;
  so.frames = kFrames;
  so.face_spec = "default";
  so.performance_name = "happiness";
  WriteSynthSession(performer, so, dir);
  return dir;
}

TEST(Import, C3dOfTheTrueMarkersRecoversDofsAtLeastAsWellAsTheCameras) {
  const auto tmp = TestTempDir();
  const auto session = MakeSession(tmp / "session");
  const LoadedFace face = LoadFace("default");

  // The camera pipeline on the session.
  const ProcessSummary camera = ProcessSession(session, tmp / "camera", ProcessOptions{});
  ASSERT_TRUE(camera.has_truth);

  // The true markers through a C3D file (16-bit storage: what many systems write).
  const MarkerTrajectories truth = TruthTrajectories(session, 30.0);
  C3dWriteOptions c3d;
  c3d.storage = C3dStorage::kInt16;
  WriteC3d(truth, tmp / "truth.c3d", c3d);
  const MarkerTrajectories read = ReadTrajectories(tmp / "truth.c3d");
  ASSERT_EQ(read.frames(), kFrames);
  const ImportSummary s = ImportTrajectories(read, "truth.c3d", ExtMap(face.face), tmp / "import", ImportOptions{});

  EXPECT_EQ(s.frames, kFrames);
  EXPECT_EQ(s.markers_used, 13);
  EXPECT_EQ(s.gaps_filled, 20 + 10);
  EXPECT_EQ(s.head_frame_lost, 0) << "three anchors remain while one is missing";
  EXPECT_EQ(s.neutral_first, 0);
  EXPECT_EQ(s.neutral_last, 29) << "the first still second";
  EXPECT_LT(s.ik_residual_mm_median, 0.5);
  EXPECT_LT(s.ik_residual_mm_p95, 1.0);
  EXPECT_GE(s.ik_residual_mm_p95, s.ik_residual_mm_median);
  ASSERT_EQ(s.marker_residuals.size(), 13u) << "every driven marker";
  for (const ImportSummary::MarkerResidual& m : s.marker_residuals) {
    EXPECT_LE(m.median_mm, m.p95_mm) << m.marker;
    EXPECT_LT(m.p95_mm, 1.5) << m.marker << ": the true markers are the face's own";
  }
  for (const char* f :
       {"markers.csv", "dofs.csv", "script.fcs", "expression.csv", "template.json", "rbf.json", "summary.json"}) {
    EXPECT_TRUE(std::filesystem::exists(tmp / "import" / f)) << f;
  }

  // DOFs against the truth, over the frames the camera pipeline solved.
  const auto true_dofs = ReadDofs(session / "dofs_truth.csv", face.face);
  const auto camera_dofs = ReadDofs(tmp / "camera" / "dofs.csv", face.face);
  const auto import_dofs = ReadDofs(tmp / "import" / "dofs.csv", face.face);
  ASSERT_FALSE(camera_dofs.empty());
  EXPECT_EQ(import_dofs.size(), static_cast<size_t>(kFrames)) << "every frame is solved";
  const double camera_rmse = DofRmse(camera_dofs, true_dofs, camera_dofs, face.face);
  const double import_rmse = DofRmse(import_dofs, true_dofs, camera_dofs, face.face);
  EXPECT_NEAR(camera_rmse, camera.dof_rmse, 1e-6) << "the same measure as ProcessSummary";
  EXPECT_LE(import_rmse, camera_rmse) << "import " << import_rmse << " vs cameras " << camera_rmse;
  RecordProperty("import_dof_rmse", std::to_string(import_rmse));
  RecordProperty("camera_dof_rmse", std::to_string(camera_rmse));
  std::cout << "dof_rmse: import " << import_rmse << ", cameras " << camera_rmse << "\n";

  // The same markers in another system's world frame (Z up, metres, elsewhere) through TRC give
  // the same DOFs: the head frame is fitted to the anchors, whatever the world.
  MarkerTrajectories moved = truth;
  const Eigen::Isometry3d other_from_camera = Eigen::Translation3d(250.0, -1800.0, 900.0) *
                                              Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitX()) *
                                              Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY());
  for (Eigen::Matrix3Xd& p : moved.positions_mm) p = (other_from_camera * p) / 1000.0;
  WriteTrajectories(moved, tmp / "moved.trc");  // numbers in metres, labelled mm…
  TrajectoryReadOptions metres;
  metres.units = "m";  // …so the import is told (as --units m does)
  ImportTrajectories(ReadTrajectories(tmp / "moved.trc", metres), "moved.trc", ExtMap(face.face), tmp / "moved",
                     ImportOptions{});
  const double moved_rmse = DofRmse(ReadDofs(tmp / "moved" / "dofs.csv", face.face), true_dofs, camera_dofs, face.face);
  EXPECT_NEAR(moved_rmse, import_rmse, 2e-3);

  // The gaps are flagged lost in markers.csv, and held (finite) meanwhile.
  const MarkerTrajectories out = LoadProcessedMarkers(tmp / "import");
  ASSERT_EQ(out.frames(), kFrames);
  EXPECT_FALSE(out.valid[70][kGapMarker]);
  EXPECT_FALSE(out.valid[95][kGapAnchor]);
  EXPECT_TRUE(out.valid[85][kGapMarker]);
  EXPECT_EQ(out.names[0], "forehead");

  // A sticker that slipped 6 mm after the neutral stands out in the per-marker residuals.
  MarkerTrajectories slipped = read;
  const int kSlipped = 9;  // an expression marker
  ASSERT_NE(kSlipped, kGapMarker);
  for (int f = 40; f < kFrames; ++f) slipped.positions_mm[f].col(kSlipped) += Eigen::Vector3d(4.0, -4.0, 2.0);
  ImportOptions plain;
  plain.calibrate = false;
  const ImportSummary ss = ImportTrajectories(slipped, "slipped", ExtMap(face.face), tmp / "slipped", plain);
  const auto worst = std::max_element(ss.marker_residuals.begin(), ss.marker_residuals.end(),
                                      [](const auto& a, const auto& b) { return a.median_mm < b.median_mm; });
  const std::string slipped_name = read.names[kSlipped].substr(std::string("EXT_").size());
  EXPECT_EQ(worst->marker, slipped_name);
  EXPECT_GT(worst->median_mm, 2.0);
  const Json js = Json::parse(ReadTextFile(tmp / "slipped" / "summary.json"));
  EXPECT_NEAR(js["marker_residual_mm"][slipped_name]["median"].get<double>(), worst->median_mm, 1e-9);
}

TEST(Import, ANeutralRangeIsUsedAndBadRangesAreRefused) {
  const auto tmp = TestTempDir();
  const auto session = MakeSession(tmp / "session");
  const LoadedFace face = LoadFace("default");
  const MarkerTrajectories t = TruthTrajectories(session, 30.0);
  ImportOptions o;
  o.neutral_first = 5;
  o.neutral_last = 24;
  const ImportSummary s = ImportTrajectories(t, "t", ExtMap(face.face), tmp / "a", o);
  EXPECT_EQ(s.neutral_first, 5);
  EXPECT_EQ(s.neutral_last, 24);
  o.neutral_first = 100;
  o.neutral_last = 200;
  EXPECT_THROW(ImportTrajectories(t, "t", ExtMap(face.face), tmp / "b", o), InputError);
  // The smile's frames are not a still neutral face.
  o.neutral_first = 30;
  o.neutral_last = 75;
  try {
    ImportTrajectories(t, "t", ExtMap(face.face), tmp / "c", o);
    FAIL() << "a moving face accepted as neutral";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("give no neutral"), std::string::npos) << e.what();
  }
}

TEST(Import, BadMarkerMapsAreRefusedWithAReason) {
  const auto tmp = TestTempDir();
  const LoadedFace face = LoadFace("default");
  MarkerTrajectories t;
  t.names = {"A", "B", "C", "D", "E"};
  t.rate_hz = 30.0;
  for (int f = 0; f < 40; ++f) {
    Eigen::Matrix3Xd p = Eigen::Matrix3Xd::Random(3, 5) * 50.0;
    t.AddFrame(f / 30.0, p, {true, true, true, true, f < 0});
  }
  auto expect = [&](const MarkerMap& map, const std::string& fragment) {
    try {
      ImportTrajectories(t, "t.c3d", map, tmp / "out", ImportOptions{});
      ADD_FAILURE() << "accepted; expected '" << fragment << "'";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  expect({{{"nose_tip", "A"}}}, "has no marker 'nose_tip'");
  expect({{{"forehead", "Z"}}}, "t.c3d has no marker 'Z'");
  expect({{{"forehead", "A"}, {"nasion", "B"}, {"chin", "C"}}}, "2 anchors mapped");
  expect({{{"forehead", "A"}, {"nasion", "B"}, {"left_outer_eye", "C"}, {"chin", "E"}}}, "has no valid sample");
  // Random points do not hold still: no neutral.
  expect({{{"forehead", "A"}, {"nasion", "B"}, {"left_outer_eye", "C"}}}, "no still neutral");

  EXPECT_THROW(MarkerMap::FromJson("{\"format\": \"facecap.marker_map\", \"version\": 1}", "m.json"), InputError);
  EXPECT_THROW(
      MarkerMap::FromJson("{\"format\": \"facecap.marker_map\", \"version\": 1, \"markers\": {\"a\": 3}}", "m.json"),
      InputError);
  EXPECT_THROW(
      MarkerMap::FromJson(
          "{\"format\": \"facecap.marker_map\", \"version\": 1, \"markers\": {\"a\": \"X\", \"b\": \"X\"}}", "m.json"),
      InputError);
  const MarkerMap m = ExtMap(face.face);
  EXPECT_EQ(MarkerMap::FromJson(m.ToJson(), "m.json").facecap_to_external.size(), m.facecap_to_external.size());
}

TEST(Import, ProcessMarkersRefusesMismatchedSizes) {
  const LoadedFace face = LoadFace("default");
  Pipeline p(&face, StereoRig::PaperDefault(), ColourPredicate::DefaultBlue(), TemplateForFace(face.face));
  EXPECT_THROW(p.ProcessMarkers(Eigen::Matrix3Xd::Zero(3, 4), std::vector<bool>(4, true), 0.0), InputError);
  EXPECT_THROW(p.ProcessMarkers(Eigen::Matrix3Xd::Zero(3, 13), std::vector<bool>(12, true), 0.0), InputError);
  const FrameRecord r = p.ProcessMarkers(Eigen::Matrix3Xd::Zero(3, 13), std::vector<bool>(13, false), 0.0);
  EXPECT_FALSE(r.neutral_ready);
  EXPECT_EQ(r.outcome, FrameOutcome::kNeutralCapture);
  EXPECT_NE(r.status.find("3 anchors"), std::string::npos) << "the message names what is missing: " << r.status;
}

TEST(Export, ProcessedMarkersBecomeC3dWithLostSamplesAsGaps) {
  const auto tmp = TestTempDir();
  std::ofstream(tmp / "markers.csv") << "frame,time_s,a_x,a_y,a_z,a_lost,b_x,b_y,b_z,b_lost\n"
                                        "0,0,1,2,3,0,4,5,6,1\n"
                                        "1,0.0333333,1.5,2,3,0,4,5,6,0\n";
  const MarkerTrajectories t = LoadProcessedMarkers(tmp);
  EXPECT_DOUBLE_EQ(t.rate_hz, 30.0);
  WriteC3d(t, tmp / "out.c3d");
  const MarkerTrajectories back = ReadTrajectories(tmp / "out.c3d");
  ASSERT_EQ(back.frames(), 2);
  EXPECT_FALSE(back.valid[0][1]);
  EXPECT_TRUE(back.valid[1][1]);
  EXPECT_NEAR(back.positions_mm[1](0, 0), 1.5, 1e-6);
  EXPECT_THROW(LoadProcessedMarkers(tmp / "nothing"), InputError);
  std::filesystem::create_directories(tmp / "empty");
  try {
    LoadProcessedMarkers(tmp / "empty");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("process the session first"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace facecap
