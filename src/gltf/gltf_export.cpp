#include "gltf/gltf_export.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <map>
#include <sstream>

#include "muscle/deformer.h"
#include "muscle/eyes.h"
#include "util/csv.h"
#include "util/error.h"
#include "util/file_util.h"

namespace facecap {
namespace {

using Json = nlohmann::json;

constexpr std::uint32_t kGlbMagic = 0x46546C67;   // "glTF"
constexpr std::uint32_t kChunkJson = 0x4E4F534A;  // "JSON"
constexpr std::uint32_t kChunkBin = 0x004E4942;   // "BIN\0"
constexpr int kFloat = 5126;
constexpr int kUnsignedByte = 5121;
constexpr int kUnsignedInt = 5125;
constexpr int kArrayBuffer = 34962;
constexpr int kElementArrayBuffer = 34963;

// The muscle contraction a morph target holds: its maximum (or its minimum when the range lies
// at or below 0), so that a morph weight of 1 is full contraction.
double FullContraction(const Muscle& m) { return m.max > 0.0 ? m.max : m.min; }

// A channel's displacement at weight 1, from the forward model at the neutral jaw. A product
// channel (a blink times a gaze) holds what the two together add beyond each alone, so that the
// viewer's sum b·B + w·L + b·w·X is the model exactly at b, w ∈ {0, 1}.
// `of` maps a deformed mesh to what is stored (its positions, or its unit normals); the result is
// that quantity's change.
Eigen::Matrix3Xd MorphDisplacement(const FaceModel& face, const FaceDeformer& deformer, const MorphChannel& c,
                                   const std::function<Eigen::Matrix3Xd(const Eigen::Matrix3Xd&)>& of) {
  const Eigen::Matrix3Xd rest = of(face.neutral);
  const auto change = [&](bool dof, bool pitch) {
    Eigen::VectorXd dofs = Eigen::VectorXd::Zero(face.DofCount());
    if (dof) dofs[c.dof] = c.full;
    if (pitch) dofs[c.pitch] = c.pitch_full;
    Eigen::Matrix3Xd moved;
    deformer.Deform(dofs, &moved);
    return Eigen::Matrix3Xd(of(moved) - rest);
  };
  if (c.dof >= 0 && c.pitch >= 0) return change(true, true) - change(true, false) - change(false, true);
  return change(c.dof >= 0, c.pitch >= 0);
}

Eigen::Matrix3Xd MorphDisplacement(const FaceModel& face, const FaceDeformer& deformer, const MorphChannel& c) {
  return MorphDisplacement(face, deformer, c, [](const Eigen::Matrix3Xd& p) { return p; });
}

// Appends typed arrays to the BIN chunk and records their bufferViews and accessors.
class GltfBuilder {
 public:
  Json doc;
  std::vector<std::uint8_t> bin;

  GltfBuilder() {
    doc["bufferViews"] = Json::array();
    doc["accessors"] = Json::array();
  }

  // A float accessor of `count` elements of `components` (1, 3 or 4): "SCALAR", "VEC3", "VEC4".
  // min/max are written when `bounds` (required for POSITION and animation inputs).
  int AddFloats(const std::vector<float>& data, int components, bool bounds, int target) {
    const int count = static_cast<int>(data.size()) / components;
    const int view = AddView(data.data(), data.size() * sizeof(float), target);
    Json a = {{"bufferView", view}, {"componentType", kFloat}, {"count", count}, {"type", TypeName(components)}};
    if (bounds) {
      Json lo = Json::array(), hi = Json::array();
      for (int c = 0; c < components; ++c) {
        float mn = std::numeric_limits<float>::max(), mx = std::numeric_limits<float>::lowest();
        for (size_t i = static_cast<size_t>(c); i < data.size(); i += static_cast<size_t>(components)) {
          mn = std::min(mn, data[i]);
          mx = std::max(mx, data[i]);
        }
        lo.push_back(mn);
        hi.push_back(mx);
      }
      a["min"] = lo;
      a["max"] = hi;
    }
    doc["accessors"].push_back(a);
    return static_cast<int>(doc["accessors"].size()) - 1;
  }

  int AddIndices(const std::vector<std::uint32_t>& data) {
    const int view = AddView(data.data(), data.size() * sizeof(std::uint32_t), kElementArrayBuffer);
    doc["accessors"].push_back(
        {{"bufferView", view}, {"componentType", kUnsignedInt}, {"count", data.size()}, {"type", "SCALAR"}});
    return static_cast<int>(doc["accessors"].size()) - 1;
  }

