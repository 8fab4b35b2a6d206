// The BAL reader, its error messages, the writer, the synthetic problem and the depth
// perturbation.
#include "bundle_adjustment/bal_problem.hpp"

#include <bzlib.h>
#include <sys/resource.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "bal_test_data.hpp"

namespace quatfeat::bundle_adjustment {
namespace {

std::string readText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The error message of parsing `text`, or "" when it parses.
std::string parseError(const std::string& text) {
  try {
    parseBal(text, "in.txt");
  } catch (const BalParseError& e) {
    return e.what();
  }
  return "";
}

TEST(BundleAdjustmentBalReader, ReadsDubrovnik) {
  QUATFEAT_REQUIRE_BAL_SAMPLE(path, "dubrovnik-3-7-pre.txt");
  const BalProblem p = readBalFile(path);
  EXPECT_EQ(p.numCameras(), 3);
  EXPECT_EQ(p.numPoints(), 7);
  EXPECT_EQ(p.numObservations(), 19);
  for (const auto& X : p.points) EXPECT_EQ(X(3), 1.0);
  EXPECT_GT(p.camera(0)[6], 0.0);  // focal length
}

TEST(BundleAdjustmentBalReader, ReadsTheShrinkAndCountsBehindCamera) {
  QUATFEAT_REQUIRE_BAL_SAMPLE(path, "bal-ladybug-problem-49-7776-pre-shrink-1800.txt");
  const BalProblem p = readBalFile(path);
  EXPECT_EQ(p.numCameras(), 49);
  EXPECT_EQ(p.numPoints(), 1800);
  EXPECT_EQ(p.numObservations(), 10863);
  const int behind = countBehindCamera(p);
  EXPECT_GE(behind, 0);
  EXPECT_LT(behind, p.numObservations() / 100);
}

TEST(BundleAdjustmentBalReader, ReadsBzip2LikePlainText) {
  QUATFEAT_REQUIRE_BAL_SAMPLE(path, "dubrovnik-3-7-pre.txt");
  // The shipped sample, decompressed to a plain-text file and compressed again here.
  std::string shipped = readText(path);
  std::vector<char> text(1 << 16);
  unsigned int text_size = static_cast<unsigned int>(text.size());
  ASSERT_EQ(BZ2_bzBuffToBuffDecompress(text.data(), &text_size, shipped.data(),
                                       static_cast<unsigned int>(shipped.size()), 0, 0),
            BZ_OK);
  std::vector<char> compressed(text_size * 2 + 600);
  unsigned int size = static_cast<unsigned int>(compressed.size());
  ASSERT_EQ(BZ2_bzBuffToBuffCompress(compressed.data(), &size, text.data(), text_size, 9, 0, 0),
            BZ_OK);
  const auto dir = std::filesystem::temp_directory_path() / "quatfeat_bal_bz2_test";
  std::filesystem::create_directories(dir);
  const std::string plain = (dir / "dubrovnik.txt").string();
  std::ofstream(plain, std::ios::binary).write(text.data(), text_size);
  const std::string bz2 = (dir / "dubrovnik.txt.bz2").string();
  std::ofstream(bz2, std::ios::binary).write(compressed.data(), size);
  const BalProblem a = readBalFile(plain);
  const BalProblem b = readBalFile(bz2);
  EXPECT_EQ(a.cameras, b.cameras);
  ASSERT_EQ(a.numPoints(), b.numPoints());
  for (int j = 0; j < a.numPoints(); ++j) EXPECT_EQ(a.points[j], b.points[j]);

  // A truncated .bz2 names the file.
  std::ofstream(bz2, std::ios::binary).write(compressed.data(), size / 2);
  try {
    readBalFile(bz2);
    FAIL() << "a truncated bz2 file was accepted";
  } catch (const BalParseError& e) {
    EXPECT_NE(std::string(e.what()).find(bz2), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}

TEST(BundleAdjustmentBalReader, MalformedInputNamesFileAndLine) {
  const std::string cameras = "0 0 0 0 0 0 500 0 0\n";
  // Truncated: the observation on line 2 ends early.
  EXPECT_NE(parseError("1 1 1\n0 0 1.0\n").find("in.txt:2: unexpected end of file"),
            std::string::npos);
  // Out-of-range point index on line 2.
  EXPECT_NE(parseError("1 1 1\n0 3 1 2\n" + cameras + "1 2 3\n")
                .find("in.txt:2: a point index 3 is out of range"),
            std::string::npos);
  // Out-of-range camera index.
  EXPECT_NE(parseError("1 1 1\n1 0 1 2\n" + cameras + "1 2 3\n").find("in.txt:2: a camera index"),
            std::string::npos);
  // Non-finite number on line 4.
  EXPECT_NE(parseError("1 1 1\n0 0 1 2\n" + cameras + "1 inf 3\n")
                .find("in.txt:4: a point coordinate is not finite"),
            std::string::npos);
  // Not a number.
  EXPECT_NE(parseError("1 1 1\n0 0 x 2\n").find("in.txt:2: expected an observation x"),
            std::string::npos);
  // Wrong counts: more data than the header says.
  EXPECT_NE(
      parseError("1 1 1\n0 0 1 2\n" + cameras + "1 2 3\n4 5 6\n").find("in.txt:5: unexpected data"),
      std::string::npos);
  // Zero or negative counts.
  EXPECT_NE(parseError("0 1 1\n").find("in.txt:1: the number of cameras"), std::string::npos);
  EXPECT_NE(parseError("").find("in.txt:1: unexpected end of file"), std::string::npos);
  // A well-formed file parses.
  EXPECT_EQ(parseError("1 1 1\n0 0 1 2\n" + cameras + "1 2 3\n"), "");
}

// text compressed with libbz2.
std::string compressBzip2(const std::string& text) {
  std::vector<char> out(text.size() + text.size() / 100 + 600);
  unsigned int size = static_cast<unsigned int>(out.size());
  const int rc = BZ2_bzBuffToBuffCompress(out.data(), &size, const_cast<char*>(text.data()),
                                          static_cast<unsigned int>(text.size()), 9, 0, 0);
  EXPECT_EQ(rc, BZ_OK);
  return std::string(out.data(), rc == BZ_OK ? size : 0);
}

// The bzip2 error message for `bytes`, or "" when they decompress and parse.
std::string bz2Error(const std::string& bytes, std::size_t max_text_bytes = kNoTextLimit) {
  try {
    parseBalBz2(bytes, "in.txt.bz2", max_text_bytes);
  } catch (const BalParseError& e) {
    return e.what();
  }
  return "";
}

// The process's peak resident set in bytes (Linux reports kilobytes).
long peakResidentBytes() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss * 1024L;
}

TEST(BundleAdjustmentBalReader, Bzip2InMemory) {
  const std::string text = "1 1 1\n0 0 1 2\n0 0 0 0 0 0 500 0 0\n1 2 3\n";
  const std::string bz2 = compressBzip2(text);
  ASSERT_FALSE(bz2.empty());
  const BalProblem a = parseBal(text, "in.txt");
  const BalProblem b = parseBalBz2(bz2, "in.txt.bz2");
  EXPECT_EQ(a.cameras, b.cameras);
  ASSERT_EQ(b.numPoints(), 1);
  EXPECT_EQ(a.points[0], b.points[0]);
  EXPECT_EQ(decompressBzip2(bz2, "x"), text);
  // Truncated, empty, not bzip2 at all, and larger than the limit: each names the data.
  EXPECT_NE(bz2Error(bz2.substr(0, bz2.size() / 2)).find("in.txt.bz2: corrupt or truncated"),
            std::string::npos);
  EXPECT_NE(bz2Error("").find("in.txt.bz2: corrupt or truncated"), std::string::npos);
  EXPECT_NE(bz2Error(text).find("in.txt.bz2: corrupt or truncated"), std::string::npos);
  EXPECT_NE(bz2Error(bz2, text.size() - 1).find("in.txt.bz2: the bzip2 data decompresses to more"),
            std::string::npos);
  EXPECT_EQ(bz2Error(bz2, text.size()), "");
}

// An 89-byte file whose header announces 97,776,461 cameras (two observations, then
// garbage) once took 6.9 GB before its truncation was reported: storage now grows with
// what is read, so the error comes at once and the peak memory stays small.
TEST(BundleAdjustmentBalReader, HugeHeaderCountsCostNoMemory) {
  const std::string path =
      std::string(QUATFEAT_SOURCE_DIR) + "/tests/bundle_adjustment/data/huge_counts.txt";
  ASSERT_EQ(readText(path).size(), 89u);
  const long before = peakResidentBytes();
  try {
    readBalFile(path);
    FAIL() << "a file announcing 97776461 cameras was accepted";
  } catch (const BalParseError& e) {
    EXPECT_NE(std::string(e.what()).find("huge_counts.txt:4: expected a camera parameter"),
              std::string::npos)
        << e.what();
  }
  EXPECT_LT(peakResidentBytes() - before, 64L << 20);
  // The largest counts the header may announce, with nothing behind them.
  const long max_count = std::numeric_limits<int>::max() / 16;
  const std::string most = std::to_string(max_count);
  EXPECT_NE(parseError(most + " " + most + " " + most + "\n0 0 1 2\n")
                .find("in.txt:2: unexpected end of file"),
            std::string::npos);
  EXPECT_LT(peakResidentBytes() - before, 64L << 20);
}

TEST(BundleAdjustmentBalReader, MissingFileIsNamed) {
  try {
    readBalFile("/nonexistent/problem.txt");
    FAIL();
  } catch (const BalParseError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/problem.txt: cannot open"),
              std::string::npos);
  }
}

TEST(BundleAdjustmentSynthetic, HasFarAndInfinitePointsAllInFront) {
  const BalProblem p = makeSyntheticProblem(6, 100, 0.5, 3);
  int at_infinity = 0;
  int far = 0;
  for (const auto& X : p.points) {
    if (X(3) == 0.0)
      ++at_infinity;
    else if (X.head<3>().norm() > 1e3)
      ++far;
  }
  EXPECT_EQ(at_infinity, 10);
  EXPECT_EQ(far, 10);
  EXPECT_EQ(p.numObservations(), 600);
  EXPECT_EQ(countBehindCamera(p), 0);
  EXPECT_THROW(makeSyntheticProblem(1, 100, 0.5, 3), std::invalid_argument);
  EXPECT_THROW(makeSyntheticProblem(3, 100, NAN, 3), std::invalid_argument);
}

TEST(BundleAdjustmentPerturbDepth, MovesPointsAlongTheRayOfTheirFirstCamera) {
  const BalProblem original = makeSyntheticProblem(5, 50, 0.0, 4);
  BalProblem moved = original;
  const double K = 10.0;
  perturbDepth(&moved, K, 17);
  std::vector<int> first(original.points.size(), -1);
  for (const auto& o : original.observations) {
    if (first[o.point] < 0) first[o.point] = o.camera;
  }
  for (int j = 0; j < original.numPoints(); ++j) {
    const Eigen::Vector4d& X0 = original.points[j];
    const Eigen::Vector4d& X1 = moved.points[j];
    if (X0(3) == 0.0) {
      EXPECT_EQ(X0, X1);  // at infinity: left alone
      continue;
    }
    const Eigen::Vector3d c = cameraCentre(original.camera(first[j]));
    const Eigen::Vector3d d0 = X0.head<3>() / X0(3) - c;
    const Eigen::Vector3d d1 = X1.head<3>() / X1(3) - c;
    EXPECT_GT(d0.normalized().dot(d1.normalized()), 1.0 - 1e-12);  // same ray, same side
    const double ratio = d1.norm() / d0.norm();
    EXPECT_GT(ratio, K * std::exp(-1.2));  // 6 sigma of the 0.2 log-normal factor
    EXPECT_LT(ratio, K * std::exp(1.2));
  }
  BalProblem again = original;
  perturbDepth(&again, K, 17);
  for (int j = 0; j < original.numPoints(); ++j) EXPECT_EQ(again.points[j], moved.points[j]);
  EXPECT_THROW(perturbDepth(&again, 0.0, 1), std::invalid_argument);
  EXPECT_THROW(perturbDepth(&again, INFINITY, 1), std::invalid_argument);
}

// Every number the BAL reader reads, compared bit for bit (EXPECT_EQ on doubles).
void expectSameProblem(const BalProblem& a, const BalProblem& b) {
  ASSERT_EQ(a.numCameras(), b.numCameras());
  ASSERT_EQ(a.numPoints(), b.numPoints());
  ASSERT_EQ(a.numObservations(), b.numObservations());
  for (std::size_t k = 0; k < a.cameras.size(); ++k) EXPECT_EQ(a.cameras[k], b.cameras[k]) << k;
  for (std::size_t j = 0; j < a.points.size(); ++j) EXPECT_EQ(a.points[j], b.points[j]) << j;
  for (std::size_t k = 0; k < a.observations.size(); ++k) {
    EXPECT_EQ(a.observations[k].camera, b.observations[k].camera);
    EXPECT_EQ(a.observations[k].point, b.observations[k].point);
    EXPECT_EQ(a.observations[k].x, b.observations[k].x);
    EXPECT_EQ(a.observations[k].y, b.observations[k].y);
  }
}

// The synthetic problem with its points at infinity made finite: what a file can hold.
BalProblem finiteSynthetic() {
  BalProblem p = makeSyntheticProblem(4, 40, 0.5, 3);
  for (auto& X : p.points) {
    if (X(3) == 0.0) X << 1e3 * X.head<3>(), 1.0;
  }
  return p;
}

TEST(BundleAdjustmentBalWriter, RoundTripIsBitExact) {
  BalProblem p = finiteSynthetic();
  p.points[0] << 0.1, 1.0 / 3.0, -1e-300, 1.0;  // digits that a short format would lose
  p.cameras[7] = 1e-17;
  std::ostringstream text;
  writeBal(p, text);
  expectSameProblem(parseBal(text.str(), "written.txt"), p);
}

TEST(BundleAdjustmentBalWriter, FilesPlainAndBzip2ReadBack) {
  const BalProblem p = finiteSynthetic();
  const std::string dir = ::testing::TempDir();
  for (const std::string name : {"written.txt", "written.txt.bz2"}) {
    writeBalFile(p, dir + "/" + name);
    expectSameProblem(readBalFile(dir + "/" + name), p);
  }
  EXPECT_THROW(writeBalFile(p, "/nonexistent/folder/x.txt"), std::runtime_error);
}

TEST(BundleAdjustmentBalWriter, PointAtInfinityGoesFarAlongItsDirection) {
  BalProblem p = makeSyntheticProblem(3, 20, 0.0, 5);
  const std::vector<int> first = firstObservingCameras(p);
  std::ostringstream text;
  writeBal(p, text);
  const BalProblem back = parseBal(text.str(), "written.txt");
  int at_infinity = 0;
  for (int j = 0; j < p.numPoints(); ++j) {
    const Eigen::Vector4d& X = p.points[j];
    if (X(3) != 0.0) {
      EXPECT_LT((back.points[j].head<3>() - X.head<3>() / X(3)).norm(),
                1e-15 * X.head<3>().norm() / std::abs(X(3)));
      continue;
    }
    ++at_infinity;
    const Eigen::Vector3d c = cameraCentre(p.camera(first[j]));
    const Eigen::Vector3d offset = back.points[j].head<3>() - c;
    EXPECT_NEAR(offset.norm(), kBalInfinityDistance, 1e-5 * kBalInfinityDistance);
    EXPECT_GT(offset.normalized().dot(X.head<3>().normalized()), 1.0 - 1e-12);
    // Still in front of every camera that saw the direction.
    for (const auto& o : p.observations) {
      if (o.point == j) {
        EXPECT_TRUE(inFront(back.camera(o.camera), back.points[j]));
      }
    }
  }
  EXPECT_GT(at_infinity, 0);
  // w < 0: the direction -x; a w whose x / w overflows counts as at infinity.
  const Eigen::Vector3d behind = balFilePoint(Eigen::Vector4d(0, 0, 2, -1e-320), nullptr);
  EXPECT_EQ(behind, Eigen::Vector3d(0, 0, -kBalInfinityDistance));
  EXPECT_EQ(balFilePoint(Eigen::Vector4d(2, 4, 6, 2), nullptr), Eigen::Vector3d(1, 2, 3));
  EXPECT_THROW(balFilePoint(Eigen::Vector4d(0, 0, 0, 0), nullptr), std::invalid_argument);
  EXPECT_THROW(balFilePoint(Eigen::Vector4d(NAN, 0, 0, 1), nullptr), std::invalid_argument);
}

TEST(BundleAdjustmentBalWriter, RejectsWhatAFileCannotHold) {
  BalProblem p = finiteSynthetic();
  std::ostringstream text;
  BalProblem bad = p;
  bad.observations[3].x = INFINITY;
  EXPECT_THROW(writeBal(bad, text), std::invalid_argument);
  bad = p;
  bad.observations[3].camera = p.numCameras();
  EXPECT_THROW(writeBal(bad, text), std::invalid_argument);
  bad = p;
  bad.cameras[2] = NAN;
  EXPECT_THROW(writeBal(bad, text), std::invalid_argument);
  bad = p;
  bad.observations.clear();
  EXPECT_THROW(writeBal(bad, text), std::invalid_argument);
  bad = p;
  bad.observations[3].y_scale = 1.02;  // two focal lengths: BAL has one
  EXPECT_THROW(writeBal(bad, text), std::invalid_argument);
  EXPECT_TRUE(text.str().empty());  // nothing written before any of the throws
}

}  // namespace
}  // namespace quatfeat::bundle_adjustment
