// How close the cameras of a bundle-adjustment solution are to the true cameras of the same
// problem (a generated problem's --truth file): the errors left once the gauge that full
// bundle adjustment leaves free (a similarity of the world) is taken out.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace quatfeat::bundle_adjustment {

/// The errors of estimated cameras against the truth after the similarity
/// x_true = s Q x + t under which camera i, P = R_i x + t_i, has the rotation R_i Q^T and the
/// centre s Q c_i + t in the true world:
///
///   Q  = the rotation nearest (Frobenius) to sum_i R_true_i^T R_i, the chordal mean of the
///        cameras' rotation differences (it maximizes sum_i tr(R_true_i^T R_i Q^T));
///   s, t minimize sum_i |s Q c_i + t - c_true_i|^2 with that Q (s = 1 when the estimated
///        centres all coincide).
///
/// The rotation comes from the camera rotations and not from the centres because the centres
/// of cameras moving along a path nearly on a line fix the world's rotation about it poorly.
struct CameraAccuracy {
  double rotation_error_deg = 0.0;      ///< mean over cameras of the angle of R_i Q^T R_true_i^T
  double rotation_error_max_deg = 0.0;  ///< its largest
  /// RMS of |s Q c_i + t - c_true_i| over the RMS distance of the true centres from their
  /// mean (the scene's camera spread; dimensionless, as the gauge's scale is free).
  double centre_error_rel = 0.0;
  /// Median over cameras of |f_i - f_true_i| / f_true_i (focal lengths are not gauge).
  double focal_error_rel = 0.0;
};

/// CameraAccuracy of `cameras` against `truth`, both BAL camera blocks (kBalCameraSize
/// numbers each: angle-axis, t, f, k1, k2) of the same cameras in the same order. Throws
/// std::invalid_argument when the sizes differ or are not whole blocks, there are fewer than
/// 2 cameras, a number is not finite, a true focal length is not > 0 or the true centres all
/// coincide (their RMS spread at most 1e-12 of 1 + the distance of their mean from the
/// origin).
CameraAccuracy cameraAccuracy(const std::vector<double>& cameras, const std::vector<double>& truth);

/// cameraAccuracy of a solve's cameras, or none when a camera number is not finite (a failed
/// solve); the other errors of cameraAccuracy are thrown as there.
std::optional<CameraAccuracy> solvedAccuracy(const std::vector<double>& cameras,
                                             const std::vector<double>& truth);

/// Checks true cameras `truth` (read from `name`) against a problem's `cameras` before any
/// work: std::invalid_argument "<name>: the truth has N cameras, the problem M", or
/// "<name>: " and what cameraAccuracy(cameras, truth) finds wrong.
void checkTruth(const std::vector<double>& cameras, const std::vector<double>& truth,
                const std::string& name);

/// Writes the fields of `accuracy` to *j as <prefix>rotation_error_deg,
/// <prefix>rotation_error_max_deg, <prefix>centre_error_rel and <prefix>focal_error_rel
/// (each null when there is no accuracy).
void writeAccuracy(const std::optional<CameraAccuracy>& accuracy, const std::string& prefix,
                   nlohmann::json* j);

}  // namespace quatfeat::bundle_adjustment
