// A COLMAP model as a BalProblem and back (colmap_bal.hpp), and the bundle adjuster's shared
// intrinsics (SolveOptions::intrinsics_group) that COLMAP's cameras need.
#include "bundle_adjustment/colmap_bal.hpp"

#include <cmath>
#include <functional>
#include <random>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "bundle_adjustment/bundle_adjuster.hpp"

namespace quatfeat::bundle_adjustment::colmap {
namespace {

using ::testing::HasSubstr;

// COLMAP's projection, written from its definition (not through the BAL mapping).
Eigen::Vector2d colmapProject(const Camera& camera, const Rigid3& pose, const Eigen::Vector3d& X) {
  const Eigen::Quaterniond q(pose.q_wxyz(0), pose.q_wxyz(1), pose.q_wxyz(2), pose.q_wxyz(3));
  const Eigen::Vector3d P = q.normalized() * X + pose.t;
  const Eigen::Vector2d x = P.head<2>() / P(2);
  const double r2 = x.squaredNorm();
  const std::vector<double>& p = camera.params;
  switch (camera.model) {
    case CameraModel::kSimplePinhole:
      return p[0] * x + Eigen::Vector2d(p[1], p[2]);
    case CameraModel::kPinhole:
      return Eigen::Vector2d(p[0] * x(0) + p[2], p[1] * x(1) + p[3]);
    case CameraModel::kSimpleRadial:
      return p[0] * (1.0 + p[3] * r2) * x + Eigen::Vector2d(p[1], p[2]);
    case CameraModel::kRadial:
      return p[0] * (1.0 + p[3] * r2 + p[4] * r2 * r2) * x + Eigen::Vector2d(p[1], p[2]);
    case CameraModel::kOpenCv: {
      const double d = 1.0 + p[4] * r2 + p[5] * r2 * r2;
      const double xy = x(0) * x(1);
      const Eigen::Vector2d xd(d * x(0) + 2.0 * p[6] * xy + p[7] * (r2 + 2.0 * x(0) * x(0)),
                               d * x(1) + p[6] * (r2 + 2.0 * x(1) * x(1)) + 2.0 * p[7] * xy);
      return Eigen::Vector2d(p[0] * xd(0) + p[2], p[1] * xd(1) + p[3]);
    }
  }
  throw std::logic_error("not used");
}

// Three cameras (SIMPLE_RADIAL; RADIAL; PINHOLE with fx = 480 and the given fy), eight images
// on a line looking along +z, 40 points ahead with noisy pixels; image i uses camera i % 3.
// With fy != 480 the RADIAL camera is an OPENCV one with the same radial terms, the same
// fy / fx and tangential terms p1 = 0.002, p2 = -0.0015.
Model makeModel(std::uint32_t seed, double pinhole_fy = 480.0) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.5);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  Model m;
  m.cameras.push_back({7, CameraModel::kSimpleRadial, 640, 480, {500.0, 320.0, 240.0, 0.02}});
  if (pinhole_fy == 480.0) {
    m.cameras.push_back({3, CameraModel::kRadial, 640, 480, {520.0, 310.0, 250.0, -0.03, 0.01}});
  } else {
    m.cameras.push_back(
        {3,
         CameraModel::kOpenCv,
         640,
         480,
         {520.0, 520.0 * pinhole_fy / 480.0, 310.0, 250.0, -0.03, 0.01, 0.002, -0.0015}});
  }
  m.cameras.push_back({9, CameraModel::kPinhole, 640, 480, {480.0, pinhole_fy, 330.0, 230.0}});
  for (std::uint32_t i = 0; i < 8; ++i) {
    Image image;
    image.id = 10 + i;
    image.camera_id = m.cameras[i % 3].id;
    image.name = "image" + std::to_string(i) + ".png";
    const Eigen::Quaterniond q(Eigen::AngleAxisd(
        0.05 * uniform(rng), Eigen::Vector3d(uniform(rng), uniform(rng), 1.0).normalized()));
    image.cam_from_world.q_wxyz = Eigen::Vector4d(q.w(), q.x(), q.y(), q.z());
    image.cam_from_world.t = Eigen::Vector3d(-0.3 * i, 0.05 * uniform(rng), 0.1 * uniform(rng));
    m.images.push_back(image);
  }
  for (std::uint64_t j = 0; j < 40; ++j) {
    Point3D point;
    point.id = 100 + 2 * j;
    point.xyz = Eigen::Vector3d(3.0 * uniform(rng), 2.0 * uniform(rng), 8.0 + 4.0 * uniform(rng));
    for (Image& image : m.images) {
      const Camera& camera = image.camera_id == 7   ? m.cameras[0]
                             : image.camera_id == 3 ? m.cameras[1]
                                                    : m.cameras[2];
      const Eigen::Vector2d uv = colmapProject(camera, image.cam_from_world, point.xyz) +
                                 Eigen::Vector2d(noise(rng), noise(rng));
      point.track.push_back({image.id, static_cast<std::uint32_t>(image.points2d.size())});
      image.points2d.push_back({uv, point.id});
    }
    m.points.push_back(point);
  }
  return m;
}

