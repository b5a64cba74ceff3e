// Two IEEE-1394 (IIDC) cameras through libdc1394 as one stereo source: 640×480 YUV422 (IIDC
// byte order, i.e. UYVY) at a fixed IIDC rate, ISO speed 400 (or 800 in 1394b mode), manual
// exposure and white balance where the camera allows, one capture thread per camera, frames
// paired by timestamp (PairedStereoSource).
//
// Timestamps: libdc1394 stamps each frame (dc1394video_frame_t.timestamp, µs) when its last
// isochronous packet is received; both cameras on one bus share the bus cycle clock and the same
// host clock, so left/right skew is the cameras' real offset, not thread scheduling. The 1394
// frame carries no counter: `sequence` counts frames, advanced across timestamp gaps so that
// drops show as sequence gaps as with V4L2.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "capture/internal/dc1394_ops.h"
#include "capture/internal/paired_stereo_source.h"

namespace facecap {

struct Dc1394CameraId {
  std::uint64_t guid = 0;
  int unit = 0;
  std::string vendor;
  std::string model;
};

// Cameras on the bus. Throws CaptureError kNoDevice when there is no 1394 subsystem at all.
std::vector<Dc1394CameraId> EnumerateDc1394Cameras(Dc1394Ops& ops = SystemDc1394Ops());

struct Dc1394Options {
  std::uint64_t left_guid = 0;   // 0: the first camera found
  std::uint64_t right_guid = 0;  // 0: the first camera found that is not the left one
  double fps = 30.0;             // one of the IIDC rates 1.875 … 240
  int iso_speed_mbps = 400;      // 100, 200, 400, 800 (800 switches to 1394b operation)
  std::uint32_t dma_buffers = 8;
  bool manual_exposure = true;
  bool manual_white_balance = true;
  void Check() const;  // throws InputError naming the field
};

// Nothing is opened until Start(). `ops` must outlive the source.
std::unique_ptr<StereoSource> MakeDc1394StereoSource(const Dc1394Options& options = {},
                                                     const PairedStereoSource::Options& pairing_options = {},
                                                     Dc1394Ops& ops = SystemDc1394Ops());

}  // namespace facecap
