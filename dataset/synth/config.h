#pragma once
// What a benchmark is rendered with: the image, the camera preset and the object scale. Two
// presets share one generator: `gapartnet` (GAPartNet's camera sphere, objects normalised to its
// size, for the paper's tables) and `gripper` (a wrist camera in front of life-size objects).
#include <span>
#include <string_view>

#include "common/result.h"

namespace dfgap::synth {

enum class CameraPreset { kGapartnet, kGripper };

struct SynthConfig {
  CameraPreset preset = CameraPreset::kGapartnet;
  int width = 320;
  int height = 320;
  double fov_deg = 35.0;  // horizontal; fx = fy = (width / 2) / tan(fov / 2)
  // gapartnet: a sphere around the object, looking at its centre.
  double polar_min_deg = 30, polar_max_deg = 80;
  double azimuth_min_deg = 120, azimuth_max_deg = 240;
  double radius_min = 3.5, radius_max = 5.5;
  // gripper: from a point on the object's front face, 0.3-1.5 m out, within 45 deg of its normal.
  double front_distance_min = 0.3, front_distance_max = 1.5;
  double front_cone_deg = 45;
  double elevation_min_deg = -10, elevation_max_deg = 45;  // above the horizontal, positive up
  double aim_fraction = 0.35;  // the aim point is within this fraction of the face's half-size
  // Object size: life size (metric_scale) or rescaled to a random diagonal in metres.
  bool metric_scale = false;
  double diagonal_min = 1.5, diagonal_max = 2.2;
  int min_part_pixels = 10;  // smaller visible parts are labelled object body
  double noise_max = 3.0;    // sensor noise sigma, 8-bit levels
};

std::span<const std::string_view> preset_names();
std::string_view preset_name(CameraPreset preset);
// A preset's whole configuration at its native image size.
Result<SynthConfig> preset_config(std::string_view name);

}  // namespace dfgap::synth