  int AddJoints(const std::vector<std::uint8_t>& data) {
    const int view = AddView(data.data(), data.size(), kArrayBuffer);
    doc["accessors"].push_back(
        {{"bufferView", view}, {"componentType", kUnsignedByte}, {"count", data.size() / 4}, {"type", "VEC4"}});
    return static_cast<int>(doc["accessors"].size()) - 1;
  }

  int AddMat4s(const std::vector<float>& data) {
    const int view = AddView(data.data(), data.size() * sizeof(float), -1);
    doc["accessors"].push_back(
        {{"bufferView", view}, {"componentType", kFloat}, {"count", data.size() / 16}, {"type", "MAT4"}});
    return static_cast<int>(doc["accessors"].size()) - 1;
  }

 private:
  static const char* TypeName(int components) { return components == 1 ? "SCALAR" : components == 3 ? "VEC3" : "VEC4"; }

  int AddView(const void* data, size_t bytes, int target) {
    while (bin.size() % 4 != 0) bin.push_back(0);
    const size_t offset = bin.size();
    const auto* p = static_cast<const std::uint8_t*>(data);
    bin.insert(bin.end(), p, p + bytes);
    Json v = {{"buffer", 0}, {"byteOffset", offset}, {"byteLength", bytes}};
    if (target > 0) v["target"] = target;
    doc["bufferViews"].push_back(v);
    return static_cast<int>(doc["bufferViews"].size()) - 1;
  }
};

std::vector<float> ToFloats(const Eigen::Matrix3Xd& m, double scale) {
  std::vector<float> out(static_cast<size_t>(m.size()));
  for (Eigen::Index i = 0; i < m.size(); ++i) out[static_cast<size_t>(i)] = static_cast<float>(m.data()[i] * scale);
  return out;
}

// Unit normals; an isolated vertex (zero normal) gets +z so that every NORMAL is unit length, as
// glTF requires.
Eigen::Matrix3Xd UnitNormals(const Eigen::Matrix3Xd& positions, const std::vector<Eigen::Vector3i>& tris) {
  Eigen::Matrix3Xd n;
  ComputeVertexNormals(positions, tris, &n);
  for (Eigen::Index v = 0; v < n.cols(); ++v) {
    const double len = n.col(v).norm();
    n.col(v) = len > 1e-12 ? Eigen::Vector3d(n.col(v) / len) : Eigen::Vector3d::UnitZ();
  }
  return n;
}

Json Vec3Json(const Eigen::Vector3d& v) { return Json::array({v.x(), v.y(), v.z()}); }

Eigen::Quaterniond JawRotation(const FaceModel& face, double theta) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(theta, face.rig.jaw.axis));
}

// The same rotation as FaceDeformer::EyeFromNeutral.
Eigen::Quaterniond EyeRotation(double yaw, double pitch) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()) *
                            Eigen::AngleAxisd(-pitch, Eigen::Vector3d::UnitX()));
}

void PushQuat(const Eigen::Quaterniond& q_in, std::vector<float>* out) {
  const Eigen::Quaterniond q = q_in.normalized();
  out->insert(out->end(), {static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(q.z()),
                           static_cast<float>(q.w())});
}

std::uint32_t ReadU32(const std::vector<std::uint8_t>& b, size_t at) {
  std::uint32_t v;
  std::memcpy(&v, b.data() + at, 4);
  return v;
}

void AppendU32(std::vector<std::uint8_t>* b, std::uint32_t v) {
  const auto* p = reinterpret_cast<const std::uint8_t*>(&v);
  b->insert(b->end(), p, p + 4);
}

}  // namespace

void GltfOptions::Check() const {
  if (eye_rings < 3 || eye_rings > 256 || eye_segments < 3 || eye_segments > 256) {
    throw InputError("glTF options: eye_rings and eye_segments must be in [3, 256]");
  }
}

std::string GltfSummary::Report() const {
  std::ostringstream s;
  s << vertices << " vertices, " << triangles << " triangles, " << morph_targets << " morph targets, " << joints
    << " joints, " << eyes << " eyes, " << keyframes << " keyframes over " << duration_s << " s, " << bytes << " bytes";
  return s.str();
}

