// Engine::set_record_wall_events: switching the wall-event variant at a step boundary keeps the physics
// bitwise, reports every contact that begins after the switch exactly as a run with events on throughout,
// never reports the end of a contact that was in progress at the switch, and survives checkpoints.
#include <gtest/gtest.h>

#include <map>
#include <numbers>
#include <sstream>
#include <vector>

#include "millsound/kernels/engine.hpp"
#include "scenes.hpp"

using namespace millsound::kernels;
using millsound::kernels::test::drum_config;
using millsound::kernels::test::drum_lattice;

namespace {

/// Drum with lifters (45 rpm) so shell, lifter-bar and ball contacts all occur.
EngineConfig lifter_drum(bool events) {
  EngineConfig c = drum_config(4.71);
  c.cylinder->lifters = {6, 0.02, 0.015, 0.3};
  c.record_wall_events = events;
  return c;
}

std::vector<double> positions(const Engine& e) {
  std::vector<double> out;
  const ParticleView v = e.particles();
  for (ParticleId id = 0; id < v.size(); ++id) {
    const ParticleIndex i = e.index_of(id);
    for (double q : {v.x[i], v.y[i], v.z[i], v.vx[i], v.vy[i], v.vz[i], v.wx[i], v.wy[i], v.wz[i]}) out.push_back(q);
  }
  return out;
}

std::uint64_t key(ParticleId p, WallIndex w) { return (std::uint64_t{p} << 16) | w; }

struct Events {
  std::vector<WallContactOnset> onsets;  // reported after the switch step
  std::vector<WallContactEnd> ends;      // of contacts whose onset was reported after the switch step
  std::size_t ends_of_earlier = 0;       // ends of contacts that began at or before the switch step
  std::size_t lifter_ends_of_earlier = 0;
};

bool same(const WallContactOnset& a, const WallContactOnset& b) {
  return a.particle == b.particle && a.wall == b.wall && a.t_onset_s == b.t_onset_s &&
         a.contact_point_m.x == b.contact_point_m.x && a.contact_point_m.y == b.contact_point_m.y &&
         a.contact_point_m.z == b.contact_point_m.z && a.normal_speed_m_s == b.normal_speed_m_s &&
         a.tangential_speed_m_s == b.tangential_speed_m_s;
}
bool same(const WallContactEnd& a, const WallContactEnd& b) {
  return a.particle == b.particle && a.wall == b.wall && a.t_onset_s == b.t_onset_s && a.duration_s == b.duration_s &&
         a.peak_normal_force_n == b.peak_normal_force_n;
}

/// Steps one at a time from step `from` to `to`, collecting the events of contacts begun after `switch_at`.
void collect(Engine& e, StepCount switch_at, StepCount to, Events& ev, std::map<std::uint64_t, StepCount>& began) {
  while (e.step_count() < to) {
    e.step(1);
    const StepCount now = e.step_count();
    for (const WallContactOnset& o : e.wall_contact_onsets()) {
      began[key(o.particle, o.wall)] = now;
      if (now > switch_at) ev.onsets.push_back(o);
    }
    for (const WallContactEnd& d : e.wall_contact_ends()) {
      const auto it = began.find(key(d.particle, d.wall));
      const bool after = it != began.end() && it->second > switch_at;
      if (after) ev.ends.push_back(d);
      else {
        ++ev.ends_of_earlier;
        ev.lifter_ends_of_earlier += e.wall_info(d.wall).kind == WallKind::lifter;
      }
      if (it != began.end()) began.erase(it);
    }
  }
}

}  // namespace

TEST(EventSwitch, SwitchingOnAtStepKGivesTheSameTrajectoryAndTheSameEventsAfterK) {
  // 800 balls dropped in a lattice settle onto the shell for 3.5 ms; K is early, so hundreds of shell
  // contacts are in progress at K. Bitwise equality: the event bookkeeping never touches forces.
  constexpr StepCount kSwitch = 200, kEnd = 700;
  const auto init = drum_lattice(lifter_drum(false), 800, 5);
  Engine always(lifter_drum(true), init);
  Engine off(lifter_drum(false), init);
  Engine later(lifter_drum(false), init);
  std::map<std::uint64_t, StepCount> began_always, began_later;
  Events ev_always, ev_later;
  collect(always, kSwitch, kSwitch, ev_always, began_always);
  off.step(kSwitch);
  later.step(kSwitch);
  EXPECT_FALSE(later.record_wall_events());
  EXPECT_EQ(later.variant_name().find("+events"), std::string::npos);
  later.set_record_wall_events(true);
  EXPECT_TRUE(later.record_wall_events());
  EXPECT_NE(later.variant_name().find("+events"), std::string::npos);
  EXPECT_TRUE(later.config().record_wall_events);
  collect(always, kSwitch, kEnd, ev_always, began_always);
  collect(later, kSwitch, kEnd, ev_later, began_later);
  off.step(kEnd - kSwitch);
  EXPECT_TRUE(positions(always) == positions(later));
  EXPECT_TRUE(positions(always) == positions(off));
  ASSERT_GT(ev_always.onsets.size(), 50u);
  ASSERT_GT(ev_always.ends.size(), 20u);
  ASSERT_EQ(ev_later.onsets.size(), ev_always.onsets.size());
  for (std::size_t k = 0; k < ev_always.onsets.size(); ++k) EXPECT_TRUE(same(ev_later.onsets[k], ev_always.onsets[k])) << k;
  ASSERT_EQ(ev_later.ends.size(), ev_always.ends.size());
  for (std::size_t k = 0; k < ev_always.ends.size(); ++k) EXPECT_TRUE(same(ev_later.ends[k], ev_always.ends[k])) << k;
  // contacts in progress at K end after K in the always-on run (shell and bars); the switched run reports
  // none of those ends (every end it reports belongs to an onset it reported)
  EXPECT_GT(ev_always.ends_of_earlier, 10u);
  EXPECT_EQ(ev_later.ends_of_earlier, 0u);
  // off again: no events, no event memory, physics still the same
  const double bytes_on = later.bytes_per_particle();
  later.set_record_wall_events(false);
  always.set_record_wall_events(false);
  EXPECT_LT(later.bytes_per_particle(), bytes_on);
  later.step(50);
  always.step(50);
  EXPECT_TRUE(later.wall_contact_onsets().empty());
  EXPECT_TRUE(positions(always) == positions(later));
}

