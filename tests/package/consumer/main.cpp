// A program outside the millsound tree, linked against the installed static libraries through
// find_package(millsound): it runs the paper's plate impact (section 2.2) with the public API and checks the
// result against the Hertz solution, so the package test fails if the installed library is broken.
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "millsound/drum/api.hpp"

int main() {
  namespace fs = std::filesystem;
  const fs::path out = fs::temp_directory_path() / "millsound_consumer_plate";
  fs::remove_all(out);
  const auto scene = millsound::drum::parse_scene(
      "[scene]\nkind = \"plate_impact\"\n[particles]\nrestitution = 0.9\n[time]\ndt_rayleigh_fraction = 0.05\n",
      "consumer", {{"output.snapshots", "false"}});
  millsound::RunOptions options;
  options.out_dir = out;
  options.threads = 1;
  const nlohmann::json summary = millsound::run(scene, options);
  const double e = summary.at("restitution").get<double>();
  fs::remove_all(out);
  std::printf("plate impact: restitution %.4f (scene asks 0.9)\n", e);
  if (!(std::abs(e - 0.9) < 0.02)) return 1;  // the kernels tests hold e within 2 %
  std::printf("consumer ok\n");
  return 0;
}
