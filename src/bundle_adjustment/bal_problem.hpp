// A BAL (Bundle Adjustment in the Large) problem: reading and writing it (plain text or
// .bz2), a synthetic problem with far and at-infinity points, and the depth perturbation of the
// convergence experiments (docs/math.md section 9).
#pragma once

#include <cstddef>
#include <cstdint>
#include <iosfwd>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "bundle_adjustment/tangential.hpp"
#include "quatfeat/bal_camera.hpp"

namespace quatfeat::bundle_adjustment {

/// One image measurement: the pixel (origin at the image centre) of a point in a camera.
/// `y_scale` serves cameras whose two focal lengths differ (COLMAP's PINHOLE and OPENCV with
/// fx != fy, docs/colmap.md): the camera's BAL focal length is fx, y is the pixel's y divided
/// by fy / fx = y_scale, and the residual's y row is multiplied by y_scale, so that the
/// residual is the pixel error exactly. BAL files have y_scale = 1.
struct BalObservation {
  int camera = 0;
  int point = 0;
  double x = 0.0;
  double y = 0.0;
  double y_scale = 1.0;

  /// The residual, in pixels, of the projection u (pixels of focal length fx):
  /// (u_x - x, y_scale (u_y - y)).
  Eigen::Vector2d residual(const Eigen::Vector2d& u) const {
    return {u.x() - x, y_scale * (u.y() - y)};
  }
};

/// Cameras are BAL blocks [angle-axis, t, f, k1, k2] (P = R X + t, looking down -z).
/// Points are homogeneous [x y z w]: w = 1 for the points of a file, w = 0 for the
/// points at infinity of the synthetic problem.
struct BalProblem {
  std::vector<double> cameras;  // kBalCameraSize per camera
  std::vector<Eigen::Vector4d> points;
  std::vector<BalObservation> observations;
  /// Per camera, the tangential distortion of a COLMAP OPENCV camera (tangential.hpp);
  /// empty (as for every BAL file) when no camera has any.
  std::vector<Tangential> tangential;

  /// Camera i's tangential distortion (none when `tangential` is empty).
  const Tangential& tangentialOf(int i) const {
    static const Tangential kNone;
    return tangential.empty() ? kNone : tangential[static_cast<std::size_t>(i)];
  }

