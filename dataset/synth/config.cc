#include "dataset/synth/config.h"

#include <array>
#include <string>

namespace dfgap::synth {
namespace {

constexpr std::array<std::string_view, 2> kPresetNames = {"gapartnet", "gripper"};

}  // namespace

std::span<const std::string_view> preset_names() { return kPresetNames; }

std::string_view preset_name(CameraPreset preset) { return kPresetNames[static_cast<size_t>(preset)]; }

Result<SynthConfig> preset_config(std::string_view name) {
  SynthConfig c;
  if (name == "gapartnet") return c;
  if (name == "gripper") {
    // A wrist camera (RGB of the RealSense D435 / D405 class): 640x480, about 65 deg across.
    c.preset = CameraPreset::kGripper;
    c.width = 640;
    c.height = 480;
    c.fov_deg = 65.0;
    c.metric_scale = true;
    return c;
  }
  return Error{"no camera preset '" + std::string(name) + "' (gapartnet, gripper)"};
}

}  // namespace dfgap::synth
