// The simulated camera: mounting, the ground-feature density, projection against the
// library's pinhole model, completeness of the frames, the bearing noise and the lazily
// generated world.
#include <algorithm>
#include <cmath>
#include <set>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "quatfeat/projection.hpp"
#include "vio/simulator.hpp"

namespace quatfeat::vio {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

TEST(VioSimCamera, MountingLooksForwardAndDown) {
  CameraConfig c;
  const Eigen::Matrix3d R = c.R_CB();
  EXPECT_LT((R * R.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-15);
  EXPECT_NEAR(R.determinant(), 1.0, 1e-15);
  const double th = c.pitch_below_horizon_deg * kDeg;
  // Optical axis in body axes (row z_C): forward and down by the pitch.
  EXPECT_LT((R.row(2).transpose() - Eigen::Vector3d(std::cos(th), 0.0, -std::sin(th))).norm(),
            1e-15);
  EXPECT_LT((R.row(0).transpose() + Eigen::Vector3d::UnitY()).norm(), 1e-15);  // right = -left
  // A point ahead and below appears in the lower half of the image (y_C down) when it is
  // below the optical axis.
  const Eigen::Vector3d below = R * Eigen::Vector3d(1.0, 0.0, -std::tan(th + 5 * kDeg));
  EXPECT_GT(below.y() / below.z(), 0.0);
  c.pitch_below_horizon_deg = 90.0;  // nadir: optical axis = -z_B, image down = -x_B
  EXPECT_LT((c.R_CB().row(2).transpose() + Eigen::Vector3d::UnitZ()).norm(), 1e-15);
  EXPECT_LT((c.R_CB().row(1).transpose() + Eigen::Vector3d::UnitX()).norm(), 1e-15);
}

// The density formula: features_in_nadir_view in view on average looking straight down
// from nadir_altitude, and (h / nadir_altitude)^2 of that at another height. 400 poses on
// a 300 m grid (disjoint footprints, so independent Poisson counts): the mean has a sd of
// sqrt(20 / 400) = 0.22, the tolerance is 5 of them.
TEST(VioSimCamera, NadirViewSeesTheConfiguredNumber) {
  CameraConfig c;
  c.pitch_below_horizon_deg = 90.0;
  const CameraModel cam(c, 77, 78);
  for (const double h : {c.nadir_altitude, 140.0}) {
    SCOPED_TRACE("altitude " + std::to_string(h));
    double sum = 0.0;
    int n = 0;
    for (int i = 0; i < 20; ++i) {
      for (int j = 0; j < 20; ++j) {
        sum +=
            cam.countInView(Eigen::Matrix3d::Identity(), Eigen::Vector3d(300.0 * i, 300.0 * j, h));
        ++n;
      }
    }
    const double expected =
        c.features_in_nadir_view * (h / c.nadir_altitude) * (h / c.nadir_altitude);
    EXPECT_NEAR(sum / n, expected, 5.0 * std::sqrt(expected / n));
  }
  EXPECT_NEAR(c.featureDensity(), 20.0 / std::pow(2.0 * 95.0 * std::tan(20.0 * kDeg), 2.0), 1e-15);
}

// Noise-free observations are the library's pinhole projection (quatfeat::projectHomogeneous,
// eq. 4-5) of the true feature through the true pose, inside the 40 degree image, in front
// and in range; ids are unique per frame.
TEST(VioSimCamera, NoiseFreeObservationsProjectFromTruth) {
  SimConfig config = SimConfig().noiseFree();
  config.duration = 30.0;
  const std::uint64_t seed = 21;
  const SimRun run = simulate(config, seed);
  const GroundFeatures world = groundFeatures(config, seed);
  const double lim = std::tan(0.5 * config.camera.fov_deg * kDeg);
  std::size_t checked = 0;
  for (std::size_t i = 0; i < run.frames.size(); ++i) {
    const CameraFrame& f = run.frames[i];
    const TruthState& t = run.truth[i * 10];
    ASSERT_EQ(f.t, t.t);
    const Eigen::Matrix3d R_CG = run.R_CB * t.R_GB.transpose();
    std::set<std::int64_t> ids;
    for (const FeatureObservation& o : f.observations) {
      EXPECT_TRUE(ids.insert(o.id).second);
      const Eigen::Vector3d p_f = world.position(o.id);
      EXPECT_EQ(p_f.z(), 0.0);
      const Eigen::Vector4d X(p_f.x(), p_f.y(), p_f.z(), 1.0);
      const Projection<double> y = projectHomogeneous(X, R_CG, t.p_G_B);
      ASSERT_TRUE(y.valid());
      EXPECT_LT((y.y - o.normalized).norm(), 1e-12);
      EXPECT_LT((o.bearing - (R_CG * (p_f - t.p_G_B)).normalized()).norm(), 1e-12);
      EXPECT_NEAR(o.bearing.norm(), 1.0, 1e-15);
      EXPECT_LE(std::abs(o.normalized.x()), lim);
      EXPECT_LE(std::abs(o.normalized.y()), lim);
      EXPECT_LE((p_f - t.p_G_B).norm(), config.camera.max_range);
      ++checked;
    }
  }
  EXPECT_GT(checked, 1000u);
}

// Every feature that is in the image and in range is observed (no feature is lost by the
// footprint's bounding box), checked against a brute-force scan of the whole range disk,
// at level flight, steep and shallow attitudes, and looking above the horizon.
TEST(VioSimCamera, FramesContainEveryVisibleFeature) {
  CameraConfig c;
  c.bearing_sigma_deg = 0.0;
  CameraModel cam(c, 5, 6);
  const double lim = c.halfFovTangent();
  const Eigen::Vector3d p(120.0, -40.0, 90.0);
  for (const double pitch_deg : {0.0, 15.0, -25.0, -45.0, 60.0}) {
    for (const double yaw_deg : {0.0, 33.0, 200.0}) {
      SCOPED_TRACE("pitch " + std::to_string(pitch_deg) + " yaw " + std::to_string(yaw_deg));
      // Body pitch > 0 noses down here (rotation about +y_B with x forward, z up).
      const Eigen::Matrix3d R_GB = (Eigen::AngleAxisd(yaw_deg * kDeg, Eigen::Vector3d::UnitZ()) *
                                    Eigen::AngleAxisd(pitch_deg * kDeg, Eigen::Vector3d::UnitY()))
                                       .toRotationMatrix();
      const CameraFrame f = cam.observe(0.0, R_GB, p);
      std::set<std::int64_t> seen;
      for (const auto& o : f.observations) seen.insert(o.id);
      std::set<std::int64_t> expected;
      const double r = c.max_range;
      const Eigen::Matrix3d R_CG = c.R_CB() * R_GB.transpose();
      cam.features().forEachInBox(p.x() - r, p.x() + r, p.y() - r, p.y() + r,
                                  [&](std::int64_t id, const Eigen::Vector3d& q) {
                                    const Eigen::Vector3d pc = R_CG * (q - p);
                                    if ((q - p).norm() <= r && pc.z() > 0.0 &&
                                        std::abs(pc.x()) <= lim * pc.z() &&
                                        std::abs(pc.y()) <= lim * pc.z()) {
                                      expected.insert(id);
                                    }
                                  });
      EXPECT_EQ(seen, expected);
    }
  }
}

TEST(VioSimCamera, NothingBehindTheCameraOrFromBelowGround) {
  CameraConfig c;
  c.pitch_below_horizon_deg = -60.0;  // looking up, into the sky
  CameraModel up(c, 1, 2);
  EXPECT_TRUE(up.observe(0.0, Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 100))
                  .observations.empty());
  CameraModel down(CameraConfig{}, 1, 2);
  EXPECT_TRUE(down.observe(0.0, Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, -5))
                  .observations.empty());
  // Upside down: the default camera then looks up.
  const Eigen::Matrix3d flipped =
      Eigen::AngleAxisd(3.14159265358979323846, Eigen::Vector3d::UnitX()).toRotationMatrix();
  EXPECT_EQ(down.countInView(flipped, Eigen::Vector3d(0, 0, 100)), 0);
  EXPECT_GT(down.countInView(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 100)), 0);
}

