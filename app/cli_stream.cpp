#include "cli_stream.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <thread>

#include "gltf/gltf_export.h"
#include "muscle/face_io.h"
#include "muscle/script.h"
#include "stream/live_link_face.h"
#include "stream/osc_streamer.h"
#include "util/csv.h"
#include "util/error.h"

namespace facecap::cli {

int RunStream(const StreamRequest& r, std::ostream& out) {
  if ((r.script.empty() ? 0 : 1) + (r.dofs_csv.empty() ? 0 : 1) != 1) {
    throw InputError("stream: give exactly one of --script S and --dofs DOFS.csv");
  }
  if (r.fps < 0.0 || !std::isfinite(r.fps)) throw InputError("stream: --fps must be > 0");
  if (r.to.empty() && r.livelink.empty()) {
    throw InputError("stream: give --to HOST:PORT (OSC, VMC) and/or --livelink HOST[:PORT] (Unreal)");
  }
  if (r.to.empty() && (r.vmc || r.no_dofs)) throw InputError("stream: --vmc and --no-dofs need --to HOST:PORT");
  OscStreamOptions options;
  if (!r.to.empty()) options.to = ParseOscDestination(r.to);
  options.vmc = r.vmc;
  options.facecap_dofs = !r.no_dofs;
  options.max_rate_hz = r.rate;

  std::unique_ptr<Script> script;
  if (!r.script.empty()) script = std::make_unique<Script>(LoadScript(r.script));
  const std::string face_spec = !r.face.empty() ? r.face : script && !script->face.empty() ? script->face : "default";
  const LoadedFace loaded = LoadFace(face_spec);
  const FaceModel& face = loaded.face;

  // Frames: a script sampled at its (or the given) rate; a dofs.csv row by row.
  std::vector<double> times;
  std::vector<Eigen::VectorXd> frames;
  std::vector<Eigen::Isometry3d> heads;  // empty: no head pose
  std::string head_source;
  if (script) {
    const std::vector<int> mapping = MapScriptDofs(*script, face.DofNames());
    const double fps = r.fps > 0.0 ? r.fps : script->fps;
    const double t0 = script->times.front();
    const double t1 = script->times.back();
    for (long i = 0;; ++i) {
      const double t = t0 + static_cast<double>(i) / fps;
      if (t > t1 + 1e-9) break;
      times.push_back(t);
      frames.push_back(SampleFaceDofs(*script, mapping, face.DofCount(), t));
    }
  } else {
    const Performance p = LoadDofsCsv(r.dofs_csv, face);
    times = p.times;
    frames = p.dofs;
    // A process output's head pose, when it lies beside its DOFs: the same solved frames.
    const std::filesystem::path head_csv = r.dofs_csv.parent_path() / "head_pose.csv";
    if (std::filesystem::exists(head_csv)) {
      const PoseTable t = ReadPoseTable(head_csv);
      if (t.poses.size() != times.size()) {
        throw InputError(head_csv.string() + ": " + std::to_string(t.poses.size()) + " poses for the " +
                         std::to_string(times.size()) + " frames of " + r.dofs_csv.string() +
                         " (from another take?); move it away to stream the DOFs alone");
      }
      heads = t.poses;
      head_source = head_csv.string();
    }
  }

  std::unique_ptr<BlendMap> map;
  if (r.vmc) map = std::make_unique<BlendMap>(LoadBlendMap(r.mapping.empty() ? DefaultBlendMapPath() : r.mapping));
  std::unique_ptr<OscStreamer> osc;
  if (!r.to.empty()) osc = std::make_unique<OscStreamer>(&face, options, map.get());
  std::unique_ptr<LiveLinkFaceSender> livelink;
  if (!r.livelink.empty()) {
    LiveLinkFaceOptions lo;
    lo.to = ParseLiveLinkDestination(r.livelink);
    lo.subject = r.subject;
    lo.max_rate_hz = r.rate;
    // Frame numbers at the script's rate, or at a dofs.csv's median frame interval.
    lo.fps = r.fps > 0.0 ? r.fps : script ? script->fps : 30.0;
    if (!script && times.size() > 1) {
      std::vector<double> dt;
      for (size_t i = 1; i < times.size(); ++i) dt.push_back(times[i] - times[i - 1]);
      std::nth_element(dt.begin(), dt.begin() + static_cast<long>(dt.size() / 2), dt.end());
      if (dt[dt.size() / 2] > 0.0) lo.fps = std::clamp(std::round(1.0 / dt[dt.size() / 2]), 1.0, 1000.0);
    }
    livelink = std::make_unique<LiveLinkFaceSender>(
        &face, lo, map ? *map : LoadBlendMap(r.mapping.empty() ? DefaultBlendMapPath() : r.mapping));
  }

  const auto start = std::chrono::steady_clock::now();
  for (size_t i = 0; i < frames.size(); ++i) {
    if (r.realtime) {
      std::this_thread::sleep_until(start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                std::chrono::duration<double>(times[i] - times.front())));
    }
    if (osc) osc->SendFrame(times[i], frames[i], heads.empty() ? nullptr : &heads[i]);
    if (livelink) livelink->SendFrame(times[i], frames[i], heads.empty() ? nullptr : &heads[i]);
  }
  // One summary: the OSC stream's, else the Live Link sender's (both count alike).
  const OscStreamSummary& s = osc ? osc->summary() : livelink->summary();
  const long failed = (osc ? osc->summary().failed_sends : 0) + (livelink ? livelink->summary().failed_sends : 0);
  const std::string last_error = osc && !osc->summary().last_error.empty() ? osc->summary().last_error
                                 : livelink                                ? livelink->summary().last_error
                                                                           : std::string();
  if (r.json) {
    nlohmann::json j = {
        {"to", r.to.empty() ? std::string("none") : options.to.host + ":" + std::to_string(options.to.port)},
        {"livelink", r.livelink.empty() ? std::string("none") : r.livelink},
        {"face", face.name},
        {"frames", s.frames},
        {"messages", s.messages},
        {"failed_sends", failed},
        {"skipped", s.skipped},
        {"head_pose", head_source.empty() ? "none" : head_source},
        {"blendshapes", osc && osc->blend_map() ? osc->blend_map()->blendshapes().size()
                        : livelink              ? 52
                                                : 0},
        {"duration_s", times.back() - times.front()}};
    if (!last_error.empty()) j["last_error"] = last_error;
    out << j.dump(2) << "\n";
  } else {
    out << "streamed to " << (r.to.empty() ? std::string() : options.to.host + ":" + std::to_string(options.to.port))
        << (r.to.empty() || r.livelink.empty() ? "" : " and ") << (r.livelink.empty() ? "" : "Live Link " + r.livelink)
        << ": " << s.Report() << "\n";
  }
  if (failed > 0) {
    if (osc && osc->summary().failed_sends > 0) {
      std::cerr << "facecap-cli: error: " << osc->summary().failed_sends << " of " << osc->summary().frames
                << " OSC bundles could not be sent (" << osc->summary().last_error << ")\n";
    }
    if (livelink && livelink->summary().failed_sends > 0) {
      std::cerr << "facecap-cli: error: " << livelink->summary().failed_sends << " of " << livelink->summary().frames
                << " Live Link packets could not be sent (" << livelink->summary().last_error << ")\n";
    }
    return 1;
  }
  return 0;
}

void AddStreamCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "stream",
      "Send a performance's DOFs over OSC/UDP (/facecap/dof; /facecap/head from a head_pose.csv beside "
      "--dofs; optionally VMC)");
  auto r = std::make_shared<StreamRequest>();
  cmd->add_option("--to", r->to, "OSC receiver HOST:PORT (e.g. 127.0.0.1:39539, VMC's usual port)");
  cmd->add_option("--livelink", r->livelink,
                  "Unreal's Live Link Face source HOST[:PORT] (port 11111 by default): the iPhone app's packets");
  cmd->add_option("--subject", r->subject, "With --livelink: the subject name Unreal lists")->capture_default_str();
  cmd->add_option("--face", r->face, "Face (default: the script's face, else 'default')");
  auto* script = cmd->add_option("--script", r->script, "Muscle-parameter script (.fcs) to play");
  auto* dofs = cmd->add_option("--dofs", r->dofs_csv, "A process output's dofs.csv to play");
  script->excludes(dofs);
  cmd->add_flag("--vmc", r->vmc, "Also send VMC: blendshapes, the head and eye bones, OK and the time");
  cmd->add_flag("--no-dofs", r->no_dofs, "Leave out the /facecap/dof messages");
  cmd->add_option("--mapping", r->mapping, "DOF -> blendshape map (facecap.blendmap JSON)");
  cmd->add_flag("--realtime", r->realtime, "Pace the frames by their times");
  cmd->add_option("--fps", r->fps, "Script sampling rate (default: the script's)");
  cmd->add_option("--rate", r->rate, "At most this many bundles per second (0: every frame)")->capture_default_str();
  cmd->add_flag("--json", r->json, "Print the summary as JSON");
  cmd->callback([r]() {
    const int rc = RunStream(*r, std::cout);
    if (rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace facecap::cli
