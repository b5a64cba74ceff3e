// A synthetic performer whose face is not the solver's (`synth --performer random|FILE`).
//
// The self performer renders the solver's own mesh, muscles and marker vertices, so solving it
// only inverts the model. A variation gives the performer a face of its own, drawn from a seed:
//  - head proportions: the neutral mesh scaled about the markers' centre by a few per cent per
//    axis, with a mild left/right asymmetry (x' = x · (1 + a · tanh(x / 20 mm)));
//  - muscles: each origin, insertion or centre moved with the morph and then by a few mm of its
//    own (a mirrored pair moves independently), the jaw pivot and the eyes with the morph;
//  - strengths: each muscle contracts 0.5–1.5× the intended amount, the jaw 0.85–1.15× (the
//    performer's DOF bounds widen to match);
//  - skin motion no muscle of the solver makes: smooth Gaussian bumps of skin displacement
//    (15–25 mm wide, up to 2 mm), each following one DOF's intended activation.
// Truth stays exact: the renderer deforms and draws this face, so the true markers and surface
// are the performer's own; dofs_truth.csv keeps the intended DOFs, whose apexes are the presets.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "muscle/face_model.h"
#include "util/json_util.h"

namespace facecap {

struct PerformerVariation {
  std::uint64_t seed = 0;
  Eigen::Vector3d scale = Eigen::Vector3d::Ones();  // per model axis, about the markers' centre
  double asymmetry = 0.0;                           // a in x' = x · (1 + a · tanh(x / 20 mm))
  struct MuscleChange {
    std::string name;
    Eigen::Vector3d offset_mm = Eigen::Vector3d::Zero();  // moves origin and insertion, or centre
    double strength = 1.0;
  };
  std::vector<MuscleChange> muscles;  // one per muscle of the face, by name
  double jaw_strength = 1.0;
  struct SkinBump {
    Eigen::Vector3d centre_mm = Eigen::Vector3d::Zero();     // on the performer's neutral face (head frame)
    double radius_mm = 20.0;                                 // Gaussian σ
    Eigen::Vector3d amplitude_mm = Eigen::Vector3d::Zero();  // at full activation of `dof`
    std::string dof;
  };
  std::vector<SkinBump> skin;

  // A variation drawn from `seed` for `face` (deterministic).
  static PerformerVariation Random(const FaceModel& face, std::uint64_t seed);

  // The performer's face: `face` morphed, its muscles moved and its DOF bounds widened by the
  // strengths. Throws InputError for a variation naming a muscle the face lacks.
  FaceModel Apply(const FaceModel& face) const;
  // The DOFs that deform the performer's face for the intended `dofs` (the face's DOF order).
  Eigen::VectorXd DrivenDofs(const FaceModel& face, const Eigen::VectorXd& dofs) const;
  // Adds the skin bumps for the intended `dofs` to `positions` (3 × V, model units) of
  // `performer_face` (the face Apply made).
  void AddSkinMotion(const FaceModel& performer_face, const Eigen::VectorXd& dofs, Eigen::Matrix3Xd* positions) const;

  // docs/formats.md "Synthetic performer": {"format": "facecap.synth_performer", "version": 1, …}
  Json ToJson() const;
  static PerformerVariation FromJson(const std::string& text, const std::string& source);
  static PerformerVariation Load(const std::filesystem::path& path);
  void Save(const std::filesystem::path& path) const;
};

}  // namespace facecap
