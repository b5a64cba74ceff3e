// Personalised faces (method.md §7 use b): an RBF fitted from landmark vertices of a generic
// face to a subject's matching 3-D landmarks (from a scan with picked landmarks, or from the
// neutral markers) maps every vertex, muscle point, eye centre and the jaw pivot onto the
// subject, keeping the generic topology and muscles.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "muscle/face_model.h"
#include "rbf/rbf.h"

namespace facecap {

struct PersonaliseSummary {
  RbfFitSummary fit;
  int landmarks = 0;
  double mean_scale = 1.0;  // mean local scale of the map (subject units per model unit)
  std::string BriefReport() const;
};

// `landmark_vertices[i]` of `generic` goes to `subject_landmarks.col(i)` (subject units, e.g.
// mm). The result is in the subject's units (`units`, `mm_per_unit` as given). Directions and
// sizes (muscle zones, ellipsoid axes, eye radii, jaw axis) follow the map's local Jacobian.
// Throws InputError for fewer than 4 landmarks, bad indices, or a degenerate landmark set.
FaceModel PersonaliseFace(const FaceModel& generic, const std::vector<int>& landmark_vertices,
                          const Eigen::Matrix3Xd& subject_landmarks, const std::string& units, double mm_per_unit,
                          const RbfOptions& options = {}, PersonaliseSummary* summary = nullptr);

// Resolves names (face landmarks or marker names) to vertices; throws naming an unknown one.
std::vector<int> ResolveLandmarkNames(const FaceModel& face, const std::vector<std::string>& names);

}  // namespace facecap
