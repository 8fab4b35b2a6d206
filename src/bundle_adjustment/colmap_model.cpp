#include "bundle_adjustment/colmap_model.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <new>
#include <sstream>
#include <unordered_map>
#include <unordered_set>

#include "common/output.hpp"

namespace quatfeat::bundle_adjustment::colmap {
namespace {

struct ModelInfo {
  CameraModel model;
  const char* name;
  int num_params;
  const char* params;
};

constexpr std::array<ModelInfo, 5> kModels{{
    {CameraModel::kSimplePinhole, "SIMPLE_PINHOLE", 3, "f, cx, cy"},
    {CameraModel::kPinhole, "PINHOLE", 4, "fx, fy, cx, cy"},
    {CameraModel::kSimpleRadial, "SIMPLE_RADIAL", 4, "f, cx, cy, k"},
    {CameraModel::kRadial, "RADIAL", 5, "f, cx, cy, k1, k2"},
    {CameraModel::kOpenCv, "OPENCV", 8, "fx, fy, cx, cy, k1, k2, p1, p2"},
}};

// COLMAP's other models by id (5, 6, ...), named in the messages that reject them.
constexpr std::array<const char*, 13> kOtherColmapModels{"OPENCV_FISHEYE",
                                                         "FULL_OPENCV",
                                                         "FOV",
                                                         "SIMPLE_RADIAL_FISHEYE",
                                                         "RADIAL_FISHEYE",
                                                         "THIN_PRISM_FISHEYE",
                                                         "RAD_TAN_THIN_PRISM_FISHEYE",
                                                         "SIMPLE_DIVISION",
                                                         "DIVISION",
                                                         "SIMPLE_FISHEYE",
                                                         "FISHEYE",
                                                         "EUCM",
                                                         "EQUIRECTANGULAR"};

const ModelInfo& info(CameraModel model) {
  for (const ModelInfo& m : kModels) {
    if (m.model == model) return m;
  }
  throw std::invalid_argument("colmap: not a camera model of this reader: " +
                              std::to_string(static_cast<int>(model)));
}

std::string acceptedModels() {
  std::string s = "the accepted models are";
  for (const ModelInfo& m : kModels) {
    s += std::string(m.model == CameraModel::kSimplePinhole ? " " : ", ") + m.name + " (" +
         std::to_string(static_cast<int>(m.model)) + ")";
  }
  return s;
}

std::string unsupportedModel(const std::string& what) {
  return "camera model " + what + " is not supported; " + acceptedModels();
}

constexpr int kCameraSensor = 0;
constexpr int kImuSensor = 1;

const char* sensorTypeName(int type) {
  if (type == kCameraSensor) return "CAMERA";
  if (type == kImuSensor) return "IMU";
  return nullptr;
}

std::string sensorText(const SensorId& s) {
  const char* name = sensorTypeName(s.type);
  return std::string(name != nullptr ? name : "sensor type " + std::to_string(s.type)) + " " +
         std::to_string(s.id);
}

// ---------------------------------------------------------------------------------------
// The model's files, and where each record was found (for the cross-file messages).

enum class Kind { kCameras, kImages, kPoints, kRigs, kFrames };
constexpr std::array<Kind, 5> kKinds{Kind::kCameras, Kind::kImages, Kind::kPoints, Kind::kRigs,
                                     Kind::kFrames};

const char* kindName(Kind kind) {
  constexpr std::array<const char*, 5> kNames{"cameras", "images", "points3D", "rigs", "frames"};
  return kNames[static_cast<std::size_t>(kind)];
}

std::optional<Kind> kindFromName(std::string_view name) {
  for (const Kind k : kKinds) {
    if (name == kindName(k)) return k;
  }
  return std::nullopt;
}

std::string fileName(Kind kind, Format format) {
  return std::string(kindName(kind)) + (format == Format::kText ? ".txt" : ".bin");
}

std::string joinPath(const std::string& dir, const std::string& file) {
  return (std::filesystem::path(dir) / file).string();
}

// Record i of a kind: a line (text) or a byte offset (binary) of a named file.
struct RecordPlaces {
  std::string file;
  Format format = Format::kText;
  std::vector<std::size_t> where;
};

// The prefix of a message about record `index` of `kind`: "<file>:<line>" or
// "<file>: byte <offset>" when readModel knows the place, "<dir>" otherwise.
class Locator {
 public:
  explicit Locator(std::string dir) : dir_(std::move(dir)) {}
  void set(Kind kind, RecordPlaces places) {
    places_[static_cast<std::size_t>(kind)] = std::move(places);
  }

  std::string at(Kind kind, std::size_t index) const {
    const RecordPlaces& p = places_[static_cast<std::size_t>(kind)];
    if (index >= p.where.size()) return dir_;
    return p.format == Format::kText ? p.file + ":" + std::to_string(p.where[index])
                                     : p.file + ": byte " + std::to_string(p.where[index]);
  }

  [[noreturn]] void fail(Kind kind, std::size_t index, const std::string& what) const {
    throw ColmapParseError(at(kind, index) + ": " + what);
  }

 private:
  std::string dir_;
  std::array<RecordPlaces, 5> places_;
};

// ---------------------------------------------------------------------------------------
// Text: records are lines (images take two), fields separated by spaces or tabs, '#' lines
// and blank lines skipped between records.

bool isBlank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

class TextSource {
 public:
  TextSource(const std::string& text, const std::string& name) : text_(text), name_(name) {}

  [[noreturn]] void fail(const std::string& what) const {
    throw ColmapParseError(name_ + ":" + std::to_string(line_) + ": " + what);
  }

  std::size_t begin(const char* /*records*/, std::size_t /*min_record_bytes*/) { return 0; }

  // Moves to the next line that holds data; false at the end of the text.
  bool nextRecord() {
    while (readLine()) {
      skipBlanks();
      if (pos_ < end_ && text_[pos_] != '#') return true;
    }
    return false;
  }

  // Moves to the line after the current one, whatever it holds (an image's 2D points).
  void nextLine(const char* what) {
    if (!readLine()) fail(std::string("unexpected end of file, expected ") + what);
  }

