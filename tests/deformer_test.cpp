// Tests of the forward model (muscle/deformer.h, method.md §3–4): the fast path against the naive
// reference, per-vertex evaluation, candidate sets, the exact Jacobian against finite
// differences, linearity, the jaw (hand values, order of evaluation), mirroring, degenerate
// inputs, clamping, the eyes, the eyelids, and GeoFace's waters muscles against an independent
// float version (IsClosedOutward: is_closed_outward_test.cpp; the DOF layout of the lids:
// eyes_test.cpp).
//
// Parameterised over the faces "geoface" (GeoFace data from FACECAP_GEOFACE_DIR or the build's
// default folder; missing data fails) and "default" (assets/faces/default).
#include "muscle/deformer.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <numbers>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "muscle/face_io.h"
#include "muscle/geoface.h"
#include "test_faces.h"
#include "util/error.h"

namespace facecap {
namespace {

namespace fs = std::filesystem;

constexpr double kTol = 1e-12;       // fast path vs reference; exact identities
constexpr double kMirrorTol = 1e-9;  // mirrored deformation (jaw weights via graph distances)
constexpr double kFdStep = 1e-6;     // central finite-difference step
constexpr double kFdTol = 1e-6;      // relative agreement of Jacobian and finite differences
constexpr double kKinkTol = 1e-3;    // one-sided differences further apart: a zone boundary
constexpr double kMaxKinkFraction = 0.01;
constexpr float kFloatRelTol = 1e-5f;  // GeoFace's float arithmetic
constexpr double kPi = std::numbers::pi;

// ---------------------------------------------------------------------------------------------
// Faces.

Eigen::Vector3d Mirror(const Eigen::Vector3d& p) { return {-p.x(), p.y(), p.z()}; }

// Jaw-rotated neutral position, written independently of the deformer (Eigen's AngleAxis).
Eigen::Vector3d HandJawRotated(const FaceModel& face, int v, double theta) {
  const Jaw& jaw = face.rig.jaw;
  const Eigen::Vector3d p0 = face.neutral.col(v);
  return jaw.pivot + Eigen::AngleAxisd(face.jaw_weights[v] * theta, jaw.axis) * (p0 - jaw.pivot);
}

// Uniform DOFs in their bounds shrunk by `margin` (a fraction of each range); the jaw open. The
// blinks too: strictly inside (0, 1) whenever margin > 0.
Eigen::VectorXd RandomDofs(const FaceModel& face, std::mt19937& rng, double margin = 0.0) {
  const std::vector<Dof> dofs = face.Dofs();
  Eigen::VectorXd out(dofs.size());
  for (size_t i = 0; i < dofs.size(); ++i) {
    const double range = dofs[i].max - dofs[i].min;
    double lo = dofs[i].min + margin * range;
    const double hi = dofs[i].max - margin * range;
    if (dofs[i].type == DofType::kJaw) lo = std::max(lo, 0.25 * dofs[i].max);
    out[static_cast<Eigen::Index>(i)] = std::uniform_real_distribution<double>(lo, hi)(rng);
  }
  return out;
}

Eigen::VectorXd BoundDofs(const FaceModel& face, bool upper) {
  const std::vector<Dof> dofs = face.Dofs();
  Eigen::VectorXd out(dofs.size());
  for (size_t i = 0; i < dofs.size(); ++i) out[i] = upper ? dofs[i].max : dofs[i].min;
  return out;
}

double MaxColumnDiff(const Eigen::Matrix3Xd& a, const Eigen::Matrix3Xd& b) {
  EXPECT_EQ(a.cols(), b.cols());
  if (a.cols() != b.cols() || a.cols() == 0) return a.cols() == b.cols() ? 0.0 : 1e300;
  return (a - b).colwise().norm().maxCoeff();
}

// A small face built in the test: OpenMesh topology, given jaw weights and rig.
FaceModel MakeFace(const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3i>& triangles,
                   const std::vector<double>& weights, const MuscleRig& rig) {
  FaceMesh mesh;
  std::vector<FaceMesh::VertexHandle> handles;
  for (const Eigen::Vector3d& p : points) {
    handles.push_back(mesh.add_vertex(FaceMesh::Point(p.x(), p.y(), p.z())));
  }
  for (const Eigen::Vector3i& t : triangles) {
    EXPECT_TRUE(mesh.add_face(handles[t[0]], handles[t[1]], handles[t[2]]).is_valid());
  }
  FaceModel face;
  face.name = "synthetic";
  face.SetMesh(mesh);
  face.jaw_weights = weights;
  face.rig = rig;
  face.Validate();
  return face;
}

Muscle LinearMuscle(const std::string& name, const Eigen::Vector3d& origin, const Eigen::Vector3d& insertion,
                    double zone_deg, double rs, double rf, MuscleProfile profile = MuscleProfile::kPaper) {
  Muscle m;
  m.name = name;
  m.type = MuscleType::kLinear;
  m.profile = profile;
  m.origin = origin;
  m.insertion = insertion;
  m.zone_rad = zone_deg * kPi / 180.0;
  m.rs = rs;
  m.rf = rf;
  m.min = 0.0;
  m.max = 2.0;
  return m;
}

// ---------------------------------------------------------------------------------------------
// Parameterised over the faces.

class FaceDeformerTest : public testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    if (GetParam() == "geoface") {
      ASSERT_TRUE(HaveGeoFaceData());
    }
    const CachedFace& c = GetFace(GetParam());
    ASSERT_TRUE(c.loaded) << c.error;
    face_ = &c.loaded->face;
    deformer_ = std::make_unique<FaceDeformer>(face_);
  }
  const FaceModel& face() const { return *face_; }
  const FaceDeformer& deformer() const { return *deformer_; }
  // Vertices to check one by one: all of a small face, an even spread of a large one.
  std::vector<int> SampleVertices(int max_count) const {
    const int n = face().VertexCount();
    const int stride = std::max(1, n / max_count);
    std::vector<int> out;
    for (int v = 0; v < n; v += stride) out.push_back(v);
    return out;
  }

 private:
  const FaceModel* face_ = nullptr;
  std::unique_ptr<FaceDeformer> deformer_;
};

// Every vertex a lid (upper or lower) can move, with an even spread of the rest.
std::vector<int> WithLidVertices(const FaceDeformer& deformer, std::vector<int> vertices) {
  for (int e = 0; e < static_cast<int>(deformer.face().rig.eyes.size()); ++e) {
    for (const auto part : {FaceDeformer::LidPart::kUpper, FaceDeformer::LidPart::kLower}) {
      const std::vector<int>& lid = deformer.LidVertices(e, part);
      vertices.insert(vertices.end(), lid.begin(), lid.end());
    }
  }
  return vertices;
}

TEST_P(FaceDeformerTest, DeformEqualsNaive) {
  std::mt19937 rng(1);
  std::vector<Eigen::VectorXd> samples = {face().NeutralDofs(), BoundDofs(face(), true), BoundDofs(face(), false)};
  for (int i = 0; i < 20; ++i) samples.push_back(RandomDofs(face(), rng));
  Eigen::Matrix3Xd fast, naive;
  for (const Eigen::VectorXd& dofs : samples) {
    deformer().Deform(dofs, &fast);
    DeformNaive(face(), dofs, &naive);
    ASSERT_EQ(fast.cols(), face().VertexCount());
    EXPECT_LE(MaxColumnDiff(fast, naive), kTol) << "dofs " << dofs.transpose();
  }
  // The random samples move the face (the comparison is not of two neutral faces).
  deformer().Deform(samples.back(), &fast);
  EXPECT_GT(MaxColumnDiff(fast, face().neutral), 1e-3);
}

TEST_P(FaceDeformerTest, DeformVertexEqualsDeformColumn) {
  std::mt19937 rng(2);
  Eigen::Matrix3Xd positions;
  for (int i = 0; i < 4; ++i) {
    const Eigen::VectorXd dofs = i == 0 ? BoundDofs(face(), true) : RandomDofs(face(), rng);
    deformer().Deform(dofs, &positions);
    for (int v : SampleVertices(5000)) {
      ASSERT_LE((deformer().DeformVertex(dofs, v) - positions.col(v)).norm(), kTol) << "vertex " << v;
    }
  }
}

