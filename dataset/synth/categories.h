#pragma once
// Parametric object categories modelled on GAPartNet's: random proportions, layouts, part
// counts and materials for each draw. Every category yields at least one GAPart.
#include <span>
#include <string_view>

#include "common/result.h"
#include "dataset/synth/articulation.h"

namespace dfgap::synth {

// The categories dfgap-synth can build (the `generated` ones of dataset/gapart.h).
std::span<const std::string_view> buildable_categories();
Result<ArticulatedObject> build_object(std::string_view category, Rng& rng);

}  // namespace dfgap::synth
