// Beds in and out (drum.initial_state, output.beds, bed.hpp): the native round trip continues bitwise, a LAMMPS
// data file reads back to the very doubles, the readers of dumps and snapshots, every bad-bed error, and the
// fills make truly 3D beds (never axial layers, as the old lattice decks did).
#include <gtest/gtest.h>

#include "../common/test_util.hpp"
#include "small_drum.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>

#include "drum/src/bed.hpp"
#include "drum/src/bed_engine.hpp"
#include "drum/src/fill.hpp"
#include "millsound/drum/api.hpp"
#include "millsound/drum/bed_io.hpp"

namespace fs = std::filesystem;
using millsound::drum::Bed;
using millsound::drum::parse_scene;
using millsound::drum::Scene;
using millsound::testutil::contains;
using millsound::testutil::error_of;
using millsound::testutil::read_file;
using millsound::testutil::ScratchDir;
using millsound::testutil::run_options;
using millsound::testutil::small_drum;

namespace {

void write(const fs::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
}

/// A LAMMPS data file (atom_style sphere) of the given "x y z" rows, d = 12.7 mm, ρ = 7800, periodic z over 4d.
std::string data_file(const std::vector<std::array<double, 3>>& xyz, double diameter = 0.0127, double density = 7800.0,
                      double z_hi = 0.0508) {
  std::string s = "test bed\n\n" + std::to_string(xyz.size()) + " atoms\n1 atom types\n\n-0.2 0.2 xlo xhi\n-0.2 0.2 ylo yhi\n0 " +
                  std::to_string(z_hi) + " zlo zhi\n\nAtoms # sphere\n\n";
  char buf[256];
  for (std::size_t i = 0; i < xyz.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%zu 1 %.17g %.17g %.17g %.17g %.17g\n", i + 1, diameter, density, xyz[i][0], xyz[i][1], xyz[i][2]);
    s += buf;
  }
  return s;
}

/// The error a scene with drum.initial_state = `file` gets when it starts (empty when it starts).
std::string start_error(const fs::path& file, const std::string& drum_keys = "") {
  const Scene s = parse_scene(small_drum(0.35, drum_keys), "bed.toml", {{"drum.initial_state", file.string()}});
  return error_of([&] { (void)millsound::drum::load_initial_state(s); });
}

}  // namespace

TEST(Bed, NativeRoundTripContinuesBitwise) {
  // run A: fill, settle 0.05 s, rotate, record — writing its settled bed; run B starts from A's settled.msbed
  // with no settling of its own: its rotation and recording must be A's to the last bit
  ScratchDir dir("bed_native");
  const std::string scene = small_drum(0.35, "rpm = 45\nramp_s = 0.02\n", "steady = \"fixed\"\nsteady_s = 0.05\nrecord_s = 0.05\n",
                                       "[impacts]\nmin_normal_velocity_mps = 0.05\n[output]\nbeds = \"both\"\nmonitors_every = 50\n");
  const Scene a = parse_scene(scene, "rt.toml", {{"time.settle_s", "0.05"}});
  const auto ja = millsound::run(a, run_options(dir / "a"));
  ASSERT_TRUE(fs::exists(dir / "a" / "settled.msbed"));
  const Scene b = parse_scene(scene, "rt.toml", {{"time.settle_s", "0"}, {"drum.initial_state", (dir / "a" / "settled.msbed").string()}});
  const auto jb = millsound::run(b, run_options(dir / "b"));
  EXPECT_EQ(jb["bed"]["method"], "import");
  EXPECT_EQ(jb["bed"]["format"], "millsound bed");
  EXPECT_EQ(jb["bed"]["start_time_s"].get<double>(), ja["phases"][1]["simulated_s"].get<double>());  // B continues A's clock
  ASSERT_GT(ja["onsets"].get<long>(), 10);
  EXPECT_EQ(read_file(dir / "a" / "impacts.csv"), read_file(dir / "b" / "impacts.csv"));
  EXPECT_EQ(read_file(dir / "a" / "final.data"), read_file(dir / "b" / "final.data"));
  EXPECT_EQ(read_file(dir / "a" / "final.msbed"), read_file(dir / "b" / "final.msbed"));
  for (const char* k : {"power_W", "kinetic_energy_J", "e80_J", "onsets_per_s", "axial_velocity_fraction"})
    EXPECT_EQ(ja[k].get<double>(), jb[k].get<double>()) << k;
  EXPECT_EQ(ja["window"], jb["window"]);
  // B samples from its start on: A's rows after the settling, bitwise
  const std::string ma = read_file(dir / "a" / "monitors.csv"), mb = read_file(dir / "b" / "monitors.csv");
  const std::string body_b = mb.substr(mb.find('\n') + 1);
  ASSERT_GT(body_b.size(), 100u);
  EXPECT_EQ(ma.substr(ma.size() - body_b.size()), body_b);
  // the test tells a continuation from a restart: run C from A's settled.data (the same positions, velocities and
  // spins to the last bit, but no contact springs, as any LAMMPS data file) does not continue A
  const Scene c = parse_scene(scene, "rt.toml", {{"time.settle_s", "0"}, {"drum.initial_state", (dir / "a" / "settled.data").string()}});
  millsound::run(c, run_options(dir / "c"));
  EXPECT_NE(read_file(dir / "a" / "impacts.csv"), read_file(dir / "c" / "impacts.csv"));
  EXPECT_NE(read_file(dir / "a" / "final.data"), read_file(dir / "c" / "final.data"));
}