const Camera& cameraOf(const Model& m, const Image& image) {
  for (const Camera& c : m.cameras)
    if (c.id == image.camera_id) return c;
  throw std::logic_error("no camera");
}

// 0.5 sum |COLMAP's projection - the pixel|^2 over every track element of the model.
double colmapCost(const Model& m) {
  double cost = 0.0;
  for (const Image& image : m.images) {
    for (const Point2D& p2 : image.points2d) {
      for (const Point3D& point : m.points) {
        if (point.id != p2.point3d_id) continue;
        cost += 0.5 * (colmapProject(cameraOf(m, image), image.cam_from_world, point.xyz) - p2.xy)
                          .squaredNorm();
      }
    }
  }
  return cost;
}

// The model adjusted from m, intrinsics refined or held, 100 iterations at most.
Model adjusted(const Model& m, bool refine, PointModel points, SolveReport* report) {
  BalMapping mapping;
  BalProblem p = toBalProblem(m, refine, &mapping);
  SolveOptions options;
  options.points = points;
  options.intrinsics_group = mapping.intrinsics_group;
  options.refined_intrinsics = mapping.refined_intrinsics;
  options.max_iterations = 100;
  *report = solveBundleAdjustment(&p, options);
  Model back = m;
  fromBalProblem(p, mapping, &back);
  return back;
}

// |d colmapCost / d t| at t = 0 by central differences, `move` perturbing a copy of m by t.
double slope(const Model& m, const std::function<void(Model*, double)>& move, double h) {
  Model plus = m, minus = m;
  move(&plus, h);
  move(&minus, -h);
  return std::abs(colmapCost(plus) - colmapCost(minus)) / (2.0 * h);
}

// m with every camera's focal length (fx and fy alike) times `factor`: a start away from the
// optimum for the refined intrinsics.
Model withFocalScaled(Model m, double factor) {
  for (Camera& c : m.cameras) {
    c.params[0] *= factor;
    if (c.model == CameraModel::kPinhole || c.model == CameraModel::kOpenCv) c.params[1] *= factor;
  }
  return m;
}

class BundleAdjustmentColmapFocal : public ::testing::TestWithParam<double> {};

// The residual is COLMAP's pixel error, also for a PINHOLE camera with fy != fx (the y row
// scaled by fy / fx, BalObservation::y_scale).
TEST_P(BundleAdjustmentColmapFocal, BalResidualIsColmapsReprojectionError) {
  const Model m = makeModel(1, GetParam());
  BalMapping mapping;
  const BalProblem p = toBalProblem(m, false, &mapping);
  ASSERT_EQ(p.numCameras(), 8);
  ASSERT_EQ(p.numPoints(), 40);
  ASSERT_EQ(p.numObservations(), 320);
  for (const BalObservation& o : p.observations) {
    const Image& image = m.images[mapping.image[static_cast<std::size_t>(o.camera)]];
    const Point3D& point = m.points[mapping.point[static_cast<std::size_t>(o.point)]];
    const Eigen::Vector2d predicted =
        colmapProject(cameraOf(m, image), image.cam_from_world, point.xyz);
    const Eigen::Vector2d observed =
        image.points2d[point.track[static_cast<std::size_t>(o.camera)].point2d_idx].xy;
    const std::optional<double> e2 =
        squaredReprojectionError(p, o, p.points[static_cast<std::size_t>(o.point)]);
    ASSERT_TRUE(e2.has_value());
    EXPECT_NEAR(std::sqrt(*e2), (predicted - observed).norm(), 1e-9);
    EXPECT_TRUE(inFront(p.camera(o.camera), p.points[static_cast<std::size_t>(o.point)]));
  }
  EXPECT_EQ(mapping.intrinsics_group, (std::vector<int>{0, 1, 2, 0, 1, 2, 0, 1}));
  for (const auto& refined : mapping.refined_intrinsics)
    EXPECT_EQ(refined, (std::array<bool, 3>{false, false, false}));
}

