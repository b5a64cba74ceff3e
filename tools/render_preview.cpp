// render_preview — development tool: software preview of a facecap face (default head and its
// presets). Part of the facecap project; written for it.
//
// Build (standalone: C++20, the standard library, Eigen 3 and nlohmann-json headers):
//   g++ -std=c++20 -O2 -I/usr/include/eigen3 tools/render_preview.cpp -o /tmp/render_preview
// Run:
//   /tmp/render_preview --face assets/faces/default/face.json --view front --preset happiness \
//       --out /tmp/happiness.png
// Options:
//   --face FILE        face.json (mesh, jaw weights, muscles, eyes and presets are read from it)
//   --obj FILE         render a bare OBJ instead (no deformation, no eyes unless --eye is given)
//   --eye X Y Z R      add an eyeball (repeatable; with --face the eyes of muscles.json are used)
//   --view V           front | three_quarter | side | three_quarter_right | side_right | top | below
//   --preset NAME      apply a preset of presets.json (default: neutral)
//   --dof NAME=VALUE   set a DOF (repeatable, after the preset; jaw/gaze in radians)
//   --size N           image size in pixels (default 800)
//   --wire             draw the triangle edges
//   --zoom Z           magnify (default 1: the whole head and neck)
//   --target X Y Z     the point the camera looks at (default 0 -20 0)
//   --cavity A B       vertices A..B are inner surfaces (mouth/eye pockets), drawn darker red
//   --markers          draw the markers of muscles.json as blue dots
//   --out FILE.png     output (a PPM is written next to it and converted with ImageMagick)
//
// Deformation is the forward model of docs/method.md §4: the jaw (§3) rotates every vertex about
// the pivot by w*theta, then every muscle's displacement (§1 paper/waters linear, §2 ellipsoid) is
// evaluated at the jaw-rotated position and added.

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

using V3 = Eigen::Vector3d;
using json = nlohmann::json;
static const double PI = 3.14159265358979323846;

struct Tri { std::array<V3, 3> p, n; std::array<V3, 3> col; };

static std::string dirOf(const std::string& path) {
  auto k = path.find_last_of('/');
  return k == std::string::npos ? std::string(".") : path.substr(0, k);
}
static json readJson(const std::string& path) {
  std::ifstream in(path);
  if (!in) { std::fprintf(stderr, "cannot read %s\n", path.c_str()); std::exit(1); }
  return json::parse(in);
}
static V3 jv(const json& j) { return V3(j[0].get<double>(), j[1].get<double>(), j[2].get<double>()); }

static void readObj(const std::string& path, std::vector<V3>& v, std::vector<std::array<int, 3>>& f) {
  std::ifstream in(path);
  if (!in) { std::fprintf(stderr, "cannot read %s\n", path.c_str()); std::exit(1); }
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ss(line);
    std::string t;
    ss >> t;
    if (t == "v") { double x, y, z; ss >> x >> y >> z; v.push_back(V3(x, y, z)); }
    else if (t == "f") {
      std::vector<int> idx;
      std::string w;
      while (ss >> w) idx.push_back(std::stoi(w.substr(0, w.find('/'))) - 1);
      for (size_t k = 1; k + 1 < idx.size(); ++k) f.push_back({idx[0], idx[k], idx[k + 1]});
    }
  }
}

struct Muscle {
  std::string name, type, profile;
  V3 o, i, c, s;
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();
  double zone = 0, rs = 0, rf = 0, fs = 0.5;
};

