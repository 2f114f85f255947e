#pragma once
// For the engine's tests: the source tree (DFGAP_SOURCE_DIR, which ctest sets), temporary paths
// per test process, and the Python scripts that write fixtures with the real Python writer and
// print what the real Python reader sees (Debian's /usr/bin/python3).
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "common/shell_quote.h"

namespace dfgap::engine::test_scripts {

inline std::string source_dir() {
  const char* s = std::getenv("DFGAP_SOURCE_DIR");
  return s != nullptr ? s : ".";
}

// The shipped float model, which the quantizer's tests calibrate and compare against.
inline std::string shipped_model() { return source_dir() + "/model/weights/dfgap-edge.dfgap"; }

inline std::filesystem::path temp_path(const std::string& what) {
  return std::filesystem::temp_directory_path() / ("dfgap_" + what + "_" + std::to_string(::getpid()));
}

// script: relative to the source tree; each argument one word; stdout to a file if one is named.
// Returns the exit status.
inline int run_python(const std::string& script, const std::vector<std::string>& args,
                      const std::string& stdout_path = "") {
  std::string cmd = "/usr/bin/python3";
  cmd.append(" ").append(shell_quoted(source_dir() + "/" + script));
  for (const std::string& a : args) cmd.append(" ").append(shell_quoted(a));
  if (!stdout_path.empty()) cmd.append(" > ").append(shell_quoted(stdout_path));
  return std::system(cmd.c_str());
}

inline std::vector<std::string> split_tabs(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  for (std::string f; std::getline(ss, f, '\t');) out.push_back(f);
  return out;
}

// The Python reader's table of a model file (model_file_cases.py --table): per tensor name,
// dtype, shape (AxB), offset, size, sum of values. Empty when the script fails.
inline std::vector<std::vector<std::string>> python_table(const std::string& model) {
  const std::filesystem::path out = temp_path("table");
  std::vector<std::vector<std::string>> rows;
  if (run_python("model/engine/model_file_cases.py", {"--table", model}, out.string()) == 0) {
    std::ifstream in(out);
    for (std::string line; std::getline(in, line);) rows.push_back(split_tabs(line));
  }
  std::filesystem::remove(out);
  return rows;
}

}  // namespace dfgap::engine::test_scripts
