// Synthetic sessions written and processed the way `facecap-cli synth` then `process` would, for
// the tests that score a take end to end.
#pragma once

#include <cstdint>
#include <filesystem>

#include "pipeline/offline.h"
#include "synth/performer.h"
#include "synth/synth_session.h"
#include "test_faces.h"

namespace facecap {

// Writes `frames` of `performer` as a session of the default face in this test's folder and
// processes it with the default options (into `*out_dir` when given: dofs.csv and the rest).
inline ProcessSummary WriteAndProcess(SyntheticPerformer& performer, std::int64_t frames,
                                      std::filesystem::path* out_dir = nullptr) {
  SynthSessionOptions so;
  so.frames = frames;
  so.face_spec = "default";
  const auto tmp = TestTempDir();
  WriteSynthSession(performer, so, tmp / "session");
  if (out_dir != nullptr) *out_dir = tmp / "out";
  return ProcessSession(tmp / "session", tmp / "out", ProcessOptions{});
}

}  // namespace facecap
