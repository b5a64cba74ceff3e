#include "cli_record.h"

#include <atomic>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "capture/capture_error.h"
#include "capture/session_writer.h"
#include "capture/source_factory.h"
#include "stream/remote_control.h"
#include "tracking/stereo_rig.h"
#include "util/error.h"

namespace facecap::cli {
namespace {

std::atomic<bool> g_interrupted{false};
extern "C" void OnInterrupt(int) { g_interrupted = true; }

struct RecordArgs {
  std::string source, out, calib;
  double seconds = 0.0;
  long frames = 0;
  int width = 640, height = 480;
  double fps = 30.0;
  bool quiet = false;
  std::string remote;  // --remote-control [HOST:]PORT
};

// Takes started and stopped by a Live Link Face controller (stream/remote_control.h): each is a
// session of its own in OUT/SLATE_TAKE; frames between takes are not kept. A take ends at
// /RecordStop, at --frames or --seconds, at a new /RecordStart, or when the source ends or
// Ctrl-C stops the run; what a take wrote stays a readable session whatever ends it.
void RecordRemoteTakes(const RecordArgs& a, StereoSource* source, const std::optional<StereoRig>& rig,
                       std::optional<StereoFrame> frame) {
  RemoteControl remote(ParseRemoteControl(a.remote));
  const std::filesystem::path root = a.out;
  std::filesystem::create_directories(root);
  const SessionMetadata meta = MetadataForRecording(source->Info(), &frame->left.image, a.fps, rig.has_value());
  std::cerr << "record: listening for /RecordStart and /RecordStop (OSC, as the Live Link Face app) on "
            << remote.Describe() << "; each take goes to " << root.string() << "/SLATE_TAKE; Ctrl-C ends\n";
  std::unique_ptr<SessionWriter> writer;
  std::chrono::steady_clock::time_point take_start;
  std::string take_error;
  int takes = 0;
  auto stop_take = [&](const std::string& why) {
    if (!writer) return;
    const SessionWriter::Summary s = writer->Close();
    const std::string folder = writer->folder().string();
    writer.reset();
    remote.ConfirmRecordStop(folder);
    std::cout << "take " << folder << ": " << s.frames << " frames (" << why << ")"
              << (s.failed             ? "; stopped by an error: " + s.error
                  : take_error.empty() ? ""
                                       : "; " + take_error)
              << "\n"
              << std::flush;
    take_error.clear();
  };
  auto start_take = [&](const RemoteCommand& c) {
    stop_take("a new take started");
    const std::filesystem::path dir = NewTakeFolder(root, c.slate, c.take);
    try {
      writer = std::make_unique<SessionWriter>(dir, meta);
      if (rig) rig->Save(dir / "calib.yml");
      take_start = std::chrono::steady_clock::now();
      ++takes;
      remote.ConfirmRecordStart();
      std::cout << "take " << dir.string() << ": recording\n" << std::flush;
    } catch (const std::exception& e) {
      writer.reset();
      std::cerr << "record: cannot start the take in " << dir.string() << ": " << e.what() << "\n";
    }
  };
  auto* previous = std::signal(SIGINT, OnInterrupt);
  std::string ended = "the source ended";
  std::string failure;  // a camera that failed ends the run with an error, its takes kept
  while (true) {
    for (const RemoteCommand& c : remote.Take()) {
      if (c.kind == RemoteCommand::Kind::kRecordStart) start_take(c);
      if (c.kind == RemoteCommand::Kind::kRecordStop) stop_take("/RecordStop");
    }
    for (const std::string& n : remote.Notices()) std::cerr << "record: " << n << "\n";
    if (frame && writer) {
      try {
        writer->Append(*frame);
      } catch (const std::exception& e) {  // a full disk: the take so far stays readable
        take_error = e.what();
        stop_take("a write failed");
      }
    }
    frame.reset();
    if (writer) {
      const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - take_start).count();
      if (a.frames > 0 && static_cast<long>(writer->summary().frames) >= a.frames) stop_take("--frames reached");
      if (writer && a.seconds > 0.0 && took >= a.seconds) stop_take("--seconds reached");
    }
    if (g_interrupted) {
      ended = "interrupted";
      break;
    }
    if (source->AtEnd()) break;
    try {
      frame = source->Next(std::chrono::milliseconds(50));
    } catch (const std::exception& e) {  // a camera unplugged
      failure = e.what();
      ended = "the source failed";
      break;
    }
    for (const std::string& n : source->TakeNotices()) std::cerr << "record: " << n << "\n";
  }
  stop_take(ended);
  std::signal(SIGINT, previous);
  g_interrupted = false;
  source->Stop();
  std::cout << takes << (takes == 1 ? " take" : " takes") << " recorded in " << root.string() << " (" << ended << ")\n";
  if (!failure.empty()) {
    throw InputError("record: the source failed (the takes recorded are kept in " + root.string() + "): " + failure);
  }
}

void Record(const RecordArgs& a) {
  if (a.seconds < 0.0 || a.frames < 0) throw InputError("record: --seconds and --frames must be >= 0");
  SourceSpec spec = SourceSpec::Parse(a.source);
  spec.width = a.width;
  spec.height = a.height;
  spec.fps = a.fps;
  // Under remote control a recorded source plays as the cameras would, in its own time.
  spec.realtime = !a.remote.empty();
  std::optional<StereoRig> rig;
  if (!a.calib.empty()) rig = StereoRig::Load(a.calib);
  std::unique_ptr<StereoSource> source = OpenStereoSource(spec);
  source->Start();
  for (const std::string& w : source->Info().warnings) std::cerr << "record: " << w << "\n";

  // The first pair gives the size and format a folder of images only knows once read.
  std::optional<StereoFrame> first;
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (!first && !source->AtEnd() && !g_interrupted && std::chrono::steady_clock::now() < give_up) {
    first = source->Next(std::chrono::milliseconds(100));
  }
  if (!first) {
    source->Stop();
    throw InputError("record: " + a.source + " delivered no frame" +
                     (source->AtEnd() ? " (it is empty)" : " within 10 s (are the cameras connected and free?)"));
  }
  const SourceInfo info = source->Info();
  if (rig && (rig->left.width != first->left.image.width || rig->left.height != first->left.image.height)) {
    source->Stop();
    throw InputError(a.calib + ": calibrated for " + std::to_string(rig->left.width) + "x" +
                     std::to_string(rig->left.height) + " images but the source delivers " +
                     std::to_string(first->left.image.width) + "x" + std::to_string(first->left.image.height));
  }
  if (!a.remote.empty()) {
    RecordRemoteTakes(a, source.get(), rig, std::move(first));
    return;
  }
  const SessionMetadata meta = MetadataForRecording(info, &first->left.image, a.fps, rig.has_value());
  const std::filesystem::path dir = a.out;
  SessionWriter writer(dir, meta);
  if (rig) rig->Save(dir / "calib.yml");

  auto* previous = std::signal(SIGINT, OnInterrupt);
  const auto start = std::chrono::steady_clock::now();
  auto last_report = start;
  std::string ended = "the source ended";
  std::string error;
  std::optional<StereoFrame> frame = std::move(first);
  try {
    while (true) {
      if (frame) {
        writer.Append(*frame);
        frame.reset();
      }
      const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const auto written = static_cast<long>(writer.summary().frames);
      if (a.frames > 0 && written >= a.frames) {
        ended = std::to_string(a.frames) + " frames recorded";
        break;
      }
      if (a.seconds > 0.0 && elapsed >= a.seconds) {
        ended = std::to_string(a.seconds) + " s recorded";
        break;
      }
      if (g_interrupted) {
        ended = "interrupted";
        break;
      }
      if (source->AtEnd()) break;
      if (!a.quiet && std::chrono::steady_clock::now() - last_report > std::chrono::seconds(1)) {
        last_report = std::chrono::steady_clock::now();
        std::cerr << "\rrecording: " << written << " frames, " << static_cast<int>(elapsed) << " s · "
                  << source->Stats().OneLine() << std::flush;
      }
      frame = source->Next(std::chrono::milliseconds(200));
      for (const std::string& n : source->TakeNotices()) std::cerr << "\nrecord: " << n << "\n";
    }
  } catch (const std::exception& e) {
    // A camera unplugged or a full disk: what was written stays a readable session.
    error = e.what();
  }
  std::signal(SIGINT, previous);
  g_interrupted = false;
  source->Stop();
  if (error.empty()) writer.extra()["capture"] = source->Stats().OneLine();
  const SessionWriter::Summary s = writer.Close();
  if (!a.quiet) std::cerr << "\n";
  if (!error.empty() || s.failed) {
    throw InputError("record: stopped after " + std::to_string(s.frames) + " frames (kept in " + dir.string() +
                     "): " + (error.empty() ? s.error : error));
  }
  std::cout << "recorded " << s.frames << " frames to " << dir.string() << " (" << ended << ")"
            << (rig ? "" : "; no calibration given: process it with --calib FILE") << "\n";
}

}  // namespace

