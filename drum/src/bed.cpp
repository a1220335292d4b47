// Measurements of a bed in the drum (fill level, solid fraction, rotation, free surface, flight, the balls on the
// shell) and its VTK snapshot (bed.hpp); the drum's Froude number and Ω from rpm (scene.hpp).
#include "bed.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include "millsound/drum/output.hpp"
#include "millsound/kernels/laws.hpp"

namespace millsound::drum {

double segment_area_below(double radius_m, double h) {
  h = std::clamp(h, -radius_m, radius_m);
  return radius_m * radius_m * std::acos(h / radius_m) - h * std::sqrt(radius_m * radius_m - h * h);
}

double measure_fill_level(const kernels::ParticleView& p, double drum_radius_m) {
  if (p.size() == 0) return 0.0;
  double d = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) d = std::max(d, 2.0 * p.radius(static_cast<kernels::ParticleIndex>(i)));
  const int bins = static_cast<int>(std::ceil(2.0 * drum_radius_m / d));
  std::vector<double> top(static_cast<std::size_t>(bins), -2.0 * drum_radius_m);
  std::vector<int> filled(static_cast<std::size_t>(bins), 0);
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto k = std::clamp(static_cast<int>((p.x[i] + drum_radius_m) / d), 0, bins - 1);
    top[static_cast<std::size_t>(k)] = std::max(top[static_cast<std::size_t>(k)], p.y[i] + p.radius(static_cast<kernels::ParticleIndex>(i)));
    filled[static_cast<std::size_t>(k)] = 1;
  }
  // area under the surface profile, inside the circle: Σ_bins (top − shell bottom) × bin width
  double area = 0.0;
  for (int k = 0; k < bins; ++k) {
    if (!filled[static_cast<std::size_t>(k)]) continue;
    const double x0 = -drum_radius_m + k * d, x1 = std::min(drum_radius_m, x0 + d);
    // exact segment area of the bin's slice below its top: integrate the chord column over [x0, x1]
    const double h = std::min(top[static_cast<std::size_t>(k)], drum_radius_m);
    constexpr int sub = 16;
    for (int q = 0; q < sub; ++q) {
      const double x = x0 + (q + 0.5) * (x1 - x0) / sub;
      const double floor_y = -std::sqrt(std::max(0.0, drum_radius_m * drum_radius_m - x * x));
      const double ceil_y = -floor_y;
      area += std::max(0.0, std::min(h, ceil_y) - floor_y) * (x1 - x0) / sub;
    }
  }
  return area / (std::numbers::pi * drum_radius_m * drum_radius_m);
}

FillMeasure measure_fill(const kernels::ParticleView& p, double drum_radius_m, double length_m) {
  FillMeasure f;
  f.envelope_fill_level = measure_fill_level(p, drum_radius_m);
  f.fill_level = f.envelope_fill_level;
  if (p.size() == 0) return f;
  double d = 0.0, solid = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double r = p.radius(static_cast<kernels::ParticleIndex>(i));
    d = std::max(d, 2.0 * r);
    solid += 4.0 / 3.0 * std::numbers::pi * r * r * r;
  }
  // the ball-top profile in bins of width d (as measure_fill_level)
  const int bins = static_cast<int>(std::ceil(2.0 * drum_radius_m / d));
  std::vector<double> top(static_cast<std::size_t>(bins), -2.0 * drum_radius_m);
  auto bin_of = [&](double x) { return static_cast<std::size_t>(std::clamp(static_cast<int>((x + drum_radius_m) / d), 0, bins - 1)); };
  for (std::size_t i = 0; i < p.size(); ++i)
    top[bin_of(p.x[i])] = std::max(top[bin_of(p.x[i])], p.y[i] + p.radius(static_cast<kernels::ParticleIndex>(i)));
  // interior: inside the circle of radius R − 2d, below the profile − 2d
  const double inner = drum_radius_m - 2.0 * d;
  if (inner <= 0.0) return f;
  auto ceiling = [&](double x) { return top[bin_of(x)] - 2.0 * d; };
  double core_volume = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double x = p.x[i], y = p.y[i];
    if (x * x + y * y < inner * inner && y < ceiling(x)) {
      const double r = p.radius(static_cast<kernels::ParticleIndex>(i));
      core_volume += 4.0 / 3.0 * std::numbers::pi * r * r * r;
    }
  }
  double core_area = 0.0;  // midpoint rule over x, 16 columns per bin; y from the inner circle's bottom to the ceiling
  const int columns = 16 * bins;
  const double w = 2.0 * inner / columns;
  for (int q = 0; q < columns; ++q) {
    const double x = -inner + (q + 0.5) * w;
    const double half = std::sqrt(std::max(0.0, inner * inner - x * x));
    core_area += std::max(0.0, std::min(ceiling(x), half) + half) * w;
  }
  if (core_area < 10.0 * d * d || core_volume <= 0.0) return f;
  f.bulk_solid_fraction = core_volume / (core_area * length_m);
  f.fill_level = solid / (f.bulk_solid_fraction * std::numbers::pi * drum_radius_m * drum_radius_m * length_m);
  return f;
}