TEST_P(FaceDeformerTest, CandidateSetsHoldEveryMovedVertex) {
  const FaceModel& f = face();
  const int n = f.VertexCount();
  const int muscles = static_cast<int>(f.rig.muscles.size());
  ASSERT_GT(muscles, 0);
  // Jaw angles: the bounds, neutral and random ones in between (fewer for a large face).
  std::mt19937 rng(3);
  std::vector<double> angles = {f.rig.jaw.min_rad, 0.0, f.rig.jaw.max_rad};
  const int extra = std::clamp(4000000 / std::max(1, n * muscles), 5, 40);
  std::uniform_real_distribution<double> u(f.rig.jaw.min_rad, f.rig.jaw.max_rad);
  for (int i = 0; i < extra; ++i) angles.push_back(u(rng));

  long moved_total = 0;
  for (int m = 0; m < muscles; ++m) {
    const std::vector<int>& cand = deformer().MuscleCandidates(m);
    EXPECT_TRUE(std::is_sorted(cand.begin(), cand.end()));
    EXPECT_LT(static_cast<int>(cand.size()), n) << f.rig.muscles[m].name;
    for (double theta : angles) {
      for (int v = 0; v < n; ++v) {
        const Eigen::Vector3d pt = HandJawRotated(f, v, theta);
        if (UnitDisplacement(f.rig.muscles[m], pt) == Eigen::Vector3d::Zero()) continue;
        ++moved_total;
        ASSERT_TRUE(std::binary_search(cand.begin(), cand.end(), v))
            << "muscle " << f.rig.muscles[m].name << " moves vertex " << v << " at jaw " << theta
            << " but the vertex is not a candidate";
        const std::vector<int> dofs = deformer().VertexDofs(v);
        ASSERT_NE(std::find(dofs.begin(), dofs.end(), m), dofs.end());
      }
    }
  }
  EXPECT_GT(moved_total, 0);
  // VertexDofs lists the jaw exactly where the weight is positive.
  for (int v = 0; v < n; ++v) {
    const std::vector<int> dofs = deformer().VertexDofs(v);
    const bool has_jaw = std::find(dofs.begin(), dofs.end(), f.JawDof()) != dofs.end();
    ASSERT_EQ(has_jaw, f.jaw_weights[v] > 0.0) << "vertex " << v;
  }
}

TEST_P(FaceDeformerTest, JacobianMatchesFiniteDifferences) {
  const FaceModel& f = face();
  const std::vector<Dof> dof_list = f.Dofs();
  std::mt19937 rng(4);
  int jaw_checked = 0, jaw_kinks = 0, muscle_checked = 0, lid_checked = 0, pitch_checked = 0;
  // An even spread of the face and every vertex a lid moves.
  const std::vector<int> vertices = WithLidVertices(deformer(), SampleVertices(600));
  for (int sample = 0; sample < 3; ++sample) {
    const Eigen::VectorXd dofs = RandomDofs(f, rng, 0.1);
    for (int e = 0; e < static_cast<int>(f.rig.eyes.size()); ++e) {
      if (f.LidDof(e) >= 0) {
        ASSERT_TRUE(dofs[f.LidDof(e)] > 0.0 && dofs[f.LidDof(e)] < 1.0);
      }
    }
    const double theta = dofs[f.JawDof()];
    for (int v : vertices) {
      const Eigen::Matrix3Xd jac = deformer().VertexJacobian(dofs, v);
      ASSERT_EQ(jac.cols(), f.DofCount());
      ASSERT_TRUE(jac.allFinite()) << "vertex " << v;
      const std::vector<int> vertex_dofs = deformer().VertexDofs(v);
      const bool lidded = std::any_of(vertex_dofs.begin(), vertex_dofs.end(), [&](int d) {
        return dof_list[d].type == DofType::kLid || dof_list[d].type == DofType::kGaze;
      });
      const Eigen::Vector3d pt = deformer().JawRotated(v, theta);
      EXPECT_LE((pt - HandJawRotated(f, v, theta)).norm(), kTol);
      for (int d = 0; d < f.DofCount(); ++d) {
        const Eigen::Vector3d col = jac.col(d);
        const DofType type = dof_list[d].type;
        if (type == DofType::kGaze && d == f.GazeYawDof()) {
          EXPECT_EQ(col, Eigen::Vector3d::Zero()) << "the gaze yaw moves the skin";
          continue;
        }
        if (col != Eigen::Vector3d::Zero()) {
          EXPECT_NE(std::find(vertex_dofs.begin(), vertex_dofs.end(), d), vertex_dofs.end())
              << "DOF " << dof_list[d].name << " moves vertex " << v << " but is not listed";
        }
        auto at = [&](double delta) {
          Eigen::VectorXd x = dofs;
          x[d] += delta;
          return deformer().DeformVertex(x, v);
        };
        const Eigen::Vector3d f0 = at(0.0), fp = at(kFdStep), fm = at(-kFdStep);
        const Eigen::Vector3d central = (fp - fm) / (2 * kFdStep);
        const double scale = std::max(1.0, col.norm());
        if (type == DofType::kJaw) {
          // Crossing a zone edge or Rf within the step makes the model only C0 there; the two
          // one-sided differences then disagree and the point is not a test of the derivative.
          const Eigen::Vector3d forward = (fp - f0) / kFdStep, backward = (f0 - fm) / kFdStep;
          ++jaw_checked;
          if ((forward - backward).norm() > kKinkTol * scale) {
            ++jaw_kinks;
            continue;
          }
          EXPECT_LE((col - central).norm(), kFdTol * scale)
              << "jaw column at vertex " << v << ": " << col.transpose() << " vs " << central.transpose();
        } else if (type == DofType::kLid || type == DofType::kGaze) {
          // A blink or the gaze pitch turns the vertex about its lids' hinges: smooth, no zone edges.
          EXPECT_LE((col - central).norm(), kFdTol * scale) << dof_list[d].name << " at vertex " << v;
          if (col != Eigen::Vector3d::Zero()) ++(type == DofType::kLid ? lid_checked : pitch_checked);
        } else {
          // Contractions enter linearly: the column is δ_m(p_θ) exactly (turned by a lid's
          // rotation where one moves the vertex, which the finite differences check).
          if (!lidded) {
            EXPECT_LE((col - UnitDisplacement(f.rig.muscles[d], pt)).norm(), kTol);
          }
          EXPECT_LE((col - central).norm(), kFdTol * scale) << dof_list[d].name << " at vertex " << v;
          ++muscle_checked;
        }
      }
    }
  }
  EXPECT_GT(muscle_checked, 0);
  EXPECT_GT(jaw_checked, 0);
  if (f.HasLids()) {
    EXPECT_GT(lid_checked, 0);
    EXPECT_GT(pitch_checked, 0);
  }
  EXPECT_LE(jaw_kinks, kMaxKinkFraction * jaw_checked) << jaw_kinks << " of " << jaw_checked;
}

TEST_P(FaceDeformerTest, JawColumnIncludesTheMuscleChainTerm) {
  // With muscles active, the exact jaw column differs from the paper's w · a × (p_θ − r) alone
  // wherever a muscle acts on a jaw vertex; the finite-difference test above holds it to the
  // exact one. Here: at least one vertex where the two differ clearly.
  const FaceModel& f = face();
  std::mt19937 rng(5);
  const Eigen::VectorXd dofs = RandomDofs(f, rng, 0.1);
  const Jaw& jaw = f.rig.jaw;
  double largest = 0.0;
  for (int v = 0; v < f.VertexCount(); ++v) {
    if (f.jaw_weights[v] <= 0.0) continue;
    const Eigen::Vector3d pt = deformer().JawRotated(v, dofs[f.JawDof()]);
    const Eigen::Vector3d paper = f.jaw_weights[v] * jaw.axis.cross(pt - jaw.pivot);
    largest = std::max(largest, (deformer().VertexJacobian(dofs, v).col(f.JawDof()) - paper).norm());
  }
  EXPECT_GT(largest, 1e-3);
}

TEST_P(FaceDeformerTest, LinearInContractionsAtFixedJaw) {
  const FaceModel& f = face();
  std::mt19937 rng(6);
  for (const Muscle& m : f.rig.muscles) ASSERT_TRUE(m.min <= 0.0 && m.max >= 0.0) << m.name;
  Eigen::Matrix3Xd base, at_k, at_ak;
  for (int sample = 0; sample < 4; ++sample) {
    // Contractions in [min/2, max/2] so that 2k stays in bounds.
    Eigen::VectorXd k = RandomDofs(f, rng);
    for (size_t m = 0; m < f.rig.muscles.size(); ++m) k[m] *= 0.5;
    // The same jaw, gaze and blinks without the muscles: a lid turns the muscles' sum with the
    // rest of the position, so the sum stays linear in k.
    Eigen::VectorXd jaw_only = k;
    for (size_t m = 0; m < f.rig.muscles.size(); ++m) jaw_only[m] = 0.0;
    deformer().Deform(jaw_only, &base);
    deformer().Deform(k, &at_k);
    for (double a : {0.0, 0.5, 2.0}) {
      Eigen::VectorXd ak = k;
      for (size_t m = 0; m < f.rig.muscles.size(); ++m) ak[m] *= a;
      deformer().Deform(ak, &at_ak);
      EXPECT_LE(MaxColumnDiff(at_ak - base, a * (at_k - base)), kTol) << "a = " << a;
    }
  }
}