// With the intrinsics held, the adjusted model is a minimum of COLMAP's own objective
// (written from COLMAP's projection, not through the BAL mapping): its gradient with respect
// to every point, by central differences, vanishes to the solve's stopping tolerance (at most
// 0.033 px^2/m here). Weighting the y row wrongly (1 instead of fy / fx = 1.025) left
// 3.9 px^2/m (before the OPENCV camera had tangential terms); q1 = +p1 instead of -p1, 772.
TEST_P(BundleAdjustmentColmapFocal, AdjustedModelIsAMinimumOfColmapsObjective) {
  SolveReport r;
  const Model back = adjusted(makeModel(8, GetParam()), false, PointModel::kCartesian, &r);
  EXPECT_NEAR(colmapCost(back), r.final_cost, 1e-9 * r.final_cost);
  double worst = 0.0;
  for (std::size_t j = 0; j < back.points.size(); ++j) {
    for (int a = 0; a < 3; ++a) {
      const auto shift = [&](Model* x, double t) { x->points[j].xyz(a) += t; };
      worst = std::max(worst, slope(back, shift, 1e-6));
    }
  }
  EXPECT_LT(worst, 0.3) << "largest |d cost / d point| " << worst << " px^2/m";
}

// The same with every pose and the intrinsics refined (f with fy / fx held, the radial terms;
// OPENCV's p1, p2 held): the gradient of COLMAP's cost vanishes with respect to the points,
// the images' translations and rotations, and each camera's focal length and k1, to the
// solve's stopping tolerance (at most 0.06, 0.98, 1.2 and 0.3 here). A TangentialCost whose
// intrinsics columns were the unit inner cost's left 8.3 on the poses and 6.2 on f; one with
// q1 = +p1 instead of -p1, 436 on the points.
TEST_P(BundleAdjustmentColmapFocal, RefinedModelIsAMinimumOfColmapsObjective) {
  const Model m = withFocalScaled(makeModel(9, GetParam()), 1.01);
  SolveReport r;
  const Model back = adjusted(m, true, PointModel::kQuaternion, &r);
  EXPECT_EQ(r.termination, "CONVERGENCE");
  EXPECT_NEAR(colmapCost(back), r.final_cost, 1e-9 * r.final_cost);
  using Move = std::function<void(Model*, double)>;
  double points = 0.0, poses = 0.0, focal = 0.0, k1 = 0.0;
  const auto keepWorst = [&back](double* worst, const Move& move, double h) {
    *worst = std::max(*worst, slope(back, move, h));
  };
  for (std::size_t j = 0; j < back.points.size(); ++j) {
    for (int a = 0; a < 3; ++a)
      keepWorst(
          &points, [&](Model* x, double t) { x->points[j].xyz(a) += t; }, 1e-6);
  }
  for (std::size_t i = 0; i < back.images.size(); ++i) {
    for (int a = 0; a < 3; ++a) {
      const Move shift = [&](Model* x, double t) { x->images[i].cam_from_world.t(a) += t; };
      const Move rotate = [&](Model* x, double t) {  // by t radians about axis a
        Eigen::Vector4d& q = x->images[i].cam_from_world.q_wxyz;
        const Eigen::Quaterniond r =
            Eigen::Quaterniond(Eigen::AngleAxisd(t, Eigen::Vector3d::Unit(a))) *
            Eigen::Quaterniond(q(0), q(1), q(2), q(3));
        q = Eigen::Vector4d(r.w(), r.x(), r.y(), r.z());
      };
      keepWorst(&poses, shift, 1e-7);
      keepWorst(&poses, rotate, 1e-7);
    }
  }
  for (std::size_t c = 0; c < back.cameras.size(); ++c) {
    const CameraModel model = back.cameras[c].model;
    const bool two = model == CameraModel::kPinhole || model == CameraModel::kOpenCv;
    const Move scale_f = [&](Model* x, double t) {  // f (and fy with it) by 1 + t
      x->cameras[c].params[0] *= 1.0 + t;
      if (two) x->cameras[c].params[1] *= 1.0 + t;
    };
    keepWorst(&focal, scale_f, 1e-7);
    const std::size_t k = model == CameraModel::kOpenCv ? 4 : 3;
    if (model != CameraModel::kPinhole)
      keepWorst(
          &k1, [&](Model* x, double t) { x->cameras[c].params[k] += t; }, 1e-7);
  }
  EXPECT_LT(points, 0.3) << "px^2/m";
  EXPECT_LT(poses, 2.5) << "px^2 per m or rad";
  EXPECT_LT(focal, 2.5) << "px^2 per relative change of f";
  EXPECT_LT(k1, 2.5) << "px^2 per unit of k1";
}

