#include "model/engine/detect/nms.h"

#include <algorithm>
#include <numeric>

namespace dfgap::engine::detect {

namespace {

// The stable descending order torchvision's nms kernel gets from scores.sort(stable=true):
// std::sort with the index as tie-break is the same order and needs no buffer, unlike
// std::stable_sort.
void sort_by_score(std::span<const float> scores, std::span<int32_t> order) {
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int32_t a, int32_t b) {
    const float sa = scores[static_cast<size_t>(a)], sb = scores[static_cast<size_t>(b)];
    return sa > sb || (sa == sb && a < b);
  });
}

// nms_kernel.cpp's loop: areas and IoU in float, the threshold compared in double.
// same_group_only: the per-group path, where comparing only equal groups over one score order
// gives each group's own nms and the merged list sorted by score at once.
int greedy(std::span<const Box> boxes, std::span<const float> scores,
           std::span<const int32_t> groups, double iou_threshold, const NmsScratch& s,
           std::span<int32_t> keep) {
  const size_t n = boxes.size();
  std::span<int32_t> order = s.order.first(n);
  sort_by_score(scores, order);
  std::fill_n(s.suppressed.begin(), n, uint8_t{0});
  int kept = 0;
  for (size_t oi = 0; oi < n && static_cast<size_t>(kept) < keep.size(); ++oi) {
    const auto i = static_cast<size_t>(order[oi]);
    if (s.suppressed[i]) continue;
    keep[static_cast<size_t>(kept++)] = static_cast<int32_t>(i);
    const Box& a = boxes[i];
    const float area_a = box_area(a);
    for (size_t oj = oi + 1; oj < n; ++oj) {
      const auto j = static_cast<size_t>(order[oj]);
      if (s.suppressed[j]) continue;
      if (!groups.empty() && groups[i] != groups[j]) continue;
      const Box& b = boxes[j];
      const float w = std::max(0.0f, std::min(a.x2, b.x2) - std::max(a.x1, b.x1));
      const float h = std::max(0.0f, std::min(a.y2, b.y2) - std::max(a.y1, b.y1));
      const float inter = w * h;
      const float iou = inter / (area_a + box_area(b) - inter);
      if (iou > iou_threshold) s.suppressed[j] = 1;
    }
  }
  return kept;
}

bool fits(const NmsScratch& s, size_t n) { return s.order.size() >= n && s.suppressed.size() >= n; }

}  // namespace

int nms(std::span<const Box> boxes, std::span<const float> scores, double iou_threshold,
        const NmsScratch& scratch, std::span<int32_t> keep) {
  if (!fits(scratch, boxes.size()) || scores.size() < boxes.size()) return -1;
  return greedy(boxes, scores.first(boxes.size()), {}, iou_threshold, scratch, keep);
}

int batched_nms(std::span<const Box> boxes, std::span<const float> scores,
                std::span<const int32_t> groups, double iou_threshold, const NmsScratch& scratch,
                std::span<int32_t> keep) {
  const size_t n = boxes.size();
  if (!fits(scratch, n) || scores.size() < n || groups.size() < n) return -1;
  if (n == 0) return 0;
  scores = scores.first(n);
  groups = groups.first(n);
  // batched_nms: boxes.numel() > 4000 takes _batched_nms_vanilla on the CPU
  if (4 * n > 4000) return greedy(boxes, scores, groups, iou_threshold, scratch, keep);
  if (scratch.shifted.size() < n) return -1;
  float max_coordinate = boxes[0].x1;
  for (const Box& b : boxes) max_coordinate = std::max({max_coordinate, b.x1, b.y1, b.x2, b.y2});
  for (size_t i = 0; i < n; ++i) {
    const float offset = static_cast<float>(groups[i]) * (max_coordinate + 1.0f);
    const Box& b = boxes[i];
    scratch.shifted[i] = Box{b.x1 + offset, b.y1 + offset, b.x2 + offset, b.y2 + offset};
  }
  return greedy(scratch.shifted.first(n), scores, {}, iou_threshold, scratch, keep);
}

int top_k(std::span<const float> scores, int k, std::span<int32_t> index) {
  const size_t n = scores.size();
  if (index.size() < n) return 0;
  const auto kk = static_cast<size_t>(std::clamp(k, 0, static_cast<int>(n)));
  std::span<int32_t> idx = index.first(n);
  std::iota(idx.begin(), idx.end(), 0);
  std::partial_sort(idx.begin(), idx.begin() + static_cast<ptrdiff_t>(kk), idx.end(),
                    [&](int32_t a, int32_t b) {
                      const float sa = scores[static_cast<size_t>(a)];
                      const float sb = scores[static_cast<size_t>(b)];
                      return sa > sb || (sa == sb && a < b);
                    });
  return static_cast<int>(kk);
}

}  // namespace dfgap::engine::detect
