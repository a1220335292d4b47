// The run driver on small, softened scenes: filling level, co-rotation, steady state, power, impacts,
// checkpoint/resume, the plate impact against Hertz, and the impact definition (rest vs drop).
#include <gtest/gtest.h>

#include "../common/test_util.hpp"
#include "small_drum.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <sstream>

#include "drum/src/adapters.hpp"
#include "drum/src/bed.hpp"
#include "drum/src/fill.hpp"
#include "drum/src/impact_recorder.hpp"
#include "millsound/acoustics/signal_io.hpp"
#include "millsound/drum/api.hpp"
#include "millsound/drum/impacts.hpp"
#include "millsound/drum/summary.hpp"
#include "millsound/kernels/laws.hpp"

namespace fs = std::filesystem;
using millsound::drum::parse_scene;
using millsound::drum::Scene;

namespace {

fs::path fresh_dir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("millsound_test_drum_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  return p;
}

std::string read(const fs::path& p) { return millsound::testutil::read_file(p); }

/// test_run's drums settle for 0.2 s (small_drum.hpp's drum, with settle_s first in [time]).
std::string small_drum(double fill_level, const std::string& drum = "", const std::string& time = "", const std::string& rest = "") {
  return millsound::testutil::small_drum(fill_level, drum, "settle_s = 0.2\n" + time, rest);
}

millsound::RunOptions opts(const fs::path& out, int threads, std::uint64_t checkpoint_at = 0) {
  return millsound::testutil::run_options(out, threads, checkpoint_at);
}

}  // namespace

/// z of every ball in a VTK snapshot written by write_vtp.
std::vector<double> snapshot_z(const fs::path& vtp) {
  const std::string t = read(vtp);
  const std::string tag = "NumberOfComponents=\"3\" format=\"ascii\">";
  const std::size_t at = t.find(tag) + tag.size();
  std::istringstream in(t.substr(at, t.find("</DataArray>", at) - at));
  std::vector<double> z;
  double x, y, zz;
  while (in >> x >> y >> zz) z.push_back(zz);
  return z;
}

TEST(Run, FillLevelAndCount) {
  for (double fl : {0.35, 0.5}) {
    const Scene s = parse_scene(small_drum(fl, "", "record_s = 0\nsteady = \"fixed\"\nsteady_s = 0\n", "[impacts]\nenabled = false\n"), "fill.toml");
    const fs::path out = fresh_dir("fill");
    const auto j = millsound::run(s, opts(out, 2));
    // SCENE_KEYS.md: a surplus is packed, φ_c measured, and N = FL·π(D/2)²·L·φ_c/(πd³/6) balls are kept
    const double phi_c = j["fill_solid_fraction_compacted"].get<double>();
    const double n = fl * std::numbers::pi * 0.125 * 0.125 * 4 * 0.0127 * phi_c / (std::numbers::pi * std::pow(0.0127, 3) / 6);
    // the count kept is the one whose own measured FL is closest to the request: the formula within 1 %
    EXPECT_NEAR(j["particles"].get<double>(), n, 0.01 * n);
    EXPECT_NEAR(j["fill_level_compacted"].get<double>(), fl, 0.01 * fl);
    EXPECT_GT(j["particles_inserted"].get<long>(), j["particles"].get<long>());
    EXPECT_EQ(j["particles_nominal"].get<long>(), std::lround(fl * std::numbers::pi * 0.125 * 0.125 * 4 * 0.0127 * 0.6 / (std::numbers::pi * std::pow(0.0127, 3) / 6)));
    // a poured μ = 0.3 bed of these softened balls (E = 1.5e8 Pa: overlaps ~1e-3 d under the bed's weight)
    // packs its interior to φ = 0.64–0.66 (measured); stiff Table 2 balls 0.61–0.63 (quick.toml)
    EXPECT_GT(phi_c, 0.58);
    EXPECT_LT(phi_c, 0.68);
    // issue 3: the achieved FL within ±3% of the request; measured 1.002 / 1.006 × the request (FL 0.35 / 0.5)
    const double achieved = j["fill_level"].get<double>();
    std::printf("FL %.2f: achieved %.4f (ratio %.4f), solid fraction %.4f (compacted %.4f), envelope %.4f, after compaction %.4f, "
                "%ld of %ld balls kept, fill steps %ld\n",
                fl, achieved, achieved / fl, j["fill_solid_fraction"].get<double>(), phi_c, j["fill_level_envelope"].get<double>(),
                j["fill_level_compacted"].get<double>(), j["particles"].get<long>(), j["particles_inserted"].get<long>(),
                j["phases"][0]["steps"].get<long>());
    EXPECT_NEAR(achieved, fl, 0.03 * fl) << "FL " << fl;
    // the ball-top envelope bounds the bed from above (its rough surface and wall layer add voids)
    EXPECT_GE(j["fill_level_envelope"].get<double>(), achieved);
    // a 3D bed: the balls have left the lattice's axial layer planes z = (k + ½) d (they would never leave
    // them without the fill's axial jitter: no contact between two layers would have an axial component)
    std::size_t off_plane = 0;
    const std::vector<double> z = snapshot_z(out / "final.vtp");
    for (double q : z) off_plane += std::fabs(std::remainder(q / 0.0127 - 0.5, 1.0)) > 0.05;
    ASSERT_EQ(z.size(), j["particles"].get<std::size_t>());
    EXPECT_GT(off_plane, z.size() / 2);
    fs::remove_all(out);
  }
}

