// The marker template (method.md §5.3): the labelled markers a performer wears — name, role
// (anchor or expression), the face-mesh vertex each is bound to, its nominal colour, and per
// view its 2-D position and velocity while tracking — with the neutral reference (each marker's
// mean head-frame position over a still neutral capture). Saved and loaded as versioned JSON
// ("format": "facecap.template").
#pragma once

#include <Eigen/Core>
#include <array>
#include <filesystem>
#include <string>
#include <vector>

namespace facecap {

struct TemplateMarker {
  std::string name;
  bool anchor = false;
  int vertex = -1;                                   // mesh vertex the marker is bound to
  std::array<int, 3> colour_yuv = {70, 200, 100};    // nominal sticker colour
  Eigen::Vector3d layout = Eigen::Vector3d::Zero();  // expected position (mm, head-like axes:
                                                     // x right, y down, z away from the camera)
  std::array<Eigen::Vector2d, 2> position = {Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()};
  std::array<Eigen::Vector2d, 2> velocity = {Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()};
  bool lost = true;
  int lost_frames = 0;
};

struct NeutralReference {
  bool valid = false;
  Eigen::Matrix3Xd in_head;   // 3 × markers, mm
  Eigen::VectorXd spread_mm;  // per-marker RMS spread during the capture
  // Per marker (column) and head-frame axis (row): the RMS spread, the marker's noise along that
  // axis (depth is the noisiest); empty when unknown (a template saved before it was kept).
  Eigen::Matrix3Xd axis_spread_mm;
  int frames = 0;
};

struct MarkerTemplate {
  std::string face;    // the face model the markers are bound to
  std::string rig_id;  // identifies the calibration it was made with ("" when not tied)
  std::vector<TemplateMarker> markers;
  NeutralReference neutral;

  int size() const { return static_cast<int>(markers.size()); }
  std::vector<int> AnchorIndices() const;
  int Index(const std::string& name) const;  // −1 when absent
  void Validate() const;                     // throws InputError: duplicate names, fewer than 3 anchors, …

  std::string ToJson() const;
  static MarkerTemplate FromJson(const std::string& text, const std::string& source);
  void Save(const std::filesystem::path& path) const;
  static MarkerTemplate Load(const std::filesystem::path& path);
};

}  // namespace facecap