// Bearing noise: the angle between the noisy and the true bearing is Rayleigh with
// E[angle^2] = 2 sigma^2 (sigma per tangent axis); n angles give a relative sd of
// 1/sqrt(n) on that mean. Isotropic: the two image directions carry equal variance.
TEST(VioSimCamera, BearingNoiseHasTheConfiguredSigma) {
  SimConfig config;
  config.duration = 20.0;
  const SimRun noisy = simulate(config, 31);
  const SimRun clean = simulate(config.noiseFree(), 31);
  const double sigma = config.camera.bearing_sigma_deg * kDeg;
  double sum2 = 0.0, sx = 0.0, sy = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < noisy.frames.size(); ++i) {
    const auto& a = noisy.frames[i].observations;
    const auto& b = clean.frames[i].observations;
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t j = 0; j < a.size(); ++j) {
      ASSERT_EQ(a[j].id, b[j].id);
      const double angle =
          std::atan2(a[j].bearing.cross(b[j].bearing).norm(), a[j].bearing.dot(b[j].bearing));
      sum2 += angle * angle;
      // Image-plane directions at the bearing: x_C and y_C projected onto its tangent plane.
      const Eigen::Vector3d d = a[j].bearing - b[j].bearing;
      const Eigen::Vector3d u = b[j].bearing;
      const Eigen::Vector3d ex = (Eigen::Vector3d::UnitX() - u.x() * u).normalized();
      const Eigen::Vector3d ey = u.cross(ex);
      sx += d.dot(ex) * d.dot(ex);
      sy += d.dot(ey) * d.dot(ey);
      EXPECT_LT((a[j].normalized - a[j].bearing.head<2>() / a[j].bearing.z()).norm(), 1e-15);
      ++n;
    }
  }
  ASSERT_GT(n, 10000u);
  const double nd = static_cast<double>(n);
  EXPECT_NEAR(sum2 / nd, 2.0 * sigma * sigma, 5.0 * 2.0 * sigma * sigma / std::sqrt(nd));
  EXPECT_NEAR(sx / nd, sigma * sigma, 5.0 * std::sqrt(2.0 / nd) * sigma * sigma);
  EXPECT_NEAR(sy / nd, sigma * sigma, 5.0 * std::sqrt(2.0 / nd) * sigma * sigma);
}