static V3 muscleDelta(const Muscle& m, const V3& p, double k) {
  if (k == 0) return V3::Zero();
  if (m.type == "linear") {
    V3 mm = m.i - m.o, q = p - m.o;
    double D = q.norm();
    if (D <= 0 || D > m.rf) return V3::Zero();
    double ca = mm.dot(q) / (mm.norm() * D), cw = std::cos(m.zone * PI / 180);
    if (ca < cw) return V3::Zero();
    if (m.profile == "waters") {
      double A = 1 - ca / cw;
      double R = D < m.rs ? 1.0 : std::cos(PI / 2 * (D - m.rs) / (m.rf - m.rs));
      return k * A * R * q;
    }
    double A = (ca - cw) / (1 - cw);
    double R = D < m.rs ? std::cos(PI / 2 * (1 - D / m.rs)) : std::cos(PI / 2 * (D - m.rs) / (m.rf - m.rs));
    return -k * A * R * q / D;
  }
  V3 d = m.axes * (p - m.c);
  double rho = std::sqrt(std::pow(d.x() / m.s.x(), 2) + std::pow(d.y() / m.s.y(), 2) + std::pow(d.z() / m.s.z(), 2));
  if (rho <= 0 || rho > 1) return V3::Zero();
  double R = rho < m.fs ? std::cos(PI / 2 * (1 - rho / m.fs)) : std::cos(PI / 2 * (rho - m.fs) / (1 - m.fs));
  V3 cp = m.c - p;
  if (cp.norm() <= 0) return V3::Zero();
  return k * R * cp / cp.norm();
}

