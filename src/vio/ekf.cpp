#include "vio/ekf.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <unordered_map>

#include <Eigen/Cholesky>

namespace quatfeat::vio {

namespace {

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

void requirePositiveFinite(double value, const char* what) {
  if (!(std::isfinite(value) && value > 0.0)) {
    throw std::invalid_argument(std::string("VIO filter: ") + what +
                                " must be finite and > 0 (got " + std::to_string(value) + ")");
  }
}

void requireNonNegativeFinite(double value, const char* what) {
  if (!(std::isfinite(value) && value >= 0.0)) {
    throw std::invalid_argument(std::string("VIO filter: ") + what +
                                " must be finite and >= 0 (got " + std::to_string(value) + ")");
  }
}

void validateSensors(const SensorSetup& s) {
  requirePositiveFinite(s.bearing_sigma, "bearing sigma");
  requirePositiveFinite(s.imu.gravity, "gravity");
  requireNonNegativeFinite(s.imu.noise.gyro_noise_density, "gyro noise density");
  requireNonNegativeFinite(s.imu.noise.accel_noise_density, "accel noise density");
  requireNonNegativeFinite(s.imu.noise.gyro_bias_walk, "gyro bias walk");
  requireNonNegativeFinite(s.imu.noise.accel_bias_walk, "accel bias walk");
  requireNonNegativeFinite(s.imu.noise.gyro_turn_on_sigma, "gyro turn-on sigma");
  requireNonNegativeFinite(s.imu.noise.accel_turn_on_sigma, "accel turn-on sigma");
  if (!s.R_CB.allFinite() ||
      !(s.R_CB * s.R_CB.transpose()).isApprox(Eigen::Matrix3d::Identity(), 1e-9) ||
      s.R_CB.determinant() < 0.0) {
    throw std::invalid_argument("VIO filter: R_CB must be a rotation matrix");
  }
}

/// Covariance of a normalized-coordinate measurement [x/z, y/z] whose bearing u has
/// isotropic noise sigma per axis: sigma^2 D D^T with D = d[x/z, y/z]/du (D u = 0, so the
/// component of the noise along u drops out).
Eigen::Matrix2d normalizedNoise(const Eigen::Vector3d& u, double sigma) {
  const double iz = 1.0 / u(2);
  Eigen::Matrix<double, 2, 3> D;
  D << iz, 0.0, -u(0) * iz * iz, 0.0, iz, -u(1) * iz * iz;
  return sigma * sigma * D * D.transpose();
}

}  // namespace

void EkfConfig::validate() const {
  if (max_features < 0 || max_features > 500) {
    throw std::invalid_argument("VIO filter: max_features must be in [0, 500] (got " +
                                std::to_string(max_features) + ")");
  }
  if (!(gate_probability > 0.0 && gate_probability < 1.0)) {
    throw std::invalid_argument("VIO filter: gate_probability must be in (0, 1) (got " +
                                std::to_string(gate_probability) + ")");
  }
  if (max_gate_rejections < 1) {
    throw std::invalid_argument("VIO filter: max_gate_rejections must be >= 1 (got " +
                                std::to_string(max_gate_rejections) + ")");
  }
  if (!std::isfinite(init.inverse_depth_rho0)) {
    throw std::invalid_argument("VIO filter: inverse_depth_rho0 must be finite");
  }
  requirePositiveFinite(init.inverse_depth_sigma_rho, "inverse_depth_sigma_rho");
  requirePositiveFinite(imu_noise_scale, "imu_noise_scale");
  requirePositiveFinite(bearing_sigma_scale, "bearing_sigma_scale");
  requirePositiveFinite(sigma_attitude0, "sigma_attitude0");
  requirePositiveFinite(sigma_velocity0, "sigma_velocity0");
  requirePositiveFinite(sigma_position0, "sigma_position0");
  requireNonNegativeFinite(mature_ratio, "mature_ratio");
  if (max_feature_depth) requirePositiveFinite(*max_feature_depth, "max_feature_depth");
  requireNonNegativeFinite(max_feature_depth_sigmas, "max_feature_depth_sigmas");
  requirePositiveFinite(init.cartesian_depth0, "cartesian_depth0");
  requirePositiveFinite(init.cartesian_sigma_depth, "cartesian_sigma_depth");
}

SensorSetup SensorSetup::FromSimRun(const SimRun& run, const EkfConfig& config) {
  SensorSetup s;
  s.imu.gravity = run.gravity;
  s.imu.noise = run.imu_noise;
  const double k = config.imu_noise_scale;
  s.imu.noise.gyro_noise_density *= k;
  s.imu.noise.accel_noise_density *= k;
  s.imu.noise.gyro_bias_walk *= k;
  s.imu.noise.accel_bias_walk *= k;
  s.R_CB = run.R_CB;
  s.bearing_sigma = run.bearing_sigma * config.bearing_sigma_scale;
  return s;
}

Matrix15 initialImuCovariance(const EkfConfig& config, const ImuNoise& noise) {
  Matrix15 P = Matrix15::Zero();
  const Eigen::Matrix3d I3 = Eigen::Matrix3d::Identity();
  P.block<3, 3>(kTheta, kTheta) = config.sigma_attitude0 * config.sigma_attitude0 * I3;
  P.block<3, 3>(kGyroBias, kGyroBias) = noise.gyro_turn_on_sigma * noise.gyro_turn_on_sigma * I3;
  P.block<3, 3>(kVel, kVel) = config.sigma_velocity0 * config.sigma_velocity0 * I3;
  P.block<3, 3>(kAccelBias, kAccelBias) =
      noise.accel_turn_on_sigma * noise.accel_turn_on_sigma * I3;
  P.block<3, 3>(kPos, kPos) = config.sigma_position0 * config.sigma_position0 * I3;
  return P;
}

Eigen::Matrix3d globalRotationJacobian(const FeatureQuaternion<double>& f) {
  Eigen::Matrix3d J_f;
  Eigen::Matrix<double, 3, 6> J_pose;
  transform(f, Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero(), &J_f, &J_pose);
  return -J_pose.leftCols<3>();
}

Eigen::Matrix3d globalAttitudeJacobian(const FeatureQuaternion<double>& f,
                                       const Eigen::Matrix3d& R_BG) {
  return globalRotationJacobian(f) * R_BG.transpose();
}

RelativeMotion relativeMotion(const ImuState& x_i, const ImuState& x_j, const Eigen::Matrix3d& R_CB,
                              bool global_axes) {
  RelativeMotion m;
  const Eigen::Matrix3d I3 = Eigen::Matrix3d::Identity();
  const Eigen::Vector3d dp_G = x_j.p_G - x_i.p_G;
  if (global_axes) {
    m.R_KJ.setIdentity();
    m.p_J_K = dp_G;
    m.A.block<3, 3>(3, kPos) = -I3;
    m.B.block<3, 3>(3, kPos) = I3;
    return m;
  }
  const Eigen::Matrix3d R_BjBi = x_j.R_BG * x_i.R_BG.transpose();
  const Eigen::Vector3d p_Bi_Bj = x_i.R_BG * dp_G;  // B_j's origin in B_i coordinates
  m.R_KJ = R_CB * R_BjBi * R_CB.transpose();
  m.p_J_K = R_CB * p_Bi_Bj;
  // theta~ = R_CB (theta_j - R_BjBi theta_i): from R_BjBi = (I - [theta_j x]) R^_BjBi (I + [theta_i
  // x]).
  m.A.block<3, 3>(0, kTheta) = -R_CB * R_BjBi;
  m.B.block<3, 3>(0, kTheta) = R_CB;
  // p~ = R_CB (R_BiG (dp_j - dp_i) + [p_Bi_Bj x] theta_i): from (I - [theta_i x]) R^_BiG dp.
  m.A.block<3, 3>(3, kTheta) = R_CB * skew(p_Bi_Bj);
  m.A.block<3, 3>(3, kPos) = -R_CB * x_i.R_BG;
  m.B.block<3, 3>(3, kPos) = R_CB * x_i.R_BG;
  return m;
}

template <typename Model>
Ekf<Model>::Ekf(const EkfConfig& config, const SensorSetup& sensors)
    : config_(config), sensors_(sensors) {
  config_.validate();
  validateSensors(sensors_);
  // chi^2 with 2 dof has the closed-form quantile -2 ln(1 - p).
  gate_threshold_ = -2.0 * std::log1p(-config_.gate_probability);
  P_ = Eigen::MatrixXd::Zero(kImuDim, kImuDim);
}

template <typename Model>
void Ekf<Model>::initialize(const ImuState& x0, const Matrix15& P0) {
  x_ = x0;
  interval_.reset(x0);
  tracks_.clear();
  far_ids_.clear();
  P_ = P0;
}

template <typename Model>
void Ekf<Model>::resetState(const ImuState& x, const std::vector<Track>& tracks,
                            const Eigen::MatrixXd& P) {
  const Eigen::Index n = kImuDim + 3 * static_cast<Eigen::Index>(tracks.size());
  if (P.rows() != n || P.cols() != n) {
    throw std::invalid_argument("Ekf::resetState: covariance must be (15 + 3 n) square");
  }
  x_ = x;
  interval_.reset(x);
  tracks_ = tracks;
  far_ids_.clear();
  P_ = P;
}

template <typename Model>
void Ekf<Model>::propagate(const ImuSample& sample, double dt) {
  if (!(std::isfinite(dt) && dt > 0.0)) {
    throw std::invalid_argument("Ekf::propagate: dt must be finite and > 0");
  }
  const auto t0 = Clock::now();
  Matrix15 Phi, Q;
  x_ = imuStep(x_, sample, dt, sensors_.imu, &Phi, &Q);
  // Accumulate the interval's transition and noise (the IMU block alone; features wait for
  // the image).
  interval_.accumulate(Phi, Q);
  stats_.imu_seconds += secondsSince(t0);
  ++stats_.imu_steps;
}

template <typename Model>
Matrix15 Ekf<Model>::imuCovariance() {
  flushPropagation();
  return P_.topLeftCorner<kImuDim, kImuDim>();
}

/// The features of one flushPropagation() in the frame at the new image, with the
/// linearization of the move, indexed like the tracks (after dropUnmovedFeatures(): like the
/// tracks left, the entries beyond them unused).
template <typename Model>
struct Ekf<Model>::FeatureMove {
  std::vector<Feature> moved;
  std::vector<Eigen::Matrix3d> J_f;                 // d moved~ / d f~
  std::vector<Eigen::Matrix<double, 3, 6>> J_pose;  // d moved~ / d [theta~; p~]
  std::vector<char> keep;                           // 0: could not be moved
  bool all_kept = true;
};

template <typename Model>
void Ekf<Model>::flushPropagation() {
  if (!interval_.pending()) return;
  const auto t0 = Clock::now();
  const RelativeMotion rel =
      relativeMotion(interval_.start(), x_, sensors_.R_CB, Model::kGlobalAxes);
  const Eigen::Matrix<double, 6, kImuDim> C = rel.A + rel.B * interval_.Phi();
  std::vector<std::int64_t> ids_before;  // for the observer only
  if (observer_ != nullptr) ids_before = trackIds();
  FeatureMove move = moveFeatures(rel);
  dropUnmovedFeatures(&move);
  propagateCovariance(rel, C, move);
  storeMovedFeatures(move);
  if (observer_ != nullptr) reportPropagation(C, rel.B, move, ids_before);
  interval_.reset(x_);
  stats_.propagation_seconds += secondsSince(t0);
  ++stats_.propagations;
}

template <typename Model>
typename Ekf<Model>::FeatureMove Ekf<Model>::moveFeatures(const RelativeMotion& rel) const {
  // Move every feature once with the composed motion (docs/math.md section 10 over the whole
  // interval); the few that cannot be represented afterwards are marked (inverse depth only).
  const int n0 = numFeatures();
  FeatureMove move;
  move.J_f.resize(n0);
  move.J_pose.resize(n0);
  move.moved.resize(n0);
  move.keep.assign(n0, 1);
  for (int k = 0; k < n0; ++k) {
    if (!Model::move(tracks_[k].f, rel.R_KJ, rel.p_J_K, &move.moved[k], &move.J_f[k],
                     &move.J_pose[k])) {
      move.keep[k] = 0;
      move.all_kept = false;
    }
  }
  return move;
}

template <typename Model>
void Ekf<Model>::dropUnmovedFeatures(FeatureMove* move) {
  if (move->all_kept) return;
  const int n0 = numFeatures();
  int w = 0;
  for (int k = 0; k < n0; ++k) {
    if (!move->keep[k]) continue;
    move->moved[w] = move->moved[k];
    move->J_f[w] = move->J_f[k];
    move->J_pose[w] = move->J_pose[k];
    ++w;
  }
  removeTracks(move->keep);
}

template <typename Model>
void Ekf<Model>::propagateCovariance(const RelativeMotion& rel,
                                     const Eigen::Matrix<double, 6, kImuDim>& C,
                                     const FeatureMove& move) {
  const std::vector<Eigen::Matrix3d>& J_f = move.J_f;
  const std::vector<Eigen::Matrix<double, 3, 6>>& J_pose = move.J_pose;
  const Matrix15& Phi = interval_.Phi();
  const Matrix15& Q = interval_.Q();
  const int n = numFeatures();
  const Eigen::Index nf = 3 * n;

  // Blockwise P <- Phi_full P Phi_full^T + G Q G^T with (docs/vio.md)
  //   x_j = Phi x_i + w,   F_j = J F_i + M x_i + N w,   M_k = J_pose,k C,  N_k = J_pose,k B.
  // Stacked, M = Jp C and N = Jp B with Jp = [J_pose,1; ...; J_pose,n] (nf x 6): the IMU
  // error reaches the features through the 6 pose errors of the interval only.
  const Matrix15 P_II = P_.topLeftCorner<kImuDim, kImuDim>();
  if (n > 0) {
    Eigen::MatrixXd Jp(nf, 6), Y(nf, kImuDim);
    for (int k = 0; k < n; ++k) {
      Jp.middleRows<3>(3 * k) = J_pose[k];
      Y.middleRows<3>(3 * k) = J_f[k] * P_.block<3, kImuDim>(kImuDim + 3 * k, 0);  // J P_FI
    }
    const Eigen::Matrix<double, 6, kImuDim> CP = C * P_II;
    const Eigen::Matrix<double, 6, kImuDim> BQ = rel.B * Q;
    const Eigen::MatrixXd X = Y + Jp * CP;  // J P_FI + M P_II
    // Feature-feature block: J P_FF J^T (block diagonal J), 3 x 3 block by 3 x 3 block in
    // place, the lower triangle only (the products below read and the mirror copies only
    // that).
    auto P_FF = P_.bottomRightCorner(nf, nf);
    for (int l = 0; l < n; ++l) {
      for (int k = l; k < n; ++k) {
        auto block = P_FF.template block<3, 3>(3 * k, 3 * l);
        block = (J_f[k] * block * J_f[l].transpose()).eval();
      }
    }
    // P_FF += X M^T + M Y^T + N Q N^T = Z Jp^T + Jp Z^T + Jp G Jp^T with Z = Y C^T and
    // G = C P_II C^T + B Q B^T (6 x 6), i.e. [Z + Jp G, Jp] [Jp, Z]^T: symmetric as a
    // whole, so only the lower triangle (one triangular product, inner dimension 12), then
    // mirrored.
    const Eigen::Matrix<double, 6, 6> G = CP * C.transpose() + BQ * rel.B.transpose();
    const Eigen::MatrixXd Z = Y * C.transpose();
    Eigen::MatrixXd left(nf, 12), right(nf, 12);
    left << Z + Jp * G, Jp;
    right << Jp, Z;
    P_FF.template triangularView<Eigen::Lower>() += left * right.transpose();
    P_FF.template triangularView<Eigen::StrictlyUpper>() = P_FF.transpose();
    // Feature-IMU block: X Phi^T + N Q.
    Eigen::MatrixXd P_FI = X * Phi.transpose() + Jp * BQ;
    P_.bottomLeftCorner(nf, kImuDim) = P_FI;
    P_.topRightCorner(kImuDim, nf) = P_FI.transpose();
  }
  Matrix15 P_II_new = Phi * P_II * Phi.transpose() + Q;
  P_.topLeftCorner<kImuDim, kImuDim>() = 0.5 * (P_II_new + P_II_new.transpose());
}

template <typename Model>
void Ekf<Model>::storeMovedFeatures(const FeatureMove& move) {
  for (int k = 0; k < numFeatures(); ++k) tracks_[k].f = move.moved[k];
}

template <typename Model>
struct Ekf<Model>::Measurement {
  int track = 0;
  Eigen::Vector2d r;                // innovation z - h(x)
  Eigen::Matrix<double, 2, 3> H_f;  // on the feature's error
  Eigen::Matrix<double, 2, 3> H_t;  // on the attitude error (global axes only)
  Eigen::Matrix2d R;
};

/// The batch update's quantities for m measurements (2 m rows) and the state dimension N.
template <typename Model>
struct Ekf<Model>::BatchGain {
  Eigen::MatrixXd S;                     // H P H^T + R, 2m x 2m, symmetrized
  Eigen::VectorXd r;                     // the stacked innovations
  Eigen::LLT<Eigen::MatrixXd> llt;       // S = L L^T
  Eigen::MatrixXd Vt;                    // V^T = U L^-T (N x 2m; U = P H^T): K_opt = V^T L^-1
  std::vector<Eigen::Index> young_rows;  // rows of K^T that were restricted
  Eigen::MatrixXd Kt_young;              // those rows as restricted (young_rows x N)
  Eigen::MatrixXd dKt;                   // what was removed from them (young_rows x N)
};

template <typename Model>
void Ekf<Model>::update(const CameraFrame& frame, std::vector<char>* seen, FrameReport* report) {
  const auto t0 = Clock::now();
  const std::vector<Measurement> meas = gatherGatedMeasurements(frame, seen, report);
  report->used = static_cast<int>(meas.size());
  stats_.measurements_used += report->used;
  stats_.measurements_gated += report->gated;
  BatchGain gain;
  if (!meas.empty() && computeGain(meas, &gain)) {
    stats_.measurements_young += restrictYoungGain(meas, &gain);
    // K r with the gain as restricted: K's columns of mature measurements are K_opt's, so
    // K r = K_opt r_mature + K_young r_young with K_opt r_mature = V^T (L^-1 r_mature)
    // (r_mature: r with the young rows zero; the states a young measurement may not
    // correct stay exactly unchanged when all measurements are young).
    Eigen::VectorXd r_mature = gain.r;
    r_mature(gain.young_rows).setZero();
    Eigen::VectorXd dx = gain.Vt * gain.llt.matrixL().solve(r_mature);
    if (!gain.young_rows.empty()) {
      dx.noalias() += gain.Kt_young.transpose() * gain.r(gain.young_rows);
    }
    if (observer_ != nullptr) reportUpdate(meas);
    covarianceUpdate(gain);
    correctState(dx);
    ++stats_.updates;
  }
  stats_.update_seconds += secondsSince(t0);
}

template <typename Model>
std::vector<typename Ekf<Model>::Measurement> Ekf<Model>::gatherGatedMeasurements(
    const CameraFrame& frame, std::vector<char>* seen, FrameReport* report) {
  std::unordered_map<std::int64_t, int> index;
  index.reserve(tracks_.size() * 2);
  for (int k = 0; k < numFeatures(); ++k) index.emplace(tracks_[k].id, k);

  std::vector<Measurement> meas;
  meas.reserve(tracks_.size());
  for (const FeatureObservation& obs : frame.observations) {
    const auto it = index.find(obs.id);
    if (it == index.end()) continue;
    const int k = it->second;
    (*seen)[k] = 1;
    Measurement m;
    if (!measureAndGate(obs, k, &m)) {
      ++tracks_[k].rejections;
      ++report->gated;
      continue;
    }
    tracks_[k].rejections = 0;
    meas.push_back(m);
  }
  return meas;
}

template <typename Model>
bool Ekf<Model>::measureAndGate(const FeatureObservation& obs, int k, Measurement* m) const {
  m->track = k;
  Eigen::Vector2d y;
  if (!(obs.bearing(2) > 0.0) ||
      !predictMeasurement<Model>(tracks_[k].f, x_, sensors_.R_CB, &y, &m->H_f, &m->H_t)) {
    return false;
  }
  m->r = obs.normalized - y;
  m->R = normalizedNoise(obs.bearing, sensors_.bearing_sigma);
  // Per-feature chi^2 gate on S = H P H^T + R (2x2, from the blocks H touches).
  const Eigen::Index fi = kImuDim + 3 * k;
  Eigen::Matrix2d S = m->H_f * P_.block<3, 3>(fi, fi) * m->H_f.transpose() + m->R;
  if (Model::kGlobalAxes) {
    const Eigen::Matrix<double, 2, 3> HtP = m->H_t * P_.block<3, 3>(kTheta, fi);
    S += HtP * m->H_f.transpose() + m->H_f * HtP.transpose() +
         m->H_t * P_.block<3, 3>(kTheta, kTheta) * m->H_t.transpose();
  }
  const double chi2 = m->r.dot(S.ldlt().solve(m->r));
  return chi2 <= gate_threshold_;
}

template <typename Model>
bool Ekf<Model>::computeGain(const std::vector<Measurement>& meas, BatchGain* gain) const {
  // Batch update with the sparse H (each row pair touches its feature and, with global
  // axes, the attitude): U = P H^T, S = H U + R, K = U S^-1.
  const Eigen::Index N = P_.rows();
  const Eigen::Index m2 = 2 * static_cast<Eigen::Index>(meas.size());
  // U's columns, touching only H's non-zero columns of P (U is solved into V^T in place
  // below).
  Eigen::MatrixXd& U = gain->Vt;
  U.resize(N, m2);
  for (std::size_t i = 0; i < meas.size(); ++i) {
    const Measurement& m = meas[i];
    auto cols = U.middleCols<2>(2 * static_cast<Eigen::Index>(i));
    // N x 3 by 3 x 2: coefficient-based products (a blocked one would mostly pack).
    cols.noalias() = P_.middleCols<3>(kImuDim + 3 * m.track).lazyProduct(m.H_f.transpose());
    if (Model::kGlobalAxes) {
      cols.noalias() += P_.middleCols<3>(kTheta).lazyProduct(m.H_t.transpose());
    }
  }
  Eigen::MatrixXd& S = gain->S;
  Eigen::VectorXd& r = gain->r;
  S.resize(m2, m2);
  r.resize(m2);
  for (std::size_t i = 0; i < meas.size(); ++i) {
    const Measurement& m = meas[i];
    const Eigen::Index row = 2 * static_cast<Eigen::Index>(i);
    S.middleRows<2>(row).noalias() = m.H_f.lazyProduct(U.middleRows<3>(kImuDim + 3 * m.track));
    if (Model::kGlobalAxes) {
      S.middleRows<2>(row).noalias() += m.H_t.lazyProduct(U.middleRows<3>(kTheta));
    }
    r.segment<2>(row) = m.r;
  }
  for (std::size_t i = 0; i < meas.size(); ++i) {
    const Eigen::Index row = 2 * static_cast<Eigen::Index>(i);
    S.block<2, 2>(row, row) += meas[i].R;
  }
  S = (0.5 * (S + S.transpose())).eval();
  gain->llt.compute(S);
  // Cannot happen with R > 0; the update is skipped rather than corrupt P.
  if (gain->llt.info() != Eigen::Success) return false;
  // With S = L L^T: V = L^-1 U^T and K_opt^T = L^-T V; K_opt itself is not formed (only
  // the rows restrictYoungGain() needs, and K_opt r = V^T L^-1 r). V^T is solved for
  // directly, as V^T L^T = U from the right: the N right-hand sides are then contiguous
  // (solving L V = U^T in place took half as long again), and V^T is the factor that the
  // covariance update needs.
  gain->llt.matrixU().template solveInPlace<Eigen::OnTheRight>(U);
  return true;
}

template <typename Model>
std::vector<char> Ekf<Model>::youngTracks() const {
  std::vector<char> young(tracks_.size(), 0);
  for (int k = 0; k < numFeatures(); ++k) {
    const Eigen::Index fi = kImuDim + 3 * k;
    young[k] = !(inverseDistanceRelativeSigma(tracks_[k].f, P_.block<3, 3>(fi, fi)) <
                 config_.mature_ratio);
  }
  return young;
}

template <typename Model>
int Ekf<Model>::restrictYoungGain(const std::vector<Measurement>& meas, BatchGain* gain) const {
  // Young features (docs/vio.md, "How the consistency was found and fixed"): while a
  // feature's inverse distance is known to no better than mature_ratio, the Jacobians that
  // moved it (whose translation part is proportional to that inverse distance) are poor,
  // and so are the correlations they built with the IMU state. Its measurement then
  // corrects only the young features' points relative to the camera: the gain rows of the
  // IMU state and of the mature features are zeroed. In global axes a feature's error
  // moves with the attitude's (globalAttitudeJacobian(): e = G theta at a fixed point in
  // the camera frame), so holding the attitude while the camera-frame point takes its
  // optimal correction is the row K_f - G K_theta; zeroing K_theta alone would move the
  // feature as if the attitude had been corrected too (docs/vio.md "The global-axes early
  // fragility"). The covariance update is exact for the gain as restricted
  // (covarianceUpdate()), so P stays the covariance of the estimate.
  if (!(config_.mature_ratio > 0.0)) return 0;
  const std::vector<char> young = youngTracks();
  std::vector<Eigen::Index>& young_rows = gain->young_rows;
  for (std::size_t i = 0; i < meas.size(); ++i) {
    if (!young[meas[i].track]) continue;
    young_rows.push_back(2 * static_cast<Eigen::Index>(i));
    young_rows.push_back(2 * static_cast<Eigen::Index>(i) + 1);
  }
  if (young_rows.empty()) return 0;
  // The optimal gain's rows for them: row i of K_opt^T = L^-T V is (L^-1 e_i)^T V.
  const Eigen::Index ny = static_cast<Eigen::Index>(young_rows.size());
  Eigen::MatrixXd E = Eigen::MatrixXd::Zero(gain->Vt.cols(), ny);
  for (Eigen::Index j = 0; j < ny; ++j) E(young_rows[j], j) = 1.0;
  gain->llt.matrixL().solveInPlace(E);
  Eigen::MatrixXd& Kt = gain->Kt_young;
  Kt.noalias() = E.transpose() * gain->Vt.transpose();
  gain->dKt = Kt;  // the rows as they were
  for (int k = 0; k < numFeatures(); ++k) {
    auto cols = Kt.middleCols<3>(kImuDim + 3 * k);
    if (!young[k]) {
      cols.setZero();
    } else if constexpr (Model::kGlobalAxes) {
      cols -= Kt.middleCols<3>(kTheta) * globalAttitudeJacobian(tracks_[k].f, x_.R_BG).transpose();
    }
  }
  Kt.leftCols<kImuDim>().setZero();  // the whole IMU state
  gain->dKt -= Kt;                   // minus the rows as they are now
  return static_cast<int>(ny / 2);
}

template <typename Model>
void Ekf<Model>::covarianceUpdate(const BatchGain& gain) {
  // (I - K H) P (I - K H)^T + K R K^T for the gain K = K_opt - dK as restricted. With
  // K_opt S = U (U = P H^T) the terms in K_opt cancel to P - K_opt U^T, and what is left of
  // the restriction is dK S dK^T (docs/vio.md "Update"):
  //   P <- P - V^T V + dK S dK^T,   V = L^-1 U^T (K_opt U^T = U S^-1 U^T = V^T V),
  // dK non-zero in the restricted columns only, so dK S dK^T = dKt^T S_yy dKt. Both are
  // symmetric: only the lower triangle is computed (a rank-2m update, inner dimension 2m
  // instead of the Joseph form's 4m, and one of the restricted rows' size) and mirrored.
  P_.selfadjointView<Eigen::Lower>().rankUpdate(gain.Vt, -1.0);
  if (!gain.young_rows.empty()) {
    const Eigen::MatrixXd SdKt = gain.S(gain.young_rows, gain.young_rows) * gain.dKt;
    P_.triangularView<Eigen::Lower>() += gain.dKt.transpose() * SdKt;
  }
  P_.triangularView<Eigen::StrictlyUpper>() = P_.transpose();
}

template <typename Model>
void Ekf<Model>::correctState(const Eigen::VectorXd& dx) {
  // The yaw direction at the linearization point (the prior), for constrainYaw().
  Eigen::VectorXd u_prior;
  if (config_.observability_constrained) u_prior = yawDirection();
  x_ = x_.boxplus(dx.head<kImuDim>());
  for (int k = 0; k < numFeatures(); ++k) {
    tracks_[k].f = tracks_[k].f.boxplus(dx.segment<3>(kImuDim + 3 * k));
  }
  if (config_.observability_constrained) constrainYaw(u_prior);
}

template <typename Model>
Eigen::VectorXd Ekf<Model>::yawDirection() const {
  return yawNullspace<Model>(x_, tracks_, [](const Track& t) -> const Feature& { return t.f; });
}

template <typename Model>
void Ekf<Model>::constrainYaw(const Eigen::VectorXd& u_prior) {
  // The information the update added is orthogonal to u_prior (H u_prior = 0 with H at the
  // prior), but the next propagation linearizes at the corrected estimate, whose yaw
  // direction u_post differs. The next transition is therefore taken as Phi T with
  // T = I + (u_post - u_prior) w^T, w = [u_prior,theta; 0] (|u_prior,theta| = 1): T maps
  // u_prior to u_post and leaves the translation directions (w^T e_p = 0) alone, so the
  // constrained transition maps the prior's nullspace to the next prior's (the condition of
  // the observability-constrained EKF). Applied here as P <- T P T^T.
  const Eigen::VectorXd d = yawDirection() - u_prior;
  const Eigen::Vector3d w = u_prior.segment<3>(kTheta);
  const Eigen::VectorXd Pw = P_.middleCols<3>(kTheta) * w;  // P w
  const double wPw = w.dot(Pw.segment<3>(kTheta));
  // T P T^T = P + d (P w)^T + (P w) d^T + (w^T P w) d d^T, in one pass over P (the three
  // terms added in this order, column by column).
  const Eigen::VectorXd wPw_d = wPw * d;
  for (Eigen::Index j = 0; j < P_.cols(); ++j) {
    P_.col(j) = ((P_.col(j) + d * Pw(j)) + Pw * d(j)) + wPw_d * d(j);
  }
  if (observer_ != nullptr) {
    Eigen::MatrixXd T = Eigen::MatrixXd::Identity(P_.rows(), P_.cols());
    T.middleCols<3>(kTheta) += d * w.transpose();
    const std::vector<std::int64_t> ids = trackIds();
    observer_->onConstraint({T, ids});
  }
}

template <typename Model>
std::vector<std::int64_t> Ekf<Model>::trackIds() const {
  std::vector<std::int64_t> ids;
  ids.reserve(tracks_.size());
  for (const Track& t : tracks_) ids.push_back(t.id);
  return ids;
}

template <typename Model>
void Ekf<Model>::reportPropagation(const Eigen::Matrix<double, 6, kImuDim>& C,
                                   const Eigen::Matrix<double, 6, kImuDim>& B,
                                   const FeatureMove& move,
                                   const std::vector<std::int64_t>& ids_before) {
  const std::vector<Eigen::Matrix3d>& J_f = move.J_f;
  const std::vector<Eigen::Matrix<double, 3, 6>>& J_pose = move.J_pose;
  const Matrix15& Phi = interval_.Phi();
  const Matrix15& Q = interval_.Q();
  // kept[k]: the index among ids_before of the k-th feature after the move.
  std::vector<int> kept;
  for (int k = 0; k < static_cast<int>(move.keep.size()); ++k) {
    if (move.keep[k]) kept.push_back(k);
  }
  // x_j = Phi x_i + w and F_j = J_f F_i + J_pose (C x_i + B w) (flushPropagation()), so the
  // whole map has the IMU rows [Phi, 0] and feature rows [J_pose C, J_f in the feature's
  // old column], and the noise G Q G^T with G = [I; J_pose B].
  const Eigen::Index n_after = static_cast<Eigen::Index>(kept.size());
  const Eigen::Index n_before = static_cast<Eigen::Index>(ids_before.size());
  Eigen::MatrixXd Phi_full = Eigen::MatrixXd::Zero(kImuDim + 3 * n_after, kImuDim + 3 * n_before);
  Eigen::MatrixXd G(kImuDim + 3 * n_after, kImuDim);
  Phi_full.topLeftCorner<kImuDim, kImuDim>() = Phi;
  G.topRows<kImuDim>().setIdentity();
  for (Eigen::Index k = 0; k < n_after; ++k) {
    const Eigen::Index row = kImuDim + 3 * k;
    Phi_full.block<3, kImuDim>(row, 0) = J_pose[k] * C;
    Phi_full.block<3, 3>(row, kImuDim + 3 * kept[k]) = J_f[k];
    G.middleRows<3>(row) = J_pose[k] * B;
  }
  const Eigen::MatrixXd Q_full = G * Q * G.transpose();
  const std::vector<std::int64_t> ids_after = trackIds();
  const Eigen::VectorXd yaw = yawDirection();
  observer_->onPropagation({Phi_full, Q_full, ids_before, ids_after, P_, yaw});
}

template <typename Model>
void Ekf<Model>::reportUpdate(const std::vector<Measurement>& meas) {
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(2 * static_cast<Eigen::Index>(meas.size()), P_.cols());
  std::vector<std::int64_t> row_ids;
  row_ids.reserve(meas.size());
  for (std::size_t i = 0; i < meas.size(); ++i) {
    const Eigen::Index row = 2 * static_cast<Eigen::Index>(i);
    H.block<2, 3>(row, kImuDim + 3 * meas[i].track) = meas[i].H_f;
    if (Model::kGlobalAxes) H.block<2, 3>(row, kTheta) = meas[i].H_t;
    row_ids.push_back(tracks_[meas[i].track].id);
  }
  const std::vector<std::int64_t> col_ids = trackIds();
  observer_->onUpdate({H, row_ids, col_ids});
}

template <typename Model>
void Ekf<Model>::removeTracks(const std::vector<char>& keep) {
  std::vector<int> idx;
  idx.reserve(P_.rows());
  for (int i = 0; i < kImuDim; ++i) idx.push_back(i);
  std::vector<Track> kept;
  kept.reserve(tracks_.size());
  for (int k = 0; k < numFeatures(); ++k) {
    if (!keep[k]) continue;
    kept.push_back(tracks_[k]);
    for (int d = 0; d < 3; ++d) idx.push_back(kImuDim + 3 * k + d);
  }
  const int removed = numFeatures() - static_cast<int>(kept.size());
  if (removed == 0) return;
  // Marginalizing a Gaussian: drop the feature's rows and columns.
  P_ = P_(idx, idx).eval();
  tracks_.swap(kept);
  stats_.features_marginalized += removed;
}

template <typename Model>
void Ekf<Model>::addFeatures(const CameraFrame& frame, FrameReport* report) {
  const int room = config_.max_features - numFeatures();
  if (room <= 0) return;
  const Eigen::Matrix3d R_GC = x_.R_BG.transpose() * sensors_.R_CB.transpose();
  const auto featureBearing = [&](const FeatureObservation& obs) {  // in the feature's axes
    const Eigen::Vector3d u_C = obs.bearing.normalized();
    return Model::kGlobalAxes ? Eigen::Vector3d(R_GC * u_C) : u_C;
  };
  std::unordered_map<std::int64_t, int> tracked;
  for (int k = 0; k < numFeatures(); ++k) tracked.emplace(tracks_[k].id, k);
  // Candidates: new ids seen in front of the camera, nearest the image centre first (they
  // stay in view longest).
  std::vector<const FeatureObservation*> candidates;
  for (const FeatureObservation& obs : frame.observations) {
    if (tracked.count(obs.id) != 0 || !(obs.bearing(2) > 0.0)) continue;
    candidates.push_back(&obs);
  }
  std::sort(candidates.begin(), candidates.end(),
            [](const FeatureObservation* a, const FeatureObservation* b) {
              return a->bearing(2) > b->bearing(2);
            });
  if (config_.max_feature_depth) {
    // A feature whose initial estimate is already beyond the cut-off would be dropped after
    // its first update: it is not initialized (docs/vio.md "Far features").
    // An id dropped as far before is not tried again.
    const auto far = [&](const FeatureObservation* obs) {
      if (far_ids_.count(obs->id) != 0) return true;
      Eigen::Matrix3d P_ff;
      const Feature f =
          Model::initialize(featureBearing(*obs), sensors_.bearing_sigma, config_.init, &P_ff);
      if (!beyondMaxDepth(f, P_ff)) return false;
      far_ids_.insert(obs->id);
      ++stats_.features_skipped_far;
      return true;
    };
    candidates.erase(std::remove_if(candidates.begin(), candidates.end(), far), candidates.end());
  }
  const int add = std::min<int>(room, static_cast<int>(candidates.size()));
  if (add <= 0) return;
  const Eigen::Index n_old = P_.rows();
  const Eigen::Index n_new = n_old + 3 * add;
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(n_new, n_new);
  P.topLeftCorner(n_old, n_old) = P_;
  std::vector<Eigen::Matrix3d> J_new;  // d feature / d theta of the features added here
  for (int a = 0; a < add; ++a) {
    const FeatureObservation& obs = *candidates[a];
    const Eigen::Vector3d u = featureBearing(obs);
    Eigen::Matrix3d P_ff;
    Track t;
    t.id = obs.id;
    t.f = Model::initialize(u, sensors_.bearing_sigma, config_.init, &P_ff);
    tracks_.push_back(t);
    const Eigen::Index fi = n_old + 3 * a;
    P.block<3, 3>(fi, fi) = P_ff;
    if constexpr (Model::kGlobalAxes) {
      if (config_.init.quaternion_measured_bearing) {
        // In global axes the measured bearing carries the attitude error too:
        // u_G = R^_GB (I + [theta x]) u_B, so du = -[u x] R^_GB theta; the chart error across
        // u that turns the bearing by du is d = du x u (boxplus at b = 0 moves v by u x d), so
        // d = J theta with J = [u x]^2 R^_GB (globalAttitudeJacobian() at b = 0): the new
        // feature is correlated with everything the attitude is correlated with.
        const Eigen::Matrix3d J = globalAttitudeJacobian(t.f, x_.R_BG);
        const Eigen::MatrixXd cross = J * P_.topRows<3>();  // 3 x n_old
        P.block(fi, 0, 3, n_old) = cross;
        P.block(0, fi, n_old, 3) = cross.transpose();
        P.block<3, 3>(fi, fi) += J * P_.topLeftCorner<3, 3>() * J.transpose();
        J_new.push_back(J);
        for (int b = 0; b < a; ++b) {  // and with the features added before it in this image
          const Eigen::Matrix3d Pab = J * P_.topLeftCorner<3, 3>() * J_new[b].transpose();
          P.block<3, 3>(fi, n_old + 3 * b) = Pab;
          P.block<3, 3>(n_old + 3 * b, fi) = Pab.transpose();
        }
      }
    }
  }
  P_.swap(P);
  report->initialized = add;
  stats_.features_initialized += add;
}

template <typename Model>
FrameReport Ekf<Model>::processFrame(const CameraFrame& frame) {
  FrameReport report;
  flushPropagation();
  report.tracked_before = numFeatures();
  std::vector<char> seen(tracks_.size(), 0);
  update(frame, &seen, &report);
  const auto t0 = Clock::now();
  // Marginalize tracks not seen in this image (left the view) and tracks the gate
  // rejected too often (the track is probably wrong, its state is not to be trusted).
  std::vector<char> keep(tracks_.size(), 1);
  for (int k = 0; k < numFeatures(); ++k) {
    keep[k] = seen[k] && tracks_[k].rejections < config_.max_gate_rejections;
  }
  if (config_.max_feature_depth) {
    // And the tracks now held to be beyond the far-feature cut-off.
    for (int k = 0; k < numFeatures(); ++k) {
      const Eigen::Index fi = kImuDim + 3 * k;
      if (keep[k] && beyondMaxDepth(tracks_[k].f, P_.block<3, 3>(fi, fi))) {
        keep[k] = 0;
        far_ids_.insert(tracks_[k].id);
        ++report.dropped_far;
      }
    }
    stats_.features_dropped_far += report.dropped_far;
  }
  const int before = numFeatures();
  removeTracks(keep);
  report.marginalized = before - numFeatures();
  addFeatures(frame, &report);
  report.tracked_after = numFeatures();
  interval_.reset(x_);  // the interval is empty (flushed above): only its start moves
  stats_.management_seconds += secondsSince(t0);
  return report;
}

template <typename Model>
bool Ekf<Model>::beyondMaxDepth(const Feature& f, const Eigen::Matrix3d& P_ff) const {
  const Eigen::Vector3d v = f.homogeneous().template head<3>();
  const double z_C = Model::kGlobalAxes ? (sensors_.R_CB * x_.R_BG * v)(2) : v(2);
  return beyondDepth(f, P_ff, z_C, *config_.max_feature_depth, config_.max_feature_depth_sigmas);
}

template class Ekf<InverseDepthCameraModel>;
template class Ekf<QuaternionCameraModel>;
template class Ekf<QuaternionGlobalModel>;
template class Ekf<CartesianCameraModel>;

std::vector<std::string> defaultFilterNames() {
  return {InverseDepthCameraModel::name(), QuaternionCameraModel::name(),
          QuaternionGlobalModel::name()};
}

std::vector<std::string> filterNames() {
  std::vector<std::string> names = defaultFilterNames();
  names.emplace_back(CartesianCameraModel::name());
  return names;
}

std::unique_ptr<VioFilter> makeFilter(const std::string& name, const EkfConfig& config,
                                      const SensorSetup& sensors) {
  if (name == InverseDepthCameraModel::name())
    return std::make_unique<InverseDepthEkf>(config, sensors);
  if (name == QuaternionCameraModel::name())
    return std::make_unique<QuaternionCameraEkf>(config, sensors);
  if (name == QuaternionGlobalModel::name())
    return std::make_unique<QuaternionGlobalEkf>(config, sensors);
  if (name == CartesianCameraModel::name()) return std::make_unique<CartesianEkf>(config, sensors);
  std::string known;
  for (const std::string& n : filterNames()) known += (known.empty() ? "" : ", ") + n;
  throw std::invalid_argument("unknown VIO filter '" + name + "' (known: " + known + ")");
}

}  // namespace quatfeat::vio
