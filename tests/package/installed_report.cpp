// Runs an installed `millsound report` (argv[1]) on a tiny finished sweep directory (2 x 2 synthetic
// conditions, as `millsound run` leaves them) and checks that it drew every figure with the installed
// plotting script: each PNG exists, is a real plot (> 5 kB) and has the report's pixel size.
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "study_fixtures.hpp"

namespace fs = std::filesystem;

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s INSTALLED_MILLSOUND INSTALLED_PLOT_SCRIPT\n", argv[0]);
    return 2;
  }
  const fs::path cli = argv[1], script = argv[2];
  study_test::ScratchDir d("installed_report");
  for (const double fl : {0.35, 0.5})
    for (const double rpm : {30.0, 45.0}) {
      const std::vector<double> peaks = {rpm / 10.0, 1.0 + fl, 0.02 * rpm * rpm * fl, 4.0, 5.0, 6.0};
      char name[64];
      std::snprintf(name, sizeof name, "FL%g_N%grpm", fl, rpm);
      study_test::write_synthetic_condition(d.path() / name, fl, rpm, 2e-4 * peaks[0] + 5e-4 * peaks[2], peaks);
    }
  const fs::path out = d.path() / "report.out";
  // no MILLSOUND_REPORT_SCRIPT and no --script: the installed binary must find its installed script itself.
  // Four conditions fit two weights (Fig. 5 needs the fit): E80 = 2e-4 P1 + 5e-4 P3 exactly.
  const std::string cmd = "unset MILLSOUND_REPORT_SCRIPT; '" + cli.string() + "' report '" + d.path().string() + "' --peaks 1,3 > '" +
                          out.string() + "' 2>&1";
  const int status = std::system(cmd.c_str());
  std::ifstream in(out);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::printf("%s", text.c_str());
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::fprintf(stderr, "FAIL: %s exited with status %d\n", cmd.c_str(), status);
    return 1;
  }
  if (text.find(script.lexically_normal().string()) == std::string::npos) {
    std::fprintf(stderr, "FAIL: the figures were not drawn by the installed script %s\n", script.c_str());
    return 1;
  }
  int figures = 0;
  for (const char* id : {"fig2", "fig3a", "fig3b", "power", "fig4a", "fig4b", "fig5"}) {
    const fs::path png = d.path() / "report" / (std::string(id) + ".png");
    const auto size = millsound::study::png_size(png);
    if (!size || fs::file_size(png) < 5000 || size->width != millsound::study::kFigureWidthPx ||
        size->height != millsound::study::kFigureHeightPx) {
      std::fprintf(stderr, "FAIL: %s missing, empty or not %ux%u pixels\n", png.c_str(), millsound::study::kFigureWidthPx,
                   millsound::study::kFigureHeightPx);
      return 1;
    }
    ++figures;
  }
  std::printf("installed report ok: %d figures\n", figures);
  return 0;
}
