// The stress-problem generator (bundle_adjustment/stress_problem.hpp) and the
// quatfeat-ba-generate app module.
#include "bundle_adjustment/stress_problem.hpp"
#include "bundle_adjustment/triangulate.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "bundle_adjustment/ba_generate_app.hpp"
#include "quatfeat/ceres/bal_reprojection.hpp"

namespace quatfeat::bundle_adjustment {
namespace {

StressOptions smallOptions(std::uint64_t seed = 7) {
  StressOptions o;
  o.cameras = 40;
  o.points = 1500;
  o.seed = seed;
  return o;
}

bool sameProblem(const BalProblem& a, const BalProblem& b) {
  if (a.cameras != b.cameras || a.points.size() != b.points.size() ||
      a.observations.size() != b.observations.size()) {
    return false;
  }
  for (std::size_t j = 0; j < a.points.size(); ++j) {
    if (a.points[j] != b.points[j]) return false;
  }
  for (std::size_t k = 0; k < a.observations.size(); ++k) {
    const BalObservation& x = a.observations[k];
    const BalObservation& y = b.observations[k];
    if (x.camera != y.camera || x.point != y.point || x.x != y.x || x.y != y.y) return false;
  }
  return true;
}

// The camera-frame point P = R x + t w.
Eigen::Vector3d cameraPoint(const double* camera, const Eigen::Vector4d& X) {
  return BalCamera(camera).rotation() * X.head<3>() +
         X(3) * Eigen::Vector3d(camera[3], camera[4], camera[5]);
}

class BundleAdjustmentStress : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { problem_ = new StressProblem(makeStressProblem(smallOptions())); }
  static void TearDownTestSuite() {
    delete problem_;
    problem_ = nullptr;
  }
  static const StressProblem& p() { return *problem_; }

