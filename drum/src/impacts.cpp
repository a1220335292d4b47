// Impact recording from the engine's wall-contact events, and the impact-energy statistics (E50, E80).
#include "millsound/drum/impacts.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "impact_recorder.hpp"
#include "millsound/acoustics/config.hpp"
#include "millsound/acoustics/model.hpp"

namespace millsound::drum {

ImpactRecorder::ImpactRecorder(double threshold_mps, double axial_length_m)
    : threshold_mps_(threshold_mps), axial_length_m_(axial_length_m) {}

namespace {
std::uint64_t contact_key(kernels::ParticleId p, kernels::WallIndex w) { return (std::uint64_t{p} << 16) | w; }
}  // namespace

void ImpactRecorder::observe(const kernels::Engine& engine) {
  const auto& onsets = engine.wall_contact_onsets();
  const auto& ends = engine.wall_contact_ends();
  if (onsets.empty() && ends.empty()) return;
  const kernels::ParticleView pv = engine.particles();
  const double t_now = engine.time_s();
  const double omega = engine.cylinder_angular_velocity();
  const double angle_now = engine.cylinder_angle_rad();
  for (const auto& o : onsets) {
    acoustics::Impact im;
    im.t_s = o.t_onset_s;
    im.particle = o.particle;
    im.x_m = o.contact_point_m.x;
    im.y_m = o.contact_point_m.y;
    im.z_m = o.contact_point_m.z;
    const double drum_angle = acoustics::drum_angle(o.t_onset_s, omega, angle_now, t_now);
    im.theta_rad = acoustics::wrap_angle_half_open(std::atan2(im.y_m, im.x_m) - drum_angle);
    im.axial_m = axial_length_m_ > 0.0 ? im.z_m - axial_length_m_ * std::floor(im.z_m / axial_length_m_) : im.z_m;
    im.vn_mps = o.normal_speed_m_s;
    im.vt_mps = o.tangential_speed_m_s;
    const kernels::ParticleIndex i = engine.index_of(o.particle);
    const double mass = i == kernels::kInvalidIndex ? pv.mono_mass_kg : pv.mass(i);
    im.energy_J = acoustics::impact_energy(mass, im.vn_mps);  // E = ½ m v_n² (paper section 3.1)
    im.counted = im.vn_mps >= threshold_mps_ ? 1 : 0;
    open_[contact_key(o.particle, o.wall)] = list_.size();
    list_.push_back(im);
  }
  for (const auto& e : ends) {
    const auto it = open_.find(contact_key(e.particle, e.wall));
    if (it == open_.end()) continue;  // the contact began before the recording window
    list_.peak_force_N[it->second] = e.peak_normal_force_n;
    list_.duration_s[it->second] = e.duration_s;
    open_.erase(it);
  }
}

void ImpactRecorder::save(nlohmann::json& out) const {
  const auto& l = list_;
  out = {{"t_s", l.t_s}, {"particle", l.particle}, {"x_m", l.x_m}, {"y_m", l.y_m}, {"z_m", l.z_m},
         {"theta_rad", l.theta_rad}, {"axial_m", l.axial_m}, {"vn_mps", l.vn_mps}, {"vt_mps", l.vt_mps},
         {"energy_J", l.energy_J}, {"peak_force_N", l.peak_force_N}, {"duration_s", l.duration_s},
         {"counted", l.counted}};
  std::vector<std::pair<std::uint64_t, std::size_t>> open(open_.begin(), open_.end());
  std::sort(open.begin(), open.end());
  out["open"] = open;
}

void ImpactRecorder::load(const nlohmann::json& in) {
  auto& l = list_;
  in.at("t_s").get_to(l.t_s);
  in.at("particle").get_to(l.particle);
  in.at("x_m").get_to(l.x_m);
  in.at("y_m").get_to(l.y_m);
  in.at("z_m").get_to(l.z_m);
  in.at("theta_rad").get_to(l.theta_rad);
  in.at("axial_m").get_to(l.axial_m);
  in.at("vn_mps").get_to(l.vn_mps);
  in.at("vt_mps").get_to(l.vt_mps);
  in.at("energy_J").get_to(l.energy_J);
  in.at("peak_force_N").get_to(l.peak_force_N);
  in.at("duration_s").get_to(l.duration_s);
  in.at("counted").get_to(l.counted);
  open_.clear();
  for (const auto& p : in.at("open")) open_[p.at(0).get<std::uint64_t>()] = p.at(1).get<std::size_t>();
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

ImpactStatistics impact_statistics(const acoustics::ImpactList& l, double window_s) {
  std::vector<double> all(l.energy_J), counted, vn_all(l.vn_mps);
  for (std::size_t i = 0; i < l.size(); ++i)
    if (l.counted[i]) counted.push_back(l.energy_J[i]);
  const double rate = window_s > 0.0 ? 1.0 / window_s : 0.0;
  ImpactStatistics s;
  s.onsets = l.size();
  s.impacts = counted.size();
  s.onsets_per_s = static_cast<double>(l.size()) * rate;
  s.impacts_per_s = static_cast<double>(counted.size()) * rate;
  s.e50_J = quantile(counted, 0.5);
  s.e80_J = quantile(counted, 0.8);
  s.e50_all_J = quantile(all, 0.5);
  s.e80_all_J = quantile(all, 0.8);
  s.median_vn_all_mps = quantile(vn_all, 0.5);
  return s;
}

std::vector<EnergyQuantile> energy_distribution(const acoustics::ImpactList& l, bool counted_only, int points) {
  std::vector<double> e;
  for (std::size_t i = 0; i < l.size(); ++i)
    if (!counted_only || l.counted[i]) e.push_back(l.energy_J[i]);
  std::vector<EnergyQuantile> out;
  if (e.empty()) return out;
  std::sort(e.begin(), e.end());
  for (int k = 0; k < points; ++k) {
    const double f = points > 1 ? static_cast<double>(k) / (points - 1) : 1.0;
    const double pos = f * static_cast<double>(e.size() - 1);
    const auto lo = static_cast<std::size_t>(std::floor(pos));
    const std::size_t hi = std::min(lo + 1, e.size() - 1);
    out.push_back({e[lo] + (pos - static_cast<double>(lo)) * (e[hi] - e[lo]), f});
  }
  return out;
}

}  // namespace millsound::drum
