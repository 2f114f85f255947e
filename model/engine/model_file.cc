#include "model/engine/model_file.h"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <utility>

#include "common/crc32.h"
#include "common/little_endian.h"
#include "model/engine/python_format.h"
#include "model/engine/strict_json.h"

namespace dfgap::engine {
namespace {

using Json = nlohmann::ordered_json;
using python::u128;

constexpr uint64_t kHeaderSize = 64;
constexpr uint64_t kAlignment = 64;
constexpr uint32_t kKnownFlags = kFlagSeg | kFlagPose | kFlagQuantized;
constexpr const char* kStages[] = {"seg", "pose"};

struct DTypeInfo {
  const char* name;
  DType dtype;
  uint64_t size;
  bool quantizable;
  int64_t zero_point_lo;
  int64_t zero_point_hi;
};
constexpr DTypeInfo kDTypes[] = {
    {"f32", DType::kF32, 4, false, 0, 0},
    {"f16", DType::kF16, 2, false, 0, 0},
    {"i8", DType::kI8, 1, true, -128, 127},
    {"u8", DType::kU8, 1, true, 0, 255},
    {"i32", DType::kI32, 4, true, std::numeric_limits<int32_t>::min(), std::numeric_limits<int32_t>::max()},
};

std::string hex32(uint32_t v, bool pad) {
  char buf[16];
  std::snprintf(buf, sizeof buf, pad ? "%08x" : "%x", v);
  return buf;
}

std::string dec(u128 v) { return python::decimal(v); }

// The index of the first byte that does not start a well-formed UTF-8 sequence (the Unicode
// standard's table 3-7, as Python's decoder applies it), or npos.
size_t first_invalid_utf8(std::string_view s) {
  const size_t n = s.size();
  for (size_t i = 0; i < n;) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c < 0x80) {
      ++i;
      continue;
    }
    size_t len = 0;
    unsigned lo = 0x80, hi = 0xbf;  // the range of the second byte
    if (c >= 0xc2 && c <= 0xdf) len = 2;
    else if (c == 0xe0) len = 3, lo = 0xa0;
    else if ((c >= 0xe1 && c <= 0xec) || c == 0xee || c == 0xef) len = 3;
    else if (c == 0xed) len = 3, hi = 0x9f;
    else if (c == 0xf0) len = 4, lo = 0x90;
    else if (c >= 0xf1 && c <= 0xf3) len = 4;
    else if (c == 0xf4) len = 4, hi = 0x8f;
    else return i;
    for (size_t k = 1; k < len; ++k) {
      if (i + k >= n) return i;
      const auto b = static_cast<unsigned char>(s[i + k]);
      const unsigned want_lo = k == 1 ? lo : 0x80, want_hi = k == 1 ? hi : 0xbf;
      if (b < want_lo || b > want_hi) return i;
    }
    i += len;
  }
  return std::string_view::npos;
}

std::string json_kind(const Json& v) {
  if (v.is_boolean()) return "a boolean";
  if (v.is_null()) return "null";
  if (v.is_array()) return "an array";
  if (v.is_string()) return "a string";
  if (v.is_number()) return "a number";
  return "an object";
}

// Python's _missing_or_unknown: the first missing key of `required` (given sorted), else the
// smallest key (byte order) that is neither required nor optional.
std::optional<std::string> missing_or_unknown(const std::string& where, const Json& obj,
                                              std::initializer_list<const char*> required,
                                              std::initializer_list<const char*> optional = {}) {
  for (const char* k : required)
    if (!obj.contains(k)) return where + ": '" + k + "' is missing";
  const std::string* unknown = nullptr;
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    const std::string& k = it.key();
    const auto is = [&k](const char* c) { return k == c; };
    if (std::any_of(required.begin(), required.end(), is) || std::any_of(optional.begin(), optional.end(), is))
      continue;
    if (unknown == nullptr || k < *unknown) unknown = &k;
  }
  if (unknown != nullptr) return where + ": unknown field '" + *unknown + "'";
  return std::nullopt;
}