TEST(Bed, DataFileReadsBackToTheSameDoubles) {
  // settled.data holds what settled.msbed holds, at %.17g: every position, velocity and angular velocity
  // reads back to the same double (the springs and the storage order are what a data file cannot carry)
  ScratchDir dir("bed_data");
  const Scene s = parse_scene(small_drum(0.35, "", "settle_s = 0.03\nsteady = \"fixed\"\nsteady_s = 0\nrecord_s = 0\n",
                                         "[impacts]\nenabled = false\n[output]\nbeds = \"both\"\n"), "data.toml");
  millsound::run(s, run_options(dir / "run"));
  const Bed native = millsound::drum::read_bed(dir / "run" / "settled.msbed");
  const millsound::kernels::Engine engine = millsound::drum::engine_from_bed(native, s);
  const Bed exact = millsound::drum::bed_from_engine(engine, false);
  const Bed data = millsound::drum::read_bed(dir / "run" / "settled.data");
  EXPECT_EQ(data.format, millsound::drum::BedFormat::lammps_data);
  ASSERT_TRUE(data.has_velocities && data.has_angular_velocities);
  ASSERT_EQ(data.balls.size(), exact.balls.size());
  std::size_t moving = 0;
  for (std::size_t i = 0; i < data.balls.size(); ++i) {
    const auto &d = data.balls[i], &e = exact.balls[i];
    ASSERT_EQ(d.id, e.id);
    EXPECT_EQ(d.position_m, e.position_m) << d.id;
    EXPECT_EQ(d.velocity_m_s, e.velocity_m_s) << d.id;
    EXPECT_EQ(d.angular_velocity_rad_s, e.angular_velocity_rad_s) << d.id;
    EXPECT_EQ(d.radius_m, 0.00635);
    EXPECT_EQ(d.density_kg_m3, 7800.0);
    moving += d.velocity_m_s.x != 0.0;
  }
  EXPECT_GT(moving, data.balls.size() / 2);  // a settling bed still moves a little: the test is not of zeros
  // and the engine a run starts from holds exactly these values (before its first step)
  const Scene from = parse_scene(small_drum(0.35), "from.toml", {{"drum.initial_state", (dir / "run" / "settled.data").string()}});
  const millsound::drum::InitialState start = millsound::drum::load_initial_state(from);
  const Bed started = millsound::drum::bed_from_engine(start.engine, false);
  for (std::size_t i = 0; i < started.balls.size(); ++i) {
    EXPECT_EQ(started.balls[i].velocity_m_s, exact.balls[i].velocity_m_s);
    EXPECT_EQ(started.balls[i].position_m.x, exact.balls[i].position_m.x);
  }
}

