// The output-path checks of src/common/cli.hpp: a flag naming a file is refused when its
// folder does not exist or when it names a folder; a flag naming a folder is refused when it
// names a file. Both stop the parse with exit 2 and a message naming the flag.
#include "common/cli.hpp"

#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace quatfeat::apps {
namespace {

namespace fs = std::filesystem;

struct Parsed {
  std::optional<int> code;
  std::string err;
};

Parsed parseWith(const std::vector<std::string>& args) {
  CLI::App app{"test", "test-app"};
  std::string file, folder;
  app.add_option("--file", file)->check(outputFile());
  app.add_option("--folder", folder)->check(outputFolder());
  std::ostringstream out, err;
  Parsed p;
  p.code = parseArguments(app, args, out, err);
  p.err = err.str();
  return p;
}

class OutputPaths : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("quatfeat-cli-test-" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    std::ofstream(dir_ / "a-file.txt") << "x\n";
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

TEST_F(OutputPaths, FileInAnExistingFolderOrTheCurrentOnePasses) {
  EXPECT_EQ(parseWith({"--file", path("new.json")}).code, std::nullopt);
  EXPECT_EQ(parseWith({"--file", path("a-file.txt")}).code, std::nullopt);  // overwritten
  EXPECT_EQ(parseWith({"--file", "in-the-current-folder.json"}).code, std::nullopt);
  EXPECT_EQ(parseWith({}).code, std::nullopt);  // not given
}

TEST_F(OutputPaths, FileInAMissingFolderIsExitTwoNamingFlagAndFolder) {
  const Parsed p = parseWith({"--file", path("no/such/x.json")});
  EXPECT_EQ(p.code, std::optional<int>(kExitBadInput));
  EXPECT_NE(p.err.find("--file: the folder " + path("no/such") + " does not exist"),
            std::string::npos)
      << p.err;
  EXPECT_FALSE(fs::exists(path("no")));
}

TEST_F(OutputPaths, FileThatIsAFolderIsExitTwo) {
  const Parsed p = parseWith({"--file", dir_.string()});
  EXPECT_EQ(p.code, std::optional<int>(kExitBadInput));
  EXPECT_NE(p.err.find("--file: " + dir_.string() + " is a folder"), std::string::npos) << p.err;
}

TEST_F(OutputPaths, FolderMayBeNewOrExistButNotAFile) {
  EXPECT_EQ(parseWith({"--folder", path("new/nested")}).code, std::nullopt);  // made with parents
  EXPECT_EQ(parseWith({"--folder", dir_.string()}).code, std::nullopt);
  const Parsed p = parseWith({"--folder", path("a-file.txt")});
  EXPECT_EQ(p.code, std::optional<int>(kExitBadInput));
  EXPECT_NE(p.err.find("--folder: " + path("a-file.txt") + " is a file, not a folder"),
            std::string::npos)
      << p.err;
}

}  // namespace
}  // namespace quatfeat::apps
