// make_default_head — generator of facecap's own default head (assets/faces/default/).
//
// The head is authored by the facecap project: every shape below is built here from simple
// analytic primitives (ellipsoids, capsules, Gaussian relief) with the proportions of
// docs/method.md §11; nothing is taken from another model or project.
//
// Build and run (standalone: C++20, the standard library and Eigen 3 only):
//   g++ -std=c++20 -O2 -I/usr/include/eigen3 tools/make_default_head.cpp -o /tmp/make_default_head
//   /tmp/make_default_head assets/faces/default
//
// Writes head.obj, face.json, muscles.json and presets.json (formats: docs/formats.md) into the
// given folder. The output is deterministic (no randomness, fixed-precision printing). The mesh
// is validated before anything is written (vertex count, indices, degenerate triangles, edge
// manifoldness, orientation, jaw weights, markers, landmarks); on failure the program prints
// what failed to stderr and exits with status 1.
//
// Construction, in short: the skin is a star-shaped surface around the origin, sampled on a
// latitude/longitude grid whose poles sit at the ears (hidden by the ears) and which is dense
// over the face. Each grid direction is intersected with an implicit surface (smooth union of
// cranium, mid-face, jaw, chin, mandible, neck and nose primitives, nostrils subtracted), then
// Gaussian relief adds brows, cheekbones, lips and chin. The mouth and the two eye fissures
// are grid rows whose vertices are duplicated between the corners (upper and lower copies),
// so they are true cuts; the eye fissures are opened by warping the grid rows apart, and the
// eyelids are wrapped around the eyeballs. Behind each opening a pocket (oral cavity, eye
// socket lining) closes the surface. The ears are separate closed shells set into the skin.
// Coordinates: mm, x toward the image right (the subject's "left" is -x), y up, z toward the
// viewer.

#include <Eigen/Dense>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <vector>

using V3 = Eigen::Vector3d;
static const double PI = 3.14159265358979323846;
static double deg(double d) { return d * PI / 180.0; }
static double clamp01(double x) { return x < 0 ? 0 : (x > 1 ? 1 : x); }
static double smoothstep(double e0, double e1, double x) {
  double t = clamp01((x - e0) / (e1 - e0));
  return t * t * (3 - 2 * t);
}
static double gauss2(double dx, double sx, double dy, double sy) {
  return std::exp(-0.5 * ((dx * dx) / (sx * sx) + (dy * dy) / (sy * sy)));
}

// ---------------------------------------------------------------------------------------------
// Implicit primitives (negative inside).
static double smin(double a, double b, double k) {
  double h = std::max(k - std::fabs(a - b), 0.0) / k;
  return std::min(a, b) - h * h * k * 0.25;
}
static double smax(double a, double b, double k) { return -smin(-a, -b, k); }
static double sdEllipsoid(const V3& p, const V3& c, const V3& r) {
  V3 q = (p - c).cwiseQuotient(r);
  double k0 = q.norm();
  double k1 = q.cwiseQuotient(r).norm();
  if (k1 < 1e-12) return -r.minCoeff();
  return k0 * (k0 - 1.0) / k1;
}
// Capsule whose radius goes linearly from r0 at a to r1 at b (a good-enough bound for small tapers).
static double sdTaperCapsule(const V3& p, const V3& a, const V3& b, double r0, double r1) {
  V3 ab = b - a;
  double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (p - (a + t * ab)).norm() - (r0 + (r1 - r0) * t);
}

struct HeadShape {
  double field(const V3& p) const {
    // cranium: a superellipsoid, fuller at the top than an ellipsoid
    double f;
    {
      V3 q = (p - V3(0, 30, -6)).cwiseQuotient(V3(75, 92, 93));
      double h = std::sqrt(q.x() * q.x() + q.z() * q.z());
      const double n = q.y() > 0 ? 2.5 : 2.0;
      double rr = std::pow(std::pow(h, n) + std::pow(std::fabs(q.y()), n), 1.0 / n);
      f = (rr - 1.0) * 82;
    }
    f = smin(f, sdEllipsoid(p, V3(0, -10, 16), V3(61, 44, 66)), 30);   // mid-face
    f = smin(f, sdEllipsoid(p, V3(0, -70, 12), V3(48, 40, 67)), 24);   // jaw mass
    f = smin(f, sdEllipsoid(p, V3(0, -57, 40), V3(33, 23, 44)), 14);   // dental arch, lips
    f = smin(f, sdEllipsoid(p, V3(0, -102, 59), V3(19, 12, 22)), 10);  // chin
    for (int s = -1; s <= 1; s += 2) {                                 // mandible
      f = smin(f, sdTaperCapsule(p, V3(s * 16, -105, 56), V3(s * 44, -86, 2), 8, 8), 16);
      f = smin(f, sdTaperCapsule(p, V3(s * 44, -86, 2), V3(s * 50, -38, 2), 8, 8), 16);
    }
    {  // neck
      double rr = std::sqrt((p.x() / 53) * (p.x() / 53) + ((p.z() + 20) / 52) * ((p.z() + 20) / 52));
      double dside = (rr - 1.0) * 52;
      double dbot = -172.0 - p.y();
      const double fr = 20;  // rounded bottom rim
      double a = dside + fr, b = dbot + fr;
      double neck =
          std::sqrt(std::pow(std::max(a, 0.0), 2) + std::pow(std::max(b, 0.0), 2)) + std::min(std::max(a, b), 0.0) - fr;
      neck = std::max(neck, p.y() + 20);
      f = smin(f, neck, 16);
    }
    // Nose: dorsum from the nasion to the tip, the tip, the alae.
    double nose = sdTaperCapsule(p, V3(0, 10, 76), V3(0, -31, 93), 5.0, 6.5);
    nose = smin(nose, sdEllipsoid(p, V3(0, -35.5, 92.5), V3(7.8, 7.8, 8.5)), 7);
    for (int s = -1; s <= 1; s += 2) nose = smin(nose, sdEllipsoid(p, V3(s * 10.5, -40.5, 81), V3(6.0, 5.8, 8.0)), 6);
    f = smin(f, nose, 6);
    for (int s = -1; s <= 1; s += 2)  // nostrils
      f = smax(f, -sdEllipsoid(p, V3(s * 6.2, -46.0, 86.5), V3(3.2, 3.6, 6.0)), 2.5);
    return f;
  }
  // Outermost crossing along the ray from the origin.
  double radius(const V3& d) const {
    double r = 260, step = 0.5;
    while (r > 1 && field(r * d) > 0) r -= step;
    double lo = r, hi = r + step;
    for (int it = 0; it < 40; ++it) {
      double m = 0.5 * (lo + hi);
      (field(m * d) > 0 ? hi : lo) = m;
    }
    return 0.5 * (lo + hi);
  }
};

// Relief added along the ray, evaluated at the unrelieved point p (mm).
static double relief(const V3& p) {
  double x = p.x(), y = p.y(), z = p.z(), ax = std::fabs(x);
  if (z < 0) return 0;
  double front = smoothstep(10, 40, z);
  double d = 0;
  // brow ridge and glabella
  d += 3.2 * gauss2(ax - 24, 13, y - 20, 4.5);
  d += 1.5 * gauss2(x, 9, y - 18, 6);
  d -= 2.5 * gauss2(x, 9, y - 6, 6);          // nasion
  d -= 2.5 * gauss2(ax - 18, 4.5, y - 3, 5);  // medial canthi
  // eye sockets (the lids are shaped later)
  d -= 5.0 * gauss2(ax - 31, 11, y - 4, 7.5);
  // cheekbones and the fullness under them
  d += 3.5 * gauss2(ax - 45, 11, y + 11, 9);
  d += 4.5 * gauss2(ax - 36, 13, y + 32, 12);
  d += 3.0 * gauss2(ax - 50, 10, y + 58, 14);  // masseter
  // lips: upper vermilion (with a cupid's bow), lower vermilion, philtrum, mentolabial sulcus, chin
  double lipx = std::exp(-std::pow(ax / 23.0, 4));
  double bow = 0.8 * std::exp(-std::pow((ax - 5) / 3.5, 2)) - 0.5 * std::exp(-std::pow(ax / 2.2, 2));
  d += 2.6 * lipx * gauss2(0, 1, y + 58.8 - bow, 2.6);
  d += 1.2 * lipx * gauss2(0, 1, y + 61.5, 2.5);
  d += 4.0 * std::exp(-std::pow(ax / 20.0, 4)) * gauss2(0, 1, y + 70.5, 3.6);
  d += 0.6 * gauss2(ax - 4.5, 1.6, y + 50, 5);
  d -= 0.8 * gauss2(x, 2.0, y + 50, 5);
  d -= 1.8 * gauss2(x, 14, y + 83, 3.4);
  d += 2.0 * gauss2(x, 11, y + 101, 6);
  return d * front;
}

