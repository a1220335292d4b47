#pragma once
// Impact recording (paper section 3.1; private to drum/src): an impact is the onset of a new particle–wall contact.
//
// Rule: the kernels report a wall-contact onset when a particle touches a wall it was not touching in the
// previous step (a contact that persists — a ball resting or rolling on the shell — makes no onset). Every
// onset becomes a row of the ImpactList; it is `counted` when its normal approach speed v_n reaches the scene's
// impacts.min_normal_velocity_mps. When the contact ends, the row gets its peak normal force and duration.
// The recorder only exists during the recording window, and the engine only collects events then.
#include <cstdint>
#include <unordered_map>

#include <nlohmann/json.hpp>

#include "millsound/acoustics/impacts.hpp"
#include "millsound/kernels/engine.hpp"

namespace millsound::drum {

/// Collects the engine's wall-contact onset/end events into an ImpactList.
class ImpactRecorder {
 public:
  /// threshold: counted when v_n ≥ it; axial_length_m: periodic length (axial position wrapped into [0, L)),
  /// 0 = plate scene (no shell: theta from atan2 in the lab, axial = z).
  ImpactRecorder(double threshold_mps, double axial_length_m);

  /// Reads the events of the engine's last step() call. The drum angle at an onset time t is
  /// engine.cylinder_angle_rad() − Ω (t_now − t), exact for a constant Ω within the call.
  void observe(const kernels::Engine& engine);

  const acoustics::ImpactList& impacts() const { return list_; }
  double threshold_mps() const { return threshold_mps_; }

  void save(nlohmann::json& out) const;
  void load(const nlohmann::json& in);

 private:
  double threshold_mps_;
  double axial_length_m_;
  acoustics::ImpactList list_;
  std::unordered_map<std::uint64_t, std::size_t> open_;  ///< (particle << 16 | wall) -> row awaiting its end
};

}  // namespace millsound::drum