double bed_angular_velocity(const kernels::ParticleView& p) {
  double num = 0.0, den = 0.0;  // fixed-order sums (deterministic)
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double m = p.mass(static_cast<kernels::ParticleIndex>(i));
    num += m * (p.x[i] * p.vy[i] - p.y[i] * p.vx[i]);
    den += m * (p.x[i] * p.x[i] + p.y[i] * p.y[i]);
  }
  return den > 0.0 ? num / den : 0.0;
}

double shell_layer_angular_velocity(const kernels::ParticleView& p, double drum_radius_m) {
  double sum = 0.0;  // fixed-order sum (deterministic)
  std::size_t n = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double r2 = p.x[i] * p.x[i] + p.y[i] * p.y[i];
    const double shell_gap = drum_radius_m - std::sqrt(r2);
    if (shell_gap > 3.0 * p.radius(static_cast<kernels::ParticleIndex>(i))) continue;
    sum += (p.x[i] * p.vy[i] - p.y[i] * p.vx[i]) / r2;
    ++n;
  }
  return n ? sum / static_cast<double>(n) : 0.0;
}

double free_surface_angle(const kernels::ParticleView& p, double drum_radius_m) {
  if (p.size() == 0) return 0.0;
  double d = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) d = std::max(d, 2.0 * p.radius(static_cast<kernels::ParticleIndex>(i)));
  const double w = 2.0 * d;
  const int bins = static_cast<int>(std::ceil(2.0 * drum_radius_m / w));
  std::vector<double> top(static_cast<std::size_t>(bins), -std::numeric_limits<double>::infinity());
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto k = static_cast<std::size_t>(std::clamp(static_cast<int>((p.x[i] + drum_radius_m) / w), 0, bins - 1));
    top[k] = std::max(top[k], p.y[i] + p.radius(static_cast<kernels::ParticleIndex>(i)));
  }
  double sx = 0.0, sy = 0.0, sxx = 0.0, sxy = 0.0;  // least-squares line through (bin centre, surface height)
  int n = 0;
  for (int k = 0; k < bins; ++k) {
    const double x = -drum_radius_m + (k + 0.5) * w, y = top[static_cast<std::size_t>(k)];
    if (!std::isfinite(y) || std::hypot(x, y) > drum_radius_m - 3.0 * d) continue;
    sx += x, sy += y, sxx += x * x, sxy += x * y, ++n;
  }
  if (n < 3) return 0.0;
  const double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  return std::atan(slope);
}

double corotating_fraction(const kernels::ParticleView& p, double omega_rad_s) {
  if (p.size() == 0 || omega_rad_s == 0.0) return 0.0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double r2 = p.x[i] * p.x[i] + p.y[i] * p.y[i];
    if (r2 > 0.0 && (p.x[i] * p.vy[i] - p.y[i] * p.vx[i]) / r2 > 0.5 * omega_rad_s) ++n;
  }
  return static_cast<double>(n) / static_cast<double>(p.size());
}

