// The apps from Python: _run_app(name, args) parses the flags and runs the app's module in
// src/ exactly as its main() does, with the output captured and the JSON report returned.
// python/quatfeat/_apps.py turns keyword arguments into the flags and the result into a dict.
#include <optional>
#include <ostream>
#include <sstream>
#include <string>
#include <vector>

#include <nanobind/nanobind.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>
#include <nlohmann/json.hpp>

#include "module.hpp"
#include "triangulation/init_bound_app.hpp"
#include "triangulation/triangulation_app.hpp"
#ifdef QUATFEAT_PYTHON_HAVE_BUNDLE_ADJUST
#include "bundle_adjustment/bundle_adjust_app.hpp"
#endif

namespace nb = nanobind;
using namespace nb::literals;

namespace quatfeat::python {
namespace {

/// What one app call gave: the stage it stopped at ("parse" or "run"), the exit code, the
/// JSON report as text (empty when there is none), and what the app wrote to out and err.
using AppResult = std::tuple<std::string, int, std::string, std::string, std::string>;

template <typename Options>
AppResult runApp(std::optional<int> (*parse)(const std::vector<std::string>&, Options*,
                                             std::ostream&, std::ostream&),
                 int (*run)(const Options&, std::ostream&, nlohmann::json*, std::ostream&),
                 const std::vector<std::string>& args) {
  std::ostringstream out, err;
  Options options;
  if (const std::optional<int> code = parse(args, &options, out, err)) {
    return {"parse", *code, std::string(), out.str(), err.str()};
  }
  nlohmann::json report;
  const int code = run(options, out, &report, err);
  // Strings that are not valid UTF-8 (a path, say) are replaced rather than thrown on.
  const std::string text =
      report.is_null() ? std::string()
                       : report.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  return {"run", code, text, out.str(), err.str()};
}

AppResult runByName(const std::string& name, const std::vector<std::string>& args) {
  nb::gil_scoped_release release;
  if (name == "triangulation") {
    return runApp(&apps::triangulation::parse, &apps::triangulation::run, args);
  }
  if (name == "init_bound") return runApp(&apps::init_bound::parse, &apps::init_bound::run, args);
#ifdef QUATFEAT_PYTHON_HAVE_BUNDLE_ADJUST
  if (name == "bundle_adjust") {
    return runApp(&apps::bundle_adjust::parse, &apps::bundle_adjust::run, args);
  }
#endif
  throw nb::value_error(("unknown app " + name).c_str());
}

}  // namespace

void bindApps(nb::module_& m) {
  std::vector<std::string> names = {"triangulation", "init_bound"};
#ifdef QUATFEAT_PYTHON_HAVE_BUNDLE_ADJUST
  names.push_back("bundle_adjust");
#endif
  m.attr("_apps") = nb::cast(names);
  m.def("_run_app", &runByName, "name"_a, "args"_a,
        "Runs an app (one of _apps) with its flags: (stage, exit code, JSON report, out, err). "
        "The public functions are quatfeat.bundle_adjust, triangulation_experiment and "
        "init_bound.");
}

}  // namespace quatfeat::python