TEST_P(FaceDeformerTest, JawAloneMovesOnlyWeightedVertices) {
  const FaceModel& f = face();
  Eigen::VectorXd dofs = f.NeutralDofs();
  dofs[f.JawDof()] = f.rig.jaw.max_rad;
  Eigen::Matrix3Xd positions;
  deformer().Deform(dofs, &positions);
  int moved = 0;
  for (int v = 0; v < f.VertexCount(); ++v) {
    if (f.jaw_weights[v] == 0.0) {
      ASSERT_EQ(positions.col(v), f.neutral.col(v)) << "vertex " << v << " has jaw weight 0";
    } else {
      EXPECT_LE((positions.col(v) - HandJawRotated(f, v, f.rig.jaw.max_rad)).norm(), kTol);
      if ((positions.col(v) - f.neutral.col(v)).norm() > 1e-6) ++moved;
    }
  }
  EXPECT_GT(moved, 0);
}

TEST_P(FaceDeformerTest, NoNaNAtTheBounds) {
  const FaceModel& f = face();
  Eigen::Matrix3Xd positions, normals;
  for (bool upper : {true, false}) {
    const Eigen::VectorXd dofs = BoundDofs(f, upper);
    deformer().Deform(dofs, &positions);
    EXPECT_TRUE(positions.allFinite());
    ComputeVertexNormals(positions, f.triangles, &normals);
    ASSERT_TRUE(normals.allFinite());
    for (Eigen::Index v = 0; v < normals.cols(); ++v) {
      const double len = normals.col(v).norm();
      EXPECT_TRUE(len == 0.0 || std::abs(len - 1.0) < 1e-9) << "normal " << v << " length " << len;
    }
    for (int v : SampleVertices(300)) {
      EXPECT_TRUE(deformer().VertexJacobian(dofs, v).allFinite()) << "vertex " << v;
    }
  }
}

TEST_P(FaceDeformerTest, DofsAreClampedIntoBounds) {
  const FaceModel& f = face();
  const Eigen::VectorXd upper = BoundDofs(f, true), lower = BoundDofs(f, false);
  const Eigen::VectorXd over = upper + Eigen::VectorXd::Constant(upper.size(), 1.0);
  const Eigen::VectorXd under = lower - Eigen::VectorXd::Constant(lower.size(), 1.0);
  EXPECT_EQ(f.ClampDofs(over), upper);
  EXPECT_EQ(f.ClampDofs(under), lower);
  Eigen::Matrix3Xd a, b;
  deformer().Deform(over, &a);
  deformer().Deform(upper, &b);
  EXPECT_EQ(a, b);
  DeformNaive(f, over, &a);
  DeformNaive(f, upper, &b);
  EXPECT_EQ(a, b);
  deformer().Deform(under, &a);
  deformer().Deform(lower, &b);
  EXPECT_EQ(a, b);
  for (int v : SampleVertices(50)) {
    EXPECT_EQ(deformer().DeformVertex(over, v), deformer().DeformVertex(upper, v));
    EXPECT_EQ(deformer().VertexJacobian(under, v), deformer().VertexJacobian(lower, v));
  }
  for (int e = 0; e < static_cast<int>(f.rig.eyes.size()); ++e) {
    EXPECT_TRUE(deformer().EyeFromNeutral(over, e).isApprox(deformer().EyeFromNeutral(upper, e)));
  }
}

TEST_P(FaceDeformerTest, EyeGazeDirections) {
  const FaceModel& f = face();
  ASSERT_TRUE(f.HasGaze());
  ASSERT_GT(f.rig.gaze.yaw_max_rad, 0.3);
  ASSERT_GT(f.rig.gaze.pitch_max_rad, 0.2);
  const Eigen::Vector3d gaze = Eigen::Vector3d::UnitZ();
  for (int e = 0; e < static_cast<int>(f.rig.eyes.size()); ++e) {
    const Eigen::Vector3d c = f.rig.eyes[e].centre;
    Eigen::VectorXd dofs = f.NeutralDofs();
    EXPECT_TRUE(deformer().EyeFromNeutral(dofs, e).isApprox(Eigen::Isometry3d::Identity()));
    dofs[f.GazeYawDof()] = 0.3;
    Eigen::Isometry3d t = deformer().EyeFromNeutral(dofs, e);
    EXPECT_LE((t.linear() * gaze - Eigen::Vector3d(std::sin(0.3), 0, std::cos(0.3))).norm(), kTol);
    EXPECT_LE((t * c - c).norm(), kTol);
    dofs[f.GazeYawDof()] = 0.0;
    dofs[f.GazePitchDof()] = 0.2;
    t = deformer().EyeFromNeutral(dofs, e);
    EXPECT_LE((t.linear() * gaze - Eigen::Vector3d(0, std::sin(0.2), std::cos(0.2))).norm(), kTol);
    EXPECT_LE((t * c - c).norm(), kTol);
    dofs[f.GazeYawDof()] = -0.3;
    t = deformer().EyeFromNeutral(dofs, e);
    const Eigen::Vector3d dir = t.linear() * gaze;
    EXPECT_LT(dir.x(), 0.0);
    EXPECT_GT(dir.y(), 0.0);
    EXPECT_NEAR(t.linear().determinant(), 1.0, kTol);
    EXPECT_LE((t * c - c).norm(), kTol);
    // A point in front of the eye swings with the gaze, at the same distance from the centre.
    const Eigen::Vector3d front = c + f.rig.eyes[e].radius * gaze;
    EXPECT_NEAR((t * front - c).norm(), f.rig.eyes[e].radius, kTol);
  }
}