// A JSON integer >= 0 (an integer token, not 64.0), as u64.
bool get_u64(const Json& v, uint64_t& out) {
  if (v.is_number_unsigned()) {
    out = v.get<uint64_t>();
    return true;
  }
  if (v.is_number_integer() && v.get<int64_t>() >= 0) {
    out = static_cast<uint64_t>(v.get<int64_t>());
    return true;
  }
  return false;
}

// As numpy's float32(value): round to nearest, beyond the largest float to infinity (without
// the undefined behaviour of an out-of-range conversion).
float to_float32(double d) {
  constexpr double kRoundsToInf = 340282356779733661637539395458142568448.0;  // 2^128 - 2^103
  if (d >= kRoundsToInf) return std::numeric_limits<float>::infinity();
  if (d <= -kRoundsToInf) return -std::numeric_limits<float>::infinity();
  return static_cast<float>(d);
}

}  // namespace

Result<ModelFile> ModelFile::open(const std::string& path) {
  auto bytes = FileBytes::read(path);
  if (!bytes) return with_context(path, bytes.error());
  return validate(std::move(bytes).value(), path);
}

Result<ModelFile> ModelFile::open_bytes(std::span<const std::byte> bytes, const std::string& name) {
  auto copy = FileBytes::copy(bytes);
  if (!copy) return with_context(name, copy.error());
  return validate(std::move(copy).value(), name);
}

