#pragma once
// A component checks its configuration in one function that both its start() and the
// configuration loader call, so that the loader refuses exactly what start() would: each problem
// goes to a ConfigProblems callback with the key as the configuration file names it. The loader
// turns them into file:line errors; start() refuses with the first.
#include <functional>
#include <optional>
#include <string>
#include <string_view>

#include "common/result.h"

namespace dfgap {

using ConfigProblems = std::function<void(std::string_view key, const std::string& message)>;

// The first problem `check` reports, as "prefix key: message"; Ok when there is none.
inline Status first_config_problem(const std::string& prefix,
                                   const std::function<void(const ConfigProblems&)>& check) {
  std::optional<Error> first;
  check([&](std::string_view key, const std::string& message) {
    if (!first) first = Error{prefix + std::string(key) + ": " + message};
  });
  if (first) return *first;
  return Status::Ok();
}

}  // namespace dfgap
