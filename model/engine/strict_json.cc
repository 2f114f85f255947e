#include "model/engine/strict_json.h"

#include <optional>
#include <string>
#include <vector>

namespace dfgap::engine {
namespace {

using Json = nlohmann::ordered_json;

// Builds the document from nlohmann's SAX events (no recursion), noting the first repeated
// key of each open object and refusing it when that object closes: the moment Python's
// object_pairs_hook sees the object, so both readers report the same first problem.
class Builder {
 public:
  explicit Builder(std::string_view text) : text_(text) {}

  bool null() { return put(Json(nullptr)); }
  bool boolean(bool v) { return put(Json(v)); }
  bool number_integer(Json::number_integer_t v) { return put(Json(v)); }
  bool number_unsigned(Json::number_unsigned_t v) { return put(Json(v)); }
  bool number_float(Json::number_float_t v, const Json::string_t&) { return put(Json(v)); }
  bool string(Json::string_t& v) { return put(Json(std::move(v))); }
  bool binary(Json::binary_t&) { return fail("binary values are not JSON"); }
  bool start_object(std::size_t) { return open(Json::object()); }
  bool start_array(std::size_t) { return open(Json::array()); }
  bool key(Json::string_t& k) {
    Level& top = stack_.back();
    if (!top.repeated && top.value->contains(k)) top.repeated = k;
    key_ = std::move(k);
    return true;
  }
  bool end_object() {
    if (stack_.back().repeated) return fail("key '" + *stack_.back().repeated + "' appears twice in one object");
    stack_.pop_back();
    return true;
  }
  bool end_array() {
    stack_.pop_back();
    return true;
  }
  bool parse_error(std::size_t position, const std::string&, const nlohmann::detail::exception& ex) {
    if (error_.empty()) {
      // Python's scanner names the non-JSON constants it meets where a value starts; nlohmann
      // stops on their first letter (after the '-' of -Infinity) while parsing a value.
      std::string what = ex.what();
      const size_t at = position > 0 ? position - 1 : 0;
      if (what.find("while parsing value") != std::string::npos && at < text_.size()) {
        const std::string_view rest = text_.substr(at);
        const bool minus = at > 0 && text_[at - 1] == '-';
        const char* constant = rest.starts_with("NaN") && !minus  ? "NaN"
                               : rest.starts_with("Infinity")     ? (minus ? "-Infinity" : "Infinity")
                                                                  : nullptr;
        if (constant != nullptr) {
          error_ = std::string("'").append(constant).append("' is not JSON");
          return false;
        }
      }
      if (what.starts_with("[json.exception.")) what.erase(0, what.find(']') + 2);
      error_ = what;
    }
    return false;
  }

  Json take() { return std::move(root_); }
  const std::string& error() const { return error_; }

 private:
  struct Level {
    Json* value;
    std::optional<std::string> repeated;
  };

  Json* place(Json v) {
    if (stack_.empty()) {
      root_ = std::move(v);
      return &root_;
    }
    Json& top = *stack_.back().value;
    if (top.is_array()) {
      top.push_back(std::move(v));
      return &top.back();
    }
    Json& slot = top[key_];
    slot = std::move(v);
    return &slot;
  }
  bool put(Json v) {
    place(std::move(v));
    return true;
  }
  bool open(Json v) {
    if (static_cast<int>(stack_.size()) >= kMaxJsonDepth)
      return fail("nested deeper than " + std::to_string(kMaxJsonDepth) + " levels");
    stack_.push_back({place(std::move(v)), std::nullopt});
    return true;
  }
  bool fail(std::string message) {
    if (error_.empty()) error_ = std::move(message);
    return false;
  }

  std::string_view text_;
  Json root_;
  std::vector<Level> stack_;
  std::string key_;
  std::string error_;
};

}  // namespace

Result<nlohmann::ordered_json> parse_strict_json(std::string_view text) {
  // nlohmann skips a byte-order mark; Python's json.loads refuses one, and so does the format.
  if (text.starts_with("\xef\xbb\xbf"))
    return Error{"Unexpected UTF-8 BOM (decode using utf-8-sig): line 1 column 1 (char 0)"};
  Builder builder(text);
  const bool ok = Json::sax_parse(text.begin(), text.end(), &builder, nlohmann::detail::input_format_t::json,
                                  /*strict=*/true, /*ignore_comments=*/false);
  if (!ok) return Error{builder.error().empty() ? std::string("not JSON") : builder.error()};
  return builder.take();
}

}  // namespace dfgap::engine
