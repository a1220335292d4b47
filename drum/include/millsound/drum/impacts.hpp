#pragma once
// The impacts of a recording window (paper section 3.1) as numbers: the energy quantiles E50 and E80, counts and
// rates, the cumulative energy distribution (Fig. 3a). The impacts themselves are recorded from the engine's
// wall-contact events by drum/src/impact_recorder.hpp into an acoustics::ImpactList.
#include <vector>

#include "millsound/acoustics/impacts.hpp"
#include "millsound/drum/summary.hpp"

namespace millsound::drum {

/// The energy that a fraction q of the values lie below (linear interpolation between order statistics).
double quantile(std::vector<double> values, double q);

/// E50/E80, counts and rates over all onsets and over counted impacts; window_s is the recording time.
ImpactStatistics impact_statistics(const acoustics::ImpactList& impacts, double window_s);

/// Cumulative distribution of the counted (or all) impact energies at `points` evenly spaced fractions
/// (paper Fig. 3a); empty when there is no impact.
std::vector<EnergyQuantile> energy_distribution(const acoustics::ImpactList& impacts, bool counted_only, int points = 101);

}  // namespace millsound::drum
