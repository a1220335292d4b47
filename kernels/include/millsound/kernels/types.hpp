#pragma once
// Storage/index types named by role, and the small 3-vector the kernels compute with.
#include <cstdint>
#include <limits>

#include "millsound/values/vec3.hpp"

namespace millsound::kernels {

using ParticleIndex = std::uint32_t;  // position in the (re-sorted) particle arrays; < 4e9 particles per node
using ParticleId = std::uint32_t;     // stable identity, assigned densely 0,1,2,... in insertion order; < 4e9
using PairIndex = std::uint32_t;      // slot in the half neighbour list; < 4e9 pairs (~1e9 particles)
using CellIndex = std::uint32_t;      // linear cell index in the cell grid; grids are far below 4e9 cells
using WallIndex = std::uint16_t;      // cylinder shell, planes, lifter bars: a scene has < 65536 walls
using StepCount = std::uint64_t;      // steps since the start; 64 bits never wrap (1e13 steps = 1.6 years at 5 us)

inline constexpr ParticleIndex kInvalidIndex = std::numeric_limits<ParticleIndex>::max();

/// The plain 3-vector (its one home: millsound/values/vec3.hpp).
using values::Vec3;
using values::cross;
using values::dot;
using values::norm;

}  // namespace millsound::kernels
