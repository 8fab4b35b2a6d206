#include "bundle_adjustment/bal_problem.hpp"

#include <bzlib.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <climits>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <memory>
#include <new>
#include <random>
#include <sstream>

#include <ceres/rotation.h>

#include "common/output.hpp"
#include "quatfeat/ceres/bal_reprojection.hpp"
#include "quatfeat/jpl.hpp"

namespace quatfeat::bundle_adjustment {
namespace {

bool endsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::string readPlain(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw BalParseError(path + ": cannot open the file");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw BalParseError(path + ": read error");
  return ss.str();
}

// Whitespace-separated tokens with the line each starts on.
class Tokenizer {
 public:
  Tokenizer(const std::string& text, const std::string& name) : text_(text), name_(name) {}

  [[noreturn]] void fail(const std::string& what) const {
    throw BalParseError(name_ + ":" + std::to_string(line_) + ": " + what);
  }

  // Next token, or fails with "unexpected end of file, expected <what>".
  std::string next(const char* what) {
    const long previous_line = line_;
    skipSpace();
    if (pos_ >= text_.size()) {
      line_ = previous_line;  // name the line the data stops on, not the one after it
      fail(std::string("unexpected end of file, expected ") + what);
    }
    const std::size_t start = pos_;
    while (pos_ < text_.size() && !isSpace(text_[pos_])) ++pos_;
    return text_.substr(start, pos_ - start);
  }

  long integer(const char* what, long lo, long hi) {
    const std::string token = next(what);
    errno = 0;
    char* end = nullptr;
    const long v = std::strtol(token.c_str(), &end, 10);
    if (end == token.c_str() || *end != '\0' || errno == ERANGE) {
      fail(std::string("expected ") + what + " (an integer), found '" + token + "'");
    }
    if (v < lo || v > hi) {
      fail(std::string(what) + " " + token + " is out of range [" + std::to_string(lo) + ", " +
           std::to_string(hi) + "]");
    }
    return v;
  }

  double real(const char* what) {
    const std::string token = next(what);
    char* end = nullptr;
    const double v = std::strtod(token.c_str(), &end);
    if (end == token.c_str() || *end != '\0') {
      fail(std::string("expected ") + what + " (a number), found '" + token + "'");
    }
    if (!std::isfinite(v)) fail(std::string(what) + " is not finite: '" + token + "'");
    return v;
  }

  bool atEnd() {
    skipSpace();
    return pos_ >= text_.size();
  }

  // The bytes not read yet.
  std::size_t remaining() const { return text_.size() - pos_; }

 private:
  static bool isSpace(char c) {
    return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v';
  }
  void skipSpace() {
    while (pos_ < text_.size() && isSpace(text_[pos_])) {
      if (text_[pos_] == '\n') ++line_;
      ++pos_;
    }
  }

