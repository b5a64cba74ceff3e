#include "muscle/geoface.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <numbers>
#include <set>
#include <sstream>

#include "util/csv.h"
#include "util/error.h"
#include "util/file_util.h"

namespace facecap {
namespace {

// Reads whitespace-separated tokens with their line numbers, for messages that cite the line.
class TokenReader {
 public:
  TokenReader(const std::filesystem::path& path, const std::string& text) : path_(path.string()) {
    std::istringstream in(text);
    std::string line;
    int line_no = 0;
    while (std::getline(in, line)) {
      ++line_no;
      std::istringstream ls(line);
      std::string tok;
      while (ls >> tok) tokens_.push_back({tok, line_no});
    }
  }
  bool AtEnd() const { return pos_ >= tokens_.size(); }
  int Line() const { return pos_ < tokens_.size() ? tokens_[pos_].line : LastLine(); }
  std::string Where() const { return path_ + ":" + std::to_string(Line()) + ": "; }

  std::string Word(const char* what) {
    if (AtEnd()) throw InputError(Where() + "file ends early; expected " + what);
    return tokens_[pos_++].text;
  }
  double Number(const char* what) {
    const std::string where = Where();
    const std::string tok = Word(what);
    double v = 0.0;
    if (ReadDouble(tok, &v) != NumberText::kNumber) {
      throw InputError(where + "expected " + what + ", found '" + tok + "'");
    }
    return v;
  }
  int Integer(const char* what) {
    const std::string where = Where();
    const double v = Number(what);
    if (v != std::floor(v) || std::abs(v) > 1e9) {
      throw InputError(where + "expected an integer " + what);
    }
    return static_cast<int>(v);
  }

