#pragma once
// Values in the model loader's messages, printed as the Python reader (model_file.py) prints
// them, so that a damaged file is described in the same words on the desk and on the board:
// floats as Python's repr, JSON values as json.dumps with its default separators and
// ensure_ascii, integers of any size in decimal.
#include <cstdint>
#include <span>
#include <string>

#include <nlohmann/json.hpp>

namespace dfgap::engine::python {

__extension__ typedef unsigned __int128 u128;

std::string repr(double v);  // repr(float): 0.5, 1.0, 1e-05, 1e+16, -0.0, inf
std::string dumps(const nlohmann::ordered_json& v);  // json.dumps(v)
std::string str(const nlohmann::ordered_json& v);    // str(v) of a number, else json.dumps(v)
std::string decimal(u128 v);
// The exact decimal product of factor and every value in dims (Python's int arithmetic).
std::string product(uint64_t factor, std::span<const uint64_t> dims);

}  // namespace dfgap::engine::python
