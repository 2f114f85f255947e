// The committed fixture split is what dfgap-synth makes from its manifest: regenerating it gives
// the same bytes, so the generator is deterministic and the fixture is not stale.
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "common/json_fields.h"
#include "dataset/synth/generator.h"
#include "dataset/view.h"

namespace fs = std::filesystem;

namespace dfgap {
namespace {

fs::path fixture_dir() {
  const char* src = std::getenv("DFGAP_SOURCE_DIR");
  return fs::path(src ? src : ".") / "tests/fixtures/tiny";
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

TEST(Fixture, RegeneratesByteForByte) {
  auto manifest = json::read_file(fixture_dir() / "manifest.json");
  ASSERT_TRUE(manifest) << manifest.error().message;
  auto preset = synth::preset_config(manifest->value("camera_preset", std::string("gapartnet")));
  ASSERT_TRUE(preset) << preset.error().message;
  synth::SynthConfig cfg = *preset;
  cfg.width = (*manifest)["width"];
  cfg.height = (*manifest)["height"];
  cfg.min_part_pixels = (*manifest)["min_part_pixels"];
  const uint64_t seed = (*manifest)["seed"];
  const fs::path out = fs::temp_directory_path() / ("dfgap_fixture_" + std::to_string(::getpid()));
  fs::remove_all(out);
  int files = 0;
  for (const auto& spec : synth::default_splits(0, 0, 1)) {
    const auto& entry = (*manifest)["splits"][spec.name];
    ASSERT_TRUE(entry.is_object()) << spec.name;
    synth::SplitSpec s = spec;
    s.objects = entry["objects"];
    s.views_per_object = entry["views_per_object"];
    ASSERT_TRUE(synth::generate_split(out / spec.name, cfg, synth::plan_split(s, seed), 2));
    for (const auto& e : fs::recursive_directory_iterator(out / spec.name)) {
      if (!e.is_regular_file()) continue;
      const fs::path rel = fs::relative(e.path(), out);
      ASSERT_TRUE(fs::exists(fixture_dir() / rel)) << rel << " is missing from the fixture";
      EXPECT_EQ(slurp(e.path()), slurp(fixture_dir() / rel)) << rel << " differs";
      ++files;
    }
  }
  EXPECT_GT(files, 10);
  fs::remove_all(out);
}

TEST(Fixture, EveryViewReads) {
  for (const char* split : {"train", "val", "test-seen", "test-unseen"}) {
    auto names = list_views(fixture_dir() / split);
    ASSERT_TRUE(names) << names.error().message;
    ASSERT_FALSE(names->empty());
    for (const auto& n : *names) {
      auto v = read_view(fixture_dir() / split, n);
      ASSERT_TRUE(v) << v.error().message;
      EXPECT_FALSE(v->parts.empty()) << n;
      EXPECT_EQ(find_category(v->meta.category)->seen, std::string(split) != "test-unseen");
    }
  }
}

}  // namespace
}  // namespace dfgap
