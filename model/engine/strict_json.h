#pragma once
// JSON as the model file's JSON section must be: any well-formed document, but no key twice in
// one object and no NaN / Infinity, and no deeper than the loader can print or free without
// recursing off the stack. Errors read as the Python reader's (json.loads with its hooks) where
// that reader has its own words (a repeated key, a NaN, a byte-order mark); otherwise they are
// nlohmann's. Keys keep their order in the document (the messages print values as written).
#include <string_view>

#include <nlohmann/json.hpp>

#include "common/result.h"

namespace dfgap::engine {

inline constexpr int kMaxJsonDepth = 512;

Result<nlohmann::ordered_json> parse_strict_json(std::string_view text);

}  // namespace dfgap::engine