namespace {

// Throws InputError on options out of range, a face without a mesh or with a muscle that has no
// morph target to export, or a performance that does not fit the face.
void CheckExportable(const FaceModel& face, const Performance* performance, const GltfOptions& options) {
  options.Check();
  if (face.VertexCount() == 0 || face.TriangleCount() == 0) {
    throw InputError("face '" + face.name + "': no mesh to export");
  }
  if (performance) performance->Validate(face.DofCount());
  for (const Muscle& m : face.rig.muscles) {
    if (FullContraction(m) == 0.0) {
      throw InputError("muscle '" + m.name + "': its range [" + std::to_string(m.min) + ", " + std::to_string(m.max) +
                       "] has no non-zero end to export as a morph target");
    }
  }
}

// What the parts of the GLB are built from.
struct GlbInput {
  const FaceModel& face;
  const GltfOptions& options;
  double scale;  // model units → metres
  bool eyes;     // eye meshes and gaze rotations
};

// Materials: skin, and the eyes' vertex colours over white.
Json Materials(const FaceModel& face) {
  const Eigen::Vector3f& sc = face.skin_colour;
  return Json::array(
      {{{"name", "skin"},
        {"pbrMetallicRoughness",
         {{"baseColorFactor", {sc.x(), sc.y(), sc.z(), 1.0}}, {"metallicFactor", 0.0}, {"roughnessFactor", 0.6}}}},
       {{"name", "eye"}, {"pbrMetallicRoughness", {{"metallicFactor", 0.0}, {"roughnessFactor", 0.2}}}}});
}

// The triangles' vertex indices, three per triangle.
std::vector<std::uint32_t> TriangleIndices(const std::vector<Eigen::Vector3i>& triangles) {
  std::vector<std::uint32_t> indices;
  indices.reserve(triangles.size() * 3);
  for (const Eigen::Vector3i& t : triangles) {
    for (int k = 0; k < 3; ++k) indices.push_back(static_cast<std::uint32_t>(t[k]));
  }
  return indices;
}

// The face mesh's attributes: the neutral POSITION and NORMAL, and the jaw skin's JOINTS_0 and
// WEIGHTS_0.
Json FacePrimitiveAttributes(const GlbInput& in, const Eigen::Matrix3Xd& normals, GltfBuilder* b) {
  const FaceModel& face = in.face;
  const int n = face.VertexCount();
  Json attributes;
  attributes["POSITION"] = b->AddFloats(ToFloats(face.neutral, in.scale), 3, true, kArrayBuffer);
  attributes["NORMAL"] = b->AddFloats(ToFloats(normals, 1.0), 3, false, kArrayBuffer);
  std::vector<std::uint8_t> joints(static_cast<size_t>(n) * 4, 0);
  std::vector<float> weights(static_cast<size_t>(n) * 4, 0.0f);
  for (int v = 0; v < n; ++v) {
    const float w = static_cast<float>(face.jaw_weights[static_cast<size_t>(v)]);
    // A joint slot with zero weight must name joint 0 (the validator warns otherwise).
    if (w > 0.0f) joints[static_cast<size_t>(v) * 4 + 1] = 1;
    weights[static_cast<size_t>(v) * 4] = 1.0f - w;
    weights[static_cast<size_t>(v) * 4 + 1] = w;
  }
  attributes["JOINTS_0"] = b->AddJoints(joints);
  attributes["WEIGHTS_0"] = b->AddFloats(weights, 4, false, kArrayBuffer);
  return attributes;
}

// The morph targets, one per MorphChannel, and their names.
struct MorphTargets {
  Json targets = Json::array();
  Json names = Json::array();
};

// The morph targets' displacements and, with options.morph_normals, their normals' changes.
MorphTargets AddMorphTargets(const GlbInput& in, GltfBuilder* b) {
  const FaceModel& face = in.face;
  FaceDeformer deformer(&face);
  MorphTargets morphs;
  for (const MorphChannel& c : MorphChannels(face)) {
    Json t;
    t["POSITION"] = b->AddFloats(ToFloats(MorphDisplacement(face, deformer, c), in.scale), 3, true, kArrayBuffer);
    if (in.options.morph_normals) {
      const auto unit_normals = [&](const Eigen::Matrix3Xd& p) { return UnitNormals(p, face.triangles); };
      t["NORMAL"] =
          b->AddFloats(ToFloats(MorphDisplacement(face, deformer, c, unit_normals), 1.0), 3, false, kArrayBuffer);
    }
    morphs.targets.push_back(t);
    morphs.names.push_back(c.name);
  }
  return morphs;
}

// Face mesh: its attributes, morph targets (named for Blender) and indices, in the skin material.
Json FacePrimitiveMesh(const GlbInput& in, GltfBuilder* b) {
  const FaceModel& face = in.face;
  const auto targets = MorphChannels(face).size();
  const Eigen::Matrix3Xd normals = UnitNormals(face.neutral, face.triangles);
  const std::vector<std::uint32_t> indices = TriangleIndices(face.triangles);
  const Json attributes = FacePrimitiveAttributes(in, normals, b);
  const MorphTargets morphs = AddMorphTargets(in, b);
  Json primitive = {{"attributes", attributes}, {"indices", b->AddIndices(indices)}, {"material", 0}, {"mode", 4}};
  Json face_mesh = {{"name", face.name.empty() ? "face" : face.name}, {"primitives", Json::array({primitive})}};
  if (targets > 0) {
    face_mesh["primitives"][0]["targets"] = morphs.targets;
    face_mesh["weights"] = std::vector<double>(targets, 0.0);
    face_mesh["extras"] = {{"targetNames", morphs.names}};  // Blender's shape key names
  }
  return face_mesh;
}

// An eye's mesh about its centre, appended to the document's meshes; gives its index there.
int AddEyeMesh(const GlbInput& in, const EyeSpec& e, GltfBuilder* b) {
  EyeMesh em = MakeEyeMesh(e, in.options.eye_rings, in.options.eye_segments);
  Eigen::Matrix3Xd local = em.positions.colwise() - e.centre;
  std::vector<float> colours(static_cast<size_t>(em.colours.size()));
  for (Eigen::Index i = 0; i < em.colours.size(); ++i)
    colours[static_cast<size_t>(i)] = std::clamp(em.colours.data()[i], 0.0f, 1.0f);
  const std::vector<std::uint32_t> eye_idx = TriangleIndices(em.triangles);
  Eigen::Matrix3Xd en = em.normals;
  for (Eigen::Index v = 0; v < en.cols(); ++v) {
    const double len = en.col(v).norm();
    en.col(v) = len > 1e-12 ? Eigen::Vector3d(en.col(v) / len) : Eigen::Vector3d::UnitZ();
  }
  Json ea;
  ea["POSITION"] = b->AddFloats(ToFloats(local, in.scale), 3, true, kArrayBuffer);
  ea["NORMAL"] = b->AddFloats(ToFloats(en, 1.0), 3, false, kArrayBuffer);
  ea["COLOR_0"] = b->AddFloats(colours, 3, false, kArrayBuffer);
  b->doc["meshes"].push_back(
      {{"name", e.name},
       {"primitives",
        Json::array({{{"attributes", ea}, {"indices", b->AddIndices(eye_idx)}, {"material", 1}, {"mode", 4}}})}});
  return static_cast<int>(b->doc["meshes"].size()) - 1;
}

// Nodes: 0 head (skeleton root), 1 jaw (child of head, at the pivot), 2 the skinned face,
// then one node per eye (children of head). Adds the nodes and the scene; gives the eye nodes.
std::vector<int> AddNodes(const GlbInput& in, GltfBuilder* b) {
  const FaceModel& face = in.face;
  const Eigen::Vector3d pivot = face.rig.jaw.pivot * in.scale;
  Json nodes = Json::array();
  nodes.push_back({{"name", "head"}, {"children", Json::array({1})}});
  nodes.push_back({{"name", "jaw"}, {"translation", Vec3Json(pivot)}});
  nodes.push_back({{"name", face.name.empty() ? "face" : face.name}, {"mesh", 0}, {"skin", 0}});
  std::vector<int> eye_nodes;
  if (in.eyes) {
    for (const EyeSpec& e : face.rig.eyes) {
      const int mesh = AddEyeMesh(in, e, b);
      eye_nodes.push_back(static_cast<int>(nodes.size()));
      nodes.push_back({{"name", e.name}, {"mesh", mesh}, {"translation", Vec3Json(e.centre * in.scale)}});
      nodes[0]["children"].push_back(eye_nodes.back());
    }
  }
  b->doc["nodes"] = nodes;
  b->doc["scenes"] = Json::array({{{"name", "facecap"}, {"nodes", Json::array({0, 2})}}});
  b->doc["scene"] = 0;
  return eye_nodes;
}

// Skin: inverse bind matrices (column-major): identity for head, translate(−pivot) for jaw.
void AddSkin(const GlbInput& in, GltfBuilder* b) {
  const Eigen::Vector3d pivot = in.face.rig.jaw.pivot * in.scale;
  std::vector<float> ibm(32, 0.0f);
  // Two column-major 4 × 4 matrices: the head joint's identity, then the jaw's translation by −pivot.
  for (size_t j = 0; j < 2; ++j) {
    for (size_t k = 0; k < 4; ++k) ibm[j * 16 + k * 5] = 1.0f;
  }
  for (size_t k = 0; k < 3; ++k) ibm[16 + 12 + k] = static_cast<float>(-pivot[static_cast<Eigen::Index>(k)]);
  b->doc["skins"] = Json::array(
      {{{"name", "facecap_rig"}, {"joints", {0, 1}}, {"skeleton", 0}, {"inverseBindMatrices", b->AddMat4s(ibm)}}});
}

// The animation's length: keyframes kept and the last one's time (s).
struct AnimationSpan {
  int keyframes = 0;
  double duration = 0.0;
};

// The performance as one animation: morph weights, jaw rotation and eye rotations over time.
AnimationSpan AddAnimation(const GlbInput& in, const Performance& p, const std::vector<int>& eye_nodes,
                           GltfBuilder* b) {
  const FaceModel& face = in.face;
  const std::vector<MorphChannel> morphs = MorphChannels(face);
  const double t0 = p.times.front();
  std::vector<float> times;
  std::vector<size_t> keys;  // performance keys kept (float times must stay increasing)
  for (size_t i = 0; i < p.times.size(); ++i) {
    const float t = static_cast<float>(p.times[i] - t0);
    if (!times.empty() && !(t > times.back())) continue;
    times.push_back(t);
    keys.push_back(i);
  }
  AnimationSpan span;
  span.keyframes = static_cast<int>(keys.size());
  span.duration = times.back();
  const int input = b->AddFloats(times, 1, true, -1);
  const char* interp = p.interpolation == Interpolation::kStep ? "STEP" : "LINEAR";
  Json samplers = Json::array(), channels = Json::array();
  auto add = [&](int node, const char* path, const std::vector<float>& values, int components) {
    samplers.push_back(
        {{"input", input}, {"output", b->AddFloats(values, components, false, -1)}, {"interpolation", interp}});
    channels.push_back(
        {{"sampler", static_cast<int>(samplers.size()) - 1}, {"target", {{"node", node}, {"path", path}}}});
  };
  if (!morphs.empty()) {
    std::vector<float> w;
    for (size_t i : keys) {
      const Eigen::VectorXd d = face.ClampDofs(p.dofs[i]);
      for (const MorphChannel& c : morphs) w.push_back(static_cast<float>(c.Weight(d)));
    }
    add(2, "weights", w, 1);
  }
  std::vector<float> jaw;
  for (size_t i : keys) PushQuat(JawRotation(face, face.ClampDofs(p.dofs[i])[face.JawDof()]), &jaw);
  add(1, "rotation", jaw, 4);
  if (in.eyes) {
    std::vector<float> eye;
    for (size_t i : keys) {
      const Eigen::VectorXd d = face.ClampDofs(p.dofs[i]);
      PushQuat(EyeRotation(d[face.GazeYawDof()], d[face.GazePitchDof()]), &eye);
    }
    for (int node : eye_nodes) add(node, "rotation", eye, 4);
  }
  b->doc["animations"] = Json::array({{{"name", "performance"}, {"samplers", samplers}, {"channels", channels}}});
  return span;
}

// The GLB container: the 12-byte header, the JSON chunk (the document, given its one buffer) and
// the BIN chunk, each padded to 4 bytes.
std::vector<std::uint8_t> PackGlb(GltfBuilder* b) {
  Json& doc = b->doc;
  while (b->bin.size() % 4 != 0) b->bin.push_back(0);
  doc["buffers"] = Json::array({{{"byteLength", b->bin.size()}}});
  std::string json = doc.dump();
  while (json.size() % 4 != 0) json.push_back(' ');

  std::vector<std::uint8_t> out;
  const std::uint32_t total = static_cast<std::uint32_t>(12 + 8 + json.size() + 8 + b->bin.size());
  AppendU32(&out, kGlbMagic);
  AppendU32(&out, 2);
  AppendU32(&out, total);
  AppendU32(&out, static_cast<std::uint32_t>(json.size()));
  AppendU32(&out, kChunkJson);
  out.insert(out.end(), json.begin(), json.end());
  AppendU32(&out, static_cast<std::uint32_t>(b->bin.size()));
  AppendU32(&out, kChunkBin);
  out.insert(out.end(), b->bin.begin(), b->bin.end());
  return out;
}

}  // namespace

