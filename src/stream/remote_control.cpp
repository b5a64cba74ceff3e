#include "stream/remote_control.h"

#include <arpa/inet.h>
#include <lo/lo.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>

#include "util/error.h"

namespace facecap {

std::optional<RemoteMessage> DecodeRemoteMessage(const std::vector<unsigned char>& datagram) {
  if (datagram.size() < 4 || datagram[0] != '/') return std::nullopt;  // a bundle starts with '#'
  std::vector<unsigned char> bytes = datagram;                         // liblo reads in place
  int result = 0;
  lo_message m = lo_message_deserialise(bytes.data(), bytes.size(), &result);
  if (m == nullptr) return std::nullopt;
  RemoteMessage out;
  out.path = lo_get_path(bytes.data(), static_cast<ssize_t>(bytes.size()));
  const char* types = lo_message_get_types(m);
  lo_arg** argv = lo_message_get_argv(m);
  const int argc = lo_message_get_argc(m);
  // OSC arguments are 4-byte aligned and lo_arg is an 8-byte union: numbers are read as bytes.
  for (int k = 0; k < argc && types != nullptr && types[k] != '\0'; ++k) {
    RemoteMessage::Arg a;
    const void* at = argv[k];
    switch (types[k]) {
      case 's':
      case 'S':
        a.text = std::string(reinterpret_cast<const char*>(at));
        break;
      case 'i': {
        std::int32_t v;
        std::memcpy(&v, at, sizeof v);
        a.number = v;
        break;
      }
      case 'h': {
        std::int64_t v;
        std::memcpy(&v, at, sizeof v);
        if (v >= INT32_MIN && v <= INT32_MAX) a.number = static_cast<int>(v);
        break;
      }
      case 'f': {
        float v;
        std::memcpy(&v, at, sizeof v);
        if (std::isfinite(v) && std::abs(v) < 2e9f) a.number = static_cast<int>(std::lround(v));
        break;
      }
      case 'd': {
        double v;
        std::memcpy(&v, at, sizeof v);
        if (std::isfinite(v) && std::abs(v) < 2e9) a.number = static_cast<int>(std::lround(v));
        break;
      }
      default:
        break;
    }
    out.args.push_back(a);
  }
  lo_message_free(m);
  return out;
}

RemoteControlOptions ParseRemoteControl(const std::string& text) {
  RemoteControlOptions o;
  std::string port = text;
  const auto colon = text.rfind(':');
  if (colon != std::string::npos) {
    o.host = text.substr(0, colon);
    port = text.substr(colon + 1);
    in_addr a{};
    if (inet_pton(AF_INET, o.host.c_str(), &a) != 1) {
      throw InputError("remote control '" + text + "': '" + o.host +
                       "' is not an IPv4 address (give PORT for loopback, or ADDRESS:PORT, e.g. 0.0.0.0:8000 for every "
                       "interface)");
    }
  }
  char* end = nullptr;
  const long p = std::strtol(port.c_str(), &end, 10);
  if (port.empty() || end == nullptr || *end != '\0' || p < 0 || p > 65535) {
    throw InputError("remote control '" + text + "': the port must be a number in 0..65535 (the app's is 8000)");
  }
  o.port = static_cast<int>(p);
  return o;
}

std::string TakeFolderName(const std::string& slate, int take) {
  char number[16];
  std::snprintf(number, sizeof number, "%03d", take);
  if (slate.empty()) return std::string("take_") + number;
  std::string out;
  for (char c : slate) {
    const bool plain = std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '.' || c == ' ';
    out += plain || (static_cast<unsigned char>(c) >= 0x80) ? c : '_';
  }
  if (out == "." || out == "..") out = "_";
  return out + "_" + number;
}

std::filesystem::path NewTakeFolder(const std::filesystem::path& root, const std::string& slate, int take,
                                    const std::vector<std::filesystem::path>& taken) {
  const std::string name = TakeFolderName(slate, take);
  auto used = [&](const std::filesystem::path& p) {
    return std::filesystem::exists(p) || std::find(taken.begin(), taken.end(), p) != taken.end();
  };
  std::filesystem::path dir = root / name;
  for (int n = 2; used(dir); ++n) dir = root / (name + "_" + std::to_string(n));
  return dir;
}

RemoteControl::RemoteControl(const RemoteControlOptions& options) : options_(options) {
  const std::string where = Describe();
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(options_.port));
  if (inet_pton(AF_INET, options_.host.c_str(), &addr.sin_addr) != 1) {
    throw InputError("remote control: '" + options_.host + "' is not an IPv4 address");
  }
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw InputError("remote control: cannot open a UDP socket: " + std::string(std::strerror(errno)));
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    const int e = errno;
    ::close(fd_);
    fd_ = -1;
    throw InputError("remote control: cannot listen on " + where + ": " + std::strerror(e) +
                     (e == EADDRINUSE      ? " (another program, or another facecap, listens there: give another port)"
                      : e == EADDRNOTAVAIL ? " (not an address of this machine)"
                                           : ""));
  }
  sockaddr_in bound{};
  socklen_t len = sizeof bound;
  ::getsockname(fd_, reinterpret_cast<sockaddr*>(&bound), &len);
  port_ = ntohs(bound.sin_port);
  thread_ = std::thread([this] { Run(); });
}

RemoteControl::~RemoteControl() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
  if (fd_ >= 0) ::close(fd_);
}

std::string RemoteControl::Describe() const {
  return options_.host + ":" + std::to_string(port_ != 0 ? port_ : options_.port);
}

