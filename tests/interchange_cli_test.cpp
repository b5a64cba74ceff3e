// End-to-end tests of `facecap-cli gltf` and `facecap-cli stream` (app/cli_gltf.cpp,
// app/cli_stream.cpp): runs the built binary and checks the GLB it writes, the OSC bundles it
// sends to a loopback receiver, and its messages and exit codes for bad input.
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <sys/wait.h>
#include <unistd.h>

#include <arpa/inet.h>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>

#include "gltf/gltf_export.h"
#include "interchange/marker_trajectories.h"
#include "loopback_udp.h"
#include "test_faces.h"

namespace facecap {
namespace {

namespace fs = std::filesystem;

std::string Quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string Slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

struct RunResult {
  int exit_code = -1;
  std::string out, err;
};

RunResult RunCli(const fs::path& dir, const std::string& args) {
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

fs::path WriteScript(const fs::path& dir) {
  const fs::path p = dir / "perf.fcs";
  std::ofstream(p) << "facecap-script 1\nfps 10\nface geoface\ninterpolation linear\n"
                      "dofs L_Zygomatic_Major jaw gaze_yaw\n"
                      "0 0 0 0\n1 0.5 0.2 -0.3\n2 0 0 0\n";
  return p;
}

TEST(GltfCli, ExportsAScriptAsAnAnimatedGlb) {
  const fs::path dir = TestTempDir();
  const RunResult r = RunCli(dir, "gltf --face geoface --script " + Quote(WriteScript(dir).string()) + " --out " +
                                      Quote((dir / "g.glb").string()) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  // 21 muscles, a blink per eye, look_up and look_down, and per eye what the gaze adds once shut.
  EXPECT_EQ(j["morph_targets"], 29);
  EXPECT_EQ(j["keyframes"], 3);
  EXPECT_DOUBLE_EQ(j["duration_s"].get<double>(), 2.0);
  const Glb glb = ReadGlb(dir / "g.glb");
  EXPECT_EQ(glb.json["animations"][0]["samplers"][0]["interpolation"], "LINEAR");
}

TEST(GltfCli, BadInputsGiveClearMessages) {
  const fs::path dir = TestTempDir();
  RunResult r =
      RunCli(dir, "gltf --face default --dofs /nonexistent/dofs.csv --out " + Quote((dir / "x.glb").string()));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("/nonexistent/dofs.csv"), std::string::npos) << r.err;
  std::ofstream(dir / "bad.csv") << "frame,time_s,not_a_dof\n0,0,1\n";
  r = RunCli(dir, "gltf --face default --dofs " + Quote((dir / "bad.csv").string()) + " --out " +
                      Quote((dir / "x.glb").string()));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("not_a_dof"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "x.glb"));
}

// markers and convert: what a file holds, and the three formats into each other (in mm).
TEST(MarkersCli, DescribesAFileAndConvertsBetweenTheFormats) {
  const fs::path dir = TestTempDir();
  MarkerTrajectories t;
  t.names = {"chin", "nose"};
  t.rate_hz = 50.0;
  for (int f = 0; f < 20; ++f) {
    Eigen::Matrix3Xd p(3, 2);
    p << 1.0 * f, 10.0, 2.0, -3.5, 100.0 + f, 200.0;
    t.AddFrame(0.5 + f / 50.0, p, {true, f % 4 != 0});  // the nose lost in every fourth frame
  }
  WriteTrajectories(t, dir / "a.c3d");
  RunResult r = RunCli(dir, "markers " + Quote((dir / "a.c3d").string()) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["frames"], 20);
  EXPECT_EQ(j["markers"], 2);
  EXPECT_EQ(j["names"], (std::vector<std::string>{"chin", "nose"}));
  EXPECT_DOUBLE_EQ(j["rate_hz"].get<double>(), 50.0);
  EXPECT_EQ(j["source_units"], "mm");
  EXPECT_EQ(j["valid_samples"], 35);
  EXPECT_EQ(j["valid_per_marker"]["nose"], 15);
  EXPECT_NEAR(j["first_time_s"].get<double>(), 0.5, 1e-9);
  EXPECT_NEAR(j["last_time_s"].get<double>(), 0.88, 1e-9);

  // C3D → TRC → CSV → C3D keeps names, times, gaps and positions.
  for (const auto& [in, out] :
       std::vector<std::pair<std::string, std::string>>{{"a.c3d", "b.trc"}, {"b.trc", "c.csv"}, {"c.csv", "d.c3d"}}) {
    r = RunCli(dir, "convert " + Quote((dir / in).string()) + " " + Quote((dir / out).string()));
    ASSERT_EQ(r.exit_code, 0) << in << " → " << out << ": " << r.err;
    EXPECT_NE(r.out.find("20 frames of 2 markers"), std::string::npos) << r.out;
  }
  const MarkerTrajectories back = ReadTrajectories(dir / "d.c3d");
  ASSERT_EQ(back.frames(), 20);
  EXPECT_EQ(back.names, t.names);
  for (int f = 0; f < 20; ++f) {
    EXPECT_NEAR(back.time_s[static_cast<size_t>(f)], t.time_s[static_cast<size_t>(f)], 1e-6);
    EXPECT_EQ(back.valid[static_cast<size_t>(f)], t.valid[static_cast<size_t>(f)]);
    EXPECT_NEAR(
        (back.positions_mm[static_cast<size_t>(f)].col(0) - t.positions_mm[static_cast<size_t>(f)].col(0)).norm(), 0.0,
        1e-3);
  }
  // A CSV in metres, said so.
  r = RunCli(dir, "convert " + Quote((dir / "c.csv").string()) + " " + Quote((dir / "m.trc").string()) + " --units m");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NEAR(ReadTrajectories(dir / "m.trc").positions_mm[3](0, 0), 3000.0, 1e-3);

  // A C3D cut after 7 of its 20 frames is read as far as it goes, with a note.
  const std::string bytes = [&] {
    std::ifstream in(dir / "a.c3d", std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  }();
  const int data_start = static_cast<unsigned char>(bytes[16]) | (static_cast<unsigned char>(bytes[17]) << 8);
  std::ofstream(dir / "cut.c3d", std::ios::binary)
      << bytes.substr(0, static_cast<size_t>(data_start - 1) * 512 + 7 * 2 * 16 + 5);
  r = RunCli(dir, "markers " + Quote((dir / "cut.c3d").string()) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["frames"], 7);
  EXPECT_NE(r.err.find("note: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("read those 7"), std::string::npos) << r.err;

  // Refusals that name what was wrong.
  r = RunCli(dir, "convert " + Quote((dir / "a.c3d").string()) + " " + Quote((dir / "a.c3d").string()));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("itself"), std::string::npos) << r.err;
  r = RunCli(dir, "convert " + Quote((dir / "a.c3d").string()) + " " + Quote((dir / "a.bvh").string()));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("a.bvh"), std::string::npos) << r.err;
  r = RunCli(dir, "markers " + Quote((dir / "none.trc").string()));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("none.trc"), std::string::npos) << r.err;
}

// The bundles of a CLI run, received on loopback after it ends (the socket buffers them).
TEST(StreamCli, SendsEveryFrameOfAScriptToTheReceiver) {
  const fs::path dir = TestTempDir();
  LoopbackReceiver rx;
  const std::string to = "127.0.0.1:" + std::to_string(rx.port());
  const RunResult r =
      RunCli(dir, "stream --to " + to + " --vmc --script " + Quote(WriteScript(dir).string()) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["frames"], 21);  // 0 … 2 s at 10 fps
  EXPECT_EQ(j["failed_sends"], 0);
  int bundles = 0;
  while (bundles < 21) {
    const std::vector<std::uint8_t> b = rx.Receive();
    if (b.empty()) break;
    const std::string text(b.begin(), b.end());
    EXPECT_EQ(text.rfind(std::string("#bundle\0", 8), 0), 0u);
    EXPECT_NE(text.find("/facecap/dof"), std::string::npos);
    EXPECT_NE(text.find("/VMC/Ext/Blend/Apply"), std::string::npos);
    EXPECT_NE(text.find("mouthSmileLeft"), std::string::npos);
    ++bundles;
  }
  EXPECT_EQ(bundles, 21);
}

// Unreal's Live Link Face packets from the command line: one per frame of a script, each the
// app's version 6 with 61 values under the subject given.
TEST(StreamCli, SendsLiveLinkFacePacketsToUnreal) {
  const fs::path dir = TestTempDir();
  LoopbackReceiver rx;
  RunResult r = RunCli(dir, "stream --livelink 127.0.0.1:" + std::to_string(rx.port()) + " --subject take-7 --script " +
                                Quote(WriteScript(dir).string()) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["frames"], 21);
  EXPECT_EQ(j["to"], "none");
  int packets = 0;
  for (std::vector<std::uint8_t> b = rx.Receive(); !b.empty(); b = rx.Receive()) {
    ASSERT_GE(b.size(), 270u);
    EXPECT_EQ(b[0], 6) << "the app's packet version";
    const std::string text(b.begin(), b.end());
    EXPECT_NE(text.find("take-7"), std::string::npos);
    EXPECT_EQ(b.size(), 270u + 36u + 6u) << "a 36-character UUID and the subject's 6 bytes";
    EXPECT_EQ(b[270u + 36u + 6u - 61u * 4u - 1u], 61) << "the value count before the 61 floats";
    ++packets;
  }
  EXPECT_EQ(packets, 21);
  r = RunCli(dir, "stream --script " + Quote(WriteScript(dir).string()));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("--livelink HOST[:PORT]"), std::string::npos) << r.err;
  r = RunCli(dir, "stream --livelink 127.0.0.1:0 --script " + Quote(WriteScript(dir).string()));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("Live Link destination"), std::string::npos) << r.err;
}

