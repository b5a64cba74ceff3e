// Remote control of recordings as Epic's Live Link Face app accepts it, so that a tool that
// starts and stops that app's takes (Unreal's Take Recorder, a capture stage's controller) starts
// and stops facecap's (docs/formats.md, "Remote control"). OSC over UDP, one message per packet:
//   /RecordStart ,si SLATE TAKE   start recording a take     → /RecordStartConfirm ,s TIMECODE
//   /RecordStop                   stop it                     → /RecordStopConfirm ,sss TIMECODE SESSION ""
//   /Slate ,s NAME  /Take ,i N    name the next take
//   /OSCSetSendTarget ,si IP PORT where replies go            → /OSCSetSendTargetConfirm
//   /BatteryQuery  /ThermalsQuery the app's keep-alive         → /Battery ,f 1  /Thermals ,i 0
// Replies go to the send target, or before one is set to the sender of the message. The socket is
// bound to one address, loopback unless told otherwise, and only while a RemoteControl lives;
// facecap starts none unless asked (`--remote-control`). The packets are parsed by liblo; the
// socket is our own because liblo's servers bind every interface.
#pragma once

#include <atomic>
#include <chrono>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace facecap {

struct RemoteControlOptions {
  std::string host = "127.0.0.1";  // the address to listen on (0.0.0.0: every interface)
  int port = 8000;                 // the Live Link Face app's default OSC port
};

// "PORT" (on loopback) or "HOST:PORT" (an IPv4 address); InputError on another form.
RemoteControlOptions ParseRemoteControl(const std::string& text);

struct RemoteCommand {
  enum class Kind { kRecordStart, kRecordStop };
  Kind kind = Kind::kRecordStart;
  std::string slate;  // kRecordStart: the take's slate ("" when none was given) and number
  int take = 0;
};

// One datagram as the remote control reads it: its OSC address and each argument as text or a
// whole number (a float rounded), whichever the sender's type allows.
struct RemoteMessage {
  struct Arg {
    std::optional<std::string> text;
    std::optional<int> number;
  };
  std::string path;
  std::vector<Arg> args;
};
// std::nullopt for a datagram that is not one OSC message (a bundle, or bytes liblo refuses).
std::optional<RemoteMessage> DecodeRemoteMessage(const std::vector<unsigned char>& datagram);

// A take's folder name from its slate and number: "SLATE_TAKE" with the characters a file name
// cannot hold replaced by '_', or "take_TAKE" without a slate (the number zero-padded to 3).
std::string TakeFolderName(const std::string& slate, int take);
// The folder for a new take under `root`: root/TakeFolderName, or with "_2", "_3"… when that
// exists or is one of `taken` (takes asked for and not yet on disk): a take never overwrites another.
std::filesystem::path NewTakeFolder(const std::filesystem::path& root, const std::string& slate, int take,
                                    const std::vector<std::filesystem::path>& taken = {});

class RemoteControl {
 public:
  // Binds and starts listening; InputError naming the address when it cannot (in use, not a
  // local address).
  explicit RemoteControl(const RemoteControlOptions& options);
  ~RemoteControl();
  RemoteControl(const RemoteControl&) = delete;
  RemoteControl& operator=(const RemoteControl&) = delete;

  int port() const { return port_; }  // the bound port (the kernel's choice for port 0)
  std::string Describe() const;       // "127.0.0.1:8000"

  // The commands received since the last call, in their order.
  std::vector<RemoteCommand> Take();
  // What was received and not acted on ("/Transport: facecap sends no files"), once each.
  std::vector<std::string> Notices();

  // The replies the app sends once a take really started or stopped; `session` is the folder
  // written.
  void ConfirmRecordStart();
  void ConfirmRecordStop(const std::string& session);

 private:
  struct Target {
    std::string host;
    int port = 0;
  };
  void Run();
  void Handle(const std::vector<unsigned char>& packet, const Target& from);
  struct Arg {  // one OSC argument of a reply: 's', 'i' or 'f'
    char type = 's';
    std::string s;
    int i = 0;
    float f = 0.0f;
  };
  // To `to`, else the send target, else the last sender.
  void Reply(const std::string& path, const std::vector<Arg>& args, const std::optional<Target>& to = std::nullopt);
  // HH:MM:SS.mmm since the take started (00:00:00.000 at its start, as the app's).
  std::string Timecode() const;

  RemoteControlOptions options_;
  int fd_ = -1;
  int port_ = 0;
  std::atomic<bool> stop_{false};
  std::thread thread_;
  mutable std::mutex mutex_;
  std::vector<RemoteCommand> pending_;
  std::vector<std::string> notices_;
  std::vector<std::string> noticed_paths_;
  std::optional<Target> target_;  // /OSCSetSendTarget
  std::optional<Target> last_from_;
  std::string slate_;
  int take_ = 1;
  std::chrono::steady_clock::time_point started_{};  // the take's start, for its timecode
};

}  // namespace facecap
