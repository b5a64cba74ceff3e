// A calibrated stereo rig: two pinhole cameras with OpenCV's distortion model and the rigid
// motion between them (method.md §0: millimetres, OpenCV camera frames, world = the first
// ("left") camera's frame). Saved and loaded as OpenCV YAML with K, D, R, T, E, F and the image
// size, as cv::stereoCalibrate names them (X_right = R · X_left + T).
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>

namespace facecap {

struct CameraIntrinsics {
  Eigen::Matrix3d k = Eigen::Matrix3d::Identity();
  Eigen::Matrix<double, 5, 1> distortion = Eigen::Matrix<double, 5, 1>::Zero();  // k1 k2 p1 p2 k3
  int width = 640;
  int height = 480;

  // Pixel of a point in this camera's frame (with distortion); pixel centres at integer + 0.5
  // as everywhere in facecap (OpenCV's pixel (0, 0) centre is facecap's (0.5, 0.5)).
  Eigen::Vector2d Project(const Eigen::Vector3d& point_in_cam) const;
  // Undistorted normalised image coordinates (x/z, y/z) of a pixel (iterative inverse).
  Eigen::Vector2d Normalise(const Eigen::Vector2d& pixel) const;
  // The same through the pinhole alone, the lens left out (what a renderer draws before its
  // image is distorted), and the ray (z = 1) through a pixel of that pinhole image.
  Eigen::Vector2d ProjectPinhole(const Eigen::Vector3d& point_in_cam) const;
  Eigen::Vector3d PinholeRay(const Eigen::Vector2d& pixel) const;
  // Where the lens shows what the pinhole puts at `pinhole_pixel`.
  Eigen::Vector2d Distort(const Eigen::Vector2d& pinhole_pixel) const { return Project(PinholeRay(pinhole_pixel)); }
  bool Distorted() const { return !distortion.isZero(); }
  // Whether a pixel lies on the image: [0, width) × [0, height).
  bool InImage(const Eigen::Vector2d& pixel) const {
    return pixel.x() >= 0.0 && pixel.y() >= 0.0 && pixel.x() < width && pixel.y() < height;
  }
};

struct StereoRig {
  CameraIntrinsics left, right;
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();  // right_from_left rotation
  Eigen::Vector3d t = Eigen::Vector3d::Zero();      // right_from_left translation (mm)

  // The paper's rig: two 640×480 cameras, f = 770 px (a 4.3 mm lens), one 150 mm above the
  // other ("left" is the upper camera), no distortion.
  static StereoRig PaperDefault();

  Eigen::Vector3d RightFromWorld(const Eigen::Vector3d& point_in_world) const { return r * point_in_world + t; }
  Eigen::Vector2d ProjectLeft(const Eigen::Vector3d& point_in_world) const { return left.Project(point_in_world); }
  Eigen::Vector2d ProjectRight(const Eigen::Vector3d& point_in_world) const {
    return right.Project(RightFromWorld(point_in_world));
  }
  double baseline_mm() const;
  Eigen::Matrix3d Essential() const;
  Eigen::Matrix3d Fundamental() const;  // for pixels in OpenCV's convention (centre at 0)
  // Distance (px) of a right-view pixel from the epipolar line of a left-view pixel
  // (undistorted, normalised geometry scaled by the right camera's focal length).
  double EpipolarDistance(const Eigen::Vector2d& left_px, const Eigen::Vector2d& right_px) const;

  void Validate() const;  // throws InputError (non-positive focal length, non-rotation R, …)
  void Save(const std::filesystem::path& path) const;  // OpenCV YAML
  static StereoRig Load(const std::filesystem::path& path);
};

}  // namespace facecap
