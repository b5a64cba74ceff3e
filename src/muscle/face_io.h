// Loading and saving faces: the face asset (`face.json`), the muscles file (`muscles.json`,
// "facecap.muscles" v1), plain meshes through OpenMesh (OBJ, PLY, OFF) and the GeoFace data.
// docs/formats.md describes every file.
#pragma once

#include <filesystem>
#include <string>

#include "muscle/face_model.h"
#include "muscle/presets.h"

namespace facecap {

struct LoadedFace {
  FaceModel face;
  ExpressionPresets presets;
};

// FACE as the command line and the GUI take it:
//   "default"        the project's own head (assets/faces/default)
//   "geoface"        GeoFace from FACECAP_GEOFACE_DIR or ../shared/geoface, with the project's
//                    additions (assets/faces/geoface)
//   "geoface:DIR"    the same, reading the GeoFace data from DIR
//   a face.json path, or a folder holding one
//   an .obj/.ply/.off mesh: a face with no muscles
// Throws InputError with the file and field at fault.
LoadedFace LoadFace(const std::string& spec);

// The folder of the project's assets: FACECAP_ASSETS_DIR when set, else the source tree's.
std::filesystem::path AssetsDir();

// Reads a triangle mesh through OpenMesh (polygons are triangulated).
FaceMesh LoadMesh(const std::filesystem::path& path);
void SaveMesh(const FaceMesh& mesh, const std::filesystem::path& path);
// Writes the deformed positions in the face's vertex order as OBJ (with normals).
void SaveDeformedObj(const FaceModel& face, const Eigen::Matrix3Xd& positions, const std::filesystem::path& path);

MuscleRig LoadMuscleRig(const std::filesystem::path& path, int vertex_count);
// Parses a muscles document; `source` names it in messages.
MuscleRig ParseMuscleRig(const std::string& text, const std::string& source, int vertex_count);
std::string FormatMuscleRig(const MuscleRig& rig);
void SaveMuscleRig(const MuscleRig& rig, const std::filesystem::path& path);

// Writes a complete face asset folder (mesh, face.json, muscles.json, presets.json) that
// LoadFace reads back; used by `personalise` and by "save as" in the GUI.
void SaveFaceAsset(const FaceModel& face, const ExpressionPresets& presets, const std::filesystem::path& dir);

}  // namespace facecap
