#include "vio/observability.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <unordered_map>

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <Eigen/SVD>

namespace quatfeat::vio {

RankResult numericalRank(const Eigen::MatrixXd& A, double threshold) {
  if (A.rows() < 1 || A.cols() < 1 || !A.allFinite()) {
    throw std::invalid_argument("numericalRank: the matrix must be non-empty and finite");
  }
  if (!(threshold > 0.0 && threshold < 1.0)) {
    throw std::invalid_argument("numericalRank: the threshold must be in (0, 1)");
  }
  const Eigen::BDCSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  const Eigen::VectorXd& s = svd.singularValues();
  RankResult r;
  r.V = svd.matrixV();
  r.relative_singular = Eigen::VectorXd::Zero(A.cols());
  const double s_max = s.size() > 0 ? s(0) : 0.0;
  if (s_max > 0.0) r.relative_singular.head(s.size()) = s / s_max;
  r.rank = static_cast<int>((r.relative_singular.array() > threshold).count());
  r.nullspace_dim = static_cast<int>(A.cols()) - r.rank;
  return r;
}

NullspaceAlignment nullspaceAlignment(const Eigen::MatrixXd& A, const RankResult& svd,
                                      const Eigen::MatrixXd& N) {
  const Eigen::Index d = N.cols();
  if (N.rows() != A.cols() || d < 1 || d > A.cols() || svd.V.cols() != A.cols()) {
    throw std::invalid_argument("nullspaceAlignment: N must have A's columns as rows");
  }
  NullspaceAlignment out;
  // Orthonormal bases of both spans; the cosines of the principal angles are the singular
  // values of Q_N^T V_small (descending, so the angles come out ascending).
  const Eigen::MatrixXd Q_N = Eigen::HouseholderQR<Eigen::MatrixXd>(N).householderQ() *
                              Eigen::MatrixXd::Identity(N.rows(), d);
  // The numerical nullspace when it has at least d dimensions (then the angles say whether
  // span(N) lies in it), else the d weakest directions.
  const Eigen::MatrixXd V_small = svd.V.rightCols(std::max<Eigen::Index>(d, svd.nullspace_dim));
  const Eigen::VectorXd cosines =
      Eigen::JacobiSVD<Eigen::MatrixXd>(Q_N.transpose() * V_small).singularValues();
  out.principal_angles.resize(d);
  for (Eigen::Index i = 0; i < d; ++i) {
    out.principal_angles(i) = std::acos(std::clamp(cosines(i), -1.0, 1.0));
  }
  const double s_max = Eigen::JacobiSVD<Eigen::MatrixXd>(A).singularValues()(0);
  out.residual.resize(d);
  for (Eigen::Index j = 0; j < d; ++j) {
    const double denom = s_max * N.col(j).norm();
    out.residual(j) =
        denom > 0.0 ? (A * N.col(j)).norm() / denom : std::numeric_limits<double>::quiet_NaN();
  }
  return out;
}

ObservabilityRecorder::ObservabilityRecorder(int window, double threshold)
    : window_(window), threshold_(threshold) {
  if (window < 1) throw std::invalid_argument("observability: the window must be >= 1 image");
  if (!(threshold > 0.0 && threshold < 1.0)) {
    throw std::invalid_argument("observability: the rank threshold must be in (0, 1)");
  }
}

std::vector<Eigen::Index> ObservabilityRecorder::select(const std::vector<std::int64_t>& ids) {
  std::unordered_map<std::int64_t, Eigen::Index> position;
  position.reserve(ids.size() * 2);
  for (std::size_t i = 0; i < ids.size(); ++i) {
    position.emplace(ids[i], static_cast<Eigen::Index>(i));
  }
  std::vector<Eigen::Index> rows, state;
  for (Eigen::Index i = 0; i < kImuDim; ++i) {
    rows.push_back(i);
    state.push_back(i);
  }
  std::vector<std::int64_t> ids_kept;
  std::vector<int> column_kept;
  for (std::size_t k = 0; k < ids_.size(); ++k) {
    const auto it = position.find(ids_[k]);
    if (it == position.end()) continue;  // dropped: no rows from now on
    ids_kept.push_back(ids_[k]);
    column_kept.push_back(column_of_[k]);
    for (Eigen::Index d = 0; d < 3; ++d) {
      rows.push_back(kImuDim + 3 * static_cast<Eigen::Index>(k) + d);
      state.push_back(kImuDim + 3 * it->second + d);
    }
  }
  if (ids_kept.size() != ids_.size()) {
    Phi_k_ = Phi_k_(rows, Eigen::all).eval();
    ids_.swap(ids_kept);
    column_of_.swap(column_kept);
  }
  return state;
}

void ObservabilityRecorder::start(const Propagation& p) {
  active_ = true;
  images_ = 1;
  t0_ = std::numeric_limits<double>::quiet_NaN();
  ids_ = p.ids_after;
  column_of_.resize(ids_.size());
  for (std::size_t k = 0; k < ids_.size(); ++k) column_of_[k] = static_cast<int>(k);
  const Eigen::Index n = p.P_after.rows();
  Phi_k_ = Eigen::MatrixXd::Identity(n, n);
  rows_.clear();
  measured_.assign(ids_.size(), 0);
  row_feature_.clear();
  scale_ = p.P_after.diagonal().cwiseMax(0.0).cwiseSqrt();
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!(std::isfinite(scale_(i)) && scale_(i) > 0.0)) scale_(i) = 1.0;
  }
  N_ = Eigen::MatrixXd::Zero(n, 4);
  N_.block<3, 3>(kPos, 0).setIdentity();
  N_.col(3) = p.yaw;
}

