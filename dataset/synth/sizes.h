#pragma once
// Life-size extents of each category's objects as built, measured over many draws: the size
// table of docs/dataset.md comes from here, and a test holds the categories to real proportions.
#include <array>
#include <string>
#include <vector>

#include <cstdint>

namespace dfgap::synth {

struct Spread {
  double min = 0, median = 0, max = 0;
};

struct CategorySizes {
  std::string category;
  Spread width, depth, height, diagonal;  // metres; width along y, depth along x (front to back), height z
};

// Objects are drawn as the generator draws them (object seed i of `seed`), rest pose.
std::vector<CategorySizes> measure_sizes(int objects_per_category, uint64_t seed);

}  // namespace dfgap::synth
