// Impact-list CSV: exact round trip, foreign DEM exports, and clear errors on bad files.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <numbers>
#include <random>

#include "acoustics_test_util.hpp"
#include "millsound/acoustics/impacts.hpp"

namespace millsound::acoustics {
namespace {

void write_text(const std::filesystem::path& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

std::string error_of(const std::filesystem::path& path, const ImpactCsvOptions& options = {}) {
  try {
    read_impacts_csv(path, options);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(ImpactsCsv, RoundTripIsBitExact) {
  testing::TempDir dir("roundtrip");
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  ImpactList list;
  for (int k = 0; k < 500; ++k) {
    Impact i;
    i.t_s = 4.0 + u(rng);
    i.particle = static_cast<ParticleId>(k * 7919u);
    i.x_m = u(rng) / 3;
    i.y_m = u(rng) * 1e-7;
    i.z_m = u(rng) * 1e12;
    i.theta_rad = u(rng) * std::numbers::pi;
    i.axial_m = u(rng);
    i.vn_mps = std::abs(u(rng)) + 1e-300;
    i.vt_mps = u(rng);
    i.energy_J = std::abs(u(rng));
    i.peak_force_N = std::abs(u(rng)) * 1e4;
    i.duration_s = std::abs(u(rng)) * 1e-5;
    i.counted = k % 3 == 0 ? 0 : 1;
    list.push_back(i);
  }
  const auto path = dir.path() / "impacts.csv";
  write_impacts_csv(path, list);
  const ImpactList back = read_impacts_csv(path);
  ASSERT_EQ(back.size(), list.size());
  for (std::size_t k = 0; k < list.size(); ++k) {
    const Impact a = list.row(k), b = back.row(k);
    EXPECT_EQ(std::memcmp(&a.t_s, &b.t_s, sizeof(double)), 0);
    EXPECT_EQ(a.particle, b.particle);
    EXPECT_EQ(a.x_m, b.x_m);
    EXPECT_EQ(a.y_m, b.y_m);
    EXPECT_EQ(a.z_m, b.z_m);
    EXPECT_EQ(a.theta_rad, b.theta_rad);
    EXPECT_EQ(a.axial_m, b.axial_m);
    EXPECT_EQ(a.vn_mps, b.vn_mps);
    EXPECT_EQ(a.vt_mps, b.vt_mps);
    EXPECT_EQ(a.energy_J, b.energy_J);
    EXPECT_EQ(a.peak_force_N, b.peak_force_N);
    EXPECT_EQ(a.duration_s, b.duration_s);
    EXPECT_EQ(a.counted, b.counted);
  }
  // Only the final file remains (no temp files).
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir.path()), std::filesystem::directory_iterator()), 1);
}

TEST(ImpactsCsv, ForeignExportWithExtraAndReorderedColumns) {
  testing::TempDir dir("foreign");
  const auto path = dir.path() / "liggghts.csv";
  write_text(path,
             "# exported from another DEM code\r\n"
             "step, vn_mps ,id,axial_m,t_s,theta_rad,force_extra\r\n"
             "100,1.5,3,0.01,0.002,0.5,99\r\n"
             "\r\n"
             "200,0.05,4,-0.02,0.001,-1e-1,1e3\r\n");
  ImpactCsvOptions options;
  options.particle_mass_kg = 2.0;
  options.impact_threshold_mps = 0.1;
  const ImpactList list = read_impacts_csv(path, options);
  ASSERT_EQ(list.size(), 2u);
  EXPECT_DOUBLE_EQ(list.t_s[0], 0.002);
  EXPECT_DOUBLE_EQ(list.vn_mps[0], 1.5);
  EXPECT_DOUBLE_EQ(list.axial_m[1], -0.02);
  EXPECT_DOUBLE_EQ(list.theta_rad[1], -0.1);
  EXPECT_DOUBLE_EQ(list.energy_J[0], 0.5 * 2.0 * 1.5 * 1.5);  // E = 1/2 m v^2 filled in from the mass
  EXPECT_EQ(list.counted[0], 1);
  EXPECT_EQ(list.counted[1], 0);  // below the 0.1 m/s threshold
  EXPECT_EQ(list.particle[0], 0u);  // 'id' is not 'particle': ignored
}

TEST(ImpactsCsv, LabPointsAndEnergyOnly) {
  testing::TempDir dir("xyz");
  const auto path = dir.path() / "xyz.csv";
  write_text(path, "t_s,x_m,y_m,z_m,energy_J\n0.5,0,0.3,0.07,0.04\n");
  ImpactCsvOptions options;
  options.particle_mass_kg = 0.02;
  options.omega_rad_per_s = 1.0;
  options.drum_angle0_rad = 0.25;
  const ImpactList list = read_impacts_csv(path, options);
  ASSERT_EQ(list.size(), 1u);
  // lab angle pi/2 minus the drum angle 0.25 + 1.0 * 0.5
  EXPECT_NEAR(list.theta_rad[0], std::numbers::pi / 2 - 0.75, 1e-15);
  EXPECT_DOUBLE_EQ(list.axial_m[0], 0.07);
  EXPECT_NEAR(list.vn_mps[0], 2.0, 1e-15);  // sqrt(2 E / m)
  EXPECT_NE(error_of(path).find("particle mass"), std::string::npos);  // energy without a mass is refused
}

TEST(ImpactsCsv, BadFilesGiveClearErrors) {
  testing::TempDir dir("bad");
  const auto p = dir.path() / "bad.csv";
  write_text(p, "");
  EXPECT_NE(error_of(p).find("empty"), std::string::npos) << error_of(p);
  write_text(p, "theta_rad,axial_m,vn_mps\n0,0,1\n");
  EXPECT_NE(error_of(p).find("'t_s'"), std::string::npos) << error_of(p);
  write_text(p, "t_s,vn_mps\n0,1\n");
  EXPECT_NE(error_of(p).find("impact point"), std::string::npos) << error_of(p);
  write_text(p, "t_s,theta_rad,axial_m\n0,0,0\n");
  EXPECT_NE(error_of(p).find("vn_mps"), std::string::npos) << error_of(p);
  write_text(p, "t_s,theta_rad,axial_m,vn_mps\n0,0,0,1\n0.1,abc,0,1\n");
  std::string e = error_of(p);
  EXPECT_NE(e.find("line 3"), std::string::npos) << e;
  EXPECT_NE(e.find("'theta_rad'"), std::string::npos) << e;
  EXPECT_NE(e.find("abc"), std::string::npos) << e;
  write_text(p, "t_s,theta_rad,axial_m,vn_mps\n0,0,0,1\n0.1,0,0");
  e = error_of(p);
  EXPECT_NE(e.find("line 3"), std::string::npos) << e;
  EXPECT_NE(e.find("truncated"), std::string::npos) << e;
  write_text(p, "t_s,theta_rad,axial_m,vn_mps\n0,0,0,nan\n");
  EXPECT_NE(error_of(p).find("not a finite number"), std::string::npos) << error_of(p);
  write_text(p, "t_s,theta_rad,axial_m,vn_mps\n0,0,0,-2\n");
  EXPECT_NE(error_of(p).find("vn_mps"), std::string::npos) << error_of(p);
  write_text(p, "t_s,theta_rad,axial_m,vn_mps\n0,0,0,1,5\n");
  EXPECT_NE(error_of(p).find("more cells"), std::string::npos) << error_of(p);
  EXPECT_NE(error_of(dir.path() / "missing.csv").find("cannot open"), std::string::npos);
  write_text(p, "t_s,theta_rad,axial_m,vn_mps\n");  // header only: a valid, empty list
  EXPECT_EQ(read_impacts_csv(p).size(), 0u);
}

}  // namespace
}  // namespace millsound::acoustics
