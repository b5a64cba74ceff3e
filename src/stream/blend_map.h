// The mapping from face DOFs to ARKit blendshape weights that the VMC stream sends
// (docs/formats.md, "facecap.blendmap"). Each DOF is first normalised to [-1, 1] by its bounds
// (value / max above 0, value / |min| below 0), so one file serves faces with different
// contraction ranges; a blendshape's weight is Σ weight × normalised DOF over the entries that
// name it, clamped to [0, 1]. Entries for DOFs a face lacks are ignored (one file can hold the
// names of several faces), and reported by Bind.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "muscle/face_model.h"

namespace facecap {

struct BlendMapEntry {
  std::string blendshape;
  double weight = 1.0;
};

struct BlendMap {
  std::map<std::string, std::vector<BlendMapEntry>> entries;  // DOF name → its blendshapes
  std::string source;
};

// Parses a "facecap.blendmap" document; throws InputError naming `source` and the field.
BlendMap ParseBlendMap(const std::string& text, const std::string& source);
BlendMap LoadBlendMap(const std::filesystem::path& path);
// assets/stream/blendmap.json: the default head's and GeoFace's DOFs to ARKit names.
std::filesystem::path DefaultBlendMapPath();

// ARKit's 52 blendshape names (ARFaceAnchor.BlendShapeLocation), spelt as ARKit spells them.
const std::vector<std::string>& ArkitBlendshapeNames();
bool IsArkitBlendshape(const std::string& name);

// A blend map resolved against one face's DOFs.
class BoundBlendMap {
 public:
  // Throws InputError when no entry names a DOF of `face` (the map is for another face).
  BoundBlendMap(const BlendMap& map, const FaceModel& face);

  // Blendshape names in a fixed order: for a map onto ARKit names all 52 of ArkitBlendshapeNames()
  // (those no DOF drives always 0), then the map's other names in their first appearance in the
  // face's DOF order.
  const std::vector<std::string>& blendshapes() const { return names_; }
  // DOF names of the map that the face lacks.
  const std::vector<std::string>& unmatched() const { return unmatched_; }
  // Weights in [0, 1], one per blendshapes() name, for a full face DOF vector.
  Eigen::VectorXd Evaluate(const Eigen::VectorXd& dofs) const;

 private:
  struct Term {
    int dof;
    int shape;
    double weight;
  };
  std::vector<std::string> names_;
  std::vector<std::string> unmatched_;
  std::vector<Term> terms_;
  std::vector<double> dof_min_, dof_max_;
};

}  // namespace facecap
