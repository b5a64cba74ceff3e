// Listing V4L2 video devices and what they can deliver (VIDIOC_QUERYCAP, VIDIOC_ENUM_FMT,
// VIDIOC_ENUM_FRAMESIZES, VIDIOC_ENUM_FRAMEINTERVALS), for device pickers and for the format
// negotiation of V4l2Camera.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "capture/internal/v4l2_device_ops.h"

namespace facecap {

struct V4l2FrameSize {
  int width = 0;
  int height = 0;
  std::vector<double> fps;  // discrete rates offered at this size (empty when not enumerable)
};

struct V4l2FormatInfo {
  std::uint32_t fourcc = 0;
  std::string name;         // "YUYV", "MJPG"
  std::string description;  // the driver's text
  bool compressed = false;
  // Discrete sizes. A stepwise/continuous range is stored as its minimum and maximum sizes with
  // `stepwise` set.
  std::vector<V4l2FrameSize> sizes;
  bool stepwise = false;
  bool Offers(int width, int height) const;
};

struct V4l2DeviceInfo {
  std::string path;
  std::string card;
  std::string driver;
  std::string bus;
  bool can_capture = false;  // video capture + streaming I/O
  std::vector<V4l2FormatInfo> formats;
  std::string error;  // why the device could not be queried (busy, no permission), else empty
};

// "YUYV" for V4L2_PIX_FMT_YUYV, etc.
std::string FourccName(std::uint32_t fourcc);

// Every /dev/video* node with its formats. Never throws for one bad device: its `error` says why.
std::vector<V4l2DeviceInfo> EnumerateV4l2Devices(V4l2DeviceOps& ops = SystemV4l2Ops());

// The capture formats of an open device, with sizes and rates (one format's sizes may be empty
// if the driver does not enumerate them).
std::vector<V4l2FormatInfo> QueryV4l2Formats(V4l2DeviceOps& ops, int fd);

}  // namespace facecap