std::vector<std::uint8_t> BuildGlb(const FaceModel& face, const Performance* performance, const GltfOptions& options,
                                   GltfSummary* summary) {
  CheckExportable(face, performance, options);
  const GlbInput in{face, options, face.mm_per_unit / 1000.0, options.include_eyes && face.HasGaze()};
  GltfBuilder b;
  Json& doc = b.doc;
  doc["asset"] = {{"version", "2.0"}, {"generator", std::string("facecap ") + FACECAP_VERSION}};
  doc["materials"] = Materials(face);
  const Json face_mesh = FacePrimitiveMesh(in, &b);
  doc["meshes"] = Json::array({face_mesh});
  const std::vector<int> eye_nodes = AddNodes(in, &b);
  AddSkin(in, &b);
  AnimationSpan span;
  if (performance) span = AddAnimation(in, *performance, eye_nodes, &b);
  std::vector<std::uint8_t> out = PackGlb(&b);

  if (summary) {
    summary->vertices = face.VertexCount();
    summary->triangles = face.TriangleCount();
    summary->morph_targets = static_cast<int>(MorphChannels(face).size());
    summary->joints = 2;
    summary->eyes = in.eyes ? static_cast<int>(face.rig.eyes.size()) : 0;
    summary->keyframes = span.keyframes;
    summary->duration_s = span.duration;
    summary->bytes = out.size();
  }
  return out;
}