// Open lids with the gaze level (the lids then at their rest angle) leave the face as without lids;
// the gaze pitch's column alone tells them apart (the lids follow it).
TEST_P(FaceDeformerTest, OpenLidsLeaveTheFaceExactlyAsWithoutLids) {
  const FaceModel& f = face();
  FaceModel bare = f;
  for (EyeSpec& e : bare.rig.eyes) e.lid = EyeLidSpec{};
  const FaceDeformer bare_deformer(&bare);
  ASSERT_EQ(bare.DofCount(), f.DofCount() - f.LidCount());
  std::mt19937 rng(12);
  Eigen::Matrix3Xd with, without;
  for (int sample = 0; sample < 4; ++sample) {
    Eigen::VectorXd dofs = sample == 0 ? f.NeutralDofs() : RandomDofs(f, rng);
    for (int e = 0; e < static_cast<int>(f.rig.eyes.size()); ++e) {
      if (f.LidDof(e) >= 0) dofs[f.LidDof(e)] = 0.0;
    }
    if (f.HasGaze()) dofs[f.GazePitchDof()] = 0.0;
    const Eigen::VectorXd bare_dofs = dofs.head(bare.DofCount());
    deformer().Deform(dofs, &with);
    bare_deformer.Deform(bare_dofs, &without);
    ASSERT_EQ(with, without) << "sample " << sample;
    if (sample == 0) {
      EXPECT_EQ(with, f.neutral);
    }
    DeformNaive(f, dofs, &with);
    DeformNaive(bare, bare_dofs, &without);
    ASSERT_EQ(with, without) << "sample " << sample;
    for (int v : WithLidVertices(deformer(), SampleVertices(300))) {
      ASSERT_EQ(deformer().DeformVertex(dofs, v), bare_deformer.DeformVertex(bare_dofs, v)) << "vertex " << v;
      const Eigen::Matrix3Xd jac = deformer().VertexJacobian(dofs, v);
      Eigen::Matrix3Xd skin = jac.leftCols(bare.DofCount());
      if (f.HasGaze()) skin.col(f.GazePitchDof()).setZero();
      ASSERT_EQ(skin, bare_deformer.VertexJacobian(bare_dofs, v)) << "vertex " << v;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Faces, FaceDeformerTest, testing::Values("geoface", "default"),
                         [](const testing::TestParamInfo<std::string>& info) { return info.param; });

// ---------------------------------------------------------------------------------------------
// Synthetic faces.

TEST_P(FaceDeformerTest, SubdividedFaceMovesTheOriginalVerticesAlike) {
  const FaceModel fine = SubdivideFace(face(), 1);
  ASSERT_NO_THROW(fine.Validate());
  std::set<std::pair<int, int>> edges;
  for (const Eigen::Vector3i& t : face().triangles) {
    for (int k = 0; k < 3; ++k) edges.emplace(std::min(t[k], t[(k + 1) % 3]), std::max(t[k], t[(k + 1) % 3]));
  }
  EXPECT_EQ(fine.VertexCount(), face().VertexCount() + static_cast<int>(edges.size()));
  EXPECT_EQ(fine.TriangleCount(), 4 * face().TriangleCount());
  EXPECT_EQ(fine.neutral.leftCols(face().VertexCount()), face().neutral);
  EXPECT_EQ(fine.rig.markers.size(), face().rig.markers.size());
  // Triangle i's children are 4i…4i+3, the first with corner a and the midpoints of ab and ca.
  const Eigen::Index n = face().VertexCount();
  for (size_t i = 0; i < face().triangles.size(); i += 97) {
    const Eigen::Vector3i& t = face().triangles[i];
    const Eigen::Vector3i& c = fine.triangles[4 * i];
    EXPECT_EQ(c[0], t[0]);
    EXPECT_LE((fine.neutral.col(c[1]) - 0.5 * (face().neutral.col(t[0]) + face().neutral.col(t[1]))).norm(), kTol);
    EXPECT_LE((fine.neutral.col(c[2]) - 0.5 * (face().neutral.col(t[2]) + face().neutral.col(t[0]))).norm(), kTol);
  }
  const FaceDeformer fine_deformer(&fine);
  std::mt19937 rng(3);
  Eigen::Matrix3Xd coarse_out, fine_out;
  for (int i = 0; i < 5; ++i) {
    const Eigen::VectorXd dofs = RandomDofs(face(), rng);
    deformer().Deform(dofs, &coarse_out);
    fine_deformer.Deform(dofs, &fine_out);
    EXPECT_LE(MaxColumnDiff(fine_out.leftCols(n), coarse_out), kTol);
    EXPECT_GT(MaxColumnDiff(fine_out.rightCols(fine.VertexCount() - n), fine.neutral.rightCols(fine.VertexCount() - n)),
              1e-3);
  }
  EXPECT_THROW(SubdivideFace(face(), 5), InputError);
  EXPECT_THROW(SubdivideFace(face(), -1), InputError);
}

// ---------------------------------------------------------------------------------------------
// Eyelids (method.md §3 "Eyelids").

// A synthetic eye at the origin, radius 1 (mm), looking along +z: corners (∓1, 0, 1), so the
// hinge axis is +x and t = (x + 1)/2; the margins at 1.2 from the centre, 53.13° (upper) and
// 126.87° (lower) from +y toward +z in the y–z plane, so Δφ = +73.74° (about +x, upper → lower).
// φ (positive toward the brow) is then 53.13° minus a vertex's angle from +y toward +z; the lower
// lid's φ (positive toward the cheek) that angle minus 126.87°, its far edge 1 − S(φ; 12°, 35°).
FaceModel LidFace() {
  auto at = [](double angle_deg, double r, double x = 0.0) {
    const double a = angle_deg * kPi / 180.0;
    return Eigen::Vector3d(x, r * std::cos(a), r * std::sin(a));
  };
  constexpr double kUpper = 53.13010235415598;                           // atan2(0.8, 0.6) in degrees
  const std::vector<Eigen::Vector3d> points = {{-1, 0, 1},               // 0 inner corner
                                               {1, 0, 1},                // 1 outer corner
                                               at(kUpper, 1.2),          // 2 upper margin: w = 1
                                               at(180.0 - kUpper, 1.2),  // 3 lower margin: w = 0
                                               at(kUpper - 35.0, 1.2),  // 4 φ = 35°: f_up = 1 − S(35; 20, 50) = 1/2
                                               at(kUpper + 4.0, 1.2),  // 5 φ = −4°: f_up = S(−4; −6, −2) = 1/2
                                               at(kUpper, 8.0),        // 6 r = 8: f_depth = 1 − S(8; 5, 11) = 1/2
                                               at(kUpper, 1.2, 0.8),   // 7 t = 0.9: f_side = S(0.1; 0, 0.3) = 7/27
                                               at(kUpper, 1.2, 1.5),   // 8 t = 1.25: beyond the outer corner
                                               {0.0, 1.0, -0.1},       // 9 behind the eye centre's plane
                                               at(kUpper + 10.0, 1.2),  // 10 φ = −10°: below the margin's ramp
                                               at(180.0 - kUpper + 23.5, 1.2)};  // 11 lower lid, 23.5° down: 1/2
  MuscleRig rig;
  EyeSpec eye;
  eye.name = "left";
  eye.centre = Eigen::Vector3d::Zero();
  eye.radius = 1.0;
  eye.iris_radius = 0.5;
  eye.pupil_radius = 0.2;
  eye.lid = {2, 3, 0, 1};
  rig.eyes = {eye};
  return MakeFace(points, {{0, 2, 1}, {0, 1, 3}}, std::vector<double>(points.size(), 0.0), rig);
}

TEST(Eyelid, WeightsAndClosingMatchHandValues) {
  const FaceModel face = LidFace();
  const FaceDeformer deformer(&face);
  ASSERT_EQ(face.DofCount(), 4);  // jaw, gaze yaw and pitch, blink_L
  const int blink = face.LidDof(0);
  ASSERT_EQ(blink, 3);
  const double delta_phi = 2.0 * std::atan2(0.6, 0.8);  // 2 × (90° − 53.13°) = 73.74°
  const std::vector<int> expected_vertices = {2, 4, 5, 6, 7};
  EXPECT_EQ(deformer.LidVertices(0), expected_vertices);
  const std::vector<double> expected_weights = {1.0, 0.5, 0.5, 0.5, 7.0 / 27.0};
  ASSERT_EQ(deformer.LidWeights(0).size(), expected_weights.size());
  for (size_t i = 0; i < expected_weights.size(); ++i) {
    EXPECT_NEAR(deformer.LidWeights(0)[i], expected_weights[i], 1e-12) << "vertex " << expected_vertices[i];
  }
  for (int v = 0; v < face.VertexCount(); ++v) {
    const std::vector<int> dofs = deformer.VertexDofs(v);
    const bool listed = std::find(dofs.begin(), dofs.end(), blink) != dofs.end();
    EXPECT_EQ(listed, std::binary_search(expected_vertices.begin(), expected_vertices.end(), v)) << "vertex " << v;
  }

  Eigen::VectorXd dofs = face.NeutralDofs();
  for (double b : {1.0, 0.5}) {
    dofs[blink] = b;
    Eigen::Matrix3Xd p, naive;
    deformer.Deform(dofs, &p);
    DeformNaive(face, dofs, &naive);
    EXPECT_LE(MaxColumnDiff(p, naive), kTol) << "blink " << b;
    for (int i = 0; i < static_cast<int>(expected_vertices.size()); ++i) {
      const int v = expected_vertices[static_cast<size_t>(i)];
      const Eigen::Vector3d hand =
          Eigen::AngleAxisd(b * delta_phi * expected_weights[static_cast<size_t>(i)], Eigen::Vector3d::UnitX()) *
          face.neutral.col(v);
      EXPECT_LE((p.col(v) - hand).norm(), kTol) << "vertex " << v << " at blink " << b;
      EXPECT_LE((deformer.DeformVertex(dofs, v) - p.col(v)).norm(), kTol);
      // ∂p/∂b = Δφ w a × (p − c).
      const Eigen::Vector3d column =
          delta_phi * expected_weights[static_cast<size_t>(i)] * Eigen::Vector3d::UnitX().cross(p.col(v));
      EXPECT_LE((deformer.VertexJacobian(dofs, v).col(blink) - column).norm(), kTol) << "vertex " << v;
    }
    for (int v : {0, 1, 3, 8, 9, 10}) EXPECT_EQ(p.col(v), face.neutral.col(v)) << "vertex " << v;
  }
  // Shut, the upper margin lies on the lower; half shut, straight in front of the eye.
  dofs[blink] = 1.0;
  EXPECT_LE((deformer.DeformVertex(dofs, 2) - face.neutral.col(3)).norm(), kTol);
  dofs[blink] = 0.5;
  EXPECT_LE((deformer.DeformVertex(dofs, 2) - Eigen::Vector3d(0, 0, 1.2)).norm(), kTol);
}

// The lids follow the eye's vertical turn: the upper by 0.9 of it, the lower by 0.3 (the shares of
// EyeLidSpec); shut, the upper margin lies on the lower wherever the eye looks.
TEST(Eyelid, TheLidsFollowTheGazePitchByTheirShares) {
  const FaceModel face = LidFace();
  const FaceDeformer deformer(&face);
  const int blink = face.LidDof(0), pitch = face.GazePitchDof();
  const double delta_phi = 2.0 * std::atan2(0.6, 0.8);
  const std::vector<int> lower_vertices = {3, 11};
  EXPECT_EQ(deformer.LidVertices(0, FaceDeformer::LidPart::kLower), lower_vertices);
  ASSERT_EQ(deformer.LidWeights(0, FaceDeformer::LidPart::kLower).size(), 2u);
  EXPECT_NEAR(deformer.LidWeights(0, FaceDeformer::LidPart::kLower)[0], 1.0, 1e-12);
  EXPECT_NEAR(deformer.LidWeights(0, FaceDeformer::LidPart::kLower)[1], 0.5, 1e-12);
  // The eye turns by −ψ about +x, which is the hinge axis here.
  const Eigen::Vector3d x = Eigen::Vector3d::UnitX();
  for (const auto& [b, psi] :
       std::vector<std::pair<double, double>>{{0.0, -0.3}, {0.0, 0.2}, {0.5, -0.3}, {1.0, 0.25}}) {
    SCOPED_TRACE(testing::Message() << "blink " << b << ", pitch " << psi);
    Eigen::VectorXd dofs = face.NeutralDofs();
    dofs[blink] = b;
    dofs[pitch] = psi;
    const double by_pitch_upper = -0.9 * (1.0 - b) - 0.3 * b, by_pitch_lower = -0.3;
    const double upper = b * delta_phi + psi * by_pitch_upper, lower = psi * by_pitch_lower;
    Eigen::Matrix3Xd p, naive;
    deformer.Deform(dofs, &p);
    DeformNaive(face, dofs, &naive);
    EXPECT_LE(MaxColumnDiff(p, naive), kTol);
    auto turned = [&](int v, double angle) {
      return Eigen::Vector3d(Eigen::AngleAxisd(angle, x) * face.neutral.col(v));
    };
    EXPECT_LE((p.col(2) - turned(2, upper)).norm(), kTol);
    EXPECT_LE((p.col(4) - turned(4, 0.5 * upper)).norm(), kTol);
    EXPECT_LE((p.col(3) - turned(3, lower)).norm(), kTol);
    EXPECT_LE((p.col(11) - turned(11, 0.5 * lower)).norm(), kTol);
    for (int v : {0, 1, 8, 9, 10}) EXPECT_EQ(p.col(v), face.neutral.col(v)) << "vertex " << v;
    if (b == 0.0) {
      // Down (ψ < 0) lowers both margins, the upper the more: the fissure narrows.
      EXPECT_EQ(p.col(2).y() < face.neutral.col(2).y(), psi < 0.0);
      EXPECT_EQ(p.col(3).y() < face.neutral.col(3).y(), psi < 0.0);
    }
    if (b == 1.0) {
      EXPECT_LE((p.col(2) - p.col(3)).norm(), kTol) << "shut, the margins meet";
    }
    // ∂p/∂ψ = w ∂β/∂ψ a × (p − c), ∂p/∂b = w (Δφ + ψ (f_shut − f_open)) a × (p − c).
    EXPECT_LE((deformer.VertexJacobian(dofs, 2).col(pitch) - by_pitch_upper * x.cross(p.col(2))).norm(), kTol);
    EXPECT_LE((deformer.VertexJacobian(dofs, 2).col(blink) - (delta_phi + psi * 0.6) * x.cross(p.col(2))).norm(), kTol);
    EXPECT_LE((deformer.VertexJacobian(dofs, 3).col(pitch) - by_pitch_lower * x.cross(p.col(3))).norm(), kTol);
    EXPECT_EQ(deformer.VertexJacobian(dofs, 3).col(blink), Eigen::Vector3d::Zero()) << "a blink leaves the lower lid";
  }
  // Shares of 0: the lids stay wherever the eye looks.
  FaceModel still = face;
  still.rig.eyes[0].lid.upper_follow = still.rig.eyes[0].lid.lower_follow = 0.0;
  const FaceDeformer still_deformer(&still);
  Eigen::VectorXd dofs = still.NeutralDofs();
  dofs[pitch] = -0.3;
  Eigen::Matrix3Xd p;
  still_deformer.Deform(dofs, &p);
  EXPECT_EQ(p, still.neutral);
  EXPECT_EQ(still_deformer.VertexJacobian(dofs, 2).col(pitch), Eigen::Vector3d::Zero());
  // Shares outside [0, 1.5] are refused by name.
  still.rig.eyes[0].lid.upper_follow = 2.0;
  EXPECT_THROW(still.Validate(), InputError);
}

TEST(Eyelid, DegenerateLidGeometryIsRefused) {
  FaceModel face = LidFace();
  face.rig.eyes[0].lid.outer = 0;  // both corners on one vertex
  EXPECT_THROW(face.Validate(), InputError);
  face.rig.eyes[0].lid = {2, 2, 0, 1};  // upper and lower in one direction
  EXPECT_THROW(face.Validate(), InputError);
  // The deformer leaves such a lid still rather than producing NaNs.
  const FaceDeformer deformer(&face);
  Eigen::VectorXd dofs = face.NeutralDofs();
  dofs[face.LidDof(0)] = 1.0;
  Eigen::Matrix3Xd p;
  deformer.Deform(dofs, &p);
  EXPECT_EQ(p, face.neutral);
}

// The default head's lids (assets/faces/default/muscles.json).
class DefaultHeadLids : public testing::Test {
 protected:
  void SetUp() override {
    const CachedFace& c = GetFace("default");
    ASSERT_TRUE(c.loaded) << c.error;
    face_ = &c.loaded->face;
    deformer_ = std::make_unique<FaceDeformer>(face_);
    ASSERT_EQ(face_->LidCount(), 2);
  }
  const FaceModel& face() const { return *face_; }
  const FaceDeformer& deformer() const { return *deformer_; }

 private:
  const FaceModel* face_ = nullptr;
  std::unique_ptr<FaceDeformer> deformer_;
};

TEST_F(DefaultHeadLids, ABlinkClosesTheUpperMarginOntoTheLower) {
  const FaceModel& f = face();
  for (int e = 0; e < 2; ++e) {
    SCOPED_TRACE(f.rig.eyes[e].name);
    const EyeLidSpec& lid = f.rig.eyes[e].lid;
    const Eigen::Vector3d c = f.rig.eyes[e].centre;
    Eigen::VectorXd dofs = f.NeutralDofs();
    Eigen::Matrix3Xd p;
    auto gap_mm = [&](double blink) {
      dofs[f.LidDof(e)] = blink;
      deformer().Deform(dofs, &p);
      return (p.col(lid.upper) - p.col(lid.lower)).norm() * f.mm_per_unit;
    };
    const double open = gap_mm(0.0), half = gap_mm(0.5), shut = gap_mm(1.0);
    EXPECT_GT(open, 5.0);
    EXPECT_LT(half, open);
    EXPECT_LT(shut, half);
    EXPECT_LE(shut, 1.5);
    // Only the upper lid moves: the lower margin and the other eye's lids stay.
    EXPECT_EQ(p.col(lid.lower), f.neutral.col(lid.lower));
    const EyeLidSpec& other = f.rig.eyes[1 - e].lid;
    EXPECT_EQ(p.col(other.upper), f.neutral.col(other.upper));
    const std::vector<int>& moved = deformer().LidVertices(e);
    const auto upper = std::lower_bound(moved.begin(), moved.end(), lid.upper);
    ASSERT_TRUE(upper != moved.end() && *upper == lid.upper);
    EXPECT_EQ(deformer().LidWeights(e)[static_cast<size_t>(upper - moved.begin())], 1.0);
    // A rotation about the eye centre: nothing comes nearer the eyeball.
    for (int v : deformer().LidVertices(e)) {
      EXPECT_NEAR((p.col(v) - c).norm(), (f.neutral.col(v) - c).norm(), 1e-9) << "vertex " << v;
    }
  }
}

// Looking down, the default head's upper lid keeps its place over the iris (it turns 0.9 of the
// eye's turn about its hinge) and the lower lid comes down a third as far: no white shows above
// the iris, as on a real face.
TEST_F(DefaultHeadLids, LookingDownTheLidsComeDownWithTheEye) {
  const FaceModel& f = face();
  for (int e = 0; e < 2; ++e) {
    SCOPED_TRACE(f.rig.eyes[e].name);
    const EyeLidSpec& lid = f.rig.eyes[e].lid;
    const Eigen::Vector3d c = f.rig.eyes[e].centre;
    const Eigen::Vector3d a = (f.neutral.col(lid.outer) - f.neutral.col(lid.inner)).normalized();
    Eigen::VectorXd dofs = f.NeutralDofs();
    dofs[f.GazePitchDof()] = -0.2;
    Eigen::Matrix3Xd p;
    deformer().Deform(dofs, &p);
    // The angle each margin turned about the hinge, against the eye's own turn about it.
    auto turned = [&](int v) {
      const Eigen::Vector3d d0 = f.neutral.col(v) - c, d1 = p.col(v) - c;
      return std::atan2(a.dot(d0.cross(d1)), (d0 - a * a.dot(d0)).dot(d1 - a * a.dot(d1)));
    };
    const double eye_turn = 0.2 * a.x();  // −ψ about +x, seen about a
    EXPECT_NEAR(turned(lid.upper), 0.9 * eye_turn, 1e-9);
    EXPECT_NEAR(turned(lid.lower), 0.3 * eye_turn, 0.02 * std::abs(eye_turn));
    EXPECT_LT(p.col(lid.upper).y(), f.neutral.col(lid.upper).y() - 1.5 / f.mm_per_unit) << "the upper lid came down";
    // Shut while looking down: the margins still meet.
    dofs[f.LidDof(e)] = 1.0;
    deformer().Deform(dofs, &p);
    EXPECT_LE((p.col(lid.upper) - p.col(lid.lower)).norm() * f.mm_per_unit, 1.5);
  }
}

TEST_F(DefaultHeadLids, NoMarkerMovesWithALid) {
  const FaceModel& f = face();
  ASSERT_FALSE(f.rig.markers.empty());
  std::mt19937 rng(13);
  for (const MarkerSpec& m : f.rig.markers) {
    for (int e = 0; e < 2; ++e) {
      for (const auto part : {FaceDeformer::LidPart::kUpper, FaceDeformer::LidPart::kLower}) {
        const std::vector<int>& lid = deformer().LidVertices(e, part);
        EXPECT_FALSE(std::binary_search(lid.begin(), lid.end(), m.vertex)) << m.name;
      }
    }
    const std::vector<int> dofs = deformer().VertexDofs(m.vertex);
    for (int e = 0; e < 2; ++e) EXPECT_EQ(std::count(dofs.begin(), dofs.end(), f.LidDof(e)), 0) << m.name;
    EXPECT_EQ(std::count(dofs.begin(), dofs.end(), f.GazePitchDof()), 0) << m.name;
  }
  for (int sample = 0; sample < 3; ++sample) {
    Eigen::VectorXd open = RandomDofs(f, rng), shut = open;
    for (int e = 0; e < 2; ++e) {
      open[f.LidDof(e)] = 0.0;
      shut[f.LidDof(e)] = 1.0;
    }
    open[f.GazePitchDof()] = 0.0;
    shut[f.GazePitchDof()] = -0.2;  // looking down as well
    Eigen::Matrix3Xd p_open, p_shut;
    deformer().Deform(open, &p_open);
    deformer().Deform(shut, &p_shut);
    EXPECT_GT(MaxColumnDiff(p_open, p_shut), 3.0 / f.mm_per_unit);  // the lids did move
    for (const MarkerSpec& m : f.rig.markers) {
      EXPECT_EQ(p_open.col(m.vertex), p_shut.col(m.vertex)) << m.name;
      const Eigen::Matrix3Xd jac = deformer().VertexJacobian(shut, m.vertex);
      EXPECT_EQ(jac.col(f.LidDof(0)), Eigen::Vector3d::Zero()) << m.name;
      EXPECT_EQ(jac.col(f.LidDof(1)), Eigen::Vector3d::Zero()) << m.name;
      EXPECT_EQ(jac.col(f.GazePitchDof()), Eigen::Vector3d::Zero()) << m.name;
    }
  }
}

TEST_F(DefaultHeadLids, NaiveReferenceAgreesWithBlinks) {
  const FaceModel& f = face();
  std::mt19937 rng(14);
  Eigen::Matrix3Xd fast, naive, still;
  for (const double blink : {1.0, 0.37}) {
    Eigen::VectorXd dofs = RandomDofs(f, rng);
    dofs[f.LidDof(0)] = blink;
    dofs[f.LidDof(1)] = 1.0 - 0.5 * blink;
    deformer().Deform(dofs, &fast);
    DeformNaive(f, dofs, &naive);
    EXPECT_LE(MaxColumnDiff(fast, naive), kTol) << "blink " << blink;
    dofs[f.LidDof(0)] = dofs[f.LidDof(1)] = 0.0;
    deformer().Deform(dofs, &still);
    EXPECT_GT(MaxColumnDiff(fast, still), 1.0 / f.mm_per_unit) << "the comparison is of moved lids";
  }
}

TEST(Jaw, RotationMatchesHandValues) {
  // Pivot r = (0, 1, 0), axis +x. Vertex p₀ = (0, 0, 1): p₀ − r = (0, −1, 1).
  // w = 1, θ = π/2: Rot_x(90°)(0, −1, 1) = (0, −1·0 − 1·1, −1·1 + 1·0) = (0, −1, −1)
  //   → p_θ = (0, 0, −1).
  // w = 1/2: Rot_x(45°)(0, −1, 1) = (0, −√2/2 − √2/2, −√2/2 + √2/2) = (0, −√2, 0)
  //   → p_θ = (0, 1 − √2, 0).
  // w = 0: unchanged.
  MuscleRig rig;
  rig.jaw.pivot = Eigen::Vector3d(0, 1, 0);
  rig.jaw.axis = Eigen::Vector3d::UnitX();
  rig.jaw.min_rad = 0.0;
  rig.jaw.max_rad = kPi / 2;
  const Eigen::Vector3d p0(0, 0, 1);
  const FaceModel face =
      MakeFace({p0, p0, p0, Eigen::Vector3d(1, 0, 1)}, {{0, 3, 1}, {1, 3, 2}}, {1.0, 0.5, 0.0, 0.0}, rig);
  const FaceDeformer deformer(&face);
  Eigen::VectorXd dofs = face.NeutralDofs();
  dofs[face.JawDof()] = kPi / 2;
  Eigen::Matrix3Xd positions;
  deformer.Deform(dofs, &positions);
  EXPECT_LE((positions.col(0) - Eigen::Vector3d(0, 0, -1)).norm(), kTol);
  EXPECT_LE((positions.col(1) - Eigen::Vector3d(0, 1 - std::sqrt(2.0), 0)).norm(), kTol);
  EXPECT_EQ(positions.col(2), p0);
  EXPECT_LE((deformer.JawRotated(0, kPi / 2) - Eigen::Vector3d(0, 0, -1)).norm(), kTol);
  DeformNaive(face, dofs, &positions);
  EXPECT_LE((positions.col(1) - Eigen::Vector3d(0, 1 - std::sqrt(2.0), 0)).norm(), kTol);
  // The paper's jaw column w · a × (p_θ − r): at vertex 0, x × (0, −1, −1) = (0, 1, −1).
  dofs[face.JawDof()] = kPi / 4;
  const Eigen::Vector3d pt = deformer.JawRotated(0, kPi / 4);
  EXPECT_LE(
      (deformer.VertexJacobian(dofs, 0).col(face.JawDof()) - Eigen::Vector3d::UnitX().cross(pt - rig.jaw.pivot)).norm(),
      kTol);
}

TEST(Jaw, EvaluatedBeforeMuscles) {
  // Jaw: pivot at the origin, axis +x, θ ∈ [0, 0.5]. A paper muscle along +z from (0, 0, 1),
  // zone 20°, Rs 0.5, Rf 2.
  // Vertex A at (0, 0, 2), weight 1, sits on the muscle's axis (D = 1: R = cos(π/6), A = 1) —
  // but the jaw at θ = 0.5 carries it to (0, −2 sin 0.5, 2 cos 0.5): seen from the origin
  // (0, 0, 1) the angle is atan(0.959/0.755) ≈ 52° > 20°, out of the zone, so A is left alone.
  // Vertex B starts off-axis at Rot_x(−0.5)(0, 0, 2) and the jaw carries it onto the axis at
  // (0, 0, 2), where the muscle moves it by k · (0, 0, −cos(π/6)).
  constexpr double kTheta = 0.5;
  constexpr double kK = 1.5;
  MuscleRig rig;
  rig.muscles.push_back(LinearMuscle("levator", {0, 0, 1}, {0, 0, 3}, 20.0, 0.5, 2.0));
  rig.jaw.pivot = Eigen::Vector3d::Zero();
  rig.jaw.axis = Eigen::Vector3d::UnitX();
  rig.jaw.min_rad = 0.0;
  rig.jaw.max_rad = kTheta;
  const Eigen::Vector3d a0(0, 0, 2);
  const Eigen::Vector3d b0(0, 2 * std::sin(kTheta), 2 * std::cos(kTheta));
  const Eigen::Vector3d c0(3, 0, 0);
  const FaceModel face = MakeFace({a0, b0, c0}, {{0, 2, 1}}, {1.0, 1.0, 0.0}, rig);
  const FaceDeformer deformer(&face);
  const Eigen::Vector3d a_theta(0, -2 * std::sin(kTheta), 2 * std::cos(kTheta));
  const Eigen::Vector3d on_axis(0, 0, 2);
  const double r = std::cos(kPi / 6);

  // Sanity of the construction: A is in the zone at neutral, B only after the jaw.
  ASSERT_TRUE(InZone(rig.muscles[0], a0));
  ASSERT_FALSE(InZone(rig.muscles[0], a_theta));
  ASSERT_FALSE(InZone(rig.muscles[0], b0));
  EXPECT_LE((deformer.JawRotated(1, kTheta) - on_axis).norm(), kTol);

  Eigen::VectorXd dofs(face.DofCount());
  dofs << kK, kTheta;
  for (bool naive : {false, true}) {
    SCOPED_TRACE(naive ? "DeformNaive" : "Deform");
    Eigen::Matrix3Xd p;
    if (naive) {
      DeformNaive(face, dofs, &p);
    } else {
      deformer.Deform(dofs, &p);
    }
    EXPECT_LE((p.col(0) - a_theta).norm(), kTol) << p.col(0).transpose();
    EXPECT_LE((p.col(1) - (on_axis + kK * Eigen::Vector3d(0, 0, -r))).norm(), kTol) << p.col(1).transpose();
    EXPECT_EQ(p.col(2), c0);
  }
  // With the jaw closed it is the other way round.
  dofs << kK, 0.0;
  Eigen::Matrix3Xd p;
  deformer.Deform(dofs, &p);
  EXPECT_LE((p.col(0) - (a0 + kK * Eigen::Vector3d(0, 0, -r))).norm(), kTol);
  EXPECT_EQ(p.col(1), b0);
  // Both are candidates of the muscle (it reaches them somewhere in the jaw range).
  EXPECT_EQ(deformer.MuscleCandidates(0), (std::vector<int>{0, 1}));
}

TEST(Degenerate, VertexAtOriginAndCentreAndZeroAreaTriangle) {
  // Vertex 0 sits exactly on a linear muscle's origin, vertex 1 on a waters muscle's origin,
  // vertex 2 on an ellipsoid's centre; vertices 3–5 form a zero-area triangle (collinear), and
  // 6–8 a triangle with two coincident corners.
  MuscleRig rig;
  rig.muscles.push_back(LinearMuscle("paper", {0, 0, 0}, {0, 0, 1}, 60.0, 0.5, 3.0));
  rig.muscles.push_back(LinearMuscle("waters", {1, 0, 0}, {1, 0, 1}, 60.0, 0.5, 3.0, MuscleProfile::kWaters));
  Muscle ell;
  ell.name = "ring";
  ell.type = MuscleType::kEllipsoid;
  ell.centre = Eigen::Vector3d(0, 1, 0);
  ell.semi_axes = Eigen::Vector3d(2, 2, 2);
  ell.max = 1.0;
  rig.muscles.push_back(ell);
  rig.jaw.pivot = Eigen::Vector3d(0, 3, -1);
  rig.jaw.min_rad = 0.0;
  rig.jaw.max_rad = 0.3;
  const std::vector<Eigen::Vector3d> points = {{0, 0, 0},       {1, 0, 0},       {0, 1, 0},
                                               {0.5, 0.5, 0.5}, {0.6, 0.6, 0.6}, {0.7, 0.7, 0.7},
                                               {0.2, 0.1, 0.3}, {0.2, 0.1, 0.3}, {0.3, 0.4, 0.2}};
  const FaceModel face =
      MakeFace(points, {{0, 1, 2}, {3, 4, 5}, {6, 7, 8}}, {0.0, 0.0, 0.0, 0.5, 0.5, 0.5, 0.0, 0.0, 0.0}, rig);
  const FaceDeformer deformer(&face);

  Eigen::Matrix3Xd neutral_normals;
  ComputeVertexNormals(face.neutral, face.triangles, &neutral_normals);
  ASSERT_TRUE(neutral_normals.allFinite());
  for (int v = 3; v < 9; ++v) EXPECT_EQ(neutral_normals.col(v), Eigen::Vector3d::Zero()) << v;
  EXPECT_NEAR(neutral_normals.col(0).norm(), 1.0, kTol);

  for (bool upper : {true, false}) {
    const Eigen::VectorXd dofs = BoundDofs(face, upper);
    Eigen::Matrix3Xd positions, naive, normals;
    deformer.Deform(dofs, &positions);
    DeformNaive(face, dofs, &naive);
    ASSERT_TRUE(positions.allFinite()) << positions;
    ASSERT_TRUE(naive.allFinite());
    EXPECT_LE(MaxColumnDiff(positions, naive), kTol);
    ComputeVertexNormals(positions, face.triangles, &normals);
    EXPECT_TRUE(normals.allFinite());
    for (int v = 0; v < face.VertexCount(); ++v) {
      EXPECT_TRUE(deformer.VertexJacobian(dofs, v).allFinite()) << v;
      EXPECT_TRUE(deformer.DeformVertex(dofs, v).allFinite()) << v;
    }
    // The vertex on the paper muscle's origin is not moved by it (D = 0), nor the one on the
    // ellipsoid's centre by the ellipsoid; each may still be moved by the other muscles.
    EXPECT_EQ(UnitDisplacement(rig.muscles[0], points[0]), Eigen::Vector3d::Zero());
    EXPECT_EQ(UnitDisplacement(rig.muscles[1], points[1]), Eigen::Vector3d::Zero());
    EXPECT_EQ(UnitDisplacement(rig.muscles[2], points[2]), Eigen::Vector3d::Zero());
  }
  // All DOFs at zero except the paper muscle: vertex 0 stays put.
  Eigen::VectorXd dofs = face.NeutralDofs();
  dofs[0] = 2.0;
  EXPECT_EQ(deformer.DeformVertex(dofs, 0), points[0]);
}

TEST(Degenerate, FaceWithoutMusclesOrEyes) {
  MuscleRig rig;
  const FaceModel face = MakeFace({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{0, 1, 2}}, {0.0, 0.0, 0.0}, rig);
  const FaceDeformer deformer(&face);
  EXPECT_EQ(face.DofCount(), 1);
  Eigen::VectorXd dofs = face.NeutralDofs();
  dofs[0] = 0.4;
  Eigen::Matrix3Xd positions;
  deformer.Deform(dofs, &positions);
  EXPECT_EQ(positions, face.neutral);
  EXPECT_TRUE(deformer.EyeFromNeutral(dofs, 0).isApprox(Eigen::Isometry3d::Identity()));
  EXPECT_EQ(deformer.VertexJacobian(dofs, 1), Eigen::Matrix3Xd::Zero(3, 1));
}

TEST(Degenerate, RebuildAfterEditingTheRig) {
  MuscleRig rig;
  rig.muscles.push_back(LinearMuscle("m", {0, 0, -1}, {0, 0, 0}, 40.0, 0.5, 1.5));
  FaceModel face = MakeFace({{0, 0, 0}, {5, 0, 0}, {0, 5, 0}}, {{0, 1, 2}}, {0.0, 0.0, 0.0}, rig);
  FaceDeformer deformer(&face);
  EXPECT_EQ(deformer.MuscleCandidates(0), std::vector<int>{0});
  face.rig.muscles[0].origin = Eigen::Vector3d(5, 0, -1);
  face.rig.muscles[0].insertion = Eigen::Vector3d(5, 0, 0);
  deformer.Rebuild();
  EXPECT_EQ(deformer.MuscleCandidates(0), std::vector<int>{1});
  Eigen::VectorXd dofs(2);
  dofs << 1.0, 0.0;
  Eigen::Matrix3Xd fast, naive;
  deformer.Deform(dofs, &fast);
  DeformNaive(face, dofs, &naive);
  EXPECT_LE(MaxColumnDiff(fast, naive), kTol);
  EXPECT_GT((fast.col(1) - face.neutral.col(1)).norm(), 0.1);
}

TEST(Degenerate, RebuildingEditedMusclesOnlyEqualsAFullRebuild) {
  LoadedFace loaded = LoadFace("default");
  FaceModel& face = loaded.face;
  FaceDeformer deformer(&face);
  face.rig.muscles[0].insertion += Eigen::Vector3d(-8.0, -6.0, -3.0);
  face.rig.muscles[5].rf *= 1.4;
  face.rig.muscles[7].centre += Eigen::Vector3d(0.0, 4.0, 0.0);
  deformer.RebuildMuscles({0, 5, 7});
  const FaceDeformer fresh(&face);
  for (int m = 0; m < static_cast<int>(face.rig.muscles.size()); ++m) {
    EXPECT_EQ(deformer.MuscleCandidates(m), fresh.MuscleCandidates(m)) << face.rig.muscles[m].name;
  }
  Eigen::VectorXd dofs = face.NeutralDofs();
  for (int m = 0; m < static_cast<int>(face.rig.muscles.size()); ++m) dofs[m] = 0.5 * face.rig.muscles[m].max;
  dofs[face.JawDof()] = 0.5 * face.rig.jaw.max_rad;
  Eigen::Matrix3Xd a, b;
  deformer.Deform(dofs, &a);
  fresh.Deform(dofs, &b);
  EXPECT_EQ(MaxColumnDiff(a, b), 0.0);
  EXPECT_EQ(deformer.VertexDofs(1234), fresh.VertexDofs(1234));
  // A changed muscle count is not a parameter edit: it falls back to a full rebuild.
  face.rig.muscles.push_back(face.rig.muscles[0]);
  face.rig.muscles.back().name = "extra";
  deformer.RebuildMuscles({0});
  EXPECT_EQ(deformer.MuscleCandidates(static_cast<int>(face.rig.muscles.size()) - 1), deformer.MuscleCandidates(0));
}

// ---------------------------------------------------------------------------------------------
// GeoFace.

class GeoFaceDeformerTest : public testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(HaveGeoFaceData());
    const CachedFace& c = GetFace("geoface");
    ASSERT_TRUE(c.loaded) << c.error;
    face_ = &c.loaded->face;
  }
  const FaceModel& face() const { return *face_; }

 private:
  const FaceModel* face_ = nullptr;
};

