// The BAL samples the repository carries in data/bal/ (bzip2-compressed public problems
// from "Bundle Adjustment in the Large"); the build passes the source directory in.
#pragma once

#include <string>

namespace quatfeat::test {

/// The path of data/bal/<name>.bz2 in the source tree.
inline std::string balSample(const std::string& name) {
  return std::string(QUATFEAT_SOURCE_DIR) + "/data/bal/" + name + ".bz2";
}

}  // namespace quatfeat::test

/// Declares `const std::string var` with the sample's path.
#define QUATFEAT_REQUIRE_BAL_SAMPLE(var, name) \
  const std::string var = ::quatfeat::test::balSample(name)
