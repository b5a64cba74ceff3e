// Stereo calibration on rendered chessboard views of a known rig.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "test_faces.h"
#include "tracking/calibration.h"
#include "util/error.h"

namespace facecap {
namespace {

constexpr double kBaselineTolMm = 1.0;
constexpr double kFocalTolPx = 3.0;

// Renders a 9×6-inner-corner chessboard (25 mm squares, a white margin of one square) seen by
// `camera` at board pose cam_from_board, 3×3 supersampled.
cv::Mat RenderBoard(const CameraIntrinsics& camera, const Eigen::Isometry3d& cam_from_board) {
  constexpr int kCols = 9, kRows = 6;
  constexpr double kSquare = 25.0;
  cv::Mat img(camera.height, camera.width, CV_8UC1, cv::Scalar(90));
  const Eigen::Matrix3d kinv = camera.k.inverse();
  const Eigen::Matrix3d r = cam_from_board.linear();
  const Eigen::Vector3d t = cam_from_board.translation();
  const Eigen::Vector3d n = r.col(2);
  for (int y = 0; y < img.rows; ++y) {
    for (int x = 0; x < img.cols; ++x) {
      int sum = 0;
      for (int sy = 0; sy < 3; ++sy) {
        for (int sx = 0; sx < 3; ++sx) {
          // Pixel in OpenCV convention → ray → intersection with the board plane.
          const Eigen::Vector3d ray =
              kinv * Eigen::Vector3d(x - 0.5 + (sx + 0.5) / 3.0, y - 0.5 + (sy + 0.5) / 3.0, 1.0);
          const double s = n.dot(t) / n.dot(ray);
          const Eigen::Vector3d b = r.transpose() * (s * ray - t);
          const int cx = static_cast<int>(std::floor(b.x() / kSquare)) + 1;
          const int cy = static_cast<int>(std::floor(b.y() / kSquare)) + 1;
          int value = 90;
          if (cx >= -1 && cx <= kCols + 1 && cy >= -1 && cy <= kRows + 1) {
            const bool inside = cx >= 0 && cx <= kCols && cy >= 0 && cy <= kRows;
            value = inside ? (((cx + cy) % 2 == 0) ? 20 : 235) : 235;
          }
          sum += value;
        }
      }
      img.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(sum / 9);
    }
  }
  return img;
}

std::vector<CalibrationImagePair> RenderViews(const StereoRig& rig, int count, const std::filesystem::path& dir) {
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<CalibrationImagePair> pairs;
  for (int i = 0; i < count; ++i) {
    Eigen::Isometry3d left_from_board = Eigen::Isometry3d::Identity();
    left_from_board.linear() = (Eigen::AngleAxisd(0.45 * u(rng), Eigen::Vector3d::UnitX()) *
                                Eigen::AngleAxisd(0.45 * u(rng), Eigen::Vector3d::UnitY()) *
                                Eigen::AngleAxisd(0.2 * u(rng), Eigen::Vector3d::UnitZ()))
                                   .toRotationMatrix();
    // Board centre on the axis between the cameras, 600–800 mm away.
    const Eigen::Vector3d centre(40.0 * u(rng), 75.0 + 40.0 * u(rng), 700.0 + 100.0 * u(rng));
    left_from_board.translation() = centre - left_from_board.linear() * Eigen::Vector3d(100.0, 62.5, 0.0);
    Eigen::Isometry3d right_from_left = Eigen::Isometry3d::Identity();
    right_from_left.linear() = rig.r;
    right_from_left.translation() = rig.t;
    const std::string name = "view" + std::to_string(i) + ".png";
    const auto l = dir / ("left_" + name), r = dir / ("right_" + name);
    cv::imwrite(l.string(), RenderBoard(rig.left, left_from_board));
    cv::imwrite(r.string(), RenderBoard(rig.right, right_from_left * left_from_board));
    pairs.push_back({l.filename().string(), r.filename().string(), l, r});
  }
  return pairs;
}

TEST(Calibration, RecoversTheRigFromRenderedChessboards) {
  const auto dir = TestTempDir();
  const StereoRig truth = StereoRig::PaperDefault();
  std::vector<CalibrationImagePair> pairs = RenderViews(truth, 12, dir);
  // A pair where the board is not visible is reported and not used.
  cv::imwrite((dir / "left_blank.png").string(), cv::Mat(480, 640, CV_8UC1, cv::Scalar(128)));
  cv::imwrite((dir / "right_blank.png").string(), cv::Mat(480, 640, CV_8UC1, cv::Scalar(128)));
  pairs.push_back({"left_blank.png", "right_blank.png", dir / "left_blank.png", dir / "right_blank.png"});
  CalibrationOptions o;
  CalibrationSummary s;
  const StereoRig rig = CalibrateStereo(pairs, o, &s);
  EXPECT_GE(s.pairs_used, 10);
  EXPECT_LT(s.rms_px, 0.5);
  EXPECT_LT(s.epipolar_error_px, 0.5);
  EXPECT_NEAR(s.baseline_mm, 150.0, kBaselineTolMm);
  EXPECT_NEAR(rig.left.k(0, 0), 770.0, kFocalTolPx);
  EXPECT_NEAR(rig.right.k(1, 1), 770.0, kFocalTolPx);
  bool blank_reported = false;
  for (const CalibrationView& v : s.views) {
    if (v.left_name == "left_blank.png") blank_reported = !v.used && !v.note.empty();
  }
  EXPECT_TRUE(blank_reported) << s.BriefReport();
  // The globs used by the CLI find the same pairs.
  const auto matched = MatchCalibrationImages((dir / "left_*.png").string(), (dir / "right_*.png").string());
  EXPECT_EQ(matched.size(), pairs.size());
}

TEST(Calibration, OddImagesAreNamedAndTheRestIsUsed) {
  // An image of another size at the head of the list, a blurred pair and an unreadable file:
  // the calibration uses the other pairs and says what was wrong with each odd one.
  const auto dir = TestTempDir();
  const StereoRig truth = StereoRig::PaperDefault();
  std::vector<CalibrationImagePair> good = RenderViews(truth, 10, dir);
  std::vector<CalibrationImagePair> pairs;
  cv::Mat big;
  cv::resize(cv::imread(good[0].left_path.string(), cv::IMREAD_GRAYSCALE), big, cv::Size(1280, 960));
  cv::imwrite((dir / "a_big.png").string(), big);
  pairs.push_back({"a_big.png", good[0].right_name, dir / "a_big.png", good[0].right_path});
  pairs.insert(pairs.end(), good.begin(), good.end());
  cv::Mat blurred;
  cv::GaussianBlur(cv::imread(good[1].right_path.string(), cv::IMREAD_GRAYSCALE), blurred, cv::Size(0, 0), 12.0);
  cv::imwrite((dir / "z_blurred.png").string(), blurred);
  pairs.push_back({good[1].left_name, "z_blurred.png", good[1].left_path, dir / "z_blurred.png"});
  std::ofstream(dir / "z_broken.png") << "not a PNG";
  pairs.push_back({"z_broken.png", good[2].right_name, dir / "z_broken.png", good[2].right_path});

  CalibrationSummary s;
  const StereoRig rig = CalibrateStereo(pairs, CalibrationOptions{}, &s);
  EXPECT_GE(s.pairs_used, 9);
  EXPECT_NEAR(s.baseline_mm, 150.0, kBaselineTolMm);
  EXPECT_EQ(rig.left.width, 640);
  auto note = [&](const std::string& name) {
    for (const CalibrationView& v : s.views) {
      if (v.left_name == name || v.right_name == name) return v.used ? std::string("used") : v.note;
    }
    return std::string("missing");
  };
  EXPECT_NE(note("a_big.png").find("1280x960 / 640x480 differs from the set's 640x480 / 640x480"), std::string::npos)
      << note("a_big.png");
  EXPECT_NE(note("z_blurred.png").find("right image (blurred"), std::string::npos) << note("z_blurred.png");
  EXPECT_NE(note("z_broken.png").find("cannot read the left image"), std::string::npos) << note("z_broken.png");
}

TEST(Calibration, TooFewViewsNamesWhatWasWrong) {
  const auto dir = TestTempDir();
  const std::vector<CalibrationImagePair> pairs = RenderViews(StereoRig::PaperDefault(), 3, dir);
  try {
    CalibrateStereo(pairs, CalibrationOptions{}, nullptr);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("too few"), std::string::npos) << e.what();
  }
  EXPECT_THROW(MatchCalibrationImages((dir / "left_*.png").string(), (dir / "none_*.png").string()), InputError);
  CalibrationOptions bad;
  bad.square_mm = 0.0;
  EXPECT_THROW(bad.Validate(), InputError);
}

}  // namespace
}  // namespace facecap
