#include "muscle/face_model.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <utility>

#include "util/error.h"

namespace facecap {

std::string_view DofTypeName(DofType type) {
  switch (type) {
    case DofType::kLinear:
      return "linear";
    case DofType::kEllipsoid:
      return "ellipsoid";
    case DofType::kJaw:
      return "jaw";
    case DofType::kGaze:
      return "gaze";
    case DofType::kLid:
      return "lid";
  }
  return "unknown";
}

std::string LidDofName(const std::string& eye_name) {
  if (eye_name == "left") return "blink_L";
  if (eye_name == "right") return "blink_R";
  return "blink_" + eye_name;
}

void MuscleRig::Validate(int vertex_count) const {
  std::set<std::string> lid_dofs;
  for (const EyeSpec& e : eyes) {
    if (e.lid.valid() && !lid_dofs.insert(LidDofName(e.name)).second) {
      throw InputError("eye '" + e.name + "': two eyes with lids give the same blink DOF '" + LidDofName(e.name) + "'");
    }
  }
  std::set<std::string> names;
  for (const Muscle& m : muscles) {
    m.Validate();
    if (!names.insert(m.name).second) throw InputError("duplicate muscle name '" + m.name + "'");
    if (m.name == "jaw" || m.name == "gaze_yaw" || m.name == "gaze_pitch" || lid_dofs.count(m.name)) {
      throw InputError("muscle name '" + m.name + "' is reserved for a DOF");
    }
  }
  for (const Muscle& m : muscles) {
    if (!m.mirror.empty() && !names.count(m.mirror)) {
      throw InputError("muscle '" + m.name + "': mirror '" + m.mirror + "' is not a muscle");
    }
  }
  if (!(jaw.pivot.allFinite() && jaw.axis.allFinite() && std::abs(jaw.axis.norm() - 1.0) < 1e-6)) {
    throw InputError("jaw: pivot must be finite and axis a unit vector");
  }
  if (!(jaw.min_rad <= 0.0 && jaw.max_rad >= 0.0 && jaw.max_rad < 1.6)) {
    throw InputError("jaw: range must contain 0 and stay below 90 degrees");
  }
  if (!(gaze.yaw_min_rad <= 0 && gaze.yaw_max_rad >= 0 && gaze.pitch_min_rad <= 0 && gaze.pitch_max_rad >= 0)) {
    throw InputError("gaze: each range must contain 0");
  }
  for (const EyeSpec& e : eyes) {
    if (!(e.centre.allFinite() && e.radius > 0 && e.iris_radius > e.pupil_radius && e.pupil_radius > 0 &&
          e.iris_radius < e.radius)) {
      throw InputError("eye '" + e.name + "': need radius > iris_radius > pupil_radius > 0");
    }
    const EyeLidSpec& lid = e.lid;
    if (lid.upper == -1 && lid.lower == -1 && lid.inner == -1 && lid.outer == -1) continue;  // no lid
    const std::pair<const char*, int> fields[] = {
        {"upper", lid.upper}, {"lower", lid.lower}, {"inner", lid.inner}, {"outer", lid.outer}};
    for (const auto& [field, vertex] : fields) {
      if (vertex < 0 || vertex >= vertex_count) {
        throw InputError("eye '" + e.name + "': lid." + field + " vertex " + std::to_string(vertex) +
                         " is outside the mesh (" + std::to_string(vertex_count) + " vertices)");
      }
    }
    for (const auto& [field, share] :
         {std::pair{"upper_follow", lid.upper_follow}, {"lower_follow", lid.lower_follow}}) {
      if (!(share >= 0.0 && share <= 1.5)) {
        throw InputError("eye '" + e.name + "': lid." + field + " must be in [0, 1.5] (the share of the eye's " +
                         "vertical turn the lid follows; 0: it stays)");
      }
    }
    if (!(lid.shut_past_deg >= 0.0 && lid.shut_past_deg <= 30.0)) {
      throw InputError("eye '" + e.name + "': lid.shut_past_deg must be in [0, 30] (how far past the lower " +
                       "margin the shut upper lid turns)");
    }
  }
  std::set<std::string> marker_names;
  for (const MarkerSpec& mk : markers) {
    if (!marker_names.insert(mk.name).second) {
      throw InputError("duplicate marker name '" + mk.name + "'");
    }
    if (mk.vertex < 0 || mk.vertex >= vertex_count) {
      throw InputError("marker '" + mk.name + "': vertex " + std::to_string(mk.vertex) + " is outside the mesh (" +
                       std::to_string(vertex_count) + " vertices)");
    }
  }
}

int MuscleRig::MuscleIndex(const std::string& muscle_name) const {
  for (size_t i = 0; i < muscles.size(); ++i) {
    if (muscles[i].name == muscle_name) return static_cast<int>(i);
  }
  return -1;
}

void FaceModel::SetMesh(const FaceMesh& new_mesh) {
  mesh = new_mesh;
  const int n = static_cast<int>(mesh.n_vertices());
  neutral.resize(3, n);
  for (const auto vh : mesh.vertices()) {
    const auto& p = mesh.point(vh);
    neutral.col(vh.idx()) = Eigen::Vector3d(p[0], p[1], p[2]);
  }
  triangles.clear();
  triangles.reserve(mesh.n_faces());
  for (const auto fh : mesh.faces()) {
    Eigen::Vector3i tri;
    int k = 0;
    for (const auto vh : mesh.fv_range(fh)) {
      if (k < 3) tri[k] = vh.idx();
      ++k;
    }
    if (k != 3) throw InputError("face mesh: polygon with " + std::to_string(k) + " corners after triangulation");
    triangles.push_back(tri);
  }
  if (static_cast<int>(jaw_weights.size()) != n) jaw_weights.assign(n, 0.0);
}

int FaceModel::DofCount() const { return JawDof() + 1 + (HasGaze() ? 2 : 0) + LidCount(); }

int FaceModel::LidCount() const {
  int count = 0;
  for (const EyeSpec& e : rig.eyes) count += e.lid.valid() ? 1 : 0;
  return count;
}

int FaceModel::LidDof(int eye) const {
  if (eye < 0 || eye >= static_cast<int>(rig.eyes.size()) || !rig.eyes[eye].lid.valid()) return -1;
  int dof = JawDof() + 3;  // lids come after the gaze, which a face with eyes has
  for (int e = 0; e < eye; ++e) dof += rig.eyes[e].lid.valid() ? 1 : 0;
  return dof;
}

std::vector<Dof> FaceModel::Dofs() const {
  std::vector<Dof> dofs;
  for (const Muscle& m : rig.muscles) {
    dofs.push_back({m.name, m.type == MuscleType::kLinear ? DofType::kLinear : DofType::kEllipsoid, m.min, m.max});
  }
  dofs.push_back({"jaw", DofType::kJaw, rig.jaw.min_rad, rig.jaw.max_rad});
  if (HasGaze()) {
    dofs.push_back({"gaze_yaw", DofType::kGaze, rig.gaze.yaw_min_rad, rig.gaze.yaw_max_rad});
    dofs.push_back({"gaze_pitch", DofType::kGaze, rig.gaze.pitch_min_rad, rig.gaze.pitch_max_rad});
  }
  for (const EyeSpec& e : rig.eyes) {
    if (e.lid.valid()) dofs.push_back({LidDofName(e.name), DofType::kLid, 0.0, 1.0});
  }
  return dofs;
}

std::vector<std::string> FaceModel::DofNames() const {
  std::vector<std::string> names;
  for (const Dof& d : Dofs()) names.push_back(d.name);
  return names;
}

int FaceModel::DofIndex(const std::string& dof_name) const {
  if (dof_name == "jaw") return JawDof();
  if (dof_name == "gaze_yaw") return GazeYawDof();
  if (dof_name == "gaze_pitch") return GazePitchDof();
  for (int e = 0; e < static_cast<int>(rig.eyes.size()); ++e) {
    if (rig.eyes[e].lid.valid() && LidDofName(rig.eyes[e].name) == dof_name) return LidDof(e);
  }
  return rig.MuscleIndex(dof_name);
}

Eigen::VectorXd FaceModel::ClampDofs(const Eigen::VectorXd& dofs) const {
  // Hot path of the forward model and the IK: bounds are read directly, without building Dofs().
  Eigen::VectorXd out = dofs;
  const Eigen::Index muscles = static_cast<Eigen::Index>(rig.muscles.size());
  for (Eigen::Index i = 0; i < out.size() && i < muscles; ++i) {
    out[i] = std::clamp(out[i], rig.muscles[i].min, rig.muscles[i].max);
  }
  if (out.size() > muscles) out[muscles] = std::clamp(out[muscles], rig.jaw.min_rad, rig.jaw.max_rad);
  if (HasGaze() && out.size() > muscles + 2) {
    out[muscles + 1] = std::clamp(out[muscles + 1], rig.gaze.yaw_min_rad, rig.gaze.yaw_max_rad);
    out[muscles + 2] = std::clamp(out[muscles + 2], rig.gaze.pitch_min_rad, rig.gaze.pitch_max_rad);
  }
  Eigen::Index lid = muscles + 3;  // the blinks, in [0, 1], follow the gaze
  for (const EyeSpec& e : rig.eyes) {
    if (!e.lid.valid()) continue;
    if (lid < out.size()) out[lid] = std::clamp(out[lid], 0.0, 1.0);
    ++lid;
  }
  return out;
}

Eigen::VectorXd FaceModel::NeutralDofs() const { return ClampDofs(Eigen::VectorXd::Zero(DofCount())); }

void FaceModel::Validate() const {
  const int n = VertexCount();
  if (n == 0) throw InputError("face '" + name + "': the mesh has no vertices");
  if (!neutral.allFinite()) throw InputError("face '" + name + "': vertex positions not finite");
  if (static_cast<int>(jaw_weights.size()) != n) {
    throw InputError("face '" + name + "': " + std::to_string(jaw_weights.size()) + " jaw weights for " +
                     std::to_string(n) + " vertices");
  }
  for (size_t i = 0; i < jaw_weights.size(); ++i) {
    if (!(jaw_weights[i] >= 0.0 && jaw_weights[i] <= 1.0)) {
      throw InputError("face '" + name + "': jaw weight of vertex " + std::to_string(i) + " is outside [0, 1]");
    }
  }
  for (const auto& [lm, v] : landmarks) {
    if (v < 0 || v >= n) {
      throw InputError("face '" + name + "': landmark '" + lm + "' vertex " + std::to_string(v) + " outside the mesh");
    }
  }
  if (!(mm_per_unit > 0.0 && std::isfinite(mm_per_unit))) {
    throw InputError("face '" + name + "': mm_per_unit must be > 0");
  }
  rig.Validate(n);
  // A lid's geometry must define its hinge (method.md §3 "Eyelids"): distinct corners, margins
  // off the corner line through the eye centre and apart from each other.
  for (const EyeSpec& e : rig.eyes) {
    if (!e.lid.valid()) continue;
    const std::string where = "face '" + name + "': eye '" + e.name + "': lid: ";
    const double tiny = 1e-9 * e.radius;
    const Eigen::Vector3d corners = neutral.col(e.lid.outer) - neutral.col(e.lid.inner);
    if (!(corners.norm() > tiny)) throw InputError(where + "the inner and outer corners are one point");
    const Eigen::Vector3d a = corners.normalized();
    auto across = [&](int v) {
      const Eigen::Vector3d d = neutral.col(v) - e.centre;
      return Eigen::Vector3d(d - a * a.dot(d));
    };
    const Eigen::Vector3d u = across(e.lid.upper), l = across(e.lid.lower);
    if (!(u.norm() > tiny && l.norm() > tiny)) {
      throw InputError(where + "a margin vertex lies on the corner-to-corner line through the eye centre");
    }
    if (std::abs(std::atan2(a.dot(u.cross(l)), u.dot(l))) < 1e-6) {
      throw InputError(where + "the upper and lower margins lie in one direction from the eye centre");
    }
  }
}

FaceModel SubdivideFace(const FaceModel& face, int steps) {
  if (steps < 0 || steps > 4) throw InputError("subdivide: steps must be in [0, 4]");
  FaceModel out = face;
  for (int step = 0; step < steps; ++step) {
    const int n = out.VertexCount();
    std::vector<Eigen::Vector3d> points(n);
    for (int v = 0; v < n; ++v) points[v] = out.neutral.col(v);
    std::vector<double> jaw = out.jaw_weights;
    std::map<std::pair<int, int>, int> midpoint;  // edge (low, high) → new vertex
    auto mid = [&](int a, int b) {
      const std::pair<int, int> key(std::min(a, b), std::max(a, b));
      const auto [it, inserted] = midpoint.try_emplace(key, static_cast<int>(points.size()));
      if (inserted) {
        points.push_back(0.5 * (points[a] + points[b]));
        jaw.push_back(0.5 * (jaw[a] + jaw[b]));
      }
      return it->second;
    };
    FaceMesh mesh;
    std::vector<FaceMesh::VertexHandle> handles;
    std::vector<Eigen::Vector3i> triangles;
    triangles.reserve(4 * out.triangles.size());
    for (const Eigen::Vector3i& t : out.triangles) {
      const int ab = mid(t[0], t[1]), bc = mid(t[1], t[2]), ca = mid(t[2], t[0]);
      triangles.emplace_back(t[0], ab, ca);
      triangles.emplace_back(ab, t[1], bc);
      triangles.emplace_back(ca, bc, t[2]);
      triangles.emplace_back(ab, bc, ca);
    }
    handles.reserve(points.size());
    for (const Eigen::Vector3d& p : points) handles.push_back(mesh.add_vertex(FaceMesh::Point(p.x(), p.y(), p.z())));
    for (const Eigen::Vector3i& t : triangles) {
      if (!mesh.add_face(handles[t[0]], handles[t[1]], handles[t[2]]).is_valid()) {
        throw InputError("subdivide: the face mesh is not a manifold (a split triangle was refused)");
      }
    }
    out.jaw_weights = std::move(jaw);
    out.SetMesh(mesh);
  }
  out.source_dir.clear();  // a derived face: tuning is not saved over the original's files
  if (steps > 0) out.name = face.name + " (subdivided ×" + std::to_string(1 << (2 * steps)) + ")";
  return out;
}

bool IsClosedOutward(const Eigen::Matrix3Xd& positions, const std::vector<Eigen::Vector3i>& triangles) {
  if (triangles.empty()) return false;
  // Each directed edge (a → b) once; its reverse must be there too, from the neighbour.
  std::set<std::pair<int, int>> directed;
  double volume6 = 0.0;
  for (const Eigen::Vector3i& t : triangles) {
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      if (a < 0 || b < 0 || a >= positions.cols() || b >= positions.cols() || a == b) return false;
      if (!directed.emplace(a, b).second) return false;  // two triangles wound the same way
    }
    volume6 += positions.col(t[0]).dot(positions.col(t[1]).cross(positions.col(t[2])));
  }
  for (const auto& [a, b] : directed) {
    if (!directed.count({b, a})) return false;  // an open edge
  }
  return volume6 > 0.0;
}

}  // namespace facecap
