#include "dataset/npz.h"

#include <zip.h>

#include <cstring>
#include <memory>
#include <regex>

namespace dfgap {
namespace {

constexpr char kMagic[] = "\x93NUMPY";

struct ZipCloser {
  void operator()(zip_t* z) const { zip_discard(z); }
};
struct ZipFileCloser {
  void operator()(zip_file_t* f) const { zip_fclose(f); }
};
using ZipPtr = std::unique_ptr<zip_t, ZipCloser>;
using ZipFilePtr = std::unique_ptr<zip_file_t, ZipFileCloser>;

size_t descr_size(const std::string& d) {
  if (d.size() < 3) return 0;
  if (d[0] != '<' && d[0] != '|') return 0;
  const char kind = d[1];
  if (kind != 'f' && kind != 'i' && kind != 'u' && kind != 'b') return 0;
  try {
    return static_cast<size_t>(std::stoul(d.substr(2)));
  } catch (...) {
    return 0;
  }
}

Result<NpyArray> parse_npy(const std::vector<uint8_t>& bytes, const std::string& what) {
  if (bytes.size() < 10 || std::memcmp(bytes.data(), kMagic, 6) != 0)
    return Error{what + ": not a .npy array (bad magic)"};
  const int major = bytes[6];
  size_t header_len = 0, offset = 0;
  if (major == 1) {
    header_len = bytes[8] | (bytes[9] << 8);
    offset = 10;
  } else if (major == 2 || major == 3) {
    if (bytes.size() < 12) return Error{what + ": truncated .npy header"};
    header_len = bytes[8] | (bytes[9] << 8) | (bytes[10] << 16) | (size_t(bytes[11]) << 24);
    offset = 12;
  } else {
    return Error{what + ": unsupported .npy version " + std::to_string(major)};
  }
  if (offset + header_len > bytes.size()) return Error{what + ": truncated .npy header"};
  const std::string header(reinterpret_cast<const char*>(bytes.data()) + offset, header_len);
  std::smatch m;
  NpyArray a;
  if (!std::regex_search(header, m, std::regex(R"('descr'\s*:\s*'([^']+)')")))
    return Error{what + ": .npy header has no descr"};
  a.descr = m[1];
  if (descr_size(a.descr) == 0)
    return Error{what + ": unsupported dtype '" + a.descr + "' (little-endian numbers only)"};
  if (!std::regex_search(header, m, std::regex(R"('fortran_order'\s*:\s*(True|False))")))
    return Error{what + ": .npy header has no fortran_order"};
  if (m[1] == "True") return Error{what + ": Fortran-order arrays are not supported"};
  if (!std::regex_search(header, m, std::regex(R"('shape'\s*:\s*\(([^)]*)\))")))
    return Error{what + ": .npy header has no shape"};
  const std::string dims = m[1];
  std::regex num(R"(\d+)");
  for (auto it = std::sregex_iterator(dims.begin(), dims.end(), num); it != std::sregex_iterator();
       ++it)
    a.shape.push_back(std::stoll(it->str()));
  const size_t data_offset = offset + header_len;
  const size_t expected = static_cast<size_t>(a.element_count()) * a.item_size();
  if (bytes.size() - data_offset != expected)
    return Error{what + ": array data is " + std::to_string(bytes.size() - data_offset) +
                 " bytes, shape and dtype need " + std::to_string(expected)};
  a.data.assign(bytes.begin() + static_cast<long>(data_offset), bytes.end());
  return a;
}

std::vector<uint8_t> serialize_npy(const NpyArray& a) {
  std::string shape = "(";
  for (size_t i = 0; i < a.shape.size(); ++i) {
    shape += std::to_string(a.shape[i]);
    if (a.shape.size() == 1 || i + 1 < a.shape.size()) shape += ", ";
  }
  shape += ")";
  std::string header = "{'descr': '" + a.descr + "', 'fortran_order': False, 'shape': " + shape + ", }";
  // Pad so that the data starts on a 64-byte boundary, ending the header with '\n'.
  const size_t total = 10 + header.size() + 1;
  header.append((64 - total % 64) % 64, ' ');
  header += '\n';
  std::vector<uint8_t> out(kMagic, kMagic + 6);
  out.push_back(1);
  out.push_back(0);
  out.push_back(static_cast<uint8_t>(header.size() & 0xff));
  out.push_back(static_cast<uint8_t>(header.size() >> 8));
  out.insert(out.end(), header.begin(), header.end());
  out.insert(out.end(), a.data.begin(), a.data.end());
  return out;
}

std::string zip_message(zip_t* z) { return zip_error_strerror(zip_get_error(z)); }

}  // namespace

size_t NpyArray::item_size() const { return descr_size(descr); }

int64_t NpyArray::element_count() const {
  int64_t n = 1;
  for (auto d : shape) n *= d;
  return n;
}

Result<std::map<std::string, NpyArray>> read_npz(const std::filesystem::path& path) {
  int err = 0;
  ZipPtr z(zip_open(path.c_str(), ZIP_RDONLY | ZIP_CHECKCONS, &err));
  if (!z) {
    zip_error_t ze;
    zip_error_init_with_code(&ze, err);
    std::string msg = path.string() + ": cannot open as .npz: " + zip_error_strerror(&ze);
    zip_error_fini(&ze);
    return Error{msg};
  }
  std::map<std::string, NpyArray> arrays;
  const zip_int64_t n = zip_get_num_entries(z.get(), 0);
  for (zip_int64_t i = 0; i < n; ++i) {
    zip_stat_t st;
    if (zip_stat_index(z.get(), static_cast<zip_uint64_t>(i), 0, &st) != 0)
      return Error{path.string() + ": entry " + std::to_string(i) + ": " + zip_message(z.get())};
    std::string name = st.name;
    const std::string what = path.string() + ":" + name;
    if (name.size() < 5 || name.substr(name.size() - 4) != ".npy")
      return Error{what + ": entry is not a .npy array"};
    if (st.size > (zip_uint64_t(1) << 32)) return Error{what + ": entry larger than 4 GiB"};
    ZipFilePtr f(zip_fopen_index(z.get(), static_cast<zip_uint64_t>(i), 0));
    if (!f) return Error{what + ": " + zip_message(z.get())};
    std::vector<uint8_t> bytes(st.size);
    const zip_int64_t got = zip_fread(f.get(), bytes.data(), st.size);
    if (got < 0 || static_cast<zip_uint64_t>(got) != st.size)
      return Error{what + ": truncated or corrupt entry (" + zip_file_strerror(f.get()) + ")"};
    auto arr = parse_npy(bytes, what);
    if (!arr) return arr.error();
    arrays.emplace(name.substr(0, name.size() - 4), std::move(arr.value()));
  }
  return arrays;
}

Status write_npz(const std::filesystem::path& path,
                 const std::vector<std::pair<std::string, NpyArray>>& arrays, bool compress) {
  int err = 0;
  ZipPtr z(zip_open(path.c_str(), ZIP_CREATE | ZIP_TRUNCATE, &err));
  if (!z) return Error{path.string() + ": cannot create .npz (libzip error " + std::to_string(err) + ")"};
  std::vector<std::vector<uint8_t>> blobs;
  blobs.reserve(arrays.size());
  for (const auto& [key, arr] : arrays) {
    blobs.push_back(serialize_npy(arr));
    zip_source_t* src = zip_source_buffer(z.get(), blobs.back().data(), blobs.back().size(), 0);
    if (!src) return Error{path.string() + ": " + zip_message(z.get())};
    const zip_int64_t idx = zip_file_add(z.get(), (key + ".npy").c_str(), src, ZIP_FL_ENC_UTF_8);
    if (idx < 0) {
      zip_source_free(src);
      return Error{path.string() + ": " + zip_message(z.get())};
    }
    const auto uidx = static_cast<zip_uint64_t>(idx);
    zip_set_file_compression(z.get(), uidx, compress ? ZIP_CM_DEFLATE : ZIP_CM_STORE, compress ? 1 : 0);
    zip_file_set_mtime(z.get(), uidx, 315532800 /* 1980-01-01, zip's epoch */, 0);
  }
  zip_t* raw = z.release();
  if (zip_close(raw) != 0) {
    std::string msg = path.string() + ": cannot write .npz: " + zip_message(raw);
    zip_discard(raw);
    return Error{msg};
  }
  return Status::Ok();
}

NpyArray npy_from_mat(const cv::Mat& m) {
  NpyArray a;
  switch (m.depth()) {
    case CV_32F: a.descr = "<f4"; break;
    case CV_32S: a.descr = "<i4"; break;
    case CV_8U: a.descr = "|u1"; break;
    case CV_16U: a.descr = "<u2"; break;
    default: a.descr = "<f8"; break;
  }
  a.shape = {m.rows, m.cols};
  if (m.channels() > 1) a.shape.push_back(m.channels());
  const cv::Mat c = m.isContinuous() ? m : m.clone();
  a.data.assign(c.data, c.data + c.total() * c.elemSize());
  return a;
}

Result<cv::Mat> mat_from_npy(const NpyArray& a, int cv_depth, const std::string& what) {
  if (a.shape.size() != 2 && a.shape.size() != 3)
    return Error{what + ": expected a 2-D or 3-D array, got " + std::to_string(a.shape.size()) + "-D"};
  const int rows = static_cast<int>(a.shape[0]), cols = static_cast<int>(a.shape[1]);
  const int ch = a.shape.size() == 3 ? static_cast<int>(a.shape[2]) : 1;
  if (rows <= 0 || cols <= 0 || ch <= 0 || ch > 4) return Error{what + ": bad shape"};
  cv::Mat out(rows, cols, CV_MAKETYPE(cv_depth, ch));
  const int64_t n = a.element_count();
  auto convert = [&](auto tag) -> bool {
    using Src = decltype(tag);
    const Src* src = reinterpret_cast<const Src*>(a.data.data());
    for (int64_t i = 0; i < n; ++i) {
      Src v;
      std::memcpy(&v, src + i, sizeof(Src));
      if (cv_depth == CV_32F)
        reinterpret_cast<float*>(out.data)[i] = static_cast<float>(v);
      else if (cv_depth == CV_32S)
        reinterpret_cast<int32_t*>(out.data)[i] = static_cast<int32_t>(v);
      else if (cv_depth == CV_8U)
        out.data[i] = static_cast<uint8_t>(v);
      else
        return false;
    }
    return true;
  };
  bool ok = false;
  const bool want_float = cv_depth == CV_32F;
  if (a.descr == "<f4" && want_float) ok = convert(float{});
  else if (a.descr == "<f8" && want_float) ok = convert(double{});
  else if (a.descr == "<i4" && !want_float) ok = convert(int32_t{});
  else if (a.descr == "<i8" && !want_float) ok = convert(int64_t{});
  else if (a.descr == "<i2" && !want_float) ok = convert(int16_t{});
  else if (a.descr == "|u1" && !want_float) ok = convert(uint8_t{});
  else if (a.descr == "<u2" && !want_float) ok = convert(uint16_t{});
  if (!ok)
    return Error{what + ": dtype '" + a.descr + "' where a " +
                 (want_float ? "float" : "integer") + " array was expected"};
  return out;
}

Result<cv::Mat> read_npz_map(const std::filesystem::path& path, const std::string& key, int cv_depth,
                             int rows, int cols) {
  auto arrays = read_npz(path);
  if (!arrays) return arrays.error();
  auto it = arrays->find(key);
  if (it == arrays->end()) return Error{path.string() + ": no array '" + key + "'"};
  auto m = mat_from_npy(it->second, cv_depth, path.string() + ":" + key);
  if (!m) return m;
  if (m->channels() != 1) return Error{path.string() + ":" + key + ": expected a 2-D array"};
  if (rows >= 0 && (m->rows != rows || m->cols != cols))
    return Error{path.string() + ":" + key + ": shape " + std::to_string(m->rows) + "x" +
                 std::to_string(m->cols) + ", image is " + std::to_string(rows) + "x" +
                 std::to_string(cols)};
  return m;
}

}  // namespace dfgap