// ---------------------------------------------------------------------------------------------
// Sample positions along one grid axis: knots (value, spacing); spacing varies linearly between.
static std::vector<double> sampleAxis(const std::vector<std::pair<double, double>>& knots) {
  std::vector<double> out;
  for (size_t k = 0; k + 1 < knots.size(); ++k) {
    double b0 = knots[k].first, b1 = knots[k + 1].first, s0 = knots[k].second, s1 = knots[k + 1].second;
    int n = std::max(1, (int)std::lround(2 * (b1 - b0) / (s0 + s1)));
    std::vector<double> w(n);
    double tot = 0;
    for (int i = 0; i < n; ++i) tot += (w[i] = s0 + (s1 - s0) * (i + 0.5) / n);
    double acc = 0;
    for (int i = 0; i < n; ++i) {
      out.push_back(b0 + (b1 - b0) * acc / tot);
      acc += w[i];
    }
  }
  out.push_back(knots.back().first);
  return out;
}

static V3 dirOf(double a, double b) { return V3(-std::cos(a), std::sin(a) * std::sin(b), std::sin(a) * std::cos(b)); }

// ---------------------------------------------------------------------------------------------
struct Mesh {
  std::vector<V3> v;
  std::vector<std::array<int, 3>> f;
  int add(const V3& p) {
    v.push_back(p);
    return (int)v.size() - 1;
  }
  void tri(int a, int b, int c) {
    if (a == b || b == c || a == c) return;
    f.push_back({a, b, c});
  }
};

struct Slit {
  std::string name;
  int j = 0, i0 = 0, i1 = 0;     // grid row; corner columns (i0 < i1)
  double hUp = 0, hDn = 0;       // opening, radians of beta, at the middle
  double pUp = 0.75, pDn = 0.9;  // opening profile exponents
  double L = deg(15);            // rows affected by the opening
  double Ls = deg(18);           // rows affected by the shape warp
  std::vector<double> shape;     // per column: beta shift of the slit row
  std::vector<int> up, dn;       // per column in [i0, i1]: vertex ids (corners shared)
};

