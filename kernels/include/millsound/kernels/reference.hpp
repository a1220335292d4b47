#pragma once
// The plain, obviously-correct reference implementation of the engine's physics: array-of-structs particles,
// all O(N^2) pairs with minimum image, serial, every term always on, histories in std::map keyed by ids; every
// ball carries its material index (one-material configs: 0), and each contact takes the law of its pair.
// Same contact law function, same velocity Verlet order and wall geometry as Engine. Tests compare the fast
// kernels against it; it is far too slow for production.
#include <map>
#include <span>
#include <utility>
#include <vector>

#include "millsound/kernels/config.hpp"
#include "millsound/kernels/contact.hpp"
#include "millsound/kernels/types.hpp"

namespace millsound::kernels {

class ReferenceEngine {
 public:
  struct Particle {
    ParticleId id;
    Vec3 x, v, w, f, t;
    double radius, mass, inertia;
    int material;  // index into the particle materials (config.hpp ParticleInit::material)
  };

  /// Same config semantics as Engine (dt from dt_s or dt_rayleigh_fraction; guards and refusal not applied).
  ReferenceEngine(const EngineConfig& config, std::span<const ParticleInit> initial);
  void step(StepCount n = 1);
  void set_cylinder_angular_velocity(double omega_rad_s) { omega_ = omega_rad_s; }
  const std::vector<Particle>& particles() const { return particles_; }
  double time_s() const { return static_cast<double>(step_) * dt_; }
  double cylinder_angle_rad() const { return angle_; }
  double dt_s() const { return dt_; }

 private:
  using PairKey = std::pair<ParticleId, ParticleId>;
  using WallKey = std::pair<ParticleId, int>;
  void compute_forces(std::map<PairKey, Vec3>& pair_history, std::map<WallKey, Vec3>& wall_history);

  EngineConfig config_;
  std::vector<ContactLaw> pair_laws_;  // particle materials a, b at a * material_count + b (particle_pair_law)
  std::vector<ContactLaw> wall_laws_;  // particle material a against the walls
  int material_count_ = 1;
  std::vector<Particle> particles_;
  std::vector<PlaneWall> planes_;
  std::map<PairKey, Vec3> pair_history_;
  std::map<WallKey, Vec3> wall_history_;
  double dt_ = 0.0, angle_ = 0.0, omega_ = 0.0;
  StepCount step_ = 0;
};

}  // namespace millsound::kernels
