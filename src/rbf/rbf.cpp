#include "rbf/rbf.h"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <cmath>
#include <random>
#include <sstream>

#include "util/error.h"
#include "util/file_util.h"
#include "util/json_util.h"

namespace facecap {

void RbfOptions::Validate() const {
  if (!(lambda >= 0.0 && std::isfinite(lambda))) {
    throw InputError("RBF: lambda must be finite and >= 0, got " + std::to_string(lambda));
  }
  if (!(coincident_tolerance > 0.0 && coplanar_tolerance > 0.0)) {
    throw InputError("RBF: tolerances must be > 0");
  }
}

std::string RbfFitSummary::BriefReport() const {
  std::ostringstream out;
  out << "RBF fit: " << centres << " centres, " << dimensions << " outputs, lambda " << lambda << ", condition ~"
      << condition_estimate << ", max centre residual " << max_centre_residual;
  return out.str();
}

RbfMap::RbfMap(Eigen::Matrix3Xd centres, Eigen::MatrixXd weights, Eigen::MatrixXd polynomial, double lambda)
    : centres_(std::move(centres)), weights_(std::move(weights)), polynomial_(std::move(polynomial)), lambda_(lambda) {
  if (weights_.rows() != centres_.cols() || polynomial_.rows() != 4 || polynomial_.cols() != weights_.cols()) {
    throw InputError("RBF: coefficient shapes do not match (" + std::to_string(centres_.cols()) + " centres, weights " +
                     std::to_string(weights_.rows()) + "x" + std::to_string(weights_.cols()) + ", polynomial " +
                     std::to_string(polynomial_.rows()) + "x" + std::to_string(polynomial_.cols()) + ")");
  }
  if (!centres_.allFinite() || !weights_.allFinite() || !polynomial_.allFinite()) {
    throw InputError("RBF: coefficients contain NaN or Inf");
  }
}

RbfMap RbfMap::Fit(const Eigen::Matrix3Xd& centres, const Eigen::MatrixXd& values, const RbfOptions& options,
                   RbfFitSummary* summary) {
  options.Validate();
  const Eigen::Index n = centres.cols();
  if (n < 4) {
    throw InputError("RBF: needs at least 4 centres (non-coplanar), got " + std::to_string(n));
  }
  if (values.cols() != n) {
    throw InputError("RBF: " + std::to_string(n) + " centres but " + std::to_string(values.cols()) +
                     " values; give one value per centre");
  }
  if (values.rows() < 1) throw InputError("RBF: values have no dimensions");
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!centres.col(i).allFinite()) {
      throw InputError("RBF: centre " + std::to_string(i) + " is NaN or Inf");
    }
    if (!values.col(i).allFinite()) {
      throw InputError("RBF: value " + std::to_string(i) + " is NaN or Inf");
    }
  }
  const Eigen::Vector3d mean = centres.rowwise().mean();
  const Eigen::Matrix3Xd centred = centres.colwise() - mean;
  const double extent = centred.colwise().norm().maxCoeff();
  if (!(extent > 0.0)) throw InputError("RBF: all centres coincide");
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = i + 1; j < n; ++j) {
      if ((centres.col(i) - centres.col(j)).norm() <= options.coincident_tolerance * extent) {
        throw InputError("RBF: centres " + std::to_string(i) + " and " + std::to_string(j) +
                         " coincide; remove one (the system would be singular)");
      }
    }
  }
  const Eigen::JacobiSVD<Eigen::Matrix3Xd> svd(centred);
  const Eigen::Vector3d sv = svd.singularValues();
  if (sv[2] <= options.coplanar_tolerance * sv[0]) {
    throw InputError(
        "RBF: the centres are coplanar (or collinear); the linear part is undetermined — use "
        "centres that span 3-D");
  }

  const Eigen::Index m = n + 4;
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(m, m);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < n; ++j) a(i, j) = (centres.col(i) - centres.col(j)).norm();
    // φ(r) = r is conditionally *negative* definite, so the smoothing term of the penalised fit
    // enters as Φ − λI (docs/method.md §7; the +λI of positive definite kernels would make the
    // fit rougher, not smoother — tests/rbf_test.cpp measures both).
    a(i, i) -= options.lambda;
    a(i, n) = 1.0;
    a(n, i) = 1.0;
    a.block<1, 3>(i, n + 1) = centres.col(i).transpose();
    a.block<3, 1>(n + 1, i) = centres.col(i);
  }
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(m, values.rows());
  rhs.topRows(n) = values.transpose();
  const Eigen::PartialPivLU<Eigen::MatrixXd> lu(a);
  const Eigen::MatrixXd x = lu.solve(rhs);
  if (!x.allFinite()) throw InputError("RBF: the system is singular for these centres");

  RbfMap map(centres, x.topRows(n), x.bottomRows(4), options.lambda);
  if (summary) {
    summary->centres = static_cast<int>(n);
    summary->dimensions = static_cast<int>(values.rows());
    summary->lambda = options.lambda;
    const double rcond = lu.rcond();
    summary->condition_estimate = rcond > 0.0 ? 1.0 / rcond : INFINITY;
    summary->max_centre_residual = (map.Evaluate(centres) - values).colwise().norm().maxCoeff();
  }
  return map;
}