TEST(Bed, ReadsDumpsAndSnapshots) {
  ScratchDir dir("bed_read");
  // a LIGGGHTS/LAMMPS dump: two frames, the last is read; omegas and radius columns; unknown columns ignored
  write(dir / "two.dump",
        "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS ff ff pp\n-0.3 0.3\n-0.3 0.3\n0 0.0508\n"
        "ITEM: ATOMS id x y z\n1 0 0 0\n"
        "ITEM: TIMESTEP\n200000\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS ff ff pp\n-0.3 0.3\n-0.3 0.3\n0 0.0508\n"
        "ITEM: ATOMS id type x y z vx vy vz omegax omegay omegaz radius c_extra\n"
        "7 1 0.01 -0.1 0.02 0.5 0 0 0 0 3 0.00635 9\n3 1 -0.02 -0.1 0.03 0 -0.5 0.25 1 0 0 0.00635 9\n");
  const Bed dump = millsound::drum::read_bed(dir / "two.dump");
  EXPECT_EQ(dump.format, millsound::drum::BedFormat::lammps_dump);
  ASSERT_EQ(dump.balls.size(), 2u);
  EXPECT_EQ(dump.balls[0].id, 3u);  // ascending ids
  EXPECT_EQ(dump.balls[0].line, 21u);
  EXPECT_EQ(dump.balls[0].velocity_m_s, (millsound::kernels::Vec3{0, -0.5, 0.25}));
  EXPECT_EQ(dump.balls[1].angular_velocity_rad_s, (millsound::kernels::Vec3{0, 0, 3}));
  EXPECT_EQ(dump.balls[1].radius_m, 0.00635);
  EXPECT_EQ(*dump.z_hi_m, 0.0508);
  // scaled coordinates (dump atom) and diameters
  write(dir / "scaled.dump", "ITEM: TIMESTEP\n5\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS ff ff pp\n-0.2 0.2\n-0.2 0.2\n0 0.0508\n"
                             "ITEM: ATOMS id type xs ys zs diameter\n1 1 0.5 0.25 0.5 0.0127\n");
  const Bed scaled = millsound::drum::read_bed(dir / "scaled.dump");
  EXPECT_NEAR(scaled.balls[0].position_m.y, -0.1, 1e-15);
  EXPECT_NEAR(scaled.balls[0].position_m.z, 0.0254, 1e-15);
  EXPECT_EQ(scaled.balls[0].radius_m, 0.00635);
  EXPECT_FALSE(scaled.has_velocities);
  // a millsound snapshot (final.vtp) of a run: positions, velocities, angular velocities to 9 digits
  const Scene s = parse_scene(small_drum(0.35, "rpm = 45\nramp_s = 0\n", "settle_s = 0.02\nsteady = \"fixed\"\nsteady_s = 0.02\nrecord_s = 0\n",
                                         "[impacts]\nenabled = false\n[output]\nbeds = \"data\"\n"), "vtp.toml");
  millsound::run(s, run_options(dir / "run"));
  const Bed vtp = millsound::drum::read_bed(dir / "run" / "final.vtp");
  const Bed data = millsound::drum::read_bed(dir / "run" / "final.data");
  EXPECT_EQ(vtp.format, millsound::drum::BedFormat::vtp);
  ASSERT_EQ(vtp.balls.size(), data.balls.size());
  ASSERT_TRUE(vtp.has_angular_velocities);
  for (std::size_t i = 0; i < vtp.balls.size(); ++i) {
    ASSERT_EQ(vtp.balls[i].id, data.balls[i].id);
    EXPECT_NEAR(vtp.balls[i].position_m.y, data.balls[i].position_m.y, 1e-9);
    EXPECT_NEAR(vtp.balls[i].velocity_m_s.x, data.balls[i].velocity_m_s.x, 1e-8 * (1.0 + std::fabs(data.balls[i].velocity_m_s.x)));
    EXPECT_NEAR(vtp.balls[i].angular_velocity_rad_s.z, data.balls[i].angular_velocity_rad_s.z,
                1e-8 * (1.0 + std::fabs(data.balls[i].angular_velocity_rad_s.z)));
  }
  // and a run starts from the snapshot (and `millsound bed` writes it as a data file: tests/drum/test_cli.cpp)
  const Scene from = parse_scene(small_drum(0.35), "from.toml", {{"drum.initial_state", (dir / "run" / "final.vtp").string()}});
  EXPECT_EQ(millsound::drum::load_initial_state(from).balls, vtp.balls.size());
}

