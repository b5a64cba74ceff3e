#include "stream/osc_streamer.h"

#include <lo/lo.h>
#include <netdb.h>
#include <sys/socket.h>

#include <cmath>
#include <sstream>

#include "muscle/deformer.h"
#include "util/csv.h"
#include "util/error.h"

namespace facecap {

OscDestination ParseOscDestination(const std::string& text, const std::string& what) {
  const std::string hint = "expected HOST:PORT, e.g. 127.0.0.1:39539";
  std::string host, port;
  if (!text.empty() && text.front() == '[') {
    const auto close = text.find(']');
    if (close == std::string::npos || close + 1 >= text.size() || text[close + 1] != ':') {
      throw InputError(what + " '" + text + "': " + hint + " or [IPv6]:PORT");
    }
    host = text.substr(1, close - 1);
    port = text.substr(close + 2);
  } else {
    const auto colon = text.rfind(':');
    if (colon == std::string::npos || text.find(':') != colon) {
      throw InputError(what + " '" + text + "': " + hint);
    }
    host = text.substr(0, colon);
    port = text.substr(colon + 1);
  }
  if (host.empty()) throw InputError(what + " '" + text + "': no host; " + hint);
  int p = 0;
  if (!ParseInt(port, &p) || p < 1 || p > 65535) {
    throw InputError(what + " '" + text + "': port '" + port + "' must be a number in 1..65535");
  }
  addrinfo hints{};
  hints.ai_socktype = SOCK_DGRAM;
  addrinfo* res = nullptr;
  const int rc = getaddrinfo(host.c_str(), port.c_str(), &hints, &res);
  if (rc != 0) {
    throw InputError(what + " '" + text + "': cannot resolve host '" + host + "' (" + gai_strerror(rc) + ")");
  }
  freeaddrinfo(res);
  return {host, p};
}

void OscStreamOptions::Check() const {
  if (to.host.empty() || to.port < 1 || to.port > 65535) {
    throw InputError("OSC stream: no destination; give HOST:PORT");
  }
  if (!(max_rate_hz >= 0.0) || !std::isfinite(max_rate_hz))
    throw InputError("OSC stream: the rate must be a finite number of bundles per second >= 0 (0: every frame)");
  if (!facecap_dofs && !vmc) throw InputError("OSC stream: nothing to send (neither facecap DOFs nor VMC)");
}

std::string OscStreamSummary::Report() const {
  std::ostringstream s;
  s << frames << " frames, " << messages << " messages, " << failed_sends << " failed sends";
  if (skipped > 0) s << ", " << skipped << " left out by the rate";
  if (!last_error.empty()) s << " (last: " << last_error << ")";
  return s.str();
}

bool StreamPacing::Admit(double time_s) {
  if (max_rate_hz_ > 0.0 && last_s_ && time_s - *last_s_ < 1.0 / max_rate_hz_ - 1e-9) return false;
  last_s_ = time_s;
  return true;
}

void StreamPacing::FromRest(const Eigen::Isometry3d& world_from_head, Eigen::Matrix3d* turn, Eigen::Vector3d* moved_m) {
  if (!rest_) rest_ = world_from_head;
  const Eigen::Matrix3d unity_from_camera = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
  *turn = unity_from_camera * (world_from_head.linear() * rest_->linear().transpose()) * unity_from_camera.transpose();
  *moved_m = unity_from_camera * (world_from_head.translation() - rest_->translation()) / 1000.0;
}

OscStreamer::OscStreamer(const FaceModel* face, const OscStreamOptions& options, const BlendMap* blend_map)
    : face_(face), options_(options), dof_names_(face->DofNames()), pacing_(options.max_rate_hz) {
  options_.Check();
  if (options_.vmc) {
    if (!blend_map) throw InputError("OSC stream: VMC needs a blend map (--mapping, or the default)");
    bound_ = std::make_unique<BoundBlendMap>(*blend_map, *face);
  }
  const std::string port = std::to_string(options_.to.port);
  address_ = lo_address_new_with_proto(LO_UDP, options_.to.host.c_str(), port.c_str());
  if (!address_) {
    throw InputError("OSC stream: cannot open a UDP address for " + options_.to.host + ":" + port);
  }
}

OscStreamer::~OscStreamer() {
  if (address_) lo_address_free(static_cast<lo_address>(address_));
}

bool OscStreamer::SendFrame(double time_s, const Eigen::VectorXd& dofs, const Eigen::Isometry3d* world_from_head) {
  if (dofs.size() != static_cast<Eigen::Index>(dof_names_.size()) || !std::isfinite(time_s)) {
    throw InputError("OSC stream: frame with " + std::to_string(dofs.size()) + " DOFs for a face with " +
                     std::to_string(dof_names_.size()) + " (or a non-finite time)");
  }
  if (world_from_head != nullptr && !world_from_head->matrix().allFinite()) {
    throw InputError("OSC stream: a head pose that is not finite");
  }
  if (!pacing_.Admit(time_s)) {
    ++summary_.skipped;
    return false;
  }
  if (!first_time_s_) {
    first_time_s_ = time_s;
    lo_timetag now;
    lo_timetag_now(&now);
    start_ = {now.sec, now.frac};
  }
  // The frame's time tag: start + (time_s − first), carried in 64-bit fixed point.
  const double offset = time_s - *first_time_s_;
  const auto start_fixed = (static_cast<std::uint64_t>(start_.sec) << 32) | start_.frac;
  const auto tag_fixed = start_fixed + static_cast<std::int64_t>(std::llround(offset * 4294967296.0));
  lo_timetag tag;
  tag.sec = static_cast<std::uint32_t>(tag_fixed >> 32);
  tag.frac = static_cast<std::uint32_t>(tag_fixed & 0xffffffffu);

  lo_bundle bundle = lo_bundle_new(tag);
  long messages = 0;
  auto add = [&](const char* path, const std::string* name, const double* value) {
    lo_message m = lo_message_new();
    if (name) lo_message_add_string(m, name->c_str());
    if (value) lo_message_add_float(m, static_cast<float>(*value));
    lo_bundle_add_message(bundle, path, m);  // the bundle takes a reference
    ++messages;
  };
  // A name (or none) and floats, OSC 1.0 type tags s and f.
  auto add_pose = [&](const char* path, const char* name, const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
    lo_message m = lo_message_new();
    if (name) lo_message_add_string(m, name);
    for (double v : {p.x(), p.y(), p.z(), q.x(), q.y(), q.z(), q.w()}) lo_message_add_float(m, static_cast<float>(v));
    lo_bundle_add_message(bundle, path, m);
    ++messages;
  };
  if (options_.facecap_dofs) {
    for (size_t d = 0; d < dof_names_.size(); ++d) {
      const double v = dofs[static_cast<Eigen::Index>(d)];
      add("/facecap/dof", &dof_names_[d], &v);
    }
    if (world_from_head != nullptr) {
      add_pose("/facecap/head", nullptr, world_from_head->translation(),
               Eigen::Quaterniond(world_from_head->linear()).normalized());
    }
  }
  if (bound_) {
    const Eigen::VectorXd w = bound_->Evaluate(dofs);
    for (size_t s = 0; s < bound_->blendshapes().size(); ++s) {
      const double v = w[static_cast<Eigen::Index>(s)];
      add("/VMC/Ext/Blend/Val", &bound_->blendshapes()[s], &v);
    }
    add("/VMC/Ext/Blend/Apply", nullptr, nullptr);
    if (world_from_head != nullptr) {
      Eigen::Matrix3d turn;
      Eigen::Vector3d moved;
      pacing_.FromRest(*world_from_head, &turn, &moved);
      add_pose("/VMC/Ext/Root/Pos", "root", moved, Eigen::Quaterniond::Identity());
      add_pose("/VMC/Ext/Bone/Pos", "Head", Eigen::Vector3d::Zero(), Eigen::Quaterniond(turn).normalized());
    }
    if (face_->HasGaze()) {
      // The face's model axes are Unity's mirrored ones already: x to the image right, y up, z out.
      const Eigen::Quaterniond gaze(GazeRotation(*face_, dofs));
      add_pose("/VMC/Ext/Bone/Pos", "LeftEye", Eigen::Vector3d::Zero(), gaze.normalized());
      add_pose("/VMC/Ext/Bone/Pos", "RightEye", Eigen::Vector3d::Zero(), gaze.normalized());
    }
    lo_message ok = lo_message_new();
    lo_message_add_int32(ok, 1);
    lo_bundle_add_message(bundle, "/VMC/Ext/OK", ok);
    lo_message time = lo_message_new();
    lo_message_add_float(time, static_cast<float>(offset));
    lo_bundle_add_message(bundle, "/VMC/Ext/T", time);
    messages += 2;
  }
  const int rc = lo_send_bundle(static_cast<lo_address>(address_), bundle);
  lo_bundle_free_recursive(bundle);
  ++summary_.frames;
  if (rc < 0) {
    ++summary_.failed_sends;
    const char* err = lo_address_errstr(static_cast<lo_address>(address_));
    summary_.last_error = err ? err : "send failed";
    return false;
  }
  summary_.messages += messages;
  return true;
}

}  // namespace facecap
