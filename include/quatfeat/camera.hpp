// quatfeat: pinhole intrinsics, the pixel projection of a feature quaternion (paper eq.
// 24) and the conversions between pixel and normalized coordinates.
#pragma once

#include <cmath>
#include <stdexcept>

#include <Eigen/Core>

#include "quatfeat/feature_quaternion.hpp"
#include "quatfeat/projection.hpp"

namespace quatfeat {

/// Pinhole intrinsics: y_px = [fx x + cx, fy y + cy] for normalized coordinates [x, y].
template <typename Scalar>
class PinholeCamera {
 public:
  /// Throws std::invalid_argument unless fx, fy are finite and > 0 and cx, cy finite.
  PinholeCamera(const Scalar& fx, const Scalar& fy, const Scalar& cx, const Scalar& cy)
      : fx_(fx), fy_(fy), cx_(cx), cy_(cy) {
    using std::isfinite;
    if (!(isfinite(fx) && isfinite(fy) && fx > Scalar(0) && fy > Scalar(0))) {
      throw std::invalid_argument("quatfeat::PinholeCamera: focal lengths must be finite and > 0");
    }
    if (!(isfinite(cx) && isfinite(cy))) {
      throw std::invalid_argument("quatfeat::PinholeCamera: principal point must be finite");
    }
  }

  /// Pixel projection of g (eq. 24): y = f [w_x/w_z, w_y/w_z] + c, with J_y_g (2x3)
  /// with respect to the boxplus error of g. Same domain and flag as projectNormalized;
  /// y overflows to inf where fx y_x or fy y_y exceeds the largest Scalar (no flag says so).
  Projection<Scalar> project(const FeatureQuaternion<Scalar>& g,
                             Eigen::Matrix<Scalar, 2, 3>* J_y_g = nullptr,
                             const Scalar& tolerance = Scalar(1e-12)) const {
    Projection<Scalar> out = projectNormalized(g, J_y_g, tolerance);
    if (out.status == ProjectionStatus::kOnPrincipalPlane) return out;
    out.y = toPixels(out.y);
    if (J_y_g != nullptr) {
      J_y_g->row(0) *= fx_;
      J_y_g->row(1) *= fy_;
    }
    return out;
  }

  /// Normalized -> pixel coordinates.
  Eigen::Matrix<Scalar, 2, 1> toPixels(const Eigen::Matrix<Scalar, 2, 1>& xn) const {
    return Eigen::Matrix<Scalar, 2, 1>(fx_ * xn(0) + cx_, fy_ * xn(1) + cy_);
  }
  /// Pixel -> normalized coordinates.
  Eigen::Matrix<Scalar, 2, 1> toNormalized(const Eigen::Matrix<Scalar, 2, 1>& px) const {
    return Eigen::Matrix<Scalar, 2, 1>((px(0) - cx_) / fx_, (px(1) - cy_) / fy_);
  }

  const Scalar& fx() const { return fx_; }
  const Scalar& fy() const { return fy_; }
  const Scalar& cx() const { return cx_; }
  const Scalar& cy() const { return cy_; }

 private:
  Scalar fx_, fy_, cx_, cy_;
};

}  // namespace quatfeat
