// Running the matplotlib plot scripts in apps/plots/ from an app's --plot flag.
#pragma once

#include <string>
#include <vector>

namespace quatfeat::apps {

/// Where the plot scripts are: $QUATFEAT_PLOT_DIR if set, else the source tree's
/// apps/plots (compiled in), else the installed share/quatfeat/plots beside the binary.
std::string plotScriptDir();

/// The first of $QUATFEAT_PYTHON, python3 (PATH) and /usr/bin/python3 that imports
/// matplotlib, or "" when none does.
std::string plotPython();

/// True when plotPython() found an interpreter.
bool matplotlibAvailable();

/// Runs python3 <plotScriptDir()>/<script> <args...>. When python3 or matplotlib is
/// missing it prints, plainly, what to install and returns false; a failing script also
/// returns false with a message. Never throws.
bool runPlotScript(const std::string& script, const std::vector<std::string>& args);

}  // namespace quatfeat::apps