INSTANTIATE_TEST_SUITE_P(FxEqualsFyAndNot, BundleAdjustmentColmapFocal,
                         ::testing::Values(480.0, 492.0));

TEST(BundleAdjustmentColmap, BackWithoutSolvingGivesTheModel) {
  const Model m = makeModel(2);
  BalMapping mapping;
  const BalProblem p = toBalProblem(m, true, &mapping);
  Model back = m;
  std::vector<std::uint64_t> at_infinity;
  fromBalProblem(p, mapping, &back, &at_infinity);
  EXPECT_TRUE(at_infinity.empty());
  for (std::size_t i = 0; i < m.images.size(); ++i) {
    EXPECT_LT((back.images[i].cam_from_world.q_wxyz - m.images[i].cam_from_world.q_wxyz).norm(),
              1e-14);
    EXPECT_LT((back.images[i].cam_from_world.t - m.images[i].cam_from_world.t).norm(), 1e-14);
  }
  for (std::size_t j = 0; j < m.points.size(); ++j) {
    EXPECT_EQ(back.points[j].xyz, m.points[j].xyz);
    EXPECT_GT(back.points[j].error, 0.0);
    EXPECT_LT(back.points[j].error, 3.0);
  }
  for (std::size_t c = 0; c < m.cameras.size(); ++c)
    EXPECT_EQ(back.cameras[c].params, m.cameras[c].params);
  EXPECT_EQ(mapping.refined_intrinsics[0], (std::array<bool, 3>{true, true, false}));
  EXPECT_EQ(mapping.refined_intrinsics[1], (std::array<bool, 3>{true, true, true}));
  EXPECT_EQ(mapping.refined_intrinsics[2], (std::array<bool, 3>{true, false, false}));
}

TEST(BundleAdjustmentColmap, PointAtInfinityIsWrittenFarAlongItsDirection) {
  const Model m = makeModel(3);
  BalMapping mapping;
  BalProblem p = toBalProblem(m, false, &mapping);
  const Eigen::Vector3d d = Eigen::Vector3d(0.1, -0.2, 1.0).normalized();
  p.points[5] = Eigen::Vector4d(d(0), d(1), d(2), 0.0);
  Model back = m;
  std::vector<std::uint64_t> at_infinity;
  fromBalProblem(p, mapping, &back, &at_infinity);
  ASSERT_EQ(at_infinity, std::vector<std::uint64_t>{m.points[5].id});
  const Eigen::Vector3d c = cameraCentre(p.camera(0));
  EXPECT_NEAR((back.points[5].xyz - c).norm(), kColmapInfinityDistance,
              1e-6 * kColmapInfinityDistance);
  EXPECT_LT(((back.points[5].xyz - c).normalized() - d).norm(), 1e-9);
  EXPECT_EQ(back.points[4].xyz, m.points[4].xyz);
}