double airborne_fraction(const kernels::ParticleView& p, double drum_radius_m, double length_m) {
  const std::size_t n = p.size();
  if (n == 0) return 0.0;
  double d = 0.0;
  for (std::size_t i = 0; i < n; ++i) d = std::max(d, 2.0 * p.radius(static_cast<kernels::ParticleIndex>(i)));
  const double reach = kAirborneNeighbourRadius * d, reach2 = reach * reach;
  // cells of edge >= reach over the drum's square section and the periodic length: a neighbour within reach is
  // in one of the 27 cells around a ball's own (fewer distinct z cells when the length holds fewer than 3)
  const int nxy = std::max(1, static_cast<int>(2.0 * drum_radius_m / reach));
  const int nz = length_m > 0.0 ? std::max(1, static_cast<int>(length_m / reach)) : 1;
  const double cxy = 2.0 * drum_radius_m / nxy, cz = length_m > 0.0 ? length_m / nz : 1.0;
  auto wrap_z = [&](double z) { return length_m > 0.0 ? z - length_m * std::floor(z / length_m) : 0.0; };
  auto cell_xy = [&](double v) { return std::clamp(static_cast<int>((v + drum_radius_m) / cxy), 0, nxy - 1); };
  auto cell_z = [&](double z) { return std::clamp(static_cast<int>(wrap_z(z) / cz), 0, nz - 1); };
  const std::size_t cells = static_cast<std::size_t>(nxy) * nxy * nz;
  std::vector<std::uint32_t> start(cells + 1, 0), order(n);
  std::vector<std::uint32_t> cell_of(n);
  for (std::size_t i = 0; i < n; ++i) {
    cell_of[i] = static_cast<std::uint32_t>((static_cast<std::size_t>(cell_z(p.z[i])) * nxy + cell_xy(p.y[i])) * nxy + cell_xy(p.x[i]));
    ++start[cell_of[i] + 1];
  }
  for (std::size_t c = 0; c < cells; ++c) start[c + 1] += start[c];
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < n; ++i) order[fill[cell_of[i]]++] = static_cast<std::uint32_t>(i);
  }
  const int z_offsets = std::min(nz, 3);  // distinct z cells: -1, 0, +1 (wrapped), fewer when nz < 3
  std::size_t airborne = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double ri = p.radius(static_cast<kernels::ParticleIndex>(i));
    if (drum_radius_m - std::hypot(p.x[i], p.y[i]) - ri <= 0.5 * d) continue;  // on or near the shell
    const int ix = cell_xy(p.x[i]), iy = cell_xy(p.y[i]), iz = cell_z(p.z[i]);
    int neighbours = 0;
    for (int oz = 0; oz < z_offsets && neighbours <= kAirborneMaxNeighbours; ++oz) {
      const int kz = ((iz + (oz == 0 ? 0 : oz == 1 ? 1 : -1)) % nz + nz) % nz;
      for (int ky = std::max(0, iy - 1); ky <= std::min(nxy - 1, iy + 1); ++ky)
        for (int kx = std::max(0, ix - 1); kx <= std::min(nxy - 1, ix + 1); ++kx) {
          const std::size_t c = (static_cast<std::size_t>(kz) * nxy + ky) * nxy + kx;
          for (std::uint32_t q = start[c]; q < start[c + 1]; ++q) {
            const std::uint32_t j = order[q];
            if (j == i) continue;
            double dz = p.z[j] - p.z[i];
            if (length_m > 0.0) dz -= length_m * std::round(dz / length_m);  // minimum image along the axis
            const double dx = p.x[j] - p.x[i], dy = p.y[j] - p.y[i];
            if (dx * dx + dy * dy + dz * dz < reach2) ++neighbours;
          }
        }
    }
    if (neighbours <= kAirborneMaxNeighbours) ++airborne;
  }
  return static_cast<double>(airborne) / static_cast<double>(n);
}

double axial_layering(const kernels::ParticleView& p, double length_m) {
  if (p.size() == 0 || !(length_m > 0.0)) return 0.0;
  double d = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) d = std::max(d, 2.0 * p.radius(static_cast<kernels::ParticleIndex>(i)));
  const int modes = std::max(1, static_cast<int>(std::lround(length_m / d)));
  double worst = 0.0;
  for (int k = 1; k <= modes; ++k) {
    double c = 0.0, s = 0.0;  // fixed-order sums (deterministic)
    const double wave = 2.0 * std::numbers::pi * k / length_m;
    for (std::size_t i = 0; i < p.size(); ++i) c += std::cos(wave * p.z[i]), s += std::sin(wave * p.z[i]);
    worst = std::max(worst, std::hypot(c, s) / static_cast<double>(p.size()));
  }
  return worst;
}

