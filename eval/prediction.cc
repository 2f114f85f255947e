#include "eval/prediction.h"

#include "common/atomic_file.h"

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "common/json_fields.h"

namespace dfgap {
namespace {

using Json = nlohmann::json;

// Only runs after a failed parse, to recover nlohmann's description (with the column) without
// letting its exception escape.
struct ErrorOnlySax : nlohmann::json_sax<Json> {
  std::string message;
  bool null() override { return true; }
  bool boolean(bool) override { return true; }
  bool number_integer(number_integer_t) override { return true; }
  bool number_unsigned(number_unsigned_t) override { return true; }
  bool number_float(number_float_t, const string_t&) override { return true; }
  bool string(string_t&) override { return true; }
  bool binary(binary_t&) override { return true; }
  bool start_object(std::size_t) override { return true; }
  bool key(string_t&) override { return true; }
  bool end_object() override { return true; }
  bool start_array(std::size_t) override { return true; }
  bool end_array() override { return true; }
  bool parse_error(std::size_t, const std::string&, const nlohmann::detail::exception& ex) override {
    message = ex.what();
    return false;
  }
};

std::string parse_error_of(std::string_view text) {
  ErrorOnlySax sax;
  Json::sax_parse(text, &sax, nlohmann::detail::input_format_t::json, /*strict=*/true,
                  /*ignore_comments=*/false);
  // Drop nlohmann's "[json.exception.parse_error.101] " prefix: the reader wants the reason.
  const auto pos = sax.message.find("] ");
  return pos == std::string::npos ? sax.message : sax.message.substr(pos + 2);
}

Result<PartClass> class_of(const Json& v, const std::string& where) {
  if (v.is_string()) {
    if (auto c = part_class_from_name(v.get<std::string>())) return *c;
    return Error{where + ": unknown class '" + v.get<std::string>() + "'"};
  }
  if (v.is_number_integer()) {
    const auto i = v.get<int64_t>();
    if (i >= 0 && i < kNumPartClasses) return static_cast<PartClass>(i);
    return Error{where + ": class index " + std::to_string(i) + " is not 0-8"};
  }
  return Error{where + ": must be a class name or an integer 0-8"};
}

Result<Rle> mask_of(const Json& v, const std::string& where) {
  if (!v.is_object()) return Error{where + ": must be an object with size and counts"};
  auto size = v.find("size");
  if (size == v.end()) return Error{where + ": missing field 'size'"};
  if (!size->is_array() || size->size() != 2 || !(*size)[0].is_number_integer() ||
      !(*size)[1].is_number_integer())
    return Error{where + ".size: must be [H, W], two integers"};
  const auto h = (*size)[0].get<int64_t>(), w = (*size)[1].get<int64_t>();
  if (h <= 0 || w <= 0 || h > 16384 || w > 16384)
    return Error{where + ".size: [" + std::to_string(h) + ", " + std::to_string(w) + "] is out of range (1-16384)"};
  Rle r{static_cast<int>(h), static_cast<int>(w), {}};
  auto counts = v.find("counts");
  if (counts == v.end()) return Error{where + ": missing field 'counts'"};
  if (!counts->is_array()) return Error{where + ".counts: must be a list of integers"};
  r.counts.reserve(counts->size());
  for (size_t i = 0; i < counts->size(); ++i) {
    const Json& c = (*counts)[i];
    if (!c.is_number_integer() || (c.is_number_unsigned() && c.get<uint64_t>() > uint64_t{1} << 40))
      return Error{where + ".counts[" + std::to_string(i) + "]: must be a non-negative integer"};
    r.counts.push_back(c.get<int64_t>());
  }
  if (auto s = rle_check(r, where); !s) return s.error();
  return r;
}

Result<PredictedPart> part_of(const Json& j, const std::string& where) {
  if (!j.is_object()) return Error{where + ": must be an object"};
  json::Reader r(j, where);
  PredictedPart p;
  auto cls_field = r.field("class");
  if (!cls_field) return cls_field.error();
  auto cls = class_of(**cls_field, where + ".class");
  if (!cls) return cls.error();
  p.cls = *cls;
  auto score = r.number("score");
  if (!score) return score.error();
  if (!std::isfinite(*score)) return Error{where + ".score: must be a finite number"};
  p.score = *score;
  auto mask_field = r.field("mask");
  if (!mask_field) return mask_field.error();
  auto mask = mask_of(**mask_field, where + ".mask");
  if (!mask) return mask.error();
  p.mask = std::move(*mask);
  const bool has_R = j.contains("R"), has_t = j.contains("t");
  if (has_R != has_t)
    return Error{where + ": '" + (has_R ? "R" : "t") + "' given without '" + (has_R ? "t" : "R") +
                 "' (a pose needs both, or neither)"};
  if (has_R) {
    auto R = r.numbers("R", 9, 3);
    if (!R) return R.error();
    auto t = r.numbers("t", 3);
    if (!t) return t.error();
    PartPose pose{json::to_matrix(*R), *t};
    const double off = (pose.R.transpose() * pose.R - Eigen::Matrix3d::Identity()).norm();
    if (!(off <= 1e-3) || !(pose.R.determinant() > 0))
      return Error{where + ".R: not a rotation matrix (|R^T R - I| must be <= 1e-3 and det(R) > 0)"};
    if (!pose.t.allFinite()) return Error{where + ".t: must be finite"};
    p.pose = pose;
  }
  if (auto u = j.find("uncertainty"); u != j.end()) {
    if (!u->is_object()) return Error{where + ".uncertainty: must be an object"};
    p.uncertainty = *u;
  }
  return p;
}

Result<ViewPrediction> view_of(const Json& j, const std::string& where) {
  if (!j.is_object()) return Error{where + ": a view must be a JSON object"};
  json::Reader r(j, where);
  ViewPrediction v;
  v.origin = where;
  auto name = r.string("name");
  if (!name) return name.error();
  if (name->empty()) return Error{where + ".name: must not be empty"};
  v.name = *name;
  auto parts = r.field("parts");
  if (!parts) return parts.error();
  if (!(*parts)->is_array()) return Error{where + ".parts: must be a list"};
  for (size_t i = 0; i < (*parts)->size(); ++i) {
    auto p = part_of((**parts)[i], where + ": parts[" + std::to_string(i) + "]");
    if (!p) return p.error();
    v.parts.push_back(std::move(*p));
  }
  return v;
}

Status add_unique(std::vector<ViewPrediction>& out, std::map<std::string, size_t>& seen, ViewPrediction v) {
  auto [it, inserted] = seen.emplace(v.name, out.size());
  if (!inserted)
    return Error{v.origin + ".name: view '" + v.name + "' repeats (first at " + out[it->second].origin + ")"};
  out.push_back(std::move(v));
  return Status::Ok();
}

}  // namespace

Result<std::vector<ViewPrediction>> parse_predictions(std::string_view text, const std::string& source) {
  std::vector<ViewPrediction> out;
  std::map<std::string, size_t> seen;
  // A whole-document form is recognised by its "views" key; anything else is read as lines.
  Json whole = Json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (!whole.is_discarded() && whole.is_object() && whole.contains("views")) {
    const Json& views = whole["views"];
    if (!views.is_array()) return Error{source + ": views: must be a list"};
    for (size_t i = 0; i < views.size(); ++i) {
      auto v = view_of(views[i], source + ":views[" + std::to_string(i) + "]");
      if (!v) return v.error();
      if (auto s = add_unique(out, seen, std::move(*v)); !s) return s.error();
    }
    return out;
  }
  size_t begin = 0;
  for (int line_no = 1; begin <= text.size(); ++line_no) {
    size_t end = text.find('\n', begin);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(begin, end - begin);
    begin = end + 1;
    if (line.find_first_not_of(" \t\r") == std::string_view::npos) continue;
    const std::string where = source + ":" + std::to_string(line_no);
    Json j = Json::parse(line, nullptr, /*allow_exceptions=*/false);
    if (j.is_discarded()) return Error{where + ": not valid JSON: " + parse_error_of(line)};
    auto v = view_of(j, where);
    if (!v) return v.error();
    if (auto s = add_unique(out, seen, std::move(*v)); !s) return s.error();
  }
  return out;
}

Result<std::vector<ViewPrediction>> read_predictions(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{path.string() + ": cannot open"};
  std::stringstream ss;
  ss << in.rdbuf();
  if (in.bad()) return Error{path.string() + ": read failed"};
  return parse_predictions(ss.str(), path.string());
}

Json prediction_to_json(const ViewPrediction& view) {
  Json parts = Json::array();
  for (const auto& p : view.parts) {
    Json part = {{"class", std::string(part_class_name(p.cls))},
                 {"score", p.score},
                 {"mask", {{"size", {p.mask.height, p.mask.width}}, {"counts", p.mask.counts}}}};
    if (p.pose) {
      part["R"] = json::matrix(p.pose->R);
      part["t"] = json::vector(p.pose->t);
    }
    if (!p.uncertainty.is_null()) part["uncertainty"] = p.uncertainty;
    parts.push_back(std::move(part));
  }
  return {{"name", view.name}, {"parts", std::move(parts)}};
}

Status write_predictions(const std::filesystem::path& path, std::span<const ViewPrediction> views) {
  std::string text;
  for (const auto& v : views) text += prediction_to_json(v).dump() + '\n';
  return write_file_atomically(path, text);
}

}  // namespace dfgap
