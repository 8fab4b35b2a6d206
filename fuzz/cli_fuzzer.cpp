// quatfeat-fuzz-cli-all: every app's command-line parser (the parse-only function of each
// entry of the registry, src/apps/registry.hpp: parse() of the app's module, never run()) on
// arguments split from the input at newlines. parse() must not throw, must return "go on",
// 0 (help) or 2 (bad input, with a message), and a message must come with every 2. Inputs
// naming --config are skipped: that flag reads a file, and the config reader has its own
// target (quatfeat-fuzz-vio-config).
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "apps/registry.hpp"
#include "fuzz_check.hpp"

namespace {

using quatfeat::fuzz::require;

std::vector<std::string> splitLines(const std::string& text) {
  std::vector<std::string> args;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t end = std::min(text.find('\n', start), text.size());
    args.push_back(text.substr(start, end - start));
    start = end + 1;
  }
  return args;
}

void checkParse(const std::vector<std::string>& args, const quatfeat::apps::AppEntry& app) {
  std::ostringstream out, err;
  const std::optional<int> code = app.parse(args, out, err);
  require(!code || *code == 0 || *code == 2, "parse returns go on, 0 or 2");
  if (code && *code == 2) require(!err.str().empty(), "exit code 2 comes with a message");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  if (text.find("--config") != std::string::npos) return 0;
  const std::vector<std::string> args = splitLines(text);
  for (const quatfeat::apps::AppEntry& app : quatfeat::apps::apps()) checkParse(args, app);
  return 0;
}
