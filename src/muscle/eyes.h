// Eyeball meshes generated from an EyeSpec: a UV sphere looking along +z with white sclera, a
// coloured iris and a black pupil as vertex colours (method.md §3: eyes rotate about their
// centres by the gaze).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "muscle/face_model.h"

namespace facecap {

class FaceDeformer;

struct EyeMesh {
  Eigen::Matrix3Xd positions;  // model space, neutral gaze
  Eigen::Matrix3Xd normals;
  Eigen::Matrix3Xf colours;  // linear RGB in [0, 1]
  std::vector<Eigen::Vector3i> triangles;
};

EyeMesh MakeEyeMesh(const EyeSpec& eye, int rings = 24, int segments = 32);

// What a camera straight in front of the face (looking along −z) sees of eye `eye`'s pupil with
// the lids open (blink 0) and following the gaze (yaw, pitch in radians, the face's convention):
// the projected area of the pupil's upper half (above its centre's row) that no skin of the
// deformed face hides, over half the pupil's frontal area. 1 for a pupil looking straight ahead
// clear of the lids; less as it turns (foreshortening) and as a lid's arch comes over it toward
// the eye's corners. The eye tracker reads a view's closure against this open share at the
// measured gaze (docs/method.md "Gaze from the images"). Rays are cast by hand (Möller–Trumbore)
// against the skin triangles near the eye: no library here does it for a mesh this small.
// `blink` closes the lids that far instead (1: shut, and nothing of the pupil shows).
double OpenPupilUpperShare(const FaceDeformer& deformer, int eye, double yaw, double pitch, double blink = 0.0);
// The same on a grid: element [p · yaws.size() + y] is the share at (yaws[y], pitches[p]).
std::vector<double> OpenPupilUpperShares(const FaceDeformer& deformer, int eye, const std::vector<double>& yaws,
                                         const std::vector<double>& pitches, double blink = 0.0);

}  // namespace facecap
