// Library identity, so an embedding program can report which millsound it links.
#include "millsound/acoustics/version.hpp"

namespace millsound::acoustics {
const char* version() { return "0.1.0"; }
}  // namespace millsound::acoustics