  int numCameras() const { return static_cast<int>(cameras.size()) / kBalCameraSize; }
  int numPoints() const { return static_cast<int>(points.size()); }
  int numObservations() const { return static_cast<int>(observations.size()); }
  double* camera(int i) { return cameras.data() + kBalCameraSize * i; }
  const double* camera(int i) const { return cameras.data() + kBalCameraSize * i; }
};

/// No limit on the size of decompressed text beyond the memory available.
inline constexpr std::size_t kNoTextLimit = static_cast<std::size_t>(-1);

/// A malformed, truncated or unreadable BAL file. what() is "<file>:<line>: <problem>"
/// (or "<file>: <problem>" when no line applies). An std::invalid_argument: bad input,
/// which the apps report with exit code 2.
class BalParseError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// Reads a BAL file; names ending in .bz2 are decompressed with libbz2 (parseBalBz2).
/// Checks the counts, that every number is finite, that every index is in range and that
/// nothing follows the last point. Throws BalParseError naming the file and line, also
/// when memory runs out.
BalProblem readBalFile(const std::string& path);

/// Parses BAL text already in memory; `name` is used in error messages. Memory stays
/// proportional to the text, whatever its header announces: storage grows as the body
/// is read, so counts larger than the text holds end in the truncation's BalParseError
/// without allocating for them.
BalProblem parseBal(const std::string& text, const std::string& name);

/// Decompresses bzip2 data held in memory. Throws BalParseError "<name>: ..." for data
/// that is not bzip2, is corrupt or truncated, or decompresses to more than
/// max_text_bytes.
std::string decompressBzip2(const std::string& compressed, const std::string& name,
                            std::size_t max_text_bytes = kNoTextLimit);

/// parseBal of the decompressed bzip2 data `compressed` (the bytes of a .bz2 file).
BalProblem parseBalBz2(const std::string& compressed, const std::string& name,
                       std::size_t max_text_bytes = kNoTextLimit);

/// How far from its first observing camera writeBal puts a point at infinity.
inline constexpr double kBalInfinityDistance = 1e10;

/// The index of every point's first observing camera (the camera of its first observation
/// in file order), -1 for a point without observations.
std::vector<int> firstObservingCameras(const BalProblem& problem);

/// The Cartesian point a BAL file holds for the homogeneous X = [x; w]: x / w when that is
/// finite; otherwise (w == 0, a point at infinity, or a w so small that x / w overflows)
/// c + kBalInfinityDistance d, with d = x / |x| (-x / |x| for w < 0) and c the centre of
/// `first_camera` (the origin when it is null). A camera that sees the direction d sees
/// that point in front of it. Throws std::invalid_argument when X is not finite or zero.
Eigen::Vector3d balFilePoint(const Eigen::Vector4d& X, const double* first_camera);

/// Writes `problem` as BAL text: observations in their order, cameras, then every point
/// as balFilePoint (with its first observing camera), every number with 17 significant
/// digits, so parseBal(text) gives back the problem bit for bit when every point has
/// w == 1. Throws std::invalid_argument when a count is zero, an index is out of range or
/// a number is not finite (a BAL file holds neither).
void writeBal(const BalProblem& problem, std::ostream& out);

/// writeBal to the file `path`, bzip2-compressed (libbz2) when the name ends in .bz2.
/// Throws std::runtime_error naming the path when it cannot be written.
void writeBalFile(const BalProblem& problem, const std::string& path);

/// The camera centre -R^T t in world coordinates.
Eigen::Vector3d cameraCentre(const double* camera);

/// True when the observation's point lies in front of its camera: BAL cameras look down
/// -z, so -P_z w > 0 with P = R x + t w (for w = 0, P_z < 0). Scale-invariant up to the
/// sign of X, the homogeneous convention of docs/math.md section 4.
bool inFront(const double* camera, const Eigen::Vector4d& X);

/// |u(X) - u_obs|^2 of observation o (pixels^2) with X in place of its point; empty when X
/// lies on the camera plane (no projection).
std::optional<double> squaredReprojectionError(const BalProblem& problem, const BalObservation& o,
                                               const Eigen::Vector4d& X);

/// The number of observations whose point is behind (or on the plane of) its camera.
int countBehindCamera(const BalProblem& problem);

/// Root-mean-square reprojection error sqrt(sum |r|^2 / N) in pixels over all
/// observations (no robust loss). Observations on a camera plane are skipped; their
/// number goes to *skipped when given.
double rmsReprojectionError(const BalProblem& problem, int* skipped = nullptr);

/// A synthetic problem: `num_cameras` cameras on an arc looking at a cloud of points at
/// 5-15 units, plus a tenth of the points far away (1e4 units) and a tenth at infinity
/// (w = 0), every point seen by every camera, pixel noise `noise_px`. The returned
/// problem is the initial guess: cameras and finite points perturbed with `seed`.
/// Throws std::invalid_argument unless num_cameras >= 2, num_points >= 10 and noise_px is
/// finite and >= 0.
BalProblem makeSyntheticProblem(int num_cameras, int num_points, double noise_px,
                                std::uint32_t seed);

/// Moves every finite point along the ray from its first observing camera's centre c to
/// about K times its distance: X' = c + s (X - c), s = K exp(0.2 n), n ~ N(0, 1) seeded.
/// Points at infinity and points with no observation stay. Throws std::invalid_argument
/// unless K is finite and > 0.
void perturbDepth(BalProblem* problem, double K, std::uint32_t seed);

}  // namespace quatfeat::bundle_adjustment
