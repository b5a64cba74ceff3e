// Smooth, seeded rigid head motion for the synthetic performer: small rotations and translations
// about a pivot, each a sum of three sinusoids of random period and phase whose weights sum to 1,
// so every component stays within its bound (±max_rotation_deg about each world axis, ±
// max_translation_mm along each) and is C∞ in time. Same seed → same motion.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>

namespace facecap {

struct HeadMotionOptions {
  bool enabled = true;
  double max_rotation_deg = 10.0;    // per axis (pitch about x, yaw about y, roll about z)
  double max_translation_mm = 20.0;  // per axis
  double min_period_s = 2.5;
  double max_period_s = 9.0;

  // Throws InputError on negative bounds or periods that are not 0 < min <= max.
  void Check() const;
};

class HeadMotion {
 public:
  HeadMotion(const HeadMotionOptions& options, std::uint64_t seed);

  // The motion at time t (seconds) in world-aligned axes about the origin: rotation
  // Rz(roll)·Ry(yaw)·Rx(pitch), then the translation. Identity when disabled.
  Eigen::Isometry3d MotionAt(double t_s) const;
  // The six components at t: pitch, yaw, roll (radians), tx, ty, tz (mm).
  std::array<double, 6> ComponentsAt(double t_s) const;

 private:
  struct Wave {
    double weight, omega, phase;
  };
  HeadMotionOptions options_;
  std::array<std::array<Wave, 3>, 6> waves_{};
};

}  // namespace facecap
