// Expression estimation (ik/expression.h): apex frames under subject variation, the curves file.
#include "ik/expression.h"

#include <gtest/gtest.h>

#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "ik/ik_solver.h"
#include "muscle/deformer.h"
#include "test_faces.h"
#include "util/error.h"

namespace facecap {
namespace {

TEST(Expression, ApexFramesClassifyUnderSubjectVariation) {
  for (const std::string& name : {std::string("geoface"), std::string("default")}) {
    const LoadedFace loaded = LoadTestFace(name);
    const FaceModel& face = loaded.face;
    FaceDeformer deformer(&face);
    IkSolver solver(&deformer, BindMarkers(deformer, face.rig.markers));
    ExpressionEstimator estimator(&deformer, loaded.presets);
    std::mt19937 rng(4);
    std::uniform_real_distribution<double> strength(0.7, 1.3);
    std::normal_distribution<double> noise(0.0, 0.3 / face.mm_per_unit);
    for (int subject = 0; subject < 4; ++subject) {
      for (size_t p = 0; p < loaded.presets.names.size(); ++p) {
        Eigen::VectorXd truth = loaded.presets.dofs[p];
        for (int k = 0; k < face.JawDof(); ++k) truth[k] *= strength(rng);
        truth = face.ClampDofs(truth);
        Eigen::Matrix3Xd goals = solver.MarkerPositions(truth);
        for (Eigen::Index j = 0; j < goals.cols(); ++j) {
          goals.col(j) += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
        }
        IkOptions o;
        o.lambda_regularise = 1e-4;
        Eigen::VectorXd solved;
        solver.Solve(goals, {}, face.NeutralDofs(), o, &solved);
        const ExpressionEstimate e = estimator.Estimate(solved);
        EXPECT_EQ(loaded.presets.names[e.nearest], loaded.presets.names[p]) << name << " subject " << subject;
        EXPECT_GE(e.margin, 0.0);
      }
    }
  }
}

TEST(Expression, CurvesWriteOneRowPerFrame) {
  const LoadedFace loaded = LoadTestFace("geoface");
  FaceDeformer deformer(&loaded.face);
  ExpressionEstimator estimator(&deformer, loaded.presets);
  std::vector<ExpressionEstimate> est = {estimator.Estimate(loaded.presets.dofs[0]),
                                         estimator.Estimate(loaded.presets.dofs[1])};
  EXPECT_EQ(est[0].nearest, 0);
  EXPECT_DOUBLE_EQ(est[0].distances[0], 0.0);
  const auto path = TestTempDir() / "curves.csv";
  WriteExpressionCurves(path, estimator.names(), {7, 8}, {0.0, 0.033}, est);
  std::ifstream in(path);
  std::string line;
  std::vector<std::string> lines;
  while (std::getline(in, line)) lines.push_back(line);
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[0].rfind("frame,time_s,d_", 0), 0u) << lines[0];
  EXPECT_EQ(lines[1].rfind("7,0,", 0), 0u) << lines[1];
  EXPECT_EQ(lines[2].rfind("8,0.033,", 0), 0u) << lines[2];
  // An estimate without its distances (a frame nothing was solved in) is refused, not written
  // as an empty row.
  est[1] = ExpressionEstimate{};
  EXPECT_THROW(WriteExpressionCurves(path, estimator.names(), {7, 8}, {0.0, 0.033}, est), InputError);
  EXPECT_THROW(WriteExpressionCurves(path, estimator.names(), {7}, {0.0, 0.033}, est), InputError);
}

}  // namespace
}  // namespace facecap
