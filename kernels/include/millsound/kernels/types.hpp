#pragma once
// Storage/index types named by role, and the small 3-vector the kernels compute with.
#include <cmath>
#include <cstdint>
#include <limits>

namespace millsound::kernels {

using ParticleIndex = std::uint32_t;  // position in the (re-sorted) particle arrays; < 4e9 particles per node
using ParticleId = std::uint32_t;     // stable identity, assigned densely 0,1,2,... in insertion order; < 4e9
using PairIndex = std::uint32_t;      // slot in the half neighbour list; < 4e9 pairs (~1e9 particles)
using CellIndex = std::uint32_t;      // linear cell index in the cell grid; grids are far below 4e9 cells
using WallIndex = std::uint16_t;      // cylinder shell, planes, lifter bars: a scene has < 65536 walls
using StepCount = std::uint64_t;      // steps since the start; 64 bits never wrap (1e13 steps = 1.6 years at 5 us)

inline constexpr ParticleIndex kInvalidIndex = std::numeric_limits<ParticleIndex>::max();

/// Plain 3-vector of doubles (SI units of whatever it holds).
struct Vec3 {
  double x = 0.0, y = 0.0, z = 0.0;
  constexpr Vec3 operator+(const Vec3& o) const { return {x + o.x, y + o.y, z + o.z}; }
  constexpr Vec3 operator-(const Vec3& o) const { return {x - o.x, y - o.y, z - o.z}; }
  constexpr Vec3 operator-() const { return {-x, -y, -z}; }
  constexpr Vec3 operator*(double s) const { return {x * s, y * s, z * s}; }
  constexpr Vec3& operator+=(const Vec3& o) { x += o.x; y += o.y; z += o.z; return *this; }
  constexpr Vec3& operator-=(const Vec3& o) { x -= o.x; y -= o.y; z -= o.z; return *this; }
  constexpr bool operator==(const Vec3&) const = default;
};
constexpr Vec3 operator*(double s, const Vec3& v) { return v * s; }
constexpr double dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
constexpr Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline double norm(const Vec3& a) { return std::sqrt(dot(a, a)); }

}  // namespace millsound::kernels