 private:
  static StressProblem* problem_;
};
StressProblem* BundleAdjustmentStress::problem_ = nullptr;

TEST_F(BundleAdjustmentStress, SameSeedSameProblem) {
  const StressProblem again = makeStressProblem(smallOptions());
  EXPECT_TRUE(sameProblem(again.start, p().start));
  EXPECT_TRUE(sameProblem(again.truth, p().truth));
  EXPECT_EQ(again.outlier, p().outlier);
  ASSERT_EQ(again.labels.size(), p().labels.size());
  for (std::size_t j = 0; j < again.labels.size(); ++j) {
    EXPECT_EQ(again.labels[j].kind, p().labels[j].kind);
    EXPECT_EQ(again.labels[j].reference_camera, p().labels[j].reference_camera);
  }
}

TEST_F(BundleAdjustmentStress, OtherSeedOtherProblem) {
  const StressProblem other = makeStressProblem(smallOptions(8));
  EXPECT_FALSE(sameProblem(other.truth, p().truth));
  EXPECT_FALSE(sameProblem(other.start, p().start));
}

TEST_F(BundleAdjustmentStress, TruthInFrontOfEveryObservingCameraAndNoiseless) {
  const BalProblem& truth = p().truth;
  ASSERT_EQ(truth.numObservations(), p().start.numObservations());
  std::vector<int> seen(truth.points.size(), 0);
  for (int k = 0; k < truth.numObservations(); ++k) {
    const BalObservation& o = truth.observations[k];
    const Eigen::Vector4d& X = truth.points[o.point];
    EXPECT_TRUE(inFront(truth.camera(o.camera), X)) << "observation " << k;
    double u[2];
    ASSERT_TRUE(balProjectHomogeneous(truth.camera(o.camera), X.data(), X(3), u));
    EXPECT_NEAR(u[0], o.x, 1e-9 * (1.0 + std::abs(o.x)));
    EXPECT_NEAR(u[1], o.y, 1e-9 * (1.0 + std::abs(o.y)));
    // The start observation is the same pixel up to the noise, or an outlier in the image.
    const BalObservation& s = p().start.observations[k];
    EXPECT_EQ(s.camera, o.camera);
    EXPECT_EQ(s.point, o.point);
    if (p().outlier[k]) {
      EXPECT_LE(std::abs(s.x), 640.0);
      EXPECT_LE(std::abs(s.y), 480.0);
    } else {
      EXPECT_LT(std::hypot(s.x - o.x, s.y - o.y), 0.5 * 7.0);  // 7 sigma of the 0.5 px noise
    }
    ++seen[o.point];
  }
  for (std::size_t j = 0; j < seen.size(); ++j) {
    EXPECT_GE(seen[j], 2) << "point " << j;
    EXPECT_EQ(seen[j], p().labels[j].observations);
  }
}

TEST_F(BundleAdjustmentStress, ObservationsInsideTheImageButThePrincipalPlaneOnes) {
  int outside = 0;
  for (const BalObservation& o : p().truth.observations) {
    const StressPointLabel& l = p().labels[o.point];
    const bool generous =
        l.kind == StressPointKind::kPrincipalPlane && o.camera == l.reference_camera;
    const double scale = generous ? 10.0 : 1.0;
    EXPECT_LE(std::abs(o.x), 640.0 * scale);
    EXPECT_LE(std::abs(o.y), 480.0 * scale);
    if (std::abs(o.x) > 640.0 || std::abs(o.y) > 480.0) ++outside;
  }
  EXPECT_GT(outside, 0);  // the principal-plane observations are beyond the image
}

TEST_F(BundleAdjustmentStress, RequestedSharesAppear) {
  const StressSummary s = summarize(p());
  const int n = smallOptions().points;
  EXPECT_EQ(s.points[static_cast<int>(StressPointKind::kInfinity)], 150);
  EXPECT_GE(s.points[static_cast<int>(StressPointKind::kPrincipalPlane)], 140);
  EXPECT_LE(s.points[static_cast<int>(StressPointKind::kPrincipalPlane)], 150);
  EXPECT_GT(s.points[static_cast<int>(StressPointKind::kNear)], n / 5);
  EXPECT_GT(s.points[static_cast<int>(StressPointKind::kFar)], n / 5);
  EXPECT_EQ(s.points[0] + s.points[1] + s.points[2] + s.points[3], n);
  for (std::size_t j = 0; j < p().labels.size(); ++j) {
    const bool at_infinity = p().labels[j].kind == StressPointKind::kInfinity;
    EXPECT_EQ(p().truth.points[j](3) == 0.0, at_infinity) << j;
    EXPECT_EQ(p().start.points[j](3), 1.0);  // what a BAL file holds
  }
  StressOptions none = smallOptions();
  none.infinity_share = 0.0;
  none.principal_share = 0.0;
  none.points = 300;
  const StressSummary s0 = summarize(makeStressProblem(none));
  EXPECT_EQ(s0.points[static_cast<int>(StressPointKind::kInfinity)], 0);
  EXPECT_EQ(s0.points[static_cast<int>(StressPointKind::kPrincipalPlane)], 0);
}

TEST_F(BundleAdjustmentStress, PrincipalPlanePointsAreNearThePlaneOfAnObservingCamera) {
  int checked = 0;
  for (std::size_t j = 0; j < p().labels.size(); ++j) {
    const StressPointLabel& l = p().labels[j];
    const Eigen::Vector4d& X = p().truth.points[j];
    if (X(3) == 0.0) continue;
    const Eigen::Vector3d P = cameraPoint(p().truth.camera(l.reference_camera), X);
    const double ratio = -P.z() / P.head<2>().norm();
    EXPECT_NEAR(ratio, l.depth_ratio, 1e-6 * ratio) << j;
    if (l.kind != StressPointKind::kPrincipalPlane) {
      EXPECT_GT(ratio, 0.3) << j;  // inside the image of the camera it was placed for
      continue;
    }
    ++checked;
    EXPECT_GT(ratio, 0.0999) << j;
    EXPECT_LT(ratio, 1.0 / 3.0 + 1e-9) << j;
    bool observed = false;
    for (const auto& o : p().truth.observations) {
      observed = observed || (o.point == static_cast<int>(j) && o.camera == l.reference_camera);
    }
    EXPECT_TRUE(observed) << j;
  }
  EXPECT_GT(checked, 100);
}

TEST_F(BundleAdjustmentStress, CameraGroupsAndBaselines) {
  const BalProblem& truth = p().truth;
  const StressSummary s = summarize(p());
  EXPECT_EQ(s.cameras[static_cast<int>(StressCameraRole::kForward)], 16);
  EXPECT_EQ(s.cameras[static_cast<int>(StressCameraRole::kBackward)], 8);
  const Eigen::Vector3d motion =
      (cameraCentre(truth.camera(truth.numCameras() - 1)) - cameraCentre(truth.camera(0)))
          .normalized();
  for (int i = 0; i < truth.numCameras(); ++i) {
    const Eigen::Vector3d axis = -BalCamera(truth.camera(i)).rotation().row(2).transpose();
    const double along = axis.dot(motion);
    switch (p().camera_roles[i]) {
      case StressCameraRole::kForward:
        EXPECT_GT(along, 0.95) << i;
        break;
      case StressCameraRole::kBackward:
        EXPECT_LT(along, -0.95) << i;
        break;
      default:
        EXPECT_LT(std::abs(along), 0.2) << i;
    }
    EXPECT_GE(truth.camera(i)[6], 500.0);
    EXPECT_LE(truth.camera(i)[6], 1500.0);
  }
  const double narrow = (cameraCentre(truth.camera(1)) - cameraCentre(truth.camera(0))).norm();
  const double wide = (cameraCentre(truth.camera(5)) - cameraCentre(truth.camera(0))).norm();
  EXPECT_LT(narrow, 0.1);
  EXPECT_GT(wide, 1.0);
}

TEST_F(BundleAdjustmentStress, StartIsPerturbedAndTriangulated) {
  const BalProblem& start = p().start;
  const BalProblem& truth = p().truth;
  for (int k = 0; k < kBalCameraSize; ++k) EXPECT_EQ(start.camera(0)[k], truth.camera(0)[k]);
  for (int i = 1; i < start.numCameras(); ++i) {
    const Eigen::Matrix3d dR =
        BalCamera(start.camera(i)).rotation() * BalCamera(truth.camera(i)).rotation().transpose();
    const double angle = std::acos(std::min(1.0, 0.5 * (dR.trace() - 1.0))) * 180.0 / M_PI;
    EXPECT_GT(angle, 0.75 * 0.4 - 1e-6) << i;
    EXPECT_LT(angle, 1.25 * 0.4 + 1e-6) << i;
  }
  const StressSummary s = summarize(p());
  EXPECT_EQ(s.behind_camera_start, countBehindCamera(start));
  int behind = 0;
  int triangulated = 0;
  for (std::size_t j = 0; j < start.points.size(); ++j) {
    EXPECT_TRUE(start.points[j].allFinite());
    triangulated += p().labels[j].triangulated ? 1 : 0;
    behind += p().labels[j].starts_behind ? 1 : 0;
  }
  EXPECT_EQ(behind, s.points_starting_behind);
  EXPECT_GT(triangulated, 0.7 * start.numPoints());
  EXPECT_LT(triangulated, start.numPoints());  // some fail: a finite point behind its camera
  // Those start at infinity along their mean observed ray (made finite as a BAL file holds
  // it), nothing of the truth: far out from their first camera, along directionAtInfinity.
  std::vector<std::vector<int>> tracks(start.points.size());
  for (int k = 0; k < start.numObservations(); ++k) {
    tracks[static_cast<std::size_t>(start.observations[static_cast<std::size_t>(k)].point)]
        .push_back(k);
  }
  const std::vector<int> first_camera = firstObservingCameras(start);
  for (std::size_t j = 0; j < start.points.size(); ++j) {
    if (p().labels[j].triangulated) continue;
    const std::optional<Eigen::Vector4d> d = directionAtInfinity(start, tracks[j]);
    ASSERT_TRUE(d.has_value()) << j;
    const Eigen::Vector3d c = cameraCentre(start.camera(first_camera[j]));
    const Eigen::Vector3d x = start.points[j].head<3>() - c;
    EXPECT_NEAR(x.norm(), kBalInfinityDistance, 1e-6 * kBalInfinityDistance) << j;
    EXPECT_LT((x.normalized() - d->head<3>()).norm(), 1e-9) << j;
  }
  EXPECT_GT(s.start_median_px, 0.5);    // not the truth
  EXPECT_LT(s.start_median_px, 100.0);  // but a realistic start
  // Every start point is in front of its first observing camera, by construction.
  const std::vector<int> first = firstObservingCameras(start);
  for (std::size_t j = 0; j < start.points.size(); ++j) {
    EXPECT_TRUE(inFront(start.camera(first[j]), start.points[j])) << j;
  }
}

TEST(BundleAdjustmentStressOptions, OutlierFractionWithinTolerance) {
  StressOptions o = smallOptions(3);
  o.outlier_fraction = 0.2;
  o.points = 800;
  const StressProblem p = makeStressProblem(o);
  const double n = p.start.numObservations();
  int outliers = 0;
  for (const bool b : p.outlier) outliers += b ? 1 : 0;
  const double sigma = std::sqrt(n * 0.2 * 0.8);
  EXPECT_NEAR(outliers, 0.2 * n, 5.0 * sigma);
  int labelled = 0;
  for (const auto& l : p.labels) labelled += l.outliers;
  EXPECT_EQ(labelled, outliers);
  o.outlier_fraction = 0.0;
  for (const bool b : makeStressProblem(o).outlier) EXPECT_FALSE(b);
}

TEST(BundleAdjustmentStressOptions, ValidationNamesTheField) {
  const auto message = [](StressOptions o) -> std::string {
    try {
      validate(o);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(message(StressOptions{}), "");
  StressOptions o;
  o.cameras = 1;
  EXPECT_NE(message(o).find("StressOptions.cameras: 1"), std::string::npos) << message(o);
  o = {};
  o.points = 0;
  EXPECT_NE(message(o).find("StressOptions.points"), std::string::npos);
  o = {};
  o.outlier_fraction = 0.6;
  EXPECT_NE(message(o).find("StressOptions.outlier_fraction"), std::string::npos);
  o = {};
  o.noise_px = NAN;
  EXPECT_NE(message(o).find("StressOptions.noise_px: nan is not finite"), std::string::npos)
      << message(o);
  o = {};
  o.noise_px = -1.0;
  EXPECT_NE(message(o).find("StressOptions.noise_px"), std::string::npos);
  o = {};
  o.wide_baseline = 0.0;
  EXPECT_NE(message(o).find("StressOptions.wide_baseline"), std::string::npos);
  o = {};
  o.narrow_baseline = INFINITY;
  EXPECT_NE(message(o).find("StressOptions.narrow_baseline"), std::string::npos);
  o = {};
  o.infinity_share = 0.6;
  o.principal_share = 0.6;
  EXPECT_NE(message(o).find("StressOptions.principal_share"), std::string::npos);
  o = {};
  o.cameras = 10000;
  o.points = 5000000;
  EXPECT_NE(message(o).find("more than the 5e7"), std::string::npos) << message(o);
  o = {};
  o.track_window = 0;
  EXPECT_NE(message(o).find("StressOptions.track_window"), std::string::npos);
  EXPECT_THROW(makeStressProblem(o), std::invalid_argument);
}

// --- the app module ---

namespace gen = apps::ba_generate;

int parseCode(const std::vector<std::string>& args, std::string* err_text = nullptr) {
  gen::Options options;
  std::ostringstream out, err;
  const std::optional<int> code = gen::parse(args, &options, out, err);
  if (err_text != nullptr) *err_text = err.str();
  return code ? *code : -1;
}

TEST(BundleAdjustmentGenerateApp, BadFlagsAndPathsAreExitTwo) {
  const std::string dir = ::testing::TempDir();
  const std::string ok = dir + "/gen.txt";
  std::string err;
  EXPECT_EQ(parseCode({"--output", ok}), -1);
  EXPECT_EQ(parseCode({}, &err), 2);
  EXPECT_NE(err.find("--output is required"), std::string::npos) << err;
  EXPECT_EQ(parseCode({"--output", "/nonexistent/folder/gen.txt"}, &err), 2);
  EXPECT_NE(err.find("--output: the folder /nonexistent/folder does not exist"), std::string::npos)
      << err;
  EXPECT_EQ(parseCode({"--output", ok, "--json", "/nonexistent/s.json"}, &err), 2);
  EXPECT_NE(err.find("--json"), std::string::npos);
  EXPECT_EQ(parseCode({"--output", ok, "--truth", "/nonexistent/t.txt"}, &err), 2);
  EXPECT_EQ(parseCode({"--output", ok, "--cameras", "1"}, &err), 2);
  EXPECT_NE(err.find("--cameras"), std::string::npos);
  EXPECT_EQ(parseCode({"--output", ok, "--outliers", "0.6"}, &err), 2);
  EXPECT_EQ(parseCode({"--output", ok, "--outliers", "nan"}, &err), 2);
  EXPECT_NE(err.find("--outliers"), std::string::npos) << err;
  EXPECT_EQ(parseCode({"--output", ok, "--noise", "inf"}), 2);
  EXPECT_EQ(
      parseCode({"--output", ok, "--infinity-share", "0.7", "--principal-share", "0.7"}, &err), 2);
  EXPECT_NE(err.find("--principal-share: 0.7"), std::string::npos) << err;
  EXPECT_EQ(parseCode({"--output", ok, "--cameras", "10000", "--points", "5000000"}, &err), 2);
  EXPECT_NE(err.find("--points: 5000000"), std::string::npos) << err;
  EXPECT_EQ(parseCode({"--help"}), 0);
}

TEST(BundleAdjustmentGenerateApp, WrittenFilesReadBackAsTheProblem) {
  const std::string dir = ::testing::TempDir();
  gen::Options options;
  std::ostringstream out, err;
  ASSERT_EQ(gen::parse({"--output", dir + "/gen.txt.bz2", "--truth", dir + "/truth.txt", "--json",
                        dir + "/gen.json", "--cameras", "20", "--points", "400", "--seed", "11",
                        "--quiet"},
                       &options, out, err),
            std::nullopt)
      << err.str();
  nlohmann::json report;
  ASSERT_EQ(gen::run(options, out, &report, err), 0) << err.str();
  const StressProblem expected = makeStressProblem(options.generator);
  EXPECT_TRUE(sameProblem(readBalFile(dir + "/gen.txt.bz2"), expected.start));
  // The truth file: finite points as they are, points at infinity 1e10 along their direction.
  const BalProblem truth = readBalFile(dir + "/truth.txt");
  ASSERT_EQ(truth.numPoints(), expected.truth.numPoints());
  for (int j = 0; j < truth.numPoints(); ++j) {
    const Eigen::Vector4d& X = expected.truth.points[j];
    if (X(3) != 0.0) {
      EXPECT_EQ(truth.points[j], X);
    } else {
      EXPECT_GT(truth.points[j].head<3>().norm(), 0.9 * kBalInfinityDistance);
    }
  }
  std::ifstream json(dir + "/gen.json");
  const nlohmann::json written = nlohmann::json::parse(json);
  EXPECT_EQ(written, report);
  EXPECT_EQ(written["seed"], 11);
  EXPECT_EQ(written["observations"], expected.start.numObservations());
  EXPECT_EQ(written["kinds"]["infinity"]["points"], 40);
  EXPECT_EQ(written["behind_camera_start"], countBehindCamera(expected.start));
  EXPECT_NE(out.str().find("at infinity"), std::string::npos) << out.str();
}

TEST(BundleAdjustmentGenerateApp, UnwritableOutputIsExitOne) {
  gen::Options options;
  options.output = "/proc/gen.txt";  // the folder exists; the file cannot be made
  options.quiet = true;
  options.generator.cameras = 5;
  options.generator.points = 20;
  std::ostringstream out, err;
  EXPECT_EQ(gen::run(options, out, nullptr, err), 1);
  EXPECT_NE(err.str().find("cannot write /proc/gen.txt"), std::string::npos) << err.str();
}

}  // namespace
}  // namespace quatfeat::bundle_adjustment
