// The VIO filter: an error-state EKF over the IMU state [q, b_g, v, b_a, p] (imu_state.hpp)
// and robocentric point features (paper IV-C, docs/math.md section 10), written once against the
// feature-model policies of ekf_models.hpp and instantiated for the four variants.
//
// Sequence per image (docs/vio.md "How the filter works" has the derivations):
//  1. propagate(): at IMU rate only the mean of the IMU state moves, and the 15x15 IMU
//     transition Phi_ij and noise Q_ij of the image interval are accumulated (ImuInterval,
//     imu_interval.hpp).
//  2. processFrame(): features move once per image with the composed body motion between
//     the two image times (exact: a chain of frame changes is one frame change), and P moves
//     blockwise with Phi_ij, Q_ij and the per-feature J_g_f, J_g_pose.
//  3. Update with the tracked features seen (projectHomogeneous in normalized coordinates,
//     chi^2 gate per feature, one batch update of P in the form exact for the restricted
//     gain of young features; then the observability constraint on yaw).
//  4. Marginalize features not seen (out of view) or gated out repeatedly; initialize new
//     ones undelayed from their first bearing, up to the cap.
#pragma once

#include "quatfeat/constants.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <unordered_set>
#include <vector>

#include <Eigen/Core>

#include "common/names.hpp"
#include "quatfeat/projection.hpp"
#include "vio/ekf_models.hpp"
#include "vio/imu_interval.hpp"
#include "vio/imu_state.hpp"
#include "vio/sim_types.hpp"

namespace quatfeat::vio {

/// Filter settings. validate() throws std::invalid_argument naming the bad field.
struct EkfConfig {
  int max_features = 25;             ///< cap on tracked features (paper: about 20 in view)
  double gate_probability = 0.999;   ///< chi^2 gate (2 dof) per feature measurement
  int max_gate_rejections = 2;       ///< consecutive rejections before a track is dropped
  FeatureInitOptions init;           ///< initial feature state and covariance
  double imu_noise_scale = 1.0;      ///< multiplies the IMU noise densities the filter assumes
  double bearing_sigma_scale = 1.0;  ///< multiplies the bearing noise the filter assumes
  /// Initial 1 sigma of attitude (rad), velocity (m/s), position (m); the bias sigmas are
  /// the IMU's turn-on sigmas.
  double sigma_attitude0 = 0.1 * kPi<double> / 180.0;
  double sigma_velocity0 = 0.05;
  double sigma_position0 = 0.01;
  /// Observability-constrained linearization: after each update the transition about to
  /// be applied is changed to Phi T so that it maps the unobservable yaw direction of the
  /// prior estimate, not of the corrected one, to the next prior's. Without it the filter
  /// gains spurious yaw information at every update. (docs/vio.md, "How the consistency
  /// was found and fixed".)
  bool observability_constrained = true;
  /// Young features: a feature is mature once the 1 sigma of its inverse distance is below
  /// this fraction of the inverse distance; until then its measurements correct only the
  /// young features, in the camera frame: the IMU state and the mature features' points
  /// relative to the camera stay where they are (in global axes a young feature's correction
  /// is taken at a fixed attitude, globalAttitudeJacobian()). 0 lets every feature correct
  /// the whole state from its first measurement (the plain EKF).
  double mature_ratio = 0.1;
  /// Far-feature cut-off (docs/vio.md "Far features"): when set (metres, finite, > 0), after
  /// each update a feature the filter holds to be beyond it is marginalized, and a new
  /// feature whose initial estimate already is is not initialized; either id is not
  /// initialized again (the track is discarded). "Beyond D": the near end
  /// of the inverse distance's interval, rho + max_feature_depth_sigmas sigma(rho), is below
  /// 1/D, with rho the inverse distance from the camera signed by the side of the camera
  /// the point is on (at or beyond infinity: rho <= 0). Unset: no cut-off (the default).
  std::optional<double> max_feature_depth;
  /// Sigmas of that interval (finite, >= 0); 0 tests the point estimate alone.
  double max_feature_depth_sigmas = 2.0;

