#include "bundle_adjustment/ba_generate_app.hpp"

#include <chrono>
#include <cstddef>
#include <exception>
#include <ostream>
#include <stdexcept>
#include <utility>

#include <CLI/CLI.hpp>

#include "bundle_adjustment/bal_problem.hpp"
#include "common/cli.hpp"
#include "common/output.hpp"
#include "common/progress.hpp"

namespace quatfeat::apps::ba_generate {
namespace {

namespace ba = quatfeat::bundle_adjustment;
using output::format;

// The flag of each StressOptions field the app sets, so that validate()'s messages name
// the flag.
const std::pair<const char*, const char*> kFlagOfField[] = {
    {"StressOptions.cameras", "--cameras"},
    {"StressOptions.points", "--points"},
    {"StressOptions.outlier_fraction", "--outliers"},
    {"StressOptions.noise_px", "--noise"},
    {"StressOptions.infinity_share", "--infinity-share"},
    {"StressOptions.principal_share", "--principal-share"},
    {"StressOptions.track_window", "--track-window"},
    {"StressOptions.wide_baseline", "--wide-baseline"},
    {"StressOptions.narrow_baseline", "--narrow-baseline"},
    {"StressOptions.rotation_noise_deg", "--rotation-noise"},
    {"StressOptions.centre_noise", "--centre-noise"},
};

std::string withFlagNames(std::string message) {
  for (const auto& [field, flag] : kFlagOfField) {
    const std::string prefix = std::string(field) + ":";
    if (message.compare(0, prefix.size(), prefix) == 0) {
      return flag + message.substr(prefix.size() - 1);
    }
  }
  return message;
}

void addFlags(CLI::App& app, Options* o) {
  ba::StressOptions& g = o->generator;
  app.add_option("--output", o->output, "the start problem as a BAL file (.bz2: compressed)")
      ->check(outputFile())
      ->required();
  app.add_option("--truth", o->truth,
                 "the ground truth as a BAL file: true cameras and points, noiseless pixels")
      ->check(outputFile());
  app.add_option("--json", o->json, "write the summary (counts per kind, options) to this path")
      ->check(outputFile());
  app.add_option("--seed", g.seed, "random seed: the same seed makes the same files")
      ->capture_default_str();
  app.add_option("--cameras", g.cameras, "cameras, in rigs of 5 (forward x2, left, right, back)")
      ->check(CLI::Range(2, ba::kStressMaxCameras))
      ->capture_default_str();
  app.add_option("--points", g.points, "points")
      ->check(CLI::Range(1, ba::kStressMaxPoints))
      ->capture_default_str();
  app.add_option("--outliers", g.outlier_fraction,
                 "fraction of observations replaced by a uniform random pixel")
      ->check(finiteRange(0.0, 0.5))
      ->capture_default_str();
  app.add_option("--noise", g.noise_px, "pixel noise sigma of the other observations [px]")
      ->check(finiteRange(0.0, 100.0))
      ->capture_default_str();
  app.add_option("--infinity-share", g.infinity_share, "share of the points at infinity")
      ->check(finiteRange(0.0, 1.0))
      ->capture_default_str();
  app.add_option("--principal-share", g.principal_share,
                 "share of the points near the principal plane of a camera that sees them")
      ->check(finiteRange(0.0, 1.0))
      ->capture_default_str();
  app.add_option("--track-window", g.track_window,
                 "a point is looked for in the cameras up to this many indices from the one it "
                 "was placed for")
      ->check(CLI::Range(1, ba::kStressMaxCameras))
      ->capture_default_str();
  app.add_option("--wide-baseline", g.wide_baseline, "distance between the rigs [m]")
      ->check(finiteRange(1e-6, 1e3))
      ->capture_default_str();
  app.add_option("--narrow-baseline", g.narrow_baseline,
                 "distance between the cameras of a rig [m]")
      ->check(finiteRange(1e-6, 1e3))
      ->capture_default_str();
  app.add_option("--rotation-noise", g.rotation_noise_deg,
                 "start: camera rotation error [deg] (0.75-1.25 times it, random axes)")
      ->check(finiteRange(0.0, 10.0))
      ->capture_default_str();
  app.add_option("--centre-noise", g.centre_noise,
                 "start: camera centre error sigma, as a fraction of --wide-baseline")
      ->check(finiteRange(0.0, 1.0))
      ->capture_default_str();
  app.add_flag("--quiet", o->quiet, "no progress line on stderr");
}

constexpr ba::StressPointKind kKinds[] = {ba::StressPointKind::kNear, ba::StressPointKind::kFar,
                                          ba::StressPointKind::kInfinity,
                                          ba::StressPointKind::kPrincipalPlane};
constexpr ba::StressCameraRole kRoles[] = {
    ba::StressCameraRole::kForward, ba::StressCameraRole::kLeft, ba::StressCameraRole::kRight,
    ba::StressCameraRole::kBackward};

const char* kindTitle(ba::StressPointKind kind) {
  switch (kind) {
    case ba::StressPointKind::kNear:
      return "near (1-100 m)";
    case ba::StressPointKind::kFar:
      return "far (100 m-10 km)";
    case ba::StressPointKind::kInfinity:
      return "at infinity";
    case ba::StressPointKind::kPrincipalPlane:
      return "near a principal plane";
  }
  return "?";
}

nlohmann::json optionsJson(const ba::StressOptions& g) {
  return {{"seed", g.seed},
          {"cameras", g.cameras},
          {"points", g.points},
          {"outlier_fraction", g.outlier_fraction},
          {"noise_px", g.noise_px},
          {"infinity_share", g.infinity_share},
          {"principal_share", g.principal_share},
          {"track_window", g.track_window},
          {"wide_baseline", g.wide_baseline},
          {"narrow_baseline", g.narrow_baseline},
          {"rotation_noise_deg", g.rotation_noise_deg},
          {"centre_noise", g.centre_noise},
          {"image_width", g.image_width},
          {"image_height", g.image_height},
          {"principal_bound", g.principal_bound}};
}

nlohmann::json summaryJson(const Options& o, const ba::StressProblem& p, const ba::StressSummary& s,
                           std::pair<double, double> seconds) {
  nlohmann::json j;
  j["output"] = o.output;
  j["truth"] = o.truth.empty() ? nlohmann::json() : nlohmann::json(o.truth);
  j["seed"] = o.generator.seed;
  j["options"] = optionsJson(o.generator);
  j["cameras"] = p.start.numCameras();
  j["points"] = p.start.numPoints();
  j["observations"] = p.start.numObservations();
  int outliers = 0;
  for (const ba::StressPointKind k : kKinds) {
    const auto i = static_cast<std::size_t>(k);
    j["kinds"][ba::toString(k)] = {
        {"points", s.points[i]}, {"observations", s.observations[i]}, {"outliers", s.outliers[i]}};
    outliers += s.outliers[i];
  }
  for (const ba::StressCameraRole r : kRoles) {
    j["camera_roles"][ba::toString(r)] = s.cameras[static_cast<std::size_t>(r)];
  }
  j["outliers"] = outliers;
  j["behind_camera_start"] = s.behind_camera_start;
  j["points_starting_behind"] = s.points_starting_behind;
  j["points_not_triangulated"] = s.points_not_triangulated;
  j["start_rms_px"] = output::number(s.start_rms_px);
  j["start_median_px"] = output::number(s.start_median_px);
  j["generate_seconds"] = seconds.first;
  j["write_seconds"] = seconds.second;
  return j;
}

void printTable(std::ostream& out, const Options& o, const ba::StressProblem& p,
                const ba::StressSummary& s, std::pair<double, double> seconds) {
  const ba::StressOptions& g = o.generator;
  out << kName << ": seed " << g.seed << " -> " << o.output;
  if (!o.truth.empty()) out << " (truth " << o.truth << ")";
  out << "\n";
  out << format(
      "  %d cameras (%d forward, %d left, %d right, %d backward), rigs %g m apart, "
      "%g m within\n",
      p.start.numCameras(), s.cameras[0], s.cameras[1], s.cameras[2], s.cameras[3], g.wide_baseline,
      g.narrow_baseline);
  out << format("  noise %g px, outliers %g, start rotation %g deg, centre %g of the baseline\n\n",
                g.noise_px, g.outlier_fraction, g.rotation_noise_deg, g.centre_noise);
  out << format("  %-24s %10s %13s %9s\n", "kind", "points", "observations", "outliers");
  int points = 0;
  int outliers = 0;
  for (const ba::StressPointKind k : kKinds) {
    const auto i = static_cast<std::size_t>(k);
    out << format("  %-24s %10d %13d %9d\n", kindTitle(k), s.points[i], s.observations[i],
                  s.outliers[i]);
    points += s.points[i];
    outliers += s.outliers[i];
  }
  out << format("  %-24s %10d %13d %9d\n\n", "total", points, p.start.numObservations(), outliers);
  const char* row = "  %-50s %d\n";
  out << format(row, "start: observations behind their camera", s.behind_camera_start);
  out << format(row, "start: points behind a camera that sees them", s.points_starting_behind);
  out << format(row, "start: points not triangulated (at infinity)", s.points_not_triangulated);
  out << format("  %-50s %.3f\n", "start: median reprojection error [px]", s.start_median_px);
  out << format("  %-50s %.2f + %.2f\n", "generated + written in [s]", seconds.first,
                seconds.second);
}

}  // namespace

std::optional<int> parse(const std::vector<std::string>& args, Options* options, std::ostream& out,
                         std::ostream& err) {
  CLI::App app(
      "Hard synthetic bundle-adjustment problems as BAL files: forward, sideways and backward "
      "cameras with wide and narrow baselines, points from 1 m to 10 km, at infinity and near "
      "a principal plane, pixel noise and outliers; the start is perturbed cameras and "
      "linearly triangulated points.",
      kName);
  addFlags(app, options);
  if (const std::optional<int> code = parseArguments(app, args, out, err)) return code;
  try {
    try {
      ba::validate(options->generator);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(withFlagNames(e.what()));
    }
  } catch (const std::exception& e) {
    return reportError(kName, e, err);
  }
  return std::nullopt;
}

int run(const Options& o, std::ostream& out, nlohmann::json* report, std::ostream& err) {
  try {
    const auto t0 = std::chrono::steady_clock::now();
    Progress progress("stress problem", static_cast<std::size_t>(o.generator.points), !o.quiet);
    const ba::StressProblem problem = ba::makeStressProblem(
        o.generator, [&progress](int n) { progress.advance(static_cast<std::size_t>(n)); });
    progress.finish();
    const auto t1 = std::chrono::steady_clock::now();
    ba::writeBalFile(problem.start, o.output);
    if (!o.truth.empty()) ba::writeBalFile(problem.truth, o.truth);
    const std::pair<double, double> seconds = {
        std::chrono::duration<double>(t1 - t0).count(),
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count()};
    const ba::StressSummary summary = ba::summarize(problem);
    const nlohmann::json j = summaryJson(o, problem, summary, seconds);
    if (report != nullptr) *report = j;
    if (!o.json.empty()) output::writeJson(j, o.json);
    printTable(out, o, problem, summary, seconds);
  } catch (const std::exception& e) {
    return reportError(kName, e, err);
  }
  return kExitSuccess;
}

}  // namespace quatfeat::apps::ba_generate
