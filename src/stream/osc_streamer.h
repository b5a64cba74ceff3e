// Live DOF streaming over OSC (UDP) with liblo: one OSC bundle per frame, time-tagged, holding
//   /facecap/dof ,sf NAME VALUE                 one per face DOF (facecap's own addresses), and
//   /VMC/Ext/Blend/Val ,sf NAME WEIGHT           one per ARKit blendshape (BlendMap), then
//   /VMC/Ext/Blend/Apply                         (the VMC protocol's blendshape messages),
// so that avatar tools that speak VMC can be driven. Send-only: the streamer never reads from
// or binds a listening socket (the kernel gives the UDP socket an ephemeral source port).
// docs/formats.md, "OSC stream".
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "stream/blend_map.h"

namespace facecap {

// "HOST:PORT" (host name, IPv4 address or [IPv6]:PORT); throws InputError on a bad form, a port
// outside 1..65535 or a host that does not resolve.
struct OscDestination {
  std::string host;
  int port = 0;
};
OscDestination ParseOscDestination(const std::string& text);

// An OSC/NTP time tag: seconds since 1900-01-01 and a 2^-32 fraction.
struct OscTimetag {
  std::uint32_t sec = 0;
  std::uint32_t frac = 0;
  double Seconds() const { return sec + frac / 4294967296.0; }
};

struct OscStreamOptions {
  OscDestination to;
  bool facecap_dofs = true;  // /facecap/dof messages
  bool vmc = false;          // /VMC/Ext/Blend/Val + /Apply (needs a blend map)
  void Check() const;        // throws InputError
};

struct OscStreamSummary {
  long frames = 0;
  long messages = 0;
  long failed_sends = 0;
  std::string last_error;
  std::string Report() const;
};

class OscStreamer {
 public:
  // `face` must outlive the streamer (not owned). `blend_map` is required when options.vmc.
  OscStreamer(const FaceModel* face, const OscStreamOptions& options,
              const BlendMap* blend_map = nullptr);
  ~OscStreamer();
  OscStreamer(const OscStreamer&) = delete;
  OscStreamer& operator=(const OscStreamer&) = delete;

  // Sends one bundle for the full face DOF vector `dofs` at performance time `time_s`. The time
  // tag is the wall clock at the first frame plus (time_s − first time_s), so a receiver sees the
  // performance's own timing. A failed send (no route, ICMP refusal) is counted, not thrown, so
  // that a capture is never stopped by the network; returns whether it was sent.
  bool SendFrame(double time_s, const Eigen::VectorXd& dofs);

  const OscStreamSummary& summary() const { return summary_; }
  const BoundBlendMap* blend_map() const { return bound_.get(); }
  // The time tag of the first frame (zero before it).
  OscTimetag start_timetag() const { return start_; }

 private:
  const FaceModel* face_;
  OscStreamOptions options_;
  std::unique_ptr<BoundBlendMap> bound_;
  std::vector<std::string> dof_names_;
  void* address_ = nullptr;  // lo_address (liblo types stay out of this header)
  std::optional<double> first_time_s_;
  OscTimetag start_;
  OscStreamSummary summary_;
};

}  // namespace facecap