TEST(Run, PinnedParticleCount) {
  // drum.particle_count runs a peer code's exact scene: that many balls, whatever FL they fill
  const Scene s = parse_scene(small_drum(0.35, "particle_count = 300\n", "record_s = 0\nsteady = \"fixed\"\nsteady_s = 0\n",
                                         "[impacts]\nenabled = false\n"), "pinned.toml");
  const fs::path out = fresh_dir("pinned");
  const auto j = millsound::run(s, opts(out, 2));
  EXPECT_EQ(j["particles"].get<long>(), 300);
  fs::remove_all(out);
  // more balls than the fill lattice holds: a scene error naming the key, nothing written
  const Scene big = parse_scene(small_drum(0.35, "particle_count = 100000\n", "record_s = 0\n"), "big.toml");
  const fs::path out_big = fresh_dir("pinned_big");
  try {
    millsound::run(big, opts(out_big, 1));
    ADD_FAILURE() << "expected a SceneError";
  } catch (const millsound::drum::SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("drum.particle_count"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(out_big / "summary.json"));
  fs::remove_all(out_big);
}

TEST(Run, BedCoRotatesReachesSteadyStateDrawsPower) {
  const Scene s = parse_scene(small_drum(0.35, "rpm = 45\nramp_s = 0.05\n", "steady_window_s = 0.1\nmax_s = 2.0\nrecord_s = 0.1\n",
                                         "[impacts]\nmin_normal_velocity_mps = 0.05\n"),
                              "rot.toml");
  const fs::path out = fresh_dir("rot");
  const auto j = millsound::run(s, opts(out, 2));
  EXPECT_GT(j["power_W"].get<double>(), 0.0);
  EXPECT_GT(j["steady"]["reached_after_s"].get<double>(), 0.0);
  // The outer layer is dragged round by the shell: measured 0.38 Ω here (FL 0.35 on a smooth μ = 0.3 wall
  // slips, as issue 3 expects), so > 0.25 Ω separates "dragged, slipping" from a bed sliding in place (~0).
  // The whole bed's mean angular velocity (measured 0.18 Ω) is positive but well below Ω, as the cascading
  // layer flows back down.
  EXPECT_GT(j["shell_layer_rotation_ratio"].get<double>(), 0.25);
  EXPECT_LT(j["shell_layer_rotation_ratio"].get<double>(), 1.05);
  EXPECT_GT(j["bed_rotation_ratio"].get<double>(), 0.05);
  EXPECT_LT(j["bed_rotation_ratio"].get<double>(), 1.0);
  EXPECT_GT(j["impacts"].get<long>(), 10);
  // sane energies: every counted impact is below the energy of a fall across the whole drum, m g D
  const double m = millsound::kernels::sphere_mass(0.00635, 7800.0);
  EXPECT_LT(j["e80_J"].get<double>(), m * 9.81 * 0.25);
  EXPECT_GT(j["e80_J"].get<double>(), 0.5 * m * 0.05 * 0.05);
  EXPECT_GE(j["e80_J"].get<double>(), j["e50_J"].get<double>());
  EXPECT_TRUE(fs::exists(out / "impacts.csv"));
  EXPECT_TRUE(fs::exists(out / "monitors.csv"));
  EXPECT_TRUE(fs::exists(out / "final.vtp"));
  EXPECT_EQ(j["phases"].size(), 4u);
  // flow regime: the surface is inclined up towards the rising (+x) side and part of the bed is carried up
  // with the shell, the rest flows back down (cascading/rolling, not a bed sliding flat in place). This low
  // fill slips on the smooth shell, so the 0.1 s window varies: measured 43°/0.17 and 29°/0.09 (angle,
  // co-rotating fraction) on two kernel revisions; a bed sliding flat in place reads ~0°/0.
  std::printf("surface angle %.1f deg, co-rotating fraction %.3f, bed %.3f, shell layer %.3f\n", j["surface_angle_deg"].get<double>(),
              j["corotating_fraction"].get<double>(), j["bed_rotation_ratio"].get<double>(), j["shell_layer_rotation_ratio"].get<double>());
  EXPECT_GT(j["surface_angle_deg"].get<double>(), 10.0);
  EXPECT_LT(j["surface_angle_deg"].get<double>(), 60.0);
  EXPECT_GT(j["corotating_fraction"].get<double>(), 0.03);
  EXPECT_LT(j["corotating_fraction"].get<double>(), 0.95);
  fs::remove_all(out);
}

TEST(Run, FreeSurfaceAngleOfAnInclinedBed) {
  // Balls on a square grid of spacing d below the line y = tan(a) x - 0.02 m inside R = 0.3 m: the fitted
  // surface angle is a within 1.5 deg (each bin's top is resolved to one grid step d over a bin of 2 d, an
  // error of at most d/(chord ~ 40 d) in the slope). The co-rotating fraction counts balls turning faster
  // than half of Omega.
  const double d = 0.0127, radius = 0.3;
  for (double deg : {0.0, 20.0, 35.0}) {
    const double slope = std::tan(deg * std::numbers::pi / 180.0);
    std::vector<double> x, y, vx, vy;
    std::vector<millsound::kernels::ParticleId> id;
    for (double px = -radius; px <= radius; px += d)
      for (double py = -radius; py <= radius; py += d)
        if (std::hypot(px, py) < radius - 0.5 * d && py + 0.5 * d < slope * px - 0.02) {
          x.push_back(px), y.push_back(py), id.push_back(static_cast<millsound::kernels::ParticleId>(id.size()));
          const bool carried = py < -0.2;  // solid-body rotation at Omega = 2 rad/s below y = -0.2 m, at rest above
          vx.push_back(carried ? -2.0 * py : 0.0), vy.push_back(carried ? 2.0 * px : 0.0);
        }
    millsound::kernels::ParticleView v;
    v.x = x, v.y = y, v.z = x, v.vx = vx, v.vy = vy, v.id = id;
    v.mono_radius_m = 0.5 * d;
    EXPECT_NEAR(millsound::drum::free_surface_angle(v, radius) * 180.0 / std::numbers::pi, deg, 1.5) << deg;
    std::size_t carried = 0;
    for (double q : y) carried += q < -0.2;
    EXPECT_DOUBLE_EQ(millsound::drum::corotating_fraction(v, 2.0), static_cast<double>(carried) / static_cast<double>(y.size()));
  }
}

TEST(Run, AirborneFractionCountsBallsAwayFromTheBed) {
  // Exact counts on a constructed snapshot (neighbour = another ball centre within 1.5 d; airborne = at most
  // 2 neighbours and more than d/2 off the shell):
  // - a dense block on a simple cubic grid of spacing d: every ball has 3-6 axial neighbours plus diagonals
  //   (sqrt(2) d < 1.5 d), so none is airborne (a corner ball has 3 axial + 3 diagonal);
  // - 5 isolated balls (0 neighbours), a pair 0.8 d apart (1 each), a stream of 4 at spacing d (1-2 each):
  //   11 airborne;
  // - one ball resting on the shell: not counted (carried by the wall);
  // - a 2 x 2 cluster straddling the periodic seam (z = d/2 and L - d/2, L = 4 d): through the minimum image
  //   each ball has its x partner, its z image and the diagonal (3: in the bed); without the periodic axis
  //   (length 0) only the x partner (1: airborne).
  const double d = 0.0127, radius = 0.3, length = 4.0 * d;
  std::vector<double> x, y, z;
  auto add = [&](double px, double py, double pz) { x.push_back(px), y.push_back(py), z.push_back(pz); };
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 5; ++j)
      for (int k = 0; k < 4; ++k) add(-0.06 + i * d, -0.2 + j * d, (k + 0.5) * d);  // 200 balls
  for (int i = 0; i < 5; ++i) add(-0.1 + 0.05 * i, 0.1, 0.5 * d);                       // isolated
  add(0.0, 0.2, 0.5 * d), add(0.8 * d, 0.2, 0.5 * d);                                  // a pair
  for (int i = 0; i < 4; ++i) add(-0.15 + i * d, 0.0, 2.0 * d);                         // a stream
  add(0.0, -(radius - 0.5 * d), 0.5 * d);                                              // on the shell
  for (double pz : {0.5 * d, length - 0.5 * d}) add(0.15, -0.05, pz), add(0.15 + d, -0.05, pz);  // the seam cluster
  std::vector<millsound::kernels::ParticleId> id(x.size());
  for (std::size_t i = 0; i < id.size(); ++i) id[i] = static_cast<millsound::kernels::ParticleId>(i);
  millsound::kernels::ParticleView v;
  v.x = x, v.y = y, v.z = z, v.id = id;
  v.mono_radius_m = 0.5 * d;
  ASSERT_EQ(x.size(), 216u);
  EXPECT_DOUBLE_EQ(millsound::drum::airborne_fraction(v, radius, length), 11.0 / 216.0);
  EXPECT_DOUBLE_EQ(millsound::drum::airborne_fraction(v, radius, 0.0), 15.0 / 216.0);
  // the same through the general path: L = 8 d holds 5 neighbour cells along z (4 d held 2, where the -1 and
  // +1 cells are one cell); the seam cluster's upper pair moves to 8 d - d/2
  std::vector<double> z8 = z;
  z8[214] += 4.0 * d, z8[215] += 4.0 * d;
  v.z = z8;
  EXPECT_DOUBLE_EQ(millsound::drum::airborne_fraction(v, radius, 2.0 * length), 11.0 / 216.0);
}