Result<ModelFile> ModelFile::validate(FileBytes bytes, const std::string& path) {
  const auto bad = [&path](const std::string& problem) { return Error{path + ": " + problem}; };
  const std::span<const std::byte> b = bytes.bytes();
  const uint64_t n = b.size();

  // 1-12: the header and the sizes it gives, all before any of them is used.
  if (n < kHeaderSize)
    return bad("truncated: " + std::to_string(n) + " bytes, shorter than the 64-byte header");
  if (std::memcmp(b.data(), "DFGAPMDL", 8) != 0) {
    std::string magic;
    for (int i = 0; i < 8; ++i) {
      char hx[4];
      std::snprintf(hx, sizeof hx, "%02x", static_cast<unsigned>(b[static_cast<size_t>(i)]));
      magic += hx;
    }
    return bad("not a DFGAP model file (magic " + magic + ", expected 44464741504d444c 'DFGAPMDL')");
  }
  const std::byte* p = b.data();
  ModelHeader h;
  h.version = load_le32(p + 8);
  h.header_size = load_le32(p + 12);
  h.flags = load_le32(p + 16);
  h.tensor_count = load_le32(p + 20);
  h.json_offset = load_le64(p + 24);
  h.json_size = load_le64(p + 32);
  h.data_offset = load_le64(p + 40);
  h.data_size = load_le64(p + 48);
  h.checksum = load_le32(p + 56);
  h.header_checksum = load_le32(p + 60);
  if (h.version != 1)
    return bad("unsupported format version " + std::to_string(h.version) + " (this reader reads version 1)");
  if (h.header_size != kHeaderSize)
    return bad("header size is " + std::to_string(h.header_size) + ", version 1 has 64");
  if (const uint32_t got = crc32_of(b.first(60)); got != h.header_checksum)
    return bad("header checksum mismatch (stored 0x" + hex32(h.header_checksum, true) + ", computed 0x" +
               hex32(got, true) + "): the header is damaged");
  if (h.flags & ~kKnownFlags) return bad("unknown header flags 0x" + hex32(h.flags & ~kKnownFlags, false));
  if (h.json_offset != kHeaderSize)
    return bad("the JSON section starts at " + std::to_string(h.json_offset) +
               ", not right after the header (64)");
  if (h.json_size == 0) return bad("the JSON section is empty");
  // u128: a u64 offset plus a u64 size cannot wrap.
  const u128 json_end = static_cast<u128>(h.json_offset) + h.json_size;
  const u128 want_data = (json_end + kAlignment - 1) / kAlignment * kAlignment;
  if (h.data_offset != want_data)
    return bad("the data section starts at " + std::to_string(h.data_offset) + ", expected " + dec(want_data) +
               " (the JSON section's end rounded up to 64)");
  if (h.data_size % kAlignment)
    return bad("the data section's size " + std::to_string(h.data_size) + " is not a multiple of 64");
  const u128 expected = static_cast<u128>(h.data_offset) + h.data_size;
  if (n < expected)
    return bad("truncated: the header gives " + dec(expected) + " bytes, the file has " + std::to_string(n));
  if (n > expected)
    return bad(dec(n - expected) + " unexpected bytes after the data section (the header gives " + dec(expected) +
               " bytes, the file has " + std::to_string(n) + ")");
  // From here every section lies inside the file: n == data_offset + data_size.
  if (const uint32_t got = crc32_of(b.subspan(kHeaderSize)); got != h.checksum)
    return bad("checksum mismatch (stored 0x" + hex32(h.checksum, true) + ", computed 0x" + hex32(got, true) +
               "): the file is damaged");

  // 13-15: the JSON section's text.
  const std::string_view text(reinterpret_cast<const char*>(p + h.json_offset), h.json_size);
  if (const size_t at = first_invalid_utf8(text); at != std::string_view::npos)
    return bad("the JSON section is not UTF-8 (byte " + std::to_string(at) + ")");
  auto parsed = parse_strict_json(text);
  if (!parsed) return bad("the JSON section is not valid JSON: " + parsed.error().message);
  const Json& doc = *parsed;

  // 16-22: the document.
  if (!doc.is_object()) return bad("the JSON section is not an object (it is " + json_kind(doc) + ")");
  if (auto e = missing_or_unknown("the JSON section", doc, {"config", "meta", "tensors"})) return bad(*e);
  const Json& meta = doc["meta"];
  if (!meta.is_object()) return bad("meta is not an object");
  for (const char* key : {"name", "producer", "producer_version"}) {
    const auto it = meta.find(key);
    if (it == meta.end()) return bad(std::string("meta.") + key + " is missing");
    if (!it->is_string() || it->get_ref<const std::string&>().empty())
      return bad(std::string("meta.") + key + " must be a non-empty string");
  }
  const auto st = meta.find("stages");
  if (st == meta.end() || st->is_null()) return bad("meta.stages is missing");
  if (!st->is_array() || st->empty()) return bad("meta.stages must be a non-empty list");
  std::vector<std::string> stages;
  for (const Json& s : *st) {
    if (!s.is_string() || (s != "seg" && s != "pose"))
      return bad("meta.stages: unknown stage " + python::dumps(s) + " (known: seg pose)");
    stages.push_back(s.get<std::string>());
  }
  const bool in_order = stages == std::vector<std::string>{"seg"} || stages == std::vector<std::string>{"pose"} ||
                        stages == std::vector<std::string>{"seg", "pose"};
  if (!in_order)
    return bad("meta.stages must list each stage once, in the order seg, pose (it is " + python::dumps(*st) + ")");
  const Json& config = doc["config"];
  if (!config.is_object()) return bad("config is not an object");
  uint32_t want_flags = 0;
  for (const std::string& s : stages) {
    const auto it = config.find(s);
    if (it == config.end() || !it->is_object())
      return bad("config." + s + " is missing or not an object, but stage " + s + " is present");
    want_flags |= s == "seg" ? kFlagSeg : kFlagPose;
  }
  if ((h.flags & (kFlagSeg | kFlagPose)) != want_flags)
    return bad("header flags 0x" + hex32(h.flags, false) + " disagree with meta.stages " + python::dumps(*st));
  const Json& table = doc["tensors"];
  if (!table.is_array()) return bad("tensors is not a list");
  if (table.size() != h.tensor_count)
    return bad("the header counts " + std::to_string(h.tensor_count) + " tensors, the table lists " +
               std::to_string(table.size()));

  // 23-38: each entry, in table order.
  std::vector<TensorEntry> entries;
  entries.reserve(table.size());
  std::string present_prefixes;
  for (const std::string& s : stages) present_prefixes += (present_prefixes.empty() ? "" : ", ") + s + ".";
  for (size_t i = 0; i < table.size(); ++i) {
    const Json& e = table[i];
    if (!e.is_object()) return bad("tensors[" + std::to_string(i) + "] is not an object");
    const auto name_it = e.find("name");
    if (name_it == e.end() || !name_it->is_string() || name_it->get_ref<const std::string&>().empty())
      return bad("tensors[" + std::to_string(i) + "].name must be a non-empty string");
    TensorEntry t;
    t.name = name_it->get<std::string>();
    const std::string where = "tensor '" + t.name + "'";
    if (auto m = missing_or_unknown(where, e, {"dtype", "name", "offset", "shape", "size"}, {"quant"})) return bad(*m);
    const size_t dot = t.name.find('.');
    if (dot == std::string::npos || dot + 1 == t.name.size() ||
        std::find(stages.begin(), stages.end(), t.name.substr(0, dot)) == stages.end())
      return bad(where + ": the name must start with a present stage (" + present_prefixes +
                 ") followed by a state_dict name");
    if (!entries.empty() && t.name <= entries.back().name)
      return bad(where + (t.name == entries.back().name ? ": the name repeats"
                                                        : ": the table is not sorted by name (byte order)"));
    const Json& dtype = e["dtype"];
    const DTypeInfo* info = nullptr;
    for (const DTypeInfo& d : kDTypes)
      if (dtype.is_string() && dtype == d.name) info = &d;
    if (info == nullptr) return bad(where + ": unknown dtype " + python::dumps(dtype) + " (known: f32 f16 i8 u8 i32)");
    t.dtype = info->dtype;
    t.dtype_name = info->name;
    const Json& shape = e["shape"];
    std::vector<uint64_t> dims;
    bool dims_ok = shape.is_array();
    if (dims_ok) {
      for (const Json& d : shape) {
        uint64_t v = 0;
        if (!get_u64(d, v)) dims_ok = false;
        dims.push_back(v);
      }
    }
    if (!dims_ok) return bad(where + ": shape " + python::dumps(shape) + " is not a list of integers >= 0");
    if (dims.size() > static_cast<size_t>(kMaxRank))
      return bad(where + ": shape has " + std::to_string(dims.size()) + " dimensions (at most 8)");
    if (!get_u64(e["offset"], t.offset))
      return bad(where + ": offset " + python::dumps(e["offset"]) + " is not an integer >= 0");
    if (!get_u64(e["size"], t.size))
      return bad(where + ": size " + python::dumps(e["size"]) + " is not an integer >= 0");
    // The bytes the shape needs, exactly: 0 with any zero dimension, else a product checked
    // for overflow at each step (an overflowing product cannot equal a u64 size).
    bool need_fits = true;
    uint64_t need = info->size;
    if (std::find(dims.begin(), dims.end(), uint64_t{0}) != dims.end()) {
      need = 0;
    } else {
      for (uint64_t d : dims)
        if (need_fits && __builtin_mul_overflow(need, d, &need)) need_fits = false;
    }
    if (!need_fits || need != t.size)
      return bad(where + ": size is " + std::to_string(t.size) + " bytes, but shape " + python::dumps(shape) + " of " +
                 info->name + " needs " + (need_fits ? std::to_string(need) : python::product(info->size, dims)));
    if (t.offset % kAlignment)
      return bad(where + ": offset " + std::to_string(t.offset) + " is not a multiple of 64");
    const u128 end = static_cast<u128>(t.offset) + t.size;
    if (end > h.data_size)
      return bad(where + ": bytes [" + std::to_string(t.offset) + ", " + dec(end) + ") lie outside the data section (" +
                 std::to_string(h.data_size) + " bytes)");
    t.shape.rank = static_cast<int>(dims.size());
    for (size_t k = 0; k < dims.size(); ++k)  // may not fit int64 yet: the engine's check below
      t.shape.dims[k] = static_cast<int64_t>(std::min<uint64_t>(dims[k], std::numeric_limits<int64_t>::max()));

    if (const auto q_it = e.find("quant"); q_it != e.end()) {
      const Json& q = *q_it;
      const std::string wq = where + ": quant";
      if (!q.is_object()) return bad(wq + " is not an object");
      if (auto m = missing_or_unknown(wq, q, {"axis", "scale", "zero_point"})) return bad(*m);
      if (!info->quantizable)
        return bad(wq + ": a " + info->name + " tensor cannot be quantized (only i8 u8 i32)");
      const Json& axis = q["axis"];
      const int64_t ndim = static_cast<int64_t>(dims.size());
      const bool axis_ok = (axis.is_number_unsigned() && axis.get<uint64_t>() < static_cast<uint64_t>(ndim)) ||
                           (axis.is_number_integer() && !axis.is_number_unsigned() && axis.get<int64_t>() >= -1 &&
                            axis.get<int64_t>() < ndim);
      if (!axis_ok)
        return bad(wq + ".axis is " + python::dumps(axis) + "; it must be -1 (per tensor) or a dimension 0.." +
                   std::to_string(ndim - 1) + " of shape " + python::dumps(shape));
      t.quant_axis = static_cast<int>(axis.get<int64_t>());
      const uint64_t channels = t.quant_axis == -1 ? 1 : dims[static_cast<size_t>(t.quant_axis)];
      const std::string what = t.quant_axis == -1
                                   ? std::string("per-tensor quantization has 1 value")
                                   : "axis " + std::to_string(t.quant_axis) + " has " + std::to_string(channels) +
                                         " channels";
      for (const char* key : {"scale", "zero_point"}) {
        const Json& values = q[key];
        if (!values.is_array()) return bad(wq + "." + key + " is not a list");
        if (values.size() != channels)
          return bad(wq + "." + key + " has " + std::to_string(values.size()) + " values, but " + what);
      }
      const Json& scale = q["scale"];
      for (size_t k = 0; k < scale.size(); ++k) {
        const Json& s = scale[k];
        const float f = s.is_number() ? to_float32(s.get<double>()) : 0.0f;
        if (!s.is_number() || !std::isfinite(f) || !(f > 0.0f))
          return bad(wq + ".scale[" + std::to_string(k) + "] is " + python::str(s) +
                     "; scales must be finite float32 values > 0");
        t.scales.push_back(f);
      }
      const Json& zp = q["zero_point"];
      for (size_t k = 0; k < zp.size(); ++k) {
        const Json& z = zp[k];
        const bool z_ok = (z.is_number_unsigned() && z.get<uint64_t>() <= static_cast<uint64_t>(info->zero_point_hi)) ||
                          (z.is_number_integer() && !z.is_number_unsigned() &&
                           z.get<int64_t>() >= info->zero_point_lo && z.get<int64_t>() <= info->zero_point_hi);
        if (!z_ok)
          return bad(wq + ".zero_point[" + std::to_string(k) + "] is " + python::dumps(z) + "; " + info->name +
                     " zero points must be integers in [" + std::to_string(info->zero_point_lo) + ", " +
                     std::to_string(info->zero_point_hi) + "]");
        t.zero_points.push_back(static_cast<int32_t>(z.get<int64_t>()));
      }
      t.quantized = true;
    }
    entries.push_back(std::move(t));
  }

  // 39-41: the table as a whole.
  for (const std::string& s : stages) {
    const bool has = std::any_of(entries.begin(), entries.end(), [&s](const TensorEntry& t) {
      return t.name.compare(0, s.size() + 1, s + ".") == 0;
    });
    if (!has) return bad("stage " + s + " is listed in meta.stages but has no tensors");
  }
  std::vector<const TensorEntry*> by_offset;
  for (const TensorEntry& t : entries)
    if (t.size > 0) by_offset.push_back(&t);
  std::stable_sort(by_offset.begin(), by_offset.end(),
                   [](const TensorEntry* a, const TensorEntry* c) { return a->offset < c->offset; });
  for (size_t k = 1; k < by_offset.size(); ++k) {
    const TensorEntry& a = *by_offset[k - 1];
    const TensorEntry& c = *by_offset[k];
    if (c.offset < a.offset + a.size)
      return bad("tensors '" + a.name + "' [" + std::to_string(a.offset) + ", " + std::to_string(a.offset + a.size) +
                 ") and '" + c.name + "' [" + std::to_string(c.offset) + ", " + std::to_string(c.offset + c.size) +
                 ") overlap");
  }
  const bool quantized = std::any_of(entries.begin(), entries.end(), [](const TensorEntry& t) { return t.quantized; });
  if (((h.flags & kFlagQuantized) != 0) != quantized)
    return bad(std::string("header flag 'quantized' is ") + ((h.flags & kFlagQuantized) ? "set" : "clear") +
               ", but " + (quantized ? "some" : "no") + " tensor has quantization parameters");

  // The engine's own limit, beyond the format's: element counts fit an int32 even where a zero
  // dimension empties the tensor, so no shape arithmetic in a kernel can overflow.
  for (const TensorEntry& t : entries) {
    uint64_t elements = 1;
    bool fits = true;
    for (int k = 0; k < t.shape.rank; ++k) {
      const auto d = static_cast<uint64_t>(t.shape[k]);
      if (d != 0 && (__builtin_mul_overflow(elements, d, &elements) || elements > 0x7fffffffu)) fits = false;
    }
    if (!fits)
      return bad("tensor '" + t.name +
                 "': its shape has more than 2147483647 elements not counting zero dimensions, more than the engine takes");
  }

  ModelFile m;
  m.path_ = path;
  m.header_ = h;
  m.config_ = nlohmann::json(config);
  m.meta_ = nlohmann::json(meta);
  m.stages_ = std::move(stages);
  m.entries_ = std::move(entries);
  m.bytes_ = std::move(bytes);
  return m;
}

