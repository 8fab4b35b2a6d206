// The structure-first pass of the bundle adjuster: every point re-triangulated from its
// observations with the cameras held (linear, homogeneous, so far points and points at
// infinity come out as they are), swept in depth, refined on its own, and kept when it ranks
// above the start (in front of more of its cameras, then a lower cost).
#pragma once

#include <optional>
#include <vector>

#include <Eigen/Core>

#include <ceres/loss_function.h>

#include "bundle_adjustment/bal_problem.hpp"

namespace quatfeat::bundle_adjustment {

/// The normalized image point p (p = -P/P_z) of a BAL pixel u: BalCamera::undistort.
std::optional<Eigen::Vector2d> undistortBal(const double* camera, double u_x, double u_y);

/// The normalized image points p other than undistortBal's that the radial BAL model maps to
/// the pixel of observation k (an index into problem.observations), into *out: u = f d(r) p,
/// d(r) = 1 + k1 r^2 + k2 r^4, r = |p|. Every root r > 0 of g(r) = r d(r) = +-|u| / f gives
/// p = +-(u / f) r / |u / f|; undistortBal returns the smallest root of the + branch, before the
/// first fold of g. Beyond that fold the polynomial turns back (g' = 1 + 3 k1 r^2 + 5 k2 r^4
/// changes sign), and a camera can see a point far off its axis, near its principal plane, at
/// the pixel of a point near its centre. Roots up to r = 100 (89.4 degrees off the axis; the
/// BAL samples' folds lie near 1000, the generated scenes' at 3-30); g is monotone between
/// the roots of g' (a quadratic in r^2), and each piece is bracketed and bisected. None for a
/// camera without radial distortion or with tangential distortion (problem.tangentialOf).
void foldedPoints(const BalProblem& problem, int k, std::vector<Eigen::Vector2d>* out);

/// The homogeneous point X (unit norm) that best satisfies p_k P_z + P_xy = 0,
/// P = R x + t w, for the observations `observations` (indices into problem.observations,
/// at least two, all of one point): the right singular vector of the smallest singular value
/// of the 2n x 4 system. Its sign is chosen so that X lies on the same side of camera
/// `side_camera` as `side_of` (a point at infinity takes the side of its direction). Empty
/// when fewer than two observations undistort, or the system is degenerate.
std::optional<Eigen::Vector4d> triangulateBal(const BalProblem& problem,
                                              const std::vector<int>& observations, int side_camera,
                                              const Eigen::Vector4d& side_of);

/// The point at infinity [d; 0] along the mean of the unit world rays of `observations`
/// (one point's): the start of a point too far for its cameras' errors to triangulate.
/// Empty when no observation undistorts or the rays cancel.
std::optional<Eigen::Vector4d> directionAtInfinity(const BalProblem& problem,
                                                   const std::vector<int>& observations);

/// The structure-first pass (docs/cheirality.md section 6), for every point with two or
/// more observations, the cameras held. Candidates: the triangulated point, the points at
/// infinity along the mean ray (directionAtInfinity) and along every ray the observations'
/// cameras map to their pixels (the undistorted ray and the foldedPoints rays), and points
/// along the undistorted rays of up to three observations (first, middle, last) and along
/// every folded ray at depths b 10^(i/4), i = -8 .. 20, b the widest distance from that
/// observation's camera to another observing camera's (a coarse search
/// over the depth that a far point's DLT cannot make). A candidate is discarded when it
/// would put the point behind a camera that observes it in front at the start (it may bring
/// it in front of one it was behind), or a finite point nearer to the centre of one of its
/// cameras than 1% of the widest distance from its first camera to another (the refinement
/// and polishPoints keep that bound too: on a camera's centre a point fits an outlier pixel of
/// that camera exactly, and the solve's Jacobian there freezes the camera). Positions rank by the
/// number of the point's observations that have it behind their camera (with `bring_in_front`;
/// otherwise not at all), then by the cost 0.5 sum rho(|r|^2) (rho the `loss`, or none). The three
/// best of the start, the triangulation, infinity and each sweep depth that ranks above both its
/// neighbours are refined by Levenberg-Marquardt on the point alone (no step turning a
/// camera behind that has the point in front), and the best result replaces the start when
/// it ranks above it beyond rounding; a refined result that ranks no worse at infinity in its
/// direction is put there. With `at_infinity` false (a point model that cannot hold w = 0,
/// as Cartesian points) neither infinity nor the refinement is tried. `threads` workers
/// share the points (the result does not depend on it). Returns the number of points
/// replaced.
int retriangulatePoints(BalProblem* problem, const ceres::LossFunction* loss = nullptr,
                        bool at_infinity = true, bool bring_in_front = true, int threads = 1);

/// The repair round's point step (docs/cheirality.md section 6): every point with two or
/// more observations refined from where it is, the cameras held, as the structure-first pass
/// refines a basin (no step turning a camera behind that has the point in front; put at
/// infinity when that ranks as well), and moved when that ranks above its position beyond
/// rounding. A joint solve ends where the whole cost stops falling; a point the trust region
/// let wander into a slope of its own cost is left there, which this finds. Returns the
/// cost 0.5 sum rho(|r|^2) it removed and, in *moved, the number of points moved.
double polishPoints(BalProblem* problem, const ceres::LossFunction* loss, bool bring_in_front,
                    int threads, int* moved = nullptr);

}  // namespace quatfeat::bundle_adjustment
