// A COLMAP model as a BalProblem and back, for the bundle adjuster (docs/colmap.md).
//
// COLMAP's cameras look down +z: x = P_xy / P_z with P = R X + t, pixels
// u = f d(|x|^2) x + c. BAL's look down -z with the image y axis up: p = -P'_xy / P'_z and
// pixels f d(|p|^2) p about the image centre. With P' = F P, F = diag(1, -1, -1) (a rotation
// by pi about x), p = (x_1, -x_2), so a COLMAP image is the BAL camera [R' = F R, t' = F t]
// with the observation (u - c_x, -(v - c_y)), exactly, for the camera models whose
// distortion is BAL's radial d = 1 + k1 r^2 + k2 r^4: SIMPLE_PINHOLE (k1 = k2 = 0),
// SIMPLE_RADIAL (k2 = 0), RADIAL, and PINHOLE with fx == fy. PINHOLE and OPENCV with fx != fy
// are the BAL camera with f = fx whose observations carry y_scale = fy / fx (BalObservation):
// y divided by it, the residual's y row multiplied by it, so the residual is still the pixel
// error. OPENCV's tangential terms are BalProblem::tangential (tangential.hpp). The principal
// point is held.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "bundle_adjustment/bal_problem.hpp"
#include "bundle_adjustment/bundle_adjuster.hpp"
#include "bundle_adjustment/colmap_model.hpp"

namespace quatfeat::bundle_adjustment::colmap {

/// Which COLMAP image, camera and point each BAL camera and point stands for.
struct BalMapping {
  std::vector<std::size_t> image;  // per BAL camera: its index in model.images
  std::vector<std::size_t> point;  // per BAL point: its index in model.points
  /// For SolveOptions: the BAL cameras of one COLMAP camera share its intrinsics (group =
  /// the COLMAP camera's index in model.cameras); which of f, k1, k2 each refines.
  std::vector<int> intrinsics_group;
  std::vector<std::array<bool, 3>> refined_intrinsics;
};

/// The BalProblem of `model`: every image a camera, every 3D point a point (w = 1), every
/// track element an observation, in the model's order.
/// With refine_intrinsics the focal length and the radial terms the camera model has are
/// refined (PINHOLE, OPENCV: fx and fy together, their ratio held; OPENCV's p1, p2 held);
/// otherwise all intrinsics are held. Throws std::invalid_argument naming the camera for a
/// PINHOLE or OPENCV focal length that is not positive, and naming the rig for a rig with
/// more than one sensor (its images cannot move alone).
BalProblem toBalProblem(const Model& model, bool refine_intrinsics, BalMapping* mapping);

/// How far from its first observing camera's centre a point at infinity is written (a
/// COLMAP points3D entry must be finite): kBalInfinityDistance, as writeBal.
inline constexpr double kColmapInfinityDistance = kBalInfinityDistance;

/// Copies a solved BalProblem back into *model: the images' cam_from_world, the frames'
/// rig_from_world (single-sensor rigs: the image's pose), the intrinsics, every point as
/// balFilePoint (a point at infinity, or one so far that x / w overflows, is written
/// kColmapInfinityDistance along its direction from its first observing camera, and its id
/// is appended to *points_at_infinity when given) and every point's error (the mean
/// reprojection error of its track, pixels). Tracks and 2D points are not touched.
void fromBalProblem(const BalProblem& problem, const BalMapping& mapping, Model* model,
                    std::vector<std::uint64_t>* points_at_infinity = nullptr);

}  // namespace quatfeat::bundle_adjustment::colmap