const TensorEntry* ModelFile::find(std::string_view name) const {
  const auto it = std::lower_bound(entries_.begin(), entries_.end(), name,
                                   [](const TensorEntry& e, std::string_view n) { return e.name < n; });
  return it != entries_.end() && it->name == name ? &*it : nullptr;
}

const std::byte* ModelFile::data(const TensorEntry& e) const {
  return bytes_.bytes().data() + header_.data_offset + e.offset;
}

Result<Tensor> ModelFile::tensor(std::string_view name) const {
  const TensorEntry* e = find(name);
  if (e == nullptr) return Error{path_ + ": no tensor '" + std::string(name) + "'"};
  return view(*e);
}

Result<Tensor> ModelFile::view(const TensorEntry& e) const {
  Tensor t;
  t.dtype = e.dtype;
  t.shape = e.shape;
  t.data = const_cast<std::byte*>(data(e));  // read-only mapping: kernels take weights as input
  if (e.quantized) {
    if (e.quant_axis == -1) {
      t.quant.scale = e.scales[0];
      t.quant.zero_point = e.zero_points[0];
    } else {
      for (size_t c = 0; c < e.zero_points.size(); ++c)
        if (e.zero_points[c] != 0)
          return Error{path_ + ": tensor '" + e.name + "': per-channel zero point " + std::to_string(c) + " is " +
                       std::to_string(e.zero_points[c]) + "; the engine takes symmetric per-channel quantization"};
      t.quant.channel_scales = e.scales.data();
      t.quant.axis = e.quant_axis;
    }
  }
  return t;
}

}  // namespace dfgap::engine
