// quatfeat-observability's command line in process: parse() exits 2 naming a bad flag,
// run() writes the JSON with its documented keys.
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "vio/observability_app.hpp"

namespace quatfeat::apps::observability {
namespace {

int parseOnly(const std::vector<std::string>& args, std::string* err_text) {
  Options o;
  std::ostringstream out, err;
  const std::optional<int> code = parse(args, &o, out, err);
  *err_text = err.str();
  return code ? *code : -1;
}

TEST(VioObservabilityApp, BadFlagsExit2NamingTheFlag) {
  struct Case {
    std::vector<std::string> args;
    std::string named;
  };
  const std::vector<Case> cases = {{{"--window", "0"}, "--window"},
                                   {{"--duration", "nan"}, "--duration"},
                                   {{"--threshold", "0.5"}, "--threshold"},
                                   {{"--filters", "kalman"}, "--filters"},
                                   {{"--linearizations", "fej"}, "--linearizations"},
                                   {{"--no-such-flag"}, "--no-such-flag"}};
  for (const Case& c : cases) {
    std::string err;
    EXPECT_EQ(parseOnly(c.args, &err), 2) << c.args[0];
    EXPECT_NE(err.find(c.named), std::string::npos) << err;
  }
  std::string err;
  EXPECT_EQ(parseOnly({"--help"}, &err), 0);
  EXPECT_EQ(parseOnly({"--window", "5"}, &err), -1);
}

TEST(VioObservabilityApp, JsonHasTheResultsKeys) {
  const std::string path = ::testing::TempDir() + "/observability_app_test.json";
  const std::string csv = ::testing::TempDir() + "/observability_app_test.csv";
  Options o;
  std::ostringstream out, err;
  ASSERT_FALSE(parse({"--duration", "2", "--filters", "quaternion_camera", "--window", "8",
                      "--quiet", "--json", path, "--csv", csv},
                     &o, out, err))
      << err.str();
  ASSERT_EQ(run(o, out, nullptr, err), 0) << err.str();
  std::ifstream f(path);
  ASSERT_TRUE(f.good());
  const nlohmann::json j = nlohmann::json::parse(f);
  ASSERT_EQ(j.at("results").size(), 2u);  // oc and standard
  for (const nlohmann::json& r : j.at("results")) {
    for (const char* key :
         {"filter", "linearization", "rank", "nullspace_dim", "max_principal_angle_deg",
          "residual_position_max", "residual_yaw", "yaw_sigma_start_deg", "yaw_sigma_end_deg",
          "yaw_sigma_end_over_start", "yaw_nees", "yaw_information_sigma_end_over_start", "windows",
          "series"}) {
      EXPECT_TRUE(r.contains(key)) << key;
    }
    EXPECT_EQ(r.at("filter"), "quaternion_camera");
    EXPECT_GE(r.at("windows").size(), 1u);
    EXPECT_EQ(r.at("series").at("t").size(), r.at("series").at("yaw_sigma_deg").size());
  }
  EXPECT_EQ(j.at("results")[0].at("linearization"), "oc");
  EXPECT_EQ(j.at("results")[1].at("linearization"), "standard");
  EXPECT_NE(out.str().find("quaternion_camera"), std::string::npos);  // the table
  // The CSV: a header and one row per image and linearization.
  std::ifstream c(csv);
  std::string line;
  ASSERT_TRUE(std::getline(c, line));
  EXPECT_EQ(line.rfind("filter,linearization,t,yaw_sigma_deg", 0), 0u) << line;
  std::size_t lines = 0;
  while (std::getline(c, line)) ++lines;
  EXPECT_EQ(lines, 2 * j.at("results")[0].at("series").at("t").size());
}

}  // namespace
}  // namespace quatfeat::apps::observability
