// quatfeat-fuzz-vio-config: the quatfeat-vio --config reader on arbitrary text. Only
// ConfigFileError may escape; the arguments of an accepted config start with a flag.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "fuzz_check.hpp"
#include "vio/config_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::vector<std::string> args;
  try {
    args = quatfeat::vio::configFileArguments(text, "fuzz.json");
  } catch (const quatfeat::vio::ConfigFileError&) {
    return 0;
  }
  quatfeat::fuzz::require(args.empty() || args.front().rfind("--", 0) == 0,
                          "the arguments start with a flag");
  return 0;
}