  void validate() const;
};

/// The names of the two linearizations, EkfConfig::observability_constrained on and off: the
/// apps' flag values and the reports' strings.
inline constexpr std::array<EnumName<bool>, 2> kLinearizationNames{{
    {true, "oc"},
    {false, "standard"},
}};
inline const char* linearizationName(bool observability_constrained) {
  return nameOf(kLinearizationNames, observability_constrained);
}

/// What the filter knows about its sensors.
struct SensorSetup {
  ImuModel imu;
  Eigen::Matrix3d R_CB = Eigen::Matrix3d::Identity();
  double bearing_sigma = 0.0;  ///< rad, 1 sigma per axis
  /// From a simulated run (noise figures as simulated), scaled by the config's factors.
  static SensorSetup FromSimRun(const SimRun& run, const EkfConfig& config);
};

/// The initial IMU covariance from the config's sigmas and the IMU turn-on sigmas.
Matrix15 initialImuCovariance(const EkfConfig& config, const ImuNoise& noise);

/// What the filter did, by stage: the wall-clock time each stage took (steady_clock, in the
/// filter) and how often it ran, and how many features and measurements it handled. Sums
/// over the filter's life; the app reports time per call and the young-measurement share.
struct FilterStats {
  double imu_seconds = 0.0;          ///< IMU-rate mean propagation and Phi/Q accumulation
  std::int64_t imu_steps = 0;        ///< propagate() calls
  double propagation_seconds = 0.0;  ///< image-rate feature and covariance propagation
  std::int64_t propagations = 0;     ///< image-rate propagations applied (a pending interval)
  /// Every update: gating, and where measurements passed, the gain, Joseph update and
  /// correction (so it includes the images with nothing to update with).
  double update_seconds = 0.0;
  std::int64_t updates = 0;         ///< batch updates applied (>= 1 measurement passed the gate)
  double management_seconds = 0.0;  ///< marginalization and initialization, every image
  std::int64_t features_initialized = 0;
  /// Features removed: out of view, gated out too often, not representable after a move, or
  /// beyond max_feature_depth.
  std::int64_t features_marginalized = 0;
  std::int64_t features_dropped_far = 0;  ///< of those, beyond max_feature_depth
  /// New features not initialized because their initial estimate was beyond
  /// max_feature_depth (once per id: such an id, like a dropped one, is not tried again).
  std::int64_t features_skipped_far = 0;
  std::int64_t measurements_used = 0;   ///< passed the gate
  std::int64_t measurements_gated = 0;  ///< rejected: failed the gate, or not predictable
  std::int64_t measurements_young = 0;  ///< used with the young-feature (restricted) gain
};

/// What happened in one processFrame().
struct FrameReport {
  int tracked_before = 0;
  int used = 0;
  int gated = 0;
  int marginalized = 0;
  int dropped_far = 0;  ///< of marginalized, beyond max_feature_depth
  int initialized = 0;
  int tracked_after = 0;
};

/// The frame change of the features over one interval i -> j, and its linearization.
/// R_KJ, p_J_K in the feature's axes (camera frame, or the identity and the body
/// displacement for global axes); the pose error [theta~; p~] of transform() equals
/// A dx_i + B dx_j for IMU errors dx_i, dx_j at the two ends.
struct RelativeMotion {
  Eigen::Matrix3d R_KJ = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p_J_K = Eigen::Vector3d::Zero();
  Eigen::Matrix<double, 6, kImuDim> A = Eigen::Matrix<double, 6, kImuDim>::Zero();
  Eigen::Matrix<double, 6, kImuDim> B = Eigen::Matrix<double, 6, kImuDim>::Zero();
};

/// Relative motion from the IMU states x_i, x_j (docs/vio.md for the derivation):
/// camera frame: R = R_CB R_BjG R_GBi R_BC, p = R_CB R_BiG (p_j - p_i),
///   theta~ = R_CB (theta_j - R_BjBi theta_i),
///   p~ = R_CB (R_BiG (dp_j - dp_i) + [R_BiG (p_j - p_i) x] theta_i);
/// global axes: R = I, p = p_j - p_i, theta~ = 0, p~ = dp_j - dp_i.
RelativeMotion relativeMotion(const ImuState& x_i, const ImuState& x_j, const Eigen::Matrix3d& R_CB,
                              bool global_axes);

/// d f~ / d w for a global-axes feature f turned by a small world rotation w
/// (v -> (I + [w x]) v, b fixed): -J_theta, J_theta the attitude columns of transform()'s
/// J_g_pose at R = I, p = 0 (its pose error R = (I - [theta x]) R^ makes R = I + [w x] the
/// error theta = -w). The yaw direction (yawNullspace()) and the attitude Jacobian below.
Eigen::Matrix3d globalRotationJacobian(const FeatureQuaternion<double>& f);

/// d f~ / d theta for a global-axes feature f whose point is fixed in the body (and camera)
/// frame: R_GB = R^_GB (I + [theta x]) turns its axes by the world rotation w = R^_GB theta,
/// so its chart error is globalRotationJacobian(f) R^_GB. Two uses (docs/vio.md): a feature
/// initialized from the body-frame bearing u_B, f0 = [R^_GB u_B; 0], has the error G theta +
/// (bearing error), where G = [u_G x]^2 R^_GB; and a young feature's measurement, which holds the
/// IMU state, corrects the global feature by K_f - G K_theta (the camera-frame point's optimal
/// correction at a fixed attitude).
Eigen::Matrix3d globalAttitudeJacobian(const FeatureQuaternion<double>& f,
                                       const Eigen::Matrix3d& R_BG);

/// sigma(rho) of the inverse distance rho = b / |v| (first order, through
/// homogeneousJacobian()), given the feature's homogeneous point h and nv = |v|.
template <typename Feature>
double inverseDistanceSigma(const Feature& f, const Eigen::Vector4d& h, double nv,
                            const Eigen::Matrix3d& P_ff) {
  Eigen::RowVector4d drho_dh;  // d (b / |v|) / d [v; b]
  drho_dh << -h(3) / (nv * nv * nv) * h.template head<3>().transpose(), 1.0 / nv;
  const Eigen::RowVector3d J = drho_dh * f.homogeneousJacobian();
  return std::sqrt(std::max(0.0, J.dot(P_ff * J.transpose())));
}

/// sigma(rho) / |rho| for the inverse distance rho = b / |v| of a feature with homogeneous
/// point [v; b] and error covariance P_ff (through homogeneousJacobian(), so for any
/// parameterization). The same for f and -f; +infinity at infinity (rho = 0).
template <typename Feature>
double inverseDistanceRelativeSigma(const Feature& f, const Eigen::Matrix3d& P_ff) {
  const Eigen::Vector4d& h = f.homogeneous();  // a copy, or a reference to the stored one
  const double nv = h.template head<3>().norm();
  const double rho = h(3) / nv;
  if (!(std::abs(rho) > 0.0)) return std::numeric_limits<double>::infinity();
  return inverseDistanceSigma(f, h, nv, P_ff) / std::abs(rho);
}

/// The far-feature test of EkfConfig::max_feature_depth: true when rho_s + sigmas sigma(rho)
/// < 1 / max_depth, rho_s = b / |v| signed by the side of the camera the point is on (z_C,
/// the camera-frame depth of v: v_z in the camera frame, (R_CG v)_z in global axes), so
/// that f and -f agree and a point at (rho = 0) or beyond infinity (rho_s < 0: inverse depth
/// rho < 0, b < 0 in front) has infinite depth.
template <typename Feature>
bool beyondDepth(const Feature& f, const Eigen::Matrix3d& P_ff, double z_C, double max_depth,
                 double sigmas) {
  const Eigen::Vector4d& h = f.homogeneous();
  const double nv = h.template head<3>().norm();
  const double rho = (z_C < 0.0 ? -h(3) : h(3)) / nv;
  const double near = sigmas > 0.0 ? rho + sigmas * inverseDistanceSigma(f, h, nv, P_ff) : rho;
  return near < 1.0 / max_depth;
}

/// The unobservable rotation about gravity (the global z axis) as an error-state direction
/// at (x, features): rotating the world by a small angle delta about z_G changes the IMU
/// error by [R_BG z; 0; z x v; 0; z x p] delta and a global-axes feature by its frame change
/// with R = I + [delta z x] (camera-frame features do not change). The translation
/// directions (identity in the position block) are constant and need no such vector.
/// `features` is any sized range; feature_of maps an element to its Model::Feature (the
/// filter passes its tracks, tests a vector of features).
template <typename Model, typename Range, typename FeatureOf>
Eigen::VectorXd yawNullspace(const ImuState& x, const Range& features, FeatureOf feature_of) {
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  Eigen::VectorXd u =
      Eigen::VectorXd::Zero(kImuDim + 3 * static_cast<Eigen::Index>(features.size()));
  u.segment<3>(kTheta) = x.R_BG * z;
  u.segment<3>(kVel) = z.cross(x.v_G);
  u.segment<3>(kPos) = z.cross(x.p_G);
  if constexpr (Model::kGlobalAxes) {
    for (std::size_t k = 0; k < features.size(); ++k) {
      u.segment<3>(kImuDim + 3 * static_cast<Eigen::Index>(k)) =
          globalRotationJacobian(feature_of(features[k])) * z;
    }
  }
  return u;
}

template <typename Model>
Eigen::VectorXd yawNullspace(const ImuState& x,
                             const std::vector<typename Model::Feature>& features) {
  return yawNullspace<Model>(
      x, features, [](const typename Model::Feature& f) -> const auto& { return f; });
}

/// The measured normalized coordinates [x/z, y/z] of a feature, with H_f (2x3, its error)
/// and H_theta (2x3, the attitude error; zero in the camera frame). Uses
/// quatfeat::projectHomogeneous. Returns false when the point is on the principal plane
/// (|z| ~ 0); points "behind" (negative weight, e.g. rho < 0 or b < 0 after an update) are
/// accepted because their projection is the same smooth function (paper section II).
template <typename Model>
bool predictMeasurement(const typename Model::Feature& f, const ImuState& x,
                        const Eigen::Matrix3d& R_CB, Eigen::Vector2d* y,
                        Eigen::Matrix<double, 2, 3>* H_f, Eigen::Matrix<double, 2, 3>* H_theta) {
  const Eigen::Vector4d& h = f.homogeneous();  // a copy, or a reference to the stored one
  Eigen::Matrix<double, 2, 4> J_y_X;
  if (!Model::kGlobalAxes) {
    const Projection<double> pr =
        projectHomogeneous(h, Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero().eval(), &J_y_X);
    if (pr.status == ProjectionStatus::kOnPrincipalPlane) return false;
    *y = pr.y;
    *H_f = J_y_X * f.homogeneousJacobian();
    H_theta->setZero();
    return true;
  }
  const Eigen::Matrix3d R_CG = R_CB * x.R_BG;
  const Projection<double> pr = projectHomogeneous(h, R_CG, Eigen::Vector3d::Zero(), &J_y_X);
  if (pr.status == ProjectionStatus::kOnPrincipalPlane) return false;
  *y = pr.y;
  *H_f = J_y_X * f.homogeneousJacobian();
  // P = R_CB (I - [theta x]) R^_BG x  =>  dP/dtheta = R_CB [R^_BG x x]; J_y_X's left block
  // is dproj R_CG, so dproj = J_y_X.left * R_CG^T.
  *H_theta =
      J_y_X.leftCols<3>() * R_CG.transpose() * R_CB * skew(Eigen::Vector3d(x.R_BG * h.head<3>()));
  return true;
}

/// What the filter linearized, in its own error-state coordinates (IMU block first, then the
/// features in track order), for analyses such as the local observability matrix
/// (vio/observability.hpp). Set with VioFilter::setLinearizationObserver(); unset (the
/// default) nothing is built. The callbacks only read: the filter's P and x are what they
/// would be without an observer.
class LinearizationObserver {
 public:
  /// One image interval (Ekf::flushPropagation()): the filter applied
  /// P_after = Phi P_before Phi^T + Q, P_before over the tracks ids_before (P as held when
  /// the image came, i.e. after the last observability constraint), P_after over ids_after
  /// (ids_before less the features that could not be moved). Phi is the whole
  /// (15 + 3 n_after) x (15 + 3 n_before) map, feature rows included; yaw is yawNullspace()
  /// at the new prior (x, features after the move).
  struct Propagation {
    const Eigen::MatrixXd& Phi;
    const Eigen::MatrixXd& Q;
    const std::vector<std::int64_t>& ids_before;
    const std::vector<std::int64_t>& ids_after;
    const Eigen::MatrixXd& P_after;
    const Eigen::VectorXd& yaw;
  };
  /// One batch update: H (2 m x (15 + 3 n)) stacked over the m measurements that passed
  /// the gate, row pair i from the track row_ids[i], columns over the tracks col_ids.
  struct Update {
    const Eigen::MatrixXd& H;
    const std::vector<std::int64_t>& row_ids;
    const std::vector<std::int64_t>& col_ids;
  };
  /// The observability constraint after an update (EkfConfig::observability_constrained):
  /// P <- T P T^T over the tracks ids. The transition the filter applies over the next
  /// interval is therefore Phi T (Phi of the next Propagation, over the tracks still there).
  struct Constraint {
    const Eigen::MatrixXd& T;
    const std::vector<std::int64_t>& ids;
  };