  std::size_t position() const { return line_; }
  void finish(const char* /*record*/) const {}

  std::uint32_t id32(const char* what) {
    return static_cast<std::uint32_t>(unsignedInt(what, UINT32_MAX));
  }
  std::uint64_t id64(const char* what) { return unsignedInt(what, UINT64_MAX); }
  std::uint8_t byte(const char* what) { return static_cast<std::uint8_t>(unsignedInt(what, 255)); }
  bool flag(const char* what) { return unsignedInt(what, 1) == 1; }
  std::uint32_t count32(const char* what) { return id32(what); }

  std::uint64_t point3dId(const char* what) {
    skipBlanks();
    if (end_ - pos_ >= 2 && text_.compare(pos_, 2, "-1") == 0 &&
        (end_ - pos_ == 2 || isBlank(text_[pos_ + 2]))) {
      pos_ += 2;
      return kInvalidPoint3DId;
    }
    return id64(what);
  }

  // std::from_chars: locale-independent and correctly rounded, so %.17g text reads back bit
  // for bit. A leading '+' (which from_chars does not take) is accepted as strtod would.
  double real(const char* what) {
    const std::string_view t = token(what);
    const bool plus = t.size() > 1 && t[0] == '+' && t[1] != '-' && t[1] != '+';
    double v = 0.0;
    const auto [stop, ec] = std::from_chars(t.data() + (plus ? 1 : 0), t.data() + t.size(), v);
    if ((ec != std::errc() && ec != std::errc::result_out_of_range) ||
        stop != t.data() + t.size()) {
      fail(std::string("expected ") + what + " (a number), found '" + std::string(t) + "'");
    }
    if (ec == std::errc::result_out_of_range) {
      fail(std::string(what) + " is out of the range of a double: '" + std::string(t) + "'");
    }
    if (!std::isfinite(v)) fail(std::string(what) + " is not finite: '" + std::string(t) + "'");
    return v;
  }

  int sensorType(const char* what) {
    const std::string_view t = token(what);
    for (const int type : {kCameraSensor, kImuSensor}) {
      if (t == sensorTypeName(type)) return type;
    }
    fail(std::string(what) + " '" + std::string(t) + "' is not CAMERA or IMU");
  }

  CameraModel cameraModel() {
    const std::string_view t = token("the camera model");
    if (const auto m = cameraModelFromName(t)) return *m;
    const bool colmap =
        std::find_if(kOtherColmapModels.begin(), kOtherColmapModels.end(),
                     [t](const char* n) { return t == n; }) != kOtherColmapModels.end();
    fail(unsupportedModel(std::string(t) + (colmap ? "" : " (not a COLMAP model)")));
  }

  void params(CameraModel model, std::vector<double>* out) {
    const ModelInfo& m = info(model);
    const std::size_t found = tokensLeft();
    if (found != static_cast<std::size_t>(m.num_params)) {
      fail(std::string(m.name) + " takes " + std::to_string(m.num_params) + " parameters (" +
           m.params + "), the line has " + std::to_string(found));
    }
    for (int i = 0; i < m.num_params; ++i) out->push_back(real("a camera parameter"));
  }

  // The rest of the line without the whitespace around it (names may hold spaces).
  std::string imageName() {
    skipBlanks();
    std::size_t stop = end_;
    while (stop > pos_ && isBlank(text_[stop - 1])) --stop;
    if (stop == pos_) fail("expected the image name, the line ends");
    std::string name = text_.substr(pos_, stop - pos_);
    if (name.find('\0') != std::string::npos) fail("the image name holds a NUL byte");
    pos_ = end_;
    return name;
  }

  void beginImagePoints() { nextLine("the line of the image's 2D points"); }

  // Text lists run to the end of the line, `fields` numbers per element.
  std::uint64_t listLength(const char* what, std::size_t fields, std::size_t /*bytes*/) {
    const std::size_t n = tokensLeft();
    if (n % fields != 0) {
      fail(std::string("the ") + what + " take " + std::to_string(fields) +
           " numbers each, the line has " + std::to_string(n));
    }
    return n / fields;
  }
  // At most the tokens left on the line.
  std::size_t reserveFor(std::uint64_t n, std::size_t /*bytes*/) const {
    return static_cast<std::size_t>(std::min<std::uint64_t>(n, tokensLeft()));
  }

  void endRecord(const char* what) {
    skipBlanks();
    if (pos_ < end_) {
      fail("unexpected '" + std::string(token("")) + "' after " + what);
    }
  }

 private:
  bool readLine() {
    if (next_ >= text_.size()) return false;
    pos_ = next_;
    const std::size_t nl = text_.find('\n', pos_);
    end_ = nl == std::string::npos ? text_.size() : nl;
    next_ = end_ + 1;
    ++line_;
    return true;
  }

  void skipBlanks() {
    while (pos_ < end_ && isBlank(text_[pos_])) ++pos_;
  }

  std::string_view token(const char* what) {
    skipBlanks();
    if (pos_ >= end_) fail(std::string("expected ") + what + ", the line ends");
    const std::size_t start = pos_;
    while (pos_ < end_ && !isBlank(text_[pos_])) ++pos_;
    return std::string_view(text_).substr(start, pos_ - start);
  }

  std::size_t tokensLeft() const {
    std::size_t n = 0;
    bool in_token = false;
    for (std::size_t i = pos_; i < end_; ++i) {
      const bool blank = isBlank(text_[i]);
      if (!blank && !in_token) ++n;
      in_token = !blank;
    }
    return n;
  }

