// The face and a performance as a binary glTF 2.0 file (.glb), for Blender and other DCC tools.
//
// What the file holds (docs/formats.md, "glTF export"):
//   - the face mesh (POSITION, NORMAL, indices) in metres (model units × mm_per_unit / 1000);
//   - one morph target per muscle DOF: the displacement at full contraction (k = max) and at the
//     neutral jaw, so the morph weight is k / max. The forward model (deformer.h) is exactly
//     linear in the contractions at a fixed jaw angle, so at jaw 0 the glTF pose equals the
//     deformer's up to float rounding;
//   - one morph target per blink DOF after them: the lid's displacement at blink 1 (weight =
//     blink). The lid turns about a hinge, so between 0 and 1 a viewer's straight-line blend
//     cuts the arc's chord (exact at 0 and 1, with the muscles relaxed);
//   - a two-joint skin: `head` (root, identity) and `jaw` (at the hinge pivot) with the face's
//     jaw weights as WEIGHTS_0 = (1 − w, w). A viewer applies morphs first and then linear-blend
//     skinning, while the deformer rotates each vertex by w·θ and evaluates the muscles at the
//     rotated positions; that difference is the linearisation error (MeasureGltfLinearisation);
//   - one mesh node per eye, placed at the eye centre, rotated for gaze;
//   - optionally the performance as one animation: morph weights, jaw rotation and eye rotations
//     over time (STEP or LINEAR samplers).
//
// No glTF writer library is packaged in Debian 12, so the GLB container (a 12-byte header, a JSON
// chunk written with nlohmann-json and a BIN chunk) is written here by hand.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "muscle/face_io.h"
#include "muscle/performance.h"
#include "muscle/script.h"

namespace facecap {

struct GltfOptions {
  bool morph_normals = true;  // NORMAL deltas in each morph target
  bool include_eyes = true;   // eye meshes and gaze rotations (when the face has eyes)
  int eye_rings = 16;
  int eye_segments = 24;
  void Check() const;  // throws InputError on values out of range
};

struct GltfSummary {
  int vertices = 0;
  int triangles = 0;
  int morph_targets = 0;
  int joints = 0;
  int eyes = 0;
  int keyframes = 0;
  double duration_s = 0.0;
  std::uintmax_t bytes = 0;
  std::string Report() const;  // one line
};

// Writes `out_glb` atomically. `performance` may be null (no animation). Throws InputError on a
// face without a mesh, a performance that does not fit the face, or an unwritable path.
GltfSummary ExportGltf(const LoadedFace& loaded, const Performance* performance, const std::filesystem::path& out_glb,
                       const GltfOptions& options = {});

// The GLB as bytes (what ExportGltf writes).
std::vector<std::uint8_t> BuildGlb(const FaceModel& face, const Performance* performance, const GltfOptions& options,
                                   GltfSummary* summary = nullptr);

// A parsed GLB container: the JSON chunk and the BIN chunk. Throws InputError on a malformed
// header, chunk or JSON (used by the tests and to read facecap's own files back).
// NOLINTNEXTLINE(bugprone-exception-escape): nlohmann::json's destructor, seen as able to throw.
struct Glb {
  nlohmann::json json;
  std::vector<std::uint8_t> bin;
};
Glb ParseGlb(const std::vector<std::uint8_t>& bytes, const std::string& source);
Glb ReadGlb(const std::filesystem::path& path);

// One morph target of the exported face mesh, in target order (docs/formats.md): each muscle
// (weight k / max), each blink (weight b), the lids' following of the gaze looking up and down
// with the eyes open (weight ψ / ψ_max, or ψ / ψ_min, where positive), and per eye what following
// changes once that eye is shut (weight b times the former). Its weight at `dofs` is
// (dof ≥ 0 ? dofs[dof] / full : 1) · (pitch ≥ 0 ? max(0, dofs[pitch] / pitch_full) : 1).
struct MorphChannel {
  std::string name;
  int dof = -1;
  double full = 1.0;
  int pitch = -1;
  double pitch_full = 1.0;
  double Weight(const Eigen::VectorXd& dofs) const;
};
std::vector<MorphChannel> MorphChannels(const FaceModel& face);

// What a glTF viewer shows for `dofs` given the exported rig, in model units: morph targets
// (MorphChannel's weights) then linear-blend skinning of the jaw joint; skin vertices only.
class GltfPoseModel {
 public:
  explicit GltfPoseModel(const FaceModel& face);
  void Pose(const Eigen::VectorXd& dofs, Eigen::Matrix3Xd* positions) const;

 private:
  const FaceModel* face_;
  std::vector<MorphChannel> channels_;     // one per morph target
  std::vector<Eigen::Matrix3Xd> targets_;  // each target's displacement at weight 1
};

// The worst distance (mm) between GltfPoseModel and FaceDeformer over the face's presets, and
// which preset gave it.
struct LinearisationError {
  double max_mm = 0.0;
  double rms_mm = 0.0;
  std::string worst_preset;
  // The part due to skinning alone: the same presets with every muscle at 0 (the blend of
  // positions versus the deformer's rotation by w·θ).
  double jaw_only_max_mm = 0.0;
};
LinearisationError MeasureGltfLinearisation(const LoadedFace& loaded);

}  // namespace facecap
