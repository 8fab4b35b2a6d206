// The reports of quatfeat-numeric-edges (docs/numeric_edges.md): the text table, the
// Markdown tables of docs/numeric_edges.md and the JSON, from what edges.hpp measured.
#pragma once

#include <ostream>
#include <string>

#include <nlohmann/json.hpp>

#include "numeric_edges/edges.hpp"

namespace quatfeat::numeric_edges {

/// Per operation: the first edge of each family where float is not usable, or "usable on
/// every edge measured".
std::string floatSummary(const EdgesReport& report, Operation op);

void printTable(std::ostream& os, const EdgesReport& report);
/// The Markdown tables (summary and per-cell), with the command that made them.
std::string markdownBody(const EdgesReport& report);
nlohmann::json toJson(const EdgesReport& report);

/// Writes markdownBody() into the file at path between the lines kMarkdownBegin and
/// kMarkdownEnd when the file has both (the text around them is kept), else writes the
/// body between the markers as the whole file. Throws std::runtime_error naming the path.
void writeMarkdown(const EdgesReport& report, const std::string& path);
inline constexpr const char* kMarkdownBegin = "<!-- numeric-edges:begin (generated) -->";
inline constexpr const char* kMarkdownEnd = "<!-- numeric-edges:end -->";

}  // namespace quatfeat::numeric_edges