TEST(Run, SummaryTotalsAreTheSumsOfThePhasesFillIncluded) {
  const Scene s = parse_scene(small_drum(0.35, "rpm = 30\nramp_s = 0.02\n", "steady = \"fixed\"\nsteady_s = 0.05\nrecord_s = 0.02\n"), "totals.toml");
  const fs::path out = fresh_dir("totals");
  const auto j = millsound::run(s, opts(out, 2));
  const double dt = j["dt_s"].get<double>(), particles = j["particles"].get<double>();
  ASSERT_EQ(j["phases"].size(), 4u);
  EXPECT_EQ(j["phases"][0]["name"], "fill");
  EXPECT_GT(j["phases"][0]["steps"].get<std::uint64_t>(), 0u);
  std::uint64_t steps = 0;
  double wall = 0.0;
  for (const auto& ph : j["phases"]) {
    steps += ph["steps"].get<std::uint64_t>();
    wall += ph["wall_s"].get<double>();
    EXPECT_DOUBLE_EQ(ph["simulated_s"].get<double>(), ph["steps"].get<double>() * dt) << ph["name"];
  }
  EXPECT_EQ(j["steps"].get<std::uint64_t>(), steps);
  EXPECT_DOUBLE_EQ(j["wall_s"].get<double>(), wall);
  EXPECT_DOUBLE_EQ(j["simulated_s"].get<double>(), static_cast<double>(steps) * dt);
  EXPECT_DOUBLE_EQ(j["particle_steps_per_s"].get<double>(), static_cast<double>(steps) * particles / wall);
  // settle 0.2 s + rotate 0.05 s + record 0.02 s after the fill; impacts.csv's clock starts when the fill ends
  EXPECT_EQ(j["phases"][1]["steps"].get<std::uint64_t>() + j["phases"][2]["steps"].get<std::uint64_t>() +
                j["phases"][3]["steps"].get<std::uint64_t>(),
            static_cast<std::uint64_t>(std::llround(0.2 / dt) + std::llround(0.05 / dt) + std::llround(0.02 / dt)));
  EXPECT_NEAR(j["fill_end_s"].get<double>() + j["record_start_s"].get<double>() + j["record_s"].get<double>(),
              j["simulated_s"].get<double>(), 1e-9);
  // the typed summary reads back every key the run wrote, to the last bit, the bed and window records included
  const auto typed = j.get<millsound::drum::RunSummary>();
  ASSERT_TRUE(typed.bed.has_value());
  EXPECT_EQ(typed.bed->fill, millsound::drum::FillMethod::compact);
  EXPECT_FALSE(typed.bed->imported.has_value());
  ASSERT_TRUE(typed.bed->axial_layering.has_value());
  ASSERT_TRUE(typed.window.has_value());
  EXPECT_GT(typed.window->samples, 0u);
  EXPECT_EQ(typed.window->power_W, j["window"]["power_W"].get<double>());
  EXPECT_EQ(nlohmann::json(typed), j);
  fs::remove_all(out);
}