GltfSummary ExportGltf(const LoadedFace& loaded, const Performance* performance, const std::filesystem::path& out_glb,
                       const GltfOptions& options) {
  GltfSummary summary;
  const std::vector<std::uint8_t> bytes = BuildGlb(loaded.face, performance, options, &summary);
  WriteFileAtomic(out_glb, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
  return summary;
}

Glb ParseGlb(const std::vector<std::uint8_t>& bytes, const std::string& source) {
  if (bytes.size() < 20)
    throw InputError(source + ": too short for a GLB file (" + std::to_string(bytes.size()) + " bytes)");
  if (ReadU32(bytes, 0) != kGlbMagic) throw InputError(source + ": not a GLB file (no 'glTF' magic)");
  if (ReadU32(bytes, 4) != 2)
    throw InputError(source + ": GLB version " + std::to_string(ReadU32(bytes, 4)) + ", expected 2");
  if (ReadU32(bytes, 8) != bytes.size()) throw InputError(source + ": header length disagrees with the file size");
  Glb glb;
  size_t at = 12;
  bool have_json = false;
  while (at + 8 <= bytes.size()) {
    const std::uint32_t len = ReadU32(bytes, at);
    const std::uint32_t type = ReadU32(bytes, at + 4);
    if (at + 8 + len > bytes.size())
      throw InputError(source + ": chunk at byte " + std::to_string(at) + " runs past the end");
    const auto begin = bytes.begin() + static_cast<std::ptrdiff_t>(at + 8);
    if (type == kChunkJson && !have_json) {
      try {
        glb.json = Json::parse(begin, begin + len);
      } catch (const Json::exception& e) {
        throw InputError(source + ": JSON chunk: " + e.what());
      }
      have_json = true;
    } else if (type == kChunkBin) {
      glb.bin.assign(begin, begin + len);
    }
    at += 8 + len;
  }
  if (!have_json) throw InputError(source + ": no JSON chunk");
  return glb;
}

Glb ReadGlb(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string() + ": cannot open");
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return ParseGlb(bytes, path.string());
}

