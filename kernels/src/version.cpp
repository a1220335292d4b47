// Library identity, so an embedding program can report which millsound it links.
#include "millsound/kernels/version.hpp"

namespace millsound::kernels {
const char* version() { return "0.1.0"; }
}  // namespace millsound::kernels
