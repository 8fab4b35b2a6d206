// The registry of the apps (src/apps/registry.hpp): it has every app executable the build
// makes, its names are unique, unknown names are not found, and each entry runs its own
// app's parser (--help names its executable; a bad flag, or a --json in a folder that does
// not exist, is exit 2 naming the flag).
#include "apps/registry.hpp"

#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace {

using quatfeat::apps::AppEntry;
using quatfeat::apps::apps;
using quatfeat::apps::findApp;
using quatfeat::apps::Stage;

std::set<std::string> split(const std::string& csv) {
  std::set<std::string> items;
  std::stringstream in(csv);
  std::string item;
  while (std::getline(in, item, ',')) {
    if (!item.empty()) items.insert(item);
  }
  return items;
}

TEST(AppRegistry, HasEveryAppExecutableTheBuildMakes) {
  if (!QUATFEAT_APPS_BUILT) GTEST_SKIP() << "the apps are not built (QUATFEAT_BUILD_APPS OFF)";
  const std::set<std::string> configured = split(QUATFEAT_APP_EXECUTABLES);
  ASSERT_FALSE(configured.empty());
  std::set<std::string> registered;
  for (const AppEntry& app : apps()) registered.insert(app.executable);
  EXPECT_EQ(registered, configured);
}

TEST(AppRegistry, NamesAndExecutablesAreUnique) {
  std::set<std::string> names, executables;
  for (const AppEntry& app : apps()) {
    EXPECT_TRUE(names.insert(app.name).second) << app.name;
    EXPECT_TRUE(executables.insert(app.executable).second) << app.executable;
  }
  EXPECT_FALSE(names.empty());
}

TEST(AppRegistry, EverySummaryIsOneLine) {
  for (const AppEntry& app : apps()) {
    const std::string summary = app.summary;
    EXPECT_FALSE(summary.empty()) << app.name;
    EXPECT_EQ(summary.find('\n'), std::string::npos) << app.name;
  }
}

TEST(AppRegistry, FindAppReturnsTheEntryOrNull) {
  for (const AppEntry& app : apps()) EXPECT_EQ(findApp(app.name), &app) << app.name;
  EXPECT_EQ(findApp("no_such_app"), nullptr);
  EXPECT_EQ(findApp(""), nullptr);
  // The executable's name is not an entry's name.
  EXPECT_EQ(findApp(apps().front().executable), nullptr);
}

TEST(AppRegistry, HelpExitsZeroAndNamesItsExecutable) {
  for (const AppEntry& app : apps()) {
    std::ostringstream out, err;
    nlohmann::json report;
    Stage stage = Stage::kRun;
    EXPECT_EQ(app.call({"--help"}, out, err, &report, &stage), 0) << app.name << ": " << err.str();
    EXPECT_EQ(stage, Stage::kParse) << app.name;
    EXPECT_TRUE(report.is_null()) << app.name;
    EXPECT_NE(out.str().find(std::string("Usage: ") + app.executable), std::string::npos)
        << app.name << ": " << out.str();

    std::ostringstream parse_out, parse_err;
    const std::optional<int> code = app.parse({"--help"}, parse_out, parse_err);
    ASSERT_TRUE(code.has_value()) << app.name;
    EXPECT_EQ(*code, 0) << app.name;
    EXPECT_EQ(parse_out.str(), out.str()) << app.name;
  }
}

// --quiet, which every app has, with a value that is not a bool: CLI11 reports it before
// any required flag is missed (an unknown flag would come after those of ba_benchmark and
// ba_generate).
TEST(AppRegistry, BadFlagExitsTwoNamingTheFlag) {
  const std::vector<std::string> bad = {"--quiet=maybe"};
  for (const AppEntry& app : apps()) {
    std::ostringstream out, err;
    Stage stage = Stage::kRun;
    EXPECT_EQ(app.call(bad, out, err, nullptr, &stage), 2) << app.name;
    EXPECT_EQ(stage, Stage::kParse) << app.name;
    EXPECT_NE(err.str().find("--quiet = maybe"), std::string::npos)
        << app.name << ": " << err.str();
    EXPECT_NE(err.str().find(app.executable), std::string::npos) << app.name << ": " << err.str();

    std::ostringstream parse_out, parse_err;
    EXPECT_EQ(app.parse(bad, parse_out, parse_err), std::optional<int>(2)) << app.name;
    EXPECT_NE(parse_err.str().find("--quiet = maybe"), std::string::npos) << app.name;
  }
}

// --json, which every app has, in a folder that does not exist: exit 2 from parse(), so the
// app stops before its work (and before a required flag is missed, as above).
TEST(AppRegistry, JsonInAMissingFolderExitsTwoBeforeTheWork) {
  const std::vector<std::string> bad = {"--json=/nonexistent-quatfeat/out.json"};
  for (const AppEntry& app : apps()) {
    std::ostringstream out, err;
    nlohmann::json report;
    Stage stage = Stage::kRun;
    EXPECT_EQ(app.call(bad, out, err, &report, &stage), 2) << app.name << ": " << err.str();
    EXPECT_EQ(stage, Stage::kParse) << app.name;
    EXPECT_TRUE(report.is_null()) << app.name;
    EXPECT_NE(err.str().find("--json: the folder /nonexistent-quatfeat does not exist"),
              std::string::npos)
        << app.name << ": " << err.str();
  }
}

}  // namespace
