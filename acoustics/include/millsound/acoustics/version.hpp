#pragma once
namespace millsound::acoustics {
/// Version string of the millsound acoustics library.
const char* version();
}  // namespace millsound::acoustics
