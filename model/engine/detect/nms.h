#pragma once
// Greedy non-maximum suppression with torchvision's semantics (ops.nms, ops.batched_nms) and
// the top-k selection the RPN makes before it, over caller-provided scratch.
//
// Order and ties. Candidates are visited by score, descending; equal scores by index,
// ascending (torchvision's nms kernel sorts stably, so the same). A candidate is suppressed by a
// kept one when their IoU is strictly greater than the threshold. torch.topk and the final
// torch.sort of batched_nms' per-group path order equal scores in an unspecified way; here they
// are ordered by index too, so keep lists agree with torchvision wherever no two candidates
// that reach the output tie in score. Scores must not be NaN.
#include <cstdint>
#include <span>

#include "model/engine/detect/box.h"

namespace dfgap::engine::detect {

// Scratch for n candidates: order and suppressed n entries each, shifted n boxes (only
// batched_nms' coordinate-offset path uses it).
struct NmsScratch {
  std::span<int32_t> order;
  std::span<uint8_t> suppressed;
  std::span<Box> shifted;
};

// torchvision.ops.nms: indices of the kept boxes by descending score, at most keep.size() of
// them (the first keep.size() of torchvision's list). Returns the count, or -1 when scratch is
// smaller than the input.
int nms(std::span<const Box> boxes, std::span<const float> scores, double iou_threshold,
        const NmsScratch& scratch, std::span<int32_t> keep);

// torchvision.ops.batched_nms: boxes of different groups (RPN levels, detection classes) never
// suppress each other. Like torchvision it offsets each group's boxes by group * (max
// coordinate + 1) and runs one nms when there are at most 1000 boxes, else runs nms per group
// on the raw boxes; the two differ only in float rounding (and, with negative coordinates, the
// offsets can let groups overlap: as there). groups are small non-negative integers.
int batched_nms(std::span<const Box> boxes, std::span<const float> scores,
                std::span<const int32_t> groups, double iou_threshold, const NmsScratch& scratch,
                std::span<int32_t> keep);

// The indices of the k highest scores (k = min(k, n)) in descending order, ties by index; index
// holds n entries of scratch, the first k of which are the result. Returns k.
int top_k(std::span<const float> scores, int k, std::span<int32_t> index);

}  // namespace dfgap::engine::detect