  LinearizationObserver() = default;
  LinearizationObserver(const LinearizationObserver&) = default;
  LinearizationObserver& operator=(const LinearizationObserver&) = default;
  LinearizationObserver(LinearizationObserver&&) = default;
  LinearizationObserver& operator=(LinearizationObserver&&) = default;
  virtual ~LinearizationObserver() = default;
  virtual void onPropagation(const Propagation& /*propagation*/) {}
  virtual void onUpdate(const Update& /*update*/) {}
  virtual void onConstraint(const Constraint& /*constraint*/) {}
};

/// The common interface of the filters (for apps choosing a variant by name).
class VioFilter {
 public:
  virtual ~VioFilter() = default;
  virtual const char* name() const = 0;
  /// Starts at x0 with IMU covariance P0 and no features.
  virtual void initialize(const ImuState& x0, const Matrix15& P0) = 0;
  /// One IMU step of length dt with the sample taken at its start.
  virtual void propagate(const ImuSample& sample, double dt) = 0;
  /// An image at the current time (call after the propagate() steps that reach it).
  virtual FrameReport processFrame(const CameraFrame& frame) = 0;
  virtual const ImuState& imuState() const = 0;
  /// The IMU block of P at the current time (applies any pending propagation first).
  virtual Matrix15 imuCovariance() = 0;
  virtual int numFeatures() const = 0;
  virtual const FilterStats& stats() const = 0;
  /// Reports the filter's linearizations to observer (not owned; nullptr: none, the
  /// default). The filter's results do not change.
  virtual void setLinearizationObserver(LinearizationObserver* observer) = 0;
};

/// The filter core for a feature model (ekf_models.hpp). Instantiated in ekf.cpp for
/// InverseDepthCameraModel, QuaternionCameraModel, QuaternionGlobalModel and
/// CartesianCameraModel.
template <typename Model>
class Ekf final : public VioFilter {
 public:
  using Feature = typename Model::Feature;
  struct Track {
    std::int64_t id = 0;
    Feature f;
    int rejections = 0;
  };

