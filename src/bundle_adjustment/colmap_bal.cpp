#include "bundle_adjustment/colmap_bal.hpp"

#include <cmath>
#include <optional>
#include <stdexcept>
#include <string>
#include <unordered_map>

#include <Eigen/Geometry>

namespace quatfeat::bundle_adjustment::colmap {
namespace {

// F = diag(1, -1, -1): COLMAP's camera frame (+z forward, y down) to BAL's (-z forward, y up).
const Eigen::Matrix3d& flip() {
  static const Eigen::Matrix3d f = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
  return f;
}

// The BAL intrinsics [f, k1, k2] of a COLMAP camera and which of them the model has, or a
// std::invalid_argument naming the camera. f is fx; y_scale = fy / fx is the observations'
// BalObservation::y_scale (1 but for PINHOLE and OPENCV cameras with fx != fy).
struct BalIntrinsics {
  std::array<double, 3> values{};
  std::array<bool, 3> present{};
  Eigen::Vector2d principal_point = Eigen::Vector2d::Zero();
  double y_scale = 1.0;
  Tangential tangential;  // OPENCV's p1, p2 in BAL's frame: q1 = -p1, q2 = p2
};

BalIntrinsics balIntrinsics(const Camera& camera) {
  const std::vector<double>& p = camera.params;
  const std::string name(cameraModelName(camera.model));
  if (p.size() != static_cast<std::size_t>(cameraModelNumParams(camera.model))) {
    throw std::invalid_argument("camera " + std::to_string(camera.id) + " (" + name + ") has " +
                                std::to_string(p.size()) + " parameters");
  }
  BalIntrinsics b;
  switch (camera.model) {
    case CameraModel::kSimplePinhole:
      b.values = {p[0], 0.0, 0.0};
      b.present = {true, false, false};
      b.principal_point = {p[1], p[2]};
      break;
    case CameraModel::kSimpleRadial:
      b.values = {p[0], p[3], 0.0};
      b.present = {true, true, false};
      b.principal_point = {p[1], p[2]};
      break;
    case CameraModel::kRadial:
      b.values = {p[0], p[3], p[4]};
      b.present = {true, true, true};
      b.principal_point = {p[1], p[2]};
      break;
    case CameraModel::kPinhole:
      b.values = {p[0], 0.0, 0.0};
      b.present = {true, false, false};
      b.principal_point = {p[2], p[3]};
      break;
    case CameraModel::kOpenCv:
      b.values = {p[0], p[4], p[5]};
      b.present = {true, true, true};
      b.principal_point = {p[2], p[3]};
      b.tangential = {-p[6], p[7]};
      break;
  }
  if (camera.model == CameraModel::kPinhole || camera.model == CameraModel::kOpenCv) {
    b.y_scale = p[1] / p[0];
    if (!(p[0] > 0.0 && p[1] > 0.0 && std::isfinite(b.y_scale) && b.y_scale > 0.0)) {
      throw std::invalid_argument("camera " + std::to_string(camera.id) + " is " + name +
                                  " with a focal length that is not positive");
    }
  }
  return b;
}

void setIntrinsics(const double* bal_camera, Camera* camera) {
  std::vector<double>& p = camera->params;
  const double f = bal_camera[6], k1 = bal_camera[7], k2 = bal_camera[8];
  switch (camera->model) {
    case CameraModel::kSimplePinhole:
      p[0] = f;
      break;
    case CameraModel::kSimpleRadial:
      p[0] = f;
      p[3] = k1;
      break;
    case CameraModel::kRadial:
      p[0] = f;
      p[3] = k1;
      p[4] = k2;
      break;
    case CameraModel::kPinhole:
    case CameraModel::kOpenCv: {  // f is fx; fy keeps its ratio to fx (toBalProblem)
      const double y_scale = p[1] / p[0];
      p[0] = f;
      p[1] = f * y_scale;
      if (camera->model == CameraModel::kOpenCv) {
        p[4] = k1;
        p[5] = k2;  // p1, p2 are held
      }
      break;
    }
  }
}

Eigen::Matrix3d rotationOf(const Eigen::Vector4d& q_wxyz) {
  return Eigen::Quaterniond(q_wxyz(0), q_wxyz(1), q_wxyz(2), q_wxyz(3))
      .normalized()
      .toRotationMatrix();
}

// cam_from_world of BAL camera block c, with the quaternion's sign that of `previous`.
Rigid3 colmapPose(const double* c, const Eigen::Vector4d& previous) {
  const Eigen::Vector3d w(c[0], c[1], c[2]);
  const double angle = w.norm();
  const Eigen::Matrix3d R_bal = angle > 0.0 ? Eigen::AngleAxisd(angle, w / angle).toRotationMatrix()
                                            : Eigen::Matrix3d::Identity();
  Rigid3 pose;
  const Eigen::Quaterniond q(flip() * R_bal);
  pose.q_wxyz = Eigen::Vector4d(q.w(), q.x(), q.y(), q.z());
  if (pose.q_wxyz.dot(previous) < 0.0) pose.q_wxyz = -pose.q_wxyz;
  pose.t = flip() * Eigen::Vector3d(c[3], c[4], c[5]);
  return pose;
}

}  // namespace

BalProblem toBalProblem(const Model& model, bool refine_intrinsics, BalMapping* mapping) {
  for (const Rig& rig : model.rigs) {
    if (!rig.sensors.empty()) {
      throw std::invalid_argument("rig " + std::to_string(rig.id) + " has " +
                                  std::to_string(rig.sensors.size() + 1) +
                                  " sensors; the bundle adjuster moves every image on its own "
                                  "and adjusts only single-sensor rigs");
    }
  }
  std::unordered_map<std::uint32_t, std::size_t> camera_index;
  std::vector<BalIntrinsics> intrinsics;
  for (std::size_t i = 0; i < model.cameras.size(); ++i) {
    camera_index[model.cameras[i].id] = i;
    intrinsics.push_back(balIntrinsics(model.cameras[i]));
  }
  *mapping = BalMapping{};
  for (const BalIntrinsics& b : intrinsics) {
    std::array<bool, 3> refined{};
    for (std::size_t k = 0; k < 3; ++k) refined[k] = refine_intrinsics && b.present[k];
    mapping->refined_intrinsics.push_back(refined);
  }

  BalProblem problem;
  std::unordered_map<std::uint32_t, std::size_t> image_index;
  for (std::size_t i = 0; i < model.images.size(); ++i) {
    const Image& image = model.images[i];
    const auto cam = camera_index.find(image.camera_id);
    if (cam == camera_index.end()) {
      throw std::invalid_argument("image " + std::to_string(image.id) + " has camera " +
                                  std::to_string(image.camera_id) + ", which the model lacks");
    }
    image_index[image.id] = i;
    mapping->image.push_back(i);
    mapping->intrinsics_group.push_back(static_cast<int>(cam->second));
    const Eigen::AngleAxisd aa(flip() * rotationOf(image.cam_from_world.q_wxyz));
    const Eigen::Vector3d w = aa.angle() * aa.axis();
    const Eigen::Vector3d t = flip() * image.cam_from_world.t;
    const BalIntrinsics& b = intrinsics[cam->second];
    problem.tangential.push_back(b.tangential);
    problem.cameras.insert(problem.cameras.end(), {w(0), w(1), w(2), t(0), t(1), t(2), b.values[0],
                                                   b.values[1], b.values[2]});
  }
  for (std::size_t j = 0; j < model.points.size(); ++j) {
    const Point3D& point = model.points[j];
    mapping->point.push_back(j);
    problem.points.emplace_back(point.xyz(0), point.xyz(1), point.xyz(2), 1.0);
    for (const TrackElement& e : point.track) {
      const auto im = image_index.find(e.image_id);
      if (im == image_index.end() || e.point2d_idx >= model.images[im->second].points2d.size()) {
        throw std::invalid_argument("point " + std::to_string(point.id) +
                                    " has a track element the model's images lack");
      }
      const Image& image = model.images[im->second];
      const Eigen::Vector2d& uv = image.points2d[e.point2d_idx].xy;
      const BalIntrinsics& b = intrinsics[camera_index.at(image.camera_id)];
      const Eigen::Vector2d& c = b.principal_point;
      problem.observations.push_back({static_cast<int>(im->second), static_cast<int>(j),
                                      uv(0) - c(0), -(uv(1) - c(1)) / b.y_scale, b.y_scale});
    }
  }
  bool any_tangential = false;
  for (const Tangential& t : problem.tangential) any_tangential = any_tangential || !t.none();
  if (!any_tangential) problem.tangential.clear();  // BAL's own projection everywhere
  return problem;
}

void fromBalProblem(const BalProblem& problem, const BalMapping& mapping, Model* model,
                    std::vector<std::uint64_t>* points_at_infinity) {
  std::unordered_map<std::uint32_t, std::size_t> camera_index;
  for (std::size_t i = 0; i < model->cameras.size(); ++i) camera_index[model->cameras[i].id] = i;
  std::vector<bool> intrinsics_written(model->cameras.size(), false);
  std::unordered_map<std::uint32_t, const Rigid3*> pose_of_image;
  for (int i = 0; i < problem.numCameras(); ++i) {
    Image& image = model->images[mapping.image[static_cast<std::size_t>(i)]];
    image.cam_from_world = colmapPose(problem.camera(i), image.cam_from_world.q_wxyz);
    pose_of_image[image.id] = &image.cam_from_world;
    const std::size_t c = camera_index.at(image.camera_id);
    if (!intrinsics_written[c]) {  // the images of one camera share its intrinsics
      setIntrinsics(problem.camera(i), &model->cameras[c]);
      intrinsics_written[c] = true;
    }
  }
  for (Frame& frame : model->frames) {
    for (const FrameData& d : frame.data) {
      if (d.sensor.type != 0) continue;  // a camera's image
      const auto it = pose_of_image.find(static_cast<std::uint32_t>(d.data_id));
      if (it != pose_of_image.end()) frame.rig_from_world = *it->second;
    }
  }
  const std::vector<int> first = firstObservingCameras(problem);
  std::vector<double> error_sum(problem.points.size(), 0.0);
  std::vector<int> count(problem.points.size(), 0);
  for (const BalObservation& o : problem.observations) {
    const auto j = static_cast<std::size_t>(o.point);
    if (const std::optional<double> e2 = squaredReprojectionError(problem, o, problem.points[j])) {
      error_sum[j] += std::sqrt(*e2);
      ++count[j];
    }
  }
  for (std::size_t j = 0; j < problem.points.size(); ++j) {
    Point3D& point = model->points[mapping.point[j]];
    const Eigen::Vector4d& X = problem.points[j];
    const double* camera = first[j] >= 0 ? problem.camera(first[j]) : nullptr;
    point.xyz = balFilePoint(X, camera);
    const Eigen::Vector3d direct = X.head<3>() / X(3);
    if (X(3) == 0.0 || !direct.allFinite()) {
      if (points_at_infinity != nullptr) points_at_infinity->push_back(point.id);
    }
    point.error = count[j] > 0 ? error_sum[j] / count[j] : -1.0;
  }
}

}  // namespace quatfeat::bundle_adjustment::colmap
