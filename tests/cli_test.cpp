// End-to-end tests of facecap-cli (app/cli_*.cpp): runs the built binary (FACECAP_CLI) and
// checks its output files, JSON, exit codes and messages.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <Eigen/Core>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "capture/testing/test_tmp.h"
#include "loopback_udp.h"
#include "muscle/face_io.h"
#include "muscle/script.h"
#include "osc_message.h"
#include "test_faces.h"
#include "tracking/stereo_rig.h"
#include "util/csv.h"
#include "util/json_util.h"

namespace facecap {
namespace {

namespace fs = std::filesystem;

constexpr int kGeoFaceVertices = 478;
constexpr int kGeoFaceTriangles = 876;
constexpr double kMovedTol = 1e-4;  // a vertex counts as moved beyond this (model units)

std::string Slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string Quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

struct RunResult {
  int exit_code = -1;
  std::string out, err;
};

// Runs facecap-cli with `args` (already quoted where needed); GeoFace is found as the tests find
// it, through FACECAP_GEOFACE_DIR.
RunResult RunCli(const std::string& args) {
  fs::path dir = fs::temp_directory_path();
  if (const char* env = std::getenv("FACECAP_TEST_TMPDIR"); env && *env) dir = env;
  // One folder per test (CTest runs tests in parallel processes).
  const auto* info = testing::UnitTest::GetInstance()->current_test_info();
  dir /= std::string("cli_test_run_") + info->test_suite_name() + "_" + info->name();
  fs::create_directories(dir);
  facecap::test_tmp::Register(dir);
  const std::string command = "FACECAP_GEOFACE_DIR=" + Quote(GeoFaceTestDir().string()) + " " + Quote(FACECAP_CLI) +
                              " " + args + " >" + Quote((dir / "stdout").string()) + " 2>" +
                              Quote((dir / "stderr").string());
  const int status = std::system(command.c_str());
  RunResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = Slurp(dir / "stdout");
  r.err = Slurp(dir / "stderr");
  return r;
}

// The `v` lines of an OBJ file.
Eigen::Matrix3Xd ReadObjVertices(const fs::path& path) {
  std::ifstream in(path);
  std::vector<Eigen::Vector3d> v;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("v ", 0) != 0) continue;
    std::istringstream ls(line.substr(2));
    Eigen::Vector3d p;
    ls >> p.x() >> p.y() >> p.z();
    EXPECT_TRUE(static_cast<bool>(ls)) << line;
    v.push_back(p);
  }
  Eigen::Matrix3Xd out(3, static_cast<Eigen::Index>(v.size()));
  for (size_t i = 0; i < v.size(); ++i) out.col(static_cast<Eigen::Index>(i)) = v[i];
  return out;
}

int CountMoved(const Eigen::Matrix3Xd& a, const Eigen::Matrix3Xd& b) {
  int moved = 0;
  for (Eigen::Index i = 0; i < a.cols(); ++i) moved += (a.col(i) - b.col(i)).norm() > kMovedTol;
  return moved;
}

