#include "quantize/int8_model.h"

#include <cmath>
#include <cstring>
#include <set>

#include "quantize/model_writer.h"

namespace dfgap::quantize {

namespace {

using engine::DType;

nlohmann::json activation_json(ActivationQuantization q) {
  return {{"scale", static_cast<double>(q.scale)}, {"zero_point", q.zero_point}};
}

// The SQNR as JSON can hold it (no infinity), to 0.01 dB.
nlohmann::json sqnr_json(double db) {
  if (!std::isfinite(db)) return db > 0 ? nlohmann::json("inf") : nlohmann::json("-inf");
  return std::round(db * 100.0) / 100.0;
}

// [O, KH, KW, I] -> [O, I, KH, KW]: the file keeps PyTorch's layout (the WeightBlock converts).
std::vector<std::byte> ohwi_to_oihw(const std::vector<int8_t>& w, const engine::Shape& ohwi) {
  const int64_t o = ohwi[0], kh = ohwi[1], kw = ohwi[2], in = ohwi[3];
  std::vector<std::byte> out(w.size());
  for (int64_t a = 0; a < o; ++a)
    for (int64_t y = 0; y < kh; ++y)
      for (int64_t x = 0; x < kw; ++x)
        for (int64_t c = 0; c < in; ++c)
          out[static_cast<size_t>(((a * in + c) * kh + y) * kw + x)] =
              static_cast<std::byte>(w[static_cast<size_t>(((a * kh + y) * kw + x) * in + c)]);
  return out;
}

}  // namespace

Result<std::string> make_int8_model(const engine::ModelFile& float_model, std::span<const LayerDecision> decisions,
                                    const nlohmann::json& calibration, const std::string& name) {
  std::set<std::string> replaced;
  nlohmann::json layers = nlohmann::json::object(), float_layers = nlohmann::json::object();
  std::vector<TensorToWrite> tensors;
  for (const LayerDecision& d : decisions) {
    const std::string& m = d.layer.module;
    if (!d.int8) {
      float_layers[m] = {{"reason", d.reason}, {"sqnr_db", sqnr_json(d.sqnr_db)}};
      continue;
    }
    if (float_model.find(m + ".weight") == nullptr) return Error{m + ".weight is not in " + float_model.path()};
    replaced.insert(m + ".weight");
    replaced.insert(m + ".bias");
    if (!d.layer.batch_norm.empty())
      for (const char* s : {".weight", ".bias", ".running_mean", ".running_var", ".num_batches_tracked"})
        replaced.insert(d.layer.batch_norm + s);
    const engine::Shape& ws = d.layer.weights.shape;
    TensorToWrite w{m + ".weight", DType::kI8, ws, {}, true, 0, d.weights.weight_scales,
                    std::vector<int32_t>(d.weights.weight_scales.size(), 0)};
    if (d.layer.linear) {
      // back to the file's column order where the graph reordered them (fc6)
      const std::vector<int32_t>& cols = d.layer.columns_from_file;
      const int64_t in = ws[1];
      w.bytes.resize(d.weights.weights.size());
      for (int64_t o = 0; o < ws[0]; ++o)
        for (int64_t j = 0; j < in; ++j)
          w.bytes[static_cast<size_t>(o * in + (cols.empty() ? j : cols[static_cast<size_t>(j)]))] =
              static_cast<std::byte>(d.weights.weights[static_cast<size_t>(o * in + j)]);
    } else {
      w.shape = engine::Shape{ws[0], ws[3], ws[1], ws[2]};
      w.bytes = ohwi_to_oihw(d.weights.weights, ws);
    }
    TensorToWrite b{m + ".bias", DType::kI32, engine::Shape{ws[0]}, {}, true, 0, {}, w.zero_points};
    b.bytes.resize(d.weights.bias.size() * sizeof(int32_t));
    std::memcpy(b.bytes.data(), d.weights.bias.data(), b.bytes.size());
    for (float s : d.weights.weight_scales) b.scales.push_back(d.input.scale * s);
    tensors.push_back(std::move(w));
    tensors.push_back(std::move(b));
    layers[m] = {{"input", activation_json(d.input)}, {"output", activation_json(d.output)},
                 {"sqnr_db", sqnr_json(d.sqnr_db)}};
  }
  for (const engine::TensorEntry& e : float_model.entries()) {
    if (replaced.count(e.name)) continue;
    TensorToWrite t{e.name, e.dtype, e.shape, {}, e.quantized, e.quant_axis, e.scales, e.zero_points};
    t.bytes.assign(float_model.data(e), float_model.data(e) + e.size);
    tensors.push_back(std::move(t));
  }
  nlohmann::json config = float_model.config();
  config["int8"] = {{"calibration", calibration}, {"layers", std::move(layers)}, {"float_layers", std::move(float_layers)}};
  nlohmann::json meta = float_model.meta();
  meta["name"] = name;
  meta["producer"] = "dfgap-quantize";
  meta["producer_version"] = "1.0";
  char crc[16];
  std::snprintf(crc, sizeof crc, "%08x", float_model.header().checksum);
  meta["quantized_from"] = {{"name", float_model.meta().value("name", "")}, {"checksum", crc}};
  return serialize_model(config, meta, std::move(tensors));
}

}  // namespace dfgap::quantize
