#pragma once
namespace millsound::kernels {
/// Version string of the millsound kernels library.
const char* version();
}  // namespace millsound::kernels
