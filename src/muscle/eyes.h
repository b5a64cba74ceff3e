// Eyeball meshes generated from an EyeSpec: a UV sphere looking along +z with white sclera, a
// coloured iris and a black pupil as vertex colours (method.md §3: eyes rotate about their
// centres by the gaze).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "muscle/face_model.h"

namespace facecap {

struct EyeMesh {
  Eigen::Matrix3Xd positions;  // model space, neutral gaze
  Eigen::Matrix3Xd normals;
  Eigen::Matrix3Xf colours;  // linear RGB in [0, 1]
  std::vector<Eigen::Vector3i> triangles;
};

EyeMesh MakeEyeMesh(const EyeSpec& eye, int rings = 24, int segments = 32);

}  // namespace facecap