// The summary's bed and window records, typed: each writes back the JSON the driver has always written
// (summary.json's `bed` and `window`, checkpoint state.json's `origin`), an empty bed record is null, and a
// record that is no drum run's is refused with a message naming it.
TEST(Summary, BedOriginAndWindowMeansRoundTripTheirRecords) {
  using millsound::drum::BedOrigin;
  using millsound::drum::WindowMeans;
  for (const char* text :
       {R"({"method":"compact","axial_layering":0.125})", R"({"method":"pour"})", R"({"axial_layering":0.25})",
        R"({"method":"import","file":"beds/a.data","format":"LAMMPS data file","velocities":true,"angular_velocities":false,)"
        R"("start_time_s":0.5,"max_overlap_ratio":0.0125,"axial_layering":0.0625})"}) {
    const nlohmann::json j = nlohmann::json::parse(text);
    EXPECT_EQ(nlohmann::json(j.get<BedOrigin>()), j) << text;
  }
  const BedOrigin imported = nlohmann::json::parse(R"({"method":"import","format":"millsound bed","velocities":true})").get<BedOrigin>();
  ASSERT_TRUE(imported.imported.has_value());
  EXPECT_FALSE(imported.fill.has_value());
  EXPECT_EQ(imported.imported->format, "millsound bed");
  EXPECT_TRUE(imported.imported->velocities);
  EXPECT_TRUE(nlohmann::json(nullptr).get<BedOrigin>().empty());
  EXPECT_TRUE(nlohmann::json(BedOrigin{}).is_null());
  EXPECT_NE(millsound::testutil::error_of([] { (void)nlohmann::json::parse(R"({"method":"heap"})").get<BedOrigin>(); }).find("unknown 'method'"), std::string::npos);
  EXPECT_NE(millsound::testutil::error_of([] { (void)nlohmann::json::parse(R"([1])").get<BedOrigin>(); }).find("summary 'bed': expected an object"), std::string::npos);
  for (const char* text : {R"({"from_rotation_s":1.0,"to_rotation_s":2.0,"samples":0})",
                           R"({"from_rotation_s":0.5,"to_rotation_s":1.5,"samples":12,"power_W":3.25,"torque_N_m":-0.5,)"
                           R"("ke_translational_per_ball_J":1e-05,"ke_rotational_per_ball_J":2e-06,"shell_contacts":41.5,"shell_slip_speed_mps":0.0625})"}) {
    const nlohmann::json j = nlohmann::json::parse(text);
    EXPECT_EQ(nlohmann::json(j.get<WindowMeans>()), j) << text;
  }
  // summary.json read back: a required key missing names it
  EXPECT_NE(millsound::testutil::error_of([] { (void)nlohmann::json::parse(R"({"rpm":45})").get<millsound::drum::RunSummary>(); }).find("key 'fill_level' is missing"),
            std::string::npos);
}

TEST(Run, ResumeGivesIdenticalImpacts) {
  const Scene s = parse_scene("[particles]\nyoungs_modulus_pa = 1.5e8\n[drum]\ndiameter_m = 0.25\nfill_level = 0.35\nramp_s = 0.05\n"
                              "[time]\nsettle_s = 0.1\nsteady = \"fixed\"\nsteady_s = 0.15\nrecord_s = 0.1\n"
                              "[output]\nmonitors_every = 100\n",
                              "resume.toml");
  const fs::path a = fresh_dir("resume_a"), b = fresh_dir("resume_b");
  millsound::run(s, opts(a, 2));
  // stop inside the recording window (settle 2000 + rotate 3000 steps at dt = 5e-5 s), then resume
  const auto record_start = static_cast<std::uint64_t>(std::llround(0.25 / s.time.dt_s));
  EXPECT_THROW(millsound::run(s, opts(b, 1, record_start + 777)), millsound::Interrupted);
  EXPECT_TRUE(fs::exists(b / "checkpoint" / "engine.bin"));
  EXPECT_FALSE(fs::exists(b / "summary.json"));
  millsound::resume(opts(b, 2));
  EXPECT_FALSE(fs::exists(b / "checkpoint"));
  const std::string ia = read(a / "impacts.csv"), ib = read(b / "impacts.csv");
  EXPECT_GT(ia.size(), 200u);
  EXPECT_EQ(ia, ib);
  EXPECT_EQ(read(a / "monitors.csv"), read(b / "monitors.csv"));
  fs::remove_all(a);
  fs::remove_all(b);
}

