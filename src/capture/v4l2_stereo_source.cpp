#include "capture/v4l2_stereo_source.h"

namespace facecap {

std::unique_ptr<StereoSource> MakeV4l2StereoSource(const std::string& left_device, const std::string& right_device,
                                                   const V4l2Camera::Options& camera_options,
                                                   const PairedStereoSource::Options& pairing_options,
                                                   V4l2DeviceOps& ops) {
  if (left_device == right_device) {
    throw InputError("V4L2 stereo source: left and right are the same device " + left_device + "; name two cameras");
  }
  PairedStereoSource::Options options = pairing_options;
  options.pairing.period_ns = static_cast<std::int64_t>(1e9 / camera_options.fps);
  return std::make_unique<PairedStereoSource>(std::make_unique<V4l2Camera>(left_device, camera_options, ops),
                                              std::make_unique<V4l2Camera>(right_device, camera_options, ops), options,
                                              "v4l2");
}

}  // namespace facecap