  std::uint64_t unsignedInt(const char* what, std::uint64_t max) {
    const std::string_view t = token(what);
    std::uint64_t v = 0;
    const auto [stop, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (ec == std::errc::result_out_of_range || (ec == std::errc() && v > max)) {
      fail(std::string(what) + " " + std::string(t) + " is out of range [0, " +
           std::to_string(max) + "]");
    }
    if (ec != std::errc() || stop != t.data() + t.size()) {
      fail(std::string("expected ") + what + " (an integer >= 0), found '" + std::string(t) + "'");
    }
    return v;
  }

  const std::string& text_;
  const std::string& name_;
  std::size_t pos_ = 0;   // in the current line
  std::size_t end_ = 0;   // of the current line
  std::size_t next_ = 0;  // start of the next line
  std::size_t line_ = 0;  // number of the current line
};

// ---------------------------------------------------------------------------------------
// Binary: a little-endian uint64 count, then the records back to back.

class BinarySource {
 public:
  BinarySource(const std::string& bytes, const std::string& name) : bytes_(bytes), name_(name) {}

  [[noreturn]] void fail(const std::string& what) const {
    throw ColmapParseError(name_ + ": byte " + std::to_string(field_) + ": " + what);
  }

  // Reads the count of records; returns how many to reserve (no more than the bytes hold).
  std::size_t begin(const char* records, std::size_t min_record_bytes) {
    count_ = unsignedLe<std::uint64_t>((std::string("the number of ") + records).c_str());
    return reserveFor(count_, min_record_bytes);
  }

  bool nextRecord() {
    if (done_ == count_) return false;
    ++done_;
    record_ = pos_;
    return true;
  }

  std::size_t position() const { return record_; }

  void finish(const char* record) {
    field_ = pos_;
    if (pos_ != bytes_.size()) {
      fail(std::to_string(bytes_.size() - pos_) + " bytes follow the last " + record +
           " (is the count right?)");
    }
  }

  std::uint32_t id32(const char* what) { return unsignedLe<std::uint32_t>(what); }
  std::uint64_t id64(const char* what) { return unsignedLe<std::uint64_t>(what); }
  std::uint8_t byte(const char* what) { return unsignedLe<std::uint8_t>(what); }
  std::uint32_t count32(const char* what) { return id32(what); }
  std::uint64_t point3dId(const char* what) { return id64(what); }

  bool flag(const char* what) {
    const std::uint8_t v = byte(what);
    if (v > 1) fail(std::string(what) + " is " + std::to_string(v) + ", not 0 or 1");
    return v == 1;
  }

  double real(const char* what) {
    const std::uint64_t bits = unsignedLe<std::uint64_t>(what);
    double v = 0.0;
    std::memcpy(&v, &bits, sizeof v);
    if (!std::isfinite(v)) fail(std::string(what) + " is not finite");
    return v;
  }

  int sensorType(const char* what) {
    const auto type = static_cast<std::int32_t>(unsignedLe<std::uint32_t>(what));
    if (sensorTypeName(type) == nullptr) {
      fail(std::string(what) + " " + std::to_string(type) + " is not CAMERA (0) or IMU (1)");
    }
    return type;
  }

  CameraModel cameraModel() {
    const auto id = static_cast<std::int32_t>(unsignedLe<std::uint32_t>("the camera model id"));
    if (const auto m = cameraModelFromId(id)) return *m;
    const std::int64_t other = std::int64_t{id} - static_cast<std::int64_t>(kModels.size());
    fail(unsupportedModel(other >= 0 && other < static_cast<std::int64_t>(kOtherColmapModels.size())
                              ? std::string(kOtherColmapModels[static_cast<std::size_t>(other)]) +
                                    " (id " + std::to_string(id) + ")"
                              : "id " + std::to_string(id) + " (not a COLMAP model)"));
  }

  void params(CameraModel model, std::vector<double>* out) {
    for (int i = 0; i < info(model).num_params; ++i) out->push_back(real("a camera parameter"));
  }

  std::string imageName() {
    field_ = pos_;
    const std::size_t nul = bytes_.find('\0', pos_);
    if (nul == std::string::npos) fail("the image name has no terminating NUL byte");
    std::string name = bytes_.substr(pos_, nul - pos_);
    pos_ = nul + 1;
    return name;
  }

  void beginImagePoints() {}

  std::uint64_t listLength(const char* what, std::size_t /*fields*/, std::size_t /*bytes*/) {
    return id64((std::string("the number of ") + what).c_str());
  }

  // At most what the remaining bytes can hold at `bytes` each.
  std::size_t reserveFor(std::uint64_t n, std::size_t bytes) const {
    return static_cast<std::size_t>(std::min<std::uint64_t>(n, (bytes_.size() - pos_) / bytes));
  }

  void endRecord(const char* /*what*/) {}

 private:
  template <typename T>
  T unsignedLe(const char* what) {
    field_ = pos_;
    if (bytes_.size() - pos_ < sizeof(T)) {
      fail(std::string("the file ends inside ") + what + " (" +
           std::to_string(bytes_.size() - pos_) + " of " + std::to_string(sizeof(T)) + " bytes)");
    }
    std::uint64_t v = 0;
    for (std::size_t i = 0; i < sizeof(T); ++i) {
      v |= static_cast<std::uint64_t>(static_cast<unsigned char>(bytes_[pos_ + i])) << (8 * i);
    }
    pos_ += sizeof(T);
    return static_cast<T>(v);
  }

