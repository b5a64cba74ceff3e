// Reader for the GeoFace data of Parke & Waters (../shared/geoface/README.md): the left-half
// nodes (faceline.dat), the polygons (index.dat) and the muscles (muscle.dat, waters profile).
// The data is reference input read from a folder; none of it is part of this repository.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <vector>

#include "muscle/muscle.h"

namespace facecap {

struct GeoFaceData {
  // The whole face: the left half, then the reflection (x → −x) of every node off the mid-line.
  Eigen::Matrix3Xd vertices;
  std::vector<Eigen::Vector3i> triangles;  // duplicates dropped, counter-clockwise from +z
  std::vector<Muscle> muscles;             // in muscle.dat order, waters profile
  int half_node_count = 0;
  std::vector<int> mirror_of;  // merged vertex → its reflection (itself on the mid-line)
};

// The folder holding the GeoFace files: `FACECAP_GEOFACE_DIR` when set, else `fallback`.
std::filesystem::path GeoFaceDir(const std::filesystem::path& fallback);

// Throws InputError naming the file and line on a missing file or malformed content, and on a
// folder that does not hold GeoFace data (with a hint to set FACECAP_GEOFACE_DIR).
GeoFaceData LoadGeoFace(const std::filesystem::path& dir);

// Parses muscle.dat alone.
std::vector<Muscle> LoadGeoFaceMuscles(const std::filesystem::path& muscle_dat);

}  // namespace facecap
