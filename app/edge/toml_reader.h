#pragma once
// Typed, checked access to one table of a parsed TOML document, for configuration files whose
// every key is known: a value of the wrong type, outside its range or not among its choices, and
// any key nobody asked for, is an error naming the file, the line and the dotted key. Values that
// are absent keep the caller's default. Errors are collected, so one run reports all of them.
#include <cstdint>
#include <initializer_list>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "common/result.h"

namespace toml {
inline namespace v3 {
class table;
}
}  // namespace toml

namespace dfgap::edge {

class TomlErrors {
 public:
  void add(std::string message) { lines_.push_back(std::move(message)); }
  bool empty() const { return lines_.empty(); }
  // Every error, one per line, in the order found.
  Error error() const;

 private:
  std::vector<std::string> lines_;
};

class TomlSection {
 public:
  // path: the section's dotted name ("" for the root); file: for messages.
  TomlSection(const toml::table* table, std::string path, std::string file, TomlErrors& errors);

  void integer(std::string_view key, int64_t min, int64_t max, int64_t& out);
  void integer(std::string_view key, int min, int max, int& out);
  void number(std::string_view key, double min, double max, double& out);  // integers accepted
  void boolean(std::string_view key, bool& out);
  void string(std::string_view key, std::string& out);
  void choice(std::string_view key, std::initializer_list<std::string_view> choices, std::string& out);
  void strings(std::string_view key, std::vector<std::string>& out);
  // An array of numbers whose length is one of `sizes`.
  void numbers(std::string_view key, std::initializer_list<size_t> sizes, std::vector<double>& out);
  // A sub-table; absent: an empty one (every value keeps its default).
  TomlSection section(std::string_view key);
  // Errors for every key of this table that no call above asked for. Call once, last.
  void finish();

  // For checks across several values: an error at key's line ("file:line: path.key: message").
  void fail(std::string_view key, const std::string& message);

 private:
  std::string where(std::string_view key) const;  // "file:line:col: path.key"
  std::string dotted(std::string_view key) const;

  const toml::table* table_;
  std::string path_, file_;
  TomlErrors* errors_;
  std::vector<std::string> asked_;
};

}  // namespace dfgap::edge
