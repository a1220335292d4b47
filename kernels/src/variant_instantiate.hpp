#pragma once
// Definition of make_variant_entry<Bits>; included only by the variant_*.cpp instantiation files.
#include "step_team.hpp"
#include "variants.hpp"

namespace millsound::kernels {

template <int Bits>
VariantEntry make_variant_entry() {
  using V = Variant<HertzMindlin, (Bits & 1) != 0, (Bits & 2) != 0, (Bits & 4) != 0, (Bits & 8) != 0, (Bits & 16) != 0,
                    (Bits & 32) != 0, (Bits & kMaterialsBit) != 0>;
  return {&run_steps<V>, &setup_forces<V>};
}

}  // namespace millsound::kernels

#define MILLSOUND_INSTANTIATE_VARIANT(B) template millsound::kernels::VariantEntry millsound::kernels::make_variant_entry<B>();
