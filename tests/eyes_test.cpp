// The eyeball meshes (muscle/eyes.h): closed and wound outward.
#include <gtest/gtest.h>

#include <utility>

#include "muscle/deformer.h"
#include "muscle/eyes.h"
#include "test_faces.h"

namespace facecap {
namespace {

// The viewport culls the eyeballs' back faces on the strength of this.
TEST(Eyes, EyeballMeshesAreClosedAndWoundOutward) {
  const LoadedFace loaded = LoadTestFace("default");
  ASSERT_FALSE(loaded.face.rig.eyes.empty());
  for (const EyeSpec& spec : loaded.face.rig.eyes) {
    const EyeMesh mesh = MakeEyeMesh(spec);
    EXPECT_TRUE(IsClosedOutward(mesh.positions, mesh.triangles)) << spec.name;
    EyeMesh inside_out = mesh;
    for (Eigen::Vector3i& t : inside_out.triangles) std::swap(t[1], t[2]);
    EXPECT_FALSE(IsClosedOutward(inside_out.positions, inside_out.triangles)) << spec.name;
  }
}

}  // namespace
}  // namespace facecap