TEST(BundleAdjustmentColmap, CamerasAndRigsTheAdjusterCannotTakeAreRefusedByName) {
  BalMapping mapping;
  Model m = makeModel(4);
  m.cameras[2].params[1] = 0.0;  // PINHOLE, fy = 0
  try {
    toBalProblem(m, false, &mapping);
    FAIL() << "PINHOLE with fy = 0 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(),
                HasSubstr("camera 9 is PINHOLE with a focal length that is not positive"));
  }
  m.cameras[2] = {9, CameraModel::kOpenCv, 640, 480, {-480, 480, 330, 230, 0, 0, 0.001, 0}};
  try {
    toBalProblem(m, false, &mapping);
    FAIL() << "OPENCV with fx < 0 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("camera 9 is OPENCV with a focal length that is not positive"));
  }
  m = makeModel(4);
  Rig rig;
  rig.id = 2;
  rig.ref_sensor = {0, 7};
  rig.sensors.push_back({{0, 3}, Rigid3{}});
  m.rigs.push_back(rig);
  EXPECT_THROW(toBalProblem(m, false, &mapping), std::invalid_argument);
}

// Refined f and radial terms, shared by the images of a camera; what the model lacks (k2 of
// SIMPLE_RADIAL, the distortion of PINHOLE) stays zero; the principal point never moves;
// PINHOLE's and OPENCV's fx and fy move together, their ratio held; OPENCV's p1, p2 are held.
TEST_P(BundleAdjustmentColmapFocal, SharedIntrinsicsStayShared) {
  const Model m = withFocalScaled(makeModel(5, GetParam()), 1.01);
  BalMapping mapping;
  BalProblem p = toBalProblem(m, true, &mapping);
  SolveOptions options;
  options.intrinsics_group = mapping.intrinsics_group;
  options.refined_intrinsics = mapping.refined_intrinsics;
  options.max_iterations = 30;
  const SolveReport r = solveBundleAdjustment(&p, options);
  EXPECT_EQ(r.termination, "CONVERGENCE");
  // At the noise (0.5 px per axis): the intrinsics absorbed the 1% focal error.
  EXPECT_GT(r.initial_rms_reprojection_error, 1.5);
  EXPECT_LT(r.rms_reprojection_error, 0.65);
  EXPECT_LT(r.final_cost, r.initial_cost);
  for (int i = 0; i < p.numCameras(); ++i) {
    const int g = mapping.intrinsics_group[static_cast<std::size_t>(i)];
    const int first = g;  // image g is the first of camera g
    for (int k = 6; k < 9; ++k) EXPECT_EQ(p.camera(i)[k], p.camera(first)[k]) << i << " " << k;
  }
  EXPECT_EQ(p.camera(0)[8], 0.0);  // SIMPLE_RADIAL: no k2
  EXPECT_EQ(p.camera(2)[7], 0.0);  // PINHOLE: no distortion
  EXPECT_EQ(p.camera(2)[8], 0.0);
  Model back = m;
  fromBalProblem(p, mapping, &back);
  for (std::size_t c = 0; c < m.cameras.size(); ++c) {
    EXPECT_NE(back.cameras[c].params[0], m.cameras[c].params[0]);
    const CameraModel model = m.cameras[c].model;
    const std::size_t cx = model == CameraModel::kPinhole || model == CameraModel::kOpenCv ? 2 : 1;
    EXPECT_EQ(back.cameras[c].params[cx], m.cameras[c].params[cx]);
  }
  EXPECT_NEAR(back.cameras[2].params[1] / back.cameras[2].params[0], GetParam() / 480.0, 1e-15);
  if (m.cameras[1].model == CameraModel::kOpenCv) {
    const std::vector<double>& k = back.cameras[1].params;
    EXPECT_NEAR(k[1] / k[0], GetParam() / 480.0, 1e-15);
    EXPECT_NE(k[4], m.cameras[1].params[4]);  // k1 refined
    EXPECT_EQ(k[6], m.cameras[1].params[6]);  // p1, p2 held
    EXPECT_EQ(k[7], m.cameras[1].params[7]);
  }
}