Eigen::VectorXd RbfMap::Evaluate(const Eigen::Vector3d& x) const {
  Eigen::VectorXd out = polynomial_.row(0).transpose() + polynomial_.bottomRows(3).transpose() * x;
  for (Eigen::Index i = 0; i < centres_.cols(); ++i) {
    out += weights_.row(i).transpose() * (x - centres_.col(i)).norm();
  }
  return out;
}

Eigen::MatrixXd RbfMap::Evaluate(const Eigen::Matrix3Xd& points) const {
  Eigen::MatrixXd out(dimensions(), points.cols());
  for (Eigen::Index j = 0; j < points.cols(); ++j) out.col(j) = Evaluate(Eigen::Vector3d(points.col(j)));
  return out;
}

Eigen::MatrixXd RbfMap::Jacobian(const Eigen::Vector3d& x) const {
  Eigen::MatrixXd jac = polynomial_.bottomRows(3).transpose();
  for (Eigen::Index i = 0; i < centres_.cols(); ++i) {
    const Eigen::Vector3d d = x - centres_.col(i);
    const double r = d.norm();
    if (r > 0.0) jac += weights_.row(i).transpose() * (d / r).transpose();
  }
  return jac;
}

double RbfMap::Roughness(int samples) const {
  if (empty()) return 0.0;
  const Eigen::Vector3d lo = centres_.rowwise().minCoeff();
  const Eigen::Vector3d hi = centres_.rowwise().maxCoeff();
  const double h = 0.02 * (hi - lo).norm();
  std::mt19937 rng(12345);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  double sum = 0.0;
  for (int s = 0; s < samples; ++s) {
    Eigen::Vector3d p, dir;
    for (int k = 0; k < 3; ++k) p[k] = lo[k] + (hi[k] - lo[k]) * u(rng);
    for (int k = 0; k < 3; ++k) dir[k] = u(rng) - 0.5;
    dir.normalize();
    const Eigen::VectorXd second =
        Evaluate(Eigen::Vector3d(p + h * dir)) - 2.0 * Evaluate(p) + Evaluate(Eigen::Vector3d(p - h * dir));
    sum += second.squaredNorm() / (h * h * h * h);
  }
  return sum / samples;
}

std::string FormatRbf(const RbfFile& file) {
  const RbfMap& map = file.map;
  Json doc;
  doc["format"] = "facecap.rbf";
  doc["version"] = 1;
  doc["face"] = file.face;
  doc["kernel"] = "biharmonic";
  doc["lambda"] = map.lambda();
  doc["markers"] = file.marker_names;
  doc["centres"] = Json::array();
  doc["weights"] = Json::array();
  for (Eigen::Index i = 0; i < map.centres().cols(); ++i) {
    doc["centres"].push_back(FromVec3(map.centres().col(i)));
    Json row = Json::array();
    for (Eigen::Index d = 0; d < map.weights().cols(); ++d) row.push_back(map.weights()(i, d));
    doc["weights"].push_back(row);
  }
  doc["polynomial"] = Json::array();
  for (int r = 0; r < 4; ++r) {
    Json row = Json::array();
    for (Eigen::Index d = 0; d < map.polynomial().cols(); ++d) row.push_back(map.polynomial()(r, d));
    doc["polynomial"].push_back(row);
  }
  return doc.dump(1) + "\n";
}

