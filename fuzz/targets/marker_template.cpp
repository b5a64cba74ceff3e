// Marker templates (facecap.template) and colour predicates (facecap.predicate): both JSON
// documents of the tracking module, parsed from the same input, each with a round trip.
#include "tracking/marker_template.h"
#include "fuzz_target.h"
#include "tracking/colour_predicate.h"

FACECAP_FUZZ_TARGET(marker_template) {
  using namespace facecap;
  using namespace facecap::fuzz;
  const std::string text(data);
  MarkerTemplate markers;
  if (ParsesOrRejects("fuzz.template.json", [&] { markers = MarkerTemplate::FromJson(text, "fuzz.template.json"); })) {
    const std::string again = markers.ToJson();
    MarkerTemplate round;
    if (!ParsesOrRejects("round trip", [&] { round = MarkerTemplate::FromJson(again, "round trip"); })) {
      Fail("a template that parsed does not parse after ToJson");
    }
    if (round.size() != markers.size()) Fail("ToJson -> FromJson changed the marker count");
  }
  ColourPredicate predicate;
  if (ParsesOrRejects("fuzz.predicate.json",
                      [&] { predicate = ColourPredicate::FromJson(text, "fuzz.predicate.json"); })) {
    const std::string again = predicate.ToJson();
    ColourPredicate round;
    if (!ParsesOrRejects("round trip", [&] { round = ColourPredicate::FromJson(again, "round trip"); })) {
      Fail("a predicate that parsed does not parse after ToJson");
    }
    if (round.AcceptedCells() != predicate.AcceptedCells() || round.y_min() != predicate.y_min()) {
      Fail("ToJson -> FromJson changed the predicate");
    }
  }
}
