#pragma once
// Typed access to JSON fields that turns a missing or mistyped field into an Error naming the
// file and the field path, instead of an exception from deep inside nlohmann::json.
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "common/atomic_file.h"
#include "common/result.h"

namespace dfgap::json {

using nlohmann::json;

inline Result<json> read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{path.string() + ": cannot open"};
  std::stringstream ss;
  ss << in.rdbuf();
  json j = json::parse(ss.str(), nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return Error{path.string() + ": not valid JSON"};
  return j;
}

inline Status write_file(const std::filesystem::path& path, const json& j, int indent = -1) {
  return write_file_atomically(path, j.dump(indent) + '\n');
}

class Reader {
 public:
  Reader(const json& j, std::string where) : j_(j), where_(std::move(where)) {}

  Result<const json*> field(const std::string& key) const {
    if (!j_.is_object()) return Error{where_ + ": expected an object"};
    auto it = j_.find(key);
    if (it == j_.end()) return Error{where_ + ": missing field '" + key + "'"};
    return &*it;
  }
  Result<double> number(const std::string& key) const {
    auto f = field(key);
    if (!f) return f.error();
    if (!(*f)->is_number()) return Error{where_ + ": field '" + key + "' must be a number"};
    return (*f)->get<double>();
  }
  Result<int> integer(const std::string& key) const {
    auto f = field(key);
    if (!f) return f.error();
    if (!(*f)->is_number_integer()) return Error{where_ + ": field '" + key + "' must be an integer"};
    return (*f)->get<int>();
  }
  Result<std::string> string(const std::string& key) const {
    auto f = field(key);
    if (!f) return f.error();
    if (!(*f)->is_string()) return Error{where_ + ": field '" + key + "' must be a string"};
    return (*f)->get<std::string>();
  }
  // A flat list of n numbers, or an r x c nested list when rows > 0 (n = rows * cols).
  Result<Eigen::VectorXd> numbers(const std::string& key, int n, int rows = 0) const {
    auto f = field(key);
    if (!f) return f.error();
    return numbers_of(**f, where_ + "." + key, n, rows);
  }
  static Result<Eigen::VectorXd> numbers_of(const json& v, const std::string& what, int n, int rows) {
    json flat = json::array();
    if (rows > 0) {
      if (!v.is_array() || static_cast<int>(v.size()) != rows)
        return Error{what + ": expected " + std::to_string(rows) + " rows"};
      for (const auto& r : v) {
        if (!r.is_array()) return Error{what + ": expected nested lists"};
        for (const auto& x : r) flat.push_back(x);
      }
    } else {
      flat = v;
    }
    if (!flat.is_array() || static_cast<int>(flat.size()) != n)
      return Error{what + ": expected " + std::to_string(n) + " numbers"};
    Eigen::VectorXd out(n);
    for (int i = 0; i < n; ++i) {
      if (!flat[i].is_number()) return Error{what + ": element " + std::to_string(i) + " is not a number"};
      out[i] = flat[i].get<double>();
    }
    return out;
  }
  const std::string& where() const { return where_; }

 private:
  const json& j_;
  std::string where_;
};

inline json matrix(const Eigen::Matrix3d& m) {
  json j = json::array();
  for (int r = 0; r < 3; ++r) j.push_back({m(r, 0), m(r, 1), m(r, 2)});
  return j;
}
inline json vector(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
inline Eigen::Matrix3d to_matrix(const Eigen::VectorXd& v) {
  Eigen::Matrix3d m;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m(r, c) = v[r * 3 + c];
  return m;
}

}  // namespace dfgap::json
