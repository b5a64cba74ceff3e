// The face model: a triangle mesh (OpenMesh) with per-vertex jaw weights, named landmarks, the
// muscle rig (muscles, jaw hinge, gaze, eyeballs and their lids, marker vertices) and its DOF set.
// method.md §0 (frames and units), §3 (jaw, eyes and eyelids).
//
// Model space: x toward the image right (the "left" of names is the −x side, as in GeoFace),
// y up, z out of the face toward the viewer; units are the face's own (`units`, `mm_per_unit`).
#pragma once

#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>

#include <Eigen/Core>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "muscle/muscle.h"

namespace facecap {

struct FaceMeshTraits : public OpenMesh::DefaultTraits {
  using Point = OpenMesh::Vec3d;
  using Normal = OpenMesh::Vec3d;
  VertexAttributes(OpenMesh::Attributes::Normal | OpenMesh::Attributes::Color);
};
using FaceMesh = OpenMesh::TriMesh_ArrayKernelT<FaceMeshTraits>;

// Jaw hinge: unit axis through the pivot; p_θ = r + Rot(a, w·θ)(p₀ − r), θ in [min, max].
struct Jaw {
  Eigen::Vector3d pivot = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitX();
  double min_rad = 0.0;
  double max_rad = 0.5;
};

// Gaze limits (radians); yaw turns about +y, pitch about +x, at each eye centre.
struct GazeLimits {
  double yaw_min_rad = -0.6;
  double yaw_max_rad = 0.6;
  double pitch_min_rad = -0.4;
  double pitch_max_rad = 0.4;
};

// An eye's lids (method.md §3 "Eyelids"): the mesh vertices of the middle of the upper lid's
// margin, the middle of the lower lid's margin and the inner and outer corners of the eye. An
// eye with a valid lid gets a blink DOF; −1 everywhere is no lid. The lids follow the eye's
// vertical turn by the shares `upper_follow` and `lower_follow` (a real upper lid keeps its place
// over the iris as the eye looks up or down; the lower lid moves about a third as far).
struct EyeLidSpec {
  int upper = -1, lower = -1, inner = -1, outer = -1;
  double upper_follow = 0.9, lower_follow = 0.3;
  // How far past the lower margin the shut upper lid turns (degrees, [0, 30]): for a mesh whose
  // margins, turned onto each other in the middle, still leave a gap toward the corners.
  double shut_past_deg = 0.0;
  bool valid() const { return upper >= 0 && lower >= 0 && inner >= 0 && outer >= 0; }
};

// An eyeball, generated as a sphere looking along +z (sclera, iris, pupil), and its lids.
struct EyeSpec {
  std::string name;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double radius = 12.0;
  double iris_radius = 5.8;
  double pupil_radius = 2.4;
  Eigen::Vector3f iris_colour = Eigen::Vector3f(0.30f, 0.45f, 0.60f);
  EyeLidSpec lid;
};

// The blink DOF's name of the eye named `eye_name`: `blink_L` for "left", `blink_R` for "right",
// else `blink_<name>`.
std::string LidDofName(const std::string& eye_name);

enum class MarkerRole { kAnchor, kExpression };

// A marker sticker: the mesh vertex it sits on and its role in the head frame (method.md §5–6).
struct MarkerSpec {
  std::string name;
  int vertex = -1;
  MarkerRole role = MarkerRole::kExpression;
};

// What a muscles file holds (docs/formats.md, "facecap.muscles"): the animator's tuning.
struct MuscleRig {
  std::vector<Muscle> muscles;
  Jaw jaw;
  GazeLimits gaze;
  std::vector<EyeSpec> eyes;
  std::vector<MarkerSpec> markers;

