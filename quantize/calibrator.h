#pragma once
// Calibration of a float graph's convolutions and linear layers for int8: three passes over the
// calibration frames through the float graph, each layer seen at its own step
// (Graph::run_observed):
//   1. the range of every layer's input and output,
//   2. a histogram of each over that range, from which the chosen method (min-max, percentile,
//      MSE) picks each tensor's int8 quantization; the weights are then quantized per channel,
//   3. each layer alone in int8 (its float input quantized, the int8 reference kernel, the
//      output dequantized) against its float output: the layer's SQNR.
// A layer keeps float when its SQNR is below the threshold or its weights cannot be quantized
// (mixed precision); the report says which and why.
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "common/result.h"
#include "model/engine/graph/graph.h"
#include "model/engine/graph/layers.h"
#include "quantize/activation_observer.h"
#include "quantize/weight_quantization.h"

namespace dfgap::quantize {

struct LayerDecision {
  engine::graph::QuantizableLayer layer;
  ActivationQuantization input, output;
  QuantizedLayer weights;  // valid when quantizable
  bool quantizable = false;
  double sqnr_db = 0.0;    // the layer alone in int8 vs float, over pass 3's frames
  bool int8 = false;
  std::string reason;      // why it stays float (empty when int8)
};

class Calibrator {
 public:
  // graph: the float network, its layers recorded by Layers::quantizable; image: its input.
  Calibrator(const engine::graph::Graph& graph, engine::graph::TensorId image,
             std::vector<engine::graph::QuantizableLayer> layers, CalibrationOptions options);
  // A graph of several inputs (the pose stage's: camera image, part masks, classes, count):
  // each pass is given a Feed that writes one frame into the graph's input views.
  Calibrator(const engine::graph::Graph& graph, std::vector<engine::graph::QuantizableLayer> layers,
             CalibrationOptions options);
  using Feed = std::function<Status(const engine::graph::Graph&)>;

  // Each frame: the input tensor's values (NHWC floats, the graph's input shape).
  Status observe_ranges(std::span<const float> image);
  Status observe_histograms(std::span<const float> image);  // after every frame's range pass
  // After the histograms: chooses the activation quantization and quantizes the weights.
  void choose();
  Status measure_sqnr(std::span<const float> image);  // after choose()
  // The same passes with the frame written by `feed`.
  Status observe_ranges(const Feed& feed);
  Status observe_histograms(const Feed& feed);
  Status measure_sqnr(const Feed& feed);
  // Decides int8 or float per layer (after measure_sqnr); min_sqnr_db: the threshold.
  const std::vector<LayerDecision>& decide(double min_sqnr_db);

  size_t layers() const { return layers_.size(); }

 private:
  struct Layer {
    ActivationObserver input, output;
    double signal = 0.0, noise = 0.0;
  };
  // One place the graph computes a layer: a module called more than once (the RPN head, once
  // per pyramid level) has one site per call and one quantization for all of them.
  struct Site {
    size_t layer;
    engine::graph::QuantizableLayer call;
  };
  enum class Pass { kRange, kHistogram, kSqnr };
  Status run(Pass pass, const Feed& feed);
  Feed image_feed(std::span<const float> image) const;
  Status observe(Pass pass, const Site& site);

  const engine::graph::Graph& graph_;
  engine::graph::TensorId image_ = -1;
  CalibrationOptions options_;
  std::vector<LayerDecision> decisions_;
  std::vector<Layer> layers_;
  std::vector<Site> sites_;
  std::vector<std::vector<size_t>> at_step_;  // the sites each step computes
  bool histograms_begun_ = false;
};

}  // namespace dfgap::quantize
