#include "model/bench/stages.h"

#include <algorithm>

namespace dfgap::bench {
namespace {

bool starts_with_module(std::string_view name, std::string_view module) {
  return name.starts_with(module) && (name.size() == module.size() || name[module.size()] == '.');
}

}  // namespace

std::string stage_of(std::string_view name) {
  const size_t dot = name.find('.');
  if (dot == std::string_view::npos) return {};
  if (starts_with_module(name, "seg.backbone")) return "backbone";
  if (starts_with_module(name, "seg.mpm")) return "MPM";
  if (starts_with_module(name, "seg.fuse") || name.starts_with("seg.lateral") || name.starts_with("seg.down"))
    return "fuse + pyramid";
  if (starts_with_module(name, "seg.det.paste_masks")) return "part masks";
  if (starts_with_module(name, "seg.rpn") || starts_with_module(name, "seg.det") ||
      starts_with_module(name, "seg.roi_heads"))
    return "RPN + heads";
  if (starts_with_module(name, "pose.crop")) return "pose crop";
  if (starts_with_module(name, "pose.vit")) return "pose ViT";
  if (starts_with_module(name, "pose")) return "pose heads";
  const size_t second = name.find('.', dot + 1);
  return std::string(name.substr(0, second));
}

std::vector<Stage> group_stages(std::span<const std::string> step_names) {
  std::vector<std::string> of(step_names.size());
  for (size_t i = 0; i < step_names.size(); ++i) of[i] = stage_of(step_names[i]);
  // Leading operation-only steps take the first named stage; the rest take the one before them.
  const auto first_named = std::find_if(of.begin(), of.end(), [](const std::string& s) { return !s.empty(); });
  const std::string lead = first_named == of.end() ? std::string("graph") : *first_named;
  std::string current = lead;
  for (std::string& s : of) {
    if (s.empty())
      s = current;
    else
      current = s;
  }
  std::vector<Stage> stages;
  for (size_t i = 0; i < of.size(); ++i) {
    auto it = std::find_if(stages.begin(), stages.end(), [&](const Stage& s) { return s.name == of[i]; });
    if (it == stages.end()) {
      stages.push_back(Stage{of[i], {}});
      it = stages.end() - 1;
    }
    it->steps.push_back(i);
  }
  std::stable_sort(stages.begin(), stages.end(),
                   [](const Stage& a, const Stage& b) { return a.steps.back() < b.steps.back(); });
  return stages;
}

}  // namespace dfgap::bench
