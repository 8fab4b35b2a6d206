// The apps from Python: _run_app(name, args) parses the flags and runs the app (any entry of
// the registry, src/apps/registry.hpp) exactly as its main() does, with the output captured
// and the JSON report returned.
// python/quatfeat/_apps.py turns keyword arguments into the flags and the result into a dict.
#include <filesystem>
#include <optional>
#include <ostream>
#include <sstream>
#include <string>
#include <vector>

#include <nanobind/nanobind.h>
#include <nanobind/stl/filesystem.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>
#include <nlohmann/json.hpp>

#include "apps/registry.hpp"
#include "bundle_adjustment/colmap_model.hpp"
#include "common/plot.hpp"
#include "module.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace quatfeat::python {
namespace {

/// What one app call gave: the stage it stopped at ("parse" or "run"), the exit code, the
/// JSON report as text (empty when there is none), and what the app wrote to out and err.
using AppResult = std::tuple<std::string, int, std::string, std::string, std::string>;

// The app named `name` in the registry (src/apps/registry.hpp), called as its main() does.
AppResult runByName(const std::string& name, const std::vector<std::string>& args) {
  const apps::AppEntry* app = apps::findApp(name);
  if (app == nullptr) throw nb::value_error(("unknown app " + name).c_str());
  nb::gil_scoped_release release;
  std::ostringstream out, err;
  nlohmann::json report;
  apps::Stage stage = apps::Stage::kParse;
  const int code = app->call(args, out, err, &report, &stage);
  // Strings that are not valid UTF-8 (a path, say) are replaced rather than thrown on.
  const std::string text =
      report.is_null() ? std::string()
                       : report.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  return {stage == apps::Stage::kRun ? "run" : "parse", code, text, out.str(), err.str()};
}

// Reads the COLMAP model in `source` and writes it to `destination` (created when missing,
// otherwise an empty folder) in `format` ("text", "binary", or the source's when empty).
std::string copyColmapModel(const std::filesystem::path& source_path,
                            const std::filesystem::path& destination_path,
                            const std::optional<std::string>& format) {
  const std::string source = source_path.string();
  const std::string destination = destination_path.string();
  namespace colmap = bundle_adjustment::colmap;
  if (format && *format != "text" && *format != "binary") {
    throw std::invalid_argument("format must be \"text\" or \"binary\", not \"" + *format + "\"");
  }
  nb::gil_scoped_release release;
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(destination, ec) &&
      !(fs::is_directory(destination, ec) && fs::is_empty(destination, ec))) {
    throw std::invalid_argument(destination + " exists and is not an empty folder");
  }
  const colmap::Format in = colmap::detectFormat(source);
  const colmap::Model model = colmap::readModel(source, in);
  const colmap::Format out =
      !format ? in : (*format == "text" ? colmap::Format::kText : colmap::Format::kBinary);
  fs::create_directories(destination);
  colmap::writeModel(model, destination, out);
  return out == colmap::Format::kText ? "text" : "binary";
}

}  // namespace

void bindApps(nb::module_& m) {
  std::vector<std::string> names;
  for (const apps::AppEntry& app : apps::apps()) names.emplace_back(app.name);
  m.attr("_apps") = nb::cast(names);
  m.def("copy_colmap_model", &copyColmapModel, "source"_a, "destination"_a, "format"_a = nb::none(),
        "Reads the COLMAP sparse model in source (text or binary, with rigs and frames when "
        "present; the camera models SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, RADIAL and OPENCV) "
        "and writes it to destination, a new or empty folder, in format (\"text\" or "
        "\"binary\"; None: the source's). Every number is written so that it reads back bit "
        "for bit. Returns the format written. Raises ValueError naming the file and line or "
        "byte offset for a malformed model.");
  m.def("_set_plot_script_dir", &apps::setPlotScriptDir, "dir"_a,
        "Where the apps' plot=True finds the plot scripts (unless $QUATFEAT_PLOT_DIR is set); "
        "quatfeat's __init__ sets it to the scripts installed with the package.");
  m.def("_plot_script_dir", &apps::plotScriptDir,
        "The folder the apps' plot=True runs the plot scripts from.");
  m.def("_run_app", &runByName, "name"_a, "args"_a,
        "Runs an app (one of _apps, the registry's names) with its flags: (stage, exit code, JSON "
        "report, out, err). "
        "The public functions are quatfeat.bundle_adjust, triangulation_experiment and "
        "init_bound.");
}

}  // namespace quatfeat::python
