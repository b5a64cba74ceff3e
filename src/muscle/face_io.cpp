#include "muscle/face_io.h"

#include <OpenMesh/Core/IO/MeshIO.hh>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <limits>
#include <map>
#include <numbers>
#include <queue>
#include <sstream>

#include "muscle/deformer.h"
#include "muscle/geoface.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/json_util.h"

namespace facecap {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr double kRadToDeg = 180.0 / std::numbers::pi;

std::string Indexed(const std::string& where, const char* key, size_t i) {
  return where + "." + key + "[" + std::to_string(i) + "]";
}

Muscle ParseMuscle(const Json& j, const std::string& where) {
  Muscle m;
  m.name = GetString(j, "name", where);
  const std::string type = GetString(j, "type", where);
  m.min = GetNumberOr(j, "min", 0.0, where);
  m.max = GetNumberOr(j, "max", 1.0, where);
  m.mirror = GetStringOr(j, "mirror", "", where);
  if (type == "linear") {
    m.type = MuscleType::kLinear;
    const std::string profile = GetStringOr(j, "profile", "paper", where);
    if (profile == "paper") {
      m.profile = MuscleProfile::kPaper;
    } else if (profile == "waters") {
      m.profile = MuscleProfile::kWaters;
    } else {
      throw InputError(where + ".profile: \"" + profile + "\" is not \"paper\" or \"waters\"");
    }
    m.origin = GetVec3(j, "origin", where);
    m.insertion = GetVec3(j, "insertion", where);
    m.zone_rad = GetNumber(j, "zone_deg", where) * kDegToRad;
    m.rs = GetNumber(j, "rs", where);
    m.rf = GetNumber(j, "rf", where);
  } else if (type == "ellipsoid") {
    m.type = MuscleType::kEllipsoid;
    m.centre = GetVec3(j, "centre", where);
    m.semi_axes = GetVec3(j, "semi_axes", where);
    if (HasField(j, "axes")) {
      const Json& axes = j["axes"];
      if (!axes.is_array() || axes.size() != 3) {
        throw InputError(where + ".axes: expected three rows [u, v, w]");
      }
      for (int r = 0; r < 3; ++r) {
        m.axes.row(r) = ToVec3(axes[r], where + ".axes[" + std::to_string(r) + "]").transpose();
      }
    }
    m.falloff_start = GetNumberOr(j, "falloff_start", 0.5, where);
  } else {
    throw InputError(where + ".type: \"" + type + "\" is not \"linear\" or \"ellipsoid\"");
  }
  try {
    m.Validate();
  } catch (const InputError& e) {
    throw InputError(where + ": " + e.what());
  }
  return m;
}

Json MuscleToJson(const Muscle& m) {
  Json j;
  j["name"] = m.name;
  if (m.type == MuscleType::kLinear) {
    j["type"] = "linear";
    j["profile"] = m.profile == MuscleProfile::kPaper ? "paper" : "waters";
    j["origin"] = FromVec3(m.origin);
    j["insertion"] = FromVec3(m.insertion);
    j["zone_deg"] = m.zone_rad * kRadToDeg;
    j["rs"] = m.rs;
    j["rf"] = m.rf;
  } else {
    j["type"] = "ellipsoid";
    j["centre"] = FromVec3(m.centre);
    j["semi_axes"] = FromVec3(m.semi_axes);
    j["axes"] = Json::array();
    for (int r = 0; r < 3; ++r) j["axes"].push_back(FromVec3(m.axes.row(r).transpose()));
    j["falloff_start"] = m.falloff_start;
  }
  j["min"] = m.min;
  j["max"] = m.max;
  if (!m.mirror.empty()) j["mirror"] = m.mirror;
  return j;
}

// Reads the "muscles", "jaw", "gaze", "eyes" and "markers" members into `rig`; muscles with the
// name of one already there replace it (so a file can extend GeoFace's own).
void MergeRig(const Json& doc, const std::string& source, MuscleRig* rig) {
  if (HasField(doc, "muscles")) {
    const Json& list = doc["muscles"];
    if (!list.is_array()) throw InputError(source + ": \"muscles\" must be an array");
    std::map<std::string, size_t> in_this_file;
    for (size_t i = 0; i < list.size(); ++i) {
      Muscle m = ParseMuscle(list[i], Indexed(source, "muscles", i));
      // Replacing is for muscles of an earlier source (GeoFace's muscle.dat); a name twice in
      // one file is a mistake, not an edit.
      if (const auto [it, fresh] = in_this_file.emplace(m.name, i); !fresh) {
        throw InputError(Indexed(source, "muscles", i) + ": duplicate muscle name '" + m.name + "' (also muscles[" +
                         std::to_string(it->second) + "])");
      }
      const int existing = rig->MuscleIndex(m.name);
      if (existing >= 0) {
        rig->muscles[existing] = m;
      } else {
        rig->muscles.push_back(m);
      }
    }
  }
  if (HasField(doc, "jaw")) {
    const Json& j = doc["jaw"];
    const std::string where = source + ".jaw";
    rig->jaw.pivot = GetVec3(j, "pivot", where);
    const Eigen::Vector3d axis = GetVec3(j, "axis", where);
    if (axis.norm() < 1e-9) throw InputError(where + ".axis: must not be zero");
    rig->jaw.axis = axis.normalized();
    rig->jaw.min_rad = GetNumber(j, "min_deg", where) * kDegToRad;
    rig->jaw.max_rad = GetNumber(j, "max_deg", where) * kDegToRad;
  }
  if (HasField(doc, "gaze")) {
    const Json& g = doc["gaze"];
    const std::string where = source + ".gaze";
    rig->gaze.yaw_min_rad = GetNumber(g, "yaw_min_deg", where) * kDegToRad;
    rig->gaze.yaw_max_rad = GetNumber(g, "yaw_max_deg", where) * kDegToRad;
    rig->gaze.pitch_min_rad = GetNumber(g, "pitch_min_deg", where) * kDegToRad;
    rig->gaze.pitch_max_rad = GetNumber(g, "pitch_max_deg", where) * kDegToRad;
  }
  if (HasField(doc, "eyes")) {
    const Json& list = doc["eyes"];
    if (!list.is_array()) throw InputError(source + ": \"eyes\" must be an array");
    rig->eyes.clear();
    for (size_t i = 0; i < list.size(); ++i) {
      const std::string where = Indexed(source, "eyes", i);
      EyeSpec e;
      e.name = GetStringOr(list[i], "name", "eye" + std::to_string(i), where);
      e.centre = GetVec3(list[i], "centre", where);
      e.radius = GetNumber(list[i], "radius", where);
      e.iris_radius = GetNumberOr(list[i], "iris_radius", e.radius * 0.48, where);
      e.pupil_radius = GetNumberOr(list[i], "pupil_radius", e.radius * 0.2, where);
      if (HasField(list[i], "iris_colour")) {
        e.iris_colour = GetVec3(list[i], "iris_colour", where).cast<float>();
      }
      if (HasField(list[i], "lid")) {
        const Json& lid = list[i]["lid"];
        const std::string lid_where = where + ".lid";
        if (!lid.is_object()) {
          throw InputError(lid_where + ": expected {\"upper\": V, \"lower\": V, \"inner\": V, \"outer\": V}");
        }
        e.lid.upper = GetInt(lid, "upper", lid_where);
        e.lid.lower = GetInt(lid, "lower", lid_where);
        e.lid.inner = GetInt(lid, "inner", lid_where);
        e.lid.outer = GetInt(lid, "outer", lid_where);
        e.lid.upper_follow = GetNumberOr(lid, "upper_follow", e.lid.upper_follow, lid_where);
        e.lid.lower_follow = GetNumberOr(lid, "lower_follow", e.lid.lower_follow, lid_where);
        e.lid.shut_past_deg = GetNumberOr(lid, "shut_past_deg", e.lid.shut_past_deg, lid_where);
      }
      rig->eyes.push_back(e);
    }
  }
  if (HasField(doc, "markers")) {
    const Json& list = doc["markers"];
    if (!list.is_array()) throw InputError(source + ": \"markers\" must be an array");
    rig->markers.clear();
    for (size_t i = 0; i < list.size(); ++i) {
      const std::string where = Indexed(source, "markers", i);
      MarkerSpec mk;
      mk.name = GetString(list[i], "name", where);
      mk.vertex = GetInt(list[i], "vertex", where);
      const std::string role = GetStringOr(list[i], "role", "expression", where);
      if (role == "anchor") {
        mk.role = MarkerRole::kAnchor;
      } else if (role == "expression") {
        mk.role = MarkerRole::kExpression;
      } else {
        throw InputError(where + ".role: \"" + role + "\" is not \"anchor\" or \"expression\"");
      }
      rig->markers.push_back(mk);
    }
  }
}

void ValidateRig(const MuscleRig& rig, const std::string& source, int vertex_count) {
  try {
    rig.Validate(vertex_count);
  } catch (const InputError& e) {
    throw InputError(source + ": " + e.what());
  }
}

FaceMesh MeshFromArrays(const Eigen::Matrix3Xd& vertices, const std::vector<Eigen::Vector3i>& triangles) {
  FaceMesh mesh;
  std::vector<FaceMesh::VertexHandle> handles;
  handles.reserve(vertices.cols());
  for (Eigen::Index i = 0; i < vertices.cols(); ++i) {
    handles.push_back(mesh.add_vertex(FaceMesh::Point(vertices(0, i), vertices(1, i), vertices(2, i))));
  }
  for (const auto& t : triangles) {
    const auto fh = mesh.add_face(handles[t[0]], handles[t[1]], handles[t[2]]);
    if (!fh.is_valid()) {
      throw InputError("face mesh: triangle (" + std::to_string(t[0]) + ", " + std::to_string(t[1]) + ", " +
                       std::to_string(t[2]) + ") makes the surface non-manifold");
    }
  }
  return mesh;
}

// Shortest edge-path lengths from `seeds` over the mesh (Dijkstra).
std::vector<double> GraphDistances(const FaceModel& face, const std::vector<int>& seeds) {
  const int n = face.VertexCount();
  std::vector<std::vector<std::pair<int, double>>> adj(n);
  for (const auto& t : face.triangles) {
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      const double len = (face.neutral.col(a) - face.neutral.col(b)).norm();
      adj[a].push_back({b, len});
      adj[b].push_back({a, len});
    }
  }
  std::vector<double> dist(n, std::numeric_limits<double>::infinity());
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
  for (int s : seeds) {
    dist[s] = 0.0;
    queue.push({0.0, s});
  }
  while (!queue.empty()) {
    const auto [d, v] = queue.top();
    queue.pop();
    if (d > dist[v]) continue;
    for (const auto& [u, len] : adj[v]) {
      if (d + len < dist[u]) {
        dist[u] = d + len;
        queue.push({dist[u], u});
      }
    }
  }
  return dist;
}

