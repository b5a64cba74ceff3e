#include "muscle/eyes.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "muscle/deformer.h"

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

namespace {

// Whether the ray o + t·d, t > 0, meets triangle (a, b, c) (Möller–Trumbore).
bool RayHitsTriangle(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& a,
                     const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d e1 = b - a, e2 = c - a;
  const Eigen::Vector3d h = d.cross(e2);
  const double det = e1.dot(h);
  if (std::abs(det) < 1e-12) return false;
  const Eigen::Vector3d s = o - a;
  const double u = s.dot(h) / det;
  if (u < 0.0 || u > 1.0) return false;
  const Eigen::Vector3d q = s.cross(e1);
  const double v = d.dot(q) / det;
  if (v < 0.0 || u + v > 1.0) return false;
  return e2.dot(q) / det > 0.0;
}

}  // namespace

double OpenPupilUpperShare(const FaceDeformer& deformer, int eye, double yaw, double pitch, double blink) {
  return OpenPupilUpperShares(deformer, eye, {yaw}, {pitch}, blink).front();
}

std::vector<double> OpenPupilUpperShares(const FaceDeformer& deformer, int eye, const std::vector<double>& yaws,
                                         const std::vector<double>& pitches, double blink) {
  const FaceModel& face = deformer.face();
  std::vector<double> out(yaws.size() * pitches.size(), 1.0);
  if (!face.HasGaze() || eye < 0 || eye >= static_cast<int>(face.rig.eyes.size())) return out;
  const EyeSpec& spec = face.rig.eyes[static_cast<size_t>(eye)];
  // The skin that can stand between the pupil and the camera: triangles with a corner within two
  // eyeball radii of the eye's centre and in front of it (a lid turns a few millimetres).
  std::vector<int> vertices;
  std::vector<int> local(static_cast<size_t>(face.VertexCount()), -1);
  std::vector<Eigen::Vector3i> near;
  for (const Eigen::Vector3i& t : face.triangles) {
    bool close = false;
    for (int k = 0; k < 3 && !close; ++k) {
      const Eigen::Vector3d p = face.neutral.col(t[k]);
      close = (p - spec.centre).norm() < 2.0 * spec.radius && p.z() > spec.centre.z();
    }
    if (!close) continue;
    Eigen::Vector3i l;
    for (int k = 0; k < 3; ++k) {
      int& slot = local[static_cast<size_t>(t[k])];
      if (slot < 0) {
        slot = static_cast<int>(vertices.size());
        vertices.push_back(t[k]);
      }
      l[k] = slot;
    }
    near.push_back(l);
  }
  constexpr int kRings = 10, kSpokes = 36;
  const Eigen::Vector3d toward_camera = Eigen::Vector3d::UnitZ();
  Eigen::Matrix3Xd skin;
  for (size_t pi = 0; pi < pitches.size(); ++pi) {
    for (size_t yi = 0; yi < yaws.size(); ++yi) {
      Eigen::VectorXd dofs = Eigen::VectorXd::Zero(face.DofCount());
      dofs[face.GazeYawDof()] = yaws[yi];
      dofs[face.GazePitchDof()] = pitches[pi];
      if (face.LidDof(eye) >= 0) dofs[face.LidDof(eye)] = blink;
      dofs = face.ClampDofs(dofs);
      deformer.EvaluateVertices(dofs, vertices, &skin, nullptr);
      const Eigen::Vector3d gaze = deformer.EyeFromNeutral(dofs, eye).linear() * Eigen::Vector3d::UnitZ();
      const Eigen::Vector3d centre = spec.centre + spec.radius * gaze;  // the pupil's
      // The pupil's disc, in equal-area samples on the eyeball's cap about the gaze.
      const Eigen::Vector3d u = gaze.cross(Eigen::Vector3d::UnitY()).normalized();
      const Eigen::Vector3d v = u.cross(gaze);
      int upper = 0, shown = 0;
      for (int i = 0; i < kRings; ++i) {
        const double rho = spec.pupil_radius * std::sqrt((i + 0.5) / kRings);
        for (int j = 0; j < kSpokes; ++j) {
          const double a = 2.0 * std::numbers::pi * (j + 0.5) / kSpokes;
          const Eigen::Vector3d on_disc = rho * (std::cos(a) * u + std::sin(a) * v);
          const Eigen::Vector3d p = spec.centre + spec.radius * (spec.radius * gaze + on_disc).normalized();
          if (p.y() <= centre.y()) continue;
          ++upper;
          bool hidden = false;
          for (const Eigen::Vector3i& t : near) {
            const double x0 = skin(0, t[0]), x1 = skin(0, t[1]), x2 = skin(0, t[2]);
            const double y0 = skin(1, t[0]), y1 = skin(1, t[1]), y2 = skin(1, t[2]);
            if (p.x() < std::min({x0, x1, x2}) || p.x() > std::max({x0, x1, x2}) || p.y() < std::min({y0, y1, y2}) ||
                p.y() > std::max({y0, y1, y2})) {
              continue;  // the ray runs along +z: it misses a triangle whose outline does not hold p
            }
            if (RayHitsTriangle(p, toward_camera, skin.col(t[0]), skin.col(t[1]), skin.col(t[2]))) {
              hidden = true;
              break;
            }
          }
          shown += hidden ? 0 : 1;
        }
      }
      out[pi * yaws.size() + yi] = upper == 0 ? 0.0 : std::max(0.0, gaze.z()) * static_cast<double>(shown) / upper;
    }
  }
  return out;
}

}  // namespace facecap
