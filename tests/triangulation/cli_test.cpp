// The two apps' command lines, run as subprocesses: bad flags and out-of-range values exit 2
// with a message naming the flag; the pinned CLI writes the pinned JSON.
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace {

namespace fs = std::filesystem;

struct RunResult {
  int exit_code = -1;
  std::string err;
};

class Scratch {
 public:
  Scratch() : dir_(fs::temp_directory_path() / ("quatfeat_tri_cli_" + std::to_string(::getpid()))) {
    fs::create_directories(dir_);
  }
  ~Scratch() {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

 private:
  fs::path dir_;
};

// Runs `binary args` with stdout discarded and stderr captured.
RunResult runApp(const std::string& binary, const std::string& args, const Scratch& scratch) {
  const std::string err_path = scratch.path("stderr.txt");
  const std::string cmd = "'" + binary + "' " + args + " >/dev/null 2>'" + err_path + "'";
  const int status = std::system(cmd.c_str());
  RunResult r;
  if (status != -1 && WIFEXITED(status)) r.exit_code = WEXITSTATUS(status);
  std::ifstream in(err_path);
  std::ostringstream os;
  os << in.rdbuf();
  r.err = os.str();
  return r;
}

struct BadFlag {
  const char* args;
  const char* mentions;  // the message must name the flag or the value
};

void expectRejected(const std::string& binary, const BadFlag& bad) {
  Scratch scratch;
  const RunResult r = runApp(binary, bad.args, scratch);
  EXPECT_EQ(r.exit_code, 2) << bad.args << "\n" << r.err;
  EXPECT_NE(r.err.find(bad.mentions), std::string::npos) << bad.args << " -> " << r.err;
}

TEST(TriangulationCli, RejectsBadFlagsWithExitCode2) {
  const BadFlag cases[] = {
      {"--trials 0", "--trials"},
      {"--trials abc", "--trials"},
      {"--noise -1e-4", "--noise"},
      {"--noise inf", "--noise"},
      {"--baseline 0", "--baseline"},
      {"--depths 10 -5", "--depths"},
      {"--threads 0", "--threads"},
      {"--iterations 0", "--iterations"},
      {"--lambda -1", "--lambda"},
      {"--converge-probability 1", "--converge-probability"},
      {"--parameterizations polar", "polar"},
      {"--no-such-flag", "--no-such-flag"},
  };
  for (const BadFlag& bad : cases) expectRejected(QUATFEAT_TRIANGULATION_APP, bad);
}

TEST(TriangulationCli, PinnedCommandLineWritesPinnedJson) {
  Scratch scratch;
  const std::string json = scratch.path("t.json");
  const std::string csv = scratch.path("csv");
  const RunResult r =
      runApp(QUATFEAT_TRIANGULATION_APP,
             "--trials 3 --seed 9 --json '" + json + "' --csv '" + csv + "' --quiet", scratch);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream in(json);
  const nlohmann::json j = nlohmann::json::parse(in);
  ASSERT_GE(j["results"].size(), 9u);  // 3 depths x at least 3 parameterizations
  for (const auto& row : j["results"]) {
    EXPECT_EQ(row["trials"].get<long>(), 3);
    EXPECT_EQ(row["anees_bounds"].size(), 2u);
    EXPECT_EQ(row["rms_native_error"].size(), 3u);
    for (const char* key : {"depth", "parameterization", "converged_fraction", "anees",
                            "median_rel_depth_error", "seconds"}) {
      EXPECT_TRUE(row.contains(key)) << key;
    }
  }
  EXPECT_TRUE(fs::exists(csv + "/trials.csv"));
}

TEST(InitBoundCli, RejectsBadFlagsWithExitCode2) {
  const BadFlag cases[] = {
      {"--samples 0", "--samples"},    {"--samples -3", "--samples"},
      {"--samples many", "--samples"}, {"--csv-samples -1", "--csv-samples"},
      {"--bogus", "--bogus"},
  };
  for (const BadFlag& bad : cases) expectRejected(QUATFEAT_INIT_BOUND_APP, bad);
}

TEST(InitBoundCli, PinnedCommandLineWritesPinnedJson) {
  Scratch scratch;
  const std::string json = scratch.path("b.json");
  const RunResult r =
      runApp(QUATFEAT_INIT_BOUND_APP,
             "--samples 2000 --seed 4 --json '" + json + "' --csv '" + scratch.path("s.csv") + "'",
             scratch);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream in(json);
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["samples"].get<long>(), 2000);
  EXPECT_EQ(j["covariance"].size(), 3u);
  EXPECT_LE(j["max_norm"].get<double>(), 1.0 + 1e-12);
  EXPECT_NEAR(j["analytic"].get<double>(), 5.0 / 18.0, 1e-15);
}

}  // namespace
