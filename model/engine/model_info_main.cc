// dfgap-model-info: opens a model file with every load-time check (docs/engine.md), converts its
// weights as the engine will, and prints the header, the tensor table and the weight block's
// sizes with the time each step took. Exit status 0, or 2 with the reader's one-line message.
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include "model/engine/model_file.h"
#include "model/engine/weight_block.h"

namespace {

constexpr int kBadInput = 2;

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Check a DFGAP model file and print its tensors and weight block (docs/engine.md)."};
  std::string path;
  std::vector<std::string> convs;
  bool table = false, all_convs = false;
  app.add_option("file", path, "The model file")->required();
  app.add_flag("--table", table, "Print every tensor");
  app.add_option("--conv", convs, "A Conv2d weight to store as OHWI (repeat)");
  app.add_flag("--all-rank4-convs", all_convs, "Take every rank-4 tensor as a Conv2d weight");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : kBadInput;
  }
  const auto t0 = std::chrono::steady_clock::now();
  auto file = dfgap::engine::ModelFile::open(path);
  if (!file) {
    std::cerr << "dfgap-model-info: error: " << file.error().message << "\n";
    return kBadInput;
  }
  const double open_ms = ms_since(t0);
  const auto& h = file->header();
  std::printf("file      %s (%zu bytes), version %u, flags 0x%x, %u tensors\n", path.c_str(), file->file_size(),
              h.version, h.flags, h.tensor_count);
  std::printf("model     '%s', stages", file->meta().value("name", "").c_str());
  for (const std::string& s : file->stages()) std::printf(" %s", s.c_str());
  std::printf("\n");
  if (table) {
    for (const auto& e : file->entries()) {
      std::string shape;
      for (int k = 0; k < e.shape.rank; ++k) shape += (k > 0 ? "x" : "") + std::to_string(e.shape[k]);
      std::printf("  %-60s %-4s %-20s %10llu", e.name.c_str(), e.dtype_name.c_str(), shape.c_str(),
                  static_cast<unsigned long long>(e.size));
      if (e.quantized) std::printf("  quant axis %d (%zu scales)", e.quant_axis, e.scales.size());
      std::printf("\n");
    }
  }
  if (all_convs)
    for (const auto& e : file->entries())
      if (e.shape.rank == 4) convs.push_back(e.name);
  const auto t1 = std::chrono::steady_clock::now();
  auto weights = dfgap::engine::WeightBlock::load(std::move(file).value(), convs);
  if (!weights) {
    std::cerr << "dfgap-model-info: error: " << weights.error().message << "\n";
    return kBadInput;
  }
  const double convert_ms = ms_since(t1);
  std::printf("weights   %zu bytes read in place from the mapping, %zu bytes converted (f16 to f32, %zu conv "
              "weights to OHWI)\n",
              weights->mapped_bytes(), weights->owned_bytes(), convs.size());
  std::printf("time      open and check %.1f ms, convert %.1f ms\n", open_ms, convert_ms);
  return 0;
}
