// Hard synthetic bundle-adjustment problems for stress tests (docs/bundle_adjustment.md,
// "Stress problems"): a rig of forward-, sideways- and backward-looking cameras moving
// forward with wide and narrow baselines, points from 1 m to 10 km, at infinity and near
// the principal plane of a camera that observes them, pixel noise and outliers, and a start
// made the way a real pipeline makes one (perturbed cameras, linearly triangulated points).
// Everything is drawn from counter-based streams (common/rng.hpp), so a seed gives
// the same problem whatever the order of the work.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "bundle_adjustment/bal_problem.hpp"

namespace quatfeat::bundle_adjustment {

/// The bounds the options are checked against.
inline constexpr int kStressMaxCameras = 10000;
inline constexpr int kStressMaxPoints = 5000000;
inline constexpr double kStressMaxObservations = 5e7;

/// What the generator makes; the defaults make a small hard problem in well under a second.
struct StressOptions {
  int cameras = 60;                // [2, 10000]; rigs of 5 (forward, forward, left, right, back)
  int points = 3000;               // [1, 5e6]
  double outlier_fraction = 0.02;  // [0, 0.5]: observations replaced by a uniform pixel
  double noise_px = 0.5;           // [0, 100]: Gaussian pixel noise sigma of the inliers
  double infinity_share = 0.1;     // [0, 1]: points exactly at infinity (w = 0)
  double principal_share = 0.1;    // [0, 1]: points near a principal plane; the two sum <= 1
  int track_window = 25;           // [1, 10000]: a point is looked for in cameras r-W .. r+W
  std::uint64_t seed = 1;
  double wide_baseline = 1.5;       // (0, 1e3] m: between the rigs along the path
  double narrow_baseline = 0.03;    // (0, 1e3] m: between the cameras of a rig
  double rotation_noise_deg = 0.4;  // [0, 10]: start rotation error (0.75-1.25 times it)
  double centre_noise = 0.02;       // [0, 1]: start centre error sigma / wide_baseline
  int image_width = 1280;           // [16, 1e5] px
  int image_height = 960;           // [16, 1e5] px
  double principal_bound = 10.0;    // [3, 1e3]: the near-principal-plane observation lies in
                                    // this many times the image (the "generous bound")
};

/// Throws std::invalid_argument "StressOptions.<field>: <value> ..." for a field that is
/// not finite or out of its range, or when points * min(cameras, 2 track_window + 1)
/// (the most observations the problem can have) exceeds kStressMaxObservations.
void validate(const StressOptions& options);

/// A point's kind. Near and far are points at a depth log-uniform in 1 m .. 10 km in the
/// camera they were placed for (near below 100 m); kPrincipalPlane points have
/// depth / lateral distance in 0.1 .. 1/3 in that camera.
enum class StressPointKind { kNear, kFar, kInfinity, kPrincipalPlane };
const char* toString(StressPointKind kind);

/// The role of a camera in its rig.
enum class StressCameraRole { kForward, kLeft, kRight, kBackward };
const char* toString(StressCameraRole role);

struct StressPointLabel {
  StressPointKind kind = StressPointKind::kNear;
  int reference_camera = 0;  // the camera the point was placed for
  double depth_ratio = 0.0;  // |depth| / |lateral| there (0 for points at infinity)
  int observations = 0;
  int outliers = 0;            // of its observations
  bool triangulated = false;   // false: the start is at infinity along the mean observed ray
  bool starts_behind = false;  // the start is behind one of its observing cameras
};

struct StressProblem {
  /// The start: perturbed cameras (camera 0 excepted: the gauge), triangulated points
  /// (all w = 1, points at infinity made finite as a BAL file holds them, balFilePoint)
  /// and the noisy observations with their outliers, sorted by camera then point.
  BalProblem start;
  /// The ground truth: cameras, points (w = 0 for the points at infinity) and the
  /// noiseless pixels, observation k of it being observation k of the start.
  BalProblem truth;
  std::vector<StressPointLabel> labels;        // per point
  std::vector<StressCameraRole> camera_roles;  // per camera
  std::vector<bool> outlier;                   // per observation
};

/// Makes the problem (see docs/bundle_adjustment.md). on_points (when given) is called with
/// the number of points placed since its last call, every few thousand points. Throws what
/// validate() throws, and std::runtime_error in the (not observed) case that a point cannot
/// be placed where two cameras see it.
StressProblem makeStressProblem(const StressOptions& options,
                                const std::function<void(int)>& on_points = {});

/// The counts the app prints and writes.
struct StressSummary {
  int points[4] = {0, 0, 0, 0};        // by StressPointKind
  int observations[4] = {0, 0, 0, 0};  // by the kind of their point
  int outliers[4] = {0, 0, 0, 0};
  int cameras[4] = {0, 0, 0, 0};  // by StressCameraRole
  int behind_camera_start = 0;    // observations whose start point is behind
  int points_starting_behind = 0;
  int points_not_triangulated = 0;
  double start_rms_px = 0.0;     // reprojection error of the start: RMS (points that
  double start_median_px = 0.0;  // crossed a camera plane dominate it) and median
};
StressSummary summarize(const StressProblem& problem);

}  // namespace quatfeat::bundle_adjustment