  // Throws InputError on a bad muscle, a duplicate name, or a marker or lid vertex outside the mesh.
  void Validate(int vertex_count) const;
  int MuscleIndex(const std::string& name) const;  // −1 when absent
};

enum class DofType { kLinear, kEllipsoid, kJaw, kGaze, kLid };
std::string_view DofTypeName(DofType type);

struct Dof {
  std::string name;
  DofType type = DofType::kLinear;
  double min = 0.0;
  double max = 1.0;
};

class FaceModel {
 public:
  std::string name;
  std::string units = "mm";
  double mm_per_unit = 1.0;
  Eigen::Vector3f skin_colour = Eigen::Vector3f(0.87f, 0.70f, 0.60f);

  // Neutral geometry. `mesh` is the OpenMesh form (I/O, topology); `neutral` and `triangles` are
  // the same data laid out for the forward model. SetMesh() keeps them in step.
  FaceMesh mesh;
  Eigen::Matrix3Xd neutral;
  std::vector<Eigen::Vector3i> triangles;

  std::vector<double> jaw_weights;  // one per vertex, in [0, 1]
  std::map<std::string, int> landmarks;
  MuscleRig rig;

  // Where the face was loaded from (to save tuning next to it); empty for built faces.
  std::filesystem::path source_dir;

  // Replaces the geometry; jaw weights are reset to 0 if their count no longer matches.
  void SetMesh(const FaceMesh& new_mesh);
  int VertexCount() const { return static_cast<int>(neutral.cols()); }
  int TriangleCount() const { return static_cast<int>(triangles.size()); }

  // DOF vector layout (docs/formats.md): muscles in rig order, then `jaw`, then `gaze_yaw`,
  // `gaze_pitch` when the face has eyes, then one blink per eye with a lid (`blink_L`,
  // `blink_R`, in eye order; 0 open, 1 closed).
  int DofCount() const;
  int JawDof() const { return static_cast<int>(rig.muscles.size()); }
  int GazeYawDof() const { return HasGaze() ? JawDof() + 1 : -1; }
  int GazePitchDof() const { return HasGaze() ? JawDof() + 2 : -1; }
  bool HasGaze() const { return !rig.eyes.empty(); }
  // The blink DOF of eye `eye`; −1 when that eye has no lid (or there is no such eye).
  int LidDof(int eye) const;
  bool HasLids() const { return LidCount() > 0; }
  int LidCount() const;  // eyes with a lid
  std::vector<Dof> Dofs() const;
  std::vector<std::string> DofNames() const;
  int DofIndex(const std::string& name) const;  // −1 when absent
  Eigen::VectorXd NeutralDofs() const;          // zeros (clamped into bounds)
  Eigen::VectorXd ClampDofs(const Eigen::VectorXd& dofs) const;

  // Throws InputError when counts disagree or values are out of range.
  void Validate() const;
};

// The face with every triangle split into four at its edge midpoints, `steps` times (vertices
// ≈ ×4 per step). The surface is unchanged (linear split, no smoothing), the original vertices
// keep their indices (so markers and landmarks stay bound), new vertices take the mean jaw weight
// of their edge and the muscles are geometric, so the forward model moves every original vertex
// exactly as on the coarse face. Triangle i (a, b, c) becomes 4i…4i+3: (a, ab, ca), (ab, b, bc),
// (ca, bc, c), (ab, bc, ca). Used for the vertex-count axis of the scaling benchmark.
// Hand-written: OpenMesh's uniform subdividers smooth (Loop) or drop the original vertices
// (MidpointT). Throws InputError for steps outside [0, 4].
FaceModel SubdivideFace(const FaceModel& face, int steps);

// Whether the triangle mesh is closed (every edge shared by exactly two triangles), consistently
// wound (the two run along the edge in opposite directions) and wound outward (positive enclosed
// volume). Then a viewer outside it never sees a back face and may cull them. Hand-written: a
// directed-edge count is all it takes, and OpenMesh refuses inconsistent meshes on load.
bool IsClosedOutward(const Eigen::Matrix3Xd& positions, const std::vector<Eigen::Vector3i>& triangles);

}  // namespace facecap