TEST_F(GeoFaceDeformerTest, MirroredMusclesGiveMirroredDeformation) {
  const GeoFaceData data = LoadGeoFace(GeoFaceTestDir());
  const FaceModel& f = face();
  ASSERT_EQ(f.neutral, data.vertices);
  const auto& mirror_of = data.mirror_of;
  for (int v = 0; v < f.VertexCount(); ++v) {
    ASSERT_NEAR(f.jaw_weights[mirror_of[v]], f.jaw_weights[v], kTol) << "vertex " << v;
  }
  // Each muscle's twin is its mirror image (an ellipsoid's axes only up to the sign of a row,
  // which leaves ρ unchanged); a muscle without a twin is its own mirror image.
  std::vector<int> twin(f.rig.muscles.size());
  for (size_t m = 0; m < f.rig.muscles.size(); ++m) {
    const Muscle& muscle = f.rig.muscles[m];
    twin[m] = muscle.mirror.empty() ? static_cast<int>(m) : f.rig.MuscleIndex(muscle.mirror);
    ASSERT_GE(twin[m], 0) << muscle.name;
    const Muscle& other = f.rig.muscles[twin[m]];
    EXPECT_EQ(other.mirror.empty() ? other.name : other.mirror, muscle.name);
    const Muscle image = MirroredMuscle(muscle);
    EXPECT_LE((image.AnchorPoint() - other.AnchorPoint()).norm(), kTol) << muscle.name;
    if (muscle.type == MuscleType::kLinear) {
      EXPECT_LE((image.insertion - other.insertion).norm(), kTol) << muscle.name;
      EXPECT_EQ(image.zone_rad, other.zone_rad);
      EXPECT_EQ(image.rs, other.rs);
      EXPECT_EQ(image.rf, other.rf);
    } else {
      EXPECT_EQ(image.semi_axes, other.semi_axes);
      for (int r = 0; r < 3; ++r) {
        EXPECT_NEAR(std::abs(image.axes.row(r).dot(other.axes.row(r))), 1.0, kTol);
      }
    }
    EXPECT_EQ(image.max, other.max);
  }

  const FaceDeformer deformer(&f);
  std::mt19937 rng(8);
  int moved = 0;
  for (int sample = 0; sample < 5; ++sample) {
    const Eigen::VectorXd dofs = RandomDofs(f, rng);
    Eigen::VectorXd mirrored = dofs;
    for (size_t m = 0; m < twin.size(); ++m) mirrored[twin[m]] = dofs[m];
    if (f.HasLids()) {  // the eyes mirror each other too: each blinks as the other did
      mirrored[f.LidDof(0)] = dofs[f.LidDof(1)];
      mirrored[f.LidDof(1)] = dofs[f.LidDof(0)];
    }
    Eigen::Matrix3Xd p, q;
    deformer.Deform(dofs, &p);
    deformer.Deform(mirrored, &q);
    for (int v = 0; v < f.VertexCount(); ++v) {
      ASSERT_LE((q.col(mirror_of[v]) - Mirror(p.col(v))).norm(), kMirrorTol) << "vertex " << v;
      if (mirror_of[v] != v && (p.col(v) - f.neutral.col(v)).norm() > 1e-3) ++moved;
    }
  }
  EXPECT_GT(moved, 0);
}