TEST(Cli, InfoJsonDescribesGeoFace) {
  ASSERT_TRUE(HaveGeoFaceData());
  const RunResult r = RunCli("info --face geoface --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  nlohmann::json j;
  ASSERT_NO_THROW(j = nlohmann::json::parse(r.out)) << r.out;
  EXPECT_EQ(j["name"], "geoface");
  EXPECT_EQ(j["vertices"], kGeoFaceVertices);
  EXPECT_EQ(j["triangles"], kGeoFaceTriangles);
  EXPECT_EQ(j["eyes"], 2);
  // 21 muscles, jaw, gaze yaw and pitch, blink_L and blink_R (docs/formats.md "DOFs").
  ASSERT_TRUE(j["dofs"].is_array());
  EXPECT_EQ(j["dofs"].size(), 26u);
  for (const auto& d : j["dofs"]) {
    EXPECT_TRUE(d["name"].is_string()) << d;
    EXPECT_TRUE(d["type"].is_string()) << d;
    EXPECT_TRUE(d["min"].is_number()) << d;
    EXPECT_TRUE(d["max"].is_number()) << d;
    EXPECT_LE(d["min"].get<double>(), d["max"].get<double>()) << d;
  }
  EXPECT_EQ(j["dofs"][0]["name"], "L_Zygomatic_Major");
  EXPECT_EQ(j["dofs"][0]["type"], "linear");
  EXPECT_EQ(j["dofs"][20]["type"], "ellipsoid");
  EXPECT_EQ(j["dofs"][21]["name"], "jaw");
  EXPECT_EQ(j["dofs"][21]["type"], "jaw");
  EXPECT_EQ(j["dofs"][22]["name"], "gaze_yaw");
  EXPECT_EQ(j["dofs"][23]["name"], "gaze_pitch");
  ASSERT_TRUE(j["markers"].is_array());
  EXPECT_EQ(j["markers"].size(), 13u);
  EXPECT_EQ(j["markers"][0]["name"], "forehead");
  EXPECT_EQ(j["markers"][0]["role"], "anchor");
  EXPECT_GE(j["markers"][0]["vertex"].get<int>(), 0);
  EXPECT_LT(j["markers"][0]["vertex"].get<int>(), j["vertices"].get<int>());
  ASSERT_EQ(j["markers"][0]["neutral_mm"].size(), 3u);
  ASSERT_EQ(j["presets"].size(), 7u);
  EXPECT_TRUE(j["presets"][0].contains("name"));
  // Each preset gives a value for every DOF, within its range.
  for (const auto& preset : j["presets"]) {
    ASSERT_EQ(preset["dofs"].size(), j["dofs"].size()) << preset["name"];
    for (const auto& d : j["dofs"]) {
      const double v = preset["dofs"][d["name"].get<std::string>()].get<double>();
      EXPECT_GE(v, d["min"].get<double>() - 1e-9) << preset["name"] << " " << d["name"];
      EXPECT_LE(v, d["max"].get<double>() + 1e-9) << preset["name"] << " " << d["name"];
    }
  }
}

TEST(Cli, InfoTextMentionsTheCounts) {
  ASSERT_TRUE(HaveGeoFaceData());
  const RunResult r = RunCli("info --face geoface");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("478 vertices"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("26 DOFs"), std::string::npos) << r.out;
}

TEST(Cli, DeformWritesTheExpression) {
  ASSERT_TRUE(HaveGeoFaceData());
  const fs::path dir = TestTempDir();
  const fs::path neutral_obj = dir / "neutral.obj", surprise_obj = dir / "surprise.obj";
  RunResult r = RunCli("deform --face geoface --out " + Quote(neutral_obj.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunCli("deform --face geoface --expression surprise --out " + Quote(surprise_obj.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Eigen::Matrix3Xd neutral = ReadObjVertices(neutral_obj);
  const Eigen::Matrix3Xd surprise = ReadObjVertices(surprise_obj);
  ASSERT_EQ(neutral.cols(), kGeoFaceVertices);
  ASSERT_EQ(surprise.cols(), kGeoFaceVertices);
  // The neutral OBJ is the loaded face; surprise raises the brows and opens the jaw.
  const LoadedFace geo = LoadFace("geoface:" + GeoFaceTestDir().string());
  EXPECT_LE((neutral - geo.face.neutral).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_GT(CountMoved(surprise, neutral), 20);
  // The OBJ has faces and normals too.
  const std::string text = Slurp(surprise_obj);
  EXPECT_NE(text.find("\nvn "), std::string::npos);
  EXPECT_NE(text.find("\nf "), std::string::npos);
}

TEST(Cli, DeformSetMovesTheNamedDof) {
  ASSERT_TRUE(HaveGeoFaceData());
  const fs::path dir = TestTempDir();
  const fs::path obj = dir / "jaw.obj";
  const RunResult r =
      RunCli("deform --face geoface --set jaw=15deg --set Orbicularis_Oris=0.3 --out " + Quote(obj.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const LoadedFace geo = LoadFace("geoface:" + GeoFaceTestDir().string());
  EXPECT_GT(CountMoved(ReadObjVertices(obj), geo.face.neutral), 20);
}

TEST(Cli, DeformRejectsBadSettingsOnStderr) {
  ASSERT_TRUE(HaveGeoFaceData());
  const fs::path obj = TestTempDir() / "bad.obj";
  struct Case {
    std::string args, expected;
  };
  for (const Case& c : std::vector<Case>{{"--set BAD=1", "no DOF 'BAD'"},
                                         {"--set jaw=abc", "not a number"},
                                         {"--set jaw=3", "outside the bounds"},
                                         {"--set jaw", "NAME=VALUE"},
                                         {"--expression grumpy", "no such preset"},
                                         {"--time 1.0", "--time needs --script"},
                                         {"--script " + Quote((TestTempDir() / "none.fcs").string()), "none.fcs"}}) {
    SCOPED_TRACE(c.args);
    const RunResult r = RunCli("deform --face geoface " + c.args + " --out " + Quote(obj.string()));
    EXPECT_NE(r.exit_code, 0);
    EXPECT_NE(r.err.find(c.expected), std::string::npos) << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
    EXPECT_FALSE(fs::exists(obj));
  }
}

TEST(Cli, BadFaceAndMissingArgumentsFail) {
  RunResult r = RunCli("info --face /no/such/face");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("/no/such/face"), std::string::npos) << r.err;
  r = RunCli("deform --face geoface");  // --out is required
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("--out"), std::string::npos) << r.err;
  r = RunCli("");  // a verb is required
  EXPECT_NE(r.exit_code, 0);
  r = RunCli("frobnicate");
  EXPECT_NE(r.exit_code, 0);
  // Out-of-range settings are refused by name before any work is done.
  r = RunCli("synth --elevation 60 --out " + Quote((TestTempDir() / "s").string()));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("elevation"), std::string::npos) << r.err;
  r = RunCli("process /nonexistent --out x --filter kalman");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("--filter"), std::string::npos) << r.err;
  r = RunCli("soak --minutes 1 --fps 0");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("fps"), std::string::npos) << r.err;
}

// The verbs listed under "Subcommands:" in a CLI11 help text.
std::vector<std::string> ListedVerbs(const std::string& help) {
  std::vector<std::string> verbs;
  std::istringstream in(help);
  bool in_list = false;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("Subcommands:", 0) == 0 || line.rfind("SUBCOMMANDS:", 0) == 0) {
      in_list = true;
    } else if (in_list && line.empty()) {
      in_list = false;
    } else if (in_list) {
      std::istringstream ls(line);
      std::string verb;
      if (ls >> verb) verbs.push_back(verb);
    }
  }
  return verbs;
}

TEST(Cli, HelpWorksForEveryVerb) {
  RunResult r = RunCli("--help");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  const std::vector<std::string> verbs = ListedVerbs(r.out);
  for (const char* verb : {"info", "deform", "demo"}) {
    EXPECT_NE(std::find(verbs.begin(), verbs.end(), verb), verbs.end()) << "top-level help lacks " << verb << ":\n"
                                                                        << r.out;
  }
  for (const std::string& verb : verbs) {
    SCOPED_TRACE(verb);
    r = RunCli(verb + " --help");
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.out.find("Usage:"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("--help"), std::string::npos) << r.out;
    EXPECT_TRUE(r.err.empty()) << r.err;
  }
  for (const char* verb : {"info", "deform", "demo"}) {
    EXPECT_NE(RunCli(std::string(verb) + " --help").out.find("--face"), std::string::npos) << verb;
  }
  r = RunCli("--version");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find(FACECAP_VERSION), std::string::npos) << r.out;
}

