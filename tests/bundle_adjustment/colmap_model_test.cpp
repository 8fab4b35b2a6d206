// The COLMAP model reader and writer: text and binary round trips of a hand-built model, the
// pycolmap-written fixtures of tests/data/colmap (make_fixtures.py), and one test per class
// of bad input, each checking that the message names the file and the line or byte.
#include "bundle_adjustment/colmap_model.hpp"

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include <gtest/gtest.h>

namespace quatfeat::bundle_adjustment::colmap {
namespace {

namespace fs = std::filesystem;

const char* const kKinds[] = {"cameras", "images", "points3D", "rigs", "frames"};

// The whole model as binary bytes: equal bytes are a bit-exact equal model.
std::string bytesOf(const Model& m) {
  std::string all = m.has_rigs_and_frames ? "with rigs\n" : "without rigs\n";
  for (const char* kind : kKinds) all += formatModelFile(kind, m, Format::kBinary);
  return all;
}

// The folders freshDir made, removed after the last test.
std::vector<std::string>& madeDirs() {
  static std::vector<std::string> dirs;
  return dirs;
}

class RemoveMadeDirs : public ::testing::Environment {
 public:
  void TearDown() override {
    for (const std::string& dir : madeDirs()) fs::remove_all(dir);
  }
};

const ::testing::Environment* const kRemoveMadeDirs =
    ::testing::AddGlobalTestEnvironment(new RemoveMadeDirs);

// A new empty folder of the test (`suffix` for a second one).
std::string freshDir(const std::string& suffix = "") {
  const auto* test = ::testing::UnitTest::GetInstance()->current_test_info();
  const fs::path dir =
      fs::temp_directory_path() / ("quatfeat_colmap_" + std::string(test->test_suite_name()) + "_" +
                                   test->name() + suffix + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  madeDirs().push_back(dir.string());
  return dir.string();
}

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void writeFile(const std::string& path, const std::string& content) {
  std::ofstream out(path, std::ios::binary);
  out << content;
}

std::string fixture(const std::string& name, Format format) {
  return std::string(QUATFEAT_SOURCE_DIR) + "/tests/data/colmap/" + name +
         (format == Format::kText ? "/txt" : "/bin");
}

// A copy of a fixture to break.
std::string copyOf(const std::string& name, Format format) {
  std::string dir = freshDir();
  fs::copy(fixture(name, format), dir, fs::copy_options::recursive);
  return dir;
}

// The message of the ColmapParseError `f` throws ("" when it throws none).
template <class F>
std::string errorOf(F f) {
  try {
    f();
  } catch (const ColmapParseError& e) {
    return e.what();
  }
  return "";
}

std::string parseError(const char* kind, const std::string& content, Format format) {
  const std::string name = std::string(kind) + (format == Format::kText ? ".txt" : ".bin");
  return errorOf([&] {
    Model m;
    parseModelFile(kind, content, name, format, &m);
  });
}

std::string readError(const std::string& dir) {
  return errorOf([&] { readModel(dir); });
}

// Text files that fail to parse, each with its whole message.
struct TextCase {
  const char* kind;
  const char* text;
  std::string message;
};

void expectTextErrors(const std::vector<TextCase>& cases) {
  for (const TextCase& c : cases) {
    EXPECT_EQ(parseError(c.kind, c.text, Format::kText), c.message) << c.text;
  }
}

bool startsWith(const std::string& s, const std::string& prefix) {
  return s.compare(0, prefix.size(), prefix) == 0;
}

Rigid3 pose(double a, double b) {
  Rigid3 r;
  r.q_wxyz = Eigen::Vector4d(std::cos(a), std::sin(a) / 3.0, -0.0, std::sin(a) * 0.9428);
  r.t = Eigen::Vector3d(b, -b / 7.0, 1e-300);
  return r;
}

// Two cameras of every model with awkward numbers, 2D points with and without 3D points,
// an image without any, a name with spaces, and (when asked) rigs with a posed sensor, one
// without a pose, an IMU and an empty rig, and frames over them.
Model handBuilt(bool with_rigs) {
  Model m;
  const double awkward[] = {1.0 / 3.0, -0.0, 5e-324, 1e308, 3.141592653589793, 0.1, -2.5e-17, 1e-5};
  std::uint32_t id = 1;
  for (const int model : {0, 1, 2, 3, 4}) {
    for (int k = 0; k < 2; ++k) {
      Camera c;
      c.id = id * 10;
      c.model = *cameraModelFromId(model);
      c.width = 640 + id;
      c.height = k == 0 ? 480 : std::numeric_limits<std::uint64_t>::max();
      for (int p = 0; p < cameraModelNumParams(c.model); ++p) {
        c.params.push_back(awkward[(p + id) % 8] / (p + 1));
      }
      m.cameras.push_back(c);
      ++id;
    }
  }
  const std::uint32_t image_ids[] = {7, 3, 4000000000u};
  for (int i = 0; i < 3; ++i) {
    Image im;
    im.id = image_ids[i];
    im.cam_from_world = pose(0.3 * i, 1.0 / (i + 3));
    im.camera_id = i == 2 ? 20 : 10;
    im.name = i == 1 ? "sub dir/with  spaces.jpg" : "image" + std::to_string(i) + ".png";
    m.images.push_back(im);
  }
  // 3D points 5 and 2^40 seen in images 7 and 3; image 4000000000 has no 2D points.
  const std::uint64_t point_ids[] = {5, std::uint64_t{1} << 40};
  for (int j = 0; j < 2; ++j) {
    Point3D p;
    p.id = point_ids[j];
    p.xyz = Eigen::Vector3d(0.1 * j, -1e10, 1.0 / 7.0);
    p.rgb = {static_cast<std::uint8_t>(255 - j), 0, 128};
    p.error = j == 0 ? -1.0 : 0.123456789012345678;
    m.points.push_back(p);
  }
  for (int i = 0; i < 2; ++i) {
    Image& im = m.images[static_cast<std::size_t>(i)];
    for (int k = 0; k < 4; ++k) {
      Point2D q;
      q.xy = Eigen::Vector2d(0.5 + k * 1.1, 479.99999999999994 - i);
      if (k == 1 || k == 2) {
        Point3D& p = m.points[static_cast<std::size_t>(k - 1)];
        q.point3d_id = p.id;
        p.track.push_back({im.id, static_cast<std::uint32_t>(k)});
      }
      im.points2d.push_back(q);
    }
  }
  if (!with_rigs) return m;
  m.has_rigs_and_frames = true;
  Rig rig;
  rig.id = 2;
  rig.ref_sensor = {0, 10};
  rig.sensors.push_back({{0, 20}, pose(0.05, 0.2)});
  rig.sensors.push_back({{0, 30}, std::nullopt});
  rig.sensors.push_back({{1, 1}, pose(0.01, -0.1)});
  m.rigs.push_back(rig);
  Rig empty;
  empty.id = 9;
  empty.ref_sensor = {kNoSensorType, 0};
  m.rigs.push_back(empty);
  Frame f;
  f.id = 1;
  f.rig_id = 2;
  f.rig_from_world = pose(0.0, 1.0 / 3.0);
  f.data = {{{0, 10}, 7}, {{0, 20}, 4000000000u}, {{1, 1}, 123456789012345ull}};
  m.frames.push_back(f);
  Frame g = f;
  g.id = 2;
  g.data = {{{0, 10}, 3}};
  m.frames.push_back(g);
  return m;
}

Model roundTrip(const Model& m, Format format) {
  const std::string dir = freshDir();
  writeModel(m, dir, format);
  return readModel(dir, format);
}

// ---- round trips ----

TEST(BundleAdjustmentColmapRoundTrip, HandBuiltWithRigsBitExactInBothFormats) {
  const Model m = handBuilt(true);
  ASSERT_NO_THROW(validateModel(m, "hand-built"));
  for (const Format f : {Format::kText, Format::kBinary}) {
    const Model back = roundTrip(m, f);
    EXPECT_EQ(bytesOf(back), bytesOf(m));
    EXPECT_TRUE(back.has_rigs_and_frames);
  }
  const Model back = roundTrip(m, Format::kText);
  EXPECT_EQ(back.images[1].name, "sub dir/with  spaces.jpg");
  EXPECT_TRUE(std::signbit(back.cameras[0].params[0]));  // -0 stays -0
  EXPECT_EQ(back.cameras[1].height, std::numeric_limits<std::uint64_t>::max());
  EXPECT_EQ(back.rigs[1].ref_sensor.type, kNoSensorType);
  EXPECT_FALSE(back.rigs[0].sensors[1].sensor_from_rig.has_value());
  EXPECT_EQ(back.images[0].points2d[0].point3d_id, kInvalidPoint3DId);
}

TEST(BundleAdjustmentColmapRoundTrip, TextToBinaryToTextBitExact) {
  const Model m = handBuilt(true);
  const Model text = roundTrip(m, Format::kText);
  const Model binary = roundTrip(text, Format::kBinary);
  const Model text_again = roundTrip(binary, Format::kText);
  EXPECT_EQ(bytesOf(text_again), bytesOf(m));
  // The text itself is reproduced byte for byte.
  for (const char* kind : kKinds) {
    EXPECT_EQ(formatModelFile(kind, text_again, Format::kText),
              formatModelFile(kind, m, Format::kText));
  }
}

TEST(BundleAdjustmentColmapRoundTrip, WithoutRigsNoRigFilesAreWritten) {
  const Model m = handBuilt(false);
  for (const Format f : {Format::kText, Format::kBinary}) {
    const std::string dir = freshDir();
    writeModel(m, dir, f);
    EXPECT_FALSE(fs::exists(dir + (f == Format::kText ? "/rigs.txt" : "/rigs.bin")));
    EXPECT_FALSE(fs::exists(dir + (f == Format::kText ? "/frames.txt" : "/frames.bin")));
    const Model back = readModel(dir);
    EXPECT_EQ(detectFormat(dir), f);
    EXPECT_FALSE(back.has_rigs_and_frames);
    EXPECT_EQ(bytesOf(back), bytesOf(m));
  }
}

TEST(BundleAdjustmentColmapRoundTrip, EmptyModel) {
  Model m;
  EXPECT_EQ(bytesOf(roundTrip(m, Format::kText)), bytesOf(m));
  EXPECT_EQ(bytesOf(roundTrip(m, Format::kBinary)), bytesOf(m));
}

TEST(BundleAdjustmentColmapRoundTrip, SubnormalsAndExtremesSurviveText) {
  Model m;
  Camera c;
  c.id = 0;
  c.model = CameraModel::kSimplePinhole;
  c.params = {std::numeric_limits<double>::denorm_min(), std::numeric_limits<double>::max(),
              -std::numeric_limits<double>::min()};
  m.cameras.push_back(c);
  const std::string text = formatModelFile("cameras", m, Format::kText);
  Model back;
  parseModelFile("cameras", text, "cameras.txt", Format::kText, &back);
  EXPECT_EQ(formatModelFile("cameras", back, Format::kBinary),
            formatModelFile("cameras", m, Format::kBinary));
}

TEST(BundleAdjustmentColmapWriter, NeedsAnExistingFolder) {
  EXPECT_THROW(writeModel(handBuilt(true), "/nonexistent/colmap", Format::kText),
               std::runtime_error);
}

TEST(BundleAdjustmentColmapWriter, OverwritesAnExistingModel) {
  const std::string dir = freshDir();
  writeModel(handBuilt(true), dir, Format::kBinary);
  const Model small = handBuilt(false);
  writeModel(small, dir, Format::kBinary);  // removes rigs.bin and frames.bin of the first
  EXPECT_FALSE(fs::exists(dir + "/rigs.bin"));
  EXPECT_FALSE(fs::exists(dir + "/frames.bin"));
  EXPECT_EQ(bytesOf(readModel(dir)), bytesOf(small));
}

TEST(BundleAdjustmentColmapWriter, RejectsWhatTheFilesCannotHold) {
  const std::string dir = freshDir();
  Model m = handBuilt(true);
  m.points[0].xyz(1) = std::nan("");
  EXPECT_THROW(writeModel(m, dir, Format::kBinary), std::invalid_argument);
  m = handBuilt(true);
  m.cameras[3].params.pop_back();
  EXPECT_THROW(writeModel(m, dir, Format::kText), std::invalid_argument);
  m = handBuilt(true);
  m.images[2].name = "trailing space ";
  EXPECT_THROW(writeModel(m, dir, Format::kText), std::invalid_argument);
  EXPECT_NO_THROW(writeModel(m, freshDir("_binary"), Format::kBinary));  // binary holds it
  m.images[2].name = "two\nlines";
  EXPECT_THROW(writeModel(m, dir, Format::kText), std::invalid_argument);
  m = handBuilt(true);
  m.frames[0].rig_id = 77;
  EXPECT_THROW(writeModel(m, dir, Format::kBinary), ColmapParseError);
  EXPECT_TRUE(fs::is_empty(dir)) << "nothing is written before the checks pass";
}

// ---- the pycolmap fixtures ----

TEST(BundleAdjustmentColmapFixtures, TextAndBinaryReadIdentical) {
  for (const char* name :
       {"rig2", "simple_pinhole", "pinhole", "simple_radial", "radial", "opencv"}) {
    SCOPED_TRACE(name);
    const Model text = readModel(fixture(name, Format::kText));
    const Model binary = readModel(fixture(name, Format::kBinary));
    EXPECT_EQ(bytesOf(text), bytesOf(binary));
    EXPECT_TRUE(text.has_rigs_and_frames);
    EXPECT_EQ(detectFormat(fixture(name, Format::kBinary)), Format::kBinary);
    EXPECT_EQ(detectFormat(fixture(name, Format::kText)), Format::kText);
    // Our writer gives back pycolmap's binary files byte for byte.
    for (const char* kind : kKinds) {
      EXPECT_EQ(formatModelFile(kind, binary, Format::kBinary),
                readFile(fixture(name, Format::kBinary) + "/" + kind + ".bin"))
          << kind;
    }
  }
}

TEST(BundleAdjustmentColmapFixtures, OneCameraOfEachModel) {
  const std::pair<const char*, CameraModel> models[] = {
      {"simple_pinhole", CameraModel::kSimplePinhole},
      {"pinhole", CameraModel::kPinhole},
      {"simple_radial", CameraModel::kSimpleRadial},
      {"radial", CameraModel::kRadial},
      {"opencv", CameraModel::kOpenCv}};
  for (const auto& [name, model] : models) {
    const Model m = readModel(fixture(name, Format::kText));
    ASSERT_EQ(m.cameras.size(), 1u) << name;
    EXPECT_EQ(m.cameras[0].model, model) << name;
    EXPECT_EQ(m.cameras[0].params.size(), static_cast<std::size_t>(cameraModelNumParams(model)));
    EXPECT_EQ(m.cameras[0].params[0], 80.0);
    EXPECT_EQ(m.cameras[0].width, 64u);
    EXPECT_EQ(m.images.size(), 2u);
    EXPECT_EQ(m.points.size(), 3u);
  }
}

TEST(BundleAdjustmentColmapFixtures, TwoCameraRig) {
  const Model m = readModel(fixture("rig2", Format::kBinary));
  ASSERT_EQ(m.rigs.size(), 1u);
  const Rig& rig = m.rigs[0];
  EXPECT_EQ(rig.ref_sensor.type, 0);
  EXPECT_EQ(rig.ref_sensor.id, 1u);
  ASSERT_EQ(rig.sensors.size(), 1u);
  EXPECT_EQ(rig.sensors[0].sensor.id, 2u);
  ASSERT_TRUE(rig.sensors[0].sensor_from_rig.has_value());
  EXPECT_NEAR(rig.sensors[0].sensor_from_rig->q_wxyz.norm(), 1.0, 1e-12);
  ASSERT_EQ(m.frames.size(), 2u);
  EXPECT_EQ(m.frames[0].data.size(), 2u);
  EXPECT_EQ(m.images.size(), 4u);
  int without_point = 0;
  for (const Image& im : m.images) {
    for (const Point2D& p : im.points2d) without_point += p.point3d_id == kInvalidPoint3DId;
  }
  EXPECT_EQ(without_point, 8);  // num_points2D_without_point3D = 2 in each of 4 images
}

TEST(BundleAdjustmentColmapFixtures, ModelNamesAndIds) {
  for (const int id : {0, 1, 2, 3, 4}) {
    const CameraModel m = *cameraModelFromId(id);
    EXPECT_EQ(cameraModelFromName(cameraModelName(m)), m);
  }
  EXPECT_EQ(cameraModelNumParams(CameraModel::kOpenCv), 8);
  EXPECT_FALSE(cameraModelFromName("FISHEYE"));
  EXPECT_FALSE(cameraModelFromId(5));
  EXPECT_FALSE(cameraModelFromId(-1));
}

// ---- bad input: one test per class, each naming the file and the line or byte ----

TEST(BundleAdjustmentColmapBadInput, TruncatedText) {
  expectTextErrors({
      {"cameras", "# c\n1 PINHOLE 10 10 1 2 3\n",
       "cameras.txt:2: PINHOLE takes 4 parameters (fx, fy, cx, cy), the line has 3"},
      {"images", "1 1 0 0 0 0 0 0 1 a.png\n",  // the 2D points line is missing
       "images.txt:1: unexpected end of file, expected the line of the image's 2D points"},
      {"images", "1 1 0 0 0 0 0 0\n\n", "images.txt:1: expected the camera id, the line ends"},
      {"images", "1 1 0 0 0 0 0 0 1 a.png\n1 2 3 4\n",
       "images.txt:2: the 2D points take 3 numbers each, the line has 4"},
      {"points3D", "1 0 0 0 1 2 3 0.5 1\n",
       "points3D.txt:1: the track elements take 2 numbers each, the line has 1"},
  });
}

TEST(BundleAdjustmentColmapBadInput, TruncatedBinary) {
  const std::string bin = readFile(fixture("rig2", Format::kBinary) + "/images.bin");
  for (const std::size_t cut : {std::size_t{3}, std::size_t{20}, bin.size() / 2, bin.size() - 1}) {
    const std::string e = parseError("images", bin.substr(0, cut), Format::kBinary);
    EXPECT_TRUE(startsWith(e, "images.bin: byte ")) << e;
    EXPECT_NE(e.find("the file ends inside"), std::string::npos) << e;
  }
  EXPECT_EQ(parseError("cameras", std::string("\x01\0\0\0\0\0\0\0\x01\0", 10), Format::kBinary),
            "cameras.bin: byte 8: the file ends inside the camera id (2 of 4 bytes)");
  // A name without its NUL: the name starts at byte 8 + 4 + 7 * 8 + 4.
  Model one;
  one.images.resize(1);
  one.images[0].name = "abc";
  const std::string image = formatModelFile("images", one, Format::kBinary);
  EXPECT_EQ(parseError("images", image.substr(0, 72 + 3), Format::kBinary),
            "images.bin: byte 72: the image name has no terminating NUL byte");
}

TEST(BundleAdjustmentColmapBadInput, HugeCountsCostNoMemory) {
  // Counts of 2^62 records in a few bytes: the truncation error, not an allocation.
  std::string cameras(8, '\0');
  cameras[7] = 0x40;
  EXPECT_EQ(parseError("cameras", cameras, Format::kBinary),
            "cameras.bin: byte 8: the file ends inside the camera id (0 of 4 bytes)");
  std::string points = std::string("\x01\0\0\0\0\0\0\0", 8) + std::string(8 + 24 + 3 + 8, '\0');
  points += std::string("\0\0\0\0\0\0\0\x40", 8);  // track length 2^62
  EXPECT_EQ(parseError("points3D", points, Format::kBinary),
            "points3D.bin: byte 59: the file ends inside a track's image id (0 of 4 bytes)");
  std::string rigs = std::string("\x01\0\0\0\0\0\0\0\x01\0\0\0\xff\xff\xff\xff", 16);
  EXPECT_EQ(parseError("rigs", rigs, Format::kBinary),
            "rigs.bin: byte 16: the file ends inside the sensor type (0 of 4 bytes)");
  EXPECT_EQ(parseError("rigs", "1 4294967295 CAMERA 1\n", Format::kText),
            "rigs.txt:1: expected the sensor type, the line ends");
}

TEST(BundleAdjustmentColmapBadInput, UnsupportedCameraModel) {
  const std::string accepted =
      "; the accepted models are SIMPLE_PINHOLE (0), PINHOLE (1), SIMPLE_RADIAL (2), RADIAL (3), "
      "OPENCV (4)";
  expectTextErrors({
      {"cameras", "\n\n1 FISHEYE 10 10 1 2 3 4 5 6 7 8\n",
       "cameras.txt:3: camera model FISHEYE is not supported" + accepted},
      {"cameras", "1 BOGUS 10 10 1\n",
       "cameras.txt:1: camera model BOGUS (not a COLMAP model) is not supported" + accepted},
  });
  std::string bin = readFile(fixture("opencv", Format::kBinary) + "/cameras.bin");
  bin[12] = 6;
  EXPECT_EQ(parseError("cameras", bin, Format::kBinary),
            "cameras.bin: byte 12: camera model FULL_OPENCV (id 6) is not supported" + accepted);
  std::memcpy(&bin[12], "\0\0\0\x80", 4);  // INT32_MIN
  EXPECT_EQ(parseError("cameras", bin, Format::kBinary),
            "cameras.bin: byte 12: camera model id -2147483648 (not a COLMAP model) is not "
            "supported" +
                accepted);
  std::memcpy(&bin[12], "\x63\0\0\0", 4);
  EXPECT_EQ(
      parseError("cameras", bin, Format::kBinary),
      "cameras.bin: byte 12: camera model id 99 (not a COLMAP model) is not supported" + accepted);
}

TEST(BundleAdjustmentColmapBadInput, NonFiniteNumbers) {
  expectTextErrors({
      {"points3D", "1 0 nan 0 1 2 3 0.5\n", "points3D.txt:1: a coordinate is not finite: 'nan'"},
      {"points3D", "1 0 1e999 0 1 2 3 0.5\n",
       "points3D.txt:1: a coordinate is out of the range of a double: '1e999'"},
      {"points3D", "1 0 0 0 1 2 3 -inf\n", "points3D.txt:1: the error is not finite: '-inf'"},
      {"points3D", "1 0 0 0 1 2 3 0x10\n",
       "points3D.txt:1: expected the error (a number), found '0x10'"},
      {"points3D", "1 0 x 0 1 2 3 0.5\n",
       "points3D.txt:1: expected a coordinate (a number), found 'x'"},
      {"frames", "1 1 0 -0 0 0 0 0 0 0\n", "frames.txt:1: the quaternion is zero (no rotation)"},
  });
  std::string bin = readFile(fixture("rig2", Format::kBinary) + "/frames.bin");
  const double inf = std::numeric_limits<double>::infinity();
  std::memcpy(&bin[8 + 4 + 4 + 8], &inf, 8);  // qx of frame 1
  EXPECT_EQ(parseError("frames", bin, Format::kBinary),
            "frames.bin: byte 24: a quaternion coefficient is not finite");
}

TEST(BundleAdjustmentColmapBadInput, BadIntegersAndFlags) {
  expectTextErrors({
      {"points3D", "1 0 0 0 1 256 3 0.5\n",
       "points3D.txt:1: a colour component 256 is out of range [0, 255]"},
      {"cameras", "-1 PINHOLE 10 10 1 2 3 4\n",
       "cameras.txt:1: expected the camera id (an integer >= 0), found '-1'"},
      {"cameras", "4294967296 PINHOLE 10 10 1 2 3 4\n",
       "cameras.txt:1: the camera id 4294967296 is out of range [0, 4294967295]"},
      {"rigs", "1 2 CAMERA 1 CAMERA 2 2\n",
       "rigs.txt:1: the has-pose flag 2 is out of range [0, 1]"},
      {"rigs", "1 2 CAMERA 1 LIDAR 2 0\n",
       "rigs.txt:1: the sensor type 'LIDAR' is not CAMERA or IMU"},
      {"images", "1 1 0 0 0 0 0 0 1 a.png\n1 2 -2\n",
       "images.txt:2: expected a 3D point id (an integer >= 0), found '-2'"},
  });
  std::string rigs = readFile(fixture("rig2", Format::kBinary) + "/rigs.bin");
  rigs[32] = 2;  // the has-pose byte of sensor 2
  EXPECT_EQ(parseError("rigs", rigs, Format::kBinary),
            "rigs.bin: byte 32: the has-pose flag is 2, not 0 or 1");
  rigs[32] = 1;
  rigs[24] = 7;  // its sensor type
  EXPECT_EQ(parseError("rigs", rigs, Format::kBinary),
            "rigs.bin: byte 24: the sensor type 7 is not CAMERA (0) or IMU (1)");
}

TEST(BundleAdjustmentColmapBadInput, TrailingGarbage) {
  expectTextErrors({
      {"rigs", "1 1 CAMERA 1 extra\n", "rigs.txt:1: unexpected 'extra' after rig"},
      {"frames", "1 1 1 0 0 0 0 0 0 0 7\n", "frames.txt:1: unexpected '7' after frame"},
      {"cameras", "1 PINHOLE 10 10 1 2 3 4 5\n",
       "cameras.txt:1: PINHOLE takes 4 parameters (fx, fy, cx, cy), the line has 5"},
  });
  const std::string bin = readFile(fixture("rig2", Format::kBinary) + "/points3D.bin") + "xy";
  EXPECT_EQ(parseError("points3D", bin, Format::kBinary),
            "points3D.bin: byte " + std::to_string(bin.size() - 2) +
                ": 2 bytes follow the last 3D point (is the count right?)");
}

TEST(BundleAdjustmentColmapBadInput, DuplicateIds) {
  const std::string dir = copyOf("pinhole", Format::kText);
  writeFile(dir + "/cameras.txt", "1 PINHOLE 64 48 80 81.5 32 24\n# x\n1 PINHOLE 1 1 1 1 1 1\n");
  EXPECT_EQ(readError(dir), dir + "/cameras.txt:3: camera 1: the id is used twice (also at " + dir +
                                "/cameras.txt:1)");
  const std::string bin = copyOf("rig2", Format::kBinary);
  std::string images = readFile(bin + "/images.bin");
  const Model model = readModel(bin);
  const Image& first = model.images[0];
  const std::size_t at = 8 + 4 + 7 * 8 + 4 + first.name.size() + 1 + 8 + 24 * first.points2d.size();
  ASSERT_EQ(images[at], 2);  // image 2's id
  images[at] = 1;
  writeFile(bin + "/images.bin", images);
  EXPECT_EQ(readError(bin), bin + "/images.bin: byte " + std::to_string(at) +
                                ": image 1: the id is used twice (also at " + bin +
                                "/images.bin: byte 8)");
}

TEST(BundleAdjustmentColmapBadInput, DanglingReferences) {
  const std::string dir = copyOf("rig2", Format::kText);
  const std::string images = readFile(dir + "/images.txt");
  std::string broken = images;
  broken.replace(broken.find(" 2 camera000002_frame000000.png"), 2, " 9");
  writeFile(dir + "/images.txt", broken);
  EXPECT_EQ(readError(dir), dir + "/images.txt:7: image 2: camera 9 does not exist");
  writeFile(dir + "/images.txt", images);

  const std::string frames = readFile(dir + "/frames.txt");
  broken = frames;
  broken.replace(broken.find("\n2 1 ") + 1, 3, "2 5");
  writeFile(dir + "/frames.txt", broken);
  EXPECT_EQ(readError(dir), dir + "/frames.txt:5: frame 2: rig 5 does not exist");
  broken = frames;
  broken.replace(broken.rfind("CAMERA 2 4"), 10, "CAMERA 2 8");
  writeFile(dir + "/frames.txt", broken);
  EXPECT_EQ(readError(dir),
            dir + "/frames.txt:5: frame 2: CAMERA 2 data 8: the image does not exist");
  broken = frames;
  broken.replace(broken.rfind("CAMERA 2 4"), 10, "CAMERA 2 3");
  writeFile(dir + "/frames.txt", broken);
  EXPECT_EQ(readError(dir),
            dir + "/frames.txt:5: frame 2: CAMERA 2 data 3: the image's camera is 1");
  broken = frames;
  broken.replace(broken.rfind("CAMERA 2 4"), 10, "CAMERA 7 4");
  writeFile(dir + "/frames.txt", broken);
  EXPECT_EQ(readError(dir),
            dir + "/frames.txt:5: frame 2: CAMERA 7 data 4: the sensor is not in rig 1");
  writeFile(dir + "/frames.txt", frames);

  writeFile(dir + "/rigs.txt", "1 2 CAMERA 1 CAMERA 3 0\n");
  EXPECT_EQ(readError(dir), dir + "/rigs.txt:1: rig 1: CAMERA 3: the camera does not exist");
  writeFile(dir + "/rigs.txt", "1 2 CAMERA 1 CAMERA 1 0\n");
  EXPECT_EQ(readError(dir), dir + "/rigs.txt:1: rig 1: CAMERA 1: the sensor is listed twice");
}

TEST(BundleAdjustmentColmapBadInput, TracksAndPointsDisagree) {
  const std::string dir = copyOf("simple_pinhole", Format::kText);
  const std::string points = readFile(dir + "/points3D.txt");
  const Model m = readModel(dir);
  const Point3D& p = m.points[0];
  // The point's first track element pointed at another 2D point of the same image.
  const TrackElement e = p.track[0];
  const std::string line = "1 0 0 0 0 0 0 -1 " + std::to_string(e.image_id) + " " +
                           std::to_string(e.point2d_idx == 0 ? 1 : 0);
  std::string broken = points;
  const std::size_t start = broken.find("\n1 ") + 1;
  broken.replace(start, broken.find('\n', start) - start, line);
  writeFile(dir + "/points3D.txt", broken);
  std::string error = readError(dir);
  EXPECT_TRUE(startsWith(error, dir + "/points3D.txt:4: 3D point 1: track element (image "))
      << error;
  EXPECT_NE(error.find(": the 2D point refers to "), std::string::npos) << error;
  // The point lists nothing: its 2D points are not in its track.
  broken.replace(start, line.size(), "1 0 0 0 0 0 0 -1");
  writeFile(dir + "/points3D.txt", broken);
  error = readError(dir);
  EXPECT_TRUE(startsWith(error, dir + "/images.txt:")) << error;
  EXPECT_NE(error.find("refers to 3D point 1, whose track does not list it"), std::string::npos)
      << error;
  // The point is gone.
  broken.replace(start, 16, "# deleted point 1");
  writeFile(dir + "/points3D.txt", broken);
  error = readError(dir);
  EXPECT_NE(error.find("refers to 3D point 1, which does not exist"), std::string::npos) << error;
  // A track element twice, out of range, and in an image that does not exist.
  Model twice = m;
  twice.points[0].track.push_back(e);
  EXPECT_EQ(errorOf([&] { validateModel(twice, "dir"); }),
            "dir: 3D point 1: track element (image " + std::to_string(e.image_id) + ", 2D point " +
                std::to_string(e.point2d_idx) + "): listed twice");
  Model out_of_range = m;
  out_of_range.points[0].track[0].point2d_idx = 99;
  EXPECT_NE(errorOf([&] { validateModel(out_of_range, "dir"); }).find("the image has "),
            std::string::npos);
  Model no_image = m;
  no_image.points[0].track[0].image_id = 99;
  EXPECT_NE(errorOf([&] { validateModel(no_image, "dir"); }).find("the image does not exist"),
            std::string::npos);
}

TEST(BundleAdjustmentColmapBadInput, MissingFiles) {
  const std::string empty = freshDir();
  EXPECT_TRUE(startsWith(errorOf([&] { detectFormat(empty); }), empty + ": no COLMAP model"));
  EXPECT_TRUE(startsWith(readError(empty), empty + ": no COLMAP model"));
  EXPECT_EQ(errorOf([&] { readModel(empty, Format::kText); }),
            empty + "/cameras.txt: cannot open the file");
  const std::string dir = copyOf("rig2", Format::kBinary);
  fs::remove(dir + "/frames.bin");
  EXPECT_EQ(readError(dir),
            dir + "/rigs.bin: there is no " + dir + "/frames.bin beside it (COLMAP writes both)");
  fs::remove(dir + "/rigs.bin");
  EXPECT_FALSE(readModel(dir).has_rigs_and_frames);  // a model from before rigs and frames
  EXPECT_TRUE(startsWith(parseError("tracks", "", Format::kText), "tracks.txt: unknown model"));
}

TEST(BundleAdjustmentColmapBadInput, ValidateModelNamesTheFolder) {
  Model m = handBuilt(true);
  m.images[0].camera_id = 11;
  EXPECT_EQ(errorOf([&] { validateModel(m, "out"); }), "out: image 7: camera 11 does not exist");
  m = handBuilt(true);
  m.images[0].cam_from_world.q_wxyz.setZero();
  EXPECT_EQ(errorOf([&] { validateModel(m, "out"); }),
            "out: image 7: the pose is not finite or its quaternion is zero");
  m = handBuilt(true);
  m.has_rigs_and_frames = false;
  EXPECT_EQ(errorOf([&] { validateModel(m, "out"); }),
            "out: the model has rigs or frames but has_rigs_and_frames is false");
  m = handBuilt(true);
  m.frames[1].data[0].data_id = 7;
  EXPECT_EQ(errorOf([&] { validateModel(m, "out"); }),
            "out: frame 2: CAMERA 10 data 7: the image is also in frame 1");
  m = handBuilt(true);
  m.points[1].id = kInvalidPoint3DId;
  EXPECT_EQ(errorOf([&] { validateModel(m, "out"); }),
            "out: 3D point 18446744073709551615: the id is COLMAP's invalid id");
}

}  // namespace
}  // namespace quatfeat::bundle_adjustment::colmap