  const std::string& bytes_;
  const std::string& name_;
  std::size_t pos_ = 0;
  std::size_t field_ = 0;   // start of the field being read
  std::size_t record_ = 0;  // start of the current record
  std::uint64_t count_ = 0;
  std::uint64_t done_ = 0;
};

// ---------------------------------------------------------------------------------------
// The records, read from either source.

// Smallest binary records, for capping reserve() by the bytes left.
constexpr std::size_t kMinCameraBytes = 4 + 4 + 8 + 8 + 3 * 8;
constexpr std::size_t kMinImageBytes = 4 + 7 * 8 + 4 + 1 + 8;
constexpr std::size_t kPoint2DBytes = 2 * 8 + 8;
constexpr std::size_t kMinPointBytes = 8 + 3 * 8 + 3 + 8 + 8;
constexpr std::size_t kTrackElementBytes = 4 + 4;
constexpr std::size_t kMinRigBytes = 4 + 4;
constexpr std::size_t kMinRigSensorBytes = 4 + 4 + 1;
constexpr std::size_t kMinFrameBytes = 4 + 4 + 7 * 8 + 4;
constexpr std::size_t kFrameDataBytes = 4 + 4 + 8;

// A list of n elements, read() each; what is reserved is capped by the bytes left.
template <class Element, class Source, class Read>
std::vector<Element> readList(Source& src, std::uint64_t n, std::size_t min_bytes, Read read) {
  std::vector<Element> out;
  out.reserve(src.reserveFor(n, min_bytes));
  for (std::uint64_t k = 0; k < n; ++k) out.push_back(read());
  return out;
}

template <class Source>
Rigid3 readRigid(Source& src) {
  Rigid3 r;
  for (int i = 0; i < 4; ++i) r.q_wxyz(i) = src.real("a quaternion coefficient");
  if (r.q_wxyz.cwiseAbs().maxCoeff() == 0.0) src.fail("the quaternion is zero (no rotation)");
  for (int i = 0; i < 3; ++i) r.t(i) = src.real("a translation coefficient");
  return r;
}

template <class Source>
SensorId readSensor(Source& src) {
  SensorId s;
  s.type = src.sensorType("the sensor type");
  s.id = src.id32("the sensor id");
  return s;
}

template <class Source>
Camera readCamera(Source& src) {
  Camera c;
  c.id = src.id32("the camera id");
  c.model = src.cameraModel();
  c.width = src.id64("the width");
  c.height = src.id64("the height");
  src.params(c.model, &c.params);
  return c;
}

template <class Source>
Image readImage(Source& src) {
  Image im;
  im.id = src.id32("the image id");
  im.cam_from_world = readRigid(src);
  im.camera_id = src.id32("the camera id");
  im.name = src.imageName();
  src.beginImagePoints();
  const std::uint64_t n = src.listLength("2D points", 3, kPoint2DBytes);
  im.points2d = readList<Point2D>(src, n, kPoint2DBytes, [&src] {
    Point2D p;
    p.xy(0) = src.real("a 2D point x");
    p.xy(1) = src.real("a 2D point y");
    p.point3d_id = src.point3dId("a 3D point id");
    return p;
  });
  return im;
}

template <class Source>
Point3D readPoint(Source& src) {
  Point3D p;
  p.id = src.id64("the 3D point id");
  for (int i = 0; i < 3; ++i) p.xyz(i) = src.real("a coordinate");
  for (std::uint8_t& c : p.rgb) c = src.byte("a colour component");
  p.error = src.real("the error");
  const std::uint64_t n = src.listLength("track elements", 2, kTrackElementBytes);
  p.track = readList<TrackElement>(src, n, kTrackElementBytes, [&src] {
    TrackElement e;
    e.image_id = src.id32("a track's image id");
    e.point2d_idx = src.id32("a track's 2D point index");
    return e;
  });
  return p;
}

template <class Source>
Rig readRig(Source& src) {
  Rig r;
  r.id = src.id32("the rig id");
  const std::uint32_t n = src.count32("the number of sensors");
  if (n == 0) {
    r.ref_sensor = {kNoSensorType, 0};
    return r;
  }
  r.ref_sensor = readSensor(src);
  r.sensors = readList<RigSensor>(src, n - 1, kMinRigSensorBytes, [&src] {
    RigSensor s;
    s.sensor = readSensor(src);
    if (src.flag("the has-pose flag")) s.sensor_from_rig = readRigid(src);
    return s;
  });
  return r;
}

template <class Source>
Frame readFrame(Source& src) {
  Frame f;
  f.id = src.id32("the frame id");
  f.rig_id = src.id32("the rig id");
  f.rig_from_world = readRigid(src);
  const std::uint32_t n = src.count32("the number of data ids");
  f.data = readList<FrameData>(src, n, kFrameDataBytes, [&src] {
    FrameData d;
    d.sensor = readSensor(src);
    d.data_id = src.id64("a data id");
    return d;
  });
  return f;
}

// Every record of a file; `where` (when given) gets each record's line or byte offset.
template <class Record, class Source, class Read>
std::vector<Record> readRecords(Source& src, const char* records, const char* record,
                                std::size_t min_record_bytes, std::vector<std::size_t>* where,
                                Read read) {
  std::vector<Record> out;
  out.reserve(src.begin(records, min_record_bytes));
  while (src.nextRecord()) {
    if (where != nullptr) where->push_back(src.position());
    out.push_back(read(src));
    src.endRecord(record);
  }
  src.finish(record);
  return out;
}

template <class Source>
void parseKind(Kind kind, Source& src, Model* model, std::vector<std::size_t>* where) {
  switch (kind) {
    case Kind::kCameras:
      model->cameras =
          readRecords<Camera>(src, "cameras", "camera", kMinCameraBytes, where, readCamera<Source>);
      break;
    case Kind::kImages:
      model->images =
          readRecords<Image>(src, "images", "image", kMinImageBytes, where, readImage<Source>);
      break;
    case Kind::kPoints:
      model->points = readRecords<Point3D>(src, "3D points", "3D point", kMinPointBytes, where,
                                           readPoint<Source>);
      break;
    case Kind::kRigs:
      model->rigs = readRecords<Rig>(src, "rigs", "rig", kMinRigBytes, where, readRig<Source>);
      model->has_rigs_and_frames = true;
      break;
    case Kind::kFrames:
      model->frames =
          readRecords<Frame>(src, "frames", "frame", kMinFrameBytes, where, readFrame<Source>);
      model->has_rigs_and_frames = true;
      break;
  }
}

Kind checkedKind(std::string_view kind, const std::string& name) {
  if (const auto k = kindFromName(kind)) return *k;
  throw ColmapParseError(name + ": unknown model file kind '" + std::string(kind) +
                         "' (cameras, images, points3D, rigs or frames)");
}

void parseFile(Kind kind, const std::string& content, const std::string& name, Format format,
               Model* model, std::vector<std::size_t>* where) {
  try {
    if (format == Format::kText) {
      TextSource src(content, name);
      parseKind(kind, src, model, where);
    } else {
      BinarySource src(content, name);
      parseKind(kind, src, model, where);
    }
  } catch (const std::bad_alloc&) {
    throw ColmapParseError(name + ": not enough memory to read the file (" +
                           std::to_string(content.size()) + " bytes)");
  }
}

// ---------------------------------------------------------------------------------------
// Checks. Per record: what a file can hold (finite numbers, parameter counts, sensor types,
// ids other than COLMAP's invalid ones). Across records and files: unique ids and resolved
// references.

bool isRotation(const Eigen::Vector4d& q) { return q.allFinite() && q.cwiseAbs().maxCoeff() > 0.0; }

void checkRigid(const Rigid3& r, const char* what, const Locator& at, Kind kind, std::size_t i) {
  if (!isRotation(r.q_wxyz) || !r.t.allFinite()) {
    at.fail(kind, i, std::string(what) + " is not finite or its quaternion is zero");
  }
}

void checkSensorType(const SensorId& s, const Locator& at, Kind kind, std::size_t i) {
  if (sensorTypeName(s.type) == nullptr) {
    at.fail(kind, i, "sensor type " + std::to_string(s.type) + " is not CAMERA (0) or IMU (1)");
  }
}

void checkRecords(Kind kind, const Model& m, const Locator& at) {
  switch (kind) {
    case Kind::kCameras:
      for (std::size_t i = 0; i < m.cameras.size(); ++i) {
        const Camera& c = m.cameras[i];
        if (!cameraModelFromId(static_cast<int>(c.model))) {
          at.fail(kind, i,
                  "camera " + std::to_string(c.id) + ": " +
                      unsupportedModel("id " + std::to_string(static_cast<int>(c.model))));
        }
        const ModelInfo& mi = info(c.model);
        if (c.params.size() != static_cast<std::size_t>(mi.num_params)) {
          at.fail(kind, i,
                  "camera " + std::to_string(c.id) + ": " + mi.name + " takes " +
                      std::to_string(mi.num_params) + " parameters, it has " +
                      std::to_string(c.params.size()));
        }
        for (const double v : c.params) {
          if (!std::isfinite(v)) {
            at.fail(kind, i, "camera " + std::to_string(c.id) + ": a parameter is not finite");
          }
        }
      }
      break;
    case Kind::kImages:
      for (std::size_t i = 0; i < m.images.size(); ++i) {
        const Image& im = m.images[i];
        checkRigid(im.cam_from_world, ("image " + std::to_string(im.id) + ": the pose").c_str(), at,
                   kind, i);
        if (im.name.find('\0') != std::string::npos) {
          at.fail(kind, i, "image " + std::to_string(im.id) + ": the name holds a NUL byte");
        }
        for (const Point2D& p : im.points2d) {
          if (!p.xy.allFinite()) {
            at.fail(kind, i, "image " + std::to_string(im.id) + ": a 2D point is not finite");
          }
        }
      }
      break;
    case Kind::kPoints:
      for (std::size_t i = 0; i < m.points.size(); ++i) {
        const Point3D& p = m.points[i];
        if (!p.xyz.allFinite() || !std::isfinite(p.error)) {
          at.fail(kind, i, "3D point " + std::to_string(p.id) + " is not finite");
        }
      }
      break;
    case Kind::kRigs:
      for (std::size_t i = 0; i < m.rigs.size(); ++i) {
        const Rig& r = m.rigs[i];
        if (r.ref_sensor.type == kNoSensorType) {
          if (!r.sensors.empty() || r.ref_sensor.id != 0) {
            at.fail(kind, i,
                    "rig " + std::to_string(r.id) +
                        ": a rig without a reference sensor has no sensors (and ref id 0)");
          }
          continue;
        }
        checkSensorType(r.ref_sensor, at, kind, i);
        for (const RigSensor& s : r.sensors) {
          checkSensorType(s.sensor, at, kind, i);
          if (s.sensor_from_rig) {
            checkRigid(*s.sensor_from_rig,
                       ("rig " + std::to_string(r.id) + ": a sensor pose").c_str(), at, kind, i);
          }
        }
      }
      break;
    case Kind::kFrames:
      for (std::size_t i = 0; i < m.frames.size(); ++i) {
        const Frame& f = m.frames[i];
        checkRigid(f.rig_from_world, ("frame " + std::to_string(f.id) + ": the pose").c_str(), at,
                   kind, i);
        for (const FrameData& d : f.data) checkSensorType(d.sensor, at, kind, i);
      }
      break;
  }
}

// id -> index of its record, failing on COLMAP's invalid id and on an id used twice.
template <class Record, class Id>
std::unordered_map<Id, std::size_t> indexIds(const std::vector<Record>& records, Id invalid,
                                             const char* what, Kind kind, const Locator& at) {
  std::unordered_map<Id, std::size_t> index;
  for (std::size_t i = 0; i < records.size(); ++i) {
    const Id id = records[i].id;
    const auto fail = [&](const std::string& problem) {
      at.fail(kind, i, std::string(what) + " " + std::to_string(id) + ": " + problem);
    };
    if (id == invalid) fail("the id is COLMAP's invalid id");
    const auto [it, inserted] = index.emplace(id, i);
    if (!inserted) fail("the id is used twice (also at " + at.at(kind, it->second) + ")");
  }
  return index;
}

void checkPointsAgree(const Model& m, const std::unordered_map<std::uint32_t, std::size_t>& images,
                      const std::unordered_map<std::uint64_t, std::size_t>& points,
                      const Locator& at) {
  // claimed[i][k]: 2D point k of image i is listed by its 3D point's track.
  std::vector<std::vector<bool>> claimed(m.images.size());
  for (std::size_t i = 0; i < m.images.size(); ++i) claimed[i].resize(m.images[i].points2d.size());
  for (std::size_t j = 0; j < m.points.size(); ++j) {
    const Point3D& p = m.points[j];
    for (const TrackElement& e : p.track) {
      // The message is built only when one is needed (tracks are long).
      const auto fail = [&](const std::string& what) {
        at.fail(Kind::kPoints, j,
                "3D point " + std::to_string(p.id) + ": track element (image " +
                    std::to_string(e.image_id) + ", 2D point " + std::to_string(e.point2d_idx) +
                    "): " + what);
      };
      const auto it = images.find(e.image_id);
      if (it == images.end()) fail("the image does not exist");
      const Image& im = m.images[it->second];
      if (e.point2d_idx >= im.points2d.size()) {
        fail("the image has " + std::to_string(im.points2d.size()) + " 2D points");
      }
      const std::uint64_t seen = im.points2d[e.point2d_idx].point3d_id;
      if (seen != p.id) {
        fail("the 2D point refers to " + (seen == kInvalidPoint3DId
                                              ? std::string("no 3D point")
                                              : "3D point " + std::to_string(seen)));
      }
      std::vector<bool>::reference c = claimed[it->second][e.point2d_idx];
      if (c) fail("listed twice");
      c = true;
    }
  }
  for (std::size_t i = 0; i < m.images.size(); ++i) {
    const Image& im = m.images[i];
    for (std::size_t k = 0; k < im.points2d.size(); ++k) {
      const std::uint64_t id = im.points2d[k].point3d_id;
      if (id == kInvalidPoint3DId || claimed[i][k]) continue;
      const std::string what = "image " + std::to_string(im.id) + ": 2D point " +
                               std::to_string(k) + " refers to 3D point " + std::to_string(id);
      at.fail(Kind::kImages, i,
              what + (points.count(id) == 0 ? ", which does not exist"
                                            : ", whose track does not list it"));
    }
  }
}

void checkRigsAndFrames(const Model& m,
                        const std::unordered_map<std::uint32_t, std::size_t>& cameras,
                        const std::unordered_map<std::uint32_t, std::size_t>& images,
                        const Locator& at) {
  if (!m.has_rigs_and_frames) {
    if (!m.rigs.empty() || !m.frames.empty()) {
      throw ColmapParseError(at.at(Kind::kRigs, 0) +
                             ": the model has rigs or frames but has_rigs_and_frames is false");
    }
    return;
  }
  const auto rigs = indexIds(m.rigs, UINT32_MAX, "rig", Kind::kRigs, at);
  indexIds(m.frames, UINT32_MAX, "frame", Kind::kFrames, at);
  const auto sensorKey = [](const SensorId& s) {
    return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(s.type)) << 32) | s.id;
  };
  std::vector<std::unordered_set<std::uint64_t>> rig_sensors(m.rigs.size());
  for (std::size_t i = 0; i < m.rigs.size(); ++i) {
    const Rig& r = m.rigs[i];
    if (r.ref_sensor.type == kNoSensorType) continue;
    std::vector<SensorId> all{r.ref_sensor};
    for (const RigSensor& s : r.sensors) all.push_back(s.sensor);
    std::unordered_set<std::uint64_t>& keys = rig_sensors[i];
    for (const SensorId& s : all) {
      const std::string name = "rig " + std::to_string(r.id) + ": " + sensorText(s);
      if (s.type == kCameraSensor && cameras.count(s.id) == 0) {
        at.fail(Kind::kRigs, i, name + ": the camera does not exist");
      }
      if (!keys.insert(sensorKey(s)).second) {
        at.fail(Kind::kRigs, i, name + ": the sensor is listed twice");
      }
    }
  }
  std::unordered_map<std::uint32_t, std::uint32_t> frame_of_image;
  for (std::size_t i = 0; i < m.frames.size(); ++i) {
    const Frame& f = m.frames[i];
    const std::string name = "frame " + std::to_string(f.id) + ": ";
    const auto rig = rigs.find(f.rig_id);
    if (rig == rigs.end()) {
      at.fail(Kind::kFrames, i, name + "rig " + std::to_string(f.rig_id) + " does not exist");
    }
    const Rig& r = m.rigs[rig->second];
    for (const FrameData& d : f.data) {
      const auto fail = [&](const std::string& what) {
        at.fail(Kind::kFrames, i,
                name + sensorText(d.sensor) + " data " + std::to_string(d.data_id) + ": " + what);
      };
      if (rig_sensors[rig->second].count(sensorKey(d.sensor)) == 0) {
        fail("the sensor is not in rig " + std::to_string(r.id));
      }
      if (d.sensor.type != kCameraSensor) continue;
      const auto im = d.data_id <= UINT32_MAX ? images.find(static_cast<std::uint32_t>(d.data_id))
                                              : images.end();
      if (im == images.end()) fail("the image does not exist");
      const Image& image = m.images[im->second];
      if (image.camera_id != d.sensor.id) {
        fail("the image's camera is " + std::to_string(image.camera_id));
      }
      const auto [it, inserted] = frame_of_image.emplace(image.id, f.id);
      if (!inserted) fail("the image is also in frame " + std::to_string(it->second));
    }
  }
}

void validate(const Model& m, const Locator& at) {
  for (const Kind k : kKinds) checkRecords(k, m, at);
  const auto cameras = indexIds(m.cameras, UINT32_MAX, "camera", Kind::kCameras, at);
  const auto images = indexIds(m.images, UINT32_MAX, "image", Kind::kImages, at);
  const auto points = indexIds(m.points, kInvalidPoint3DId, "3D point", Kind::kPoints, at);
  for (std::size_t i = 0; i < m.images.size(); ++i) {
    const Image& im = m.images[i];
    if (cameras.count(im.camera_id) == 0) {
      at.fail(Kind::kImages, i,
              "image " + std::to_string(im.id) + ": camera " + std::to_string(im.camera_id) +
                  " does not exist");
    }
  }
  checkPointsAgree(m, images, points, at);
  checkRigsAndFrames(m, cameras, images, at);
}

// ---------------------------------------------------------------------------------------
// Writing: the same fields into text (numbers with 17 significant digits) or bytes.

class TextSink {
 public:
  void begin(const char* header, std::uint64_t count, const char* records) {
    out_ += header;
    out_ += "# Number of " + std::string(records) + ": " + std::to_string(count) + "\n";
  }
  void u32(std::uint32_t v) { field(std::to_string(v)); }
  void u64(std::uint64_t v) { field(std::to_string(v)); }
  void u8(std::uint8_t v) { field(std::to_string(v)); }
  void real(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.17g", v);
    field(buf);
  }
  void point3dId(std::uint64_t v) {
    if (v == kInvalidPoint3DId) {
      field("-1");
    } else {
      u64(v);
    }
  }
  void sensorType(int type) { field(sensorTypeName(type)); }
  void cameraModel(CameraModel m) { field(info(m).name); }
  void flag(bool b) { field(b ? "1" : "0"); }
  void count32(std::uint32_t n) { u32(n); }
  void listLength(std::uint64_t /*n*/) {}
  void name(const std::string& s) {
    if (s.empty() || s.find('\n') != std::string::npos || isBlank(s.front()) || isBlank(s.back())) {
      throw std::invalid_argument(
          "colmap: the image name '" + s +
          "' cannot be written as text (empty, a line break, or whitespace at an end)");
    }
    field(s);
  }
  void beginImagePoints() { endRecord(); }
  void endRecord() {
    out_ += '\n';
    first_ = true;
  }
  std::string take() { return std::move(out_); }

