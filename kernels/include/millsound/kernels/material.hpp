#pragma once
// The engine's name for the contact material: millsound::values::Material (its one home, with the allowed ranges).
#include "millsound/values/material.hpp"

namespace millsound::kernels {

using values::kMaxPoissonRatio;
using values::kMaxRestitution;
using values::kMinPoissonRatio;
using values::kMinRestitution;
using values::Material;

}  // namespace millsound::kernels
