// millsound command-line tool (thin layer over the library API).
#include <cstdio>
#include "millsound/drum/version.hpp"
int main() { std::printf("millsound %s\n", millsound::drum::version()); return 0; }