double MorphChannel::Weight(const Eigen::VectorXd& dofs) const {
  const double by_dof = dof >= 0 ? dofs[dof] / full : 1.0;
  return pitch >= 0 ? by_dof * std::max(0.0, dofs[pitch] / pitch_full) : by_dof;
}

std::vector<MorphChannel> MorphChannels(const FaceModel& face) {
  std::vector<MorphChannel> out;
  out.reserve(face.rig.muscles.size() + 3 * face.rig.eyes.size() + 2);  // muscles, blinks, looks
  const std::vector<Dof> info = face.Dofs();
  for (int m = 0; m < static_cast<int>(face.rig.muscles.size()); ++m) {
    out.push_back({info[static_cast<size_t>(m)].name, m, FullContraction(face.rig.muscles[static_cast<size_t>(m)])});
  }
  std::vector<int> blinks;
  for (int e = 0; e < static_cast<int>(face.rig.eyes.size()); ++e) {
    if (face.LidDof(e) >= 0) blinks.push_back(face.LidDof(e));
  }
  for (const int b : blinks) out.push_back({info[static_cast<size_t>(b)].name, b, 1.0});
  if (blinks.empty() || !face.HasGaze()) return out;
  const int pitch = face.GazePitchDof();
  const Dof& p = info[static_cast<size_t>(pitch)];
  const std::pair<const char*, double> looks[] = {{"look_up", p.max}, {"look_down", p.min}};
  for (const auto& [look, full] : looks) {
    if (full != 0.0) out.push_back({look, -1, 1.0, pitch, full});
  }
  for (const int b : blinks) {
    for (const auto& [look, full] : looks) {
      if (full != 0.0) out.push_back({info[static_cast<size_t>(b)].name + "_" + look, b, 1.0, pitch, full});
    }
  }
  return out;
}