TEST(Bed, BadBedsAreClearErrors) {
  ScratchDir dir("bed_bad");
  const double d = 0.0127;
  auto file = [&](const std::string& name, const std::string& text) {
    write(dir / name, text);
    return dir / name;
  };
  const std::vector<std::array<double, 3>> two = {{0.0, -0.1, 0.01}, {0.02, -0.1, 0.03}};
  EXPECT_EQ(start_error(file("good.data", data_file(two))), "");
  // overlap beyond the engine's guard (5 % of a radius): both balls named, with their lines
  std::string e = start_error(file("overlap.data", data_file({{0.0, -0.1, 0.01}, {0.9 * d, -0.1, 0.01}})));
  EXPECT_TRUE(contains(e, "overlap.data:") && contains(e, "ball id 1") && contains(e, "ball id 2") && contains(e, "overlap by")) << e;
  // a small overlap below the guard starts (and is reported in summary.json bed.max_overlap_ratio)
  EXPECT_EQ(start_error(file("touch.data", data_file({{0.0, -0.1, 0.01}, {0.99 * d, -0.1, 0.01}}))), "");
  // outside the shell, and overlapping it
  e = start_error(file("outside.data", data_file({{0.0, -0.13, 0.01}})));
  EXPECT_TRUE(contains(e, "outside.data:12: ball id 1") && contains(e, "outside the shell") && contains(e, "drum.diameter_m")) << e;
  e = start_error(file("shell.data", data_file({{0.0, -0.125 + 0.5 * d - 0.001, 0.01}})));
  EXPECT_TRUE(contains(e, "overlaps the shell by")) << e;
  // wrong count against a pinned particle_count
  e = start_error(file("count.data", data_file(two)), "particle_count = 12\n");  // >= kMinDrumParticles, so the count check speaks
  EXPECT_TRUE(contains(e, "2 balls") && contains(e, "drum.particle_count = 12")) << e;
  // wrong size, wrong density
  e = start_error(file("size.data", data_file(two, 0.01)));
  EXPECT_TRUE(contains(e, "size.data:12: ball id 1") && contains(e, "radius 0.005") && contains(e, "particles.diameter_m = 0.01")) << e;
  e = start_error(file("density.data", data_file(two, d, 7850.0)));
  EXPECT_TRUE(contains(e, "particles.density_kg_m3 = 7850")) << e;
  // the periodic length
  e = start_error(file("length.data", data_file(two, d, 7800.0, 0.06)));
  EXPECT_TRUE(contains(e, "drum.length_m = 0.06")) << e;
  // unparseable lines, missing columns, truncated files, foreign atom styles
  std::string text = data_file(two);
  text.replace(text.find("0.029999"), 3, "abc");
  e = start_error(file("nan.data", text));
  EXPECT_TRUE(contains(e, "nan.data:13:") && contains(e, "is not a finite number")) << e;
  e = start_error(file("atomic.data", "t\n\n1 atoms\n1 atom types\n\nAtoms # atomic\n\n1 1 0 -0.1 0.01\n"));
  EXPECT_TRUE(contains(e, "atomic.data:6:") && contains(e, "atom_style sphere")) << e;
  e = start_error(file("columns.data", "t\n\n1 atoms\n1 atom types\n\nAtoms\n\n1 1 0 -0.1 0.01\n"));
  EXPECT_TRUE(contains(e, "columns.data:8:") && contains(e, "5 columns") && contains(e, "id type diameter density x y z")) << e;
  e = start_error(file("short.data", "t\n\n3 atoms\n1 atom types\n\nAtoms\n\n1 1 0.0127 7800 0 -0.1 0.01\n"));
  EXPECT_TRUE(contains(e, "short.data:6:") && contains(e, "3 atoms") && contains(e, "1 lines")) << e;
  e = start_error(file("noheader.data", "t\n\nAtoms\n\n1 1 0.0127 7800 0 -0.1 0.01\n"));
  EXPECT_TRUE(contains(e, "no 'N atoms' line")) << e;
  e = start_error(file("vel.data", data_file(two) + "\nVelocities\n\n1 0 0 0 0 0 0\n9 0 0 0 0 0 0\n"));
  EXPECT_TRUE(contains(e, "vel.data:18:") && contains(e, "atom id 9")) << e;
  e = start_error(file("vel6.data", data_file(two) + "\nVelocities\n\n1 0 0 0 0 0\n2 0 0 0 0 0 0\n"));
  EXPECT_TRUE(contains(e, "vel6.data:17:") && contains(e, "id vx vy vz wx wy wz")) << e;
  e = start_error(file("twice.data", "t\n\n2 atoms\n1 atom types\n\nAtoms\n\n1 1 0.0127 7800 0 -0.1 0.01\n1 1 0.0127 7800 0.02 -0.1 0.03\n"));
  EXPECT_TRUE(contains(e, "twice.data:9:") && contains(e, "appears twice")) << e;
  e = start_error(file("bonds.data", "t\n\n2 atoms\n1 bonds\n1 atom types\n\nAtoms\n\n"));
  EXPECT_TRUE(contains(e, "bonds.data:4:") && contains(e, "spheres only")) << e;
  const std::string dump_head = "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS ff ff pp\n-0.2 0.2\n-0.2 0.2\n0 0.0508\n";
  e = start_error(file("noz.dump", dump_head + "ITEM: ATOMS id x y vx\n1 0 -0.1 0\n"));
  EXPECT_TRUE(contains(e, "noz.dump:9:") && contains(e, "missing column z")) << e;
  e = start_error(file("novy.dump", dump_head + "ITEM: ATOMS id x y z vx vz\n1 0 -0.1 0.01 0 0\n"));
  EXPECT_TRUE(contains(e, "missing column vy") && contains(e, "give all of vx vy vz")) << e;
  e = start_error(file("cut.dump", "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS ff ff pp\n-0.2 0.2\n-0.2 0.2\n0 0.0508\n"
                                   "ITEM: ATOMS id x y z\n1 0 -0.1 0.01\n"));
  EXPECT_TRUE(contains(e, "cut.dump:9:") && contains(e, "truncated")) << e;
  e = start_error(file("cols.dump", dump_head + "ITEM: ATOMS id x y z\n1 0 -0.1\n"));
  EXPECT_TRUE(contains(e, "cols.dump:10:") && contains(e, "3 columns")) << e;
  e = start_error(dir / "missing.data");
  EXPECT_TRUE(contains(e, "missing.data: cannot open")) << e;
  e = start_error(file("empty.data", ""));
  EXPECT_TRUE(contains(e, "empty file")) << e;
  // a native bed under another time step / drum: refused, naming the key and the way out (convert to data)
  const Scene s = parse_scene(small_drum(0.35, "", "settle_s = 0.01\nsteady = \"fixed\"\nsteady_s = 0\nrecord_s = 0\n",
                                         "[impacts]\nenabled = false\n[output]\nbeds = \"native\"\n"), "native.toml");
  millsound::run(s, run_options(dir / "run"));
  const fs::path msbed = dir / "run" / "settled.msbed";
  EXPECT_EQ(start_error(msbed), "");
  const Scene other = parse_scene(small_drum(0.35), "o.toml", {{"drum.initial_state", msbed.string()}, {"time.dt_s", "1e-5"}});
  e = error_of([&] { (void)millsound::drum::load_initial_state(other); });
  EXPECT_TRUE(contains(e, "time.dt_s") && contains(e, "millsound bed SCENE --from")) << e;
  std::string damaged = read_file(msbed);
  damaged[damaged.size() / 2] ^= 1;
  e = start_error(file("damaged.msbed", damaged));
  EXPECT_TRUE(contains(e, "damaged millsound bed")) << e;
  e = start_error(file("cut.msbed", read_file(msbed).substr(0, 2000)));
  EXPECT_TRUE(contains(e, "truncated or damaged")) << e;
  // through run(): the error, and nothing written
  const Scene bad = parse_scene(small_drum(0.35), "bad.toml", {{"drum.initial_state", (dir / "overlap.data").string()}});
  EXPECT_TRUE(contains(error_of([&] { millsound::run(bad, run_options(dir / "bad_out")); }), "overlap by"));
  EXPECT_FALSE(fs::exists(dir / "bad_out"));
}

