// Virtual muscles of the face: the linear muscle (two profiles) and the ellipsoid (sphincter)
// muscle of method.md §1–2 (Woodward et al. 2017, §4.1, Eq. 1–3).
//
// Units are the face's model units; angles are radians. A muscle's displacement is linear in its
// contraction k, so everything here is written for k = 1 ("unit displacement") and scaled by the
// caller: δ(p; k) = k · UnitDisplacement(p).
#pragma once

#include <Eigen/Core>
#include <string>

namespace facecap {

enum class MuscleType { kLinear, kEllipsoid };
// kPaper: A = (cos α − cos ω)/(1 − cos ω), R cosine ramp up to Rs and down to Rf,
//         δ = −k A R q/|q|.
// kWaters: A_w = 1 − cos α / cos ω, R_w = 1 below Rs, δ = k A_w R_w q  (GeoFace's muscle.dat).
enum class MuscleProfile { kPaper, kWaters };

struct Muscle {
  std::string name;
  MuscleType type = MuscleType::kLinear;
  MuscleProfile profile = MuscleProfile::kPaper;

  // Linear muscle: origin on the bone (the paper's v2), insertion into the skin (v1), angular
  // zone ω (radians, in (0, π/2)), fall-off start Rs and influence limit Rf (0 < Rs < Rf).
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d insertion = Eigen::Vector3d::UnitZ();
  double zone_rad = 0.5;
  double rs = 0.5;
  double rf = 1.0;

  // Ellipsoid muscle: centre, semi-axes (lx, ly, lz) along the rows of `axes` (u, v, w, an
  // orthonormal basis), fall-off start fraction s in (0, 1).
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Vector3d semi_axes = Eigen::Vector3d::Ones();
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();
  double falloff_start = 0.5;

  // Contraction bounds and the twin muscle for mirrored edits ("" when none).
  double min = 0.0;
  double max = 1.0;
  std::string mirror;

  // Throws InputError ("muscle 'NAME': …") when a parameter is out of its domain.
  void Validate() const;

  // Radius around the origin (linear) or centre (ellipsoid) outside which no vertex is affected.
  double InfluenceRadius() const;
  const Eigen::Vector3d& AnchorPoint() const { return type == MuscleType::kLinear ? origin : centre; }
};

// A muscle with its per-evaluation constants hoisted (unit axis, cos ω, radial scales, the
// ellipsoid's scaled axes): the forward model evaluates every vertex through this.
class PreparedMuscle {
 public:
  explicit PreparedMuscle(const Muscle& muscle);
  // Unit displacement at p (k = 1), and optionally its exact derivative d δ / d p.
  Eigen::Vector3d Displacement(const Eigen::Vector3d& p) const;
  Eigen::Vector3d Displacement(const Eigen::Vector3d& p, Eigen::Matrix3d* d_displacement_d_p) const;

 private:
  Eigen::Vector3d Linear(const Eigen::Vector3d& p, Eigen::Matrix3d* jac) const;
  Eigen::Vector3d Ellipsoid(const Eigen::Vector3d& p, Eigen::Matrix3d* jac) const;

  MuscleType type_;
  MuscleProfile profile_;
  Eigen::Vector3d anchor_;  // origin (linear) or centre (ellipsoid)
  Eigen::Vector3d axis_;    // unit muscle direction
  double cos_zone_ = 1.0, inv_one_minus_cos_ = 0.0, inv_cos_ = 1.0;
  double rs_ = 0.0, rf_ = 0.0, rf2_ = 0.0;
  Eigen::Matrix3d axes_scaled_;  // rows u/lx, v/ly, w/lz
  double s_ = 0.5;
};

// Displacement of a vertex at `p` for contraction k = 1; zero outside the zone of influence.
Eigen::Vector3d UnitDisplacement(const Muscle& muscle, const Eigen::Vector3d& p);

// The same, together with its exact derivative with respect to p (3×3, d δ / d p). Used by the
// jaw column of the Jacobian: the muscles are evaluated at the jaw-rotated position.
Eigen::Vector3d UnitDisplacement(const Muscle& muscle, const Eigen::Vector3d& p, Eigen::Matrix3d* d_displacement_d_p);

// Whether `p` is inside the muscle's zone of influence (method.md §1–2).
bool InZone(const Muscle& muscle, const Eigen::Vector3d& p);

// Radial factors of method.md, exposed for tests and the editor's zone colour map.
double PaperRadialFactor(double d, double rs, double rf);
double WatersRadialFactor(double d, double rs, double rf);
double EllipsoidRadialFactor(double rho, double s);

// Reflects a muscle through the plane x = 0 (the face's mid-line), for symmetric editing.
Muscle MirroredMuscle(const Muscle& muscle);

}  // namespace facecap
