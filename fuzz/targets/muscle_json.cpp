// The muscle-side JSON documents: muscles.json (facecap.muscles), presets.json (facecap.presets)
// and the face asset face.json (facecap.face) with a tiny mesh beside it.
#include "fuzz_target.h"
#include "muscle/face_io.h"
#include "muscle/presets.h"

namespace {

// A two-triangle mesh the fuzzed face.json can name as "mesh.obj" (the real heads are ~1 MB,
// too slow to load on every input).
constexpr const char* kTinyMesh = "v 0 0 0\nv 10 0 0\nv 0 10 0\nv 10 10 0\nv 5 5 5\nf 1 2 3\nf 2 4 3\nf 1 5 2\n";

const facecap::FaceModel& DefaultFace() {
  static const facecap::LoadedFace face = facecap::LoadFace("default");
  return face.face;
}

}  // namespace

FACECAP_FUZZ_TARGET(muscle_json) {
  using namespace facecap;
  using namespace facecap::fuzz;
  const std::string text(data);
  const std::string source = "fuzz/muscles.json";
  const int vertex_count = DefaultFace().VertexCount();
  MuscleRig rig;
  if (ParsesOrRejects(source, [&] { rig = ParseMuscleRig(text, source, vertex_count); })) {
    const std::string again = FormatMuscleRig(rig);
    if (!ParsesOrRejects("round trip", [&] { ParseMuscleRig(again, "round trip", vertex_count); })) {
      Fail("muscles that parsed do not parse after FormatMuscleRig");
    }
  }

  const auto presets_path = WriteScratch("presets.json", data);
  ParsesOrRejects(presets_path.string(), [&] { LoadPresets(presets_path, DefaultFace()); });

  WriteScratch("mesh.obj", kTinyMesh);
  const auto face_path = WriteScratch("face.json", data);
  ParsesOrRejects(face_path.string(), [&] { LoadFace(face_path.string()); });
}
