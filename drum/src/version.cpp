// Library identity, so an embedding program can report which millsound it links.
#include "millsound/drum/version.hpp"

namespace millsound::drum {
const char* version() { return "0.1.0"; }
}  // namespace millsound::drum
