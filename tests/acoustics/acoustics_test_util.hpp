#pragma once
// Helpers shared by the acoustics tests.
#include <cmath>
#include <filesystem>
#include <random>
#include <string>

#include <Eigen/Dense>

#include "millsound/acoustics/config.hpp"
#include "millsound/acoustics/impacts.hpp"
#include "millsound/acoustics/signal.hpp"
#include "../common/test_util.hpp"

namespace millsound::acoustics::testing {

/// A fresh empty directory under the system temp dir, removed by the destructor (tests/common).
using TempDir = millsound::testutil::ScratchDir;

/// Config with one shell sensor at theta = 0, axial = 0 and the reference impact equal to the body.
inline AcousticsConfig one_sensor_config() {
  AcousticsConfig config;
  config.sensors = {Sensor{"s0", SensorMount::shell, 0.0, 0.0, 0.0, 0.0}};
  config.delta_threshold = 0.0;
  return config;
}

/// An impact of the reference ball at the reference speed (so the amplitude scale is exactly 1).
inline Impact reference_impact(double t_s, double theta_rad = 0.0, double axial_m = 0.0) {
  Impact impact;
  impact.t_s = t_s;
  impact.theta_rad = theta_rad;
  impact.axial_m = axial_m;
  impact.vn_mps = ReferenceImpact{}.speed_mps;
  return impact;
}

/// rows x cols values drawn uniformly from [lo, hi) (mt19937_64 of `seed`, row by row): regression designs.
inline Eigen::MatrixXd random_uniform_matrix(Eigen::Index rows, Eigen::Index cols, unsigned seed, double lo, double hi) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(lo, hi);
  Eigen::MatrixXd m(rows, cols);
  for (Eigen::Index r = 0; r < rows; ++r)
    for (Eigen::Index c = 0; c < cols; ++c) m(r, c) = u(rng);
  return m;
}

/// max_n |a_n - b_n| / max_n |b_n| over all channels.
inline double max_relative_error(const Signal& a, const Signal& b) {
  double diff = 0.0, scale = 0.0;
  for (std::size_t i = 0; i < b.data.size(); ++i) {
    diff = std::max(diff, std::abs(a.data[i] - b.data[i]));
    scale = std::max(scale, std::abs(b.data[i]));
  }
  return diff / scale;
}

}  // namespace millsound::acoustics::testing