  const std::string& text_;
  const std::string& name_;
  std::size_t pos_ = 0;
  long line_ = 1;
};

BalProblem parseBalText(const std::string& text, const std::string& name) {
  Tokenizer tok(text, name);
  constexpr long kMaxCount = std::numeric_limits<int>::max() / 16;
  const long num_cameras = tok.integer("the number of cameras", 1, kMaxCount);
  const long num_points = tok.integer("the number of points", 1, kMaxCount);
  const long num_observations = tok.integer("the number of observations", 1, kMaxCount);
  // Storage grows as the body is read: what is reserved up front is capped by what the
  // rest of the text can hold (every number takes at least one character and a
  // separator), so a header announcing more than the file holds costs no memory.
  const auto fitting = [&tok](long count, long numbers_each) {
    const std::size_t most = tok.remaining() / static_cast<std::size_t>(2 * numbers_each) + 1;
    return std::min(static_cast<std::size_t>(count), most);
  };

  BalProblem problem;
  problem.observations.reserve(fitting(num_observations, 4));
  for (long k = 0; k < num_observations; ++k) {
    BalObservation o;
    o.camera = static_cast<int>(tok.integer("a camera index", 0, num_cameras - 1));
    o.point = static_cast<int>(tok.integer("a point index", 0, num_points - 1));
    o.x = tok.real("an observation x");
    o.y = tok.real("an observation y");
    problem.observations.push_back(o);
  }
  problem.cameras.reserve(fitting(num_cameras, kBalCameraSize) * kBalCameraSize);
  for (long k = 0; k < num_cameras * kBalCameraSize; ++k) {
    problem.cameras.push_back(tok.real("a camera parameter"));
  }
  problem.points.reserve(fitting(num_points, 3));
  for (long k = 0; k < num_points; ++k) {
    Eigen::Vector4d p;
    for (int i = 0; i < 3; ++i) p(i) = tok.real("a point coordinate");
    p(3) = 1.0;
    problem.points.push_back(p);
  }
  if (!tok.atEnd()) {
    tok.next("");
    tok.fail("unexpected data after the last point (are the counts in the header right?)");
  }
  return problem;
}

[[noreturn]] void failOutOfMemory(const std::string& name, std::size_t bytes) {
  throw BalParseError(name + ": not enough memory to read the problem (" + std::to_string(bytes) +
                      " bytes of input)");
}

// Ends a bz_stream whatever happens.
struct Bzip2Stream {
  bz_stream s{};
  bool open = false;
  ~Bzip2Stream() {
    if (open) BZ2_bzDecompressEnd(&s);
  }
};

}  // namespace

BalProblem parseBal(const std::string& text, const std::string& name) {
  try {
    return parseBalText(text, name);
  } catch (const std::bad_alloc&) {
    failOutOfMemory(name, text.size());
  }
}

std::string decompressBzip2(const std::string& compressed, const std::string& name,
                            std::size_t max_text_bytes) {
  Bzip2Stream z;
  if (BZ2_bzDecompressInit(&z.s, 0, 0) != BZ_OK) {
    throw BalParseError(name + ": cannot start the bzip2 decompression");
  }
  z.open = true;
  // bz_stream counts in unsigned int: the input is fed in chunks.
  constexpr std::size_t kChunk = 1u << 30;
  std::size_t fed = 0;
  std::string text;
  char buffer[1 << 16];
  for (;;) {
    if (z.s.avail_in == 0 && fed < compressed.size()) {
      const std::size_t n = std::min(kChunk, compressed.size() - fed);
      z.s.next_in = const_cast<char*>(compressed.data() + fed);  // libbz2 does not write it
      z.s.avail_in = static_cast<unsigned int>(n);
      fed += n;
    }
    z.s.next_out = buffer;
    z.s.avail_out = sizeof(buffer);
    const int rc = BZ2_bzDecompress(&z.s);
    const std::size_t produced = sizeof(buffer) - z.s.avail_out;
    if (rc != BZ_OK && rc != BZ_STREAM_END) {
      throw BalParseError(name + ": corrupt or truncated bzip2 data (libbz2 error " +
                          std::to_string(rc) + ")");
    }
    if (produced > max_text_bytes - text.size()) {
      throw BalParseError(name + ": the bzip2 data decompresses to more than " +
                          std::to_string(max_text_bytes) + " bytes");
    }
    try {
      text.append(buffer, produced);
    } catch (const std::bad_alloc&) {
      failOutOfMemory(name, text.size());
    }
    if (rc == BZ_STREAM_END) return text;
    if (produced == 0 && z.s.avail_in == 0 && fed == compressed.size()) {
      throw BalParseError(name + ": corrupt or truncated bzip2 data (the data ends early)");
    }
  }
}

BalProblem parseBalBz2(const std::string& compressed, const std::string& name,
                       std::size_t max_text_bytes) {
  return parseBal(decompressBzip2(compressed, name, max_text_bytes), name);
}

BalProblem readBalFile(const std::string& path) {
  std::string bytes;
  try {
    bytes = readPlain(path);
  } catch (const std::bad_alloc&) {
    throw BalParseError(path + ": not enough memory to read the file");
  }
  return endsWith(path, ".bz2") ? parseBalBz2(bytes, path) : parseBal(bytes, path);
}

Eigen::Vector3d cameraCentre(const double* camera) { return BalCamera(camera).centre(); }

bool inFront(const double* camera, const Eigen::Vector4d& X) {
  return BalCamera(camera).inFront(X);
}

std::vector<int> firstObservingCameras(const BalProblem& problem) {
  std::vector<int> first(problem.points.size(), -1);
  for (const auto& o : problem.observations) {
    int& c = first[static_cast<std::size_t>(o.point)];
    if (c < 0) c = o.camera;
  }
  return first;
}

std::optional<double> squaredReprojectionError(const BalProblem& problem, const BalObservation& o,
                                               const Eigen::Vector4d& X) {
  const Tangential& tangential = problem.tangentialOf(o.camera);
  if (!tangential.none()) {
    const BalCamera camera(problem.camera(o.camera));
    Eigen::Vector2d u;
    if (!tangential.project(camera, camera.cameraPoint(X), &u)) return std::nullopt;
    return o.residual(u).squaredNorm();
  }
  double u[2];
  if (!balProjectHomogeneous(problem.camera(o.camera), X.data(), X(3), u)) return std::nullopt;
  return o.residual(Eigen::Vector2d(u[0], u[1])).squaredNorm();
}

Eigen::Vector3d balFilePoint(const Eigen::Vector4d& X, const double* first_camera) {
  if (!X.allFinite() || X.head<3>().norm() == 0.0) {
    throw std::invalid_argument("balFilePoint: the point is not finite or has no direction");
  }
  if (X(3) != 0.0) {
    Eigen::Vector3d p = X.head<3>() / X(3);
    if (p.allFinite()) return p;
  }
  const Eigen::Vector3d d = (X(3) < 0.0 ? -1.0 : 1.0) * X.head<3>().normalized();
  const Eigen::Vector3d c =
      first_camera != nullptr ? cameraCentre(first_camera) : Eigen::Vector3d::Zero();
  return c + kBalInfinityDistance * d;
}

namespace {

// What a BAL file cannot hold: empty counts, indices out of range, numbers not finite.
void checkWritable(const BalProblem& problem) {
  const int num_cameras = problem.numCameras();
  const int num_points = problem.numPoints();
  if (num_cameras == 0 || num_points == 0 || problem.numObservations() == 0 ||
      problem.cameras.size() != static_cast<std::size_t>(num_cameras) * kBalCameraSize) {
    throw std::invalid_argument(
        "writeBal: a BAL file needs at least one camera, point and observation (and 9 "
        "numbers per camera)");
  }
  for (const auto& o : problem.observations) {
    if (o.camera < 0 || o.camera >= num_cameras || o.point < 0 || o.point >= num_points) {
      throw std::invalid_argument("writeBal: an observation's index is out of range");
    }
    if (!std::isfinite(o.x) || !std::isfinite(o.y)) {
      throw std::invalid_argument("writeBal: an observation is not finite");
    }
    if (o.y_scale != 1.0 || !problem.tangentialOf(o.camera).none()) {
      throw std::invalid_argument(
          "writeBal: an observation has y_scale != 1 (two focal lengths) or its camera "
          "tangential distortion, which a BAL file cannot hold");
    }
  }
  for (const double v : problem.cameras) {
    if (!std::isfinite(v)) throw std::invalid_argument("writeBal: a camera is not finite");
  }
}

}  // namespace

void writeBal(const BalProblem& problem, std::ostream& out) {
  using output::format;
  checkWritable(problem);
  const std::vector<int> first = firstObservingCameras(problem);
  std::vector<Eigen::Vector3d> points(problem.points.size());
  for (std::size_t j = 0; j < problem.points.size(); ++j) {  // throws before writing
    points[j] = balFilePoint(problem.points[j], first[j] < 0 ? nullptr : problem.camera(first[j]));
    if (!points[j].allFinite()) throw std::invalid_argument("writeBal: a point is not finite");
  }
  out << problem.numCameras() << ' ' << problem.numPoints() << ' ' << problem.numObservations()
      << '\n';
  for (const auto& o : problem.observations) {
    out << format("%d %d %.17g %.17g\n", o.camera, o.point, o.x, o.y);
  }
  for (const double v : problem.cameras) out << format("%.17g\n", v);
  for (const Eigen::Vector3d& p : points) out << format("%.17g %.17g %.17g\n", p(0), p(1), p(2));
}

namespace {

std::string compressBzip2(const std::string& text, const std::string& path) {
  if (text.size() > UINT_MAX / 2) {
    throw std::runtime_error("cannot write " + path + ": too large for one bzip2 buffer");
  }
  // libbz2's bound for the compressed size: 1% more than the input plus 600 bytes.
  unsigned int size = static_cast<unsigned int>(text.size() + text.size() / 100 + 600);
  std::string compressed(size, '\0');
  const int rc = BZ2_bzBuffToBuffCompress(compressed.data(), &size, const_cast<char*>(text.data()),
                                          static_cast<unsigned int>(text.size()), 9, 0, 0);
  if (rc != BZ_OK) {
    throw std::runtime_error("cannot write " + path + ": bzip2 compression failed (libbz2 error " +
                             std::to_string(rc) + ")");
  }
  compressed.resize(size);
  return compressed;
}

}  // namespace

void writeBalFile(const BalProblem& problem, const std::string& path) {
  checkWritable(problem);  // before the file is made
  std::ofstream out = output::openForWriting(path);
  if (endsWith(path, ".bz2")) {
    std::ostringstream text;
    writeBal(problem, text);
    out << compressBzip2(text.str(), path);
  } else {
    writeBal(problem, out);
  }
  output::finishWriting(out, path);
}

int countBehindCamera(const BalProblem& problem) {
  int behind = 0;
  for (const auto& o : problem.observations) {
    if (!inFront(problem.camera(o.camera), problem.points[static_cast<std::size_t>(o.point)])) {
      ++behind;
    }
  }
  return behind;
}

double rmsReprojectionError(const BalProblem& problem, int* skipped) {
  double sum = 0.0;
  int used = 0;
  int failed = 0;
  for (const auto& o : problem.observations) {
    const std::optional<double> e2 =
        squaredReprojectionError(problem, o, problem.points[static_cast<std::size_t>(o.point)]);
    if (!e2) {
      ++failed;
      continue;
    }
    sum += *e2;
    ++used;
  }
  if (skipped != nullptr) *skipped = failed;
  return used > 0 ? std::sqrt(sum / used) : 0.0;
}

BalProblem makeSyntheticProblem(int num_cameras, int num_points, double noise_px,
                                std::uint32_t seed) {
  if (num_cameras < 2) throw std::invalid_argument("makeSyntheticProblem: num_cameras < 2");
  if (num_points < 10) throw std::invalid_argument("makeSyntheticProblem: num_points < 10");
  if (!(std::isfinite(noise_px) && noise_px >= 0.0)) {
    throw std::invalid_argument("makeSyntheticProblem: noise_px must be finite and >= 0");
  }
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);

