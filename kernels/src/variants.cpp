// The one table from features to compiled variant (see variants.hpp).
#include "variants.hpp"

#include <array>
#include <utility>

namespace millsound::kernels {

namespace {
template <std::size_t... I>
std::array<VariantEntry, kVariantCount> make_table(std::index_sequence<I...>) {
  return {make_variant_entry<static_cast<int>(I)>()...};
}

template <std::size_t... I>
std::array<VariantEntry, kMaterialsVariantCount> make_materials_table(std::index_sequence<I...>) {
  return {make_variant_entry<materials_variant_bits(static_cast<int>(I))>()...};
}
}  // namespace

VariantEntry variant_for(const Features& f) {
  static const std::array<VariantEntry, kVariantCount> table = make_table(std::make_index_sequence<kVariantCount>{});
  if (!f.materials) return table[variant_bits(f)];
  static const std::array<VariantEntry, kMaterialsVariantCount> materials =
      make_materials_table(std::make_index_sequence<kMaterialsVariantCount>{});
  const int bits = variant_bits(f);
  return materials[(bits & 7) | (((bits >> 4) & 3) << 3)];  // the inverse of materials_variant_bits (poly implied)
}

std::string variant_name(const Features& f) {
  std::string name;
  auto add = [&](bool on, const char* what) {
    if (!name.empty()) name += ' ';
    name += on ? '+' : '-';
    name += what;
  };
  add(f.rolling_friction, "rolling");
  add(f.tangential_history, "tangential");
  add(f.damping, "damping");
  add(f.polydisperse, "polydisperse");
  add(f.wall_events, "events");
  add(f.lifters, "lifters");
  if (f.materials) name += " +materials";  // named only when on: the one-material names stay as they were
  return name;
}

}  // namespace millsound::kernels