TEST(Run, EventsOnlyInTheRecordingWindowAndCheckpointsSaySo) {
  // Impacts are recorded with the engine's event variant switched on only when the window opens: a
  // checkpoint before the window has events off, one inside has them on, and both resume to the impacts of
  // the uninterrupted run (which, since switching keeps the physics bitwise, are those of a run with events
  // on throughout: kernels test EventSwitch).
  const Scene s = parse_scene("[particles]\nyoungs_modulus_pa = 1.5e8\n[drum]\ndiameter_m = 0.25\nfill_level = 0.35\nramp_s = 0.05\n"
                              "[time]\nsettle_s = 0.05\nsteady = \"fixed\"\nsteady_s = 0.1\nrecord_s = 0.04\n"
                              "[output]\nmonitors_every = 100\nsnapshots = false\n",
                              "events.toml");
  const fs::path a = fresh_dir("events_a");
  const auto whole = millsound::run(s, opts(a, 2));
  EXPECT_NE(whole["variant"].get<std::string>().find("+events"), std::string::npos);
  const auto record_start = static_cast<std::uint64_t>(std::llround(0.15 / s.time.dt_s));
  for (const auto& [at, events_on] : {std::pair{record_start - 555, false}, std::pair{record_start + 333, true}}) {
    const fs::path b = fresh_dir("events_b");
    EXPECT_THROW(millsound::run(s, opts(b, 1, at)), millsound::Interrupted);
    const auto state = nlohmann::json::parse(read(b / "checkpoint" / "state.json"));
    EXPECT_EQ(state.at("wall_events").get<bool>(), events_on) << at;
    millsound::resume(opts(b, 2));
    EXPECT_EQ(read(a / "impacts.csv"), read(b / "impacts.csv")) << at;
    EXPECT_EQ(read(a / "monitors.csv"), read(b / "monitors.csv")) << at;
    fs::remove_all(b);
  }
  // a scene without impacts never switches events on
  Scene quiet = s;
  quiet.impacts.enabled = false;
  const fs::path c = fresh_dir("events_c");
  EXPECT_EQ(millsound::run(quiet, opts(c, 2))["variant"].get<std::string>().find("+events"), std::string::npos);
  fs::remove_all(a);
  fs::remove_all(c);
}

TEST(Run, PlateImpactMatchesHertz) {
  // elastic: peak force and duration of the Hertz solution; ≥ 50 steps per contact gives < 1% (issue 2)
  Scene s = millsound::drum::load_scene(std::string(MILLSOUND_SOURCE_DIR) + "/drum/scenes/plate_impact.toml",
                                        {{"particles.restitution", "1.0"}, {"acoustics.enabled", "false"}});
  fs::path out = fresh_dir("plate");
  auto j = millsound::run(s, opts(out, 1));
  ASSERT_GT(j["steps_per_contact"].get<double>(), 50.0);
  EXPECT_EQ(j["impacts"].get<int>(), 1);
  EXPECT_NEAR(j["peak_force_N"].get<double>(), j["hertz"]["peak_force_N"].get<double>(), 0.01 * j["hertz"]["peak_force_N"].get<double>());
  EXPECT_NEAR(j["contact_duration_s"].get<double>(), j["hertz"]["contact_duration_s"].get<double>(),
              0.01 * j["hertz"]["contact_duration_s"].get<double>());
  EXPECT_NEAR(j["restitution"].get<double>(), 1.0, 0.01);
  EXPECT_NEAR(j["impact_speed_mps"].get<double>(), 1.2, 0.012);
  fs::remove_all(out);
  // the shipped scene (e = 0.9): the requested restitution within 2% (the engine's damping law is exact for it)
  s = millsound::drum::load_scene(std::string(MILLSOUND_SOURCE_DIR) + "/drum/scenes/plate_impact.toml");
  out = fresh_dir("plate2");
  j = millsound::run(s, opts(out, 1));
  EXPECT_NEAR(j["restitution"].get<double>(), 0.9, 0.018);
  EXPECT_TRUE(fs::exists(out / "signal.wav"));
  // the typed summary reads back every key the run wrote, in memory and from the file, its AE block included
  const auto typed = j.get<millsound::drum::SingleContactSummary>();
  EXPECT_EQ(typed.kind, millsound::drum::SceneKind::plate_impact);
  EXPECT_EQ(typed.impacts, 1u);
  EXPECT_EQ(typed.contact.normal_restitution, j["restitution"].get<double>());
  EXPECT_EQ(typed.contact.hertz_peak_force_n, j["hertz"]["peak_force_N"].get<double>());
  ASSERT_TRUE(typed.acoustics.has_value());
  EXPECT_EQ(typed.acoustics->impacts, 1u);
  EXPECT_EQ(nlohmann::json(typed), j);
  const nlohmann::json file = nlohmann::json::parse(read(out / "summary.json"));
  EXPECT_EQ(nlohmann::json(file.get<millsound::drum::SingleContactSummary>()).dump(2), file.dump(2));
  // a drum run's summary is no single contact's, and a contact record without its Hertz part is refused by name
  EXPECT_NE(millsound::testutil::error_of([] { (void)nlohmann::json::parse(R"({"kind":"drum"})").get<millsound::drum::SingleContactSummary>(); })
                .find("a drum run's summary"),
            std::string::npos);
  nlohmann::json no_hertz = file;
  no_hertz["contact"].erase("hertz");
  EXPECT_NE(millsound::testutil::error_of([&] { (void)no_hertz.get<millsound::drum::SingleContactSummary>(); }).find("key 'hertz' is missing"),
            std::string::npos);
  fs::remove_all(out);
}

