#include "synth/performer_variation.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "util/error.h"
#include "util/file_util.h"

namespace facecap {
namespace {

// The markers' centre (model units): the point the morph scales about.
Eigen::Vector3d MorphCentre(const FaceModel& face) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  if (face.rig.markers.empty()) return 0.5 * (face.neutral.rowwise().minCoeff() + face.neutral.rowwise().maxCoeff());
  for (const MarkerSpec& m : face.rig.markers) c += face.neutral.col(m.vertex);
  return c / static_cast<double>(face.rig.markers.size());
}

Eigen::Vector3d Morph(const PerformerVariation& v, const Eigen::Vector3d& centre, double mm_per_unit,
                      const Eigen::Vector3d& p) {
  Eigen::Vector3d d = p - centre;
  d.x() *= 1.0 + v.asymmetry * std::tanh(d.x() * mm_per_unit / 20.0);
  return centre + v.scale.cwiseProduct(d);
}

}  // namespace

PerformerVariation PerformerVariation::Random(const FaceModel& face, std::uint64_t seed) {
  std::mt19937_64 rng(seed ^ 0x3c6ef372fe94f82bULL);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  auto range = [&](double lo, double hi) { return lo + (hi - lo) * u(rng); };
  auto direction = [&]() {
    std::normal_distribution<double> g(0.0, 1.0);
    Eigen::Vector3d d(g(rng), g(rng), g(rng));
    return d.normalized();  // a Vector3d (PlainObject), not an expression
  };
  PerformerVariation v;
  v.seed = seed;
  for (int a = 0; a < 3; ++a) v.scale[a] = 1.0 + range(-0.07, 0.07);
  v.asymmetry = range(-0.03, 0.03);
  for (const Muscle& m : face.rig.muscles) {
    MuscleChange c;
    c.name = m.name;
    c.offset_mm = direction() * range(1.0, 4.0);
    c.strength = range(0.5, 1.5);
    v.muscles.push_back(c);
  }
  v.jaw_strength = range(0.85, 1.15);
  // Bumps on the expression markers' neighbourhood, each following a random skin DOF.
  std::vector<int> anchors;
  for (const MarkerSpec& m : face.rig.markers) {
    if (m.role == MarkerRole::kExpression) anchors.push_back(m.vertex);
  }
  if (anchors.empty()) {
    for (int i = 0; i < std::min(face.VertexCount(), 6); ++i) anchors.push_back(i * face.VertexCount() / 6);
  }
  const std::vector<std::string> names = face.DofNames();
  const int skin_dofs = face.JawDof() + 1;
  const Eigen::Vector3d centre = MorphCentre(face);
  for (int b = 0; b < 6; ++b) {
    SkinBump bump;
    const int vertex = anchors[static_cast<std::size_t>(u(rng) * static_cast<double>(anchors.size())) % anchors.size()];
    bump.centre_mm = face.mm_per_unit * Morph(v, centre, face.mm_per_unit, face.neutral.col(vertex)) +
                     direction() * range(0.0, 10.0);
    bump.radius_mm = range(15.0, 25.0);
    bump.amplitude_mm = direction() * range(0.5, 2.0);
    bump.dof = names[static_cast<std::size_t>(u(rng) * skin_dofs) % static_cast<std::size_t>(skin_dofs)];
    v.skin.push_back(bump);
  }
  return v;
}

FaceModel PerformerVariation::Apply(const FaceModel& face) const {
  FaceModel out = face;
  const double s = face.mm_per_unit;
  const Eigen::Vector3d centre = MorphCentre(face);
  for (int i = 0; i < out.VertexCount(); ++i) out.neutral.col(i) = Morph(*this, centre, s, face.neutral.col(i));
  out.rig.jaw.pivot = Morph(*this, centre, s, face.rig.jaw.pivot);
  out.rig.jaw.max_rad = face.rig.jaw.max_rad * std::max(1.0, jaw_strength);
  out.rig.jaw.min_rad = face.rig.jaw.min_rad * std::max(1.0, jaw_strength);
  for (EyeSpec& e : out.rig.eyes) e.centre = Morph(*this, centre, s, e.centre);
  for (const MuscleChange& c : muscles) {
    const auto it =
        std::find_if(out.rig.muscles.begin(), out.rig.muscles.end(), [&](const Muscle& m) { return m.name == c.name; });
    if (it == out.rig.muscles.end()) {
      throw InputError("synthetic performer: face '" + face.name + "' has no muscle '" + c.name + "'");
    }
    const Eigen::Vector3d offset = c.offset_mm / s;
    it->origin = Morph(*this, centre, s, it->origin) + offset;
    it->insertion = Morph(*this, centre, s, it->insertion) + offset;
    it->centre = Morph(*this, centre, s, it->centre) + offset;
    it->max *= std::max(1.0, c.strength);
    it->min *= std::max(1.0, c.strength);
  }
  for (const SkinBump& b : skin) {
    if (out.DofIndex(b.dof) < 0)
      throw InputError("synthetic performer: face '" + face.name + "' has no DOF '" + b.dof + "'");
  }
  return out;
}

Eigen::VectorXd PerformerVariation::DrivenDofs(const FaceModel& face, const Eigen::VectorXd& dofs) const {
  Eigen::VectorXd out = dofs;
  for (const MuscleChange& c : muscles) {
    const int k = face.DofIndex(c.name);
    if (k >= 0) out[k] *= c.strength;
  }
  out[face.JawDof()] *= jaw_strength;
  return out;
}

