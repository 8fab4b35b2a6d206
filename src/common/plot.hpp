// Running the matplotlib plot scripts in apps/plots/ from an app's --plot flag.
#pragma once

#include <string>
#include <vector>

namespace quatfeat::apps {

/// Where the plot scripts are: $QUATFEAT_PLOT_DIR if set, else the folder given to
/// setPlotScriptDir(), else the source tree's apps/plots (compiled in), else
/// share/quatfeat/plots.
std::string plotScriptDir();

/// Makes plotScriptDir() return `dir` when $QUATFEAT_PLOT_DIR is not set ("" undoes it). The
/// Python package calls it on import with the copy of apps/plots its wheel ships, so that
/// plot=True works wherever the package is installed. Not thread-safe against a concurrent
/// plotScriptDir(): call it before the apps run.
void setPlotScriptDir(std::string dir);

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
