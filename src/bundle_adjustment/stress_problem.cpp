#include "bundle_adjustment/stress_problem.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>

#include <ceres/rotation.h>

#include <Eigen/Geometry>

#include "bundle_adjustment/triangulate.hpp"
#include "quatfeat/ceres/bal_reprojection.hpp"
#include "common/rng.hpp"
#include "quatfeat/constants.hpp"

namespace quatfeat::bundle_adjustment {
namespace {

using random::RandomStream;

// The streams of one seed: each entity draws from its own, so nothing depends on the order
// in which the others are made.
enum Stream : std::uint64_t {
  kCameraStream = 1,
  kCameraStartStream = 2,
  kPointStream = 3,
  kObservationStream = 4,
  kKindStream = 5,
};

constexpr int kRigSize = 5;
constexpr StressCameraRole kRig[kRigSize] = {StressCameraRole::kForward, StressCameraRole::kForward,
                                             StressCameraRole::kLeft, StressCameraRole::kRight,
                                             StressCameraRole::kBackward};
// The path: x forward, a gentle sine in y, z up.
constexpr double kPathAmplitude = 2.0;
constexpr double kPathWavelength = 40.0;
constexpr double kNearFarDepth = 100.0;  // near below, far above (m)
constexpr double kMinDepth = 1.0;
constexpr double kMaxDepth = 1e4;
constexpr double kPrincipalMaxDepth = 100.0;
constexpr double kPrincipalMinRadius = 3.0;   // |p| = lateral / depth: ratio <= 1/3
constexpr double kPrincipalMaxRadius = 10.0;  // ratio >= 0.1
constexpr int kAttempts = 200;                // per point; principal plane for the first half
constexpr int kProgressStep = 4096;           // points between on_points calls
constexpr double kDegree = quatfeat::kPi<double> / 180.0;

[[noreturn]] void fail(const char* field, const std::string& value, const std::string& why) {
  throw std::invalid_argument(std::string("StressOptions.") + field + ": " + value + " " + why);
}

// A number as %g writes it (std::to_string would write 0.500000).
std::string str(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

void checkRange(const char* field, double v, double lo, double hi, bool open_low = false) {
  if (!std::isfinite(v)) fail(field, str(v), "is not finite");
  if (v < lo || v > hi || (open_low && v == lo)) {
    fail(field, str(v),
         "is out of range " + std::string(open_low ? "(" : "[") + str(lo) + ", " + str(hi) + "]");
  }
}

void checkRange(const char* field, int v, int lo, int hi) {
  if (v < lo || v > hi) {
    fail(field, std::to_string(v),
         "is out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
}

double logUniform(RandomStream& rng, double lo, double hi) {
  return lo * std::exp(std::log(hi / lo) * rng.uniform(0.0, 1.0));
}

int uniformIndex(RandomStream& rng, int n) {
  return std::min(n - 1, static_cast<int>(rng.uniform(0.0, 1.0) * n));
}

void setCamera(double* camera, const Eigen::Matrix3d& R_CW, const Eigen::Vector3d& centre) {
  ceres::RotationMatrixToAngleAxis(R_CW.data(), camera);
  const Eigen::Vector3d t = -R_CW * centre;
  for (int k = 0; k < 3; ++k) camera[3 + k] = t(k);
}

// A camera of the rig: its centre on the path, its optical axis along its role's direction
// turned by a few degrees, f in 500-1500 px, and small distortion on odd cameras.
void makeCamera(const StressOptions& o, int i, double* camera, StressCameraRole* role) {
  RandomStream rng(o.seed, kCameraStream, static_cast<std::uint64_t>(i));
  const int k = i % kRigSize;
  *role = kRig[k];
  const int rig = i / kRigSize;
  const double along = rig * o.wide_baseline + k * o.narrow_baseline;
  const double phase = along / kPathWavelength;
  Eigen::Vector3d centre(along, kPathAmplitude * std::sin(phase), 0.0);
  for (int a = 0; a < 3; ++a) centre(a) += 0.1 * o.narrow_baseline * rng.uniform(-1.0, 1.0);
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d heading =
      Eigen::Vector3d(1.0, kPathAmplitude / kPathWavelength * std::cos(phase), 0.0).normalized();
  const Eigen::Vector3d left = up.cross(heading);
  Eigen::Vector3d axis = heading;
  if (*role == StressCameraRole::kLeft) axis = left;
  if (*role == StressCameraRole::kRight) axis = -left;
  if (*role == StressCameraRole::kBackward) axis = -heading;
  const double yaw = 5.0 * kDegree * rng.uniform(-1.0, 1.0);
  const double pitch = 3.0 * kDegree * rng.uniform(-1.0, 1.0);
  axis = (axis + std::tan(yaw) * up.cross(axis) + std::tan(pitch) * up).normalized();
  // Camera axes in the world: +z backwards (the camera looks down -z), x to the right.
  const Eigen::Vector3d back = -axis;
  const Eigen::Vector3d x_axis = up.cross(back).normalized();
  Eigen::Matrix3d R_CW;
  R_CW.row(0) = x_axis.transpose();
  R_CW.row(1) = back.cross(x_axis).transpose();
  R_CW.row(2) = back.transpose();
  setCamera(camera, R_CW, centre);
  camera[6] = rng.uniform(500.0, 1500.0);
  const bool distorted = i % 2 == 1;
  const double k1 = rng.uniform(-0.02, 0.02);
  const double k2 = rng.uniform(-1e-4, 1e-4);
  camera[7] = distorted ? k1 : 0.0;
  camera[8] = distorted ? k2 : 0.0;
}

// The start of a camera: rotated by 0.75-1.25 times rotation_noise_deg about a random axis,
// its centre moved by a Gaussian of sigma centre_noise * wide_baseline.
void perturbCamera(const StressOptions& o, int i, double* camera) {
  RandomStream rng(o.seed, kCameraStartStream, static_cast<std::uint64_t>(i));
  const Eigen::Vector3d axis = rng.unitVector();
  const double angle = o.rotation_noise_deg * kDegree * rng.uniform(0.75, 1.25);
  const Eigen::Vector3d shift(rng.normal(), rng.normal(), rng.normal());
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(angle, axis).toRotationMatrix() * BalCamera(camera).rotation();
  const Eigen::Vector3d centre = cameraCentre(camera) + o.centre_noise * o.wide_baseline * shift;
  setCamera(camera, R, centre);
}

struct Placement {
  Eigen::Vector4d X;
  StressPointLabel label;
  std::vector<BalObservation> observations;  // noiseless, by increasing camera
};

bool insideBox(const double* u, double half_width, double half_height) {
  return std::abs(u[0]) <= half_width && std::abs(u[1]) <= half_height;
}

// One try at point j: a camera r, a pixel and a depth in it, then the cameras of the window
// around r that see the point in front and in their image (r itself in its generous bound
// for the principal-plane kind). Empty when fewer than two cameras see it.
std::optional<Placement> tryPlacing(const StressOptions& o, const BalProblem& truth, bool principal,
                                    bool at_infinity, RandomStream& rng) {
  const int r = uniformIndex(rng, truth.numCameras());
  const double* camera = truth.camera(r);
  const double half_w = 0.5 * o.image_width;
  const double half_h = 0.5 * o.image_height;
  const double bound_w = principal ? o.principal_bound * half_w : half_w;
  const double bound_h = principal ? o.principal_bound * half_h : half_h;
  const double inner = principal ? 1.0 : 0.95;
  const double ux = inner * rng.uniform(-bound_w, bound_w);
  const double uy = inner * rng.uniform(-bound_h, bound_h);
  const double depth = logUniform(rng, kMinDepth, principal ? kPrincipalMaxDepth : kMaxDepth);
  const std::optional<Eigen::Vector2d> p = undistortBal(camera, ux, uy);
  if (!p) return std::nullopt;
  const double radius = p->norm();
  if (principal && (radius < kPrincipalMinRadius || radius > kPrincipalMaxRadius)) {
    return std::nullopt;
  }
  Placement placed;
  const Eigen::Matrix3d R = BalCamera(camera).rotation();
  const Eigen::Vector3d t(camera[3], camera[4], camera[5]);
  const Eigen::Vector3d ray(p->x(), p->y(), -1.0);  // P / depth
  if (at_infinity) {
    placed.X << (R.transpose() * ray).normalized(), 0.0;
    placed.label.kind = StressPointKind::kInfinity;
  } else {
    placed.X << R.transpose() * (depth * ray - t), 1.0;
    placed.label.kind = principal               ? StressPointKind::kPrincipalPlane
                        : depth < kNearFarDepth ? StressPointKind::kNear
                                                : StressPointKind::kFar;
    placed.label.depth_ratio = radius > 0.0 ? 1.0 / radius : 0.0;
  }
  placed.label.reference_camera = r;
  const int first = std::max(0, r - o.track_window);
  const int last = std::min(truth.numCameras() - 1, r + o.track_window);
  bool seen_by_r = false;
  for (int i = first; i <= last; ++i) {
    const double* c = truth.camera(i);
    double u[2];
    if (!inFront(c, placed.X) || !balProjectHomogeneous(c, placed.X.data(), placed.X(3), u)) {
      continue;
    }
    if (!insideBox(u, i == r ? bound_w : half_w, i == r ? bound_h : half_h)) continue;
    seen_by_r = seen_by_r || i == r;
    placed.observations.push_back({i, 0, u[0], u[1]});
  }
  if (!seen_by_r || placed.observations.size() < 2) return std::nullopt;
  return placed;
}

Placement placePoint(const StressOptions& o, const BalProblem& truth, int j, StressPointKind kind) {
  RandomStream rng(o.seed, kPointStream, static_cast<std::uint64_t>(j));
  for (int attempt = 0; attempt < kAttempts; ++attempt) {
    // A principal-plane point that does not fit after half the attempts becomes a plain one.
    const bool principal = kind == StressPointKind::kPrincipalPlane && attempt < kAttempts / 2;
    std::optional<Placement> placed =
        tryPlacing(o, truth, principal, kind == StressPointKind::kInfinity, rng);
    if (placed) return *std::move(placed);
  }
  throw std::runtime_error("makeStressProblem: point " + std::to_string(j) +
                           " could not be placed where two cameras see it");
}

// The kinds of the points: exactly round(share * points) at infinity and near a principal
// plane, in a seeded random order (Fisher-Yates); the rest kNear (near or far by depth).
std::vector<StressPointKind> pointKinds(const StressOptions& o) {
  const auto n = static_cast<std::size_t>(o.points);
  const auto n_inf =
      std::min(n, static_cast<std::size_t>(std::llround(o.infinity_share * o.points)));
  const auto n_pp =
      std::min(n - n_inf, static_cast<std::size_t>(std::llround(o.principal_share * o.points)));
  std::vector<StressPointKind> kinds(n, StressPointKind::kNear);
  std::fill_n(kinds.begin(), n_inf, StressPointKind::kInfinity);
  std::fill_n(kinds.begin() + static_cast<std::ptrdiff_t>(n_inf), n_pp,
              StressPointKind::kPrincipalPlane);
  RandomStream rng(o.seed, kKindStream, 0);
  for (std::size_t i = n; i > 1; --i) {
    const auto k = static_cast<std::size_t>(uniformIndex(rng, static_cast<int>(i)));
    std::swap(kinds[i - 1], kinds[k]);
  }
  return kinds;
}

}  // namespace

const char* toString(StressPointKind kind) {
  switch (kind) {
    case StressPointKind::kNear:
      return "near";
    case StressPointKind::kFar:
      return "far";
    case StressPointKind::kInfinity:
      return "infinity";
    case StressPointKind::kPrincipalPlane:
      return "principal_plane";
  }
  return "?";
}

const char* toString(StressCameraRole role) {
  switch (role) {
    case StressCameraRole::kForward:
      return "forward";
    case StressCameraRole::kLeft:
      return "left";
    case StressCameraRole::kRight:
      return "right";
    case StressCameraRole::kBackward:
      return "backward";
  }
  return "?";
}

void validate(const StressOptions& o) {
  checkRange("cameras", o.cameras, 2, kStressMaxCameras);
  checkRange("points", o.points, 1, kStressMaxPoints);
  checkRange("outlier_fraction", o.outlier_fraction, 0.0, 0.5);
  checkRange("noise_px", o.noise_px, 0.0, 100.0);
  checkRange("infinity_share", o.infinity_share, 0.0, 1.0);
  checkRange("principal_share", o.principal_share, 0.0, 1.0);
  if (o.infinity_share + o.principal_share > 1.0) {
    fail("principal_share", str(o.principal_share),
         "plus infinity_share " + str(o.infinity_share) + " is more than 1");
  }
  checkRange("track_window", o.track_window, 1, kStressMaxCameras);
  checkRange("wide_baseline", o.wide_baseline, 0.0, 1e3, true);
  checkRange("narrow_baseline", o.narrow_baseline, 0.0, 1e3, true);
  checkRange("rotation_noise_deg", o.rotation_noise_deg, 0.0, 10.0);
  checkRange("centre_noise", o.centre_noise, 0.0, 1.0);
  checkRange("image_width", o.image_width, 16, 100000);
  checkRange("image_height", o.image_height, 16, 100000);
  checkRange("principal_bound", o.principal_bound, 3.0, 1e3);
  const double most = static_cast<double>(o.points) *
                      std::min(o.cameras, 2 * std::min(o.track_window, o.cameras) + 1);
  if (most > kStressMaxObservations) {
    fail("points", std::to_string(o.points),
         "with " + std::to_string(o.cameras) + " cameras and track_window " +
             std::to_string(o.track_window) + " could make " + str(most) +
             " observations, more than the 5e7 allowed");
  }
}

StressProblem makeStressProblem(const StressOptions& o, const std::function<void(int)>& on_points) {
  validate(o);
  StressProblem s;
  BalProblem& truth = s.truth;
  truth.cameras.resize(static_cast<std::size_t>(o.cameras) * kBalCameraSize);
  s.camera_roles.resize(static_cast<std::size_t>(o.cameras));
  for (int i = 0; i < o.cameras; ++i) {
    makeCamera(o, i, truth.camera(i), &s.camera_roles[static_cast<std::size_t>(i)]);
  }

  // The points and their noiseless observations, point by point; the noisy ones beside.
  const std::vector<StressPointKind> kinds = pointKinds(o);
  BalProblem& start = s.start;
  start.cameras = truth.cameras;
  for (int i = 1; i < o.cameras; ++i) perturbCamera(o, i, start.camera(i));
  truth.points.resize(kinds.size());
  start.points.resize(kinds.size());
  s.labels.resize(kinds.size());
  std::vector<std::size_t> begin(kinds.size() + 1, 0);
  const double half_w = 0.5 * o.image_width;
  const double half_h = 0.5 * o.image_height;
  for (int j = 0; j < o.points; ++j) {
    const auto uj = static_cast<std::size_t>(j);
    Placement placed = placePoint(o, truth, j, kinds[uj]);
    truth.points[uj] = placed.X;
    StressPointLabel& label = s.labels[uj];
    label = placed.label;
    label.observations = static_cast<int>(placed.observations.size());
    begin[uj] = truth.observations.size();
    RandomStream rng(o.seed, kObservationStream, uj);
    for (BalObservation obs : placed.observations) {
      obs.point = j;
      truth.observations.push_back(obs);
      const bool outlier = rng.uniform() <= o.outlier_fraction;
      const double ox = rng.uniform(-half_w, half_w);
      const double oy = rng.uniform(-half_h, half_h);
      const double nx = rng.normal();
      const double ny = rng.normal();
      s.outlier.push_back(outlier);
      label.outliers += outlier ? 1 : 0;
      start.observations.push_back(outlier ? BalObservation{obs.camera, j, ox, oy}
                                           : BalObservation{obs.camera, j, obs.x + o.noise_px * nx,
                                                            obs.y + o.noise_px * ny});
    }
    if (on_points && ((j + 1) % kProgressStep == 0 || j + 1 == o.points)) {
      on_points(j % kProgressStep + 1);
    }
  }
  begin[kinds.size()] = truth.observations.size();

  // The start points: linear triangulation from the perturbed cameras, on the side of the
  // first observing camera that it looks at; where that fails (a finite point behind that
  // camera: rays that diverge), the point at infinity along the mean observed ray, as a
  // pipeline with homogeneous points would start it (nothing of the truth).
  std::vector<int> track;
  for (std::size_t j = 0; j < kinds.size(); ++j) {
    track.resize(begin[j + 1] - begin[j]);
    std::iota(track.begin(), track.end(), static_cast<int>(begin[j]));
    const int first = start.observations[begin[j]].camera;
    const double* first_camera = start.camera(first);
    const Eigen::Vector3d axis = -BalCamera(first_camera).rotation().row(2).transpose();
    const std::optional<Eigen::Vector4d> X =
        triangulateBal(start, track, first, Eigen::Vector4d(axis.x(), axis.y(), axis.z(), 0.0));
    s.labels[j].triangulated = X.has_value();
    const std::optional<Eigen::Vector4d> far = X ? X : directionAtInfinity(start, track);
    const Eigen::Vector4d guess = far ? *far : Eigen::Vector4d(axis.x(), axis.y(), axis.z(), 0.0);
    start.points[j] = balFilePoint(guess, first_camera).homogeneous();
    for (const int k : track) {
      const BalObservation& obs = start.observations[static_cast<std::size_t>(k)];
      if (!inFront(start.camera(obs.camera), start.points[j])) s.labels[j].starts_behind = true;
    }
  }

  // Observations sorted by camera, then point, as BAL files have them.
  std::vector<std::size_t> order(truth.observations.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&truth](std::size_t a, std::size_t b) {
    const BalObservation& x = truth.observations[a];
    const BalObservation& y = truth.observations[b];
    return x.camera != y.camera ? x.camera < y.camera : x.point < y.point;
  });
  std::vector<BalObservation> sorted_truth, sorted_start;
  std::vector<bool> sorted_outlier;
  sorted_truth.reserve(order.size());
  sorted_start.reserve(order.size());
  sorted_outlier.reserve(order.size());
  for (const std::size_t k : order) {
    sorted_truth.push_back(truth.observations[k]);
    sorted_start.push_back(start.observations[k]);
    sorted_outlier.push_back(s.outlier[k]);
  }
  truth.observations = std::move(sorted_truth);
  start.observations = std::move(sorted_start);
  s.outlier = std::move(sorted_outlier);
  return s;
}

StressSummary summarize(const StressProblem& problem) {
  StressSummary sum;
  for (const StressPointLabel& l : problem.labels) {
    const auto k = static_cast<std::size_t>(l.kind);
    ++sum.points[k];
    sum.observations[k] += l.observations;
    sum.outliers[k] += l.outliers;
    sum.points_starting_behind += l.starts_behind ? 1 : 0;
    sum.points_not_triangulated += l.triangulated ? 0 : 1;
  }
  for (const StressCameraRole r : problem.camera_roles) ++sum.cameras[static_cast<std::size_t>(r)];
  sum.behind_camera_start = countBehindCamera(problem.start);
  sum.start_rms_px = rmsReprojectionError(problem.start);
  std::vector<double> errors;
  errors.reserve(problem.start.observations.size());
  for (const BalObservation& o : problem.start.observations) {
    const Eigen::Vector4d& X = problem.start.points[static_cast<std::size_t>(o.point)];
    double u[2];
    errors.push_back(balProjectHomogeneous(problem.start.camera(o.camera), X.data(), X(3), u)
                         ? o.residual(Eigen::Vector2d(u[0], u[1])).norm()
                         : std::numeric_limits<double>::infinity());
  }
  if (!errors.empty()) {
    const auto middle = errors.begin() + static_cast<std::ptrdiff_t>(errors.size() / 2);
    std::nth_element(errors.begin(), middle, errors.end());
    sum.start_median_px = *middle;
  }
  return sum;
}

}  // namespace quatfeat::bundle_adjustment
