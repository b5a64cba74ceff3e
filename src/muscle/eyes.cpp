#include "muscle/eyes.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace facecap {

EyeMesh MakeEyeMesh(const EyeSpec& eye, int rings, int segments) {
  EyeMesh mesh;
  // Rings from the front pole (+z, the pupil) to the back pole; the polar angle of the iris and
  // pupil edges puts colour boundaries on the sphere.
  const double iris_angle = std::asin(std::min(1.0, eye.iris_radius / eye.radius));
  const double pupil_angle = std::asin(std::min(1.0, eye.pupil_radius / eye.radius));
  Eigen::Vector3f sclera(0.93f, 0.92f, 0.88f);
  Eigen::Vector3f pupil(0.03f, 0.03f, 0.04f);
  auto colour_at = [&](double polar) -> Eigen::Vector3f {
    if (polar <= pupil_angle) return pupil;
    if (polar <= iris_angle) {
      // Darker rim toward the iris edge reads as a real iris.
      const double t = (polar - pupil_angle) / (iris_angle - pupil_angle);
      return eye.iris_colour * static_cast<float>(1.0 - 0.45 * t * t);
    }
    return sclera;
  };
  auto put = [&](int i, double polar, double azimuth) {
    const Eigen::Vector3d dir(std::sin(polar) * std::cos(azimuth), std::sin(polar) * std::sin(azimuth),
                              std::cos(polar));
    mesh.positions.col(i) = eye.centre + eye.radius * dir;
    mesh.normals.col(i) = dir;
    mesh.colours.col(i) = colour_at(polar);
  };
  // Ring polar angles: 3 rings across the pupil, 5 across the iris (so both edges are crisp
  // circles), the rest evenly over the sclera to the back pole.
  std::vector<double> polar;
  for (int i = 1; i <= 3; ++i) polar.push_back(pupil_angle * i / 3.0);
  for (int i = 1; i <= 5; ++i) polar.push_back(pupil_angle + (iris_angle - pupil_angle) * i / 5.0);
  const int rest = std::max(1, rings - 1 - static_cast<int>(polar.size()));
  for (int i = 1; i <= rest; ++i) {
    polar.push_back(iris_angle + (std::numbers::pi - iris_angle) * i / (rest + 1.0));
  }
  rings = static_cast<int>(polar.size()) + 1;
  const int n = 2 + (rings - 1) * segments;
  mesh.positions.resize(3, n);
  mesh.normals.resize(3, n);
  mesh.colours.resize(3, n);
  put(0, 0.0, 0.0);
  for (int r = 0; r < rings - 1; ++r) {
    for (int s = 0; s < segments; ++s) {
      put(1 + r * segments + s, polar[r], 2.0 * std::numbers::pi * s / segments);
    }
  }
  put(n - 1, std::numbers::pi, 0.0);
  auto ring = [&](int r, int s) { return 1 + r * segments + (s % segments); };
  for (int s = 0; s < segments; ++s) mesh.triangles.emplace_back(0, ring(0, s), ring(0, s + 1));
  for (int r = 0; r + 1 < rings - 1; ++r) {
    for (int s = 0; s < segments; ++s) {
      mesh.triangles.emplace_back(ring(r, s), ring(r + 1, s), ring(r + 1, s + 1));
      mesh.triangles.emplace_back(ring(r, s), ring(r + 1, s + 1), ring(r, s + 1));
    }
  }
  for (int s = 0; s < segments; ++s) {
    mesh.triangles.emplace_back(n - 1, ring(rings - 2, s + 1), ring(rings - 2, s));
  }
  return mesh;
}

}  // namespace facecap