  /// Throws std::invalid_argument on an invalid config or sensor setup.
  Ekf(const EkfConfig& config, const SensorSetup& sensors);

  const char* name() const override { return Model::name(); }
  void initialize(const ImuState& x0, const Matrix15& P0) override;
  void propagate(const ImuSample& sample, double dt) override;
  FrameReport processFrame(const CameraFrame& frame) override;
  const ImuState& imuState() const override { return x_; }
  Matrix15 imuCovariance() override;
  int numFeatures() const override { return static_cast<int>(tracks_.size()); }
  const FilterStats& stats() const override { return stats_; }
  void setLinearizationObserver(LinearizationObserver* observer) override { observer_ = observer; }

  /// Replaces the whole state (IMU, features, joint covariance of size 15 + 3 n): for tests
  /// and for restarting. Throws std::invalid_argument on a size mismatch.
  void resetState(const ImuState& x, const std::vector<Track>& tracks, const Eigen::MatrixXd& P);
  /// Applies the propagation accumulated since the last image (features and P): moves the
  /// features, drops those that could not be moved, propagates P, reports to the observer
  /// and starts a new interval at the current IMU state.
  void flushPropagation();
  const std::vector<Track>& tracks() const { return tracks_; }
  /// The joint covariance (pending propagation not applied: call flushPropagation()).
  const Eigen::MatrixXd& covariance() const { return P_; }

