// One table per enum of its values and their names, read by toString, by parsing and by
// the lists of allowed values the apps' flags check against, so that a name is written once.
#pragma once

#include <array>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

namespace quatfeat {

template <typename E>
struct EnumName {
  E value;
  const char* name;
};

/// The name of `value` in `table`; std::invalid_argument if the table does not list it (a
/// table that misses an enumerator is a bug the enum's tests catch).
template <typename E, std::size_t N>
const char* nameOf(const std::array<EnumName<E>, N>& table, E value) {
  for (const EnumName<E>& e : table) {
    if (e.value == value) return e.name;
  }
  throw std::invalid_argument("nameOf: a value the table does not list");
}

/// Every name in `table`, in table order.
template <typename E, std::size_t N>
std::vector<std::string> namesOf(const std::array<EnumName<E>, N>& table) {
  std::vector<std::string> names;
  names.reserve(N);
  for (const EnumName<E>& e : table) names.emplace_back(e.name);
  return names;
}

/// "a, b or c" from the names of `table`.
template <typename E, std::size_t N>
std::string allowedNames(const std::array<EnumName<E>, N>& table) {
  std::string list;
  for (std::size_t i = 0; i < N; ++i) {
    if (i > 0) list += i + 1 == N ? " or " : ", ";
    list += table[i].name;
  }
  return list;
}

/// The value named `name` in `table`; std::invalid_argument naming `what` and the allowed
/// names otherwise.
template <typename E, std::size_t N>
E valueNamed(const std::array<EnumName<E>, N>& table, const std::string& name, const char* what) {
  for (const EnumName<E>& e : table) {
    if (name == e.name) return e.value;
  }
  throw std::invalid_argument(std::string("unknown ") + what + " '" + name + "' (" +
                              allowedNames(table) + ")");
}

}  // namespace quatfeat