GltfPoseModel::GltfPoseModel(const FaceModel& face) : face_(&face), channels_(MorphChannels(face)) {
  FaceDeformer deformer(&face);
  for (const MorphChannel& c : channels_) targets_.push_back(MorphDisplacement(face, deformer, c));
}

void GltfPoseModel::Pose(const Eigen::VectorXd& dofs_in, Eigen::Matrix3Xd* positions) const {
  const FaceModel& face = *face_;
  const Eigen::VectorXd dofs = face.ClampDofs(dofs_in);
  Eigen::Matrix3Xd morphed = face.neutral;
  for (size_t t = 0; t < targets_.size(); ++t) morphed += channels_[t].Weight(dofs) * targets_[t];
  const Eigen::Matrix3d r = JawRotation(face, dofs[face.JawDof()]).toRotationMatrix();
  const Eigen::Vector3d& c = face.rig.jaw.pivot;
  positions->resize(3, morphed.cols());
  for (Eigen::Index v = 0; v < morphed.cols(); ++v) {
    const double w = face.jaw_weights[static_cast<size_t>(v)];
    const Eigen::Vector3d p = morphed.col(v);
    positions->col(v) = (1.0 - w) * p + w * (c + r * (p - c));
  }
}

LinearisationError MeasureGltfLinearisation(const LoadedFace& loaded) {
  const FaceModel& face = loaded.face;
  FaceDeformer deformer(&face);
  GltfPoseModel pose(face);
  LinearisationError e;
  double se = 0.0;
  long count = 0;
  Eigen::Matrix3Xd truth, gltf;
  for (size_t i = 0; i < loaded.presets.names.size(); ++i) {
    deformer.Deform(loaded.presets.dofs[i], &truth);
    pose.Pose(loaded.presets.dofs[i], &gltf);
    for (Eigen::Index v = 0; v < truth.cols(); ++v) {
      const double d = (truth.col(v) - gltf.col(v)).norm() * face.mm_per_unit;
      se += d * d;
      ++count;
      if (d > e.max_mm) {
        e.max_mm = d;
        e.worst_preset = loaded.presets.names[i];
      }
    }
    Eigen::VectorXd jaw_only = face.NeutralDofs();
    jaw_only[face.JawDof()] = loaded.presets.dofs[i][face.JawDof()];
    deformer.Deform(jaw_only, &truth);
    pose.Pose(jaw_only, &gltf);
    e.jaw_only_max_mm = std::max(e.jaw_only_max_mm, (truth - gltf).colwise().norm().maxCoeff() * face.mm_per_unit);
  }
  e.rms_mm = count > 0 ? std::sqrt(se / static_cast<double>(count)) : 0.0;
  return e;
}

}  // namespace facecap