// muscle.dat read independently of the project's loader, in float as the GeoFace C program
// read it: name, head (insertion) x y z, tail (origin) x y z, Rs Rf zone_degrees clamp.
struct FloatWatersMuscle {
  std::string name;
  float head[3], tail[3];
  float rs, rf, zone_deg, clamp;
};

std::vector<FloatWatersMuscle> ReadMuscleDatAsFloat(const fs::path& path) {
  std::ifstream in(path);
  int count = 0;
  in >> count;
  std::vector<FloatWatersMuscle> out(count);
  for (FloatWatersMuscle& m : out) {
    in >> m.name >> m.head[0] >> m.head[1] >> m.head[2] >> m.tail[0] >> m.tail[1] >> m.tail[2] >> m.rs >> m.rf >>
        m.zone_deg >> m.clamp;
  }
  EXPECT_TRUE(static_cast<bool>(in)) << path;
  return out;
}

// method.md §1 waters, in plain float arithmetic: q = p − tail, D = |q|,
// cos α = (m · q)/(|m| D) with m = head − tail; inside iff D > 0, cos α ≥ cos ω, D ≤ Rf;
// A_w = 1 − cos α / cos ω, R_w = 1 below Rs else cos(π/2 (D − Rs)/(Rf − Rs)); p += k A_w R_w q.
void FloatWaters(const FloatWatersMuscle& m, float k, float p[3]) {
  const float pi = 3.14159265f;
  float mv[3], q[3];
  for (int i = 0; i < 3; ++i) {
    mv[i] = m.head[i] - m.tail[i];
    q[i] = p[i] - m.tail[i];
  }
  const float mlen = std::sqrt(mv[0] * mv[0] + mv[1] * mv[1] + mv[2] * mv[2]);
  const float d = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
  if (!(d > 0.0f) || d > m.rf) return;
  const float cos_alpha = (mv[0] * q[0] + mv[1] * q[1] + mv[2] * q[2]) / (mlen * d);
  const float cos_zone = std::cos(m.zone_deg * pi / 180.0f);
  if (cos_alpha < cos_zone) return;
  const float a = 1.0f - cos_alpha / cos_zone;
  const float r = d < m.rs ? 1.0f : std::cos(pi / 2.0f * (d - m.rs) / (m.rf - m.rs));
  for (int i = 0; i < 3; ++i) p[i] += k * a * r * q[i];
}