TEST(Cli, DemoSynthesisesTracksAndSolvesAPerformance) {
  ASSERT_TRUE(HaveGeoFaceData());
  const fs::path dir = TestTempDir() / "demo";
  const RunResult r = RunCli("demo --out " + Quote(dir.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const LoadedFace face = LoadFace("default");
  const Script script = LoadScript(dir / "results" / "script.fcs");
  EXPECT_EQ(script.face, "default");
  EXPECT_EQ(script.dof_names, face.face.DofNames());
  EXPECT_GT(script.Duration(), 10.0) << "six expressions of 3 s each";
  const Json summary = ParseJson(Slurp(dir / "results" / "summary.json"), "summary.json");
  EXPECT_EQ(summary["frames"].get<int>(), 571);
  EXPECT_GT(summary["tracked_fraction"].get<double>(), 0.9);
  EXPECT_LT(summary["mesh_rmse_mm"].get<double>(), 2.0);
  EXPECT_GT(summary["expression_accuracy"].get<double>(), 0.5);
  EXPECT_TRUE(fs::exists(dir / "results" / "expression.csv"));
  EXPECT_NE(r.out.find("3/3 wrote 6 apex pictures"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("expression_distance.png"), std::string::npos) << r.out;
  const cv::Mat plot = cv::imread((dir / "expression_distance.png").string());
  ASSERT_FALSE(plot.empty());
  EXPECT_GT(cv::countNonZero(plot.reshape(1) < 200), 5000) << "the plot has curves and text";

  // Each apex picture is three panels of one size (camera | solved | true) under a title: the
  // solved face must look like the true face (0.1–0.7 grey levels apart on average here), and
  // the true faces of two apexes (another expression, another head pose) unlike each other.
  std::map<std::string, std::array<cv::Mat, 3>> panels;
  for (const char* name : {"happiness", "sadness", "surprise", "fear", "disgust", "anger"}) {
    SCOPED_TRACE(name);
    const cv::Mat apex = cv::imread((dir / (std::string("apex_") + name + ".png")).string());
    ASSERT_FALSE(apex.empty());
    EXPECT_NE(r.out.find(std::string("apex_") + name + ".png"), std::string::npos) << r.out;
    const int gap = 6, width = (apex.cols - 2 * gap) / 3, top = apex.rows / 5;
    ASSERT_GT(width, 100);
    for (int k = 0; k < 3; ++k) {
      cv::Mat grey;
      cv::cvtColor(apex(cv::Rect(k * (width + gap), top, width, apex.rows - top)), grey, cv::COLOR_BGR2GRAY);
      cv::resize(grey, grey, cv::Size(240, 320), 0, 0, cv::INTER_AREA);  // each apex's crop has its own size
      grey.convertTo(panels[name][static_cast<size_t>(k)], CV_32F);
    }
  }
  auto mean_abs = [](const cv::Mat& a, const cv::Mat& b) { return cv::mean(cv::abs(a - b))[0]; };
  const std::array<cv::Mat, 3>& happy = panels["happiness"];
  const std::array<cv::Mat, 3>& surprise = panels["surprise"];
  for (const auto& [name, p] : panels) EXPECT_LT(mean_abs(p[1], p[2]), 1.2) << name;
  EXPECT_GT(mean_abs(happy[2], surprise[2]), 5.0);
  EXPECT_GT(mean_abs(happy[0], happy[2]), 0.5) << "the camera image has stickers and noise";
}

TEST(Cli, RbfFitAndEvalRoundTripThroughCsv) {
  const fs::path dir = TestTempDir();
  std::ofstream(dir / "c.csv") << "x,y,z\n0,0,0\n10,0,0\n0,10,0\n0,0,10\n10,10,10\n5,2,7\n";
  std::ofstream(dir / "v.csv") << "1,2,3\n21,2,3\n1,22,3\n1,2,23\n21,22,23\n11,6,17\n";  // 2x + (1,2,3)
  RunResult r = RunCli("rbf fit --centers " + Quote((dir / "c.csv").string()) + " --values " +
                       Quote((dir / "v.csv").string()) + " --out " + Quote((dir / "coef.json").string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("condition"), std::string::npos) << r.out;
  std::ofstream(dir / "p.csv") << "2.5,3,4\n";
  r = RunCli("rbf eval --coeffs " + Quote((dir / "coef.json").string()) + " --points " +
             Quote((dir / "p.csv").string()) + " --out " + Quote((dir / "o.csv").string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream in(dir / "o.csv");
  std::string header, row;
  std::getline(in, header);
  std::getline(in, row);
  double x, y, z;
  char c1, c2;
  std::istringstream(row) >> x >> c1 >> y >> c2 >> z;
  EXPECT_NEAR(x, 6.0, 1e-9);
  EXPECT_NEAR(y, 8.0, 1e-9);
  EXPECT_NEAR(z, 11.0, 1e-9);
  // Coplanar centres are refused with the reason.
  std::ofstream(dir / "flat.csv") << "0,0,0\n1,0,0\n0,1,0\n1,1,0\n";
  r = RunCli("rbf fit --centers " + Quote((dir / "flat.csv").string()) + " --values " +
             Quote((dir / "flat.csv").string()) + " --out " + Quote((dir / "x.json").string()));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("coplanar"), std::string::npos) << r.err;
}

TEST(Cli, PersonaliseWritesAFaceThatLoads) {
  const fs::path dir = TestTempDir();
  const LoadedFace face = LoadFace("default");
  std::ofstream csv(dir / "landmarks.csv");
  csv.precision(12);
  csv << "name,x,y,z\n";
  for (const auto& [name, v] : face.face.landmarks) {
    const Eigen::Vector3d p = face.face.neutral.col(v) * 1.1;
    csv << name << "," << p.x() << "," << p.y() << "," << p.z() << "\n";
  }
  csv.close();
  const RunResult r = RunCli("personalise --face default --landmarks " + Quote((dir / "landmarks.csv").string()) +
                             " --out " + Quote((dir / "me").string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const LoadedFace mine = LoadFace((dir / "me").string());
  EXPECT_EQ(mine.face.VertexCount(), face.face.VertexCount());
  EXPECT_NEAR((mine.face.neutral - 1.1 * face.face.neutral).cwiseAbs().maxCoeff(), 0.0, 1e-4);  // mm
  EXPECT_EQ(mine.presets.names, face.presets.names);
}

TEST(Cli, ExportThenImportTrajectories) {
  const fs::path dir = TestTempDir();
  const std::string session = Quote((dir / "s").string()), out = Quote((dir / "r").string());
  RunResult r = RunCli("synth --face default --performance happiness --frames 60 --out " + session);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunCli("export " + session + " --c3d " + Quote((dir / "x.c3d").string()));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("process the session first"), std::string::npos) << r.err;
  r = RunCli("process " + session + " --out " + out + " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* ext : {"c3d", "trc", "csv"}) {
    r = RunCli("export " + out + " --" + ext + " " + Quote((dir / (std::string("m.") + ext)).string()));
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_TRUE(fs::exists(dir / (std::string("m.") + ext))) << ext;
  }
  r = RunCli("export " + out + " --c3d a.c3d --trc a.trc");
  EXPECT_NE(r.exit_code, 0) << "exactly one output";
  // The solved performance as glTF: a GLB (magic "glTF", version 2) with the face's morph targets.
  r = RunCli("export " + out + " --face default --gltf " + Quote((dir / "p.glb").string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  {
    std::ifstream glb(dir / "p.glb", std::ios::binary);
    char head[8] = {};
    glb.read(head, 8);
    EXPECT_EQ(std::string(head, 4), "glTF");
    EXPECT_EQ(head[4], 2);
  }
  r = RunCli("export " + session + " --gltf " + Quote((dir / "q.glb").string()));
  EXPECT_EQ(r.exit_code, 1) << "a session that was not processed has no dofs.csv";

  Json markers = Json::object();
  for (const MarkerSpec& m : LoadFace("default").face.rig.markers) markers[m.name] = m.name;
  std::ofstream(dir / "map.json") << Json{
      {"format", "facecap.marker_map"},
      {"version", 1},
      {"markers", markers}}.dump();
  for (const char* ext : {"c3d", "trc", "csv"}) {
    SCOPED_TRACE(ext);
    r = RunCli("import " + Quote((dir / (std::string("m.") + ext)).string()) + " --markers " +
               Quote((dir / "map.json").string()) + " --face default --out " + Quote((dir / "i").string()) + " --json");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const Json s = ParseJson(r.out, "stdout");
    EXPECT_EQ(s["frames"].get<int>(), 60);
    EXPECT_EQ(s["markers_used"].get<int>(), 13);
    EXPECT_GE(s["gaps_filled"].get<int>(), 0);
    EXPECT_LT(s["ik_residual_mm_median"].get<double>(), 5.0);
    EXPECT_GE(s["ik_residual_mm_p95"].get<double>(), s["ik_residual_mm_median"].get<double>());
    EXPECT_TRUE(fs::exists(dir / "i" / "script.fcs"));
  }
  r = RunCli("import " + Quote((dir / "m.c3d").string()) + " --markers " + Quote((dir / "map.json").string()) +
             " --neutral-frames 5 --out " + Quote((dir / "j").string()));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("FIRST-LAST"), std::string::npos) << r.err;
  r = RunCli("import " + Quote((dir / "map.json").string()) + " --markers " + Quote((dir / "map.json").string()) +
             " --out " + Quote((dir / "j").string()));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("unknown trajectory format"), std::string::npos) << r.err;
}

// A synthetic session's truth files damaged: process names the file and line rather than
// failing inside a number conversion.
TEST(Cli, ProcessNamesADamagedTruthFile) {
  const fs::path dir = TestTempDir();
  RunResult r = RunCli("synth --performance happiness --frames 40 --out " + Quote((dir / "s").string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::string text = Slurp(dir / "s" / "ground_truth.csv");
  const size_t line3 = text.find('\n', text.find('\n') + 1) + 1;  // the second data row
  const size_t comma = text.find(',', text.find(',', text.find(',', text.find(',', line3) + 1) + 1) + 1);
  text.replace(comma + 1, 3, "x.y");  // world_x of that row
  std::ofstream(dir / "s" / "ground_truth.csv") << text;
  r = RunCli("process " + Quote((dir / "s").string()) + " --out " + Quote((dir / "r").string()) + " --quiet");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("ground_truth.csv:3: column 'world_x'"), std::string::npos) << r.err;
  std::ofstream(dir / "s" / "ground_truth.csv") << "frame,time_s,marker\n0,0,0\n";
  r = RunCli("process " + Quote((dir / "s").string()) + " --out " + Quote((dir / "r").string()) + " --quiet");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("no 'world_x' column"), std::string::npos) << r.err;
}

// A session rendered with GeoFace is solved with GeoFace unless --face says otherwise: its truth
// (the DOFs, the presets its apexes hold) is GeoFace's, and solved with the default head it
// scored no apex at all.
TEST(Cli, ProcessSolvesASyntheticSessionWithTheFaceItWasRenderedWith) {
  const fs::path dir = TestTempDir();
  RunResult r = RunCli("synth --face geoface --performance happiness --frames 90 --out " + Quote((dir / "s").string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunCli("process " + Quote((dir / "s").string()) + " --out " + Quote((dir / "r").string()) + " --quiet --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("solving with the face the session was rendered with, 'geoface'"), std::string::npos) << r.err;
  const std::string header = Slurp(dir / "r" / "dofs.csv").substr(0, 200);
  EXPECT_NE(header.find("L_Zygomatic_Major"), std::string::npos) << header;
  nlohmann::json j;
  ASSERT_NO_THROW(j = nlohmann::json::parse(r.out)) << r.out;
  EXPECT_GT(j["apex_frames"].get<int>(), 0);
  EXPECT_EQ(j["expression_accuracy"].get<double>(), 1.0);
  // Asked for another face, process does as told and says what the scores then compare.
  r = RunCli("process " + Quote((dir / "s").string()) + " --face default --out " + Quote((dir / "d").string()) +
             " --quiet --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("compare two faces"), std::string::npos) << r.err;
  EXPECT_NE(Slurp(dir / "d" / "dofs.csv").find("zygomatic_major_L"), std::string::npos);
}

// The rig from the stickers of a take with head motion, with a typed focal length and the
// measured distance between the eye corners, against the rig that rendered it.
// Through Motion-JPEG (4:2:0 chroma) the calibration reads each sticker as a pixel pair's
// chroma, noisier than luma but without the bias dark lines beside the lip and chin stickers
// give luma, which the weakly seen turn would take up (docs/method.md "Calibration from the
// stickers"; by luma the pose of this take comes out 0.65° off).
TEST(Cli, CalibrateMarkersHoldsThroughMotionJpeg) {
  const fs::path dir = TestTempDir();
  const std::string session = Quote((dir / "s").string());
  RunResult r = RunCli("synth --performance all --frames 450 --noise 2 --jpeg-quality 90 --out " + session);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const fs::path out = dir / "rig.yml";
  r = RunCli("calibrate-markers " + session + " --intrinsics " + Quote((dir / "s" / "calib.yml").string()) +
             " --baseline-mm 150 --out " + Quote(out.string()) + " --compare " +
             Quote((dir / "s" / "calib.yml").string()) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Json s = ParseJson(r.out, "stdout");
  std::cout << "Motion-JPEG 90: rotation " << s["compared_with"]["rotation_deg"].get<double>() << " deg, epipolar RMS "
            << s["epipolar_rms_px"].get<double>() << " px\n";
  EXPECT_LT(s["epipolar_rms_px"].get<double>(), 0.3);
  EXPECT_LT(s["compared_with"]["rotation_deg"].get<double>(), 0.2);
  EXPECT_LT(s["compared_with"]["baseline_direction_deg"].get<double>(), 0.3);
}

TEST(Cli, CalibrateMarkersRecoversTheRigOfASyntheticTake) {
  const fs::path dir = TestTempDir();
  const std::string session = Quote((dir / "s").string());
  RunResult r = RunCli("synth --performance all --frames 450 --noise 2 --out " + session);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // The distance a performer would measure with a ruler: the true one in the first frame.
  const CsvTable truth = ReadCsvTable(dir / "s" / "ground_truth.csv");
  const int name = truth.RequireColumn("name"), frame = truth.RequireColumn("frame");
  std::map<std::string, Eigen::Vector3d> eye;
  for (size_t i = 0; i < truth.rows.size() && truth.Number(i, frame) == 0; ++i) {
    const std::string& n = truth.rows[i][static_cast<size_t>(name)];
    eye[n] = Eigen::Vector3d(truth.Number(i, truth.RequireColumn("world_x")),
                             truth.Number(i, truth.RequireColumn("world_y")),
                             truth.Number(i, truth.RequireColumn("world_z")));
  }
  ASSERT_TRUE(eye.count("left_outer_eye") && eye.count("right_outer_eye"));
  const double distance = (eye["left_outer_eye"] - eye["right_outer_eye"]).norm();
  const fs::path out = dir / "rig.yml";
  r = RunCli("calibrate-markers " + session + " --focal-px 770 --sticker-distance left_outer_eye,right_outer_eye," +
             std::to_string(distance) + " --out " + Quote(out.string()) + " --compare " +
             Quote((dir / "s" / "calib.yml").string()) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Json s = ParseJson(r.out, "stdout");
  EXPECT_EQ(s["frames"].get<int>(), 450);
  EXPECT_GT(s["matches"].get<int>(), 0.95 * 450 * 13);
  EXPECT_LT(s["epipolar_rms_px"].get<double>(), 0.3);
  EXPECT_LT(s["compared_with"]["rotation_deg"].get<double>(), 0.3);
  EXPECT_LT(std::abs(s["compared_with"]["baseline_error_percent"].get<double>()), 2.0);
  const StereoRig rig = StereoRig::Load(out);
  const StereoRig reference = StereoRig::Load(dir / "s" / "calib.yml");
  EXPECT_NEAR(rig.baseline_mm(), reference.baseline_mm(), 0.02 * reference.baseline_mm());
  EXPECT_NEAR(rig.left.k(0, 0), 770.0, 1e-9) << "the typed focal length is kept";

  // What it needs, said.
  r = RunCli("calibrate-markers " + session + " --sticker-distance a,b,90 --out " + Quote(out.string()));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("--intrinsics FILE"), std::string::npos) << r.err;
  r = RunCli("calibrate-markers " + session + " --focal-px 770 --out " + Quote(out.string()));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("give the scale"), std::string::npos) << r.err;
  r = RunCli("calibrate-markers " + session + " --focal-px 770 --sticker-distance left_outer_eye,95 --out " +
             Quote(out.string()));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("expected NAME,NAME,MM"), std::string::npos) << r.err;
}

// The performer from the command line: a random performer's session processed (the performer
// fitted from it by default), calibrate-performer from the processed folder, process with that
// file, and the refusals.
TEST(Cli, CalibratePerformerThenProcessWithIt) {
  const fs::path dir = TestTempDir();
  const std::string session = Quote((dir / "s").string());
  RunResult r = RunCli(
      "synth --face default --performance happiness --frames 150 --noise 2 --performer random "
      "--performer-seed 2 --out " +
      session);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir / "s" / "synth_performer.json"));
  r = RunCli("process " + session + " --out " + Quote((dir / "fitted").string()) + " --quiet --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  Json s = ParseJson(r.out, "stdout");
  EXPECT_EQ(s["performer"]["from"], "fitted from the session");
  EXPECT_TRUE(fs::exists(dir / "fitted" / "performer.json"));
  EXPECT_TRUE(s.contains("solved_marker_rmse_mm"));
  const double fitted_pinned = s["pinned_fraction"].get<double>();

  // From the processed folder (its markers play themselves: no map needed).
  r = RunCli("calibrate-performer " + Quote((dir / "fitted").string()) + " --out " +
             Quote((dir / "performer.json").string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("fitted the performer of"), std::string::npos) << r.out;
  r = RunCli("process " + session + " --out " + Quote((dir / "with").string()) + " --quiet --json --performer " +
             Quote((dir / "performer.json").string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  s = ParseJson(r.out, "stdout");
  EXPECT_EQ(s["performer"]["from"], (dir / "performer.json").string());
  EXPECT_LE(s["pinned_fraction"].get<double>(), fitted_pinned + 0.05);

  r = RunCli("process " + session + " --out " + Quote((dir / "plain").string()) + " --quiet --json --no-calibrate");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(ParseJson(r.out, "stdout")["performer"]["from"], "none");
  r = RunCli("process " + session + " --out x --no-calibrate --performer " + Quote((dir / "performer.json").string()));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("give one"), std::string::npos) << r.err;
  // A performer of the default head refused for GeoFace, naming both.
  r = RunCli("process " + session + " --face geoface --out " + Quote((dir / "g").string()) + " --quiet --performer " +
             Quote((dir / "performer.json").string()));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("made for face 'default'"), std::string::npos) << r.err;
  // A trajectory file needs its marker map.
  r = RunCli("calibrate-performer " + Quote((dir / "s" / "synth_performer.json").string()) + " --out x.json");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("--markers"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace facecap

namespace facecap {
namespace {

TEST(Cli, RecordWritesASessionThatProcessReads) {
  // Two image folders from another recorder, recorded headless into a session with its
  // calibration, then processed like any session.
  const fs::path dir = TestTempDir();
  const fs::path synth = dir / "synth";
  RunResult r = RunCli("synth --performance surprise --frames 40 --png --noise 1 --out " + Quote(synth.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string images = "images:" + (synth / "left").string() + "," + (synth / "right").string();
  const fs::path session = dir / "recorded";
  r = RunCli("record " + Quote(images) + " --frames 30 --quiet --calib " + Quote((synth / "calib.yml").string()) +
             " --out " + Quote(session.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("recorded 30 frames"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(session / "calib.yml"));
  r = RunCli("process " + Quote(session.string()) + " --no-calibrate --quiet --json --out " +
             Quote((dir / "out").string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Json s = ParseJson(r.out, "stdout");
  EXPECT_EQ(s["frames"].get<int>(), 30);
  EXPECT_GE(s["tracked_fraction"].get<double>(), 0.98);

  // A camera that is not there, a calibration for other images, a folder that holds a session.
  r = RunCli("record v4l2:/dev/video97,/dev/video98 --seconds 1 --out " + Quote((dir / "none").string()));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("/dev/video97"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "none")) << "nothing is created for a camera that never delivered";
  r = RunCli("record " + Quote(images) + " --out " + Quote(session.string()));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("already holds a session"), std::string::npos) << r.err;
}

TEST(Cli, RecordUnderRemoteControlWritesATakePerRecordStart) {
  // A 5 s session replayed as cameras would deliver it; a controller speaking the Live Link Face
  // app's OSC starts a take, stops it, starts another, and the source's end closes the second.
  const fs::path dir = TestTempDir();
  const fs::path synth = dir / "synth";
  RunResult r = RunCli("synth --performance surprise --frames 150 --out " + Quote(synth.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  int port = 0;
  {
    LoopbackReceiver probe;  // a free port, let go for the recorder
    port = probe.port();
  }
  const fs::path takes = dir / "takes";
  RunResult run;
  std::thread recorder([&] {
    run = RunCli("record session:" + Quote(synth.string()) + " --remote-control 127.0.0.1:" + std::to_string(port) +
                 " --calib " + Quote((synth / "calib.yml").string()) + " --out " + Quote(takes.string()));
  });
  LoopbackReceiver controller;
  // The recorder listens once its source delivered a frame: ask until it confirms.
  OscReply reply;
  for (int attempt = 0; attempt < 100 && reply.path != "/RecordStartConfirm"; ++attempt) {
    controller.SendTo(port, EncodeOsc("/RecordStart", "si", {"Stage A"}, {1}));
    reply = DecodeOsc(controller.Receive());  // 2 s timeout
  }
  EXPECT_EQ(reply.path, "/RecordStartConfirm");
  controller.SendTo(port, EncodeOsc("/RecordStop"));
  reply = DecodeOsc(controller.Receive());
  EXPECT_EQ(reply.path, "/RecordStopConfirm");
  ASSERT_EQ(reply.strings.size(), 3u);
  EXPECT_EQ(fs::path(reply.strings[1]).filename(), "Stage A_001");
  controller.SendTo(port, EncodeOsc("/RecordStart", "si", {"Stage A"}, {2}));
  EXPECT_EQ(DecodeOsc(controller.Receive()).path, "/RecordStartConfirm");
  recorder.join();
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NE(run.out.find("2 takes recorded"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("(the source ended)"), std::string::npos) << run.out;
  for (const char* take : {"Stage A_001", "Stage A_002"}) {
    EXPECT_TRUE(fs::exists(takes / take / "session.json")) << take;
    EXPECT_TRUE(fs::exists(takes / take / "calib.yml")) << take << ": the session's calibration goes with it";
  }
  // A recorder already on the port is named.
  LoopbackReceiver busy;
  r = RunCli("record session:" + Quote(synth.string()) + " --remote-control 127.0.0.1:" + std::to_string(busy.port()) +
             " --out " + Quote((dir / "busy").string()));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("another port"), std::string::npos) << r.err;
  r = RunCli("record session:" + Quote(synth.string()) + " --remote-control stage:8000 --out " +
             Quote((dir / "x").string()));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("IPv4"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace facecap
