#pragma once
// For tests and tools that build /bin/sh command lines from paths: a checkout's path may hold
// spaces or quotes.
#include <string>

namespace dfgap {

// One word for /bin/sh whatever s holds (single quotes, each ' written as '\'').
inline std::string shell_quoted(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

}  // namespace dfgap
