// Two V4L2 cameras as one stereo source: one capture thread per camera, frames paired by
// nearest driver timestamp within half a frame period (PairedStereoSource + FramePairer).
#pragma once

#include <memory>
#include <string>

#include "capture/internal/paired_stereo_source.h"
#include "capture/v4l2_camera.h"

namespace facecap {

// Nothing is opened until Start(). `ops` must outlive the source.
std::unique_ptr<StereoSource> MakeV4l2StereoSource(const std::string& left_device, const std::string& right_device,
                                                   const V4l2Camera::Options& camera_options = {},
                                                   const PairedStereoSource::Options& pairing_options = {},
                                                   V4l2DeviceOps& ops = SystemV4l2Ops());

}  // namespace facecap