TEST(Bed, FillsMakeTruly3DBeds) {
  // The old peer decks started from a lattice with layer spacing d along the axis: the balls stay in 4 axial
  // planes with v_z = 0 to the last bit, however long the drum turns (a 2D system in disguise). A 3D bed has
  // little axial layering (bed.hpp axial_layering: 1 for balls in planes, ~√(π/4N) ≈ 0.04 at random)
  // and moves along the axis (axial_velocity_fraction √(Σv_z²/Σ|v|²)). Thresholds, with the values measured
  // on this drum (≈ 500 balls, seeds 1–5):
  //   settled bed              layering < 0.5    compact 0.11–0.26 (the lattice's remnant), pour 0.02–0.08, lattice 1.00
  //   after 0.35 s of rotation layering < 0.15   compact, pour 0.02–0.03;  lattice 1.00
  //                            axial fraction > 0.1   compact, pour 0.21–0.23;  lattice 0 exactly
  ScratchDir dir("bed_3d");
  const std::string scene = small_drum(0.35, "rpm = 45\nramp_s = 0\n", "settle_s = 0.1\nsteady = \"fixed\"\nsteady_s = 0.3\nrecord_s = 0.05\n",
                                       "[impacts]\nenabled = false\n[output]\nbeds = \"data\"\n");
  // the old decks' lattice: layers exactly at z = (k + ½) d, each a square lattice of spacing 1.03 d, alternate
  // layers offset by half a cell (as drum::fill_sites without its axial jitter); the lower half of the drum
  const double d = 0.0127, spacing = 1.03 * d, r_max = 0.125 - 0.6 * d;
  std::vector<std::array<double, 3>> lattice;
  for (int k = 0; k < 4; ++k)
    for (int j = -10; j <= 0; ++j)
      for (int i = -10; i <= 10; ++i) {
        const double off = (k % 2) ? 0.5 * spacing : 0.0, x = i * spacing + off, y = j * spacing + off;
        if (std::hypot(x, y) <= r_max && y < 0.0) lattice.push_back({x, y, (k + 0.5) * d});
      }
  write(dir / "lattice.data", data_file(lattice));
  struct Case {
    const char* name;
    std::vector<millsound::drum::Override> set;
  };
  const Case cases[] = {{"compact", {{"drum.fill", "compact"}}},
                        {"pour", {{"drum.fill", "pour"}}},
                        {"lattice", {{"drum.initial_state", (dir / "lattice.data").string()}}}};
  for (const Case& c : cases) {
    const auto j = millsound::run(parse_scene(scene, "3d.toml", c.set), run_options(dir / c.name));
    const double settled = j["bed"]["axial_layering"].get<double>(), axial = j["axial_velocity_fraction"].get<double>();
    const Bed final_bed = millsound::drum::read_bed(dir / c.name / "final.data");
    const millsound::kernels::Engine e = millsound::drum::engine_from_bed(final_bed, parse_scene(scene, "3d.toml"));
    const double turned = millsound::drum::axial_layering(e.particles(), 4 * d);
    std::printf("%-8s %zu balls: layering settled %.3f, after 0.35 s of rotation %.3f; axial velocity fraction %.3f\n", c.name,
                final_bed.balls.size(), settled, turned, axial);
    if (std::string(c.name) == "pour") {  // the nominal count (φ = 0.6), poured: FL measured, 0.333 here
      EXPECT_EQ(j["bed"]["method"], "pour");
      EXPECT_EQ(j["particles"], j["particles_nominal"]);
      EXPECT_NEAR(j["fill_level"].get<double>(), 0.35, 0.035);
    }
    if (std::string(c.name) == "lattice") {
      EXPECT_GT(settled, 0.99);
      EXPECT_GT(turned, 0.99);
      EXPECT_EQ(axial, 0.0);  // no contact between two planes has an axial component
    } else {
      EXPECT_LT(settled, 0.5) << c.name;
      EXPECT_LT(turned, 0.15) << c.name;
      EXPECT_GT(axial, 0.1) << c.name;
    }
  }
}

