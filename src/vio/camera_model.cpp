#include "vio/camera_model.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

#include "quatfeat/constants.hpp"
#include "vio/sim_check.hpp"

namespace quatfeat::vio {

namespace {

constexpr double kDegToRad = kPi<double> / 180.0;
// Expected features per ground cell: small cells keep the bounding boxes tight, but the
// per-cell seeding cost is paid per cell, so a handful per cell is the sweet spot.
constexpr double kFeaturesPerCell = 8.0;
constexpr std::int64_t kCellOffset = std::int64_t{1} << 20;  // cell index range +-2^20

// SplitMix64 (Steele, Lea, Flood 2014): a tiny, well-mixed generator that is cheap to seed,
// which matters because every cell is re-seeded whenever it is listed.
struct SplitMix64 {
  std::uint64_t state;
  std::uint64_t next() {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }  // [0, 1)
};

std::uint64_t cellSeed(std::uint64_t seed, std::int64_t ix, std::int64_t iy) {
  SplitMix64 m{seed};
  m.state ^= SplitMix64{static_cast<std::uint64_t>(ix)}.next();
  m.state = m.next() ^ SplitMix64 { static_cast<std::uint64_t>(iy) * 0xD6E8FEB86659FD93ULL }.next();
  return m.next();
}

// Knuth's multiplication method; fine for the small mean used per cell.
int poisson(SplitMix64& g, double mean) {
  const double limit = std::exp(-mean);
  int k = 0;
  double p = g.uniform();
  while (p > limit) {
    ++k;
    p *= g.uniform();
  }
  return k;
}

}  // namespace

void CameraConfig::validate() const {
  requirePositive("camera.rate", rate);
  requireOpenRange("camera.fov_deg", fov_deg, 0.0, 180.0);
  requireClosedRange("camera.pitch_below_horizon_deg", pitch_below_horizon_deg, -90.0, 90.0);
  requireNonNegative("camera.bearing_sigma_deg", bearing_sigma_deg);
  requirePositive("camera.features_in_nadir_view", features_in_nadir_view);
  requirePositive("camera.nadir_altitude", nadir_altitude);
  requirePositive("camera.max_range", max_range);
  // The per-cell mean must stay small enough for exp(-mean) in the Poisson draw.
  if (!(std::isfinite(featureDensity()) && featureDensity() > 0.0)) {
    failConfig("camera.features_in_nadir_view/nadir_altitude/fov_deg",
               "give no finite positive ground density");
  }
  // The features a frame may look through: those within max_range (the default has
  // about 4,700); the work of a frame grows with them.
  if (featureDensity() * kPi<double> * max_range * max_range > 1e6) {
    failConfig("camera.features_in_nadir_view/fov_deg/max_range",
               "put more than 1e6 features within max_range of the camera");
  }
}

double CameraConfig::featureDensity() const {
  const double side = 2.0 * nadir_altitude * halfFovTangent();  // nadir footprint side
  return features_in_nadir_view / (side * side);
}

Eigen::Matrix3d CameraConfig::R_CB() const {
  const double th = pitch_below_horizon_deg * kDegToRad;
  const double c = std::cos(th), s = std::sin(th);
  Eigen::Matrix3d R;
  R << 0.0, -1.0, 0.0,  // x_C = -y_B (image right)
      -s, 0.0, -c,      // y_C = -sin x_B - cos z_B (image down)
      c, 0.0, -s;       // z_C =  cos x_B - sin z_B (optical axis)
  return R;
}

double CameraConfig::bearingSigma() const { return bearing_sigma_deg * kDegToRad; }

double CameraConfig::halfFovTangent() const { return std::tan(0.5 * fov_deg * kDegToRad); }

GroundFeatures::GroundFeatures(double density, std::uint64_t seed) : seed_(seed) {
  requirePositive("ground feature density", density);
  cell_ = std::sqrt(kFeaturesPerCell / density);
}

template <typename Fn>
void GroundFeatures::forEachInCell(std::int64_t ix, std::int64_t iy, Fn&& fn) const {
  if (ix < -kCellOffset || ix >= kCellOffset || iy < -kCellOffset || iy >= kCellOffset) {
    throw std::invalid_argument("quatfeat::vio::GroundFeatures: position beyond the " +
                                std::to_string(kCellOffset) + "-cell feature grid");
  }
  SplitMix64 g{cellSeed(seed_, ix, iy)};
  const int n = poisson(g, kFeaturesPerCell);
  const std::int64_t base = ((ix + kCellOffset) << 41) | ((iy + kCellOffset) << 20);
  for (int k = 0; k < n; ++k) {
    const double x = (static_cast<double>(ix) + g.uniform()) * cell_;
    const double y = (static_cast<double>(iy) + g.uniform()) * cell_;
    fn(base | k, Eigen::Vector3d(x, y, 0.0));
  }
}

void GroundFeatures::forEachInBox(
    double x_min, double x_max, double y_min, double y_max,
    const std::function<void(std::int64_t, const Eigen::Vector3d&)>& fn) const {
  const auto ix0 = static_cast<std::int64_t>(std::floor(x_min / cell_));
  const auto ix1 = static_cast<std::int64_t>(std::floor(x_max / cell_));
  const auto iy0 = static_cast<std::int64_t>(std::floor(y_min / cell_));
  const auto iy1 = static_cast<std::int64_t>(std::floor(y_max / cell_));
  for (std::int64_t ix = ix0; ix <= ix1; ++ix) {
    for (std::int64_t iy = iy0; iy <= iy1; ++iy) {
      forEachInCell(ix, iy, [&](std::int64_t id, const Eigen::Vector3d& p) {
        if (p.x() >= x_min && p.x() <= x_max && p.y() >= y_min && p.y() <= y_max) fn(id, p);
      });
    }
  }
}

Eigen::Vector3d GroundFeatures::position(std::int64_t id) const {
  const std::int64_t iy = ((id >> 20) & ((std::int64_t{1} << 21) - 1)) - kCellOffset;
  const std::int64_t ix = (id >> 41) - kCellOffset;
  bool found = false;
  Eigen::Vector3d out = Eigen::Vector3d::Zero();
  if (id >= 0) {
    forEachInCell(ix, iy, [&](std::int64_t other, const Eigen::Vector3d& p) {
      if (other == id) {
        out = p;
        found = true;
      }
    });
  }
  if (!found) {
    throw std::invalid_argument("quatfeat::vio::GroundFeatures: no feature with id " +
                                std::to_string(id));
  }
  return out;
}

CameraModel::CameraModel(const CameraConfig& config, std::uint64_t feature_seed,
                         std::uint64_t noise_seed)
    : config_((config.validate(), config)),
      R_CB_(config.R_CB()),
      tan_half_(config.halfFovTangent()),
      sigma_(config.bearingSigma()),
      features_(config.featureDensity(), feature_seed),
      rng_(noise_seed) {}

template <typename Fn>
void CameraModel::forEachVisible(const Eigen::Matrix3d& R_GB, const Eigen::Vector3d& p_G_B,
                                 Fn&& fn) const {
  const double h = p_G_B.z();
  const double range = config_.max_range;
  if (!(h > 0.0) || !(range > h)) return;  // at or below the ground, or all out of range
  const double r_ground = std::sqrt(range * range - h * h);
  const Eigen::Matrix3d R_GC = R_GB * R_CB_.transpose();
  const Eigen::Matrix3d R_CG = R_GC.transpose();

  // Bounding box of the footprint: the image border's rays meet the ground along straight
  // lines (one per image side); where they reach beyond max_range the footprint ends on the
  // range circle instead. Samples of both, plus the circle's extreme points that lie in the
  // view, bound it; the margin covers the circle's bulge between samples.
  constexpr int kSamples = 16;
  double x_lo = 1e300, x_hi = -1e300, y_lo = 1e300, y_hi = -1e300;
  auto add = [&](double x, double y) {
    x_lo = std::min(x_lo, x);
    x_hi = std::max(x_hi, x);
    y_lo = std::min(y_lo, y);
    y_hi = std::max(y_hi, y);
  };
  auto addRay = [&](const Eigen::Vector3d& d_C) {
    const Eigen::Vector3d d = R_GC * d_C;
    const double horizontal = std::hypot(d.x(), d.y());
    if (d.z() < 0.0 && horizontal * h < -d.z() * r_ground) {
      add(p_G_B.x() + d.x() * h / -d.z(), p_G_B.y() + d.y() * h / -d.z());
    } else if (horizontal > 0.0) {
      add(p_G_B.x() + r_ground * d.x() / horizontal, p_G_B.y() + r_ground * d.y() / horizontal);
    }
  };
  for (int i = 0; i <= kSamples; ++i) {
    const double s = tan_half_ * (2.0 * i / kSamples - 1.0);
    addRay(Eigen::Vector3d(s, -tan_half_, 1.0));
    addRay(Eigen::Vector3d(s, tan_half_, 1.0));
    addRay(Eigen::Vector3d(-tan_half_, s, 1.0));
    addRay(Eigen::Vector3d(tan_half_, s, 1.0));
  }
  auto inView = [&](const Eigen::Vector3d& d_G) {
    const Eigen::Vector3d c = R_CG * d_G;
    return c.z() > 0.0 && std::abs(c.x()) <= tan_half_ * c.z() &&
           std::abs(c.y()) <= tan_half_ * c.z();
  };
  const double cardinal[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
  for (const auto& c : cardinal) {
    const Eigen::Vector3d d(r_ground * c[0], r_ground * c[1], -h);
    if (inView(d)) add(p_G_B.x() + d.x(), p_G_B.y() + d.y());
  }
  if (!(x_lo <= x_hi)) return;  // nothing of the ground in view
  const double margin = 1.0 + 0.02 * r_ground;
  x_lo = std::max(x_lo - margin, p_G_B.x() - r_ground);
  x_hi = std::min(x_hi + margin, p_G_B.x() + r_ground);
  y_lo = std::max(y_lo - margin, p_G_B.y() - r_ground);
  y_hi = std::min(y_hi + margin, p_G_B.y() + r_ground);

  const double range2 = range * range;
  features_.forEachInBox(x_lo, x_hi, y_lo, y_hi,
                         [&](std::int64_t id, const Eigen::Vector3d& p_G_f) {
                           const Eigen::Vector3d d = p_G_f - p_G_B;
                           if (d.squaredNorm() > range2) return;
                           const Eigen::Vector3d p_C = R_CG * d;
                           if (p_C.z() > 0.0 && std::abs(p_C.x()) <= tan_half_ * p_C.z() &&
                               std::abs(p_C.y()) <= tan_half_ * p_C.z()) {
                             fn(id, p_C);
                           }
                         });
}

CameraFrame CameraModel::observe(double t, const Eigen::Matrix3d& R_GB,
                                 const Eigen::Vector3d& p_G_B) {
  CameraFrame frame;
  frame.t = t;
  forEachVisible(R_GB, p_G_B, [&](std::int64_t id, const Eigen::Vector3d& p_C) {
    const Eigen::Vector3d u = p_C.normalized();
    // Isotropic noise in the tangent plane of the bearing: two orthonormal axes e1, e2 ⊥ u.
    const Eigen::Vector3d a =
        std::abs(u.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
    const Eigen::Vector3d e1 = u.cross(a).normalized();
    const Eigen::Vector3d e2 = u.cross(e1);
    const double n1 = normal_(rng_);
    const double n2 = normal_(rng_);
    FeatureObservation obs;
    obs.id = id;
    obs.bearing = (u + sigma_ * (n1 * e1 + n2 * e2)).normalized();
    obs.normalized = obs.bearing.head<2>() / obs.bearing.z();
    frame.observations.push_back(obs);
  });
  return frame;
}

int CameraModel::countInView(const Eigen::Matrix3d& R_GB, const Eigen::Vector3d& p_G_B) const {
  int n = 0;
  forEachVisible(R_GB, p_G_B, [&n](std::int64_t, const Eigen::Vector3d&) { ++n; });
  return n;
}

}  // namespace quatfeat::vio
