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
}  // namespace

VariantEntry variant_for(const Features& f) {
  static const std::array<VariantEntry, kVariantCount> table = make_table(std::make_index_sequence<kVariantCount>{});
  return table[variant_bits(f)];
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
  return name;
}

}  // namespace millsound::kernels
