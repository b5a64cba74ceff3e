// One test per cause of the crashes the fuzzers found (fuzz/crashes/<target>/, docs/robustness.md):
// each reads a crash file and checks that the parser now refuses it with a message naming the
// file and what is wrong. fuzz_replay_test replays every crash file as well.
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <string>

#include "capture/session_metadata.h"
#include "test_faces.h"
#include "tracking/colour_predicate.h"
#include "tracking/marker_template.h"
#include "tracking/stereo_rig.h"
#include "util/error.h"
#include "util/file_util.h"

namespace facecap {
namespace {

const std::filesystem::path kCrashes = std::filesystem::path(FACECAP_FUZZ_DIR) / "crashes";

std::string MessageOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no InputError)";
}

// The crash file copied to `name` in a fresh folder (the loaders choose the format by name).
std::filesystem::path AsFile(const std::string& target, const std::string& crash, const std::string& name) {
  const auto source = kCrashes / target / crash;
  EXPECT_TRUE(std::filesystem::exists(source)) << source;
  const auto path = TestTempDir() / name;
  std::filesystem::copy_file(source, path, std::filesystem::copy_options::overwrite_existing);
  return path;
}

TEST(FuzzRegression, CalibrationWithBytesOutsideAsciiIsRefusedBeforeOpenCvReadsIt) {
  // A key with 0xFF bytes made OpenCV 4.6's YAML parser throw std::length_error (a 51 GB string).
  for (const char* crash :
       {"crash-18cd1760333979e94167ff6343d139a5d8e5a19e", "timeout-f4dcff28088a84a0709433f2cc5f182d3819d113"}) {
    const auto path = AsFile("calibration_yaml", crash, "calib.yml");
    const std::string message = MessageOf([&] { StereoRig::Load(path); });
    EXPECT_NE(message.find(path.string() + ": not an OpenCV YAML/XML calibration (byte 0xFF at offset 21"),
              std::string::npos)
        << crash << ": " << message;
  }
}

TEST(FuzzRegression, CalibrationMatrixOfCorruptSizeIsRefusedBeforeOpenCvAllocatesIt) {
  // "rows: opencv-matrix" / "cols: AAAA…3": OpenCV asked for 51 GB before reading the data.
  for (const char* crash :
       {"crash-831d0245ee7837fbfb4c9444df57c874cdfb4cb0", "crash-56e1e40cacf349829c11a36853b882764a1a699e"}) {
    const auto path = AsFile("calibration_yaml", crash, "calib.yml");
    const std::string message = MessageOf([&] { StereoRig::Load(path); });
    EXPECT_NE(message.find(path.string() + ": K1 must be 3x3 (its rows and cols are not small integers)"),
              std::string::npos)
        << crash << ": " << message;
  }
}

// nlohmann-json throws out_of_range (not parse_error) for a number too large for a double; it
// escaped ParseJson as a non-InputError exception for every JSON file.
TEST(FuzzRegression, JsonNumberOverflowIsAnInputError) {
  const auto path = kCrashes / "marker_template" / "crash-4d993e62e1b820ad13d1d635572f8356bfc7a41a";
  const std::string message = MessageOf([&] { MarkerTemplate::FromJson(ReadTextFile(path), "t.json"); });
  EXPECT_NE(message.find("t.json: invalid JSON: number overflow parsing '-11111211311E555'"), std::string::npos)
      << message;
  // The same cause, found again by fuzz_session in session.json.
  const auto session = AsFile("session", "crash-7885c6cda5c435483bdc3182c8e19843f8aedd1d", "session.json");
  const std::string session_message = MessageOf([&] { ReadSessionMetadata(session.parent_path()); });
  EXPECT_NE(session_message.find(session.string() + ": invalid JSON: number overflow parsing"), std::string::npos)
      << session_message;
}

// Found by hand with the marker_template target's check (its 10-minute run did not reach them):
// a predicate with an empty luminance window was refused without naming the file, and a
// template colour of 1e300 was converted to int (undefined behaviour, UBSan).
TEST(FuzzRegression, PredicateLuminanceWindowErrorNamesTheFile) {
  const auto path = kCrashes / "marker_template" / "byhand-predicate-luma-window.json";
  const std::string message = MessageOf([&] { ColourPredicate::FromJson(ReadTextFile(path), "p.json"); });
  EXPECT_NE(message.find("p.json.y_min/y_max: predicate: luminance window must satisfy 0 <= Ymin <= Ymax"),
            std::string::npos)
      << message;
}

TEST(FuzzRegression, TemplateColourOutOfRangeIsRefused) {
  const auto path = kCrashes / "marker_template" / "byhand-template-colour-overflow.json";
  const std::string message = MessageOf([&] { MarkerTemplate::FromJson(ReadTextFile(path), "t.json"); });
  EXPECT_NE(message.find("t.json.markers[0].colour_yuv: expected Y, U, V in 0..255"), std::string::npos) << message;
}

}  // namespace
}  // namespace facecap
