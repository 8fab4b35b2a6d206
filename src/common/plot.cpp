#include "common/plot.hpp"

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <sstream>

namespace quatfeat::apps {
namespace {
// Single-quote a word for /bin/sh.
std::string shellQuote(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') {
      out += "'\\''";
    } else {
      out += c;
    }
  }
  return out + "'";
}
}  // namespace

std::string plotScriptDir() {
  if (const char* env = std::getenv("QUATFEAT_PLOT_DIR")) return env;
  const std::filesystem::path source(QUATFEAT_PLOT_SCRIPT_DIR);
  if (std::filesystem::exists(source)) return source.string();
  return "share/quatfeat/plots";
}

bool matplotlibAvailable() {
  return std::system("python3 -c 'import matplotlib' >/dev/null 2>&1") == 0;
}

bool runPlotScript(const std::string& script, const std::vector<std::string>& args) {
  if (!matplotlibAvailable()) {
    std::cerr << "--plot: python3 with matplotlib is needed to draw the figures and was not "
                 "found. Install it with 'python3 -m pip install matplotlib numpy' (or "
                 "'apt-get install python3-matplotlib'), then run the same command again. "
                 "The CSV files were written.\n";
    return false;
  }
  std::ostringstream cmd;
  cmd << "python3 " << shellQuote((std::filesystem::path(plotScriptDir()) / script).string());
  for (const auto& a : args) cmd << ' ' << shellQuote(a);
  const int rc = std::system(cmd.str().c_str());
  if (rc != 0) {
    std::cerr << "--plot: the plot script " << script << " failed (exit status " << rc << ")\n";
    return false;
  }
  return true;
}

}  // namespace quatfeat::apps