TEST(Bed, PourRefusesWhatDoesNotFitAtRandom) {
  // random insertion jams near a solid fraction of 0.35 of the drum: FL 0.85 at φ = 0.6 does not fit
  const Scene s = parse_scene(small_drum(0.85, "fill = \"pour\"\n"), "pour.toml");
  const std::string e = error_of([&] { (void)millsound::drum::pour_sites(s, millsound::drum::fill_particle_count(s)); });
  EXPECT_TRUE(contains(e, "pour.toml: drum.fill = \"pour\"") && contains(e, "do not fit this drum at random") &&
              contains(e, "drum.fill = \"compact\"")) << e;
}

TEST(Bed, SizeMixtureCompactFillRefusedWithThePourAsTheWayOutAndThePourPlacesItMixed) {
  // 12.7 + 25.4 mm, 50/50 by mass: the compact fill's lattice is spaced by the largest ball (1.03 × 25.4 mm), so
  // FL 0.5 needs more balls than it has sites; the pour inserts at random and is not bound by that lattice
  // (the paper's size mixture, drum/scenes/sweeps/paper_mixture.toml, was refused by the lattice check before).
  const std::string mixture = "[particles.size_distribution]\ndiameters_m = [0.0127, 0.0254]\nfractions = [0.5, 0.5]\nbasis = \"mass\"\n";
  const Scene compact = parse_scene(small_drum(0.5, "", "", mixture), "mixture.toml");
  ASSERT_GT(millsound::drum::fill_particle_count(compact), millsound::drum::fill_site_count(compact));
  const std::string e = error_of([&] { millsound::check_start(compact); });
  EXPECT_TRUE(contains(e, "mixture.toml: drum.fill_level") && contains(e, "do not fit the filling lattice") &&
              contains(e, "drum.fill = \"pour\"")) << e;
  const Scene poured = parse_scene(small_drum(0.5, "fill = \"pour\"\n", "", mixture), "mixture.toml");
  EXPECT_NO_THROW(millsound::drum::check_fill(poured));  // the lattice does not bound the pour
  // and the pour places them all (in random order with the rising ceiling it jammed: 4705 of 5063 in the
  // paper's drum), the two sizes mixed in height: big and small balls' mean heights within 0.1 R of each other
  EXPECT_NO_THROW(millsound::check_start(poured));
  const auto balls = millsound::drum::pour_sites(poured, millsound::drum::fill_particle_count(poured));
  ASSERT_EQ(static_cast<std::int64_t>(balls.size()), millsound::drum::fill_particle_count(poured));
  double y_big = 0.0, y_small = 0.0;
  int n_big = 0, n_small = 0;
  for (const auto& b : balls) (b.radius_m > 0.01 ? (y_big += b.position_m.y, ++n_big) : (y_small += b.position_m.y, ++n_small));
  ASSERT_GT(n_big, 0);
  ASSERT_GT(n_small, 7 * n_big);  // 50/50 by mass at a size ratio 2: 8 small balls per big one
  EXPECT_LT(std::fabs(y_big / n_big - y_small / n_small), 0.1 * 0.125);
}