void PerformerVariation::AddSkinMotion(const FaceModel& performer_face, const Eigen::VectorXd& dofs,
                                       Eigen::Matrix3Xd* positions) const {
  const double s = performer_face.mm_per_unit;
  const std::vector<Dof> info = performer_face.Dofs();
  for (const SkinBump& b : skin) {
    const int k = performer_face.DofIndex(b.dof);
    if (k < 0) continue;
    // The intended activation, 0 at rest and 1 at the DOF's far bound from rest.
    const double rest = std::clamp(0.0, info[k].min, info[k].max);
    const double far = std::max(info[k].max - rest, rest - info[k].min);
    const double w = far > 0.0 ? std::abs(dofs[k] - rest) / far : 0.0;
    if (w == 0.0) continue;
    const Eigen::Vector3d centre = b.centre_mm / s, amplitude = w * b.amplitude_mm / s;
    const double inv = 1.0 / (2.0 * std::pow(b.radius_mm / s, 2));
    const double cutoff = std::pow(3.0 * b.radius_mm / s, 2);
    for (Eigen::Index v = 0; v < positions->cols(); ++v) {
      const double d2 = (performer_face.neutral.col(v) - centre).squaredNorm();
      if (d2 < cutoff) positions->col(v) += amplitude * std::exp(-d2 * inv);
    }
  }
}

Json PerformerVariation::ToJson() const {
  Json m = Json::object();
  for (const MuscleChange& c : muscles) m[c.name] = {{"offset_mm", FromVec3(c.offset_mm)}, {"strength", c.strength}};
  Json sk = Json::array();
  for (const SkinBump& b : skin) {
    sk.push_back({{"centre_mm", FromVec3(b.centre_mm)},
                  {"radius_mm", b.radius_mm},
                  {"amplitude_mm", FromVec3(b.amplitude_mm)},
                  {"dof", b.dof}});
  }
  return {{"format", "facecap.synth_performer"},
          {"version", 1},
          {"seed", seed},
          {"scale", FromVec3(scale)},
          {"asymmetry", asymmetry},
          {"jaw_strength", jaw_strength},
          {"muscles", m},
          {"skin", sk}};
}

PerformerVariation PerformerVariation::FromJson(const std::string& text, const std::string& source) {
  const Json doc = ParseJson(text, source);
  CheckFormat(doc, "facecap.synth_performer", 1, source);
  PerformerVariation v;
  v.seed = static_cast<std::uint64_t>(GetNumberOr(doc, "seed", 0.0, source));
  v.scale = HasField(doc, "scale") ? GetVec3(doc, "scale", source) : Eigen::Vector3d::Ones();
  if (!(v.scale.minCoeff() > 0.5 && v.scale.maxCoeff() < 2.0))
    throw InputError(source + ": scale: expected factors in (0.5, 2)");
  v.asymmetry = GetNumberOr(doc, "asymmetry", 0.0, source);
  if (!(std::abs(v.asymmetry) < 0.5)) throw InputError(source + ": asymmetry: expected a number in (−0.5, 0.5)");
  v.jaw_strength = GetNumberOr(doc, "jaw_strength", 1.0, source);
  if (!(v.jaw_strength > 0.0 && v.jaw_strength < 3.0))
    throw InputError(source + ": jaw_strength: expected a number in (0, 3)");
  if (HasField(doc, "muscles")) {
    const Json& m = Field(doc, "muscles", source);
    if (!m.is_object())
      throw InputError(source + ": muscles: expected {\"muscle\": {\"offset_mm\": [x, y, z], \"strength\": s}}");
    for (auto it = m.begin(); it != m.end(); ++it) {
      const std::string where = source + ": muscles." + it.key();
      MuscleChange c;
      c.name = it.key();
      c.offset_mm =
          HasField(it.value(), "offset_mm") ? GetVec3(it.value(), "offset_mm", where) : Eigen::Vector3d::Zero();
      c.strength = GetNumberOr(it.value(), "strength", 1.0, where);
      if (!(c.strength > 0.0 && c.strength < 3.0)) throw InputError(where + ".strength: expected a number in (0, 3)");
      v.muscles.push_back(c);
    }
  }
  if (HasField(doc, "skin")) {
    const Json& sk = Field(doc, "skin", source);
    if (!sk.is_array()) throw InputError(source + ": skin: expected a list of bumps");
    for (std::size_t i = 0; i < sk.size(); ++i) {
      const std::string where = source + ": skin[" + std::to_string(i) + "]";
      SkinBump b;
      b.centre_mm = GetVec3(sk[i], "centre_mm", where);
      b.radius_mm = GetNumber(sk[i], "radius_mm", where);
      if (!(b.radius_mm > 0.0)) throw InputError(where + ".radius_mm: expected a number > 0");
      b.amplitude_mm = GetVec3(sk[i], "amplitude_mm", where);
      b.dof = GetString(sk[i], "dof", where);
      v.skin.push_back(b);
    }
  }
  return v;
}

PerformerVariation PerformerVariation::Load(const std::filesystem::path& path) {
  return FromJson(ReadTextFile(path), path.string());
}

void PerformerVariation::Save(const std::filesystem::path& path) const {
  WriteFileAtomic(path, ToJson().dump(2) + "\n");
}

}  // namespace facecap
