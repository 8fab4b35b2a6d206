// quatfeat-fuzz-cli-all: every app's command-line parser (parse() of each app module, never
// run()) on arguments split from the input at newlines. parse() must not throw, must
// return "go on", 0 (help) or 2 (bad input, with a message), and a message must come with
// every 2. Inputs naming --config are skipped: that flag reads a file, and the config
// reader has its own target (quatfeat-fuzz-vio-config).
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "bundle_adjustment/ba_benchmark_app.hpp"
#include "bundle_adjustment/ba_generate_app.hpp"
#include "bundle_adjustment/bundle_adjust_app.hpp"
#include "fuzz_check.hpp"
#include "linearity/linearity_app.hpp"
#include "triangulation/init_bound_app.hpp"
#include "triangulation/triangulation_app.hpp"
#include "vio/observability_app.hpp"
#include "vio/vio_app.hpp"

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

template <typename Options, typename Parse>
void checkParse(const std::vector<std::string>& args, Parse parse) {
  Options options;
  std::ostringstream out, err;
  const std::optional<int> code = parse(args, &options, out, err);
  require(!code || *code == 0 || *code == 2, "parse returns go on, 0 or 2");
  if (code && *code == 2) require(!err.str().empty(), "exit code 2 comes with a message");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  if (text.find("--config") != std::string::npos) return 0;
  const std::vector<std::string> args = splitLines(text);
  namespace apps = quatfeat::apps;
  checkParse<apps::bundle_adjust::Options>(args, apps::bundle_adjust::parse);
  checkParse<apps::ba_benchmark::Options>(args, apps::ba_benchmark::parse);
  checkParse<apps::ba_generate::Options>(args, apps::ba_generate::parse);
  checkParse<apps::triangulation::Options>(args, apps::triangulation::parse);
  checkParse<apps::init_bound::Options>(args, apps::init_bound::parse);
  checkParse<apps::vio::Options>(args, apps::vio::parse);
  checkParse<apps::linearity::Options>(args, apps::linearity::parse);
  checkParse<apps::observability::Options>(args, apps::observability::parse);
  return 0;
}
