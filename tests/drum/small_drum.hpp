#pragma once
// The small test drum of the mill's run tests (test_run.cpp, test_bed.cpp) and the options they run it with.
#include <cstdint>
#include <filesystem>
#include <string>

#include "millsound/drum/api.hpp"

namespace millsound::testutil {

/// A small drum (D = 0.25 m) of 12.7 mm balls softened to E = 1.5e8 Pa, so dt = 0.2 T_R is 10× the Table 2
/// step (T_R ∝ 1/√E) and a test runs in well under a second. Extra keys go into [drum] / [time] / rest.
inline std::string small_drum(double fill_level, const std::string& drum = "", const std::string& time = "", const std::string& rest = "") {
  return "[particles]\nyoungs_modulus_pa = 1.5e8\n[drum]\ndiameter_m = 0.25\nfill_level = " + std::to_string(fill_level) + "\n" +
         drum + "[time]\n" + time + rest;
}

/// Run options: results into `out`, on `threads` TBB threads, checkpoint and stop after step checkpoint_at (0 = never).
inline RunOptions run_options(const std::filesystem::path& out, int threads = 2, std::uint64_t checkpoint_at = 0) {
  RunOptions o;
  o.out_dir = out;
  o.threads = threads;
  o.checkpoint_at_step = checkpoint_at;
  return o;
}

}  // namespace millsound::testutil