void ObservabilityRecorder::onPropagation(const Propagation& p) {
  // The information along the yaw direction at the prior, u^T P^-1 u, as a sigma.
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(p.P_after);
  const double info = ldlt.info() == Eigen::Success ? p.yaw.dot(ldlt.solve(p.yaw)) : 0.0;
  yaw_information_sigma_.push_back(info > 0.0 ? 1.0 / std::sqrt(info)
                                              : std::numeric_limits<double>::quiet_NaN());
  if (active_ && images_ >= window_) finish();
  if (!active_) {
    start(p);
    return;
  }
  const std::vector<Eigen::Index> from = select(p.ids_before);
  // Rows of the features that were moved (all but those that could not be represented).
  std::unordered_map<std::int64_t, Eigen::Index> after;
  for (std::size_t i = 0; i < p.ids_after.size(); ++i) {
    after.emplace(p.ids_after[i], static_cast<Eigen::Index>(i));
  }
  std::vector<Eigen::Index> to;
  for (Eigen::Index i = 0; i < kImuDim; ++i) to.push_back(i);
  std::vector<std::int64_t> ids_kept;
  std::vector<int> column_kept;
  for (std::size_t k = 0; k < ids_.size(); ++k) {
    const auto it = after.find(ids_[k]);
    if (it == after.end()) continue;
    ids_kept.push_back(ids_[k]);
    column_kept.push_back(column_of_[k]);
    for (Eigen::Index d = 0; d < 3; ++d) to.push_back(kImuDim + 3 * it->second + d);
  }
  // A feature's rows of Phi touch only the IMU and its own columns, so the restriction to
  // the window's features is exact.
  Phi_k_ = (p.Phi(to, from) * Phi_k_).eval();
  ids_.swap(ids_kept);
  column_of_.swap(column_kept);
  ++images_;
}

void ObservabilityRecorder::onUpdate(const Update& u) {
  if (!active_) return;
  const std::vector<Eigen::Index> cols = select(u.col_ids);
  std::unordered_map<std::int64_t, std::size_t> in_window;
  for (std::size_t k = 0; k < ids_.size(); ++k) in_window.emplace(ids_[k], k);
  std::vector<Eigen::Index> rows;
  for (std::size_t i = 0; i < u.row_ids.size(); ++i) {
    const auto it = in_window.find(u.row_ids[i]);
    if (it == in_window.end()) continue;  // added after k0: no columns
    const int f = column_of_[it->second];
    ++measured_[static_cast<std::size_t>(f)];
    row_feature_.push_back(f);
    rows.push_back(2 * static_cast<Eigen::Index>(i));
    rows.push_back(2 * static_cast<Eigen::Index>(i) + 1);
  }
  if (rows.empty()) return;
  rows_.push_back(u.H(rows, cols) * Phi_k_);
}

void ObservabilityRecorder::onConstraint(const Constraint& c) {
  if (!active_) return;
  const std::vector<Eigen::Index> idx = select(c.ids);
  Phi_k_ = (c.T(idx, idx) * Phi_k_).eval();
}

void ObservabilityRecorder::setTime(double t) {
  if (active_ && std::isnan(t0_)) t0_ = t;
}

void ObservabilityRecorder::finishRun() {
  if (active_ && images_ >= window_) finish();
  active_ = false;
}

Eigen::MatrixXd ObservabilityRecorder::currentO() const {
  Eigen::Index n = 0;
  for (const Eigen::MatrixXd& r : rows_) n += r.rows();
  Eigen::MatrixXd O(n, Phi_k_.cols());
  Eigen::Index row = 0;
  for (const Eigen::MatrixXd& r : rows_) {
    O.middleRows(row, r.rows()) = r;
    row += r.rows();
  }
  return O;
}

