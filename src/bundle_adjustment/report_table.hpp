// The one table of a SolveReport's quantities (bundle_adjuster.hpp): each with its JSON name
// (the member's own), its label and value in the text table and its JSON value, in the
// order the text table prints them. quatfeat-bundle-adjust's table and JSON and
// quatfeat-ba-benchmark's failed runs are written from it, so that each quantity is named,
// formatted and documented once.
#pragma once

#include <ostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "bundle_adjustment/bundle_adjuster.hpp"

namespace quatfeat::bundle_adjustment {

/// One quantity of a report.
struct ReportItem {
  const char* key;       // the JSON name, SolveReport's member of that name
  std::string label;     // the text table's label; empty: in the JSON only
  std::string text;      // the text table's value
  nlohmann::json value;  // the JSON value
};

/// Every quantity of `report` that applies to it (mean_point_iterations only for per-point
/// structure-only solves; the count of observations on a camera plane in the text table only
/// when there are some). The trace is not among them (--csv writes it).
std::vector<ReportItem> reportItems(const SolveReport& report);

/// reportItems() as one JSON object, {key: value}.
nlohmann::json reportJson(const SolveReport& report);

/// The stopping tolerances as `function_tolerance`, `gradient_tolerance` and
/// `parameter_tolerance` of *json (the options of quatfeat-bundle-adjust's and
/// quatfeat-ba-benchmark's JSON).
void writeTolerances(const StopTolerances& tolerances, nlohmann::json* json);

/// One row of a text report: the label left-aligned in 36 characters, then the value.
void printReportRow(std::ostream& out, const std::string& label, const std::string& value);

/// The labelled items of reportItems(), one row each (printReportRow), in order.
void printReport(std::ostream& out, const SolveReport& report);

}  // namespace quatfeat::bundle_adjustment
