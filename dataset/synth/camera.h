#pragma once
// The camera of one view under the configured preset, drawn from the view's generator.
#include <Eigen/Geometry>

#include "dataset/synth/config.h"
#include "dataset/synth/rng.h"
#include "dataset/view.h"

namespace dfgap::synth {

// `object_box` is the placed object's rest-pose box (world z up, its front facing -x).
CameraModel sample_camera(const SynthConfig& config, const Eigen::AlignedBox3d& object_box, Rng& rng);

}  // namespace dfgap::synth
