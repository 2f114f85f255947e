// libFuzzer target for the model-file loader (deploy/fuzz.sh builds and runs it). Each input is
// opened twice: as it is, and with both checksums recomputed so that mutated bytes get past
// checks 5 and 13 and reach the JSON and tensor-table checks. A file that opens must give views
// that lie inside the mapping (every tensor's first and last byte is read; ASan checks it), and
// its weights must convert, with every rank-4 tensor taken as an OIHW conv weight.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <vector>

#include "common/crc32.h"
#include "common/little_endian.h"
#include "model/engine/model_file.h"
#include "model/engine/weight_block.h"

namespace {

volatile unsigned char sink;

void touch(const dfgap::engine::ModelFile& m) {
  for (const dfgap::engine::TensorEntry& e : m.entries()) {
    if (m.find(e.name) != &e) __builtin_trap();
    auto t = m.view(e);
    if (!t) continue;
    if (t->bytes() != e.size) __builtin_trap();
    if (e.size > 0) {
      const auto* p = static_cast<const unsigned char*>(t->data);
      sink = static_cast<unsigned char>(p[0] ^ p[e.size - 1]);
    }
    for (size_t c = 0; c < e.scales.size(); ++c) sink = static_cast<unsigned char>(e.scales[c] > 0);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::span<const std::byte> bytes(reinterpret_cast<const std::byte*>(data), size);
  if (auto m = dfgap::engine::ModelFile::open_bytes(bytes, "fuzz")) touch(*m);
  if (size < 64) return 0;
  std::vector<std::byte> fixed(bytes.begin(), bytes.end());
  dfgap::store_le32(&fixed[56], dfgap::crc32_of(std::span<const std::byte>(fixed).subspan(64)));
  dfgap::store_le32(&fixed[60], dfgap::crc32_of(std::span<const std::byte>(fixed).first(60)));
  auto m = dfgap::engine::ModelFile::open_bytes(fixed, "fuzz");
  if (!m) return 0;
  touch(*m);
  std::vector<std::string> convs;
  for (const dfgap::engine::TensorEntry& e : m->entries())
    if (e.shape.rank == 4) convs.push_back(e.name);
  auto block = dfgap::engine::WeightBlock::load(std::move(m).value(), convs);
  if (!block) return 0;
  for (const dfgap::engine::TensorEntry& e : block->file().entries()) {
    auto t = block->tensor(e.name);
    if (!t) __builtin_trap();
    if (t->bytes() > 0) sink = static_cast<const unsigned char*>(t->data)[t->bytes() - 1];
  }
  return 0;
}