RbfFile ParseRbf(const std::string& text, const std::string& source) {
  const Json doc = ParseJson(text, source);
  CheckFormat(doc, "facecap.rbf", 1, source);
  if (GetStringOr(doc, "kernel", "biharmonic", source) != "biharmonic") {
    throw InputError(source + ".kernel: only \"biharmonic\" is supported");
  }
  const Json& centres = Field(doc, "centres", source);
  const Json& weights = Field(doc, "weights", source);
  const Json& poly = Field(doc, "polynomial", source);
  if (!centres.is_array() || !weights.is_array() || !poly.is_array()) {
    throw InputError(source + ": centres, weights and polynomial must be arrays");
  }
  const size_t n = centres.size();
  if (weights.size() != n) {
    throw InputError(source + ": " + std::to_string(n) + " centres but " + std::to_string(weights.size()) +
                     " weight rows");
  }
  if (poly.size() != 4) throw InputError(source + ".polynomial: expected 4 rows");
  if (n < 4) throw InputError(source + ": needs at least 4 centres");
  const size_t dims = poly[0].is_array() ? poly[0].size() : 0;
  if (dims == 0) throw InputError(source + ".polynomial[0]: expected a row of numbers");
  auto row_of = [&](const Json& row, const std::string& where, size_t size) {
    if (!row.is_array() || row.size() != size) {
      throw InputError(where + ": expected " + std::to_string(size) + " numbers");
    }
    Eigen::VectorXd v(static_cast<Eigen::Index>(size));
    for (size_t k = 0; k < size; ++k) {
      if (!row[k].is_number()) throw InputError(where + ": expected numbers");
      v[static_cast<Eigen::Index>(k)] = row[k].get<double>();
    }
    if (!v.allFinite()) throw InputError(where + ": NaN or Inf");
    return v;
  };
  Eigen::Matrix3Xd c(3, static_cast<Eigen::Index>(n));
  Eigen::MatrixXd w(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(dims));
  for (size_t i = 0; i < n; ++i) {
    const std::string idx = "[" + std::to_string(i) + "]";
    c.col(static_cast<Eigen::Index>(i)) = ToVec3(centres[i], source + ".centres" + idx);
    w.row(static_cast<Eigen::Index>(i)) = row_of(weights[i], source + ".weights" + idx, dims).transpose();
  }
  Eigen::MatrixXd p(4, static_cast<Eigen::Index>(dims));
  for (int r = 0; r < 4; ++r) {
    p.row(r) = row_of(poly[r], source + ".polynomial[" + std::to_string(r) + "]", dims).transpose();
  }
  RbfFile file;
  file.map = RbfMap(c, w, p, GetNumberOr(doc, "lambda", 0.0, source));
  file.face = GetStringOr(doc, "face", "", source);
  if (HasField(doc, "markers")) {
    const Json& names = doc["markers"];
    if (!names.is_array() || (names.size() != n && !names.empty())) {
      throw InputError(source + ".markers: expected one name per centre (" + std::to_string(n) + ")");
    }
    for (const Json& s : names) {
      if (!s.is_string()) throw InputError(source + ".markers: expected strings");
      file.marker_names.push_back(s.get<std::string>());
    }
  }
  return file;
}

void SaveRbf(const RbfFile& file, const std::filesystem::path& path) { WriteFileAtomic(path, FormatRbf(file)); }

RbfFile LoadRbf(const std::filesystem::path& path) { return ParseRbf(ReadTextFile(path), path.string()); }

}  // namespace facecap
