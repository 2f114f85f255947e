#pragma once
// Rolling-UNet's channel_roll (model/train/dfgap/rolling_unet.py) on NHWC: channel c is rolled
// circularly by sign * c along H or W, out[.., i, .., c] = x[.., (i - sign * c) mod n, .., c]
// with a non-negative modulo (torch's %). A pure gather: reference only, no XNNPACK operator does
// a per-channel shift; the graph may fuse it into the following linear's input indexing.
#include "common/result.h"
#include "model/engine/tensor.h"

namespace dfgap::engine::ops {

enum class RollAxis { kH, kW };

// input and output [N, H, W, C], distinct views.
Status channel_roll_ref(const Tensor& input, RollAxis axis, int sign, const Tensor& output);
// The same with each channel's shift stepped along the channels instead of a modulo per element,
// and the row offsets hoisted; checked against channel_roll_ref.
Status channel_roll(const Tensor& input, RollAxis axis, int sign, const Tensor& output);
// channel_roll's output rows [begin, end) of the N * H rows (a row: one (n, i)), so that rows
// can be split across threads; the input is read whole.
Status channel_roll_rows(const Tensor& input, RollAxis axis, int sign, const Tensor& output, int64_t begin,
                         int64_t end);

}  // namespace dfgap::engine::ops
