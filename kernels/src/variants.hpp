#pragma once
// The single table mapping a scene's features to a compiled kernel variant.
//
// To add a feature: add a flag to Features (config.hpp) and Variant (variant.hpp), a bit below, and
// widen kVariantCount; variant_*.cpp instantiate every bit pattern. Every variant runs the HertzMindlin
// contact law (contact.hpp); a second law would be an evaluator of the same shape and a law bit here.
#include <string>

#include "engine_state.hpp"

namespace millsound::kernels {

inline constexpr int kVariantCount = 64;  // 6 feature bits

/// Bit pattern of a feature set: rolling 1, tangential 2, damping 4, polydisperse 8, events 16, lifters 32.
constexpr int variant_bits(const Features& f) {
  return (f.rolling_friction ? 1 : 0) | (f.tangential_history ? 2 : 0) | (f.damping ? 4 : 0) |
         (f.polydisperse ? 8 : 0) | (f.wall_events ? 16 : 0) | (f.lifters ? 32 : 0);
}

struct VariantEntry {
  StepFunction step;
  SetupFunction setup;
};

/// The instantiation for bit pattern Bits (defined in variant_instantiate.hpp, instantiated in variant_*.cpp).
template <int Bits>
VariantEntry make_variant_entry();

/// THE table: features -> instantiation.
VariantEntry variant_for(const Features& f);
std::string variant_name(const Features& f);

}  // namespace millsound::kernels
