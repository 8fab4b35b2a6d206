#include "numeric_edges/edges_report.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "common/names.hpp"
#include "common/output.hpp"

namespace quatfeat::numeric_edges {

namespace {

using output::format;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The edge families' names in the JSON.
constexpr std::array<EnumName<EdgeFamily>, 5> kFamilyNames{
    {{EdgeFamily::kDepth, "depth"},
     {EdgeFamily::kInfinity, "infinity"},
     {EdgeFamily::kPrincipalPlane, "principal_plane"},
     {EdgeFamily::kNearPi, "near_pi"},
     {EdgeFamily::kSmallStep, "small_step"}}};

const char* familyName(EdgeFamily f) { return nameOf(kFamilyNames, f); }

/// The short column header of an edge.
std::string shortLabel(const Edge& e) {
  switch (e.family) {
    case EdgeFamily::kInfinity:
      return "inf";
    case EdgeFamily::kNearPi:
      return format("pi-%.0e", e.value);
    default:
      return e.value == 1.0 ? std::string("1") : format("%.0e", e.value);
  }
}

/// The tables group the edges: depths with infinity, then one table per other family.
struct Group {
  const char* title;
  std::vector<EdgeFamily> families;
};
std::vector<Group> groups() {
  return {{"Depth (the feature at depth D along a random direction; inf: b = 0)",
           {EdgeFamily::kDepth, EdgeFamily::kInfinity}},
          {"Principal plane (a point at depth 1, angle a rad from the camera's image plane, "
           "moved into the camera by transform())",
           {EdgeFamily::kPrincipalPlane}},
          {"Steps near pi (|d| = pi - e, random feature)", {EdgeFamily::kNearPi}},
          {"Small steps (|d| = s, random feature)", {EdgeFamily::kSmallStep}}};
}

bool inGroup(const Group& g, EdgeFamily f) {
  return std::find(g.families.begin(), g.families.end(), f) != g.families.end();
}

std::string errorText(const ScalarResult& r) {
  if (!r.measured) return "n/a";
  if (r.flagged == r.samples) return "flag";
  return format("%.1e", r.worst);
}

/// Text for a Markdown table cell: '|' escaped.
std::string markdownCell(const std::string& text) {
  std::string out;
  for (char ch : text) {
    if (ch == '|') out += '\\';
    out += ch;
  }
  return out;
}

const CellResult* findCell(const EdgesReport& r, Operation op, const Edge& e) {
  for (const CellResult& c : r.cells) {
    if (c.op == op && c.edge.label == e.label) return &c;
  }
  return nullptr;
}

/// The worst double error of op over the edges where it answered; NaN where it was never
/// measured (the manifold without Ceres).
double worstDouble(const EdgesReport& r, Operation op) {
  double worst = kNaN;
  for (const CellResult& c : r.cells) {
    if (c.op != op || !c.double_result.measured || c.double_result.flagged > 0) continue;
    if (std::isnan(worst) || !(c.double_result.worst <= worst)) worst = c.double_result.worst;
  }
  return worst;
}

std::string worstDoubleText(const EdgesReport& r, Operation op) {
  const double w = worstDouble(r, op);
  return std::isnan(w) ? std::string("n/a") : format("%.1e", w);
}

/// One group as a grid: rows are (operation, scalar), columns the group's edges.
/// markdown: pipes and a header rule; else fixed-width columns.
std::string grid(const EdgesReport& r, const Group& g, bool markdown) {
  std::vector<Edge> edges;
  for (const Edge& e : defaultEdges()) {
    if (inGroup(g, e.family)) edges.push_back(e);
  }
  std::ostringstream os;
  const double thr = r.config.threshold;
  if (markdown) {
    os << "**" << g.title << "**\n\n| operation | type |";
    for (const Edge& e : edges) os << " " << shortLabel(e) << " |";
    os << "\n|---|---|";
    for (std::size_t i = 0; i < edges.size(); ++i) os << "---:|";
    os << "\n";
  } else {
    os << g.title << "\n" << format("  %-22s %-6s", "operation", "type");
    for (const Edge& e : edges) os << format(" %9s", shortLabel(e).c_str());
    os << "\n";
  }
  for (Operation op : allOperations()) {
    bool any = false;
    for (const Edge& e : edges) any = any || appliesTo(op, e.family);
    if (!any) continue;
    for (int type = 0; type < 2; ++type) {
      const bool is_float = type == 0;
      if (is_float && isDoubleOnly(op)) continue;
      if (markdown) {
        os << "| " << operationShortName(op) << " | " << (is_float ? "float" : "double") << " |";
      } else {
        os << format("  %-22s %-6s", operationShortName(op), is_float ? "float" : "double");
      }
      for (const Edge& e : edges) {
        const CellResult* c = findCell(r, op, e);
        std::string text = "-";
        if (c != nullptr) {
          const ScalarResult& s = is_float ? c->float_result : c->double_result;
          text = errorText(s);
          if (verdict(s, thr) == Verdict::kNotUsable) text += markdown ? " ✗" : "!";
          if (markdown && s.flagged > 0 && s.flagged < s.samples) {
            text += format(" (%ld flagged)", s.flagged);
          }
        }
        if (markdown) {
          os << " " << text << " |";
        } else {
          os << format(" %9s", text.c_str());
        }
      }
      os << "\n";
    }
  }
  return os.str();
}

}  // namespace

std::string floatSummary(const EdgesReport& report, Operation op) {
  if (isDoubleOnly(op)) return "n/a (the Ceres manifold is double only)";
  std::vector<std::string> failures;
  std::vector<std::string> flags;
  const double thr = report.config.threshold;
  std::vector<EdgeFamily> done;
  for (const Edge& e : defaultEdges()) {
    const CellResult* c = findCell(report, op, e);
    if (c == nullptr) continue;
    const Verdict v = verdict(c->float_result, thr);
    if (v == Verdict::kFlagged) flags.push_back(e.label);
    if (v != Verdict::kNotUsable) continue;
    if (std::find(done.begin(), done.end(), e.family) != done.end()) continue;
    done.push_back(e.family);
    failures.push_back(e.label);
  }
  std::string out;
  if (failures.empty()) {
    out = "usable on every edge measured";
  } else {
    out = "not usable from ";
    for (std::size_t i = 0; i < failures.size(); ++i) out += (i ? "; from " : "") + failures[i];
  }
  for (const std::string& f : flags) out += " (" + f + ": flagged invalid)";
  return out;
}

void printTable(std::ostream& os, const EdgesReport& r) {
  os << format(
      "quatfeat numeric edges: worst error over %ld samples per cell, seed %llu; float is "
      "usable where the worst error < %.0e\n('!' float not usable, 'flag' the library refuses "
      "by a validity flag, 'n/a' not measured, '-' not applicable)\n\n",
      r.config.samples, static_cast<unsigned long long>(r.config.seed), r.config.threshold);
  for (const Group& g : groups()) os << grid(r, g, false) << "\n";
  os << "Float verdict per operation (double: worst over all edges)\n";
  for (Operation op : allOperations()) {
    os << format("  %-22s double %s; float %s\n", operationShortName(op),
                 worstDoubleText(r, op).c_str(), floatSummary(r, op).c_str());
  }
  os << format("\n%zu cells in %.1f s\n", r.cells.size(), r.seconds);
}

std::string markdownBody(const EdgesReport& r) {
  std::ostringstream os;
  os << format(
      "Generated by `quatfeat-numeric-edges --samples %ld --seed %llu` (worst error over %ld "
      "random samples per cell; float is *usable* where the worst error is below %.0e; ✗ "
      "float not usable, *flag* the library refuses by a validity flag, n/a not measured, - not "
      "applicable).\n\n",
      r.config.samples, static_cast<unsigned long long>(r.config.seed), r.config.samples,
      r.config.threshold);
  os << "| operation | measure | double, worst | float verdict |\n|---|---|---:|---|\n";
  for (Operation op : allOperations()) {
    os << "| " << operationShortName(op) << " | " << markdownCell(operationName(op)) << " | "
       << worstDoubleText(r, op) << " | " << markdownCell(floatSummary(r, op)) << " |\n";
  }
  for (const Group& g : groups()) os << "\n" << grid(r, g, true);
  return os.str();
}

nlohmann::json toJson(const EdgesReport& r) {
  using output::number;
  nlohmann::json cells = nlohmann::json::array();
  const auto scalar = [&](const ScalarResult& s) -> nlohmann::json {
    if (!s.measured) return nullptr;
    return {{"worst", number(s.worst)},
            {"samples", s.samples},
            {"flagged", s.flagged},
            {"verdict", toString(verdict(s, r.config.threshold))}};
  };
  for (const CellResult& c : r.cells) {
    cells.push_back({{"operation", operationKey(c.op)},
                     {"edge", c.edge.label},
                     {"family", familyName(c.edge.family)},
                     {"value", number(c.edge.value)},
                     {"float", scalar(c.float_result)},
                     {"double", scalar(c.double_result)}});
  }
  nlohmann::json summary = nlohmann::json::array();
  for (Operation op : allOperations()) {
    summary.push_back({{"operation", operationKey(op)},
                       {"measure", operationName(op)},
                       {"double_worst", number(worstDouble(r, op))},
                       {"float", floatSummary(r, op)}});
  }
  return {{"samples", r.config.samples}, {"seed", r.config.seed}, {"threshold", r.config.threshold},
          {"seconds", r.seconds},        {"summary", summary},    {"cells", cells}};
}

void writeMarkdown(const EdgesReport& report, const std::string& path) {
  std::string before;
  std::string after;
  {
    std::ifstream in(path);
    if (in) {
      std::ostringstream ss;
      ss << in.rdbuf();
      const std::string text = ss.str();
      const std::size_t b = text.find(kMarkdownBegin);
      const std::size_t e = text.find(kMarkdownEnd);
      if (b != std::string::npos && e != std::string::npos && b < e) {
        before = text.substr(0, b);
        after = text.substr(e + std::string(kMarkdownEnd).size());
      }
    }
  }
  std::ofstream out = output::openForWriting(path);
  out << before << kMarkdownBegin << "\n" << markdownBody(report) << kMarkdownEnd;
  out << (after.empty() ? std::string("\n") : after);
  output::finishWriting(out, path);
}

}  // namespace quatfeat::numeric_edges
