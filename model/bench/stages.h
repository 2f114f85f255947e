#pragma once
// The benchmark's stages: the graph's steps grouped by the module their names start with, so the
// stages other builders add to the graph (the box and mask heads under "seg.det", the pose network
// under "pose") are reported as soon as they exist, without changing the benchmark.
#include <cstddef>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace dfgap::bench {

struct Stage {
  std::string name;
  std::vector<size_t> steps;  // indices into the graph's steps, in run order
};

// The stage a step named for a module belongs to: "backbone" (seg.backbone.*), "MPM" (seg.mpm.*),
// "fuse + pyramid" (seg.fuse, seg.lateral*, seg.down*), "RPN + heads" (seg.rpn, seg.det,
// seg.roi_heads), "part masks" (seg.det.paste_masks: the masks pasted at the view's size for the
// crop step, which no peer's graph does), "pose crop" (pose.crop), "pose ViT" (pose.vit.*),
// "pose heads" (every other pose.* step); any other "a.b..." name is its own stage "a.b". Empty
// for a step named for its operation only ("concat", "gelu": no dot).
std::string stage_of(std::string_view step_name);

// Stages in the order they finish (pose.inputs, the pose heads' first step, checks the count
// before the ViT runs). A step named for its operation only belongs to the stage of the step
// before it (it finishes that module's work: the pooling after the backbone, the concat after the
// mixture model), or, when it leads the graph, to the first named stage after it ("normalize"
// before the backbone).
std::vector<Stage> group_stages(std::span<const std::string> step_names);

}  // namespace dfgap::bench
