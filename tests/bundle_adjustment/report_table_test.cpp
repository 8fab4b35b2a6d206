// The one table of a SolveReport's quantities (report_table.hpp): names, labels and values.
#include "bundle_adjustment/report_table.hpp"

#include <set>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

namespace quatfeat::bundle_adjustment {
namespace {

// A report whose quantities all differ from each other and from the defaults.
SolveReport distinctReport() {
  SolveReport r;
  r.structure_first = true;
  r.initial_cost = 12.5;
  r.final_cost = 3.25;
  r.initial_rms_reprojection_error = 2.5;
  r.rms_reprojection_error = 0.75;
  r.iterations = 7;
  r.solve_seconds = 1.5;
  r.seconds_per_iteration = 0.25;
  r.cpu_seconds_per_iteration = 0.125;
  r.termination = "CONVERGENCE";
  r.message = "Function tolerance reached.";
  r.behind_camera_initial = 11;
  r.behind_camera_final = 13;
  r.failed_projections_final = 0;
  r.points_at_infinity_final = 17;
  r.points_retriangulated = 19;
  r.repair_rounds = 41;
  r.points_repaired = 43;
  r.repair_seconds = 0.0625;
  r.points_changed_side = 2;
  r.final_cost_changed_side = 0.5;
  r.observations_turned_behind = 3;
  r.points_turned_behind = {4, 9};
  r.final_cost_turned_behind = 0.375;
  r.observations_kept_in_front = 23;
  r.num_cameras = 29;
  r.num_points = 31;
  r.num_observations = 37;
  return r;
}

TEST(BundleAdjustmentReportTable, EveryKeyOnceWithTheMembersValue) {
  const SolveReport r = distinctReport();
  const std::vector<ReportItem> items = reportItems(r);
  std::set<std::string> keys;
  for (const ReportItem& item : items) EXPECT_TRUE(keys.insert(item.key).second) << item.key;
  const nlohmann::json j = reportJson(r);
  EXPECT_EQ(j.size(), items.size());
  EXPECT_EQ(j.at("structure_first"), true);
  EXPECT_EQ(j.at("initial_cost"), 12.5);
  EXPECT_EQ(j.at("final_cost"), 3.25);
  EXPECT_EQ(j.at("initial_rms_reprojection_error"), 2.5);
  EXPECT_EQ(j.at("rms_reprojection_error"), 0.75);
  EXPECT_EQ(j.at("iterations"), 7);
  EXPECT_EQ(j.at("solve_seconds"), 1.5);
  EXPECT_EQ(j.at("seconds_per_iteration"), 0.25);
  EXPECT_EQ(j.at("cpu_seconds_per_iteration"), 0.125);
  EXPECT_EQ(j.at("termination"), "CONVERGENCE");
  EXPECT_EQ(j.at("message"), "Function tolerance reached.");
  EXPECT_EQ(j.at("behind_camera_initial"), 11);
  EXPECT_EQ(j.at("behind_camera_final"), 13);
  EXPECT_EQ(j.at("failed_projections_final"), 0);
  EXPECT_EQ(j.at("points_at_infinity_final"), 17);
  EXPECT_EQ(j.at("points_retriangulated"), 19);
  EXPECT_EQ(j.at("repair_rounds"), 41);
  EXPECT_EQ(j.at("points_repaired"), 43);
  EXPECT_EQ(j.at("repair_seconds"), 0.0625);
  EXPECT_EQ(j.at("points_changed_side"), 2);
  EXPECT_EQ(j.at("final_cost_changed_side"), 0.5);
  EXPECT_EQ(j.at("observations_turned_behind"), 3);
  EXPECT_EQ(j.at("points_turned_behind"), nlohmann::json({4, 9}));
  EXPECT_EQ(j.at("final_cost_turned_behind"), 0.375);
  EXPECT_EQ(j.at("observations_kept_in_front"), 23);
  EXPECT_EQ(j.at("num_cameras"), 29);
  EXPECT_EQ(j.at("num_points"), 31);
  EXPECT_EQ(j.at("num_observations"), 37);
  EXPECT_FALSE(j.contains("mean_point_iterations"));  // joint solve
  EXPECT_FALSE(j.contains("trace"));
}

// Whether `text` holds the row "  <label padded to 36> <value>".
bool hasRow(const std::string& text, const std::string& label, const std::string& value) {
  return text.find("  " + label + std::string(36 - label.size(), ' ') + " " + value + "\n") !=
         std::string::npos;
}

TEST(BundleAdjustmentReportTable, TextRowsFollowTheReport) {
  SolveReport r = distinctReport();
  std::ostringstream joint;
  printReport(joint, r);
  const std::string text = joint.str();
  EXPECT_TRUE(hasRow(text, "initial cost (after structure-first)", "1.250000e+01")) << text;
  EXPECT_TRUE(hasRow(text, "final RMS reprojection error [px]", "0.750000"));
  EXPECT_TRUE(hasRow(text, "iterations", "7"));
  EXPECT_TRUE(hasRow(text, "points turned behind a camera", "2"));
  EXPECT_EQ(text.find("mean per point"), std::string::npos);
  EXPECT_EQ(text.find("camera plane"), std::string::npos);        // none on a camera plane
  EXPECT_EQ(text.find("Function tolerance"), std::string::npos);  // JSON only
  EXPECT_LT(text.find("final cost"), text.find("termination"));

  r.structure_first = false;
  r.mean_point_iterations = 2.5;
  r.failed_projections_final = 5;
  std::ostringstream per_point;
  printReport(per_point, r);
  const std::string text2 = per_point.str();
  EXPECT_TRUE(hasRow(text2, "initial cost", "1.250000e+01")) << text2;
  EXPECT_TRUE(hasRow(text2, "iterations (most of any point)", "7"));
  EXPECT_TRUE(hasRow(text2, "iterations (mean per point)", "2.50"));
  EXPECT_TRUE(hasRow(text2, "observations on a camera plane", "5"));
  EXPECT_EQ(reportJson(r).at("mean_point_iterations"), 2.5);
}

}  // namespace
}  // namespace quatfeat::bundle_adjustment
