#include "common/plot.hpp"

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <utility>
#include <vector>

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

// The folder setPlotScriptDir() gave ("" for none).
std::string& plotScriptDirOverride() {
  static std::string dir;
  return dir;
}

}  // namespace

void setPlotScriptDir(std::string dir) { plotScriptDirOverride() = std::move(dir); }

std::string plotScriptDir() {
  if (const char* env = std::getenv("QUATFEAT_PLOT_DIR")) return env;
  if (!plotScriptDirOverride().empty()) return plotScriptDirOverride();
  const std::filesystem::path source(QUATFEAT_PLOT_SCRIPT_DIR);
  if (std::filesystem::exists(source)) return source.string();
  return "share/quatfeat/plots";
}

std::string plotPython() {
  std::vector<std::string> candidates;
  if (const char* env = std::getenv("QUATFEAT_PYTHON")) candidates.emplace_back(env);
  // python3 on PATH first; the system interpreter too, since a PATH python3 (pyenv, a venv)
  // does not see Debian's python3-matplotlib.
  candidates.emplace_back("python3");
  candidates.emplace_back("/usr/bin/python3");
  for (const std::string& python : candidates) {
    const std::string probe = shellQuote(python) + " -c 'import matplotlib' >/dev/null 2>&1";
    if (std::system(probe.c_str()) == 0) return python;
  }
  return "";
}

bool matplotlibAvailable() { return !plotPython().empty(); }

bool runPlotScript(const std::string& script, const std::vector<std::string>& args) {
  const std::string python = plotPython();
  if (python.empty()) {
    std::cerr << "--plot: python3 with matplotlib is needed to draw the figures and was not "
                 "found. Install it with 'apt-get install python3-matplotlib python3-numpy' "
                 "(scripts/install-deps.sh does) or 'python3 -m pip install matplotlib numpy', "
                 "then run the same command again. The other outputs were written.\n";
    return false;
  }
  std::ostringstream cmd;
  cmd << shellQuote(python) << ' '
      << shellQuote((std::filesystem::path(plotScriptDir()) / script).string());
  for (const auto& a : args) cmd << ' ' << shellQuote(a);
  const int rc = std::system(cmd.str().c_str());
  if (rc != 0) {
    std::cerr << "--plot: the plot script " << script << " failed (exit status " << rc << ")\n";
    return false;
  }
  return true;
}

}  // namespace quatfeat::apps
