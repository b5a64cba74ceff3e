// Stereo calibrations (OpenCV YAML/XML through cv::FileStorage): load, save, load again.
#include "fuzz_target.h"
#include "tracking/stereo_rig.h"

FACECAP_FUZZ_TARGET(calibration_yaml) {
  using namespace facecap;
  using namespace facecap::fuzz;
  const auto path = WriteScratch("calibration.yml", data);
  StereoRig rig;
  if (!ParsesOrRejects(path.string(), [&] { rig = StereoRig::Load(path); })) return;
  const auto again = ScratchDir() / "round_trip.yml";
  rig.Save(again);
  StereoRig round;
  if (!ParsesOrRejects(again.string(), [&] { round = StereoRig::Load(again); })) {
    Fail("a calibration that loaded does not load after Save");
  }
  if (round.left.width != rig.left.width || round.right.height != rig.right.height) {
    Fail("Save -> Load changed the image size");
  }
}