 private:
  struct Token {
    std::string text;
    int line;
  };
  int LastLine() const { return tokens_.empty() ? 1 : tokens_.back().line; }
  std::string path_;
  std::vector<Token> tokens_;
  size_t pos_ = 0;
};

std::string ReadGeoFaceFile(const std::filesystem::path& path) {
  if (!std::filesystem::exists(path)) {
    throw InputError(path.string() +
                     ": GeoFace file not found; point FACECAP_GEOFACE_DIR (or the face asset's "
                     "geoface_dir) at the folder holding faceline.dat, index.dat and muscle.dat");
  }
  return ReadTextFile(path);
}

}  // namespace

std::filesystem::path GeoFaceDir(const std::filesystem::path& fallback) {
  if (const char* env = std::getenv("FACECAP_GEOFACE_DIR"); env && *env) return env;
  return fallback;
}

std::vector<Muscle> LoadGeoFaceMuscles(const std::filesystem::path& muscle_dat) {
  TokenReader in(muscle_dat, ReadGeoFaceFile(muscle_dat));
  const int count = in.Integer("the muscle count");
  if (count <= 0 || count > 1000) throw InputError(in.Where() + "implausible muscle count");
  std::vector<Muscle> muscles;
  for (int i = 0; i < count; ++i) {
    Muscle m;
    m.type = MuscleType::kLinear;
    m.profile = MuscleProfile::kWaters;
    m.name = in.Word("a muscle name");
    const std::string where = in.Where();
    for (int k = 0; k < 3; ++k) m.insertion[k] = in.Number("an insertion coordinate");
    for (int k = 0; k < 3; ++k) m.origin[k] = in.Number("an origin coordinate");
    m.rs = in.Number("Rs");
    m.rf = in.Number("Rf");
    m.zone_rad = in.Number("the zone angle") * std::numbers::pi / 180.0;
    m.max = in.Number("the clamp value");
    m.min = 0.0;
    try {
      m.Validate();
    } catch (const InputError& e) {
      throw InputError(where + e.what());
    }
    muscles.push_back(m);
  }
  // Twins: the same name with Left/Right (or L_/R_) swapped.
  for (Muscle& m : muscles) {
    for (const Muscle& other : muscles) {
      if (&other == &m) continue;
      auto strip = [](const std::string& s) {
        for (const char* p : {"Left_", "Right_", "L_", "R_"}) {
          if (s.rfind(p, 0) == 0) return s.substr(std::char_traits<char>::length(p));
        }
        return std::string();
      };
      const std::string sa = strip(m.name), sb = strip(other.name);
      if (!sa.empty() && sa == sb) m.mirror = other.name;
    }
  }
  return muscles;
}

GeoFaceData LoadGeoFace(const std::filesystem::path& dir) {
  GeoFaceData data;
  // Nodes of the left half.
  const auto nodes_path = dir / "faceline.dat";
  TokenReader nodes(nodes_path, ReadGeoFaceFile(nodes_path));
  const int n = nodes.Integer("the node count");
  if (n <= 0 || n > 1000000) throw InputError(nodes.Where() + "implausible node count");
  Eigen::Matrix3Xd half(3, n);
  for (int i = 0; i < n; ++i) {
    const std::string where = nodes.Where();
    for (int k = 0; k < 3; ++k) half(k, i) = nodes.Number("a node coordinate");
    if (half(0, i) > 1e-9) {
      throw InputError(where + "node " + std::to_string(i + 1) +
                       " has x > 0; faceline.dat holds the left half (x <= 0)");
    }
  }
  data.half_node_count = n;

  // Merge: reflect nodes off the mid-line.
  std::vector<int> mirror(n);
  std::vector<Eigen::Vector3d> all;
  all.reserve(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) all.push_back(half.col(i));
  for (int i = 0; i < n; ++i) {
    if (std::abs(half(0, i)) < 1e-9) {
      mirror[i] = i;
    } else {
      mirror[i] = static_cast<int>(all.size());
      all.emplace_back(-half(0, i), half(1, i), half(2, i));
    }
  }
  data.vertices.resize(3, static_cast<Eigen::Index>(all.size()));
  for (size_t i = 0; i < all.size(); ++i) data.vertices.col(static_cast<Eigen::Index>(i)) = all[i];
  data.mirror_of.assign(all.size(), 0);
  for (int i = 0; i < n; ++i) {
    data.mirror_of[i] = mirror[i];
    data.mirror_of[mirror[i]] = i;
  }

  // Polygons: split, reflect (first two corners swapped), drop duplicates.
  const auto index_path = dir / "index.dat";
  TokenReader polys(index_path, ReadGeoFaceFile(index_path));
  const int count = polys.Integer("the polygon count");
  if (count <= 0 || count > 1000000) throw InputError(polys.Where() + "implausible polygon count");
  std::set<std::array<int, 3>> seen;
  auto add = [&](int a, int b, int c) {
    if (a == b || b == c || a == c) return;
    std::array<int, 3> key{a, b, c};
    std::sort(key.begin(), key.end());
    if (!seen.insert(key).second) return;
    data.triangles.emplace_back(a, b, c);
  };
  std::vector<std::array<int, 3>> half_tris;
  for (int p = 0; p < count; ++p) {
    const std::string where = polys.Where();
    std::array<int, 4> idx{};
    for (int k = 0; k < 4; ++k) idx[k] = polys.Integer("a polygon index");
    const bool triangle = idx[0] == 1000;
    for (int k = triangle ? 1 : 0; k < 4; ++k) {
      if (idx[k] < 1 || idx[k] > n) {
        throw InputError(where + "node index " + std::to_string(idx[k]) + " outside 1.." + std::to_string(n));
      }
      --idx[k];
    }
    if (triangle) {
      half_tris.push_back({idx[1], idx[2], idx[3]});
    } else {
      half_tris.push_back({idx[0], idx[1], idx[2]});
      half_tris.push_back({idx[0], idx[2], idx[3]});
    }
  }
  for (const auto& t : half_tris) add(t[0], t[1], t[2]);
  for (const auto& t : half_tris) add(mirror[t[1]], mirror[t[0]], mirror[t[2]]);

  // Orient the surface toward the viewer (+z) if the file's winding is the other way.
  double z_area = 0.0;
  for (const auto& t : data.triangles) {
    const Eigen::Vector3d a = data.vertices.col(t[0]);
    z_area += (data.vertices.col(t[1]) - a).cross(data.vertices.col(t[2]) - a).z();
  }
  if (z_area < 0.0) {
    for (auto& t : data.triangles) std::swap(t[1], t[2]);
  }

  data.muscles = LoadGeoFaceMuscles(dir / "muscle.dat");
  return data;
}

}  // namespace facecap
