// C3D marker trajectories: parse; what parses must validate, encode and parse back to the same
// names and frame count.
#include "interchange/c3d.h"
#include "fuzz_target.h"

FACECAP_FUZZ_TARGET(c3d) {
  using namespace facecap;
  using namespace facecap::fuzz;
  const std::string source = "fuzz.c3d";
  MarkerTrajectories t;
  if (!ParsesOrRejects(source, [&] { t = ParseC3d(std::string(data), source); })) return;
  if (!ParsesOrRejects(source, [&] { t.Validate(source); })) Fail("a parsed file does not validate");
  if (t.markers() == 0 || t.frames() == 0) return;
  std::string bytes;
  try {
    bytes = EncodeC3d(t);
  } catch (const InputError&) {
    return;  // a writer limit (e.g. C3D's 255 labels), not a parser fault
  }
  MarkerTrajectories round;
  if (!ParsesOrRejects("round trip", [&] { round = ParseC3d(bytes, "round trip"); })) {
    Fail("trajectories that parsed do not parse after EncodeC3d");
  }
  if (round.names != t.names || round.frames() != t.frames()) {
    Fail("EncodeC3d -> ParseC3d changed the names or the frame count");
  }
}
