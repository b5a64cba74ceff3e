// Muscle-parameter scripts (*.fcs): parse, sample at the ends and the middle, format, parse again.
#include <sstream>

#include "fuzz_target.h"
#include "muscle/script.h"

FACECAP_FUZZ_TARGET(script) {
  using namespace facecap;
  using namespace facecap::fuzz;
  const std::string source = "fuzz.fcs";
  Script script;
  std::istringstream in{std::string(data)};
  if (!ParsesOrRejects(source, [&] { script = ReadScript(in, source); })) return;
  if (!script.times.empty()) {
    const double first = script.times.front(), last = script.times.back();
    for (double t : {first - 1.0, first, 0.5 * (first + last), last, last + 1.0}) {
      const Eigen::VectorXd v = script.Sample(t);
      if (v.size() != static_cast<Eigen::Index>(script.dof_names.size())) {
        Fail("Sample returned the wrong number of DOFs");
      }
    }
  }
  const std::string text = FormatScript(script);
  std::istringstream again(text);
  Script round;
  if (!ParsesOrRejects("round trip", [&] { round = ReadScript(again, "round trip"); })) {
    Fail("a script that parsed does not parse after FormatScript:\n" + text);
  }
  if (round.times != script.times || round.dof_names != script.dof_names) {
    Fail("FormatScript -> ReadScript changed the keys or the DOF names");
  }
}
