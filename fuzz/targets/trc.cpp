// TRC marker trajectories: parse; what parses must validate, encode and parse back to the same
// names and frame count.
#include "interchange/trc.h"
#include "fuzz_target.h"

FACECAP_FUZZ_TARGET(trc) {
  using namespace facecap;
  using namespace facecap::fuzz;
  const std::string source = "fuzz.trc";
  MarkerTrajectories t;
  if (!ParsesOrRejects(source, [&] { t = ParseTrc(std::string(data), source); })) return;
  if (!ParsesOrRejects(source, [&] { t.Validate(source); })) Fail("a parsed file does not validate");
  if (t.markers() == 0 || t.frames() == 0) return;
  std::string bytes;
  try {
    bytes = EncodeTrc(t);
  } catch (const InputError&) {
    return;  // a writer limit (e.g. C3D's 255 labels), not a parser fault
  }
  MarkerTrajectories round;
  if (!ParsesOrRejects("round trip", [&] { round = ParseTrc(bytes, "round trip"); })) {
    Fail("trajectories that parsed do not parse after EncodeTrc");
  }
  if (round.names != t.names || round.frames() != t.frames()) {
    Fail("EncodeTrc -> ParseTrc changed the names or the frame count");
  }
}