double SmoothStep(double t) {
  t = std::clamp(t, 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

std::vector<int> GetVertexList(const Json& obj, const char* key, int vertex_count, const std::string& where) {
  const Json& list = Field(obj, key, where);
  if (!list.is_array() || list.empty()) throw InputError(where + "." + key + ": expected vertex indices");
  std::vector<int> out;
  for (const Json& v : list) {
    if (!v.is_number_integer() || v.get<int>() < 0 || v.get<int>() >= vertex_count) {
      throw InputError(where + "." + key + ": " + v.dump() + " is not a vertex of the mesh");
    }
    out.push_back(v.get<int>());
  }
  return out;
}

// Jaw weights given as a rule (docs/formats.md): 1 below `y_full`, 0 above `y_zero`, smooth
// between, only in front of `z_min`. Where the lips lie at one height (GeoFace), `upper_lip` and
// `lower_lip` vertex lists split them: the weight also fades from the lower lip's side of the
// mouth slit to the upper lip's over the graph-distance `band`.
std::vector<double> JawWeightsFromRule(const Json& rule, const FaceModel& face, const std::string& where) {
  const std::string kind = GetString(rule, "rule", where);
  if (kind != "below") throw InputError(where + ".rule: only \"below\" is known");
  const double y_full = GetNumber(rule, "y_full", where);
  const double y_zero = GetNumber(rule, "y_zero", where);
  const double z_min = GetNumberOr(rule, "z_min", -1e300, where);
  if (!(y_zero > y_full)) throw InputError(where + ": y_zero must be above y_full");
  const Eigen::Matrix3Xd& v = face.neutral;
  std::vector<double> w(v.cols(), 0.0);
  for (Eigen::Index i = 0; i < v.cols(); ++i) {
    if (v(2, i) < z_min) continue;
    w[i] = SmoothStep((y_zero - v(1, i)) / (y_zero - y_full));
  }
  if (HasField(rule, "upper_lip") || HasField(rule, "lower_lip")) {
    const auto upper = GetVertexList(rule, "upper_lip", face.VertexCount(), where);
    const auto lower = GetVertexList(rule, "lower_lip", face.VertexCount(), where);
    const double band = GetNumber(rule, "band", where);
    if (!(band > 0.0)) throw InputError(where + ".band: must be > 0");
    const std::vector<double> d_up = GraphDistances(face, upper);
    const std::vector<double> d_low = GraphDistances(face, lower);
    for (size_t i = 0; i < w.size(); ++i) {
      if (std::isfinite(d_up[i]) && std::isfinite(d_low[i])) {
        w[i] *= SmoothStep(0.5 + (d_up[i] - d_low[i]) / (2.0 * band));
      }
    }
  }
  return w;
}

std::filesystem::path ResolveFaceJson(const std::filesystem::path& p) {
  if (std::filesystem::is_directory(p)) return p / "face.json";
  return p;
}

LoadedFace LoadFaceJson(const std::filesystem::path& path, const std::filesystem::path& geoface_override) {
  const std::string source = path.string();
  const Json doc = ParseJson(ReadTextFile(path), source);
  CheckFormat(doc, "facecap.face", 1, source);
  const std::filesystem::path dir = path.parent_path();
  LoadedFace out;
  FaceModel& face = out.face;
  face.name = GetStringOr(doc, "name", path.parent_path().filename().string(), source);
  face.units = GetStringOr(doc, "units", "mm", source);
  face.mm_per_unit = GetNumberOr(doc, "mm_per_unit", 1.0, source);
  face.source_dir = dir;
  if (HasField(doc, "skin_colour")) {
    face.skin_colour = GetVec3(doc, "skin_colour", source).cast<float>();
  }

  const Json& mesh = Field(doc, "mesh", source);
  if (mesh.is_string()) {
    face.SetMesh(LoadMesh(dir / mesh.get<std::string>()));
  } else if (mesh.is_object() && mesh.contains("geoface_dir")) {
    std::filesystem::path gdir = geoface_override;
    if (gdir.empty()) gdir = GeoFaceDir(dir / GetString(mesh, "geoface_dir", source + ".mesh"));
    const GeoFaceData data = LoadGeoFace(gdir);
    face.SetMesh(MeshFromArrays(data.vertices, data.triangles));
    if (doc.value("geoface_muscles", false)) face.rig.muscles = data.muscles;
  } else {
    throw InputError(source + ".mesh: expected a mesh file name or {\"geoface_dir\": PATH}");
  }

  if (HasField(doc, "jaw_weights")) {
    const Json& jw = doc["jaw_weights"];
    if (jw.is_array()) {
      if (static_cast<int>(jw.size()) != face.VertexCount()) {
        throw InputError(source + ".jaw_weights: " + std::to_string(jw.size()) + " weights for a mesh of " +
                         std::to_string(face.VertexCount()) + " vertices");
      }
      for (size_t i = 0; i < jw.size(); ++i) {
        if (!jw[i].is_number()) throw InputError(Indexed(source, "jaw_weights", i) + ": not a number");
        face.jaw_weights[i] = jw[i].get<double>();
      }
    } else {
      face.jaw_weights = JawWeightsFromRule(jw, face, source + ".jaw_weights");
    }
  }
  if (HasField(doc, "landmarks")) {
    for (const auto& [name, v] : doc["landmarks"].items()) {
      if (!v.is_number_integer()) throw InputError(source + ".landmarks." + name + ": not an integer");
      face.landmarks[name] = v.get<int>();
    }
  }
  if (HasField(doc, "muscles")) {
    const std::filesystem::path mpath = dir / GetString(doc, "muscles", source);
    const Json mdoc = ParseJson(ReadTextFile(mpath), mpath.string());
    CheckFormat(mdoc, "facecap.muscles", 1, mpath.string());
    MergeRig(mdoc, mpath.string(), &face.rig);
    ValidateRig(face.rig, mpath.string(), face.VertexCount());
  }
  try {
    face.Validate();
  } catch (const InputError& e) {
    throw InputError(source + ": " + e.what());
  }
  if (HasField(doc, "presets")) {
    out.presets = LoadPresets(dir / GetString(doc, "presets", source), face);
  } else {
    out.presets.Set("neutral", face.NeutralDofs());
  }
  return out;
}

}  // namespace

std::filesystem::path AssetsDir() {
  if (const char* env = std::getenv("FACECAP_ASSETS_DIR"); env && *env) return env;
  return FACECAP_ASSETS_DIR;
}

FaceMesh LoadMesh(const std::filesystem::path& path) {
  if (!std::filesystem::exists(path)) {
    throw InputError(path.string() + ": mesh file not found");
  }
  FaceMesh mesh;
  OpenMesh::IO::Options opts;
  if (!OpenMesh::IO::read_mesh(mesh, path.string(), opts)) {
    throw InputError(path.string() +
                     ": cannot read the mesh (OpenMesh reads OBJ, PLY, OFF, STL; is the file "
                     "complete and of that format?)");
  }
  if (mesh.n_vertices() == 0 || mesh.n_faces() == 0) {
    throw InputError(path.string() + ": the mesh has no vertices or no faces");
  }
  mesh.triangulate();
  mesh.garbage_collection();
  return mesh;
}

void SaveMesh(const FaceMesh& mesh, const std::filesystem::path& path) {
  if (!OpenMesh::IO::write_mesh(mesh, path.string(), OpenMesh::IO::Options(), 6)) {
    throw InputError(path.string() + ": cannot write the mesh (is the folder writable?)");
  }
}

void SaveDeformedObj(const FaceModel& face, const Eigen::Matrix3Xd& positions, const std::filesystem::path& path) {
  if (positions.cols() != face.VertexCount()) {
    throw InputError(path.string() + ": positions do not match the face's vertex count");
  }
  Eigen::Matrix3Xd normals;
  ComputeVertexNormals(positions, face.triangles, &normals);
  std::ostringstream out;
  out << std::setprecision(9);
  out << "# facecap deformed face '" << face.name << "' (" << face.units << ")\n";
  for (Eigen::Index i = 0; i < positions.cols(); ++i) {
    out << "v " << positions(0, i) << ' ' << positions(1, i) << ' ' << positions(2, i) << '\n';
  }
  for (Eigen::Index i = 0; i < normals.cols(); ++i) {
    out << "vn " << normals(0, i) << ' ' << normals(1, i) << ' ' << normals(2, i) << '\n';
  }
  for (const auto& t : face.triangles) {
    out << "f " << t[0] + 1 << "//" << t[0] + 1 << ' ' << t[1] + 1 << "//" << t[1] + 1 << ' ' << t[2] + 1 << "//"
        << t[2] + 1 << '\n';
  }
  WriteFileAtomic(path, out.str());
}

MuscleRig ParseMuscleRig(const std::string& text, const std::string& source, int vertex_count) {
  const Json doc = ParseJson(text, source);
  CheckFormat(doc, "facecap.muscles", 1, source);
  MuscleRig rig;
  MergeRig(doc, source, &rig);
  ValidateRig(rig, source, vertex_count);
  return rig;
}

MuscleRig LoadMuscleRig(const std::filesystem::path& path, int vertex_count) {
  return ParseMuscleRig(ReadTextFile(path), path.string(), vertex_count);
}

std::string FormatMuscleRig(const MuscleRig& rig) {
  Json doc;
  doc["format"] = "facecap.muscles";
  doc["version"] = 1;
  doc["muscles"] = Json::array();
  for (const Muscle& m : rig.muscles) doc["muscles"].push_back(MuscleToJson(m));
  doc["jaw"] = {{"pivot", FromVec3(rig.jaw.pivot)},
                {"axis", FromVec3(rig.jaw.axis)},
                {"min_deg", rig.jaw.min_rad * kRadToDeg},
                {"max_deg", rig.jaw.max_rad * kRadToDeg}};
  doc["gaze"] = {{"yaw_min_deg", rig.gaze.yaw_min_rad * kRadToDeg},
                 {"yaw_max_deg", rig.gaze.yaw_max_rad * kRadToDeg},
                 {"pitch_min_deg", rig.gaze.pitch_min_rad * kRadToDeg},
                 {"pitch_max_deg", rig.gaze.pitch_max_rad * kRadToDeg}};
  doc["eyes"] = Json::array();
  for (const EyeSpec& e : rig.eyes) {
    Json eye = {{"name", e.name},
                {"centre", FromVec3(e.centre)},
                {"radius", e.radius},
                {"iris_radius", e.iris_radius},
                {"pupil_radius", e.pupil_radius},
                {"iris_colour", FromVec3(e.iris_colour.cast<double>())}};
    if (e.lid.valid()) {
      eye["lid"] = {{"upper", e.lid.upper},
                    {"lower", e.lid.lower},
                    {"inner", e.lid.inner},
                    {"outer", e.lid.outer},
                    {"upper_follow", e.lid.upper_follow},
                    {"lower_follow", e.lid.lower_follow},
                    {"shut_past_deg", e.lid.shut_past_deg}};
    }
    doc["eyes"].push_back(eye);
  }
  doc["markers"] = Json::array();
  for (const MarkerSpec& mk : rig.markers) {
    doc["markers"].push_back(
        {{"name", mk.name}, {"vertex", mk.vertex}, {"role", mk.role == MarkerRole::kAnchor ? "anchor" : "expression"}});
  }
  return doc.dump(2) + "\n";
}

void SaveMuscleRig(const MuscleRig& rig, const std::filesystem::path& path) {
  WriteFileAtomic(path, FormatMuscleRig(rig));
}

void SaveFaceAsset(const FaceModel& face, const ExpressionPresets& presets, const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw InputError(dir.string() + ": cannot create folder (" + ec.message() + ")");
  SaveDeformedObj(face, face.neutral, dir / "head.obj");
  SaveMuscleRig(face.rig, dir / "muscles.json");
  SavePresets(presets, face, dir / "presets.json");
  Json doc;
  doc["format"] = "facecap.face";
  doc["version"] = 1;
  doc["name"] = face.name;
  doc["units"] = face.units;
  doc["mm_per_unit"] = face.mm_per_unit;
  doc["mesh"] = "head.obj";
  doc["skin_colour"] = FromVec3(face.skin_colour.cast<double>());
  doc["jaw_weights"] = face.jaw_weights;
  doc["landmarks"] = face.landmarks;
  doc["muscles"] = "muscles.json";
  doc["presets"] = "presets.json";
  WriteFileAtomic(dir / "face.json", doc.dump(1) + "\n");
}

LoadedFace LoadFace(const std::string& spec) {
  if (spec.empty()) throw InputError("no face given (use default, geoface, geoface:DIR or a path)");
  if (spec == "default") return LoadFaceJson(AssetsDir() / "faces/default/face.json", {});
  if (spec == "geoface") return LoadFaceJson(AssetsDir() / "faces/geoface/face.json", {});
  if (spec.rfind("geoface:", 0) == 0) {
    const std::filesystem::path gdir = spec.substr(8);
    if (gdir.empty()) throw InputError("geoface: needs a folder, e.g. geoface:../shared/geoface");
    return LoadFaceJson(AssetsDir() / "faces/geoface/face.json", gdir);
  }
  const std::filesystem::path p = spec;
  if (!std::filesystem::exists(p)) {
    throw InputError(spec +
                     ": no such face (use default, geoface, geoface:DIR, a face.json, a "
                     "folder holding one, or an .obj/.ply/.off mesh)");
  }
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext == ".obj" || ext == ".ply" || ext == ".off" || ext == ".stl") {
    LoadedFace out;
    out.face.name = p.stem().string();
    out.face.source_dir = p.parent_path();
    out.face.SetMesh(LoadMesh(p));
    out.face.Validate();
    out.presets.Set("neutral", out.face.NeutralDofs());
    return out;
  }
  return LoadFaceJson(ResolveFaceJson(p), {});
}

}  // namespace facecap