TEST(Run, PlateImpactAtAnAngleWithSpin) {
  // 60 deg from the normal, mu = 0.1, e = 1, no gravity: sliding throughout (tan 60 > 3.5 mu (1 + e)), so the
  // rigid-body impulse mu m (1 + e) v_n gives v'_t and the spin; 2e-3: the scene's 80 steps per contact
  // leave the first steps' sticking (1e-4 at 400 steps, SingleContact tests)
  Scene s = millsound::drum::load_scene(std::string(MILLSOUND_SOURCE_DIR) + "/drum/scenes/plate_impact.toml",
                                        {{"plate.incident_angle_deg", "60"}, {"particles.friction", "0.1"}, {"particles.restitution", "1.0"},
                                         {"scene.gravity_m_s2", "[0, 0, 0]"}, {"acoustics.enabled", "false"}});
  fs::path out = fresh_dir("plate_angle");
  auto j = millsound::run(s, opts(out, 1));
  const double v = 1.2, vn = v * std::cos(std::numbers::pi / 3), vt = v * std::sin(std::numbers::pi / 3), jt = 0.1 * 2.0 * vn;
  const auto& c = j["contact"];
  EXPECT_NEAR(c["normal_speed_mps"].get<double>(), vn, 1e-9);
  EXPECT_NEAR(c["tangential_restitution"].get<double>(), (vt - jt) / vt, 2e-3);
  EXPECT_NEAR(c["final_spin_1_rad_s"][2].get<double>() / (-2.5 * jt / 0.00635), 1.0, 2e-3);
  EXPECT_NEAR(c["normal_restitution"].get<double>(), 1.0, 1e-4);  // elastic; Verlet at 80 steps: measured 6.8e-6
  EXPECT_NEAR(j["peak_force_N"].get<double>(), c["hertz"]["peak_force_N"].get<double>(), 0.01 * j["peak_force_N"].get<double>());
  EXPECT_EQ(j["impacts"].get<int>(), 1);
  fs::remove_all(out);
  // a spin about z moves the contact point along +x by w R on top of v_t
  s = millsound::drum::load_scene(std::string(MILLSOUND_SOURCE_DIR) + "/drum/scenes/plate_impact.toml",
                                  {{"plate.incident_angle_deg", "30"}, {"plate.spin_rad_s", "[0, 0, 50]"}, {"acoustics.enabled", "false"}});
  out = fresh_dir("plate_spin");
  j = millsound::run(s, opts(out, 1));
  EXPECT_NEAR(j["contact"]["contact_tangential_speed_mps"].get<double>(), 1.2 * 0.5 + 50.0 * 0.00635, 1e-9);
  fs::remove_all(out);
}

TEST(Run, SphereCollisionSceneIsHertz) {
  // the shipped Chung & Ooi test 1 scene (two glass spheres at +-10 m/s): Hertz for R* = R/2, m* = m/2 at
  // 20 m/s; ~310 steps per contact give < 2e-5 (the suite's 400 steps: 8.5e-6)
  const Scene s = millsound::drum::load_scene(std::string(MILLSOUND_SOURCE_DIR) + "/drum/scenes/chung_ooi_test1.toml");
  const fs::path out = fresh_dir("collision");
  const auto j = millsound::run(s, opts(out, 1));
  const auto& h = j["contact"]["hertz"];
  EXPECT_EQ(j["particles"].get<int>(), 2);
  EXPECT_NEAR(j["contact"]["normal_speed_mps"].get<double>(), 20.0, 1e-9);
  EXPECT_NEAR(h["effective_radius_m"].get<double>(), 0.005, 1e-15);
  EXPECT_NEAR(j["peak_force_N"].get<double>() / h["peak_force_N"].get<double>(), 1.0, 1e-4);
  EXPECT_NEAR(j["contact"]["max_overlap_m"].get<double>() / h["max_overlap_m"].get<double>(), 1.0, 1e-4);
  EXPECT_NEAR(j["contact_duration_s"].get<double>() / h["contact_duration_s"].get<double>(), 1.0, 1e-4);
  EXPECT_NEAR(j["restitution"].get<double>(), 1.0, 1e-6);
  EXPECT_FALSE(fs::exists(out / "impacts.csv"));  // no wall: no impacts, no sound
  // typed: head-on, so the tangential restitution is NaN (null in the file) and reads back as NaN
  const auto typed = nlohmann::json::parse(read(out / "summary.json")).get<millsound::drum::SingleContactSummary>();
  EXPECT_EQ(typed.kind, millsound::drum::SceneKind::sphere_collision);
  EXPECT_EQ(typed.particles, 2);
  EXPECT_TRUE(std::isnan(typed.contact.tangential_restitution));
  EXPECT_FALSE(typed.acoustics.has_value());
  EXPECT_EQ(nlohmann::json(typed), j);
  fs::remove_all(out);
}