void AddRecordCommand(CLI::App& app) {
  auto* cmd =
      app.add_subcommand("record", "Record any source (two webcams, IEEE-1394 cameras, videos, images) as a session");
  auto a = std::make_shared<RecordArgs>();
  cmd->add_option("SOURCE", a->source,
                  "v4l2:/dev/video0,/dev/video2 | dc1394[:GUID,GUID] | videos:L,R | images:L_DIR,R_DIR | session:DIR")
      ->required();
  cmd->add_option("--out", a->out, "Session folder to create")->required();
  cmd->add_option("--calib", a->calib, "The rig's calibration, copied into the session as calib.yml");
  cmd->add_option("--seconds", a->seconds, "Stop after this long (default: at the source's end or Ctrl-C)");
  cmd->add_option("--frames", a->frames, "Stop after this many pairs");
  cmd->add_option("--width", a->width, "Live cameras: image width")->capture_default_str();
  cmd->add_option("--height", a->height, "Live cameras: image height")->capture_default_str();
  cmd->add_option("--fps", a->fps, "Live cameras and image folders: frame rate")->capture_default_str();
  cmd->add_flag("--quiet", a->quiet, "No progress line");
  cmd->add_option("--remote-control", a->remote,
                  "Record takes when told, as the Live Link Face app: listen for OSC /RecordStart SLATE TAKE and "
                  "/RecordStop on [ADDRESS:]PORT (loopback unless an address is given; the app's port is 8000); "
                  "each take is a session in --out/SLATE_TAKE, --frames/--seconds cap each");
  cmd->callback([a]() { Record(*a); });
}

}  // namespace facecap::cli