void ObservabilityRecorder::finish() {
  active_ = false;
  // The columns: the IMU error and the features measured in at least two images of the
  // window (with one bearing a feature's distance is unobservable, with none all of it;
  // those would add 1 or 3 nullspace dimensions that say nothing about the filter).
  std::vector<Eigen::Index> cols;
  for (Eigen::Index i = 0; i < kImuDim; ++i) cols.push_back(i);
  int left_out = 0;
  for (std::size_t f = 0; f < measured_.size(); ++f) {
    if (measured_[f] < 2) {
      ++left_out;
      continue;
    }
    for (Eigen::Index d = 0; d < 3; ++d) {
      cols.push_back(kImuDim + 3 * static_cast<Eigen::Index>(f) + d);
    }
  }
  // And their rows: a left-out feature's measurement sees its own columns.
  std::vector<Eigen::Index> rows;
  for (std::size_t i = 0; i < row_feature_.size(); ++i) {
    if (measured_[static_cast<std::size_t>(row_feature_[i])] < 2) continue;
    rows.push_back(2 * static_cast<Eigen::Index>(i));
    rows.push_back(2 * static_cast<Eigen::Index>(i) + 1);
  }
  const Eigen::MatrixXd O = currentO()(rows, cols);
  if (O.rows() == 0 || !O.allFinite() || !N_.allFinite()) {
    ++skipped_;
    return;
  }
  // Columns in units of their prior 1 sigma: O D with D = diag(sigma), and N in the same
  // coordinates, D^-1 N (so that O N is unchanged).
  const Eigen::VectorXd scale = scale_(cols);
  const Eigen::MatrixXd Os = O * scale.asDiagonal();
  const Eigen::MatrixXd Ns = scale.cwiseInverse().asDiagonal() * N_(cols, Eigen::all);
  const RankResult r = numericalRank(Os, threshold_);
  const NullspaceAlignment a = nullspaceAlignment(Os, r, Ns);
  ObservabilityWindow w;
  w.t0 = t0_;
  w.images = images_;
  w.rows = static_cast<int>(O.rows());
  w.columns = static_cast<int>(O.cols());
  w.features = static_cast<int>(measured_.size()) - left_out;
  w.features_left_out = left_out;
  w.rank = r.rank;
  w.nullspace_dim = r.nullspace_dim;
  const Eigen::Index m = std::min<Eigen::Index>(8, r.relative_singular.size());
  for (Eigen::Index i = 0; i < m; ++i) {
    w.smallest_singular.push_back(r.relative_singular(r.relative_singular.size() - 1 - i));
  }
  w.max_principal_angle = a.principal_angles.maxCoeff();
  for (int j = 0; j < 4; ++j) w.residual[static_cast<std::size_t>(j)] = a.residual(j);
  windows_.push_back(w);
}

UnobservableSample unobservableSample(const EvalSample& sample, const ImuState& x,
                                      const Matrix15& P) {
  UnobservableSample u;
  u.t = sample.t;
  const Eigen::Vector3d w = x.R_BG * Eigen::Vector3d::UnitZ();
  u.yaw_sigma = std::sqrt(std::max(0.0, w.dot(P.block<3, 3>(kTheta, kTheta) * w)));
  u.yaw_error = w.dot(sample.theta_err);
  u.position_sigma = std::sqrt(std::max(0.0, P.block<3, 3>(kPos, kPos).trace() / 3.0));
  return u;
}

ObservabilityResult analyseFlight(const SimRun& run, const std::string& name,
                                  const EkfConfig& config, std::uint64_t init_seed, int window,
                                  double threshold) {
  ObservabilityRecorder recorder(window, threshold);
  ObservabilityResult result;
  result.filter = name;
  result.linearization = linearizationName(config.observability_constrained);
  RunOptions options;
  options.init_seed = init_seed;
  options.observer = &recorder;
  options.on_frame = [&](const EvalSample& s, const ImuState& x, const Matrix15& P) {
    recorder.setTime(s.t);
    result.samples.push_back(unobservableSample(s, x, P));
  };
  runFilter(run, name, config, options);
  recorder.finishRun();
  result.windows = recorder.windows();
  result.skipped_windows = recorder.skippedWindows();
  // One propagation before every image but the first.
  const std::vector<double>& info = recorder.yawInformationSigma();
  if (info.size() + 1 == result.samples.size()) {
    for (std::size_t i = 0; i < info.size(); ++i)
      result.samples[i + 1].yaw_information_sigma = info[i];
  }
  return result;
}

}  // namespace quatfeat::vio
