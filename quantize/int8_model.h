#pragma once
// The int8 model file made from the float one and the calibrator's decisions: every layer
// decided int8 stored as graph/int8_conv.h reads it (i8 weights per output channel in the
// file's OIHW order, i32 biases, the folded batch norm's tensors dropped, the activation
// quantization in config.int8.layers); everything else copied from the float file unchanged,
// bytes and dtype (f16 stays f16). config.int8 also records the calibration settings and each
// float layer with the reason it stayed float, so the file says how it was made.
#include <span>
#include <string>

#include <nlohmann/json.hpp>

#include "common/result.h"
#include "model/engine/model_file.h"
#include "quantize/calibrator.h"

namespace dfgap::quantize {

// name: meta.name of the new file; calibration: what config.int8.calibration records.
Result<std::string> make_int8_model(const engine::ModelFile& float_model, std::span<const LayerDecision> decisions,
                                    const nlohmann::json& calibration, const std::string& name);

}  // namespace dfgap::quantize