// Every point model minimizes the same objective: with the intrinsics shared and refined they
// reach the same cost. Inverse-depth residuals whose camera and anchor share a camera's
// intrinsics hold that block once, with both cameras' Jacobian columns summed (a wrong sum
// would stop the solve elsewhere).
TEST_P(BundleAdjustmentColmapFocal, SharedIntrinsicsSameOptimumForEveryPointModel) {
  const Model m = withFocalScaled(makeModel(7, GetParam()), 0.995);
  BalMapping mapping;
  const BalProblem start = toBalProblem(m, true, &mapping);
  std::vector<double> costs;
  for (const PointModel model :
       {PointModel::kCartesian, PointModel::kInverseDepth, PointModel::kQuaternion}) {
    BalProblem p = start;
    SolveOptions options;
    options.points = model;
    options.intrinsics_group = mapping.intrinsics_group;
    options.refined_intrinsics = mapping.refined_intrinsics;
    options.max_iterations = 100;
    const SolveReport r = solveBundleAdjustment(&p, options);
    EXPECT_EQ(r.termination, "CONVERGENCE") << toString(model);
    costs.push_back(r.final_cost);
  }
  EXPECT_NEAR(costs[1], costs[0], 1e-6 * costs[0]);
  EXPECT_NEAR(costs[2], costs[0], 1e-6 * costs[0]);
}

TEST(BundleAdjustmentColmap, HeldIntrinsicsDoNotMove) {
  Model m = makeModel(6);
  BalMapping mapping;
  BalProblem p = toBalProblem(m, false, &mapping);
  const BalProblem start = p;
  SolveOptions options;
  options.intrinsics_group = mapping.intrinsics_group;
  options.refined_intrinsics = mapping.refined_intrinsics;
  const SolveReport r = solveBundleAdjustment(&p, options);
  EXPECT_LE(r.final_cost, r.initial_cost);
  for (int i = 0; i < p.numCameras(); ++i)
    for (int k = 6; k < 9; ++k) EXPECT_EQ(p.camera(i)[k], start.camera(i)[k]);
}

// One group per camera, everything refined: the objective and the parameters are BAL's, so
// the split blocks must reach BAL's own solve (the split cost's Jacobians are the inner's).
TEST(BundleAdjustmentColmap, OneGroupPerCameraIsBalsOwnSolve) {
  const BalProblem start = makeSyntheticProblem(6, 80, 0.5, 11);
  BalProblem own = start;
  BalProblem split = start;
  SolveOptions options;
  options.max_iterations = 15;
  const SolveReport a = solveBundleAdjustment(&own, options);
  for (int i = 0; i < start.numCameras(); ++i) options.intrinsics_group.push_back(i);
  options.refined_intrinsics.assign(static_cast<std::size_t>(start.numCameras()),
                                    {true, true, true});
  const SolveReport b = solveBundleAdjustment(&split, options);
  EXPECT_EQ(a.iterations, b.iterations);
  EXPECT_NEAR(b.final_cost, a.final_cost, 1e-9 * a.final_cost);
  for (std::size_t k = 0; k < own.cameras.size(); ++k)
    EXPECT_NEAR(split.cameras[k], own.cameras[k], 1e-7 * (1.0 + std::abs(own.cameras[k])));
}

TEST(BundleAdjustmentColmap, IntrinsicsGroupsAreChecked) {
  BalProblem p = makeSyntheticProblem(3, 20, 0.5, 1);
  SolveOptions options;
  options.intrinsics_group = {0, 0};  // one entry short
  options.refined_intrinsics = {{false, false, false}};
  EXPECT_THROW(solveBundleAdjustment(&p, options), std::invalid_argument);
  options.intrinsics_group = {0, 1, 0};  // group 1 does not exist
  EXPECT_THROW(solveBundleAdjustment(&p, options), std::invalid_argument);
  options.intrinsics_group = {0, 0, 0};
  p.camera(1)[6] += 1.0;  // a group that does not start equal
  EXPECT_THROW(solveBundleAdjustment(&p, options), std::invalid_argument);
}

}  // namespace
}  // namespace quatfeat::bundle_adjustment::colmap
