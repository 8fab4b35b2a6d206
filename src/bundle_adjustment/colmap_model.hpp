// A COLMAP sparse model (cameras, images, points3D and COLMAP 4's rigs and frames), read
// and written in COLMAP's text (.txt) and binary (.bin) formats, beside the BAL reader.
// Only the data is held: poses are world-to-camera (cam_from_world) as COLMAP stores them,
// points are Cartesian, and nothing here projects or adjusts (colmap_bal.hpp maps a model to
// a BalProblem and back).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

namespace quatfeat::bundle_adjustment::colmap {

/// The camera models this reader accepts, with COLMAP's model ids as values. Any other model
/// (a valid COLMAP one such as FISHEYE, or an unknown name or id) is a ColmapParseError that
/// names it.
enum class CameraModel : int {
  kSimplePinhole = 0,  // f, cx, cy
  kPinhole = 1,        // fx, fy, cx, cy
  kSimpleRadial = 2,   // f, cx, cy, k
  kRadial = 3,         // f, cx, cy, k1, k2
  kOpenCv = 4,         // fx, fy, cx, cy, k1, k2, p1, p2
};

/// COLMAP's name of the model ("SIMPLE_PINHOLE", ...).
std::string_view cameraModelName(CameraModel model);
/// The number of parameters COLMAP stores for the model.
int cameraModelNumParams(CameraModel model);
/// The model called `name`; empty for a name this reader does not accept.
std::optional<CameraModel> cameraModelFromName(std::string_view name);
/// The model with COLMAP id `id`; empty for an id this reader does not accept.
std::optional<CameraModel> cameraModelFromId(int id);

struct Camera {
  std::uint32_t id = 0;
  CameraModel model = CameraModel::kSimplePinhole;
  std::uint64_t width = 0;
  std::uint64_t height = 0;
  std::vector<double> params;  // cameraModelNumParams(model) of them
};

/// COLMAP's id of "no 3D point" for a 2D point (std::numeric_limits<uint64_t>::max(),
/// written as -1 in the text format).
inline constexpr std::uint64_t kInvalidPoint3DId = std::numeric_limits<std::uint64_t>::max();

struct Point2D {
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();  // pixels, COLMAP's convention (origin at
                                                 // the corner of the first pixel)
  std::uint64_t point3d_id = kInvalidPoint3DId;
};

/// A rigid transform target_from_source: x_target = R(q) x_source + t, with the unit
/// quaternion q = [qw, qx, qy, qz] (Hamilton, COLMAP's order in its files).
struct Rigid3 {
  Eigen::Vector4d q_wxyz{1.0, 0.0, 0.0, 0.0};
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
};

struct Image {
  std::uint32_t id = 0;
  Rigid3 cam_from_world;
  std::uint32_t camera_id = 0;
  std::string name;
  std::vector<Point2D> points2d;
};

struct TrackElement {
  std::uint32_t image_id = 0;
  std::uint32_t point2d_idx = 0;
};

struct Point3D {
  std::uint64_t id = 0;
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();
  std::array<std::uint8_t, 3> rgb{0, 0, 0};
  double error = -1.0;  // COLMAP's mean reprojection error, -1 when unknown
  std::vector<TrackElement> track;
};

/// COLMAP 4's sensor of a rig; only cameras are read (type 0, "CAMERA"), other sensor types
/// are kept as their type id.
struct SensorId {
  int type = 0;  // 0 CAMERA, 1 IMU, ... as COLMAP numbers them
  std::uint32_t id = 0;
};

struct RigSensor {
  SensorId sensor;
  std::optional<Rigid3> sensor_from_rig;  // empty when COLMAP has no pose for it
};

/// The ref_sensor type of a rig without sensors (COLMAP writes such a rig as NUM_SENSORS 0,
/// with no reference sensor); its id is then 0.
inline constexpr int kNoSensorType = -1;

struct Rig {
  std::uint32_t id = 0;
  SensorId ref_sensor;             // type kNoSensorType for a rig without sensors
  std::vector<RigSensor> sensors;  // the non-reference sensors
};

struct FrameData {
  SensorId sensor;
  std::uint64_t data_id = 0;  // the image id for a camera
};

struct Frame {
  std::uint32_t id = 0;
  std::uint32_t rig_id = 0;
  Rigid3 rig_from_world;
  std::vector<FrameData> data;
};

/// A sparse model in file order. rigs and frames are empty for a model written without them
/// (COLMAP before 3.12); has_rigs_and_frames says whether the files were there (writeModel
/// writes them back only then).
struct Model {
  std::vector<Camera> cameras;
  std::vector<Image> images;
  std::vector<Point3D> points;
  std::vector<Rig> rigs;
  std::vector<Frame> frames;
  bool has_rigs_and_frames = false;
};

enum class Format { kText, kBinary };

/// A malformed, truncated, inconsistent or unreadable COLMAP model. what() is
/// "<file>:<line>: <problem>" for text and "<file>: byte <offset>: <problem>" for binary
/// ("<file>: <problem>" when neither applies). An std::invalid_argument: bad input, which
/// the apps report with exit code 2.
class ColmapParseError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// The format of the model in `dir`: binary when cameras.bin, images.bin and points3D.bin are
/// there, text when the .txt files are (binary first when both are). Throws ColmapParseError
/// naming the folder when neither set is complete.
Format detectFormat(const std::string& dir);

/// Reads the model in `dir` (detectFormat, or `format` when given). Checks every count,
/// that every number is finite, every id unique, every reference (an image's camera, a 2D
/// point's 3D point, a track element's image and 2D point index, a frame's rig and images)
/// resolves, and that tracks and 2D points agree both ways. Memory stays proportional to the
/// bytes read, whatever a count announces. Throws ColmapParseError naming the file and
/// line or byte offset.
Model readModel(const std::string& dir, std::optional<Format> format = std::nullopt);

/// Parses one file's text or bytes already in memory (`name` is used in messages), for the
/// fuzzer and the tests. `kind` is "cameras", "images", "points3D", "rigs" or "frames";
/// the parsed part is stored into *model (the cross-file checks are readModel's).
void parseModelFile(std::string_view kind, const std::string& content, const std::string& name,
                    Format format, Model* model);

/// Cross-file checks of readModel on an assembled model; throws ColmapParseError
/// ("<dir>: ...") on the first inconsistency.
void validateModel(const Model& model, const std::string& dir);

/// Writes the model into `dir` (which must exist) in `format`: cameras, images, points3D,
/// and rigs and frames when model.has_rigs_and_frames (otherwise rigs and frames files of
/// that format already in `dir` are removed, so that readModel does not pick them up). Text
/// numbers carry 17 significant digits, so readModel gives back the model bit for bit. Throws
/// std::invalid_argument for a model validateModel rejects or a non-finite number (and, in
/// text, an image name formatModelFile rejects), std::runtime_error naming the file when it
/// cannot be written.
void writeModel(const Model& model, const std::string& dir, Format format);

/// The content writeModel gives the file of `kind` (as for parseModelFile), without the
/// cross-file checks: parseModelFile(kind, formatModelFile(kind, model, format), ...) gives
/// back that part of the model bit for bit. Throws std::invalid_argument for a record the
/// format cannot hold (a non-finite number, a wrong parameter count, an unknown sensor type,
/// in text an image name that is empty, has a line break or starts or ends with whitespace).
std::string formatModelFile(std::string_view kind, const Model& model, Format format);

}  // namespace quatfeat::bundle_adjustment::colmap
