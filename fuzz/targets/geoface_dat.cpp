// The GeoFace data files (faceline.dat, index.dat, muscle.dat). The input is tried as each of
// the three files in turn, the other two being a small valid hand-made face (a square of nodes
// on the left half and one muscle), so every reader is reached with the rest well formed.
#include "fuzz_target.h"
#include "muscle/geoface.h"

namespace {

constexpr const char* kNodes = "6\n0 0 0\n-1 0 0\n-1 1 0\n0 1 0\n0 2 0\n-1 2 0.5\n";
constexpr const char* kPolygons = "3\n1 2 3 4\n4 3 6 5\n1000 1 2 3\n";
constexpr const char* kMuscles = "1\nL_Zygomatic_Major\n-0.5 0.5 0.2\n-1 1.5 0\n0.3 1.2 20 1.0\n";

void Load(std::string_view faceline, std::string_view index, std::string_view muscle) {
  using namespace facecap::fuzz;
  WriteScratch("faceline.dat", faceline);
  WriteScratch("index.dat", index);
  const auto muscle_path = WriteScratch("muscle.dat", muscle);
  ParsesOrRejects(ScratchDir().string(), [&] { facecap::LoadGeoFace(ScratchDir()); });
  ParsesOrRejects(muscle_path.string(), [&] { facecap::LoadGeoFaceMuscles(muscle_path); });
}

}  // namespace

FACECAP_FUZZ_TARGET(geoface_dat) {
  Load(data, kPolygons, kMuscles);
  Load(kNodes, data, kMuscles);
  Load(kNodes, kPolygons, data);
}
