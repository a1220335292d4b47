#pragma once
// "Did you mean ...?" for mistyped names (scene keys, sections, subcommands): the one edit-distance helper.
#include <cstddef>
#include <string>
#include <vector>

namespace millsound::drum {

/// Optimal string alignment distance (Levenshtein plus the swap of two neighbours: "rmp" -> "rpm" is 1),
/// compared case-insensitively.
std::size_t edit_distance(const std::string& a, const std::string& b);

/// The candidate closest to `typed` when it is close enough to be a typo (distance <= max(1, length / 3)),
/// ties to the first; empty when none is.
std::string closest_match(const std::string& typed, const std::vector<std::string>& candidates);

/// " (did you mean `<prefix><match>`?)" for the closest candidate, or "" when none is close.
std::string did_you_mean(const std::string& typed, const std::vector<std::string>& candidates, const std::string& prefix = "");

}  // namespace millsound::drum