// The world is a function of (seed, cell): any box lists the same features with the same
// ids and positions, position(id) regenerates them, other seeds give other worlds, and a
// flight far from the origin works.
TEST(VioSimCamera, GroundFeaturesAreLazyAndDeterministic) {
  const GroundFeatures w(CameraConfig().featureDensity(), 99);
  std::vector<std::pair<std::int64_t, Eigen::Vector3d>> big, small;
  w.forEachInBox(-300, 300, -200, 400,
                 [&](std::int64_t id, const Eigen::Vector3d& p) { big.emplace_back(id, p); });
  w.forEachInBox(-10, 50, 0, 80,
                 [&](std::int64_t id, const Eigen::Vector3d& p) { small.emplace_back(id, p); });
  ASSERT_GT(small.size(), 5u);
  std::set<std::int64_t> ids;
  for (const auto& [id, p] : big) {
    EXPECT_TRUE(ids.insert(id).second);
    EXPECT_EQ(w.position(id), p);
  }
  for (const auto& [id, p] : small) {
    EXPECT_TRUE(ids.count(id));
    EXPECT_TRUE(p.x() >= -10 && p.x() <= 50 && p.y() >= 0 && p.y() <= 80);
  }
  // Expected count: density times area, Poisson sd sqrt of that.
  const double mean = CameraConfig().featureDensity() * 600.0 * 600.0;
  EXPECT_NEAR(static_cast<double>(big.size()), mean, 5.0 * std::sqrt(mean));
  const GroundFeatures other(CameraConfig().featureDensity(), 100);
  EXPECT_THROW(other.position(big.front().first + 1000000), std::invalid_argument);
  EXPECT_THROW(w.position(-1), std::invalid_argument);
  int far = 0;
  w.forEachInBox(3e6, 3e6 + 200, -4e6, -4e6 + 200, [&](std::int64_t id, const Eigen::Vector3d& p) {
    ++far;
    EXPECT_EQ(w.position(id), p);
  });
  EXPECT_GT(far, 0);
}

}  // namespace
}  // namespace quatfeat::vio
