// One stable time step for a soft ball on a stiff wall (issue 13): the scene's default dt, the engine's default
// dt, the reference engine's, kernels::stable_dt, the convergence study's Rayleigh time and the engine's dt
// refusal must all bound the step by the stiffer (wall) contact. Before, the engine's default and the
// reference engine used the particle material alone and picked a step 36x larger than the scene's (one the
// engine's own dt refusal then rejected: "dt_s = 4.98e-05 s is too large").
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "drum/src/adapters.hpp"
#include "millsound/drum/scene.hpp"
#include "millsound/kernels/engine.hpp"
#include "millsound/kernels/laws.hpp"
#include "millsound/kernels/reference.hpp"
#include "millsound/kernels/time_step.hpp"

namespace {

using namespace millsound;

/// A drum scene of soft balls (E = 1.5e8 Pa, the usual DEM softening) in a steel shell (E = 2e11 Pa); no dt_s.
drum::Scene soft_ball_stiff_wall() {
  return drum::parse_scene(R"(
[particles]
diameter_m = 0.0127
youngs_modulus_pa = 1.5e8
[wall]
youngs_modulus_pa = 2.0e11
poisson_ratio = 0.3
[drum]
diameter_m = 0.15
length_m = 0.0508
[time]
dt_rayleigh_fraction = 0.2
)",
                           "soft_ball_stiff_wall.toml");
}

/// One ball resting just above the shell bottom.
kernels::ParticleInit ball_at_the_bottom(const drum::Scene& s) {
  kernels::ParticleInit p;
  p.position_m = {0.0, -0.5 * s.drum.diameter_m + 0.5 * s.particles.diameter_m + 1e-4, 0.5 * s.drum.length_m};
  return p;
}

TEST(TimeStep, SoftBallOnStiffWallEveryPathPicksTheSameDt) {
  const drum::Scene s = soft_ball_stiff_wall();
  const double r = 0.5 * s.particles.diameter_m;
  kernels::EngineConfig c = drum::engine_config(s, false);
  // the wall is the stiffer contact: its Rayleigh time is the bound (36x shorter than the ball's)
  const double t_ball = kernels::rayleigh_time(r, c.particle_material), t_wall = kernels::rayleigh_time(r, c.wall_material);
  ASSERT_LT(t_wall, 0.1 * t_ball);
  const double dt = s.time.dt_s;  // the scene's default
  EXPECT_EQ(dt, 0.2 * t_wall);
  EXPECT_EQ(kernels::stable_dt(c, r), dt);
  EXPECT_EQ(drum::rayleigh_time(s) * s.time.dt_rayleigh_fraction, dt);  // the convergence study's step
  // the engine's default (dt_s = 0) and the reference engine's
  c.dt_s = 0.0;
  const kernels::ParticleInit ball = ball_at_the_bottom(s);
  EXPECT_EQ(kernels::Engine(c, {&ball, 1}).dt_s(), dt);
  EXPECT_EQ(kernels::ReferenceEngine(c, {&ball, 1}).dt_s(), dt);
  // the engine's refusal: 0.25 T_R of the wall contact is the limit, not 0.25 T_R of the ball
  c.dt_s = 0.25 * t_wall * (1.0 - 1e-9);
  EXPECT_NO_THROW(kernels::Engine(c, {&ball, 1}));
  c.dt_s = 0.25 * t_wall * (1.0 + 1e-9);
  EXPECT_THROW(kernels::Engine(c, {&ball, 1}), std::invalid_argument);
}

}  // namespace