static double openProfile(double t, double p) { return std::pow(std::max(0.0, 1 - t * t), p); }
// 1 at s = 0, 0 at s >= 1, flat at both ends.
static double fall(double s) {
  s = std::fabs(s);
  if (s >= 1) return 0;
  return (1 - s) * (1 - s) * (1 + 2 * s);
}

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_default_head OUTDIR\n");
    return 2;
  }
  const std::string outdir = argv[1];
  HeadShape shape;

  // ---- grid -----------------------------------------------------------------------------------
  // alpha: polar angle from the -x pole (0) to the +x pole (pi); symmetric about pi/2.
  std::vector<double> A;
  {
    std::vector<double> half = sampleAxis({{0, 5.0}, {24, 3.2}, {44, 1.6}, {90, 1.6}});
    for (double a : half) A.push_back(deg(a));
    for (int k = (int)half.size() - 2; k >= 0; --k) A.push_back(deg(180 - half[k]));
  }
  const int NA = (int)A.size();
  const int iMid = NA / 2;
  const double betaMouth = deg(-35.6), betaEye = deg(2.6);
  std::vector<double> B = sampleAxis({{-180, 6},
                                      {-125, 5},
                                      {-115, 2.4},
                                      {-72, 2.4},
                                      {-62, 2.2},
                                      {-48, 1.25},
                                      {-35.6, 1.1},
                                      {-31, 0.8},
                                      {-24, 0.8},
                                      {-18, 1.2},
                                      {-10, 1.6},
                                      {2.6, 1.6},
                                      {30, 1.6},
                                      {55, 3.5},
                                      {100, 5.5},
                                      {180, 6}});
  B.pop_back();  // periodic: 180 == -180
  const int NB = (int)B.size();
  for (double& b : B) b = deg(b);
  auto rowOf = [&](double beta) {
    int best = 0;
    for (int j = 0; j < NB; ++j)
      if (std::fabs(B[j] - beta) < std::fabs(B[best] - beta)) best = j;
    return best;
  };
  auto colOfX = [&](double x, double beta) {  // column whose base point has this x
    int best = 0;
    double be = 1e9;
    for (int i = 1; i < NA - 1; ++i) {
      V3 d = dirOf(A[i], beta);
      double r = shape.radius(d);
      double e = std::fabs(r * d.x() - x);
      if (e < be) {
        be = e;
        best = i;
      }
    }
    return best;
  };

  // ---- slits --------------------------------------------------------------------------------
  Slit mouth;
  mouth.name = "mouth";
  mouth.j = rowOf(betaMouth);
  mouth.i0 = colOfX(-23.0, betaMouth);
  mouth.i1 = NA - 1 - mouth.i0;
  mouth.hUp = deg(0.28);
  mouth.hDn = deg(0.28);
  mouth.pUp = 0.6;
  mouth.pDn = 0.6;
  mouth.L = deg(5);
  mouth.Ls = deg(20);
  Slit eyeL;
  eyeL.name = "eye_L";
  eyeL.j = rowOf(betaEye);
  eyeL.i0 = colOfX(-45.5, betaEye);
  eyeL.i1 = colOfX(-17.0, betaEye);
  eyeL.hUp = deg(5.8);
  eyeL.hDn = deg(4.2);
  eyeL.L = deg(14);
  eyeL.Ls = deg(14);
  Slit eyeR = eyeL;
  eyeR.name = "eye_R";
  eyeR.i0 = NA - 1 - eyeL.i1;
  eyeR.i1 = NA - 1 - eyeL.i0;

  // Shape warps: the slit row follows a target height y(x) (solved on the implicit surface);
  // beyond the corners the shift fades out.
  auto solveShape = [&](Slit& s, const std::function<double(double)>& ytarget, bool mirrorEye) {
    s.shape.assign(NA, 0.0);
    double bs = B[s.j];
    for (int i = s.i0; i <= s.i1; ++i) {
      double x = shape.radius(dirOf(A[i], bs)) * dirOf(A[i], bs).x();
      double yt = ytarget(x);
      double lo = bs - deg(12), hi = bs + deg(12);
      for (int it = 0; it < 50; ++it) {
        double m = 0.5 * (lo + hi);
        V3 d = dirOf(A[i], m);
        double y = shape.radius(d) * d.y();
        (y > yt ? hi : lo) = m;
      }
      s.shape[i] = 0.5 * (lo + hi) - bs;
    }
    (void)mirrorEye;
    for (int i = 0; i < NA; ++i) {
      if (i >= s.i0 && i <= s.i1) continue;
      int ic = i < s.i0 ? s.i0 : s.i1;
      double da = std::fabs(A[i] - A[ic]);
      s.shape[i] = s.shape[ic] * std::exp(-std::pow(da / deg(9), 2));
    }
  };
  solveShape(
      mouth, [](double x) { return -64.0 + 0.9 * std::pow(std::min(1.0, std::fabs(x) / 25.5), 2); }, false);
  auto eyeY = [](double x) {  // medial canthus at y 2, lateral canthus at y 5
    double t = std::clamp((std::fabs(x) - 17.0) / 28.5, 0.0, 1.0);
    return 2.0 + 3.0 * t;
  };
  solveShape(eyeL, eyeY, true);
  solveShape(eyeR, eyeY, true);
  std::vector<Slit*> slits = {&mouth, &eyeL, &eyeR};

  auto betaWarp = [&](int i, int j, int side) {
    double b = B[j];
    double out = b;
    for (Slit* s : slits) {
      double bs = B[s->j];
      double db = b - bs;
      if (db > PI) db -= 2 * PI;
      if (db < -PI) db += 2 * PI;
      out += s->shape[i] * fall(db / s->Ls);
      if (i > s->i0 && i < s->i1) {
        double t = (A[i] - 0.5 * (A[s->i0] + A[s->i1])) / (0.5 * (A[s->i1] - A[s->i0]));
        int sd = (j > s->j) ? 1 : (j < s->j ? -1 : side);
        if (sd > 0 && db > -1e-9) out += s->hUp * openProfile(t, s->pUp) * fall(db / s->L);
        if (sd < 0 && db < 1e-9) out -= s->hDn * openProfile(t, s->pDn) * fall(db / s->L);
      }
    }
    return out;
  };

  // ---- skin vertices ---------------------------------------------------------------------------
  Mesh mesh;
  std::vector<std::vector<int>> id(NA, std::vector<int>(NB, -1));
  std::vector<int> vi, vj, vside;  // grid provenance of skin vertices
  auto makeSkin = [&](int i, int j, int side) {
    double b = betaWarp(i, j, side);
    V3 d = dirOf(A[i], b);
    double r = shape.radius(d);
    V3 p = r * d;
    p = (r + relief(p)) * d;
    int k = mesh.add(p);
    vi.push_back(i);
    vj.push_back(j);
    vside.push_back(side);
    return k;
  };
  int poleL = makeSkin(0, 0, 0), poleR = -1;
  for (int j = 0; j < NB; ++j) id[0][j] = poleL;
  for (int i = 1; i < NA - 1; ++i)
    for (int j = 0; j < NB; ++j) id[i][j] = makeSkin(i, j, 0);
  poleR = makeSkin(NA - 1, 0, 0);
  for (int j = 0; j < NB; ++j) id[NA - 1][j] = poleR;
  // duplicates along the slits: the grid id is the upper copy; make the lower copy.
  std::map<std::pair<int, int>, int> lowerCopy;
  for (Slit* s : slits) {
    s->up.assign(s->i1 - s->i0 + 1, -1);
    s->dn = s->up;
    for (int i = s->i0; i <= s->i1; ++i) {
      int k = i - s->i0;
      if (i == s->i0 || i == s->i1) {
        s->up[k] = s->dn[k] = id[i][s->j];
        continue;
      }
      // recompute the upper copy with side +1, make the lower with side -1
      int u = id[i][s->j];
      {
        double b = betaWarp(i, s->j, 1);
        V3 d = dirOf(A[i], b);
        double r = shape.radius(d);
        V3 p = r * d;
        mesh.v[u] = (r + relief(p)) * d;
        vside[u] = 1;
      }
      int l = makeSkin(i, s->j, -1);
      s->up[k] = u;
      s->dn[k] = l;
      lowerCopy[{i, s->j}] = l;
    }
  }
  auto gid = [&](int i, int j, bool cellAbove) {  // vertex id at (i, j) for a cell above/below row j
    j = (j % NB + NB) % NB;
    if (!cellAbove) {
      auto it = lowerCopy.find({i, j});
      if (it != lowerCopy.end()) return it->second;
    }
    return id[i][j];
  };
  const int nSkinGrid = (int)mesh.v.size();
  for (int i = 0; i + 1 < NA; ++i)
    for (int j = 0; j < NB; ++j) {
      int jn = (j + 1) % NB;
      int v00 = gid(i, j, true), v10 = gid(i + 1, j, true);
      int v01 = gid(i, jn, false), v11 = gid(i + 1, jn, false);
      if (i < iMid) {
        mesh.tri(v00, v10, v11);
        mesh.tri(v00, v11, v01);
      } else {
        mesh.tri(v00, v10, v01);
        mesh.tri(v10, v11, v01);
      }
    }
  const int nSkinTris = (int)mesh.f.size();

  // ---- mouth: lips roll in along the slit -----------------------------------------------------
  auto slitPolyline = [&](const Slit& s) {
    std::vector<V3> pts;
    for (size_t k = 0; k < s.up.size(); ++k) pts.push_back(mesh.v[s.up[k]]);
    return pts;
  };
  // distance to a polyline; tpar receives the position along it in [0, 1] (by arc length)
  auto distToPolylineT = [](const V3& p, const std::vector<V3>& pl, double* tpar) {
    double best = 1e9, bestS = 0, acc = 0, total = 0;
    for (size_t k = 0; k + 1 < pl.size(); ++k) total += (pl[k + 1] - pl[k]).norm();
    for (size_t k = 0; k + 1 < pl.size(); ++k) {
      V3 ab = pl[k + 1] - pl[k];
      double t = std::clamp((p - pl[k]).dot(ab) / std::max(1e-12, ab.squaredNorm()), 0.0, 1.0);
      double d = (p - (pl[k] + t * ab)).norm();
      if (d < best) {
        best = d;
        bestS = acc + t * ab.norm();
      }
      acc += ab.norm();
    }
    if (tpar) *tpar = total > 0 ? bestS / total : 0.5;
    return best;
  };
  auto distToPolyline = [&](const V3& p, const std::vector<V3>& pl) { return distToPolylineT(p, pl, nullptr); };
  {
    std::vector<V3> pl = slitPolyline(mouth);
    double xc = std::fabs(pl.front().x());
    std::vector<V3> nv = mesh.v;
    for (int k = 0; k < nSkinGrid; ++k) {
      const V3& p = mesh.v[k];
      if (p.z() < 40 || p.y() > -45 || p.y() < -85) continue;
      double dm = distToPolyline(p, pl);
      if (dm > 9) continue;
      double taper = 1.0 - smoothstep(xc - 6, xc + 4, std::fabs(p.x()));
      double roll = (2.6 * std::exp(-std::pow(dm / 1.9, 2))) * (0.35 + 0.65 * taper);
      nv[k] = p - roll * p.normalized();
    }
    mesh.v = nv;
  }

  // ---- eyes: lids wrap the eyeballs -----------------------------------------------------------
  const double eyeR_mm = 12.0, lidGap = 0.5;
  V3 eyeC[2] = {V3(-29.5, 3.5, 59.5), V3(29.5, 3.5, 59.5)};
  Slit* eyeS[2] = {&eyeL, &eyeR};
  for (int e = 0; e < 2; ++e) {
    std::vector<V3> pl = slitPolyline(*eyeS[e]);
    // the margin is the union of both lid edges
    std::vector<V3> plDn;
    for (int k : eyeS[e]->dn) plDn.push_back(mesh.v[k]);
    std::vector<V3> nv = mesh.v;
    const V3& c = eyeC[e];
    for (int k = 0; k < nSkinGrid; ++k) {
      const V3& p = mesh.v[k];
      if ((p - c).norm() > 34 || p.z() < c.z() - 12) continue;
      double tu, td;
      double du = distToPolylineT(p, pl, &tu), dd = distToPolylineT(p, plDn, &td);
      double dm = std::min(du, dd);
      double tt = 2 * (du < dd ? tu : td) - 1;  // -1 .. 1 along the fissure
      bool upper = (vj[k] > eyeS[e]->j) || (vj[k] == eyeS[e]->j && vside[k] > 0);
      double thick = 3.0 * (1 - std::exp(-dm / 2.2));
      if (upper) thick -= 0.8 * std::exp(-std::pow((dm - 7.0) / 1.6, 2));  // lid crease
      double R = eyeR_mm + lidGap + thick;
      // near the canthi the skin keeps its own distance from the eyeball centre
      double rp = (p - c).norm();
      double cw = smoothstep(0.7, 1.0, std::fabs(tt)) * (1 - smoothstep(4.0, 10.0, dm));
      R = R + (std::max(rp, R) - R) * cw;
      V3 u = (p - c).normalized();
      V3 lid = c + R * u;
      double wb = 1 - smoothstep(2.5, 9.0, dm);
      V3 q = p + wb * (lid - p);
      double rq = (q - c).norm();
      if (rq < eyeR_mm + lidGap) q = c + (eyeR_mm + lidGap) * (q - c).normalized();
      nv[k] = q;
    }
    mesh.v = nv;
  }

  // ---- pockets behind the openings ----------------------------------------------------------
  std::map<std::pair<int, int>, int> halfedge;  // directed edge -> face
  auto buildHalfedges = [&]() {
    halfedge.clear();
    for (size_t t = 0; t < mesh.f.size(); ++t)
      for (int e = 0; e < 3; ++e) halfedge[{mesh.f[t][e], mesh.f[t][(e + 1) % 3]}] = (int)t;
  };
  buildHalfedges();
  // Rings from a boundary loop; ring(k, m) gives the position of ring k (1..K) for loop vertex m.
  struct PocketInfo {
    int firstVertex, lastVertex;
    std::vector<int> loop;
    std::vector<std::vector<int>> rings;
    int tip;
  };
  auto makePocket = [&](const std::vector<int>& loop, int K, const std::function<V3(int, int)>& ringPos,
                        const V3& tipPos) {
    PocketInfo P;
    P.loop = loop;
    P.firstVertex = (int)mesh.v.size();
    int firstTri = (int)mesh.f.size();
    std::vector<int> prev = loop;
    const int n = (int)loop.size();
    for (int k = 1; k <= K; ++k) {
      std::vector<int> cur(n);
      for (int m = 0; m < n; ++m) cur[m] = mesh.add(ringPos(k, m));
      for (int m = 0; m < n; ++m) {
        int m1 = (m + 1) % n;
        mesh.tri(prev[m], prev[m1], cur[m1]);
        mesh.tri(prev[m], cur[m1], cur[m]);
      }
      P.rings.push_back(cur);
      prev = cur;
    }
    P.tip = mesh.add(tipPos);
    for (int m = 0; m < n; ++m) mesh.tri(prev[m], prev[(m + 1) % n], P.tip);
    P.lastVertex = (int)mesh.v.size() - 1;
    // orientation: the first loop edge must run opposite to the skin's half-edge
    int a = loop[0], b = loop[1];
    bool skinHasAB = halfedge.count({a, b}) > 0;
    if (skinHasAB)  // the pocket has a->b too: flip the pocket
      for (size_t t = firstTri; t < mesh.f.size(); ++t) std::swap(mesh.f[t][1], mesh.f[t][2]);
    return P;
  };
  auto loopOf = [](const Slit& s) {
    std::vector<int> loop(s.up.begin(), s.up.end());
    for (int k = (int)s.dn.size() - 2; k >= 1; --k) loop.push_back(s.dn[k]);
    return loop;
  };
  std::vector<double> pocketWeight;  // jaw weight per pocket vertex, filled below
  // oral cavity
  PocketInfo mouthPocket;
  {
    std::vector<int> loop = loopOf(mouth);
    int nup = (int)mouth.up.size();
    V3 cm = V3::Zero();
    for (int k : loop) cm += mesh.v[k];
    cm /= (double)loop.size();
    double xh = std::fabs(mesh.v[mouth.up.front()].x());
    const double depth[] = {0, 2.5, 6, 10, 15, 20, 24};
    const double openv[] = {0, 1.0, 3.0, 5.5, 7.5, 8.0, 6.5};
    const double sx[] = {1, 0.96, 0.92, 0.86, 0.78, 0.64, 0.45};
    std::vector<int> sideOf(loop.size());
    for (size_t m = 0; m < loop.size(); ++m) sideOf[m] = (m == 0 || (int)m == nup - 1) ? 0 : ((int)m < nup ? 1 : -1);
    mouthPocket = makePocket(
        loop, 6,
        [&](int k, int m) {
          V3 b = mesh.v[loop[m]];
          double t = std::clamp(b.x() / xh, -1.0, 1.0);
          double o = openv[k] * std::sqrt(std::max(0.0, 1 - t * t)) * sideOf[m];
          return V3(cm.x() + (b.x() - cm.x()) * sx[k], b.y() + o + (cm.y() - b.y()) * 0.3 * k / 6.0, b.z() - depth[k]);
        },
        V3(cm.x(), cm.y(), cm.z() - 28));
    for (int v = mouthPocket.firstVertex; v <= mouthPocket.lastVertex; ++v) pocketWeight.push_back(-1);  // set later
  }
  // eye socket linings
  PocketInfo eyePocket[2];
  for (int e = 0; e < 2; ++e) {
    std::vector<int> loop = loopOf(*eyeS[e]);
    const V3 c = eyeC[e];
    const int K = 5;
    eyePocket[e] = makePocket(
        loop, K,
        [&](int k, int m) {
          V3 b = mesh.v[loop[m]];
          V3 u0 = (b - c).normalized();
          double s = 0.85 * k / K;
          V3 u = (u0 * (1 - s) + V3(0, 0, -1) * s);
          if (u.norm() < 1e-6) u = V3(0, 1, 0);
          u.normalize();
          double r0 = (b - c).norm();
          double R = std::max(eyeR_mm + 0.3, r0 + (eyeR_mm + 1.0 - r0) * std::min(1.0, 1.6 * k / K));
          return V3(c + R * u);
        },
        c + V3(0, 0, -(eyeR_mm + 1.0)));
    for (int v = eyePocket[e].firstVertex; v <= eyePocket[e].lastVertex; ++v) pocketWeight.push_back(0);
  }
  const int nBeforeEars = (int)mesh.v.size();
  (void)nBeforeEars;

  // ---- ears -------------------------------------------------------------------------------------
  // A closed shell per ear: a lateral relief surface (helix, antihelix, concha, tragus, lobe)
  // and a medial back, joined at the outline; set into the side of the head.
  std::vector<int> earTragus(2, -1), earTop(2, -1), earLobe(2, -1);
  int earFirst = (int)mesh.v.size();
  for (int e = 0; e < 2; ++e) {
    const int s = e == 0 ? -1 : 1;  // -x ear first
    const int K = 11, M = 44;
    // outline in ear coordinates (u forward, v up), mm
    auto outline = [&](double th, double& u, double& v) {
      // th = 0 forward, pi/2 up
      double cu = std::cos(th), sv = std::sin(th);
      double au = 16.5, av = 31.0;
      if (sv < 0) au *= 0.78 + 0.22 * (1 + sv);  // narrower lobe
      if (cu > 0) au *= 0.88;                    // flatter front
      u = au * cu - 2.0 * (sv > 0 ? sv : 0);     // top leans back
      v = av * sv;
    };
    auto lateral = [&](double rho, double th, double u, double v) {
      double cu = std::cos(th), sv = std::sin(th);
      double taper = std::sqrt(std::max(0.0, 1 - std::pow(rho, 8)));
      // helix runs from the front-top over the top and down the back, not over the lobe
      double helixOn =
          smoothstep(-0.55, -0.15, sv) * (1 - smoothstep(0.55, 0.95, cu) * smoothstep(-0.2, 0.4, -sv + 0.3));
      double h = 2.2;
      h += 2.8 * helixOn * std::exp(-std::pow((rho - 0.86) / 0.10, 2));
      h += 2.0 * smoothstep(-0.3, 0.2, sv) * (1 - smoothstep(0.2, 0.7, cu)) *
           std::exp(-std::pow((rho - 0.58) / 0.09, 2));
      h -= 3.4 * gauss2(u - 2.5, 6.5, v + 4.0, 7.5);   // concha
      h -= 1.2 * gauss2(u - 1.0, 4.0, v - 10.0, 4.0);  // fossa
      h += 2.6 * gauss2(u - 10.5, 2.4, v + 5.0, 3.2);  // tragus
      h += 1.0 * gauss2(u + 1, 6, v + 24, 5);          // lobe fullness
      return std::max(0.6, h) * taper;
    };
    double earCy = -17.0, earCz = -9.0;
    // head surface x at the ear
    double hx = 0;
    {
      double lo = 30, hi = 120;
      for (int it = 0; it < 50; ++it) {
        double m = 0.5 * (lo + hi);
        (shape.field(V3(m, earCy, earCz)) > 0 ? hi : lo) = m;
      }
      hx = 0.5 * (lo + hi);
    }
    const double flare = deg(30), tilt = deg(12);
    // ear frame (for the +x ear; mirrored for -x)
    Eigen::Matrix3d Rt;
    Rt = Eigen::AngleAxisd(tilt, V3(1, 0, 0)).toRotationMatrix();  // top of the ear leans back
    V3 U = V3(-std::sin(flare), 0, std::cos(flare));
    V3 N = V3(std::cos(flare), 0, std::sin(flare));
    V3 Vv = V3(0, 1, 0);
    U = Rt * U;
    Vv = Rt * Vv;
    N = Rt * N;
    V3 C(hx - 1.0 + 6.0 * std::sin(flare), earCy, earCz);
    auto place = [&](double u, double v, double n) {
      V3 p = C + u * U + v * Vv + n * N;
      p.x() *= s;
      return p;
    };
    int cLat = mesh.add(place(2.5, -4.0, lateral(0, 0, 2.5, -4.0)));
    int cMed = mesh.add(place(0, 0, -3.0));
    std::vector<std::vector<int>> latR(K + 1, std::vector<int>(M)), medR(K + 1, std::vector<int>(M));
    for (int k = 1; k <= K; ++k) {
      double rho = (double)k / K;
      for (int m = 0; m < M; ++m) {
        double th = 2 * PI * m / M;
        double uo, vo;
        outline(th, uo, vo);
        // the centre of the rings is at (2.5, -4) (the concha) for the lateral side
        double u = 2.5 + (uo - 2.5) * rho, v = -4.0 + (vo + 4.0) * rho;
        if (k == K) {
          int id0 = mesh.add(place(uo, vo, 0.0));
          latR[k][m] = medR[k][m] = id0;
        } else {
          latR[k][m] = mesh.add(place(u, v, lateral(rho, th, u, v)));
          double um = uo * rho, vm = vo * rho;
          double back = -3.0 * std::sqrt(std::max(0.0, 1 - std::pow(rho, 4)));
          medR[k][m] = mesh.add(place(um, vm, back));
        }
      }
    }
    int firstTri = (int)mesh.f.size();
    for (int m = 0; m < M; ++m) {
      int m1 = (m + 1) % M;
      mesh.tri(cLat, latR[1][m], latR[1][m1]);
      mesh.tri(cMed, medR[1][m1], medR[1][m]);
      for (int k = 1; k < K; ++k) {
        mesh.tri(latR[k][m], latR[k + 1][m], latR[k + 1][m1]);
        mesh.tri(latR[k][m], latR[k + 1][m1], latR[k][m1]);
        mesh.tri(medR[k][m], medR[k + 1][m1], medR[k + 1][m]);
        mesh.tri(medR[k][m], medR[k][m1], medR[k + 1][m1]);
      }
    }
    // orient outward: the lateral centre's triangle normal must point away from the head
    {
      const auto& t = mesh.f[firstTri];
      V3 nrm = (mesh.v[t[1]] - mesh.v[t[0]]).cross(mesh.v[t[2]] - mesh.v[t[0]]);
      V3 out = place(0, 0, 1) - place(0, 0, 0);
      if (nrm.dot(out) < 0)
        for (size_t q = firstTri; q < mesh.f.size(); ++q) std::swap(mesh.f[q][1], mesh.f[q][2]);
    }
    // landmarks on the ear
    double bestT = 1e9, bestTop = -1e9, bestLobe = 1e9;
    for (int v = cLat; v < (int)mesh.v.size(); ++v) {
      V3 p = mesh.v[v];
      V3 tr = place(10.5, -5.0, 4.0);
      if ((p - tr).norm() < bestT) {
        bestT = (p - tr).norm();
        earTragus[e] = v;
      }
      if (p.y() > bestTop) {
        bestTop = p.y();
        earTop[e] = v;
      }
      if (p.y() < bestLobe) {
        bestLobe = p.y();
        earLobe[e] = v;
      }
    }
  }
  const int earLast = (int)mesh.v.size() - 1;

  // ---- jaw weights --------------------------------------------------------------------------
  const V3 jawPivot(0, -40, 4);
  std::vector<double> W(mesh.v.size(), 0.0);
  {
    double xc = std::fabs(mesh.v[mouth.up.front()].x());
    double yc = mesh.v[mouth.up.front()].y();
    for (int k = 0; k < nSkinGrid; ++k) {
      const V3& p = mesh.v[k];
      int i = vi[k], j = vj[k];
      double wl;
      if (i > mouth.i0 && i < mouth.i1 && std::fabs(p.y() - yc) < 30 && p.z() > 40) {
        bool below = (j < mouth.j) || (j == mouth.j && vside[k] < 0);
        wl = below ? 1.0 : 0.0;
      } else {
        double t = std::max(0.0, std::fabs(p.x()) - xc);
        double yl = yc + 0.45 * t;
        double band = 3.0 + 0.7 * t;
        wl = 1 - smoothstep(yl - band / 2, yl + band / 2, p.y());
      }
      double wback = smoothstep(jawPivot.z() - 14, jawPivot.z() + 6, p.z());
      double wneck = smoothstep(-142, -117, p.y());
      W[k] = clamp01(wl * wback * wneck);
    }
    // mouth pocket: upper half 0, lower half 1, corners and the back in between
    int nup = (int)mouth.up.size();
    int nl = (int)mouthPocket.loop.size();
    for (size_t r = 0; r < mouthPocket.rings.size(); ++r)
      for (int m = 0; m < nl; ++m) {
        double w = (m == 0 || m == nup - 1) ? 0.5 : (m < nup ? 0.0 : 1.0);
        W[mouthPocket.rings[r][m]] = w;
      }
    W[mouthPocket.tip] = 0.5;
    for (int e = 0; e < 2; ++e)
      for (int v = eyePocket[e].firstVertex; v <= eyePocket[e].lastVertex; ++v) W[v] = 0;
    for (int v = earFirst; v <= earLast; ++v) W[v] = 0;
  }

  // ---- landmarks ---------------------------------------------------------------------------------
  auto nearestSkin = [&](const V3& target, const std::function<bool(int)>& ok) {
    int best = -1;
    double bd = 1e18;
    for (int k = 0; k < nSkinGrid; ++k) {
      if (!ok(k)) continue;
      double d = (mesh.v[k] - target).squaredNorm();
      if (d < bd) {
        bd = d;
        best = k;
      }
    }
    return best;
  };
  auto argBest = [&](const std::function<bool(int)>& ok, const std::function<double(const V3&)>& score) {
    int best = -1;
    double bs = -1e18;
    for (int k = 0; k < nSkinGrid; ++k) {
      if (!ok(k)) continue;
      double s = score(mesh.v[k]);
      if (s > bs) {
        bs = s;
        best = k;
      }
    }
    return best;
  };
  auto onMid = [&](int k) { return vi[k] == iMid; };
  auto front = [&](int k) { return mesh.v[k].z() > 20; };
  std::vector<std::pair<std::string, int>> LM;
  int prn = argBest(front, [](const V3& p) { return p.z(); });
  V3 prnP = mesh.v[prn];
  int n = argBest([&](int k) { return onMid(k) && front(k) && mesh.v[k].y() > -5 && mesh.v[k].y() < 25; },
                  [](const V3& p) { return -p.z(); });
  int g = argBest([&](int k) { return onMid(k) && front(k) && mesh.v[k].y() > 10 && mesh.v[k].y() < 40; },
                  [](const V3& p) { return p.z(); });
  int sn = argBest([&](int k) { return onMid(k) && front(k) && mesh.v[k].y() < prnP.y() - 3 && mesh.v[k].y() > -55; },
                   [](const V3& p) { return -p.z(); });
  int stoU = mouth.up[iMid - mouth.i0], stoL = mouth.dn[iMid - mouth.i0];
  int ls =
      argBest([&](int k) { return onMid(k) && front(k) && mesh.v[k].y() > mesh.v[stoU].y() && mesh.v[k].y() < -48; },
              [](const V3& p) { return p.z(); });
  int li =
      argBest([&](int k) { return onMid(k) && front(k) && mesh.v[k].y() < mesh.v[stoL].y() && mesh.v[k].y() > -80; },
              [](const V3& p) { return p.z(); });
  int pg = argBest([&](int k) { return onMid(k) && front(k) && mesh.v[k].y() < -85 && mesh.v[k].y() > -108; },
                   [](const V3& p) { return p.z(); });
  int gn = argBest([&](int k) { return onMid(k) && mesh.v[k].z() > 40 && mesh.v[k].y() < -85 && mesh.v[k].y() > -125; },
                   [](const V3& p) { return p.z() - p.y(); });
  int me = argBest([&](int k) { return onMid(k) && mesh.v[k].z() > 40 && mesh.v[k].y() < -80; },
                   [](const V3& p) { return -p.y(); });
  int vx = argBest([](int) { return true; }, [](const V3& p) { return p.y(); });
  int op = argBest([&](int k) { return onMid(k) && mesh.v[k].y() > 0; }, [](const V3& p) { return -p.z(); });
  int tr = nearestSkin(V3(0, 68, 80), [&](int k) { return onMid(k) && front(k); });
  LM.push_back({"vertex", vx});
  LM.push_back({"trichion", tr});
  LM.push_back({"glabella", g});
  LM.push_back({"nasion", n});
  LM.push_back({"pronasale", prn});
  LM.push_back({"subnasale", sn});
  LM.push_back({"labrale_superius", ls});
  LM.push_back({"stomion_upper", stoU});
  LM.push_back({"stomion_lower", stoL});
  LM.push_back({"labrale_inferius", li});
  LM.push_back({"pogonion", pg});
  LM.push_back({"gnathion", gn});
  LM.push_back({"menton", me});
  LM.push_back({"opisthocranion", op});
  const char* sideName[2] = {"left", "right"};
  // The lids (muscles.json eyes[].lid): upper and lower margin, inner and outer corner.
  int lidUpper[2] = {-1, -1}, lidLower[2] = {-1, -1}, lidInner[2] = {-1, -1}, lidOuter[2] = {-1, -1};
  for (int e = 0; e < 2; ++e) {
    Slit* s = eyeS[e];
    int ex = e == 0 ? s->up.front() : s->up.back();
    int en = e == 0 ? s->up.back() : s->up.front();
    LM.push_back({std::string(sideName[e]) + "_exocanthion", ex});
    LM.push_back({std::string(sideName[e]) + "_endocanthion", en});
    int mid = (int)s->up.size() / 2;
    // the highest point of the upper lid margin and the lowest of the lower
    int ps = s->up[0], pi = s->dn[0];
    size_t psColumn = 0;
    for (size_t k = 1; k + 1 < s->up.size(); ++k) {
      if (mesh.v[s->up[k]].y() > mesh.v[ps].y()) {
        ps = s->up[k];
        psColumn = k;
      }
      if (mesh.v[s->dn[k]].y() < mesh.v[pi].y()) pi = s->dn[k];
    }
    (void)mid;
    LM.push_back({std::string(sideName[e]) + "_palpebrale_superius", ps});
    LM.push_back({std::string(sideName[e]) + "_palpebrale_inferius", pi});
    // The lid closes the upper margin's highest point onto the lower margin's vertex across the
    // fissure from it (same column): the lowest point of the lower margin sits one column over,
    // where the hinge would leave the closed upper margin 2.5 mm from it.
    lidUpper[e] = ps;
    lidLower[e] = s->dn[psColumn];
    lidInner[e] = en;
    lidOuter[e] = ex;
  }
  for (int e = 0; e < 2; ++e) {
    double sx = e == 0 ? -1 : 1;
    int ch = e == 0 ? mouth.up.front() : mouth.up.back();
    LM.push_back({std::string(sideName[e]) + "_cheilion", ch});
    int zy = argBest(
        [&](int k) {
          const V3& p = mesh.v[k];
          return p.x() * sx > 0 && p.y() > -20 && p.y() < 0 && p.z() > 10 && p.z() < 60;
        },
        [&](const V3& p) { return p.x() * sx; });
    LM.push_back({std::string(sideName[e]) + "_zygion", zy});
    int al = argBest(
        [&](int k) {
          const V3& p = mesh.v[k];
          return p.x() * sx > 0 && p.y() > -46 && p.y() < -34 && p.z() > 76 && std::fabs(p.x()) < 20;
        },
        [&](const V3& p) { return p.x() * sx; });
    LM.push_back({std::string(sideName[e]) + "_alare", al});
    int go = nearestSkin(V3(sx * 52, -84, -2), [&](int k) { return mesh.v[k].x() * sx > 0; });
    LM.push_back({std::string(sideName[e]) + "_gonion", go});
    int eu = argBest(
        [&](int k) {
          const V3& p = mesh.v[k];
          return p.x() * sx > 0 && p.y() > 15;
        },
        [&](const V3& p) { return p.x() * sx; });
    LM.push_back({std::string(sideName[e]) + "_euryon", eu});
    LM.push_back({std::string(sideName[e]) + "_tragion", earTragus[e]});
    LM.push_back({std::string(sideName[e]) + "_superaurale", earTop[e]});
    LM.push_back({std::string(sideName[e]) + "_subaurale", earLobe[e]});
    int sci = nearestSkin(V3(sx * 26, 24.5, 84), [&](int k) { return mesh.v[k].x() * sx > 0 && front(k); });
    LM.push_back({std::string(sideName[e]) + "_mid_brow", sci});
  }

  // ---- markers -------------------------------------------------------------------------------
  struct Marker {
    std::string name;
    int v;
    std::string role;
  };
  std::vector<Marker> markers;
  auto mk = [&](const std::string& nm, int v, const char* role) { markers.push_back({nm, v, role}); };
  auto lmId = [&](const std::string& nm) {
    for (auto& l : LM)
      if (l.first == nm) return l.second;
    return -1;
  };
  int fh = nearestSkin(V3(0, 48, 90), [&](int k) { return onMid(k) && front(k); });
  auto outerEye = [&](int e) {
    V3 ex = mesh.v[lmId(std::string(sideName[e]) + "_exocanthion")];
    double sx = e == 0 ? -1 : 1;
    return nearestSkin(ex + V3(sx * 9, 1, 0), [&](int k) { return mesh.v[k].x() * sx > 0 && front(k) && W[k] == 0; });
  };
  auto cheek = [&](int e) {
    double sx = e == 0 ? -1 : 1;
    return nearestSkin(V3(sx * 38, -36, 80), [&](int k) { return mesh.v[k].x() * sx > 0 && front(k); });
  };
  auto corner = [&](int e) {  // skin just outside the corner, on the row of the slit
    int i = e == 0 ? mouth.i0 - 1 : mouth.i1 + 1;
    return id[i][mouth.j];
  };
  mk("forehead", fh, "anchor");
  mk("left_outer_eye", outerEye(0), "anchor");
  // The fourth anchor sits on the nasion, not below the nose as in the paper: a sticker on the
  // philtrum is partly hidden by the nose from the upper camera of the vertical rig (seen at 53 %
  // and 77 % in the two views), which put it ~5 mm off and tilted the head frame, while the nasion
  // is seen whole by both cameras, is far from the other anchors in depth and height, and no
  // muscle of the rig moves it.
  mk("nasion", lmId("nasion"), "anchor");
  mk("right_outer_eye", outerEye(1), "anchor");
  mk("left_mid_brow", lmId("left_mid_brow"), "expression");
  mk("right_mid_brow", lmId("right_mid_brow"), "expression");
  mk("left_cheek", cheek(0), "expression");
  mk("right_cheek", cheek(1), "expression");
  mk("left_mouth_corner", corner(0), "expression");
  mk("right_mouth_corner", corner(1), "expression");
  // Lip stickers sit on the lips away from the slit, so the two 8 mm stickers stay apart in the
  // images (they merge into one blob when their centres are closer than ~10 mm).
  int upperLip = nearestSkin(mesh.v[ls] + V3(0, 0, 1), [&](int k) { return onMid(k) && front(k) && W[k] == 0; });
  int lowerLip = nearestSkin(mesh.v[li] + V3(0, -4, 1), [&](int k) { return onMid(k) && front(k) && W[k] == 1.0; });
  mk("upper_lip", upperLip, "expression");
  mk("lower_lip", lowerLip, "expression");
  int chinM = nearestSkin(mesh.v[pg] + V3(0, 2, 0), [&](int k) { return onMid(k) && front(k) && W[k] == 1.0; });
  mk("chin", chinM, "expression");

  // ---- validation ------------------------------------------------------------------------------
  int fails = 0;
  auto check = [&](bool ok, const std::string& what) {
    if (!ok) {
      std::fprintf(stderr, "CHECK FAILED: %s\n", what.c_str());
      ++fails;
    }
  };
  const int NV = (int)mesh.v.size(), NF = (int)mesh.f.size();
  check(NV >= 1500 && NV <= 20000, "vertex count in [1500, 20000]: " + std::to_string(NV));
  int badIdx = 0, degen = 0;
  double minArea = 1e18;
  for (auto& t : mesh.f) {
    for (int e = 0; e < 3; ++e)
      if (t[e] < 0 || t[e] >= NV) ++badIdx;
    if (badIdx) continue;
    double a = 0.5 * (mesh.v[t[1]] - mesh.v[t[0]]).cross(mesh.v[t[2]] - mesh.v[t[0]]).norm();
    minArea = std::min(minArea, a);
    if (a < 1e-6) ++degen;
  }
  check(badIdx == 0, "face indices valid");
  check(degen == 0, "no degenerate triangles (" + std::to_string(degen) + ")");
  std::map<std::pair<int, int>, int> undirected, directed;
  for (auto& t : mesh.f)
    for (int e = 0; e < 3; ++e) {
      int a = t[e], b = t[(e + 1) % 3];
      undirected[{std::min(a, b), std::max(a, b)}]++;
      directed[{a, b}]++;
    }
  int nonManifold = 0, boundary = 0, misoriented = 0;
  for (auto& [e, c] : undirected) {
    if (c > 2) ++nonManifold;
    if (c == 1) ++boundary;
    if (c == 2 && (directed[{e.first, e.second}] != 1 || directed[{e.second, e.first}] != 1)) ++misoriented;
  }
  check(nonManifold == 0, "every edge used by at most 2 triangles (" + std::to_string(nonManifold) + ")");
  check(misoriented == 0, "consistent orientation (" + std::to_string(misoriented) + " edges)");
  // every vertex used
  {
    std::vector<int> used(NV, 0);
    for (auto& t : mesh.f)
      for (int e = 0; e < 3; ++e)
        if (t[e] >= 0 && t[e] < NV) used[t[e]] = 1;
    int unused = 0;
    for (int u : used) unused += !u;
    check(unused == 0, "every vertex used by a triangle (" + std::to_string(unused) + " unused)");
  }
  // duplicates: coincident vertices only on the mouth slit
  {
    std::set<int> slitDup;
    for (size_t k = 1; k + 1 < mouth.up.size(); ++k) {
      slitDup.insert(mouth.up[k]);
      slitDup.insert(mouth.dn[k]);
    }
    std::map<std::array<long long, 3>, int> seen;
    int dups = 0;
    for (int k = 0; k < NV; ++k) {
      std::array<long long, 3> key = {std::llround(mesh.v[k].x() * 1e4), std::llround(mesh.v[k].y() * 1e4),
                                      std::llround(mesh.v[k].z() * 1e4)};
      auto it = seen.find(key);
      if (it != seen.end() && !(slitDup.count(k) && slitDup.count(it->second)))
        ++dups;
      else
        seen[key] = k;
    }
    check(dups == 0, "no duplicate vertices outside the mouth slit (" + std::to_string(dups) + ")");
  }
  // skin orientation: outward (away from the origin) on the whole grid skin
  {
    double vol = 0;
    for (int t = 0; t < nSkinTris; ++t) {
      const auto& f = mesh.f[t];
      vol += mesh.v[f[0]].dot(mesh.v[f[1]].cross(mesh.v[f[2]]));
    }
    check(vol > 0, "skin normals point outward");
    int flipped = 0;
    for (int t = 0; t < nSkinTris; ++t) {
      const auto& f = mesh.f[t];
      V3 c = (mesh.v[f[0]] + mesh.v[f[1]] + mesh.v[f[2]]) / 3.0;
      V3 nrm = (mesh.v[f[1]] - mesh.v[f[0]]).cross(mesh.v[f[2]] - mesh.v[f[0]]);
      if (nrm.dot(c) <= 0) ++flipped;
    }
    if (flipped) std::fprintf(stderr, "note: %d skin triangles face the origin (folds?)\n", flipped);
  }
  for (int k = 0; k < NV; ++k) check(W[k] >= 0 && W[k] <= 1, "jaw weight in [0,1] at " + std::to_string(k));
  {
    int badU = 0, badL = 0;
    for (size_t k = 1; k + 1 < mouth.up.size(); ++k) {
      // the lip rows: the slit copies and four rows above/below
      int i = mouth.i0 + (int)k;
      for (int r = 0; r <= 4; ++r) {
        int u = r == 0 ? mouth.up[k] : id[i][mouth.j + r];
        int l = r == 0 ? mouth.dn[k] : id[i][mouth.j - r];
        if (W[u] != 0.0) ++badU;
        if (W[l] != 1.0) ++badL;
      }
    }
    check(badU == 0, "upper lip jaw weight 0 (" + std::to_string(badU) + ")");
    check(badL == 0, "lower lip jaw weight 1 (" + std::to_string(badL) + ")");
  }
  check(markers.size() == 13, "13 markers");
  for (auto& m : markers) check(m.v >= 0 && m.v < NV, "marker " + m.name + " index valid");
  for (auto& l : LM) check(l.second >= 0 && l.second < NV, "landmark " + l.first + " index valid");
  for (auto& m : markers)
    if (m.name == "lower_lip" || m.name == "chin") check(W[m.v] == 1.0, "marker " + m.name + " has jaw weight 1");
  for (auto& m : markers)
    if (m.role == std::string("anchor")) check(W[m.v] == 0.0, "anchor " + m.name + " has jaw weight 0");
  if (fails) {
    std::fprintf(stderr, "%d checks failed; nothing written\n", fails);
    return 1;
  }

  // ---- output helpers ---------------------------------------------------------------------------
  auto num = [](double x) {  // at most 4 decimals, no trailing zeros
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.4f", x);
    std::string s = buf;
    if (s.find('.') != std::string::npos) {
      while (s.back() == '0') s.pop_back();
      if (s.back() == '.') s.pop_back();
    }
    if (s == "-0") s = "0";
    return s;
  };
  auto vec = [&](const V3& p) { return "[" + num(p.x()) + ", " + num(p.y()) + ", " + num(p.z()) + "]"; };
  auto writeFile = [&](const std::string& name, const std::string& text) {
    std::string path = outdir + "/" + name;
    FILE* fp = std::fopen(path.c_str(), "wb");
    if (!fp) {
      std::fprintf(stderr, "cannot write %s\n", path.c_str());
      std::exit(1);
    }
    std::fwrite(text.data(), 1, text.size(), fp);
    std::fclose(fp);
  };

  // ---- head.obj -------------------------------------------------------------------------------------
  {
    std::string s;
    s.reserve(NV * 40 + NF * 24);
    s += "# facecap default head, authored by the facecap project (tools/make_default_head.cpp)\n";
    s += "# units mm; x right (subject's left is -x), y up, z toward the viewer\n";
    s += "# " + std::to_string(NV) + " vertices, " + std::to_string(NF) + " triangles\n";
    char buf[128];
    for (auto& p : mesh.v) {
      std::snprintf(buf, sizeof buf, "v %.4f %.4f %.4f\n", p.x(), p.y(), p.z());
      s += buf;
    }
    for (auto& t : mesh.f) {
      std::snprintf(buf, sizeof buf, "f %d %d %d\n", t[0] + 1, t[1] + 1, t[2] + 1);
      s += buf;
    }
    writeFile("head.obj", s);
  }

  // ---- muscles.json -------------------------------------------------------------------------------
  // Points are placed from the mesh: insertions just under the skin, origins on the bone.
  auto vnormal = [&]() {
    std::vector<V3> nn(NV, V3::Zero());
    for (auto& t : mesh.f) {
      V3 c = (mesh.v[t[1]] - mesh.v[t[0]]).cross(mesh.v[t[2]] - mesh.v[t[0]]);
      for (int e = 0; e < 3; ++e) nn[t[e]] += c;
    }
    for (auto& x : nn)
      if (x.norm() > 0) x.normalize();
    return nn;
  }();
  auto skinPoint = [&](double x, double y, double depth) {  // point below the front skin at (x, y)
    int k = nearestSkin(V3(x, y, 200), [&](int q) { return front(q) && vi[q] > 0 && vi[q] < NA - 1; });
    // refine: nearest in (x, y) among front-facing skin
    double bd = 1e18;
    for (int q = 0; q < nSkinGrid; ++q) {
      if (!front(q) || vnormal[q].z() < 0.2) continue;
      double d = std::pow(mesh.v[q].x() - x, 2) + std::pow(mesh.v[q].y() - y, 2);
      if (d < bd) {
        bd = d;
        k = q;
      }
    }
    return V3(mesh.v[k] - depth * vnormal[k]);
  };
  struct Lin {
    std::string name, mirror;
    V3 o, i;
    double zone, rs, rf, mx;
  };
  struct Ell {
    std::string name, mirror;
    V3 c, s;
    double fs, mx;
  };
  std::vector<Lin> lins;
  std::vector<Ell> ells;
  auto addPair = [&](const std::string& base, V3 o, V3 i, double zone, double rs, double rf, double mx) {
    V3 oL = o, iL = i;
    V3 oR(-o.x(), o.y(), o.z()), iR(-i.x(), i.y(), i.z());
    lins.push_back({base + "_L", base + "_R", oL, iL, zone, rs, rf, mx});
    lins.push_back({base + "_R", base + "_L", oR, iR, zone, rs, rf, mx});
  };
  // (left side, -x; mirrored to the right)
  V3 chL = mesh.v[mouth.up.front()];
  addPair("zygomatic_major", skinPoint(-54, -4, 3), chL + V3(0, 0, -3.0), 26, 52, 74, 10);
  addPair("frontalis_major", skinPoint(-22, 104, 5), skinPoint(-22, 25, 2), 24, 72, 92, 7);
  addPair("frontalis_secondary", skinPoint(-33, 100, 5), skinPoint(-33, 32, 2), 22, 62, 82, 6);
  ells.push_back({"orbicularis_oculi_L", "orbicularis_oculi_R", eyeC[0] + V3(0, 0, 8), V3(23, 17, 16), 0.55, 3.5});
  ells.push_back({"orbicularis_oculi_R", "orbicularis_oculi_L", eyeC[1] + V3(0, 0, 8), V3(23, 17, 16), 0.55, 3.5});
  ells.push_back({"orbicularis_oris", "", V3(0, chL.y() - 1.0, chL.z() + 6.0), V3(38, 21, 20), 0.7, 5});
  addPair("frontalis_outer", skinPoint(-42, 96, 5), skinPoint(-43, 23, 2), 20, 66, 86, 6);
  addPair("frontalis_inner", skinPoint(-10, 104, 5), skinPoint(-12, 23, 2), 20, 74, 94, 7);
  addPair("lateral_corrugator", skinPoint(-6, 12, 4), skinPoint(-24, 22, 2), 32, 18, 32, 5);
  addPair("inner_labii_nasi", skinPoint(-11, 6, 4), skinPoint(-13, -47, 2), 18, 46, 62, 7);
  addPair("labii_nasi", skinPoint(-25, -8, 4), skinPoint(-15, -56, 2), 22, 48, 70, 7);
  addPair("angular_depressor", skinPoint(-36, -104, 4), chL + V3(-1, -1, -3.0), 24, 46, 66, 7);
  // paper order (Table 1)
  const char* order[] = {"zygomatic_major_L",   "zygomatic_major_R",     "frontalis_major_L",
                         "frontalis_major_R",   "frontalis_secondary_L", "frontalis_secondary_R",
                         "orbicularis_oculi_L", "orbicularis_oculi_R",   "orbicularis_oris",
                         "frontalis_outer_L",   "frontalis_outer_R",     "frontalis_inner_L",
                         "frontalis_inner_R",   "lateral_corrugator_L",  "lateral_corrugator_R",
                         "inner_labii_nasi_L",  "inner_labii_nasi_R",    "labii_nasi_L",
                         "labii_nasi_R",        "angular_depressor_L",   "angular_depressor_R"};
  std::string ms;
  ms += "{\n  \"format\": \"facecap.muscles\", \"version\": 1,\n  \"muscles\": [\n";
  for (size_t q = 0; q < std::size(order); ++q) {
    std::string nm = order[q];
    std::string line;
    for (auto& l : lins)
      if (l.name == nm)
        line = "    {\"name\": \"" + l.name +
               "\", \"type\": \"linear\", \"profile\": \"paper\", \"origin\": " + vec(l.o) +
               ", \"insertion\": " + vec(l.i) + ", \"zone_deg\": " + num(l.zone) + ", \"rs\": " + num(l.rs) +
               ", \"rf\": " + num(l.rf) + ", \"min\": 0, \"max\": " + num(l.mx) + ", \"mirror\": \"" + l.mirror + "\"}";
    for (auto& e : ells)
      if (e.name == nm)
        line = "    {\"name\": \"" + e.name + "\", \"type\": \"ellipsoid\", \"centre\": " + vec(e.c) +
               ", \"semi_axes\": " + vec(e.s) +
               ", \"axes\": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], \"falloff_start\": " + num(e.fs) +
               ", \"min\": 0, \"max\": " + num(e.mx) + (e.mirror.empty() ? "" : ", \"mirror\": \"" + e.mirror + "\"") +
               "}";
    if (line.empty()) {
      std::fprintf(stderr, "missing muscle %s\n", nm.c_str());
      return 1;
    }
    ms += line + (q + 1 < std::size(order) ? ",\n" : "\n");
  }
  ms += "  ],\n";
  ms += "  \"jaw\": {\"pivot\": " + vec(jawPivot) + ", \"axis\": [1, 0, 0], \"min_deg\": -2, \"max_deg\": 28},\n";
  ms += "  \"gaze\": {\"yaw_min_deg\": -35, \"yaw_max_deg\": 35, \"pitch_min_deg\": -25, \"pitch_max_deg\": 25},\n";
  ms += "  \"eyes\": [\n";
  for (int e = 0; e < 2; ++e)
    ms += std::string("    {\"name\": \"") + sideName[e] + "\", \"centre\": " + vec(eyeC[e]) +
          ", \"radius\": 12, \"iris_radius\": 5.8, \"pupil_radius\": 2.4, \"iris_colour\": [0.33, 0.47, 0.36]" +
          ", \"lid\": {\"upper\": " + std::to_string(lidUpper[e]) + ", \"lower\": " + std::to_string(lidLower[e]) +
          ", \"inner\": " + std::to_string(lidInner[e]) + ", \"outer\": " + std::to_string(lidOuter[e]) + "}}" +
          (e == 0 ? ",\n" : "\n");
  ms += "  ],\n  \"markers\": [\n";
  for (size_t q = 0; q < markers.size(); ++q)
    ms += "    {\"name\": \"" + markers[q].name + "\", \"vertex\": " + std::to_string(markers[q].v) + ", \"role\": \"" +
          markers[q].role + "\"}" + (q + 1 < markers.size() ? ",\n" : "\n");
  ms += "  ]\n}\n";
  writeFile("muscles.json", ms);

  // ---- presets.json ----------------------------------------------------------------------------------
  std::string ps =
      "{\n  \"format\": \"facecap.presets\", \"version\": 1,\n  \"presets\": {\n"
      "    \"neutral\": {},\n"
      "    \"happiness\": {\"zygomatic_major_L\": 9.5, \"zygomatic_major_R\": 9.5, \"orbicularis_oculi_L\": 1.2, "
      "\"orbicularis_oculi_R\": 1.2, \"jaw\": 0.05},\n"
      "    \"sadness\": {\"frontalis_inner_L\": 4.5, \"frontalis_inner_R\": 4.5, \"lateral_corrugator_L\": 2.5, "
      "\"lateral_corrugator_R\": 2.5, \"angular_depressor_L\": 4.5, \"angular_depressor_R\": 4.5},\n"
      "    \"surprise\": {\"frontalis_major_L\": 6, \"frontalis_major_R\": 6, \"frontalis_inner_L\": 5, "
      "\"frontalis_inner_R\": 5, \"frontalis_outer_L\": 5, \"frontalis_outer_R\": 5, \"frontalis_secondary_L\": 4, "
      "\"frontalis_secondary_R\": 4, \"jaw\": 0.21},\n"
      "    \"fear\": {\"frontalis_inner_L\": 5.5, \"frontalis_inner_R\": 5.5, \"frontalis_major_L\": 3.5, "
      "\"frontalis_major_R\": 3.5, \"lateral_corrugator_L\": 2.5, \"lateral_corrugator_R\": 2.5, "
      "\"angular_depressor_L\": 3.5, \"angular_depressor_R\": 3.5, \"jaw\": 0.1},\n"
      "    \"disgust\": {\"inner_labii_nasi_L\": 5.5, \"inner_labii_nasi_R\": 5.5, \"labii_nasi_L\": 5, "
      "\"labii_nasi_R\": 5, \"lateral_corrugator_L\": 2.5, \"lateral_corrugator_R\": 2.5, \"orbicularis_oculi_L\": "
      "1.0, "
      "\"orbicularis_oculi_R\": 1.0},\n"
      "    \"anger\": {\"lateral_corrugator_L\": 4.5, \"lateral_corrugator_R\": 4.5, \"frontalis_secondary_L\": 0, "
      "\"orbicularis_oculi_L\": 1.5, \"orbicularis_oculi_R\": 1.5, \"orbicularis_oris\": 3, \"angular_depressor_L\": "
      "2, "
      "\"angular_depressor_R\": 2}\n"
      "  }\n}\n";
  writeFile("presets.json", ps);

  // ---- face.json ---------------------------------------------------------------------------------------
  {
    std::string s =
        "{\n  \"format\": \"facecap.face\", \"version\": 1,\n  \"name\": \"default\",\n"
        "  \"units\": \"mm\", \"mm_per_unit\": 1.0,\n  \"mesh\": \"head.obj\",\n"
        "  \"skin_colour\": [0.87, 0.69, 0.58],\n  \"landmarks\": {\n";
    for (size_t q = 0; q < LM.size(); ++q)
      s += "    \"" + LM[q].first + "\": " + std::to_string(LM[q].second) + (q + 1 < LM.size() ? ",\n" : "\n");
    s += "  },\n  \"muscles\": \"muscles.json\",\n  \"presets\": \"presets.json\",\n  \"jaw_weights\": [";
    for (int k = 0; k < NV; ++k) {
      if (k % 20 == 0) s += "\n    ";
      s += num(W[k]);
      if (k + 1 < NV) s += ", ";
    }
    s += "\n  ]\n}\n";
    writeFile("face.json", s);
  }

  // ---- report --------------------------------------------------------------------------------------
  V3 lo = mesh.v[0], hi = mesh.v[0];
  for (int k = 0; k < nSkinGrid; ++k) {
    lo = lo.cwiseMin(mesh.v[k]);
    hi = hi.cwiseMax(mesh.v[k]);
  }
  auto P = [&](const std::string& nm) { return mesh.v[lmId(nm)]; };
  std::fprintf(stderr, "head.obj: %d vertices, %d triangles, %d boundary edges, min triangle area %.4f mm^2\n", NV, NF,
               boundary, minArea);
  std::fprintf(stderr, "grid %d x %d; pockets/ears start at vertex %d (cavity vertices %d..%d, %d..%d, %d..%d)\n", NA,
               NB, nSkinGrid, mouthPocket.firstVertex, mouthPocket.lastVertex, eyePocket[0].firstVertex,
               eyePocket[0].lastVertex, eyePocket[1].firstVertex, eyePocket[1].lastVertex);
  std::fprintf(stderr, "skin bbox x [%.1f, %.1f] y [%.1f, %.1f] z [%.1f, %.1f]\n", lo.x(), hi.x(), lo.y(), hi.y(),
               lo.z(), hi.z());
  std::fprintf(stderr,
               "eu-eu %.1f  n-gn %.1f  ex-ex %.1f  en-en %.1f  ch-ch %.1f  al-al %.1f  n-sn %.1f  sn-sto %.1f  sto-gn "
               "%.1f  prn z %.1f  zy-zy %.1f\n",
               (P("right_euryon") - P("left_euryon")).norm(), (P("nasion") - P("gnathion")).norm(),
               (P("right_exocanthion") - P("left_exocanthion")).norm(),
               (P("right_endocanthion") - P("left_endocanthion")).norm(),
               (P("right_cheilion") - P("left_cheilion")).norm(), (P("right_alare") - P("left_alare")).norm(),
               (P("nasion") - P("subnasale")).norm(), (P("subnasale") - P("stomion_upper")).norm(),
               (P("stomion_lower") - P("gnathion")).norm(), P("pronasale").z(),
               (P("right_zygion") - P("left_zygion")).norm());
  for (auto& m : markers)
    std::fprintf(stderr, "marker %-20s %5d  w %.2f  (%.1f %.1f %.1f)\n", m.name.c_str(), m.v, W[m.v], mesh.v[m.v].x(),
                 mesh.v[m.v].y(), mesh.v[m.v].z());
  std::fprintf(stderr, "cavity_start %d\n", nBeforeEars < earFirst ? mouthPocket.firstVertex : mouthPocket.firstVertex);
  return 0;
}
