// Locating the shared BAL samples (never copied into the repository): $QUATFEAT_SHARED_DIR
// (set by CTest) or ../shared beside the checkout. Tests skip when they are absent.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <string>

namespace quatfeat::testing {

/// The path of data/bal/<name> in the shared folder, or "" when it does not exist.
inline std::string balSample(const std::string& name) {
  namespace fs = std::filesystem;
  const char* env = std::getenv("QUATFEAT_SHARED_DIR");
  for (const fs::path& base : {env != nullptr ? fs::path(env) : fs::path(), fs::path("../shared"),
                              fs::path("../../shared"), fs::path("../../../shared")}) {
    if (base.empty()) continue;
    const fs::path p = base / "data" / "bal" / name;
    if (fs::exists(p)) return p.string();
  }
  return "";
}

}  // namespace quatfeat::testing

/// Declares `const std::string var` with the sample's path, or skips the test.
#define QUATFEAT_REQUIRE_BAL_SAMPLE(var, name)                                              \
  const std::string var = ::quatfeat::testing::balSample(name);                           \
  if (var.empty()) {                                                                      \
    GTEST_SKIP() << "BAL sample " << name                                                 \
                 << " not found: set QUATFEAT_SHARED_DIR to the folder holding data/bal/"; \
  }