TEST(Run, SphereCollisionOfTwoMaterials) {
  // the shipped Chung & Ooi test 8 scene: sphere 2 (R = 0.5 m) with 1000x sphere 1's E and density; the summary's
  // E* and m* are those of the two materials (1/E* = sum (1 - nu^2)/E, m* = m1 m2 / (m1 + m2)), and the contact
  // keeps the pair's restitution e = 0.5 (0.5 %: the damping's half-step velocity, kRestitution in validate)
  const Scene s = millsound::drum::load_scene(std::string(MILLSOUND_SOURCE_DIR) + "/drum/scenes/chung_ooi_test8.toml");
  const fs::path out = fresh_dir("collision8");
  const auto j = millsound::run(s, opts(out, 1));
  const auto& h = j["contact"]["hertz"];
  const double w = (1.0 - 0.33 * 0.33) / 7.0e10;
  EXPECT_NEAR(h["effective_modulus_pa"].get<double>() * (w + w / 1000.0), 1.0, 1e-12);
  const double m1 = millsound::kernels::sphere_mass(0.1, 2700.0), m2 = millsound::kernels::sphere_mass(0.5, 2.7e6);
  EXPECT_NEAR(h["effective_mass_kg"].get<double>() / (m1 * m2 / (m1 + m2)), 1.0, 1e-12);
  EXPECT_NEAR(j["restitution"].get<double>(), 0.5, 2.5e-3);
  EXPECT_NEAR(j["contact"]["contact_tangential_speed_mps"].get<double>(), 0.2, 1e-9);
  fs::remove_all(out);
}

TEST(Run, ReferenceImpactGivesTable1AtTheImpactSensor) {
  // Paper 2.2: the shipped plate scene IS the calibration impact (12.7 mm steel ball at 1.2 m/s, e = 0.9), so
  // the signal at the sensor on the impact point must be Table 1 itself: scale 1 (within 1 %, issue 14) and the
  // same shape. The peak-force law divided by the elastic Hertz peak gave 0.943 (damping lowers the simulated
  // peak); it now divides by the reference impact's peak under the scene's law. Measured scale 1.0009: the
  // engine's Verlet trajectory at 80 steps per contact against the finely integrated one.
  const Scene s = millsound::drum::load_scene(std::string(MILLSOUND_SOURCE_DIR) + "/drum/scenes/plate_impact.toml");
  const fs::path out = fresh_dir("plate_table1");
  millsound::run(s, opts(out, 1));
  const auto impacts = millsound::acoustics::read_impacts_csv(out / "impacts.csv");
  ASSERT_EQ(impacts.size(), 1u);
  const auto signal = millsound::acoustics::read_signal(out / "signal.csv");
  ASSERT_EQ(signal.channels.front(), "at_impact");
  const double t0 = impacts.t_s[0];
  double dot_sm = 0.0, dot_mm = 0.0, dot_ss = 0.0;
  for (std::size_t n = 0; n < signal.samples; ++n) {
    const double tau = signal.time_s(n) - t0;
    double model = 0.0;  // Eq. 2 with Table 1's eps u_max, f, phi and beta = 57 1/s, at distance 0
    for (const auto& m : millsound::acoustics::table1_modes())
      if (tau >= 0.0) model += m.amplitude_pa * std::exp(-m.beta_per_s * tau) * std::sin(2.0 * std::numbers::pi * m.f_hz * tau + m.phase_rad);
    const double x = signal.channel(0)[n];
    dot_sm += x * model, dot_mm += model * model, dot_ss += x * x;
  }
  const double scale = dot_sm / dot_mm;
  EXPECT_NEAR(scale, 1.0, 0.01);
  // shape: what is left after the best scale is rounding (the list stores the peak force, the signal %.17g)
  EXPECT_LT(std::sqrt(std::max(0.0, dot_ss - scale * dot_sm) / dot_ss), 1e-6);
  fs::remove_all(out);
}

namespace {
struct OneBall {
  Scene scene = parse_scene("[drum]\ndiameter_m = 0.25\n", "one.toml");
  double radius = 0.00635;
  double drum_r = 0.125;
  double mass = millsound::kernels::sphere_mass(0.00635, 7800.0);
};
}  // namespace

TEST(Impacts, BallAtRestOnTheWallMakesNone) {
  OneBall b;
  // start at the static Hertz overlap m g = (4/3) E* √R δ^{3/2}, so the contact never opens
  const auto cfg = millsound::drum::engine_config(b.scene, true);
  const double e_star = millsound::kernels::effective_modulus(cfg.particle_material, cfg.wall_material);
  const double delta = std::pow(b.mass * 9.81 / (4.0 / 3.0 * e_star * std::sqrt(b.radius)), 2.0 / 3.0);
  millsound::kernels::ParticleInit p;
  p.position_m = {0.0, -(b.drum_r - b.radius + delta), 0.5 * b.scene.drum.length_m};
  millsound::kernels::Engine engine(cfg, std::span(&p, 1));
  engine.step(2000);  // 0.01 s: the contact made by placing the ball is its insertion, not an impact
  millsound::drum::ImpactRecorder rec(b.scene.impacts.min_normal_velocity_mps, b.scene.drum.length_m);
  for (int i = 0; i < 20000; ++i) {  // 0.1 s
    engine.step(1);
    rec.observe(engine);
  }
  EXPECT_EQ(rec.impacts().size(), 0u);
}

