#include "stream/live_link_face.h"

#include <netdb.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <iomanip>
#include <random>
#include <sstream>

#include "muscle/deformer.h"
#include "muscle/face_model.h"
#include "util/error.h"

namespace facecap {
namespace {

void PutU32(std::uint32_t v, std::vector<std::uint8_t>* out) {
  for (int shift = 24; shift >= 0; shift -= 8) out->push_back(static_cast<std::uint8_t>(v >> shift));
}

void PutString(const std::string& s, std::vector<std::uint8_t>* out) {
  PutU32(static_cast<std::uint32_t>(s.size()), out);
  out->insert(out->end(), s.begin(), s.end());
}

void PutFloat(float f, std::vector<std::uint8_t>* out) {
  std::uint32_t bits = 0;
  std::memcpy(&bits, &f, sizeof bits);
  PutU32(bits, out);
}

// A version-4 UUID's text, upper case as the app writes it.
std::string RandomUuid() {
  std::random_device device;
  std::mt19937_64 rng((static_cast<std::uint64_t>(device()) << 32) ^ device());
  std::array<std::uint8_t, 16> b{};
  for (std::uint8_t& x : b) x = static_cast<std::uint8_t>(rng());
  b[6] = static_cast<std::uint8_t>((b[6] & 0x0f) | 0x40);
  b[8] = static_cast<std::uint8_t>((b[8] & 0x3f) | 0x80);
  std::ostringstream s;
  s << std::hex << std::uppercase << std::setfill('0');
  for (size_t i = 0; i < b.size(); ++i) {
    if (i == 4 || i == 6 || i == 8 || i == 10) s << '-';
    s << std::setw(2) << static_cast<int>(b[i]);
  }
  return s.str();
}

}  // namespace

OscDestination ParseLiveLinkDestination(const std::string& text) {
  const bool bracketed = !text.empty() && text.front() == '[';
  const bool has_port = bracketed ? text.find("]:") != std::string::npos : text.find(':') != std::string::npos;
  return ParseOscDestination(has_port ? text : text + ":11111", "Live Link destination");
}

std::vector<std::uint8_t> EncodeLiveLinkFace(const LiveLinkFaceFrame& f) {
  // Unreal takes packets of 264–774 bytes; without the two names this one has 270.
  constexpr std::size_t kFixed = 1 + 4 + 4 + 16 + 1 + 4 * LiveLinkFaceFrame::kValues, kMax = 774;
  if (kFixed + f.device_id.size() + f.subject.size() > kMax) {
    throw InputError("Live Link Face: the device id and subject name are " +
                     std::to_string(f.device_id.size() + f.subject.size()) + " bytes; at most " +
                     std::to_string(kMax - kFixed) + " fit a packet");
  }
  std::vector<std::uint8_t> out;
  out.push_back(6);
  PutString(f.device_id, &out);
  PutString(f.subject, &out);
  PutU32(static_cast<std::uint32_t>(f.frame), &out);
  PutFloat(f.sub_frame, &out);
  PutU32(static_cast<std::uint32_t>(f.rate_numerator), &out);
  PutU32(static_cast<std::uint32_t>(f.rate_denominator), &out);
  out.push_back(static_cast<std::uint8_t>(LiveLinkFaceFrame::kValues));
  for (float v : f.values) PutFloat(v, &out);
  return out;
}

void LiveLinkFaceOptions::Check() const {
  if (to.host.empty() || to.port < 1 || to.port > 65535) {
    throw InputError("Live Link Face: no destination (HOST:PORT; the app's port is 11111)");
  }
  if (subject.empty()) throw InputError("Live Link Face: the subject name is empty");
  if (!(fps >= 1.0 && fps <= 1000.0)) throw InputError("Live Link Face: the frame rate must lie in 1..1000 frames/s");
  if (!(max_rate_hz >= 0.0) || !std::isfinite(max_rate_hz)) {
    throw InputError("Live Link Face: the rate must be a finite number of packets per second >= 0 (0: every frame)");
  }
}

LiveLinkFaceSender::LiveLinkFaceSender(const FaceModel* face, const LiveLinkFaceOptions& options,
                                       const BlendMap& blend_map)
    : face_(face), options_(options), bound_(blend_map, *face), device_id_(RandomUuid()), pacing_(options.max_rate_hz) {
  options_.Check();
  const std::vector<std::string>& arkit = ArkitBlendshapeNames();
  const std::vector<std::string>& names = bound_.blendshapes();
  for (const std::string& n : arkit) {
    const auto it = std::find(names.begin(), names.end(), n);
    arkit_index_.push_back(it == names.end() ? -1 : static_cast<int>(it - names.begin()));
  }
  if (std::all_of(arkit_index_.begin(), arkit_index_.end(), [](int i) { return i < 0; })) {
    throw InputError(blend_map.source + ": Live Link Face needs a map onto ARKit's blendshape names");
  }
  addrinfo hints{};
  hints.ai_socktype = SOCK_DGRAM;
  addrinfo* res = nullptr;
  const std::string port = std::to_string(options_.to.port);
  const int rc = getaddrinfo(options_.to.host.c_str(), port.c_str(), &hints, &res);
  if (rc != 0) {
    throw InputError("Live Link Face: cannot resolve host '" + options_.to.host + "' (" + gai_strerror(rc) + ")");
  }
  socket_ = ::socket(res->ai_family, SOCK_DGRAM, 0);
  const bool connected = socket_ >= 0 && ::connect(socket_, res->ai_addr, res->ai_addrlen) == 0;
  const int err = errno;
  freeaddrinfo(res);
  if (!connected) {
    if (socket_ >= 0) ::close(socket_);
    throw InputError("Live Link Face: cannot open a UDP socket to " + options_.to.host + ":" + port + " (" +
                     std::strerror(err) + ")");
  }
}

LiveLinkFaceSender::~LiveLinkFaceSender() {
  if (socket_ >= 0) ::close(socket_);
}

LiveLinkFaceFrame LiveLinkFaceSender::Frame(double time_s, const Eigen::VectorXd& dofs,
                                            const Eigen::Isometry3d* world_from_head) {
  if (dofs.size() != face_->DofCount() || !std::isfinite(time_s) || !dofs.allFinite()) {
    throw InputError("Live Link Face: a frame of " + std::to_string(dofs.size()) + " DOFs for a face of " +
                     std::to_string(face_->DofCount()) + " (or a value that is not finite)");
  }
  if (world_from_head != nullptr && !world_from_head->matrix().allFinite()) {
    throw InputError("Live Link Face: a head pose that is not finite");
  }
  LiveLinkFaceFrame f;
  f.device_id = device_id_;
  f.subject = options_.subject;
  f.rate_numerator = static_cast<std::int32_t>(std::lround(options_.fps));
  f.rate_denominator = 1;
  // Frames counted from the first frame's time (a camera's clock may count from 1970), kept
  // in an int32 by wrapping as a timecode would.
  if (!first_time_s_) first_time_s_ = time_s;
  const double frames = (time_s - *first_time_s_) * f.rate_numerator;
  const double whole = std::floor(frames);
  f.frame = static_cast<std::int32_t>(static_cast<std::int64_t>(std::fmod(whole, 2147483648.0)));
  f.sub_frame = static_cast<float>(frames - whole);
  const Eigen::VectorXd w = bound_.Evaluate(dofs);
  for (size_t i = 0; i < arkit_index_.size(); ++i) {
    f.values[i] = arkit_index_[i] < 0 ? 0.0f : static_cast<float>(w[arkit_index_[i]]);
  }
  if (world_from_head != nullptr) {
    // The turn from the rest pose in the VMC stream's mirrored axes (y up, z toward the
    // camera), as R = Ry(yaw) · Rx(−pitch) · Rz(roll): yaw > 0 turns the face toward the
    // image's right, pitch > 0 up, roll > 0 tips the top of the head toward the image's left.
    Eigen::Matrix3d r;
    Eigen::Vector3d moved;
    pacing_.FromRest(*world_from_head, &r, &moved);
    f.values[52] = static_cast<float>(std::atan2(r(0, 2), r(2, 2)));
    f.values[53] = static_cast<float>(std::asin(std::clamp(r(1, 2), -1.0, 1.0)));
    f.values[54] = static_cast<float>(std::atan2(r(1, 0), r(1, 1)));
  }
  if (face_->HasGaze()) {
    const Eigen::VectorXd clamped = face_->ClampDofs(dofs);
    for (int eye = 0; eye < 2; ++eye) {
      f.values[55 + 3 * static_cast<size_t>(eye)] = static_cast<float>(clamped[face_->GazeYawDof()]);
      f.values[56 + 3 * static_cast<size_t>(eye)] = static_cast<float>(clamped[face_->GazePitchDof()]);
    }
  }
  return f;
}

bool LiveLinkFaceSender::SendFrame(double time_s, const Eigen::VectorXd& dofs,
                                   const Eigen::Isometry3d* world_from_head) {
  if (!pacing_.Admit(time_s)) {
    ++summary_.skipped;
    return false;
  }
  const std::vector<std::uint8_t> bytes = EncodeLiveLinkFace(Frame(time_s, dofs, world_from_head));
  ++summary_.frames;
  if (::send(socket_, bytes.data(), bytes.size(), 0) != static_cast<ssize_t>(bytes.size())) {
    ++summary_.failed_sends;
    summary_.last_error = std::strerror(errno);
    return false;
  }
  ++summary_.messages;
  return true;
}

}  // namespace facecap
