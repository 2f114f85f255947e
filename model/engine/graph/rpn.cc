#include "model/engine/graph/rpn.h"

#include <array>
#include <cmath>
#include <vector>

#include "model/engine/detect/anchors.h"
#include "model/engine/detect/proposals.h"

namespace dfgap::engine::graph {
namespace {

// seg_net.py's AnchorGenerator default, for model files that predate seg.anchor_ratios.
constexpr float kDefaultAspectRatios[] = {0.5f, 1.0f, 2.0f};
constexpr size_t kMaxAspectRatios = 8;
constexpr double kRpnNmsThreshold = 0.7;               // seg_net.py's nms_thresh
constexpr size_t kMaxLevels = 8;

struct Level {
  TensorId logits, deltas;
  const detect::Box* anchors;
  size_t count;
};

Result<int> config_int(const nlohmann::json& seg, const char* key) {
  if (!seg.contains(key) || !seg[key].is_number_integer() || seg[key].get<int64_t>() <= 0)
    return Error{std::string("config seg.") + key + ": needs a positive integer"};
  return seg[key].get<int>();
}

}  // namespace

Result<RpnOutputs> add_rpn(Layers& l, const nlohmann::json& seg, std::span<const TensorId> levels) {
  Result<int> size = config_int(seg, "image_size");
  if (!size) return size.error();
  Result<int> pre = config_int(seg, "rpn_pre_nms_test");
  if (!pre) return pre.error();
  Result<int> post = config_int(seg, "rpn_post_nms_test");
  if (!post) return post.error();
  const nlohmann::json& sizes = seg.contains("anchor_sizes") ? seg["anchor_sizes"] : nlohmann::json();
  if (!sizes.is_array() || sizes.size() != levels.size() || levels.size() > kMaxLevels)
    return Error{"config seg.anchor_sizes: needs one list per pyramid level (" + std::to_string(levels.size()) + ")"};
  std::vector<float> ratios(std::begin(kDefaultAspectRatios), std::end(kDefaultAspectRatios));
  if (seg.contains("anchor_ratios")) {
    const nlohmann::json& r = seg["anchor_ratios"];
    if (!r.is_array() || r.empty() || r.size() > kMaxAspectRatios)
      return Error{"config seg.anchor_ratios: needs 1 to " + std::to_string(kMaxAspectRatios) + " ratios"};
    ratios.clear();
    for (const nlohmann::json& v : r) {
      if (!v.is_number() || !(v.get<double>() > 0))
        return Error{"config seg.anchor_ratios: ratios must be positive numbers"};
      ratios.push_back(v.get<float>());
    }
  }
  const double scale = *size / 256.0;  // anchor_sizes are given for a 256 px input
  const std::string m = "seg.rpn.head";
  ops::Conv2dParams conv3;
  conv3.pad_top = conv3.pad_bottom = conv3.pad_left = conv3.pad_right = 1;
  conv3.relu = true;
  std::vector<Level> heads;
  size_t max_level = 0, candidates = 0;
  for (size_t i = 0; i < levels.size(); ++i) {
    const nlohmann::json& ls = sizes[i];
    if (!ls.is_array() || ls.empty() || ls.size() > 8)
      return Error{"config seg.anchor_sizes[" + std::to_string(i) + "]: needs 1 to 8 sizes"};
    std::vector<float> level_sizes;
    for (const nlohmann::json& v : ls) {
      if (!v.is_number()) return Error{"config seg.anchor_sizes: sizes must be numbers"};
      level_sizes.push_back(static_cast<float>(std::nearbyint(v.get<double>() * scale)));  // Python's round
    }
    Result<TensorId> t = l.conv(m + ".conv.0.0", "", levels[i], conv3);
    if (!t) return t.error();
    Result<TensorId> logits = l.conv(m + ".cls_logits", "", *t, {});
    if (!logits) return logits.error();
    Result<TensorId> deltas = l.conv(m + ".bbox_pred", "", *t, {});
    if (!deltas) return deltas.error();
    const Shape g = l.graph.shape(*logits);
    const size_t a = level_sizes.size() * ratios.size();
    if (static_cast<size_t>(g[3]) != a || static_cast<size_t>(l.graph.shape(*deltas)[3]) != 4 * a)
      return Error{m + ": " + std::to_string(a) + " anchors per location need as many logits and 4 x as many deltas"};
    const int gh = static_cast<int>(g[1]), gw = static_cast<int>(g[2]);
    std::array<detect::Box, 64> cell;
    if (detect::cell_anchors(level_sizes, ratios, std::span(cell).first(a)) != static_cast<int>(a))
      return Error{m + ": cell anchors"};
    const size_t n = static_cast<size_t>(gh) * static_cast<size_t>(gw) * a;
    // Constant for the model's life: laid out once in the graph's own storage.
    auto* anchors = reinterpret_cast<detect::Box*>(l.graph.weights(4 * n));
    if (detect::grid_anchors(std::span(cell).first(a), gh, gw, *size / gh, *size / gw, {anchors, n}) !=
        static_cast<int>(n))
      return Error{m + ": grid anchors"};
    heads.push_back({*logits, *deltas, anchors, n});
    max_level = std::max(max_level, n);
    candidates += std::min(n, static_cast<size_t>(*pre));
  }
  detect::ScratchCarver counter;
  (void)detect::RpnScratch::carve(counter, static_cast<int>(max_level), static_cast<int>(candidates));
  const size_t scratch_bytes = counter.used() + alignof(std::max_align_t);
  const TensorId scratch = l.graph.tensor("seg.rpn.scratch", Shape{static_cast<int64_t>(scratch_bytes)}, DType::kU8);
  RpnOutputs out{};
  out.boxes = l.graph.tensor("seg.rpn.proposals", Shape{*post, 4});
  out.scores = l.graph.tensor("seg.rpn.scores", Shape{*post});
  out.count = l.graph.tensor("seg.rpn.count", Shape{1}, DType::kI32);
  detect::RpnConfig cfg;
  cfg.pre_nms_top_n = *pre;
  cfg.post_nms_top_n = *post;
  cfg.nms_threshold = kRpnNmsThreshold;
  std::vector<TensorId> reads;
  for (const Level& h : heads) reads.insert(reads.end(), {h.logits, h.deltas});
  const RpnOutputs o = out;
  const float side = static_cast<float>(*size);
  const int max_level_i = static_cast<int>(max_level), candidates_i = static_cast<int>(candidates);
  l.graph.step("seg.rpn.proposals", reads, {scratch, o.boxes, o.scores, o.count},
               [=](std::span<const Tensor> v) -> Status {
                 std::array<detect::RpnLevel, kMaxLevels> lv;
                 for (size_t i = 0; i < heads.size(); ++i)
                   lv[i] = {{at(v, heads[i].logits).as<const float>(), heads[i].count},
                            {at(v, heads[i].deltas).as<const float>(), 4 * heads[i].count},
                            {heads[i].anchors, heads[i].count}};
                 detect::ScratchCarver carver({at(v, scratch).as<std::byte>(), at(v, scratch).bytes()});
                 const detect::RpnScratch s = detect::RpnScratch::carve(carver, max_level_i, candidates_i);
                 if (!carver.ok()) return Error{"RPN scratch smaller than planned"};
                 const Tensor& boxes = at(v, o.boxes);
                 const auto rows = static_cast<size_t>(boxes.shape[0]);
                 const int n = detect::rpn_proposals(std::span(lv).first(heads.size()), cfg, side, side, s,
                                                     {boxes.as<detect::Box>(), rows}, {at(v, o.scores).as<float>(), rows});
                 if (n < 0) return Error{"RPN scratch too small for the levels"};
                 *at(v, o.count).as<int32_t>() = n;
                 return Status::Ok();
               });
  return out;
}

}  // namespace dfgap::engine::graph