 private:
  struct Measurement;
  struct BatchGain;
  struct FeatureMove;
  /// flushPropagation() step 1: every track's feature moved into the frame at the current
  /// image with the interval's relative motion rel, with J_f and J_pose; keep[k] = 0 for the
  /// features that cannot be represented afterwards (inverse depth only). The tracks do not
  /// change.
  FeatureMove moveFeatures(const RelativeMotion& rel) const;
  /// Step 2: removes the tracks that could not be moved (marginalized: their rows and
  /// columns of P dropped) and compacts move's arrays to the tracks left, in track order.
  void dropUnmovedFeatures(FeatureMove* move);
  /// Step 3: P <- Phi_full P Phi_full^T + G Q_ij G^T, blockwise, over the tracks left (C =
  /// rel.A + rel.B Phi_ij: the pose error of the interval as a function of its start's).
  void propagateCovariance(const RelativeMotion& rel, const Eigen::Matrix<double, 6, kImuDim>& C,
                           const FeatureMove& move);
  /// Step 4: the tracks' features become the moved ones (move compacted by step 2).
  void storeMovedFeatures(const FeatureMove& move);
  /// The update with the tracked features seen in the frame (docs/vio.md "Update"): runs
  /// steps 1-5 below in order (2-5 only if a measurement passed the gate) and keeps the
  /// update's statistics; marks the tracks seen.
  void update(const CameraFrame& frame, std::vector<char>* seen, FrameReport* report);
  /// Step 1: the measurements of the tracked features in the frame that pass the gate, in
  /// observation order; marks the tracks seen, counts the rejected ones in the report and
  /// in the tracks' rejections (reset by an accepted measurement).
  std::vector<Measurement> gatherGatedMeasurements(const CameraFrame& frame,
                                                   std::vector<char>* seen, FrameReport* report);
  /// Predicts track k's measurement of obs into m (innovation, H, R) and applies the chi^2
  /// gate on its own 2x2 S; false if it is not predictable or fails the gate.
  bool measureAndGate(const FeatureObservation& obs, int k, Measurement* m) const;
  /// Step 2: the optimal batch gain of the measurements (U = P H^T, S, K^T); false if S
  /// cannot be factorized (the update is then skipped).
  bool computeGain(const std::vector<Measurement>& meas, BatchGain* gain) const;
  /// Which tracks are young: their inverse distance known to no better than mature_ratio.
  std::vector<char> youngTracks() const;
  /// Step 3: restricts the gain rows of young features' measurements; returns how many
  /// measurements were restricted.
  int restrictYoungGain(const std::vector<Measurement>& meas, BatchGain* gain) const;
  /// Step 4: P <- (I - K H) P (I - K H)^T + K R K^T for the gain as restricted, evaluated
  /// as P - V^T V + dK S dK^T (exact for K = K_opt - dK; ekf.cpp).
  void covarianceUpdate(const BatchGain& gain);
  /// Step 5: applies the correction dx to the IMU state and the features, then the
  /// observability constraint (with the yaw direction at the prior).
  void correctState(const Eigen::VectorXd& dx);
  void removeTracks(const std::vector<char>& keep);
  Eigen::VectorXd yawDirection() const;  // yawNullspace() at the current estimate
  void constrainYaw(const Eigen::VectorXd& u_prior);
  void addFeatures(const CameraFrame& frame, FrameReport* report);
  /// beyondDepth() for feature f with error covariance P_ff at the current attitude.
  bool beyondMaxDepth(const Feature& f, const Eigen::Matrix3d& P_ff) const;
  std::vector<std::int64_t> trackIds() const;
  /// Step 5 (with an observer): the observer's view of one flushPropagation(), the whole Phi
  /// and Q from the interval's pieces (ids_before: the tracks before step 2).
  void reportPropagation(const Eigen::Matrix<double, 6, kImuDim>& C,
                         const Eigen::Matrix<double, 6, kImuDim>& B, const FeatureMove& move,
                         const std::vector<std::int64_t>& ids_before);
  void reportUpdate(const std::vector<Measurement>& meas);

