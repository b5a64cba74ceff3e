#include "muscle/personalise.h"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>
#include <sstream>

#include "util/error.h"

namespace facecap {
namespace {

// Local isotropic scale of the map at x: the cube root of |det J|.
double LocalScale(const RbfMap& map, const Eigen::Vector3d& x) {
  const Eigen::Matrix3d j = map.Jacobian(x);
  return std::cbrt(std::abs(j.determinant()));
}

Eigen::Vector3d Map(const RbfMap& map, const Eigen::Vector3d& x) { return map.Evaluate(x); }

}  // namespace

std::string PersonaliseSummary::BriefReport() const {
  std::ostringstream out;
  out << "personalised from " << landmarks << " landmarks, mean scale " << mean_scale << "; " << fit.BriefReport();
  return out.str();
}

std::vector<int> ResolveLandmarkNames(const FaceModel& face, const std::vector<std::string>& names) {
  std::vector<int> out;
  for (const std::string& name : names) {
    if (const auto it = face.landmarks.find(name); it != face.landmarks.end()) {
      out.push_back(it->second);
      continue;
    }
    int found = -1;
    for (const MarkerSpec& m : face.rig.markers) {
      if (m.name == name) found = m.vertex;
    }
    if (found < 0) {
      std::string known;
      for (const auto& [n, v] : face.landmarks) known += (known.empty() ? "" : ", ") + n;
      for (const MarkerSpec& m : face.rig.markers) known += ", " + m.name;
      throw InputError("landmark '" + name + "' is neither a landmark nor a marker of face '" + face.name +
                       "' (known: " + known + ")");
    }
    out.push_back(found);
  }
  return out;
}

FaceModel PersonaliseFace(const FaceModel& generic, const std::vector<int>& landmark_vertices,
                          const Eigen::Matrix3Xd& subject_landmarks, const std::string& units, double mm_per_unit,
                          const RbfOptions& options, PersonaliseSummary* summary) {
  const int n = static_cast<int>(landmark_vertices.size());
  if (n != subject_landmarks.cols()) {
    throw InputError("personalise: " + std::to_string(n) + " landmark vertices but " +
                     std::to_string(subject_landmarks.cols()) + " subject landmarks");
  }
  Eigen::Matrix3Xd centres(3, n);
  for (int i = 0; i < n; ++i) {
    const int v = landmark_vertices[i];
    if (v < 0 || v >= generic.VertexCount()) {
      throw InputError("personalise: landmark vertex " + std::to_string(v) + " outside the mesh");
    }
    centres.col(i) = generic.neutral.col(v);
  }
  RbfFitSummary fit;
  const RbfMap map = RbfMap::Fit(centres, subject_landmarks, options, &fit);

  FaceModel out = generic;
  out.units = units;
  out.mm_per_unit = mm_per_unit;
  out.source_dir.clear();
  FaceMesh mesh = generic.mesh;
  double scale_sum = 0.0;
  for (const auto vh : mesh.vertices()) {
    const Eigen::Vector3d p = Map(map, generic.neutral.col(vh.idx()));
    mesh.set_point(vh, FaceMesh::Point(p.x(), p.y(), p.z()));
  }
  out.SetMesh(mesh);
  out.jaw_weights = generic.jaw_weights;

  for (Muscle& m : out.rig.muscles) {
    const Eigen::Vector3d anchor = m.AnchorPoint();
    const double s = LocalScale(map, anchor);
    scale_sum += s;
    if (m.type == MuscleType::kLinear) {
      m.origin = Map(map, m.origin);
      m.insertion = Map(map, m.insertion);
      m.rs *= s;
      m.rf *= s;
      // In the paper profile k is a displacement in model units; it scales with the face.
      if (m.profile == MuscleProfile::kPaper) {
        m.min *= s;
        m.max *= s;
      }
    } else {
      const Eigen::Matrix3d j = map.Jacobian(m.centre);
      Eigen::Matrix3d axes;
      for (int r = 0; r < 3; ++r) {
        const Eigen::Vector3d mapped = j * m.axes.row(r).transpose();
        m.semi_axes[r] *= mapped.norm();
        axes.row(r) = mapped.transpose();
      }
      // Nearest orthonormal basis to the mapped axes (polar decomposition through the SVD).
      const Eigen::JacobiSVD<Eigen::Matrix3d> svd(axes, Eigen::ComputeFullU | Eigen::ComputeFullV);
      m.axes = svd.matrixU() * svd.matrixV().transpose();
      m.centre = Map(map, m.centre);
      m.min *= s;
      m.max *= s;
    }
  }
  for (EyeSpec& e : out.rig.eyes) {
    const double s = LocalScale(map, e.centre);
    e.centre = Map(map, e.centre);
    e.radius *= s;
    e.iris_radius *= s;
    e.pupil_radius *= s;
  }
  const Eigen::Matrix3d jj = map.Jacobian(out.rig.jaw.pivot);
  out.rig.jaw.axis = (jj * out.rig.jaw.axis).normalized();
  out.rig.jaw.pivot = Map(map, out.rig.jaw.pivot);
  out.Validate();
  if (summary) {
    summary->fit = fit;
    summary->landmarks = n;
    summary->mean_scale =
        out.rig.muscles.empty() ? LocalScale(map, centres.rowwise().mean()) : scale_sum / out.rig.muscles.size();
  }
  return out;
}

}  // namespace facecap
