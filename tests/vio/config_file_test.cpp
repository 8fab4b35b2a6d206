// The --config file of quatfeat-vio: JSON text to arguments, and its errors.
#include "vio/config_file.hpp"

#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace quatfeat::vio {
namespace {

using Args = std::vector<std::string>;

// The error message for `text`, or "" when it is accepted.
std::string configError(const std::string& text) {
  try {
    configFileArguments(text, "c.json");
  } catch (const ConfigFileError& e) {
    return e.what();
  }
  return "";
}

TEST(VioConfigFile, EveryValueKindBecomesArguments) {
  EXPECT_EQ(
      configFileArguments(
          R"({"runs": 2, "duration": 1.5, "out": "dir", "plot": true, "zoh": false,)"
          R"( "filters": ["invdepth", 3]})",
          "c.json"),
      (Args{"--duration=1.5", "--filters", "invdepth", "3", "--out=dir", "--plot", "--runs=2"}));
  EXPECT_EQ(configFileArguments("{}", "c.json"), Args{});
}

TEST(VioConfigFile, MalformedTextNamesTheFile) {
  EXPECT_NE(configError("{\n \"runs\": oops\n}").find("c.json: malformed JSON"), std::string::npos);
  EXPECT_NE(configError("").find("c.json: malformed JSON"), std::string::npos);
  // A number beyond double's range: nlohmann throws out_of_range, not parse_error (found
  // by quatfeat-fuzz-vio-config; it used to escape and abort the app).
  EXPECT_NE(configError(R"({"duration": 1e999})").find("c.json: malformed JSON"),
            std::string::npos);
  EXPECT_NE(configError("[1]").find("c.json: the config must be a JSON object"), std::string::npos);
  EXPECT_NE(configError(R"({"config": "x.json"})").find("cannot name another config"),
            std::string::npos);
  EXPECT_NE(configError(R"({"runs": null})").find("value of 'runs' must be"), std::string::npos);
  EXPECT_NE(configError(R"({"runs": {"a": 1}})").find("value of 'runs' must be"),
            std::string::npos);
}

TEST(VioConfigFile, ExpandPutsTheFileBeforeTheCommandLine) {
  const std::string path = ::testing::TempDir() + "/vio_config_file_test.json";
  {
    std::ofstream out(path);
    out << R"({"runs": 3})";
  }
  EXPECT_EQ(expandConfigFile({"--config", path, "--runs", "1"}),
            (Args{"--runs=3", "--config", path, "--runs", "1"}));
  EXPECT_EQ(expandConfigFile({"--config=" + path}), (Args{"--runs=3", "--config=" + path}));
  EXPECT_EQ(expandConfigFile({"--runs", "1"}), (Args{"--runs", "1"}));
  std::remove(path.c_str());
  try {
    expandConfigFile({"--config", path});
    FAIL() << "a missing config file was accepted";
  } catch (const ConfigFileError& e) {
    EXPECT_EQ(std::string(e.what()), "cannot read config file " + path);
  }
}

}  // namespace
}  // namespace quatfeat::vio