  EkfConfig config_;
  SensorSetup sensors_;
  double gate_threshold_ = 0.0;
  ImuState x_;            // current IMU state
  ImuInterval interval_;  // since the last image: its IMU state, the accumulated Phi_ij, Q_ij
  std::vector<Track> tracks_;
  /// Ids dropped or not initialized as beyond max_feature_depth: never initialized again.
  std::unordered_set<std::int64_t> far_ids_;
  Eigen::MatrixXd P_;  // (15 + 3 n)^2, IMU block first, then features in track order
  FilterStats stats_;
  LinearizationObserver* observer_ = nullptr;
};

using InverseDepthEkf = Ekf<InverseDepthCameraModel>;
using QuaternionCameraEkf = Ekf<QuaternionCameraModel>;
using QuaternionGlobalEkf = Ekf<QuaternionGlobalModel>;
using CartesianEkf = Ekf<CartesianCameraModel>;

/// Every filter: "inverse_depth", "quaternion_camera", "quaternion_global", "cartesian".
std::vector<std::string> filterNames();
/// The filters run by default: the paper's three (not the Cartesian baseline).
std::vector<std::string> defaultFilterNames();
/// Throws std::invalid_argument for an unknown name (listing the known ones).
std::unique_ptr<VioFilter> makeFilter(const std::string& name, const EkfConfig& config,
                                      const SensorSetup& sensors);

}  // namespace quatfeat::vio