  BalProblem truth;
  // Cameras on an arc of radius 10 around the origin, looking at it (down their -z).
  for (int i = 0; i < num_cameras; ++i) {
    const double a = -0.5 + static_cast<double>(i) / (num_cameras - 1);
    const Eigen::Vector3d centre(10.0 * std::sin(a), 0.5 * uniform(rng), 10.0 * std::cos(a));
    const Eigen::Vector3d back = centre.normalized();  // camera +z points away from the scene
    const Eigen::Vector3d x_axis = Eigen::Vector3d::UnitY().cross(back).normalized();
    const Eigen::Vector3d y_axis = back.cross(x_axis);
    Eigen::Matrix3d R_CW;
    R_CW.row(0) = x_axis.transpose();
    R_CW.row(1) = y_axis.transpose();
    R_CW.row(2) = back.transpose();
    double camera[kBalCameraSize];
    ceres::RotationMatrixToAngleAxis(R_CW.data(), camera);
    const Eigen::Vector3d t = -R_CW * centre;
    camera[3] = t(0);
    camera[4] = t(1);
    camera[5] = t(2);
    camera[6] = 800.0;
    camera[7] = 0.0;
    camera[8] = 0.0;
    truth.cameras.insert(truth.cameras.end(), camera, camera + kBalCameraSize);
  }
  // Points: a cloud within 5 of the origin, a tenth far (1e4) and a tenth at infinity,
  // the far ones in directions all cameras see (behind the origin, seen from the arc).
  const int num_special = std::max(1, num_points / 10);
  for (int j = 0; j < num_points; ++j) {
    Eigen::Vector4d X;
    if (j < num_points - 2 * num_special) {
      X << 5.0 * uniform(rng), 3.0 * uniform(rng), 5.0 * uniform(rng), 1.0;
    } else {
      const Eigen::Vector3d dir =
          Eigen::Vector3d(0.3 * uniform(rng), 0.2 * uniform(rng), -1.0).normalized();
      if (j < num_points - num_special) {
        X << 1e4 * dir, 1.0;
      } else {
        X << dir, 0.0;
      }
    }
    truth.points.push_back(X);
  }
  for (int i = 0; i < num_cameras; ++i) {
    for (int j = 0; j < num_points; ++j) {
      const Eigen::Vector4d& X = truth.points[static_cast<std::size_t>(j)];
      double u[2];
      if (!inFront(truth.camera(i), X) ||
          !balProjectHomogeneous(truth.camera(i), X.data(), X(3), u)) {
        continue;
      }
      truth.observations.push_back({i, j, u[0] + noise_px * n(rng), u[1] + noise_px * n(rng)});
    }
  }
  // The initial guess: cameras rotated by ~0.01 rad and moved by ~0.05, finite points moved
  // by ~5% of their distance from the origin, points at infinity turned by ~0.01 rad.
  BalProblem initial = truth;
  for (int i = 1; i < num_cameras; ++i) {  // camera 0 kept: it is the gauge anchor's start
    double* c = initial.camera(i);
    for (int k = 0; k < 3; ++k) c[k] += 0.01 * n(rng);
    for (int k = 3; k < 6; ++k) c[k] += 0.05 * n(rng);
  }
  for (auto& X : initial.points) {
    if (X(3) != 0.0) {
      X.head<3>() +=
          0.05 * X.head<3>().norm() * Eigen::Vector3d(n(rng), n(rng), n(rng)) / std::sqrt(3.0);
    } else {
      X.head<3>() = (X.head<3>() + 0.01 * Eigen::Vector3d(n(rng), n(rng), n(rng))).normalized();
    }
  }
  return initial;
}

void perturbDepth(BalProblem* problem, double K, std::uint32_t seed) {
  if (!(std::isfinite(K) && K > 0.0)) {
    throw std::invalid_argument("perturbDepth: K must be finite and > 0");
  }
  const std::vector<int> first_camera = firstObservingCameras(*problem);
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  for (std::size_t j = 0; j < problem->points.size(); ++j) {
    const double s = K * std::exp(0.2 * n(rng));  // drawn for every point: seed-stable
    Eigen::Vector4d& X = problem->points[j];
    if (first_camera[j] < 0 || X(3) == 0.0) continue;
    const Eigen::Vector3d c = cameraCentre(problem->camera(first_camera[j]));
    const Eigen::Vector3d p = X.head<3>() / X(3);
    X << c + s * (p - c), 1.0;
  }
}

}  // namespace quatfeat::bundle_adjustment
