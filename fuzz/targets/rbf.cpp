// RBF coefficient files (facecap.rbf): parse, evaluate at the centres and the origin, round trip.
#include "rbf/rbf.h"
#include "fuzz_target.h"

FACECAP_FUZZ_TARGET(rbf) {
  using namespace facecap;
  using namespace facecap::fuzz;
  const std::string source = "fuzz.rbf.json";
  RbfFile file;
  if (!ParsesOrRejects(source, [&] { file = ParseRbf(std::string(data), source); })) return;
  const RbfMap& map = file.map;
  if (!map.empty()) {
    for (int i = 0; i < std::min(map.centre_count(), 8); ++i) {
      const Eigen::VectorXd v = map.Evaluate(Eigen::Vector3d(map.centres().col(i)));
      if (v.size() != map.dimensions()) Fail("Evaluate returned the wrong dimension");
      (void)map.Jacobian(Eigen::Vector3d(map.centres().col(i)));
    }
    (void)map.Evaluate(Eigen::Vector3d(0.0, 0.0, 0.0));
  }
  const std::string text = FormatRbf(file);
  RbfFile round;
  if (!ParsesOrRejects("round trip", [&] { round = ParseRbf(text, "round trip"); })) {
    Fail("coefficients that parsed do not parse after FormatRbf");
  }
  if (round.marker_names != file.marker_names || round.map.centre_count() != map.centre_count()) {
    Fail("FormatRbf -> ParseRbf changed the centres or the marker names");
  }
}