 private:
  void field(const std::string& s) {
    if (!first_) out_ += ' ';
    out_ += s;
    first_ = false;
  }
  std::string out_;
  bool first_ = true;
};

class BinarySink {
 public:
  void begin(const char* /*header*/, std::uint64_t count, const char* /*records*/) { u64(count); }
  void u32(std::uint32_t v) { le(v, 4); }
  void u64(std::uint64_t v) { le(v, 8); }
  void u8(std::uint8_t v) { le(v, 1); }
  void real(double v) {
    std::uint64_t bits = 0;
    std::memcpy(&bits, &v, sizeof v);
    le(bits, 8);
  }
  void point3dId(std::uint64_t v) { u64(v); }
  void sensorType(int type) { le(static_cast<std::uint32_t>(type), 4); }
  void cameraModel(CameraModel m) { le(static_cast<std::uint32_t>(m), 4); }
  void flag(bool b) { le(b ? 1 : 0, 1); }
  void count32(std::uint32_t n) { u32(n); }
  void listLength(std::uint64_t n) { u64(n); }
  void name(const std::string& s) {
    out_ += s;
    out_ += '\0';
  }
  void beginImagePoints() {}
  void endRecord() {}
  std::string take() { return std::move(out_); }

 private:
  void le(std::uint64_t v, int bytes) {
    for (int i = 0; i < bytes; ++i) out_ += static_cast<char>((v >> (8 * i)) & 0xffu);
  }
  std::string out_;
};

template <class Sink>
void putRigid(Sink& s, const Rigid3& r) {
  for (int i = 0; i < 4; ++i) s.real(r.q_wxyz(i));
  for (int i = 0; i < 3; ++i) s.real(r.t(i));
}

template <class Sink>
void putSensor(Sink& s, const SensorId& id) {
  s.sensorType(id.type);
  s.u32(id.id);
}

template <class Sink>
void putCamera(Sink& s, const Camera& c) {
  s.u32(c.id);
  s.cameraModel(c.model);
  s.u64(c.width);
  s.u64(c.height);
  for (const double v : c.params) s.real(v);
}

template <class Sink>
void putImage(Sink& s, const Image& im) {
  s.u32(im.id);
  putRigid(s, im.cam_from_world);
  s.u32(im.camera_id);
  s.name(im.name);
  s.beginImagePoints();
  s.listLength(im.points2d.size());
  for (const Point2D& p : im.points2d) {
    s.real(p.xy(0));
    s.real(p.xy(1));
    s.point3dId(p.point3d_id);
  }
}

template <class Sink>
void putPoint(Sink& s, const Point3D& p) {
  s.u64(p.id);
  for (int i = 0; i < 3; ++i) s.real(p.xyz(i));
  for (const std::uint8_t c : p.rgb) s.u8(c);
  s.real(p.error);
  s.listLength(p.track.size());
  for (const TrackElement& e : p.track) {
    s.u32(e.image_id);
    s.u32(e.point2d_idx);
  }
}

template <class Sink>
void putRig(Sink& s, const Rig& r) {
  s.u32(r.id);
  if (r.ref_sensor.type == kNoSensorType) {
    s.count32(0);
    return;
  }
  s.count32(static_cast<std::uint32_t>(r.sensors.size() + 1));
  putSensor(s, r.ref_sensor);
  for (const RigSensor& rs : r.sensors) {
    putSensor(s, rs.sensor);
    s.flag(rs.sensor_from_rig.has_value());
    if (rs.sensor_from_rig) putRigid(s, *rs.sensor_from_rig);
  }
}

template <class Sink>
void putFrame(Sink& s, const Frame& f) {
  s.u32(f.id);
  s.u32(f.rig_id);
  putRigid(s, f.rig_from_world);
  s.count32(static_cast<std::uint32_t>(f.data.size()));
  for (const FrameData& d : f.data) {
    putSensor(s, d.sensor);
    s.u64(d.data_id);
  }
}

// The comment lines a text file starts with (COLMAP's description of its records), and the
// records the count line counts.
struct TextHeader {
  const char* lines;
  const char* counted;
};

TextHeader textHeader(Kind kind) {
  switch (kind) {
    case Kind::kCameras:
      return {
          "# Camera list with one line of data per camera:\n"
          "#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n",
          "cameras"};
    case Kind::kImages:
      return {
          "# Image list with two lines of data per image:\n"
          "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n"
          "#   POINTS2D[] as (X, Y, POINT3D_ID)\n",
          "images"};
    case Kind::kPoints:
      return {
          "# 3D point list with one line of data per point:\n"
          "#   POINT3D_ID, X, Y, Z, R, G, B, ERROR, TRACK[] as (IMAGE_ID, POINT2D_IDX)\n",
          "points"};
    case Kind::kRigs:
      return {
          "# Rig calib list with one line of data per calib:\n"
          "#   RIG_ID, NUM_SENSORS, REF_SENSOR_TYPE, REF_SENSOR_ID, SENSORS[] as (SENSOR_TYPE, "
          "SENSOR_ID, HAS_POSE, [QW, QX, QY, QZ, TX, TY, TZ])\n",
          "rigs"};
    case Kind::kFrames:
      return {
          "# Frame list with one line of data per frame:\n"
          "#   FRAME_ID, RIG_ID, RIG_FROM_WORLD[QW, QX, QY, QZ, TX, TY, TZ], NUM_DATA_IDS, "
          "DATA_IDS[] as (SENSOR_TYPE, SENSOR_ID, DATA_ID)\n",
          "frames"};
  }
  return {"", ""};
}

template <class Sink, class Record, class Put>
std::string putRecords(Kind kind, const std::vector<Record>& records, Put put) {
  Sink s;
  const TextHeader header = textHeader(kind);
  s.begin(header.lines, records.size(), header.counted);
  for (const Record& r : records) {
    put(s, r);
    s.endRecord();
  }
  return s.take();
}

template <class Sink>
std::string formatKind(Kind kind, const Model& m) {
  switch (kind) {
    case Kind::kCameras:
      return putRecords<Sink>(kind, m.cameras, putCamera<Sink>);
    case Kind::kImages:
      return putRecords<Sink>(kind, m.images, putImage<Sink>);
    case Kind::kPoints:
      return putRecords<Sink>(kind, m.points, putPoint<Sink>);
    case Kind::kRigs:
      return putRecords<Sink>(kind, m.rigs, putRig<Sink>);
    case Kind::kFrames:
      return putRecords<Sink>(kind, m.frames, putFrame<Sink>);
  }
  return {};
}

std::string readFileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ColmapParseError(path + ": cannot open the file");
  std::ostringstream ss;
  try {
    ss << in.rdbuf();
  } catch (const std::bad_alloc&) {
    throw ColmapParseError(path + ": not enough memory to read the file");
  }
  if (in.bad()) throw ColmapParseError(path + ": read error");
  return ss.str();
}

