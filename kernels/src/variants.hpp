#pragma once
// The single table mapping a scene's features to a compiled kernel variant.
//
// To add a feature: add a flag to Features (config.hpp) and Variant (variant.hpp), a bit below, and
// widen kVariantCount; variant_*.cpp instantiate every bit pattern (variant_4/5.cpp the materials ones). Every variant runs the HertzMindlin
// contact law (contact.hpp); a second law would be an evaluator of the same shape and a law bit here.
#include <string>

#include "engine_state.hpp"

namespace millsound::kernels {

inline constexpr int kVariantCount = 64;  // 6 feature bits (one particle material)
/// The per-particle-material variants (materials bit 64): polydisperse always (per-ball masses), so 32 of them,
/// for the rolling, tangential, damping, events and lifters bits; instantiated in variant_4/5.cpp.
inline constexpr int kMaterialsBit = 64;
inline constexpr int kMaterialsVariantCount = 32;

/// Bit pattern of a feature set: rolling 1, tangential 2, damping 4, polydisperse 8, events 16, lifters 32,
/// materials 64 (only with polydisperse).
constexpr int variant_bits(const Features& f) {
  return (f.rolling_friction ? 1 : 0) | (f.tangential_history ? 2 : 0) | (f.damping ? 4 : 0) |
         (f.polydisperse ? 8 : 0) | (f.wall_events ? 16 : 0) | (f.lifters ? 32 : 0) | (f.materials ? kMaterialsBit : 0);
}

/// Bit pattern of materials variant k (0 .. kMaterialsVariantCount - 1): bits 1-4 from k's low three bits, events
/// and lifters from k's bits 3 and 4, polydisperse and materials set.
constexpr int materials_variant_bits(int k) { return kMaterialsBit | 8 | (k & 7) | ((k >> 3) << 4); }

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
