#include "tracking/stereo_rig.h"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>
#include <cstdio>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>

#include "util/error.h"
#include "util/file_util.h"

namespace facecap {

Eigen::Vector2d CameraIntrinsics::Project(const Eigen::Vector3d& p) const {
  const double x = p.x() / p.z(), y = p.y() / p.z();
  const double k1 = distortion[0], k2 = distortion[1], p1 = distortion[2], p2 = distortion[3], k3 = distortion[4];
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
  const double xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
  const double yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
  return {k(0, 0) * xd + k(0, 1) * yd + k(0, 2) + 0.5, k(1, 1) * yd + k(1, 2) + 0.5};
}

Eigen::Vector2d CameraIntrinsics::ProjectPinhole(const Eigen::Vector3d& p) const {
  const double x = p.x() / p.z(), y = p.y() / p.z();
  return {k(0, 0) * x + k(0, 1) * y + k(0, 2) + 0.5, k(1, 1) * y + k(1, 2) + 0.5};
}

Eigen::Vector3d CameraIntrinsics::PinholeRay(const Eigen::Vector2d& pixel) const {
  const double y = (pixel.y() - 0.5 - k(1, 2)) / k(1, 1);
  return {(pixel.x() - 0.5 - k(0, 2) - k(0, 1) * y) / k(0, 0), y, 1.0};
}

Eigen::Vector2d CameraIntrinsics::Normalise(const Eigen::Vector2d& pixel) const {
  const double yd = (pixel.y() - 0.5 - k(1, 2)) / k(1, 1);
  const double xd = (pixel.x() - 0.5 - k(0, 2) - k(0, 1) * yd) / k(0, 0);
  if (distortion.isZero()) return {xd, yd};
  // Fixed-point inversion of the distortion, 20 steps (as cv::undistortPoints).
  double x = xd, y = yd;
  const double k1 = distortion[0], k2 = distortion[1], p1 = distortion[2], p2 = distortion[3], k3 = distortion[4];
  for (int it = 0; it < 20; ++it) {
    const double r2 = x * x + y * y;
    const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
    const double dx = 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
    const double dy = p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
    x = (xd - dx) / radial;
    y = (yd - dy) / radial;
  }
  return {x, y};
}

StereoRig StereoRig::PaperDefault() {
  StereoRig rig;
  for (CameraIntrinsics* c : {&rig.left, &rig.right}) {
    c->width = 640;
    c->height = 480;
    c->k << 770.0, 0.0, 319.5, 0.0, 770.0, 239.5, 0.0, 0.0, 1.0;
  }
  // The right camera sits 150 mm below the left one (y points down): X_right = X_left − (0,150,0).
  rig.t = Eigen::Vector3d(0.0, -150.0, 0.0);
  return rig;
}

double StereoRig::baseline_mm() const { return (r.transpose() * t).norm(); }

Eigen::Matrix3d StereoRig::Essential() const {
  Eigen::Matrix3d tx;
  tx << 0, -t.z(), t.y(), t.z(), 0, -t.x(), -t.y(), t.x(), 0;
  return tx * r;
}

Eigen::Matrix3d StereoRig::Fundamental() const {
  return right.k.inverse().transpose() * Essential() * left.k.inverse();
}

double StereoRig::EpipolarDistance(const Eigen::Vector2d& left_px, const Eigen::Vector2d& right_px) const {
  const Eigen::Vector2d a = left.Normalise(left_px), b = right.Normalise(right_px);
  const Eigen::Vector3d line = Essential() * Eigen::Vector3d(a.x(), a.y(), 1.0);
  const double d = std::abs(line.dot(Eigen::Vector3d(b.x(), b.y(), 1.0))) / line.head<2>().norm();
  return d * right.k(0, 0);
}

void StereoRig::Validate() const {
  for (const CameraIntrinsics* c : {&left, &right}) {
    if (!(c->k(0, 0) > 0 && c->k(1, 1) > 0 && c->k.allFinite() && c->distortion.allFinite())) {
      throw InputError("calibration: camera matrix must be finite with positive focal lengths");
    }
    if (c->width <= 0 || c->height <= 0) throw InputError("calibration: image size must be > 0");
  }
  if (!r.allFinite() || !(r * r.transpose()).isApprox(Eigen::Matrix3d::Identity(), 1e-6) || r.determinant() < 0.0) {
    throw InputError("calibration: R is not a rotation");
  }
  if (!t.allFinite() || t.norm() < 1e-6) {
    throw InputError("calibration: T must be finite and non-zero (the cameras coincide)");
  }
}

void StereoRig::Save(const std::filesystem::path& path) const {
  cv::FileStorage fs(path.string(), cv::FileStorage::WRITE);
  if (!fs.isOpened()) throw InputError(path.string() + ": cannot write calibration");
  cv::Mat m;
  auto put = [&](const char* name, const auto& eigen) {
    cv::eigen2cv(eigen, m);
    fs << name << m;
  };
  fs << "format"
     << "facecap.calibration"
     << "version" << 1;
  fs << "image_width" << left.width << "image_height" << left.height;
  fs << "image_width_2" << right.width << "image_height_2" << right.height;
  // OpenCV's principal point convention (pixel centre at 0): facecap adds 0.5 when projecting.
  put("K1", left.k);
  put("D1", Eigen::Matrix<double, 1, 5>(left.distortion.transpose()));
  put("K2", right.k);
  put("D2", Eigen::Matrix<double, 1, 5>(right.distortion.transpose()));
  put("R", r);
  put("T", t);
  put("E", Essential());
  put("F", Fundamental());
  fs.release();
}

StereoRig StereoRig::Load(const std::filesystem::path& path) {
  const std::string source = path.string();
  if (!std::filesystem::exists(path)) throw InputError(source + ": calibration file not found");
  // OpenCV's YAML parser misreads bytes outside printable ASCII (fuzzing found a key with 0xFF
  // bytes that made it build a 51 GB string), and a calibration it writes is plain ASCII: refuse
  // anything else before OpenCV sees it.
  const std::string text = ReadTextFile(path);
  for (std::size_t i = 0; i < text.size(); ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c >= 0x80 || (c < 0x20 && c != '\n' && c != '\r' && c != '\t')) {
      char byte[8];
      std::snprintf(byte, sizeof byte, "0x%02X", c);
      throw InputError(source + ": not an OpenCV YAML/XML calibration (byte " + byte + " at offset " +
                       std::to_string(i) + "; calibration files are plain ASCII text)");
    }
  }
  cv::FileStorage fs;
  try {
    fs.open(source, cv::FileStorage::READ);
  } catch (const cv::Exception& e) {
    throw InputError(source + ": not a readable OpenCV YAML/XML calibration (" + e.msg + ")");
  } catch (const std::exception& e) {  // OpenCV's parser also lets std::length_error etc. out
    throw InputError(source + ": not a readable OpenCV YAML/XML calibration (" + e.what() + ")");
  }
  if (!fs.isOpened()) throw InputError(source + ": not a readable OpenCV YAML/XML calibration");
  StereoRig rig;
  auto get = [&](const char* name, auto* eigen, int rows, int cols) {
    // OpenCV allocates rows × cols before it reads the data, so a corrupt size would ask for
    // gigabytes (fuzzing found a 51 GB request): check the declared size first.
    const cv::FileNode node = fs[name];
    if (node.isMap()) {
      const cv::FileNode node_rows = node["rows"], node_cols = node["cols"];
      const auto small = [](const cv::FileNode& n) {
        return n.isInt() && static_cast<int>(n) >= 1 && static_cast<int>(n) <= 16;
      };
      if (!small(node_rows) || !small(node_cols)) {
        throw InputError(source + ": " + name + " must be " + std::to_string(rows) + "x" + std::to_string(cols) +
                         " (its rows and cols are not small integers)");
      }
    }
    cv::Mat m;
    node >> m;
    if (m.empty()) throw InputError(source + ": missing " + name);
    if (m.rows * m.cols != rows * cols) {
      throw InputError(source + ": " + name + " must be " + std::to_string(rows) + "x" + std::to_string(cols) +
                       ", found " + std::to_string(m.rows) + "x" + std::to_string(m.cols));
    }
    m = m.reshape(1, rows);
    m.convertTo(m, CV_64F);
    cv::cv2eigen(m, *eigen);
  };
  try {
    get("K1", &rig.left.k, 3, 3);
    get("K2", &rig.right.k, 3, 3);
    Eigen::Matrix<double, 5, 1> d;
    get("D1", &d, 5, 1);
    rig.left.distortion = d;
    get("D2", &d, 5, 1);
    rig.right.distortion = d;
    get("R", &rig.r, 3, 3);
    get("T", &rig.t, 3, 1);
    if (fs["image_width"].empty() || fs["image_height"].empty()) {
      throw InputError(source + ": missing image_width/image_height");
    }
    rig.left.width = static_cast<int>(fs["image_width"]);
    rig.left.height = static_cast<int>(fs["image_height"]);
    rig.right.width = fs["image_width_2"].empty() ? rig.left.width : static_cast<int>(fs["image_width_2"]);
    rig.right.height = fs["image_height_2"].empty() ? rig.left.height : static_cast<int>(fs["image_height_2"]);
  } catch (const cv::Exception& e) {
    throw InputError(source + ": malformed calibration (" + e.msg + ")");
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(source + ": malformed calibration (" + e.what() + ")");
  }
  try {
    rig.Validate();
  } catch (const InputError& e) {
    throw InputError(source + ": " + e.what());
  }
  return rig;
}

}  // namespace facecap
