#include "quantize/calibrator.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "model/engine/ops/quantized.h"

namespace dfgap::quantize {

namespace {

std::span<const float> floats(const engine::Tensor& t) {
  return {t.as<const float>(), static_cast<size_t>(t.shape.elements())};
}

// The live part of a batch view: its first `rows` rows (a linear's input flattened per row, as
// the graph's live-row layers read it).
engine::Tensor live(const engine::Tensor& t, int64_t rows, int64_t per_row) {
  engine::Tensor v = t;
  const int64_t total = t.shape.elements();
  v.shape = engine::Shape{rows, per_row > 0 ? per_row : (t.shape[0] > 0 ? total / t.shape[0] : 0)};
  return v;
}

}  // namespace

Calibrator::Calibrator(const engine::graph::Graph& graph, engine::graph::TensorId image,
                       std::vector<engine::graph::QuantizableLayer> layers, CalibrationOptions options)
    : Calibrator(graph, std::move(layers), options) {
  image_ = image;
}

Calibrator::Calibrator(const engine::graph::Graph& graph, std::vector<engine::graph::QuantizableLayer> layers,
                       CalibrationOptions options)
    : graph_(graph), options_(options), at_step_(graph.steps()) {
  for (engine::graph::QuantizableLayer& call : layers) {
    size_t index = decisions_.size();
    for (size_t i = 0; i < decisions_.size(); ++i)
      if (decisions_[i].layer.module == call.module) index = i;
    if (index == decisions_.size()) decisions_.push_back(LayerDecision{call, {}, {}, {}, false, 0.0, false, {}});
    if (call.step < at_step_.size()) at_step_[call.step].push_back(sites_.size());
    sites_.push_back(Site{index, std::move(call)});
  }
  layers_.resize(decisions_.size());
}

Calibrator::Feed Calibrator::image_feed(std::span<const float> image) const {
  return [this, image](const engine::graph::Graph& g) -> Status {
    if (image_ < 0) return Error{"this calibrator's graph takes a feed, not an image"};
    const engine::Tensor& in = g.tensor(image_);
    if (image.size() != static_cast<size_t>(in.shape.elements()))
      return Error{"a calibration frame has " + std::to_string(image.size()) + " values, the network's input " +
                   std::to_string(in.shape.elements())};
    std::memcpy(in.data, image.data(), image.size() * sizeof(float));
    return Status::Ok();
  };
}

Status Calibrator::run(Pass pass, const Feed& feed) {
  if (Status s = feed(graph_); !s) return s;
  return graph_.run_observed([&](size_t step) -> Status {
    for (size_t site : at_step_[step])
      if (Status s = observe(pass, sites_[site]); !s) return with_context(sites_[site].call.module, s.error());
    return Status::Ok();
  });
}

Status Calibrator::observe_ranges(std::span<const float> image) { return observe_ranges(image_feed(image)); }
Status Calibrator::observe_histograms(std::span<const float> image) { return observe_histograms(image_feed(image)); }
Status Calibrator::measure_sqnr(std::span<const float> image) { return measure_sqnr(image_feed(image)); }

Status Calibrator::observe_ranges(const Feed& feed) { return run(Pass::kRange, feed); }

Status Calibrator::observe_histograms(const Feed& feed) {
  if (!histograms_begun_) {
    for (Layer& l : layers_) {
      l.input.begin_histogram(options_.bins);
      l.output.begin_histogram(options_.bins);
    }
    histograms_begun_ = true;
  }
  return run(Pass::kHistogram, feed);
}

void Calibrator::choose() {
  for (size_t i = 0; i < layers_.size(); ++i) {
    LayerDecision& d = decisions_[i];
    d.input = layers_[i].input.choose(options_);
    d.output = layers_[i].output.choose(options_);
    const engine::Tensor& w = d.layer.weights;
    const std::span<const float> bias = d.layer.bias.data != nullptr ? floats(d.layer.bias) : std::span<const float>{};
    Result<QuantizedLayer> q = quantize_layer(floats(w), w.shape[0], bias, d.input, d.output, d.layer.module);
    if (q) {
      d.weights = std::move(*q);
      d.quantizable = true;
    } else {
      d.quantizable = false;
      d.reason = q.error().message;
    }
  }
}

Status Calibrator::measure_sqnr(const Feed& feed) { return run(Pass::kSqnr, feed); }

Status Calibrator::observe(Pass pass, const Site& site) {
  Layer& l = layers_[site.layer];
  const LayerDecision& d = decisions_[site.layer];
  engine::Tensor x = graph_.tensor(site.call.input);
  engine::Tensor y = graph_.tensor(site.call.output);
  // The live count is of the batch's first dimension; a linear over the last dim of a
  // [parts, tokens, in] batch (the pose stage's) has `tokens` rows per live part.
  const int64_t batch = x.shape[0];
  const int64_t live_batch =
      site.call.live_rows >= 0
          ? std::clamp<int64_t>(*graph_.tensor(site.call.live_rows).as<const int32_t>(), 0, batch)
          : batch;
  if (live_batch == 0) return Status::Ok();  // nothing live this frame
  const int64_t in_width = site.call.linear ? d.layer.weights.shape[1] : 0;
  if (site.call.linear) {  // over the last dim (or each row flattened, for the heads' layers)
    x = live(x, x.shape.elements() / in_width, in_width);
    y = live(y, y.shape.elements() / d.layer.weights.shape[0], d.layer.weights.shape[0]);
  }
  if (live_batch < batch) {
    const int64_t rows_per_item = x.shape[0] / std::max<int64_t>(batch, 1);
    x.shape[0] = live_batch * rows_per_item;
    y.shape[0] = live_batch * rows_per_item;
  }
  switch (pass) {
    case Pass::kRange:
      if (Status s = l.input.observe_range(floats(x)); !s) return with_context("input", s.error());
      return l.output.observe_range(floats(y));
    case Pass::kHistogram:
      l.input.observe_histogram(floats(x));
      l.output.observe_histogram(floats(y));
      return Status::Ok();
    case Pass::kSqnr:
      break;
  }
  if (!d.quantizable) return Status::Ok();
  // The layer alone in int8: what the int8 graph's quantize, conv and dequantize steps compute.
  std::vector<int8_t> xq(static_cast<size_t>(x.shape.elements())), yq(static_cast<size_t>(y.shape.elements()));
  for (size_t i = 0; i < xq.size(); ++i) xq[i] = quantize_value(x.as<const float>()[i], d.input);
  using engine::DType;
  using engine::Tensor;
  const Tensor xt{DType::kI8, x.shape, xq.data(), {d.input.scale, d.input.zero_point, nullptr, 0}};
  const Tensor yt{DType::kI8, y.shape, yq.data(), {d.output.scale, d.output.zero_point, nullptr, 0}};
  const Tensor wt{DType::kI8, d.layer.weights.shape, const_cast<int8_t*>(d.weights.weights.data()),
                  {1.0f, 0, d.weights.weight_scales.data(), 0}};
  const Tensor bt{DType::kI32, engine::Shape{d.layer.weights.shape[0]}, const_cast<int32_t*>(d.weights.bias.data()), {}};
  if (Status s = d.layer.linear ? engine::ops::linear_q8_ref(xt, wt, &bt, yt)
                                : engine::ops::conv2d_q8_ref(site.call.params, xt, wt, &bt, yt);
      !s)
    return s;
  const float* ref = y.as<const float>();
  for (size_t i = 0; i < yq.size(); ++i) {
    const double r = ref[i], e = r - dequantize_value(yq[i], d.output);
    l.signal += r * r;
    l.noise += e * e;
  }
  return Status::Ok();
}

const std::vector<LayerDecision>& Calibrator::decide(double min_sqnr_db) {
  for (size_t i = 0; i < layers_.size(); ++i) {
    LayerDecision& d = decisions_[i];
    const Layer& l = layers_[i];
    d.sqnr_db = l.noise == 0.0 ? (l.signal == 0.0 ? 0.0 : INFINITY) : 10.0 * std::log10(l.signal / l.noise);
    if (!d.quantizable) {
      d.int8 = false;
      continue;
    }
    if (l.input.count() == 0) {
      d.int8 = false;
      d.reason = "not reached by the calibration frames (no live rows: nothing detected, or no part cropped)";
      continue;
    }
    if (l.signal == 0.0) {
      // Always zero on the calibration frames: int8 represents it exactly.
      d.int8 = true;
      continue;
    }
    d.int8 = d.sqnr_db >= min_sqnr_db;
    if (!d.int8) {
      char buf[96];
      std::snprintf(buf, sizeof buf, "SQNR %.1f dB is below the %.1f dB threshold", d.sqnr_db, min_sqnr_db);
      d.reason = buf;
    }
  }
  return decisions_;
}

}  // namespace dfgap::quantize
