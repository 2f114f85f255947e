#include "app/edge/toml_reader.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <toml++/toml.h>

namespace dfgap::edge {
namespace {

std::string type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::table: return "a table";
    case toml::node_type::array: return "an array";
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a number";
    case toml::node_type::boolean: return "a boolean";
    default: return "a date or time";
  }
}

std::string line_of(const toml::node& n, const std::string& file) {
  const auto& s = n.source().begin;
  return file + ":" + std::to_string(s.line) + ":" + std::to_string(s.column);
}

std::string format_number(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}

}  // namespace

Error TomlErrors::error() const {
  std::string m;
  for (const auto& l : lines_) m += (m.empty() ? "" : "\n") + l;
  return Error{m};
}

TomlSection::TomlSection(const toml::table* table, std::string path, std::string file, TomlErrors& errors)
    : table_(table), path_(std::move(path)), file_(std::move(file)), errors_(&errors) {}

std::string TomlSection::dotted(std::string_view key) const {
  return path_.empty() ? std::string(key) : path_ + "." + std::string(key);
}

std::string TomlSection::where(std::string_view key) const {
  const toml::node* n = table_ ? table_->get(key) : nullptr;
  return (n ? line_of(*n, file_) : file_) + ": " + dotted(key);
}

void TomlSection::fail(std::string_view key, const std::string& message) {
  errors_->add(where(key) + ": " + message);
}

void TomlSection::integer(std::string_view key, int64_t min, int64_t max, int64_t& out) {
  asked_.emplace_back(key);
  const toml::node* n = table_ ? table_->get(key) : nullptr;
  if (!n) return;
  const auto* v = n->as_integer();
  if (!v) return fail(key, "must be an integer, not " + type_name(*n));
  const int64_t x = v->get();
  if (x < min || x > max)
    return fail(key, "must be " + std::to_string(min) + ".." + std::to_string(max) + " (is " + std::to_string(x) + ")");
  out = x;
}

void TomlSection::integer(std::string_view key, int min, int max, int& out) {
  int64_t x = out;
  integer(key, int64_t{min}, int64_t{max}, x);
  out = static_cast<int>(x);
}

void TomlSection::number(std::string_view key, double min, double max, double& out) {
  asked_.emplace_back(key);
  const toml::node* n = table_ ? table_->get(key) : nullptr;
  if (!n) return;
  double x;
  if (const auto* f = n->as_floating_point()) x = f->get();
  else if (const auto* i = n->as_integer()) x = static_cast<double>(i->get());
  else return fail(key, "must be a number, not " + type_name(*n));
  if (!std::isfinite(x) || x < min || x > max)
    return fail(key, "must be " + format_number(min) + ".." + format_number(max) + " (is " + format_number(x) + ")");
  out = x;
}

void TomlSection::boolean(std::string_view key, bool& out) {
  asked_.emplace_back(key);
  const toml::node* n = table_ ? table_->get(key) : nullptr;
  if (!n) return;
  const auto* v = n->as_boolean();
  if (!v) return fail(key, "must be true or false, not " + type_name(*n));
  out = v->get();
}

void TomlSection::string(std::string_view key, std::string& out) {
  asked_.emplace_back(key);
  const toml::node* n = table_ ? table_->get(key) : nullptr;
  if (!n) return;
  const auto* v = n->as_string();
  if (!v) return fail(key, "must be a string, not " + type_name(*n));
  out = v->get();
}

void TomlSection::choice(std::string_view key, std::initializer_list<std::string_view> choices, std::string& out) {
  std::string v = out;  // a value of the wrong type is reported by string() and leaves the default
  string(key, v);
  if (std::find(choices.begin(), choices.end(), v) == choices.end()) {
    std::string list;
    for (auto c : choices) list += (list.empty() ? "\"" : ", \"") + std::string(c) + "\"";
    return fail(key, "must be one of " + list + " (is \"" + v + "\")");
  }
  out = v;
}

void TomlSection::strings(std::string_view key, std::vector<std::string>& out) {
  asked_.emplace_back(key);
  const toml::node* n = table_ ? table_->get(key) : nullptr;
  if (!n) return;
  const auto* a = n->as_array();
  if (!a) return fail(key, "must be an array of strings, not " + type_name(*n));
  std::vector<std::string> v;
  for (size_t i = 0; i < a->size(); ++i) {
    const auto* s = (*a)[i].as_string();
    if (!s) return fail(key, "element " + std::to_string(i) + " must be a string, not " + type_name((*a)[i]));
    v.push_back(s->get());
  }
  out = std::move(v);
}

void TomlSection::numbers(std::string_view key, std::initializer_list<size_t> sizes, std::vector<double>& out) {
  asked_.emplace_back(key);
  const toml::node* n = table_ ? table_->get(key) : nullptr;
  if (!n) return;
  const auto* a = n->as_array();
  if (!a) return fail(key, "must be an array of numbers, not " + type_name(*n));
  if (std::find(sizes.begin(), sizes.end(), a->size()) == sizes.end()) {
    std::string list;
    for (size_t s : sizes) list += (list.empty() ? "" : " or ") + std::to_string(s);
    return fail(key, "must hold " + list + " numbers (holds " + std::to_string(a->size()) + ")");
  }
  std::vector<double> v;
  for (size_t i = 0; i < a->size(); ++i) {
    const toml::node& e = (*a)[i];
    if (const auto* f = e.as_floating_point()) v.push_back(f->get());
    else if (const auto* k = e.as_integer()) v.push_back(static_cast<double>(k->get()));
    else return fail(key, "element " + std::to_string(i) + " must be a number, not " + type_name(e));
    if (!std::isfinite(v.back())) return fail(key, "element " + std::to_string(i) + " must be finite");
  }
  out = std::move(v);
}

TomlSection TomlSection::section(std::string_view key) {
  asked_.emplace_back(key);
  const toml::node* n = table_ ? table_->get(key) : nullptr;
  if (n && !n->is_table()) {
    fail(key, "must be a table, not " + type_name(*n));
    n = nullptr;
  }
  return TomlSection(n ? n->as_table() : nullptr, dotted(key), file_, *errors_);
}

void TomlSection::finish() {
  if (!table_) return;
  for (const auto& [k, v] : *table_) {
    const std::string_view key = k.str();
    if (std::find(asked_.begin(), asked_.end(), key) == asked_.end())
      errors_->add(line_of(v, file_) + ": " + dotted(key) + ": unknown key");
  }
}

}  // namespace dfgap::edge