bool isFile(const std::string& path) {
  std::error_code ec;
  return std::filesystem::is_regular_file(path, ec);
}

bool hasFiles(const std::string& dir, Format format) {
  for (const Kind k : {Kind::kCameras, Kind::kImages, Kind::kPoints}) {
    if (!isFile(joinPath(dir, fileName(k, format)))) return false;
  }
  return true;
}

}  // namespace

std::string_view cameraModelName(CameraModel model) { return info(model).name; }

int cameraModelNumParams(CameraModel model) { return info(model).num_params; }

std::optional<CameraModel> cameraModelFromName(std::string_view name) {
  for (const ModelInfo& m : kModels) {
    if (name == m.name) return m.model;
  }
  return std::nullopt;
}

std::optional<CameraModel> cameraModelFromId(int id) {
  for (const ModelInfo& m : kModels) {
    if (id == static_cast<int>(m.model)) return m.model;
  }
  return std::nullopt;
}

Format detectFormat(const std::string& dir) {
  if (hasFiles(dir, Format::kBinary)) return Format::kBinary;
  if (hasFiles(dir, Format::kText)) return Format::kText;
  throw ColmapParseError(dir +
                         ": no COLMAP model (neither cameras.bin, images.bin and points3D.bin "
                         "nor cameras.txt, images.txt and points3D.txt)");
}