// Processing a recorded (synthetic) session streams every solved frame: one bundle per row of
// the dofs.csv it writes.
TEST(StreamCli, ProcessStreamsEverySolvedFrame) {
  const fs::path dir = TestTempDir();
  const std::string session = Quote((dir / "S").string());
  RunResult r = RunCli(dir, "synth --face default --performance happiness --frames 45 --out " + session);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  LoopbackReceiver rx;
  r = RunCli(dir, "process " + session + " --out " + Quote((dir / "R").string()) +
                      " --quiet --vmc --osc 127.0.0.1:" + std::to_string(rx.port()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream csv(dir / "R" / "dofs.csv");
  int rows = -1;  // the header
  for (std::string line; std::getline(csv, line);) ++rows;
  ASSERT_GT(rows, 0);
  int bundles = 0;
  for (std::vector<std::uint8_t> b = rx.Receive(); !b.empty(); b = rx.Receive()) {
    const std::string text(b.begin(), b.end());
    EXPECT_NE(text.find("/facecap/dof"), std::string::npos);
    EXPECT_NE(text.find("/facecap/head"), std::string::npos) << "each solved frame carries its head pose";
    EXPECT_NE(text.find("/VMC/Ext/Blend/Apply"), std::string::npos);
    EXPECT_NE(text.find("/VMC/Ext/Root/Pos"), std::string::npos);
    EXPECT_NE(text.find("/VMC/Ext/OK"), std::string::npos);
    ++bundles;
  }
  EXPECT_EQ(bundles, rows);
  r = RunCli(dir, "process " + session + " --out " + Quote((dir / "R2").string()) + " --vmc");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("need --osc"), std::string::npos) << r.err;
  // And to Unreal: a Live Link Face packet per solved frame.
  r = RunCli(dir, "process " + session + " --out " + Quote((dir / "R3").string()) +
                      " --quiet --livelink 127.0.0.1:" + std::to_string(rx.port()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  int packets = 0;
  for (std::vector<std::uint8_t> b = rx.Receive(); !b.empty(); b = rx.Receive()) {
    EXPECT_EQ(b[0], 6);
    ++packets;
  }
  EXPECT_EQ(packets, rows);

  // Replayed from the output folder: its head_pose.csv rides with its dofs.csv, at 10 bundles a
  // second of the take's 30.
  r = RunCli(dir, "stream --to 127.0.0.1:" + std::to_string(rx.port()) + " --rate 10 --json --dofs " +
                      Quote((dir / "R" / "dofs.csv").string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["head_pose"], (dir / "R" / "head_pose.csv").string());
  EXPECT_EQ(j["frames"].get<int>() + j["skipped"].get<int>(), rows);
  EXPECT_NEAR(j["frames"].get<int>(), rows / 3.0, 1.0);
  bundles = 0;
  for (std::vector<std::uint8_t> b = rx.Receive(); !b.empty(); b = rx.Receive()) {
    EXPECT_NE(std::string(b.begin(), b.end()).find("/facecap/head"), std::string::npos);
    ++bundles;
  }
  EXPECT_EQ(bundles, j["frames"].get<int>());
  // A head_pose.csv of another take is refused, naming both files.
  std::ofstream(dir / "R" / "head_pose.csv") << "frame,time_s,r00,r01,r02,r10,r11,r12,r20,r21,r22,tx,ty,tz\n"
                                                "0,0,1,0,0,0,1,0,0,0,1,0,0,1000\n";
  r = RunCli(dir, "stream --to 127.0.0.1:9 --dofs " + Quote((dir / "R" / "dofs.csv").string()));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("head_pose.csv: 1 poses"), std::string::npos) << r.err;
}

TEST(StreamCli, BadDestinationAndMappingGiveClearMessages) {
  const fs::path dir = TestTempDir();
  const std::string script = Quote(WriteScript(dir).string());
  RunResult r = RunCli(dir, "stream --to 127.0.0.1:99999 --script " + script);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("1..65535"), std::string::npos) << r.err;
  std::ofstream(dir / "map.json")
      << R"({"format": "facecap.blendmap", "version": 1, "entries": {"jaw": [{"weight": 1}]}})";
  r = RunCli(dir,
             "stream --to 127.0.0.1:9 --vmc --mapping " + Quote((dir / "map.json").string()) + " --script " + script);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("map.json: entries.jaw[0]"), std::string::npos) << r.err;
  r = RunCli(dir, "stream --to 127.0.0.1:9");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("exactly one of --script"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace facecap