TEST(EventSwitch, LifterContactInProgressAtTheSwitchKeepsItsBarAndIsNotReported) {
  // One ball bouncing (e = 0.9) and sliding (0.05 m/s) on a lifter bar at the bottom of a still drum. The
  // switch falls inside a bar contact: the engine must find that contact's bar, or the next step would take
  // the ball for one that jumped bars, end the contact and reset its tangential spring (another trajectory).
  EngineConfig c = drum_config();
  c.cylinder->lifters = {3, 0.03, 0.05, -0.5 * std::numbers::pi + 2.0 * std::numbers::pi / 3.0};  // bar 2 at the bottom
  const double r = c.particle_radius_m, face = -(c.cylinder->radius_m - 0.03);
  const std::vector<ParticleInit> ball = {{{0.0, face + r + 2e-5, 0.02}, {0.05, 0.0, 0.0}, {}, 0.0}};
  c.record_wall_events = true;
  Engine always(c, ball);
  StepCount onset_step = 0;
  while (onset_step == 0 && always.step_count() < 20000) {
    always.step(1);
    if (!always.wall_contact_onsets().empty()) onset_step = always.step_count();
  }
  ASSERT_GT(onset_step, 0u);
  ASSERT_EQ(always.wall_info(always.wall_contact_onsets()[0].wall).kind, WallKind::lifter);
  EXPECT_EQ(always.wall_info(always.wall_contact_onsets()[0].wall).number, 2);
  const StepCount k_switch = onset_step + 3;  // a Hertz contact at ~0.02 m/s lasts ~20 steps of 5 us
  std::map<std::uint64_t, StepCount> began_always, began_later;
  began_always[key(0, always.wall_contact_onsets()[0].wall)] = onset_step;
  Events ev_always, ev_later;
  collect(always, k_switch, k_switch, ev_always, began_always);
  ASSERT_EQ(ev_always.ends_of_earlier, 0u) << "the contact ended before the switch";
  c.record_wall_events = false;
  Engine later(c, ball);
  later.step(k_switch);
  later.set_record_wall_events(true);
  collect(always, k_switch, k_switch + 4000, ev_always, began_always);
  collect(later, k_switch, k_switch + 4000, ev_later, began_later);
  EXPECT_TRUE(positions(always) == positions(later));
  EXPECT_EQ(ev_always.lifter_ends_of_earlier, 1u);
  EXPECT_EQ(ev_later.ends_of_earlier, 0u);
  ASSERT_GT(ev_always.onsets.size(), 3u);
  ASSERT_EQ(ev_later.onsets.size(), ev_always.onsets.size());
  for (std::size_t k = 0; k < ev_always.onsets.size(); ++k) EXPECT_TRUE(same(ev_later.onsets[k], ev_always.onsets[k])) << k;
  ASSERT_EQ(ev_later.ends.size(), ev_always.ends.size());
  for (std::size_t k = 0; k < ev_always.ends.size(); ++k) EXPECT_TRUE(same(ev_later.ends[k], ev_always.ends[k])) << k;
}

TEST(EventSwitch, CheckpointsCarryTheSettingAndContinueBitwise) {
  const auto init = drum_lattice(lifter_drum(false), 600, 6);
  // saved with events off, loaded by an engine built with events on: events off after load, and so on
  for (bool saved_on : {false, true}) {
    Engine straight(lifter_drum(false), init);
    straight.step(150);
    straight.set_record_wall_events(saved_on);
    std::stringstream file;
    straight.save(file);
    Engine resumed(lifter_drum(!saved_on));
    resumed.load(file);
    EXPECT_EQ(resumed.record_wall_events(), saved_on);
    straight.step(1);
    resumed.step(1);
    std::stringstream a, b;
    straight.save(a);
    resumed.save(b);
    EXPECT_TRUE(a.str() == b.str()) << saved_on;
    straight.set_record_wall_events(true);
    resumed.set_record_wall_events(true);
    std::size_t onsets = 0;
    for (int k = 0; k < 200; ++k) {
      straight.step(1);
      resumed.step(1);
      ASSERT_EQ(straight.wall_contact_onsets().size(), resumed.wall_contact_onsets().size());
      ASSERT_EQ(straight.wall_contact_ends().size(), resumed.wall_contact_ends().size());
      onsets += straight.wall_contact_onsets().size();
    }
    EXPECT_GT(onsets, 0u);
    EXPECT_TRUE(positions(straight) == positions(resumed));
  }
}
