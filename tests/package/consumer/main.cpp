// A program outside the millsound tree, linked against the installed static libraries.
#include <cstdio>
#include "millsound/drum/version.hpp"
#include "millsound/kernels/version.hpp"
#include "millsound/acoustics/version.hpp"

int main() {
  std::printf("millsound kernels %s acoustics %s drum %s\n", millsound::kernels::version(),
              millsound::acoustics::version(), millsound::drum::version());
  std::printf("consumer ok\n");
  return 0;
}
