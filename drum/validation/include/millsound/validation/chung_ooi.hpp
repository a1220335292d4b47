#pragma once
// `millsound validate`: the Chung & Ooi (2011) single-contact DEM benchmarks (Granular Matter 13:643-656) run on
// the production engine (millsound/drum/single_contact.hpp) with the paper's parameters, each result checked
// against its published or analytic reference within a stated tolerance.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

namespace millsound::validation {

/// One checked number.
struct ValidationCheck {
  int test = 0;                 ///< Chung & Ooi test number (1-8)
  std::string material;
  std::string quantity;         ///< e.g. "peak_force_N", "tangential_restitution"
  std::string x_name;           ///< the abscissa of a swept test ("" for a single case)
  double x = std::numeric_limits<double>::quiet_NaN();
  double measured = 0.0;
  double reference = 0.0;
  std::string reference_kind;   ///< "analytic" or "published"
  std::string source;           ///< where the reference comes from
  double tolerance = 0.0;       ///< |measured - reference| allowed: absolute, or relative to |reference|
  bool relative = false;
  std::string why;              ///< the tolerance's reason
  /// false: a known difference between the contact model and the reference, reported but not counted by
  /// passed(); `note` says what differs and the measurement behind it
  bool gated = true;
  std::string note;
  double deviation() const;     ///< |measured - reference| (relative to |reference| when `relative`)
  bool within() const { return deviation() <= tolerance; }
  bool pass() const { return !gated || within(); }
};

/// A point of a plotted curve (test 4-6 and 8 figures): measured, published, theory or experiment.
struct ValidationCurvePoint {
  int test = 0;
  std::string material;   ///< "" for a series not tied to one material (experiment)
  std::string figure;     ///< quantity on the y axis, e.g. "tangential_restitution"
  std::string series;     ///< "millsound" | "Chung & Ooi 2011" | "rigid-body sliding" | "experiment (Kharaz et al. 2001)"
  double x = 0.0, y = 0.0;
};

/// A Chung & Ooi test the contact model cannot express, and why.
struct ValidationGap {
  int test = 0;
  std::string reason;
};

/// One row of the stick-regime measurement: the rebound of the contact point, v'_ct / v_ct, of one stick-regime
/// contact under one tangential law and its knobs (why the no-slip spring does not reverse the contact point).
struct StickRegimeRow {
  int test = 0;
  std::string material;
  double x = 0.0;                  ///< the contact's abscissa in its test's figure (test 5: v_t / (mu v_n); 6, 8: v_ct / v_n)
  std::string integrator;          ///< "engine" | "reference"
  std::string law;                 ///< "no-slip Mindlin spring" | "Mindlin-Deresiewicz"
  double stiffness_scale = 1.0;    ///< k_t x this
  bool tangential_damping = true;
  double steps_per_contact = 0.0;
  double rebound_ratio = 0.0;      ///< v'_ct / v_ct measured
  double published_ratio = 0.0;    ///< v'_ct / v_ct of the published curve at x
};

struct ValidationReport {
  std::vector<ValidationCheck> checks;
  std::vector<StickRegimeRow> stick_regime;  ///< the stick-regime measurement (validation.md, summary.json)
  std::vector<ValidationCurvePoint> curves;
  std::vector<ValidationGap> not_covered;
  std::size_t contacts = 0;     ///< simulated contacts
  std::uint64_t steps = 0;      ///< engine steps over all contacts
  double wall_s = 0.0;
  std::size_t failed() const;        ///< gated checks outside their tolerance
  std::size_t differences() const;   ///< reported (not gated) checks outside their tolerance
  bool passed() const { return failed() == 0; }
};

struct ValidationOptions {
  double steps_per_contact = 400.0;  ///< time resolution of every contact (SingleContactSpec::steps_per_contact)
  /// Ablation: test 8's sphere pairs run with one material for both spheres (sphere 2 as sphere 1, what the
  /// engine could do before per-particle materials); its pair-law checks must then fail.
  bool one_material_pairs = false;
};

/// Runs Chung & Ooi tests 1-8 (test 8 case A: two materials and sizes; case B is listed in not_covered).
ValidationReport run_chung_ooi(const ValidationOptions& options = {});

/// One line per (test, material, quantity, reference): points, worst deviation, tolerance, pass (Markdown).
std::string validation_markdown(const ValidationReport& report);

/// Where write_validation() puts the results and how it draws the figures.
struct ValidationOutput {
  std::filesystem::path dir;                          ///< created; must not exist or be empty
  std::filesystem::path script;                       ///< plot_validation.py; empty = no figures
  std::filesystem::path python = "/usr/bin/python3";  ///< Debian's, with python3-matplotlib and python3-numpy
};

/// Writes checks.csv (every checked number), curves.csv (the figures' data), validation.md (the table),
/// summary.json and, with a script, the figures (test4.png, test5.png, test6.png, test8.png) into out.dir, atomically: a
/// missing interpreter or script is std::invalid_argument before anything is written, a failing script
/// (std::runtime_error) leaves no directory.
/// Returns the files written.
std::vector<std::filesystem::path> write_validation(const ValidationReport& report, const ValidationOutput& out);

}  // namespace millsound::validation