TEST_F(GeoFaceDeformerTest, SingleWatersMuscleMatchesFloatReimplementation) {
  const FaceModel& f = face();
  const std::vector<FloatWatersMuscle> muscles = ReadMuscleDatAsFloat(GeoFaceTestDir() / "muscle.dat");
  ASSERT_EQ(muscles.size(), 18u);
  const FaceDeformer deformer(&f);
  for (const FloatWatersMuscle& fm : muscles) {
    SCOPED_TRACE(fm.name);
    const int index = f.DofIndex(fm.name);
    ASSERT_GE(index, 0);
    const float k = fm.clamp;  // the strongest contraction muscle.dat allows
    Eigen::VectorXd dofs = f.NeutralDofs();
    dofs[index] = k;
    Eigen::Matrix3Xd positions;
    deformer.Deform(dofs, &positions);
    int moved = 0;
    for (int v = 0; v < f.VertexCount(); ++v) {
      float p[3] = {static_cast<float>(f.neutral(0, v)), static_cast<float>(f.neutral(1, v)),
                    static_cast<float>(f.neutral(2, v))};
      FloatWaters(fm, k, p);
      const Eigen::Vector3f expected(p[0], p[1], p[2]);
      const Eigen::Vector3f actual = positions.col(v).cast<float>();
      ASSERT_LE((actual - expected).norm(), kFloatRelTol * std::max(1.0f, expected.norm()))
          << "vertex " << v << ": " << actual.transpose() << " vs " << expected.transpose();
      if ((positions.col(v) - f.neutral.col(v)).norm() > 1e-3) ++moved;
    }
    EXPECT_GT(moved, 0) << "the muscle moves nothing; the comparison would be empty";
  }
}

}  // namespace
}  // namespace facecap
