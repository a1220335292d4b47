#pragma once
// The flow regime of a finished condition, from its recording-window flow measures.
//
// Flow regime (classify_regime): named from what the recording window measured, in the order of Mellmann,
// "The transverse motion of solids in rotating cylinders - forms of motion and transition behavior", Powder
// Technol. 118 (2001) 251-270 (slipping, cascading and cataracting forms of motion):
//   slipping     the wall layer (balls within 1.5 d of the shell) turns at less than kSlipShellLayerRatio of
//                the shell speed: the smooth shell slides under the bed (Mellmann's sliding/surging);
//   centrifuging at least kCentrifugingCorotatingFraction of the balls turn with the shell (> Omega/2);
//   cataracting  at least kCataractingAirborneFraction of the balls are in flight above the bed
//                (drum::airborne_fraction: the curtain thrown off the shoulder);
//   rolling / cascading  the rest, split at Mellmann's Froude boundary (Table 1, the middle of his overlap,
//                Fr_bed = 10^-2.5) on the wall layer's Froude number Fr_bed = (r Omega)^2 R / g, r = the
//                wall-layer rotation ratio.
// The bed's mean rotation (angular momentum / moment of inertia) is reported but does not decide: in a
// cascading bed the layer running down the surface pulls it to 0.35-0.47 Omega although nothing slips.
// The airborne threshold was set against snapshots of the paper sweep (drum/study/report/paper_sweep): the curtain
// visible at FL 0.5 from 60 rpm is 1.2-2.5 % of the balls in single snapshots, the cascading S flows below
// it 0.1-0.6 %. Summaries without these measurements (written before them) fall back to Mellmann's Froude
// ranges on Fr_bed: cascading < 0.1 <= cataracting < 1 <= centrifuging.
#include <optional>
#include <string>

namespace millsound::study {

/// Thresholds of classify_regime (see the header comment).
inline constexpr double kSlipShellLayerRatio = 0.5;              // wall-layer / shell angular velocity
inline constexpr double kCentrifugingCorotatingFraction = 0.9;   // balls turning faster than Omega/2
inline constexpr double kCataractingAirborneFraction = 0.01;     // balls in flight above the bed
/// Mellmann (2001) regime boundaries in Froude number (see the header comment for the overlap rule).
inline constexpr double kFroudeRollingCascading = 3.1622776601683794e-3;  // 10^-2.5, middle of 1e-3..1e-2
inline constexpr double kFroudeCascadingCataracting = 0.1;
inline constexpr double kFroudeCataractingCentrifuging = 1.0;

/// Recording-window means a run summary reports on the flow (absent in summaries written before them).
struct FlowMeasures {
  std::optional<double> shell_layer_rotation_ratio;  ///< wall layer's angular velocity / Omega
  std::optional<double> corotating_fraction;         ///< balls turning faster than Omega/2
  std::optional<double> airborne_fraction;           ///< balls in flight above the bed
  std::optional<double> bed_rotation_ratio;          ///< bed angular momentum / (moment of inertia Omega); reported only
  std::optional<double> surface_angle_deg;           ///< dynamic angle of repose; reported only
};

/// The flow regime of one condition.
struct FlowRegime {
  double froude = 0.0;                       ///< shell: Omega^2 R / g
  double critical_speed_fraction = 0.0;      ///< Omega / Omega_c = sqrt(Fr)
  FlowMeasures measures;                     ///< what decided it
  double froude_bed = 0.0;                   ///< r^2 Fr with r the wall-layer ratio (= Fr when not measured)
  std::string name;                          ///< slipping | rolling | cascading | cataracting | centrifuging
  std::string reason;                        ///< the test that named it, e.g. "wall layer 0.36 < 0.5"
};

/// Regime from the shell's Froude number and the measured flow (rules and thresholds above).
FlowRegime classify_regime(double froude, const FlowMeasures& measures);

}  // namespace millsound::study
