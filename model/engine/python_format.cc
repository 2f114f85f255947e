#include "model/engine/python_format.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <vector>

namespace dfgap::engine::python {

std::string repr(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v < 0 ? "-inf" : "inf";
  // Shortest round-trip digits, then Python's layout (float_repr_style 'short', format 'r'):
  // positional when the decimal exponent is in [-4, 16), with ".0" on integral values.
  char buf[64];
  auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::scientific);
  std::string s(buf, end);
  std::string sign;
  if (s[0] == '-') {
    sign = "-";
    s.erase(0, 1);
  }
  const size_t e = s.find('e');
  std::string digits = s.substr(0, e);
  if (digits.size() > 1) digits.erase(1, 1);  // the '.'
  const int exponent = std::stoi(s.substr(e + 1));
  const int decpt = exponent + 1;  // value = 0.<digits> * 10^decpt
  const int n = static_cast<int>(digits.size());
  std::string out;
  if (decpt <= -4 || decpt > 16) {
    out = digits.substr(0, 1);
    if (n > 1) out.append(".").append(digits, 1);
    char exp[16];
    std::snprintf(exp, sizeof exp, "e%c%02d", exponent < 0 ? '-' : '+', std::abs(exponent));
    out += exp;
  } else if (decpt <= 0) {
    out = std::string("0.").append(static_cast<size_t>(-decpt), '0').append(digits);
  } else if (decpt >= n) {
    out = digits + std::string(static_cast<size_t>(decpt - n), '0') + ".0";
  } else {
    out = digits.substr(0, static_cast<size_t>(decpt)).append(".").append(digits, static_cast<size_t>(decpt));
  }
  return sign + out;
}

// json.dumps's ensure_ascii: every character outside ' '..'~' escaped, beyond the BMP as a
// surrogate pair. The input is valid UTF-8 (the loader checked it before parsing).
static void append_string(std::string& out, const std::string& s) {
  out += '"';
  for (size_t i = 0; i < s.size();) {
    const auto c = static_cast<unsigned char>(s[i]);
    uint32_t cp = c;
    size_t len = 1;
    if (c >= 0xf0) {
      cp = c & 0x07u;
      len = 4;
    } else if (c >= 0xe0) {
      cp = c & 0x0fu;
      len = 3;
    } else if (c >= 0xc0) {
      cp = c & 0x1fu;
      len = 2;
    }
    for (size_t k = 1; k < len && i + k < s.size(); ++k)
      cp = (cp << 6) | (static_cast<unsigned char>(s[i + k]) & 0x3fu);
    i += len;
    char esc[16];
    switch (cp) {
      case '"': out += "\\\""; continue;
      case '\\': out += "\\\\"; continue;
      case '\n': out += "\\n"; continue;
      case '\r': out += "\\r"; continue;
      case '\t': out += "\\t"; continue;
      case '\b': out += "\\b"; continue;
      case '\f': out += "\\f"; continue;
      default: break;
    }
    if (cp >= 0x20 && cp <= 0x7e) {
      out += static_cast<char>(cp);
    } else if (cp >= 0x10000) {
      const uint32_t v = cp - 0x10000;
      std::snprintf(esc, sizeof esc, "\\u%04x\\u%04x", 0xd800 + (v >> 10), 0xdc00 + (v & 0x3ff));
      out += esc;
    } else {
      std::snprintf(esc, sizeof esc, "\\u%04x", cp);
      out += esc;
    }
  }
  out += '"';
}

// Recursive; the loader's parser refuses documents nested deeper than it can print.
static void append(std::string& out, const nlohmann::ordered_json& v) {
  using T = nlohmann::ordered_json::value_t;
  switch (v.type()) {
    case T::null: out += "null"; return;
    case T::boolean: out += v.get<bool>() ? "true" : "false"; return;
    case T::number_integer: out += std::to_string(v.get<int64_t>()); return;
    case T::number_unsigned: out += std::to_string(v.get<uint64_t>()); return;
    case T::number_float: {
      const double d = v.get<double>();
      out += std::isnan(d) ? "NaN" : std::isinf(d) ? (d < 0 ? "-Infinity" : "Infinity") : repr(d);
      return;
    }
    case T::string: append_string(out, v.get_ref<const std::string&>()); return;
    case T::array: {
      out += '[';
      bool first = true;
      for (const auto& e : v) {
        if (!first) out += ", ";
        first = false;
        append(out, e);
      }
      out += ']';
      return;
    }
    case T::object: {
      out += '{';
      bool first = true;
      for (auto it = v.begin(); it != v.end(); ++it) {
        const std::string& k = it.key();
        const auto& e = it.value();
        if (!first) out += ", ";
        first = false;
        append_string(out, k);
        out += ": ";
        append(out, e);
      }
      out += '}';
      return;
    }
    default: out += "?"; return;  // binary and discarded values do not come out of JSON text
  }
}

std::string dumps(const nlohmann::ordered_json& v) {
  std::string out;
  append(out, v);
  return out;
}

std::string str(const nlohmann::ordered_json& v) {
  if (v.is_number_float()) return repr(v.get<double>());
  return dumps(v);
}

std::string decimal(u128 v) {
  if (v == 0) return "0";
  std::string s;
  while (v > 0) {
    s.insert(s.begin(), static_cast<char>('0' + static_cast<int>(v % 10)));
    v /= 10;
  }
  return s;
}

std::string product(uint64_t factor, std::span<const uint64_t> dims) {
  // Little-endian limbs of 10^9; each step multiplies by one u64 with 128-bit carries.
  constexpr uint32_t kBase = 1000000000u;
  std::vector<uint32_t> limbs{0};
  for (u128 f = factor, i = 0; f > 0; ++i, f /= kBase) {
    if (i == 0) limbs[0] = static_cast<uint32_t>(f % kBase);
    else limbs.push_back(static_cast<uint32_t>(f % kBase));
  }
  for (uint64_t d : dims) {
    u128 carry = 0;
    for (uint32_t& limb : limbs) {
      const u128 cur = static_cast<u128>(limb) * d + carry;
      limb = static_cast<uint32_t>(cur % kBase);
      carry = cur / kBase;
    }
    while (carry > 0) {
      limbs.push_back(static_cast<uint32_t>(carry % kBase));
      carry /= kBase;
    }
  }
  while (limbs.size() > 1 && limbs.back() == 0) limbs.pop_back();
  std::string s = std::to_string(limbs.back());
  for (size_t i = limbs.size() - 1; i-- > 0;) {
    char buf[16];
    std::snprintf(buf, sizeof buf, "%09u", limbs[i]);
    s += buf;
  }
  return s;
}

}  // namespace dfgap::engine::python