double axial_velocity_fraction(const kernels::ParticleView& p) {
  double axial = 0.0, all = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    axial += p.vz[i] * p.vz[i];
    all += p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i];
  }
  return all > 0.0 ? std::sqrt(axial / all) : 0.0;
}

double froude_number(double omega, double radius, double g) { return omega * omega * radius / g; }

double omega_from_rpm(double rpm) { return 2.0 * std::numbers::pi * rpm / 60.0; }

ShellContacts shell_contacts(const kernels::ParticleView& p, double drum_radius_m, double omega) {
  ShellContacts c;
  double sum = 0.0;  // fixed-order sum (deterministic)
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double r = std::sqrt(p.x[i] * p.x[i] + p.y[i] * p.y[i]);
    if (!(r + p.radius(static_cast<kernels::ParticleIndex>(i)) - drum_radius_m > 0.0)) continue;
    // the shell moves at Ω ẑ × (R r̂) at the contact point
    const double ux = p.vx[i] + omega * drum_radius_m * p.y[i] / r, uy = p.vy[i] - omega * drum_radius_m * p.x[i] / r;
    sum += std::sqrt(ux * ux + uy * uy + p.vz[i] * p.vz[i]);
    ++c.count;
  }
  c.mean_slip_speed_m_s = c.count ? sum / static_cast<double>(c.count) : 0.0;
  return c;
}

void write_vtp(const std::filesystem::path& file, const kernels::ParticleView& p, double time_s) {
  std::string s;
  s.reserve(p.size() * 160 + 1024);
  char buf[512];
  const std::size_t n = p.size();
  std::snprintf(buf, sizeof buf,
                "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
                "<PolyData>\n<FieldData><DataArray type=\"Float64\" Name=\"TIME\" NumberOfTuples=\"1\" format=\"ascii\">%.9g</DataArray></FieldData>\n"
                "<Piece NumberOfPoints=\"%zu\" NumberOfVerts=\"%zu\">\n<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n",
                time_s, n, n);
  s += buf;
  for (std::size_t i = 0; i < n; ++i) {
    std::snprintf(buf, sizeof buf, "%.9g %.9g %.9g\n", p.x[i], p.y[i], p.z[i]);
    s += buf;
  }
  s += "</DataArray>\n</Points>\n<Verts>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
  for (std::size_t i = 0; i < n; ++i) s += std::to_string(i) + "\n";
  s += "</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
  for (std::size_t i = 0; i < n; ++i) s += std::to_string(i + 1) + "\n";
  s += "</DataArray>\n</Verts>\n<PointData Scalars=\"speed\">\n<DataArray type=\"Int64\" Name=\"id\" format=\"ascii\">\n";
  for (std::size_t i = 0; i < n; ++i) s += std::to_string(p.id[i]) + "\n";
  s += "</DataArray>\n<DataArray type=\"Float64\" Name=\"radius\" format=\"ascii\">\n";
  for (std::size_t i = 0; i < n; ++i) {
    std::snprintf(buf, sizeof buf, "%.9g\n", p.radius(static_cast<kernels::ParticleIndex>(i)));
    s += buf;
  }
  s += "</DataArray>\n<DataArray type=\"Float64\" Name=\"velocity\" NumberOfComponents=\"3\" format=\"ascii\">\n";
  for (std::size_t i = 0; i < n; ++i) {
    std::snprintf(buf, sizeof buf, "%.9g %.9g %.9g\n", p.vx[i], p.vy[i], p.vz[i]);
    s += buf;
  }
  s += "</DataArray>\n<DataArray type=\"Float64\" Name=\"angular_velocity\" NumberOfComponents=\"3\" format=\"ascii\">\n";
  for (std::size_t i = 0; i < n; ++i) {
    std::snprintf(buf, sizeof buf, "%.9g %.9g %.9g\n", p.wx[i], p.wy[i], p.wz[i]);
    s += buf;
  }
  s += "</DataArray>\n<DataArray type=\"Float64\" Name=\"speed\" format=\"ascii\">\n";
  for (std::size_t i = 0; i < n; ++i) {
    std::snprintf(buf, sizeof buf, "%.9g\n", std::sqrt(p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i]));
    s += buf;
  }
  s += "</DataArray>\n</PointData>\n</Piece>\n</PolyData>\n</VTKFile>\n";
  write_text_file(file, s);
}

}  // namespace millsound::drum
