// The flow regime of a condition from its measured flow (rules and thresholds in regime.hpp).
#include "millsound/study/regime.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace millsound::study {

FlowRegime classify_regime(double froude, const FlowMeasures& m) {
  FlowRegime r;
  r.froude = froude;
  r.critical_speed_fraction = std::sqrt(std::max(froude, 0.0));  // Omega/Omega_c, Omega_c = sqrt(g/R)
  r.measures = m;
  const auto& wall = m.shell_layer_rotation_ratio;
  const double rr = wall ? std::clamp(*wall, 0.0, 1.0) : 1.0;  // a layer cannot be carried faster than its shell
  r.froude_bed = rr * rr * froude;                               // Fr of the wall layer's rotation, (r Omega)^2 R / g
  char buf[160];
  auto named = [&](const char* name, const char* fmt, double value, double threshold) {
    r.name = name;
    std::snprintf(buf, sizeof buf, fmt, value, threshold);
    r.reason = buf;
  };
  if (wall && *wall < kSlipShellLayerRatio)
    named("slipping", "wall layer turns at %.3g of the shell speed (< %.3g)", *wall, kSlipShellLayerRatio);
  else if (m.corotating_fraction && *m.corotating_fraction >= kCentrifugingCorotatingFraction)
    named("centrifuging", "%.3g of the balls turn with the shell (>= %.3g)", *m.corotating_fraction, kCentrifugingCorotatingFraction);
  else if (m.airborne_fraction && *m.airborne_fraction >= kCataractingAirborneFraction)
    named("cataracting", "%.3g of the balls in flight (>= %.3g)", *m.airborne_fraction, kCataractingAirborneFraction);
  else if (m.airborne_fraction && m.corotating_fraction) {
    if (r.froude_bed < kFroudeRollingCascading) named("rolling", "Fr_bed %.3g < %.3g, no flight", r.froude_bed, kFroudeRollingCascading);
    else named("cascading", "Fr_bed %.3g >= %.3g, no flight", r.froude_bed, kFroudeRollingCascading);
  } else {  // an older summary without the flight and co-rotation measures: Mellmann's Froude ranges on Fr_bed
    if (r.froude_bed < kFroudeRollingCascading) named("rolling", "Fr_bed %.3g < %.3g (Froude ranges only)", r.froude_bed, kFroudeRollingCascading);
    else if (r.froude_bed < kFroudeCascadingCataracting) named("cascading", "Fr_bed %.3g < %.3g (Froude ranges only)", r.froude_bed, kFroudeCascadingCataracting);
    else if (r.froude_bed < kFroudeCataractingCentrifuging) named("cataracting", "Fr_bed %.3g < %.3g (Froude ranges only)", r.froude_bed, kFroudeCataractingCentrifuging);
    else named("centrifuging", "Fr_bed %.3g >= %.3g (Froude ranges only)", r.froude_bed, kFroudeCataractingCentrifuging);
  }
  return r;
}

}  // namespace millsound::study
