#include "bundle_adjustment/report_table.hpp"

#include "common/output.hpp"

namespace quatfeat::bundle_adjustment {

namespace {

using output::format;

std::string scientific(double v) { return format("%.6e", v); }

}  // namespace

std::vector<ReportItem> reportItems(const SolveReport& r) {
  const bool per_point = r.mean_point_iterations > 0.0;
  std::vector<ReportItem> items = {
      {"num_cameras", "", std::to_string(r.num_cameras), r.num_cameras},
      {"num_points", "", std::to_string(r.num_points), r.num_points},
      {"num_observations", "", std::to_string(r.num_observations), r.num_observations},
      {"structure_first", "", r.structure_first ? "yes" : "no", r.structure_first},
      {"initial_cost", r.structure_first ? "initial cost (after structure-first)" : "initial cost",
       scientific(r.initial_cost), r.initial_cost},
      {"final_cost", "final cost", scientific(r.final_cost), r.final_cost},
      {"initial_rms_reprojection_error",
       r.structure_first ? "input RMS reprojection error [px]"
                         : "initial RMS reprojection error [px]",
       format("%.6f", r.initial_rms_reprojection_error), r.initial_rms_reprojection_error},
      {"rms_reprojection_error", "final RMS reprojection error [px]",
       format("%.6f", r.rms_reprojection_error), r.rms_reprojection_error},
      {"iterations", per_point ? "iterations (most of any point)" : "iterations",
       std::to_string(r.iterations), r.iterations}};
  if (per_point) {
    items.push_back({"mean_point_iterations", "iterations (mean per point)",
                     format("%.2f", r.mean_point_iterations), r.mean_point_iterations});
  }
  const std::vector<ReportItem> rest = {
      {"structure_first_seconds", "structure-first time [s]",
       format("%.4f", r.structure_first_seconds), r.structure_first_seconds},
      {"repair_seconds", "repair time [s]", format("%.4f", r.repair_seconds), r.repair_seconds},
      {"solve_seconds", "solve time [s]", format("%.4f", r.solve_seconds), r.solve_seconds},
      {"seconds_per_iteration", "time per iteration [s]", format("%.5f", r.seconds_per_iteration),
       r.seconds_per_iteration},
      {"cpu_seconds_per_iteration", "CPU time per iteration [s]",
       format("%.5f", r.cpu_seconds_per_iteration), r.cpu_seconds_per_iteration},
      {"jacobian_evaluations", "Jacobian evaluations", std::to_string(r.jacobian_evaluations),
       r.jacobian_evaluations},
      {"seconds_per_jacobian_evaluation", "time per Jacobian evaluation [s]",
       format("%.4e", r.secondsPerJacobianEvaluation()), r.secondsPerJacobianEvaluation()},
      {"linear_solves", "linear solves", std::to_string(r.linear_solves), r.linear_solves},
      {"seconds_per_linear_solve", "time per linear solve [s]",
       format("%.4e", r.secondsPerLinearSolve()), r.secondsPerLinearSolve()},
      {"termination", "termination", r.termination, r.termination},
      {"message", "", r.message, r.message},
      {"behind_camera_initial", "observations behind camera initial",
       std::to_string(r.behind_camera_initial), r.behind_camera_initial},
      {"behind_camera_final", "observations behind camera final",
       std::to_string(r.behind_camera_final), r.behind_camera_final},
      {"points_retriangulated", "points re-triangulated first",
       std::to_string(r.points_retriangulated), r.points_retriangulated},
      {"repair_rounds", "solves resumed by the repair round", std::to_string(r.repair_rounds),
       r.repair_rounds},
      {"points_repaired", "points the repair round moved", std::to_string(r.points_repaired),
       r.points_repaired},
      {"points_at_infinity_final", "points at infinity final",
       std::to_string(r.points_at_infinity_final), r.points_at_infinity_final},
      {"observations_kept_in_front", "observations kept in front",
       std::to_string(r.observations_kept_in_front), r.observations_kept_in_front},
      {"observations_turned_behind", "observations turned behind",
       std::to_string(r.observations_turned_behind), r.observations_turned_behind},
      // The text table counts the points; the JSON lists them.
      {"points_turned_behind", "points turned behind a camera",
       std::to_string(r.points_turned_behind.size()), r.points_turned_behind},
      {"final_cost_turned_behind", "  their share of the final cost",
       scientific(r.final_cost_turned_behind), r.final_cost_turned_behind},
      {"points_changed_side", "points that changed side of a camera",
       std::to_string(r.points_changed_side), r.points_changed_side},
      {"final_cost_changed_side", "  their share of the final cost",
       scientific(r.final_cost_changed_side), r.final_cost_changed_side},
      {"failed_projections_final",
       r.failed_projections_final > 0 ? "observations on a camera plane" : "",
       std::to_string(r.failed_projections_final), r.failed_projections_final}};
  items.insert(items.end(), rest.begin(), rest.end());
  return items;
}

nlohmann::json reportJson(const SolveReport& report) {
  nlohmann::json j = nlohmann::json::object();
  for (const ReportItem& item : reportItems(report)) j[item.key] = item.value;
  return j;
}

void writeTolerances(const StopTolerances& tolerances, nlohmann::json* json) {
  (*json)["function_tolerance"] = tolerances.function;
  (*json)["gradient_tolerance"] = tolerances.gradient;
  (*json)["parameter_tolerance"] = tolerances.parameter;
}

void printReportRow(std::ostream& out, const std::string& label, const std::string& value) {
  out << format("  %-36s %s\n", label.c_str(), value.c_str());
}

void printReport(std::ostream& out, const SolveReport& report) {
  for (const ReportItem& item : reportItems(report)) {
    if (!item.label.empty()) printReportRow(out, item.label, item.text);
  }
}

}  // namespace quatfeat::bundle_adjustment