int main(int argc, char** argv) {
  std::string facePath, objPath, view = "front", preset = "neutral", out = "/tmp/preview.png";
  std::vector<std::pair<std::string, double>> dofs;
  std::vector<std::pair<V3, double>> eyes;
  int size = 800, cavA = -1, cavB = -2;
  bool wire = false, showMarkers = false;
  double zoom = 1.0;
  V3 target(0, -20, 0);
  for (int a = 1; a < argc; ++a) {
    std::string s = argv[a];
    auto next = [&]() { if (a + 1 >= argc) { std::fprintf(stderr, "missing value for %s\n", s.c_str()); std::exit(2); } return std::string(argv[++a]); };
    if (s == "--face") facePath = next();
    else if (s == "--obj") objPath = next();
    else if (s == "--view") view = next();
    else if (s == "--preset") preset = next();
    else if (s == "--out") out = next();
    else if (s == "--size") size = std::stoi(next());
    else if (s == "--wire") wire = true;
    else if (s == "--zoom") zoom = std::stod(next());
    else if (s == "--target") { double x = std::stod(next()), y = std::stod(next()), z = std::stod(next()); target = V3(x, y, z); }
    else if (s == "--markers") showMarkers = true;
    else if (s == "--cavity") { cavA = std::stoi(next()); cavB = std::stoi(next()); }
    else if (s == "--eye") { double x = std::stod(next()), y = std::stod(next()), z = std::stod(next()), r = std::stod(next()); eyes.push_back({V3(x, y, z), r}); }
    else if (s == "--dof") { std::string kv = next(); auto e = kv.find('='); dofs.push_back({kv.substr(0, e), std::stod(kv.substr(e + 1))}); }
    else { std::fprintf(stderr, "unknown option %s\n", s.c_str()); return 2; }
  }
  std::vector<V3> V;
  std::vector<std::array<int, 3>> F;
  std::vector<double> W;
  std::vector<Muscle> muscles;
  std::map<std::string, double> dofv;
  V3 pivot(0, 0, 0), axis(1, 0, 0);
  V3 irisCol(0.3, 0.45, 0.6);
  std::vector<double> irisR, pupilR;
  std::vector<int> markerV;
  std::vector<V3> eyeCol;
  if (!facePath.empty()) {
    json face = readJson(facePath);
    std::string dir = dirOf(facePath);
    readObj(dir + "/" + face["mesh"].get<std::string>(), V, F);
    for (auto& w : face["jaw_weights"]) W.push_back(w.get<double>());
    json mj = readJson(dir + "/" + face["muscles"].get<std::string>());
    for (auto& m : mj["muscles"]) {
      Muscle x;
      x.name = m["name"];
      x.type = m["type"];
      if (x.type == "linear") {
        x.profile = m.value("profile", std::string("paper"));
        x.o = jv(m["origin"]); x.i = jv(m["insertion"]);
        x.zone = m["zone_deg"]; x.rs = m["rs"]; x.rf = m["rf"];
      } else {
        x.c = jv(m["centre"]); x.s = jv(m["semi_axes"]);
        if (m.contains("axes")) for (int r = 0; r < 3; ++r) x.axes.row(r) = jv(m["axes"][r]).transpose();
        x.fs = m.value("falloff_start", 0.5);
      }
      muscles.push_back(x);
    }
    pivot = jv(mj["jaw"]["pivot"]);
    axis = jv(mj["jaw"]["axis"]).normalized();
    for (auto& e : mj["eyes"]) {
      eyes.push_back({jv(e["centre"]), e["radius"].get<double>()});
      irisR.push_back(e.value("iris_radius", 6.0));
      pupilR.push_back(e.value("pupil_radius", 2.5));
      eyeCol.push_back(e.contains("iris_colour") ? jv(e["iris_colour"]) : irisCol);
    }
    for (auto& m : mj["markers"]) markerV.push_back(m["vertex"].get<int>());
    json pj = readJson(dir + "/" + face["presets"].get<std::string>());
    if (!pj["presets"].contains(preset)) { std::fprintf(stderr, "no preset %s\n", preset.c_str()); return 1; }
    for (auto& [k, v] : pj["presets"][preset].items()) dofv[k] = v.get<double>();
  } else if (!objPath.empty()) {
    readObj(objPath, V, F);
  } else {
    std::fprintf(stderr, "need --face or --obj\n");
    return 2;
  }
  for (auto& [k, v] : dofs) dofv[k] = v;
  // ---- forward model ----
  double theta = dofv.count("jaw") ? dofv["jaw"] : 0.0;
  std::vector<V3> P(V.size());
  for (size_t k = 0; k < V.size(); ++k) {
    double w = k < W.size() ? W[k] : 0.0;
    Eigen::Matrix3d R = Eigen::AngleAxisd(w * theta, axis).toRotationMatrix();
    P[k] = pivot + R * (V[k] - pivot);
  }
  std::vector<V3> Q = P;
  for (auto& m : muscles) {
    double kk = dofv.count(m.name) ? dofv[m.name] : 0.0;
    if (kk == 0) continue;
    for (size_t v = 0; v < V.size(); ++v) Q[v] += muscleDelta(m, P[v], kk);
  }
  double yaw = dofv.count("gaze_yaw") ? dofv["gaze_yaw"] : 0.0, pitch = dofv.count("gaze_pitch") ? dofv["gaze_pitch"] : 0.0;
  // ---- normals ----
  std::vector<V3> N(Q.size(), V3::Zero());
  for (auto& t : F) {
    V3 c = (Q[t[1]] - Q[t[0]]).cross(Q[t[2]] - Q[t[0]]);
    for (int e = 0; e < 3; ++e) N[t[e]] += c;
  }
  for (auto& n : N) if (n.norm() > 0) n.normalize();
  std::vector<Tri> tris;
  const V3 skin(0.87, 0.69, 0.58), cav(0.45, 0.16, 0.16);
  for (auto& t : F) {
    Tri x;
    for (int e = 0; e < 3; ++e) {
      x.p[e] = Q[t[e]]; x.n[e] = N[t[e]];
      x.col[e] = (t[e] >= cavA && t[e] <= cavB) ? cav : skin;
    }
    tris.push_back(x);
  }
  // eyeballs
  for (size_t e = 0; e < eyes.size(); ++e) {
    V3 c = eyes[e].first;
    double r = eyes[e].second;
    double ir = e < irisR.size() ? irisR[e] : 6.0, pr = e < pupilR.size() ? pupilR[e] : 2.5;
    V3 icol = e < eyeCol.size() ? eyeCol[e] : irisCol;
    Eigen::Matrix3d G = (Eigen::AngleAxisd(yaw, V3(0, 1, 0)) * Eigen::AngleAxisd(pitch, V3(1, 0, 0))).toRotationMatrix();
    const int NU = 64, NVv = 48;
    auto pt = [&](int a, int b) {  // b polar from +z
      double th = PI * b / NVv, ph = 2 * PI * a / NU;
      return V3(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
    };
    auto colAt = [&](const V3& u) {
      double s = std::sqrt(std::max(0.0, 1 - u.z() * u.z())) * r;
      if (u.z() > 0 && s < pr) return V3(0.03, 0.03, 0.03);
      if (u.z() > 0 && s < ir) return icol;
      return V3(0.93, 0.92, 0.9);
    };
    for (int a = 0; a < NU; ++a)
      for (int b = 0; b < NVv; ++b) {
        V3 u00 = pt(a, b), u10 = pt(a + 1, b), u01 = pt(a, b + 1), u11 = pt(a + 1, b + 1);
        for (int h = 0; h < 2; ++h) {
          std::array<V3, 3> u = h == 0 ? std::array<V3, 3>{u00, u01, u11} : std::array<V3, 3>{u00, u11, u10};
          Tri x;
          V3 cc = (u[0] + u[1] + u[2]).normalized();
          for (int q = 0; q < 3; ++q) { x.p[q] = c + G * (r * u[q]); x.n[q] = G * u[q]; x.col[q] = colAt(cc); }
          tris.push_back(x);
        }
      }
  }
  // markers as small blue octahedra
  if (showMarkers)
    for (int mv : markerV) {
      V3 c = Q[mv] + 1.0 * N[mv];
      double r = 2.2;
      V3 ax[6] = {V3(r, 0, 0), V3(-r, 0, 0), V3(0, r, 0), V3(0, -r, 0), V3(0, 0, r), V3(0, 0, -r)};
      int fo[8][3] = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
      for (auto& f : fo) {
        Tri x;
        for (int q = 0; q < 3; ++q) { x.p[q] = c + ax[f[q]]; x.n[q] = ax[f[q]].normalized(); x.col[q] = V3(0.1, 0.25, 0.95); }
        tris.push_back(x);
      }
    }
  // ---- camera ----
  double yawCam = 0, pitchCam = 0;
  if (view == "three_quarter") yawCam = -40;
  else if (view == "three_quarter_right") yawCam = 40;
  else if (view == "side") yawCam = -90;
  else if (view == "side_right") yawCam = 90;
  else if (view == "top") pitchCam = 60;
  else if (view == "below") pitchCam = -40;
  else if (view != "front") { std::fprintf(stderr, "unknown view %s\n", view.c_str()); return 2; }
  const double dist = 900;
  V3 camDir = V3(std::sin(yawCam * PI / 180) * std::cos(pitchCam * PI / 180), std::sin(pitchCam * PI / 180),
                 std::cos(yawCam * PI / 180) * std::cos(pitchCam * PI / 180));
  V3 eye = target + dist * camDir;
  V3 fwd = (target - eye).normalized();
  V3 right = fwd.cross(V3(0, 1, 0));
  if (right.norm() < 1e-6) right = V3(1, 0, 0);
  right.normalize();
  V3 up = right.cross(fwd);
  const int S = size * 2;  // 2x supersampling
  const double f = S / (2 * std::tan(11.0 * PI / 180)) * zoom;  // ~22 degree field of view
  std::vector<float> zb(S * S, 1e30f);
  std::vector<V3> img(S * S);
  for (int y = 0; y < S; ++y)
    for (int x = 0; x < S; ++x) { double t = (double)y / S; img[y * S + x] = V3(0.80, 0.82, 0.86) * (1 - 0.25 * t); }
  V3 L1 = V3(-0.45, 0.55, 0.75).normalized(), L2 = V3(0.7, 0.1, 0.5).normalized();
  for (auto& t : tris) {
    std::array<double, 3> sx, sy, sz;
    bool ok = true;
    for (int e = 0; e < 3; ++e) {
      V3 d = t.p[e] - eye;
      double z = d.dot(fwd);
      if (z < 1) { ok = false; break; }
      sx[e] = S / 2.0 + f * d.dot(right) / z;
      sy[e] = S / 2.0 - f * d.dot(up) / z;
      sz[e] = z;
    }
    if (!ok) continue;
    double area = (sx[1] - sx[0]) * (sy[2] - sy[0]) - (sx[2] - sx[0]) * (sy[1] - sy[0]);
    if (std::fabs(area) < 1e-12) continue;
    int x0 = std::max(0, (int)std::floor(std::min({sx[0], sx[1], sx[2]})));
    int x1 = std::min(S - 1, (int)std::ceil(std::max({sx[0], sx[1], sx[2]})));
    int y0 = std::max(0, (int)std::floor(std::min({sy[0], sy[1], sy[2]})));
    int y1 = std::min(S - 1, (int)std::ceil(std::max({sy[0], sy[1], sy[2]})));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        double px = x + 0.5, py = y + 0.5;
        double w0 = ((sx[1] - px) * (sy[2] - py) - (sx[2] - px) * (sy[1] - py)) / area;
        double w1 = ((sx[2] - px) * (sy[0] - py) - (sx[0] - px) * (sy[2] - py)) / area;
        double w2 = 1 - w0 - w1;
        if (w0 < 0 || w1 < 0 || w2 < 0) continue;
        // perspective-correct depth
        double iz = w0 / sz[0] + w1 / sz[1] + w2 / sz[2];
        float z = (float)(1.0 / iz);
        if (z >= zb[y * S + x]) continue;
        zb[y * S + x] = z;
        double b0 = w0 / sz[0] / iz, b1 = w1 / sz[1] / iz, b2 = w2 / sz[2] / iz;
        V3 n = (b0 * t.n[0] + b1 * t.n[1] + b2 * t.n[2]).normalized();
        V3 col = b0 * t.col[0] + b1 * t.col[1] + b2 * t.col[2];
        V3 pos = b0 * t.p[0] + b1 * t.p[1] + b2 * t.p[2];
        V3 toEye = (eye - pos).normalized();
        if (n.dot(toEye) < 0) { n = -n; col *= 0.35; }  // back faces dark
        double diff = 0.72 * std::max(0.0, n.dot(L1)) + 0.25 * std::max(0.0, n.dot(L2));
        V3 h = (L1 + toEye).normalized();
        double spec = 0.08 * std::pow(std::max(0.0, n.dot(h)), 30);
        V3 c = col * (0.28 + diff) + V3(spec, spec, spec);
        if (wire && std::min({w0, w1, w2}) * std::fabs(area) / std::max({std::hypot(sx[1] - sx[0], sy[1] - sy[0]), std::hypot(sx[2] - sx[1], sy[2] - sy[1]), std::hypot(sx[0] - sx[2], sy[0] - sy[2])}) < 0.9)
          c *= 0.55;
        img[y * S + x] = c;
      }
  }
  std::string ppm = out + ".ppm";
  FILE* fp = std::fopen(ppm.c_str(), "wb");
  if (!fp) { std::fprintf(stderr, "cannot write %s\n", ppm.c_str()); return 1; }
  std::fprintf(fp, "P6\n%d %d\n255\n", S, S);
  for (auto& c : img)
    for (int e = 0; e < 3; ++e) {
      unsigned char b = (unsigned char)std::clamp(std::pow(std::clamp(c[e], 0.0, 1.0), 1 / 1.1) * 255.0 + 0.5, 0.0, 255.0);
      std::fputc(b, fp);
    }
  std::fclose(fp);
  std::string cmd = "convert '" + ppm + "' -resize " + std::to_string(size) + "x" + std::to_string(size) + " '" + out + "' && rm -f '" + ppm + "'";
  if (std::system(cmd.c_str()) != 0) { std::fprintf(stderr, "convert failed\n"); return 1; }
  return 0;
}
