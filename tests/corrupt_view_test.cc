// Damaged views from the fixture (truncated at many offsets, bytes flipped) are refused with a
// message naming the damaged file, or read if the damage happens to leave them valid; never a
// crash. ASan/UBSan builds make this stricter; the plain build checks for crashes and messages.
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "dataset/view.h"

namespace fs = std::filesystem;

namespace dfgap {
namespace {

constexpr const char* kView = "Box_200000_0_0";

fs::path fixture_split() {
  const char* src = std::getenv("DFGAP_SOURCE_DIR");
  return fs::path(src ? src : ".") / "tests/fixtures/tiny/test-seen";
}

class CorruptView : public ::testing::TestWithParam<const char*> {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("dfgap_corrupt_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    for (const char* sub : {"rgb", "depth", "segmentation", "bbox", "metafile"}) fs::create_directories(dir_ / sub);
  }
  void TearDown() override { fs::remove_all(dir_); }
  void restore() {
    for (const auto& [sub, ext] : files())
      fs::copy_file(fixture_split() / sub / (std::string(kView) + ext), dir_ / sub / (std::string(kView) + ext),
                    fs::copy_options::overwrite_existing);
  }
  static std::vector<std::pair<std::string, std::string>> files() {
    return {{"rgb", ".png"}, {"depth", ".npz"}, {"segmentation", ".npz"}, {"bbox", ".json"}, {"metafile", ".json"}};
  }
  // Reads the view; on failure the message must name the damaged file.
  void expect_handled(const fs::path& damaged, const std::string& how) {
    auto v = read_view(dir_, kView);
    if (!v) {
      EXPECT_NE(v.error().message.find(damaged.filename().string()), std::string::npos) << how << ": " << v.error().message;
    }
  }
  fs::path dir_;
};

TEST_P(CorruptView, TruncationsAndBitFlipsAreRefusedByName) {
  const std::string which = GetParam();
  std::string sub, ext;
  for (const auto& [s, e] : files())
    if (s == which) sub = s, ext = e;
  const fs::path target = dir_ / sub / (std::string(kView) + ext);
  restore();
  ASSERT_TRUE(read_view(dir_, kView));
  const auto size = fs::file_size(target);
  int refused = 0;
  for (uintmax_t cut : {uintmax_t{0}, uintmax_t{1}, uintmax_t{7}, uintmax_t{40}, size / 3, size / 2, size - 2}) {  // JSON files end in a newline
    restore();
    fs::resize_file(target, cut);
    auto v = read_view(dir_, kView);
    EXPECT_FALSE(v) << "truncated to " << cut << " of " << size << " bytes was accepted";
    if (!v) ++refused;
    expect_handled(target, "truncated to " + std::to_string(cut));
  }
  EXPECT_EQ(refused, 7);
  for (uintmax_t k = 1; k <= 24; ++k) {
    restore();
    std::fstream f(target, std::ios::in | std::ios::out | std::ios::binary);
    const auto pos = static_cast<std::streamoff>((size * k) / 25);
    f.seekg(pos);
    char c = 0;
    f.get(c);
    f.seekp(pos);
    f.put(static_cast<char>(c ^ 0x5a));
    f.close();
    expect_handled(target, "byte " + std::to_string(pos) + " flipped");
  }
}

INSTANTIATE_TEST_SUITE_P(EveryFile, CorruptView,
                         ::testing::Values("rgb", "depth", "segmentation", "bbox", "metafile"));

}  // namespace
}  // namespace dfgap
