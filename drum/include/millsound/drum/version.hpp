#pragma once
namespace millsound::drum {
/// Version string of the millsound drum library.
const char* version();
}  // namespace millsound::drum