void parseModelFile(std::string_view kind, const std::string& content, const std::string& name,
                    Format format, Model* model) {
  parseFile(checkedKind(kind, name), content, name, format, model, nullptr);
}

Model readModel(const std::string& dir, std::optional<Format> format) {
  const Format f = format ? *format : detectFormat(dir);
  const std::string rigs = joinPath(dir, fileName(Kind::kRigs, f));
  const std::string frames = joinPath(dir, fileName(Kind::kFrames, f));
  const bool with_rigs = isFile(rigs);
  if (with_rigs != isFile(frames)) {
    throw ColmapParseError((with_rigs ? rigs : frames) + ": there is no " +
                           (with_rigs ? frames : rigs) + " beside it (COLMAP writes both)");
  }
  Model model;
  Locator at(dir);
  for (const Kind k : kKinds) {
    if ((k == Kind::kRigs || k == Kind::kFrames) && !with_rigs) continue;
    RecordPlaces places{joinPath(dir, fileName(k, f)), f, {}};
    parseFile(k, readFileBytes(places.file), places.file, f, &model, &places.where);
    at.set(k, std::move(places));
  }
  validate(model, at);
  return model;
}

void validateModel(const Model& model, const std::string& dir) { validate(model, Locator(dir)); }

std::string formatModelFile(std::string_view kind, const Model& model, Format format) {
  const Kind k = checkedKind(kind, "colmap");
  checkRecords(k, model, Locator("colmap"));
  return format == Format::kText ? formatKind<TextSink>(k, model)
                                 : formatKind<BinarySink>(k, model);
}

void writeModel(const Model& model, const std::string& dir, Format format) {
  validateModel(model, dir);
  std::vector<std::pair<std::string, std::string>> files;
  for (const Kind k : kKinds) {
    if ((k == Kind::kRigs || k == Kind::kFrames) && !model.has_rigs_and_frames) continue;
    files.emplace_back(joinPath(dir, fileName(k, format)),
                       formatModelFile(kindName(k), model, format));
  }
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) {
    throw std::runtime_error("cannot write the COLMAP model into " + dir +
                             ": not an existing folder");
  }
  // Rig and frame files left from an earlier model would be read back with this one.
  if (!model.has_rigs_and_frames) {
    for (const Kind k : {Kind::kRigs, Kind::kFrames}) {
      const std::string path = joinPath(dir, fileName(k, format));
      if (isFile(path) && !std::filesystem::remove(path, ec)) {
        throw std::runtime_error("cannot remove " + path + ": " + ec.message());
      }
    }
  }
  for (const auto& [path, content] : files) {
    std::ofstream out(path, std::ios::binary);
    if (!out) throw std::runtime_error("cannot write " + path);
    out << content;
    output::finishWriting(out, path);
  }
}

}  // namespace quatfeat::bundle_adjustment::colmap
