#include "bundle_adjustment/camera_accuracy.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/SVD>
#include <nlohmann/json.hpp>

#include "bundle_adjustment/iteration_cost.hpp"
#include "quatfeat/bal_camera.hpp"
#include "quatfeat/constants.hpp"
#include "quatfeat/so3.hpp"

namespace quatfeat::bundle_adjustment {

CameraAccuracy cameraAccuracy(const std::vector<double>& cameras,
                              const std::vector<double>& truth) {
  if (cameras.size() != truth.size()) {
    throw std::invalid_argument("cameraAccuracy: " + std::to_string(cameras.size()) +
                                " camera numbers against " + std::to_string(truth.size()) +
                                " of the truth");
  }
  if (cameras.size() % kBalCameraSize != 0) {
    throw std::invalid_argument("cameraAccuracy: not whole camera blocks");
  }
  const std::size_t n = cameras.size() / kBalCameraSize;
  if (n < 2) throw std::invalid_argument("cameraAccuracy: fewer than 2 cameras");
  const auto finite = [](double v) { return std::isfinite(v); };
  if (!std::all_of(cameras.begin(), cameras.end(), finite) ||
      !std::all_of(truth.begin(), truth.end(), finite)) {
    throw std::invalid_argument("cameraAccuracy: a camera number is not finite");
  }

  std::vector<Eigen::Matrix3d> R(n), R_true(n);
  std::vector<Eigen::Vector3d> c(n), c_true(n);
  std::vector<double> focal_errors(n);
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d mean = Eigen::Vector3d::Zero(), mean_true = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const BalCamera estimate(cameras.data() + kBalCameraSize * i);
    const BalCamera exact(truth.data() + kBalCameraSize * i);
    if (!(exact.focal() > 0.0)) {
      throw std::invalid_argument("cameraAccuracy: true camera " + std::to_string(i) +
                                  " has a focal length that is not > 0");
    }
    R[i] = estimate.rotation();
    R_true[i] = exact.rotation();
    c[i] = estimate.centre();
    c_true[i] = exact.centre();
    focal_errors[i] = std::abs(estimate.focal() - exact.focal()) / exact.focal();
    A += R_true[i].transpose() * R[i];
    mean += c[i];
    mean_true += c_true[i];
  }
  mean /= static_cast<double>(n);
  mean_true /= static_cast<double>(n);

  // The rotation nearest to A: U diag(1, 1, det(U V^T)) V^T.
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(A, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const double det = (svd.matrixU() * svd.matrixV().transpose()).determinant();
  const Eigen::Vector3d d(1.0, 1.0, det < 0.0 ? -1.0 : 1.0);
  const Eigen::Matrix3d Q = svd.matrixU() * d.asDiagonal() * svd.matrixV().transpose();

  double xy = 0.0, xx = 0.0, spread = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d x = Q * (c[i] - mean);
    const Eigen::Vector3d y = c_true[i] - mean_true;
    xy += x.dot(y);
    xx += x.squaredNorm();
    spread += y.squaredNorm();
  }
  // Coincident to rounding: the centres come from t = -R c through -R^T t.
  if (!(spread > 1e-24 * static_cast<double>(n) * (1.0 + mean_true.squaredNorm()))) {
    throw std::invalid_argument("cameraAccuracy: the true camera centres all coincide");
  }
  const double s = xx > 0.0 ? xy / xx : 1.0;
  const Eigen::Vector3d t = mean_true - s * Q * mean;

  CameraAccuracy a;
  double squared = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double angle = so3Log(R[i] * Q.transpose() * R_true[i].transpose()).norm();
    const double degrees = angle * 180.0 / kPi<double>;
    a.rotation_error_deg += degrees;
    a.rotation_error_max_deg = std::max(a.rotation_error_max_deg, degrees);
    squared += (s * Q * c[i] + t - c_true[i]).squaredNorm();
  }
  a.rotation_error_deg /= static_cast<double>(n);
  a.centre_error_rel = std::sqrt(squared / spread);
  a.focal_error_rel = median(std::move(focal_errors));
  return a;
}

std::optional<CameraAccuracy> solvedAccuracy(const std::vector<double>& cameras,
                                             const std::vector<double>& truth) {
  if (!std::all_of(cameras.begin(), cameras.end(), [](double v) { return std::isfinite(v); })) {
    return std::nullopt;
  }
  return cameraAccuracy(cameras, truth);
}

void checkTruth(const std::vector<double>& cameras, const std::vector<double>& truth,
                const std::string& name) {
  if (truth.size() != cameras.size()) {
    throw std::invalid_argument(
        name + ": the truth has " + std::to_string(truth.size() / kBalCameraSize) +
        " cameras, the problem " + std::to_string(cameras.size() / kBalCameraSize));
  }
  try {
    cameraAccuracy(cameras, truth);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(name + ": " + e.what());
  }
}

void writeAccuracy(const std::optional<CameraAccuracy>& accuracy, const std::string& prefix,
                   nlohmann::json* j) {
  const auto field = [&accuracy](double CameraAccuracy::*member) {
    return accuracy ? nlohmann::json((*accuracy).*member) : nlohmann::json();
  };
  (*j)[prefix + "rotation_error_deg"] = field(&CameraAccuracy::rotation_error_deg);
  (*j)[prefix + "rotation_error_max_deg"] = field(&CameraAccuracy::rotation_error_max_deg);
  (*j)[prefix + "centre_error_rel"] = field(&CameraAccuracy::centre_error_rel);
  (*j)[prefix + "focal_error_rel"] = field(&CameraAccuracy::focal_error_rel);
}

}  // namespace quatfeat::bundle_adjustment