void RemoteControl::Run() {
  std::vector<unsigned char> buffer(65536);
  while (!stop_) {
    pollfd p{fd_, POLLIN, 0};
    const int ready = ::poll(&p, 1, 100);  // wakes to see stop_
    if (ready <= 0 || !(p.revents & POLLIN)) continue;
    sockaddr_in from{};
    socklen_t len = sizeof from;
    const ssize_t n = ::recvfrom(fd_, buffer.data(), buffer.size(), 0, reinterpret_cast<sockaddr*>(&from), &len);
    if (n <= 0) continue;
    char host[INET_ADDRSTRLEN] = {0};
    inet_ntop(AF_INET, &from.sin_addr, host, sizeof host);
    Handle(std::vector<unsigned char>(buffer.begin(), buffer.begin() + n), Target{host, ntohs(from.sin_port)});
  }
}

void RemoteControl::Handle(const std::vector<unsigned char>& packet, const Target& from) {
  auto notice = [this](const std::string& path, const std::string& text) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (std::find(noticed_paths_.begin(), noticed_paths_.end(), path) != noticed_paths_.end()) return;
    noticed_paths_.push_back(path);
    notices_.push_back(text);
  };
  if (packet.size() >= 8 && std::memcmp(packet.data(), "#bundle", 8) == 0) {
    notice("#bundle", "remote control: an OSC bundle was ignored (send each command as a message of its own)");
    return;
  }
  const std::optional<RemoteMessage> m = DecodeRemoteMessage(packet);
  if (!m) {
    notice("?", "remote control: a packet from " + from.host + " that is not an OSC message was ignored");
    return;
  }
  auto text = [&](size_t k) { return k < m->args.size() ? m->args[k].text : std::nullopt; };
  auto number = [&](size_t k) { return k < m->args.size() ? m->args[k].number : std::nullopt; };
  const std::string& path = m->path;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    last_from_ = from;
  }
  if (path == "/RecordStart") {
    RemoteCommand c;
    std::lock_guard<std::mutex> lock(mutex_);
    if (auto s = text(0)) slate_ = *s;
    if (auto t = number(1)) take_ = *t;
    c.slate = slate_;
    c.take = take_;
    pending_.push_back(c);
  } else if (path == "/RecordStop") {
    RemoteCommand c;
    c.kind = RemoteCommand::Kind::kRecordStop;
    std::lock_guard<std::mutex> lock(mutex_);
    pending_.push_back(c);
  } else if (path == "/Slate") {
    std::lock_guard<std::mutex> lock(mutex_);
    if (auto s = text(0)) slate_ = *s;
  } else if (path == "/Take") {
    std::lock_guard<std::mutex> lock(mutex_);
    if (auto t = number(0)) take_ = *t;
  } else if (path == "/OSCSetSendTarget") {
    const auto host = text(0);
    const auto port = number(1);
    if (host && port && *port > 0 && *port <= 65535) {
      const Target t{*host, *port};
      {
        std::lock_guard<std::mutex> lock(mutex_);
        target_ = t;
      }
      Reply("/OSCSetSendTargetConfirm", {}, t);
    } else {
      notice(path, "remote control: /OSCSetSendTarget needs an address and a port (,si)");
    }
  } else if (path == "/BatteryQuery") {
    Arg a;
    a.type = 'f';
    a.f = 1.0f;  // a desktop on mains
    Reply("/Battery", {a});
  } else if (path == "/ThermalsQuery") {
    Arg a;
    a.type = 'i';
    a.i = 0;  // nominal
    Reply("/Thermals", {a});
  } else if (path == "/Transport") {
    notice(path,
           "remote control: /Transport ignored: facecap sends no files; the take is the session folder that "
           "/RecordStopConfirm names");
  } else {
    notice(path, "remote control: " + path +
                     " ignored (facecap acts on /RecordStart, /RecordStop, /Slate, /Take, /OSCSetSendTarget, "
                     "/BatteryQuery and /ThermalsQuery)");
  }
}

void RemoteControl::Reply(const std::string& path, const std::vector<Arg>& args, const std::optional<Target>& to) {
  std::optional<Target> target = to;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!target) target = target_ ? target_ : last_from_;
  }
  if (!target) return;  // nobody has spoken to us yet
  lo_address address = lo_address_new(target->host.c_str(), std::to_string(target->port).c_str());
  if (address == nullptr) return;
  lo_message m = lo_message_new();
  for (const Arg& a : args) {
    if (a.type == 's') lo_message_add_string(m, a.s.c_str());
    if (a.type == 'i') lo_message_add_int32(m, a.i);
    if (a.type == 'f') lo_message_add_float(m, a.f);
  }
  lo_send_message(address, path.c_str(), m);  // a lost reply is the sender's to ask again
  lo_message_free(m);
  lo_address_free(address);
}

std::vector<RemoteCommand> RemoteControl::Take() {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<RemoteCommand> out;
  out.swap(pending_);
  return out;
}

std::vector<std::string> RemoteControl::Notices() {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<std::string> out;
  out.swap(notices_);
  return out;
}

std::string RemoteControl::Timecode() const {
  const auto ms =
      std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - started_).count();
  char text[32];
  std::snprintf(text, sizeof text, "%02lld:%02lld:%02lld.%03lld", static_cast<long long>(ms / 3600000),
                static_cast<long long>(ms / 60000 % 60), static_cast<long long>(ms / 1000 % 60),
                static_cast<long long>(ms % 1000));
  return text;
}

void RemoteControl::ConfirmRecordStart() {
  started_ = std::chrono::steady_clock::now();
  Arg tc;
  tc.s = Timecode();
  Reply("/RecordStartConfirm", {tc});
}

void RemoteControl::ConfirmRecordStop(const std::string& session) {
  Arg tc, csv, mov;
  tc.s = Timecode();
  csv.s = session;
  Reply("/RecordStopConfirm", {tc, csv, mov});
}

}  // namespace facecap
