// Argument checks shared by the simulator's config structs: each throws
// std::invalid_argument naming the parameter, the rule and the value it got.
#pragma once

#include <string>

namespace quatfeat::vio {

/// finite and > 0
void requirePositive(const std::string& name, double value);
/// finite and >= 0
void requireNonNegative(const std::string& name, double value);
/// finite and lo < value < hi (open interval)
void requireOpenRange(const std::string& name, double value, double lo, double hi);
/// finite and lo <= value <= hi (closed interval)
void requireClosedRange(const std::string& name, double value, double lo, double hi);
/// Throws with "name: message".
[[noreturn]] void failConfig(const std::string& name, const std::string& message);

}  // namespace quatfeat::vio
