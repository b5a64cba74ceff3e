// Unreal Engine's Live Link Face source: the UDP packet Epic's Live Link Face iPhone app sends
// (to port 11111 by default), so that Unreal receives facecap as it would an iPhone
// (docs/formats.md, "Live Link Face"). All numbers big-endian:
//   uint8   version (6)
//   int32   length, then that many bytes: the device id (a UUID as text)
//   int32   length, then the subject name (UTF-8)
//   int32   frame number, float32 sub-frame, int32 rate numerator, int32 rate denominator
//   uint8   value count (61)
//   61 × float32: the 52 ARKit blendshapes in ARKit's order (ArkitBlendshapeNames), then head
//           yaw, pitch, roll, left eye yaw, pitch, roll, right eye yaw, pitch, roll (radians)
// Written from that layout (read in public decoders of the app's packets; no code taken). Send-
// only: a connected UDP socket, never bound for listening.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "stream/blend_map.h"
#include "stream/osc_streamer.h"

namespace facecap {

class FaceModel;

struct LiveLinkFaceFrame {
  static constexpr int kValues = 61;
  std::string device_id;
  std::string subject;
  std::int32_t frame = 0;
  float sub_frame = 0.0f;  // the fraction of a frame past `frame`
  std::int32_t rate_numerator = 30, rate_denominator = 1;
  std::array<float, kValues> values{};
};

// "HOST[:PORT]" (port 11111, the app's, when left out; [IPv6]:PORT), resolved.
OscDestination ParseLiveLinkDestination(const std::string& text);

// The packet's bytes; InputError for names longer than the packet allows.
std::vector<std::uint8_t> EncodeLiveLinkFace(const LiveLinkFaceFrame& frame);

struct LiveLinkFaceOptions {
  OscDestination to;  // HOST:PORT (ParseOscDestination; the app's port is 11111)
  std::string subject = "facecap";
  double fps = 30.0;         // the frame rate the frame numbers count, from the first frame (rounded to a whole number)
  double max_rate_hz = 0.0;  // as OscStreamOptions::max_rate_hz
  void Check() const;        // InputError naming the option
};

class LiveLinkFaceSender {
 public:
  // `face` must outlive the sender; `blend_map` must map onto ARKit names.
  LiveLinkFaceSender(const FaceModel* face, const LiveLinkFaceOptions& options, const BlendMap& blend_map);
  ~LiveLinkFaceSender();
  LiveLinkFaceSender(const LiveLinkFaceSender&) = delete;
  LiveLinkFaceSender& operator=(const LiveLinkFaceSender&) = delete;

  // The frame's packet: the ARKit weights of `dofs`; the head's turn from its rest pose (the
  // first pose given) as yaw, pitch and roll (yaw > 0 turns the face toward the image's right,
  // pitch > 0 up, roll > 0 tips the top of the head toward the image's left: the VMC stream's
  // mirror); both eyes from the gaze (yaw > 0 toward the image's right, pitch > 0 up, roll 0).
  // Without a pose the head angles are 0.
  LiveLinkFaceFrame Frame(double time_s, const Eigen::VectorXd& dofs, const Eigen::Isometry3d* world_from_head);
  // Sends it; a failed send is counted, not thrown (returns false, as for a frame the rate
  // leaves out).
  bool SendFrame(double time_s, const Eigen::VectorXd& dofs, const Eigen::Isometry3d* world_from_head = nullptr);
  const OscStreamSummary& summary() const { return summary_; }
  const std::string& device_id() const { return device_id_; }

 private:
  const FaceModel* face_;
  LiveLinkFaceOptions options_;
  BoundBlendMap bound_;
  std::vector<int> arkit_index_;  // per ARKit name, its index among bound_.blendshapes()
  std::string device_id_;
  int socket_ = -1;
  StreamPacing pacing_;
  std::optional<double> first_time_s_;
  OscStreamSummary summary_;
};

}  // namespace facecap
