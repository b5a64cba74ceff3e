// Live streaming over OSC (UDP) with liblo: one OSC bundle per frame, time-tagged, holding
//   /facecap/dof ,sf NAME VALUE                 one per face DOF (facecap's own addresses),
//   /facecap/head ,fffffff X Y Z QX QY QZ QW     the head frame in the rig (world_from_head: mm,
//                                                the left camera's frame; a unit quaternion),
// and with VMC (the Virtual Motion Capture protocol, for avatar tools):
//   /VMC/Ext/Blend/Val ,sf NAME WEIGHT           one per ARKit blendshape (BlendMap),
//   /VMC/Ext/Blend/Apply
//   /VMC/Ext/Root/Pos ,sfffffff root P Q          the head's displacement from its rest pose
//   /VMC/Ext/Bone/Pos ,sfffffff Head P Q          the head's rotation from its rest pose
//   /VMC/Ext/Bone/Pos ,sfffffff LeftEye|RightEye P Q   the gaze (both eyes alike)
//   /VMC/Ext/OK ,i 1                             the avatar is tracked
//   /VMC/Ext/T ,f SECONDS                        time since the first frame
// VMC poses are in Unity's axes and metres, and mirror the performer as a webcam preview does
// (facecap's "left" is the image's left, and so is the avatar's): x = the camera's x, y up, z
// toward the camera; bone positions are 0 (the avatar keeps its own bone offsets). The rest pose
// is the first head pose streamed (the neutral capture's, for a pipeline). Send-only: the
// streamer never reads from or binds a listening socket (the kernel gives the UDP socket an
// ephemeral source port). docs/formats.md, "OSC stream".
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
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
// `what` names the destination in messages ("OSC destination", "Live Link destination").
OscDestination ParseOscDestination(const std::string& text, const std::string& what = "OSC destination");

// An OSC/NTP time tag: seconds since 1900-01-01 and a 2^-32 fraction.
struct OscTimetag {
  std::uint32_t sec = 0;
  std::uint32_t frac = 0;
  double Seconds() const { return sec + frac / 4294967296.0; }
};

struct OscStreamOptions {
  OscDestination to;
  bool facecap_dofs = true;  // /facecap/dof messages
  bool vmc = false;          // the VMC messages (needs a blend map)
  // At most this many bundles per second of the performance's time (0: every frame); a frame
  // sooner than 1 / max_rate_hz after the last one sent is skipped.
  double max_rate_hz = 0.0;
  void Check() const;  // throws InputError
};

struct OscStreamSummary {
  long frames = 0;
  long messages = 0;
  long failed_sends = 0;
  long skipped = 0;  // frames left out by max_rate_hz
  std::string last_error;
  std::string Report() const;
};

// What the OSC and the Live Link streams share per frame: the rate's choice of frames, and the
// head's motion from its rest pose (the first pose seen) in the mirrored Unity axes of the
// header's comment (camera (x, y, z) → (x, −y, −z)).
class StreamPacing {
 public:
  explicit StreamPacing(double max_rate_hz = 0.0) : max_rate_hz_(max_rate_hz) {}
  // False for a frame sooner than 1 / max_rate_hz after the last one let through (0: none).
  bool Admit(double time_s);
  // The turn (rotation) and the displacement (m) of `world_from_head` from the rest pose.
  void FromRest(const Eigen::Isometry3d& world_from_head, Eigen::Matrix3d* turn, Eigen::Vector3d* moved_m);

 private:
  double max_rate_hz_;
  std::optional<double> last_s_;
  std::optional<Eigen::Isometry3d> rest_;
};

class OscStreamer {
 public:
  // `face` must outlive the streamer (not owned). `blend_map` is required when options.vmc.
  OscStreamer(const FaceModel* face, const OscStreamOptions& options, const BlendMap* blend_map = nullptr);
  ~OscStreamer();
  OscStreamer(const OscStreamer&) = delete;
  OscStreamer& operator=(const OscStreamer&) = delete;

  // Sends one bundle for the full face DOF vector `dofs` at performance time `time_s`, with the
  // head's pose when `world_from_head` is given (a pipeline's solved frame; null for a script or
  // sliders). The time tag is the wall clock at the first frame plus (time_s − first time_s), so
  // a receiver sees the performance's own timing. A failed send (no route, ICMP refusal) is
  // counted, not thrown, so that a capture is never stopped by the network; returns whether it
  // was sent (false too for a frame max_rate_hz leaves out).
  bool SendFrame(double time_s, const Eigen::VectorXd& dofs, const Eigen::Isometry3d* world_from_head = nullptr);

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
  StreamPacing pacing_;
  OscTimetag start_;
  OscStreamSummary summary_;
};

}  // namespace facecap