TEST(Impacts, DroppedBallGivesOneFirstImpactOfEnergyMgh) {
  OneBall b;
  const double h = 0.05;  // fall of the centre until contact
  millsound::kernels::ParticleInit p;
  p.position_m = {0.0, -(b.drum_r - b.radius) + h, 0.5 * b.scene.drum.length_m};
  millsound::kernels::Engine engine(millsound::drum::engine_config(b.scene, true), std::span(&p, 1));
  millsound::drum::ImpactRecorder rec(b.scene.impacts.min_normal_velocity_mps, b.scene.drum.length_m);
  // until the apex of the first rebound: fall time √(2h/g) plus the rise at e = 0.9
  const double fall = std::sqrt(2 * h / 9.81);
  const int steps = static_cast<int>((fall * 1.85) / engine.dt_s());
  for (int i = 0; i < steps; ++i) {
    engine.step(1);
    rec.observe(engine);
  }
  ASSERT_EQ(rec.impacts().size(), 1u);
  const auto im = rec.impacts().row(0);
  // E = m g h within 1% (issue 3); the step-level onset interpolation is far more accurate than that
  EXPECT_NEAR(im.energy_J, b.mass * 9.81 * h, 0.01 * b.mass * 9.81 * h);
  EXPECT_EQ(im.counted, 1);
  EXPECT_NEAR(im.t_s, fall, 0.01 * fall);
  EXPECT_NEAR(im.theta_rad, -std::numbers::pi / 2, 1e-6);  // the drum bottom (drum frame at rest = lab)
  EXPECT_GT(im.peak_force_N, 0.0);
  EXPECT_GT(im.duration_s, 0.0);
}

TEST(Run, SynthOfTheRunsImpactsGivesBackTheRunsSignalAtLabAndShellSensors) {
  // A run synthesises its AE in the recording window with the drum angle it integrated; `millsound synth`
  // re-reads impacts.csv and must recover where the turning drum was at each impact from the list's own lab
  // (x, y) and drum-frame (theta) angles. Same window, same scene: same samples, to rounding of the drum angle
  // (the run extrapolates it from the recording start, synth takes the circular mean over the rows: ~1e-12 rad,
  // a relative change of alpha R dtheta ~ 1e-11 in any amplitude). A lab sensor computed with the drum at rest
  // (the old behaviour) differs at the 100 % level.
  const std::string sensors =
      "[impacts]\nmin_normal_velocity_mps = 0.02\n[acoustics]\n"
      "[[acoustics.sensors]]\nname = \"lab\"\nmount = \"lab\"\ntheta_rad = -1.5707963267948966\n"
      "[[acoustics.sensors]]\nname = \"shell\"\nmount = \"shell\"\ntheta_rad = -1.5707963267948966\n";
  const Scene s = parse_scene(small_drum(0.35, "rpm = 45\nramp_s = 0.02\n", "steady = \"fixed\"\nsteady_s = 0.1\nrecord_s = 0.1\n", sensors),
                              "synth_back.toml");
  const fs::path out = fresh_dir("synth_run"), again = fresh_dir("synth_again");
  const auto j = millsound::run(s, opts(out, 2));
  ASSERT_GT(j["impacts"].get<long>(), 5);
  millsound::acoustics::ImpactCsvOptions csv;
  csv.impact_threshold_mps = 0.02;
  const auto impacts = millsound::acoustics::read_impacts_csv(out / "impacts.csv", csv);
  millsound::SynthesisWindow window;
  window.start_s = j["record_start_s"].get<double>();
  window.end_s = window.start_s + j["record_s"].get<double>();
  const auto k = millsound::synthesise(impacts, s, again, window);
  EXPECT_EQ(k.samples, j["acoustics"]["samples"].get<std::size_t>());
  auto columns = [](const fs::path& csv_file) {
    std::istringstream in(read(csv_file));
    std::string line;
    std::getline(in, line);  // header
    std::vector<double> lab, shell;
    while (std::getline(in, line)) {
      double t, a, b;
      if (std::sscanf(line.c_str(), "%lf,%lf,%lf", &t, &a, &b) == 3) lab.push_back(a), shell.push_back(b);
    }
    return std::pair{lab, shell};
  };
  const auto [lab_run, shell_run] = columns(out / "signal.csv");
  const auto [lab_synth, shell_synth] = columns(again / "signal.csv");
  ASSERT_EQ(lab_run.size(), lab_synth.size());
  ASSERT_GT(lab_run.size(), 1000u);
  double peak = 0.0, lab_err = 0.0, shell_err = 0.0, lab_vs_shell = 0.0;
  for (std::size_t i = 0; i < lab_run.size(); ++i) {
    peak = std::max(peak, std::abs(lab_run[i]));
    lab_err = std::max(lab_err, std::abs(lab_run[i] - lab_synth[i]));
    shell_err = std::max(shell_err, std::abs(shell_run[i] - shell_synth[i]));
    lab_vs_shell = std::max(lab_vs_shell, std::abs(lab_run[i] - shell_run[i]));
  }
  ASSERT_GT(peak, 0.0);
  EXPECT_LT(lab_err, 1e-9 * peak);
  EXPECT_LT(shell_err, 1e-9 * peak);
  EXPECT_GT(lab_vs_shell, 0.1 * peak);  // the two mounts do hear different things (the drum turns 0.47 rad)
  // an impact list without lab positions cannot place a lab sensor: a clear error, nothing written
  auto no_lab = impacts;
  std::fill(no_lab.x_m.begin(), no_lab.x_m.end(), 0.0);
  std::fill(no_lab.y_m.begin(), no_lab.y_m.end(), 0.0);
  const fs::path none = fresh_dir("synth_nolab");
  auto expect_refused = [&](const millsound::acoustics::ImpactList& list, const Scene& scene, const std::string& says) {
    try {
      millsound::synthesise(list, scene, none, window);
      ADD_FAILURE() << "expected an error saying '" << says << "'";
    } catch (const std::exception& e) {
      EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(none));
  };
  expect_refused(no_lab, s, "x_m, y_m");
  // a list recorded at another speed does not follow drum.rpm: named, with the row
  Scene other = s;
  other.drum.rpm = 30.0;
  expect_refused(impacts, other, "constant");
  fs::remove_all(out);
  fs::remove_all(again);
}
