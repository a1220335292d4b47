// Chung & Ooi (2011) benchmarks 1-8 on the production engine, checked against the published figures (digitised)
// and the analytic solutions (Hertz; rigid-body sliding, Maw et al. 1976's gross-slip limit). See chung_ooi.hpp.
#include "millsound/validation/chung_ooi.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <numbers>
#include <span>
#include <sstream>
#include <stdexcept>
#include <tuple>

#include <nlohmann/json.hpp>

#include "chung_ooi_data.hpp"
#include "millsound/drum/output.hpp"
#include "millsound/drum/script.hpp"
#include "millsound/drum/single_contact.hpp"
#include "millsound/drum/version.hpp"
#include "millsound/kernels/contact.hpp"
#include "millsound/kernels/laws.hpp"
#include "millsound/kernels/normal_impact.hpp"

namespace millsound::validation {
namespace {

using drum::read_log;
using drum::run_single_contact;
using drum::SingleContactResult;
using drum::SingleContactSpec;
using drum::SphereMotion;
using drum::StagedDirectory;
using drum::version;
using drum::write_text_file;

namespace fs = std::filesystem;
using published::Point;
using published::TableMaterial;
using kernels::Vec3;

constexpr double kPi = std::numbers::pi;
double radians(double deg) { return deg * kPi / 180.0; }

// ---- tolerances (each with its reason) ----------------------------------------------------------------------

struct Tolerance {
  double value;
  bool relative;
  const char* why;
};

// Velocity Verlet at 400 steps per contact is O(dt^2): measured 8.5e-6 (peak force), 3.2e-6 (duration), 5.7e-6
// (max overlap) off Hertz in test 1, 4x that at 200 steps. 1e-4 catches a 0.03 % error in E*, R* or m*.
constexpr Tolerance kHertz{1e-4, true, "Verlet at >= 400 steps per contact is < 1e-5 off (O(dt^2), measured); a 0.03 % error in E*, R* or m* fails"};
// A digitised figure is read to about 1 % of its axis span.
constexpr Tolerance kDigitisedPeak{0.02, true, "digitised figure: ~1 % of the axis span, twice that"};
// The damping law gives the requested e exactly in the continuous model (kernels::normal_impact: < 1.5e-6). The
// engine's Verlet evaluates the damping with the half-step velocity (LAMMPS order), which is first order in dt:
// measured -2.0e-3 at e = 0.2 and 743 steps per contact, -7.1e-4 at 2074 (test 3, cast iron). 5e-3 still fails a
// damping ratio beta off by 1 % (e = 0.2 -> 0.196).
constexpr Tolerance kRestitution{5e-3, true, "exact in the continuous law (< 1.5e-6); the half-step velocity in the damping is O(dt): -2.0e-3 at e = 0.2, 743 steps/contact"};
// Rigid-body sliding is exact for this law once the contact slides throughout (the Coulomb cap holds from the
// first steps to separation); what is left is the Verlet error and the few steps before the spring reaches mu F_n.
constexpr Tolerance kSlidingRelative{5e-3, true, "sliding throughout: the rigid-body impulses are exact; the few first steps stick"};
constexpr Tolerance kSlidingAngle{0.3, false, "sliding throughout (rebound angle, deg): exact up to the first sticking steps"};
// Against the published curves: digitising (1-2 % of the axis span, and the incident angle read to +-0.2 deg
// where the curves are steep) plus the published codes' own differences (their figures scatter by as much).
constexpr Tolerance kFigureRestitution{0.02, false, "digitised figure (axis 0.4-1: 1 % = 0.006), angle read to +-0.2 deg on a slope of 0.05/deg"};
constexpr Tolerance kFigureSpin{15.0, false, "digitised figure (axis -750..0 rad/s: 1 % = 7.5 rad/s), angle read to +-0.2 deg"};
constexpr Tolerance kFigureAngle{2.4, false, "digitised figure (axis -30..90 deg: 1 % = 1.2 deg), angle read to +-0.2 deg"};
constexpr Tolerance kFigureNormalised{0.15, false, "digitised figure (axes of 10 units: 1 % = 0.1)"};
constexpr Tolerance kFigureBeta{0.03, false, "digitised figure (axis -1..0.6: 1 % = 0.016)"};
// The Mindlin-Deresiewicz law (reference integrator) is gated against the same published curves with the same
// digitising tolerances where the published contact slides throughout: tests 6 and 8 from v_ct / v_n >= 3.5 mu
// (1 + e) (no tangential damping in the law, so its friction impulse is mu J_n: measured beta within 0.02 of the
// published, where the engine's damped spring is 2.5-12 % short, note 2), and test 5 from x = 3.5 (1 + e) and at
// the published points below it that lie on the gross-slip line y = x - 3.5 (1 + e) (rebound) or y = -2.5 (1 + e)
// (spin) within the tolerance (x = 4.0-6.0: Maw et al.'s gross slip beyond the rigid-body range, which the no-slip
// spring misses by 0.56 at x = 5, steel, and by 1.40 at x = 4.0, polyethylene; the law: <= 0.058, measured).
// Known differences between this contact model (Hertz + the LIGGGHTS no-slip Mindlin spring with tangential
// damping) and the references, each measured; reported beside the table, not counted by passed().
// Why the no-slip spring does not reverse the contact point, measured (validation.md's stick-regime table, made
// by run_chung_ooi; test 5, steel, v_t = 0.33 mu v_n, published v'_ct = -0.84 v_ct): not the time step (+0.957 at
// 400 steps per contact, +0.954 at 4000, +0.954 at 40000, reference integrator), not the tangential damping (none at
// e = 1; off in test 6: no change in sign), not the spring's history or rotation (the planar reference integrator
// with the same law gives the engine's +0.957), but the stiffness ratio: k_t / k_n = 2 (1 - nu) / (2 - nu) = 0.82
// (Mindlin's 8 G* a over Hertz's 2 E* a) makes the tangential oscillation of the contact point (mass m / 3.5 for a
// solid sphere) sqrt(3.5 x 0.82) = 1.70x faster than the normal one, so it completes ~0.93 of a period in the
// contact and leaves at +0.96 v_ct. Scaling k_t reverses it: x 0.5: -0.60, x 0.35 (k_t / k_n = 2/7, the two
// frequencies equal): -1.01. The Mindlin-Deresiewicz law (microslip) softens k_t only as (1 - |Q| / (mu F_n))^(1/3),
// and |Q| / (mu F_n) ~ 0.8 x here: +0.42 at Mindlin's k_t, -0.83 at k_t x 0.35.
const char* const kStickNote =
    "stick/microslip regime, engine (Hertz + the no-slip Mindlin spring): the published curves (Chung & Ooi's test 5/6 figures; axes as "
    "Kratos reads them) reverse the contact point (v'_ct = -0.84 v_ct at v_t = 0.33 mu v_n, steel); the no-slip spring keeps its direction "
    "(+0.957), the same at 10x and 100x finer dt and on the planar reference integrator. Cause, measured: the stiffness ratio k_t/k_n = "
    "2(1-nu)/(2-nu) = 0.82 makes the contact point's tangential oscillation 1.70x the normal frequency, ~0.93 of a period per contact; "
    "k_t x 0.5 gives -0.60, k_t x 0.35 (k_t/k_n = 2/7) -1.01 (the stick-regime table). Kratos DEMApplication's own check of tests 5 and 6 "
    "compares the sliding regime only (Chung_Ooi_class.py)";
const char* const kMdStickNote =
    "stick/microslip regime, Mindlin-Deresiewicz law (reference integrator, Mindlin's k_t = 8 G* a): microslip softens k_t only as "
    "(1 - |Q|/(mu F_n))^(1/3), so the contact point is not reversed at small v_t either (test 5, steel: +0.42 v_ct at v_t = 0.33 mu v_n "
    "against the published -0.84; the engine's spring +0.957); with k_t x 0.35 (k_t/k_n = 2/7) the law gives -0.83 there, and at the same "
    "k_t/k_n (x 0.356 for nu = 0.33) beta = +0.84 at 5 deg in test 6 (aluminium alloy) against the published -0.34: no one tangential stiffness of either law fits both tests' published stick "
    "regimes (the stick-regime table)";
const char* const kDampedSlidingNote =
    "e = 0.5 with the LIGGGHTS tangential damping: where the damping force gamma_t v_ct exceeds mu |F_n| (near touch and "
    "separation) the sliding rescale leaves a spring that pushes along the slip, so the friction impulse is below the "
    "Coulomb mu J_n the rigid-body theory assumes: measured 0.975 mu J_n at 85 deg, 0.901 at 70, 0.876 at 65 (1.065 "
    "without tangential damping, = mu int |F_n| dt; a re-implementation of the law gives the same numbers)";

// Test 8: the normal contact of two materials and sizes against the kernels' normal law for the pair's E*, R*,
// m* (computed here from Table 1, not by the driver). The engine's velocity Verlet evaluates the viscous damping
// with the half-step velocity (kRestitution), first order in dt: measured 6.8e-4 (peak force), 6.7e-4 (duration),
// 8.7e-4 (max overlap) at 400 steps per contact, the same at every spin. A pair law of one material for both
// spheres (sphere 2 as soft and light as sphere 1: E* halves) is ~24 % off in peak force and fails.
constexpr Tolerance kPairNormalLaw{2e-3, true, "the kernels' normal law (RK4, 20000 steps/contact) vs Verlet at 400 steps/contact, damping at the half-step velocity: O(dt), measured <= 8.7e-4; one material for both spheres is ~24 % off"};

// Test 7: no slip at the contact, so nothing changes the spins; only rounding remains.
constexpr Tolerance kNoSlip{1e-9, true, "no slip at the contact: no tangential force at all, rounding only"};
constexpr Tolerance kNoSlipVelocity{1e-12, false, "no slip at the contact: no tangential force at all, rounding only"};

// ---- the benchmark setups -------------------------------------------------------------------------------------

const char* const kPublished = "published";
const char* const kAnalytic = "analytic";

kernels::Material material(const TableMaterial& m, double restitution, double friction) {
  kernels::Material k;
  k.youngs_modulus_pa = m.youngs_modulus_pa;
  k.poisson_ratio = m.poisson_ratio;
  k.density_kg_m3 = m.density_kg_m3;
  k.restitution = restitution;
  k.friction = friction;
  k.rolling_friction = 0.0;  // none in Chung & Ooi
  return k;
}

/// Sphere against a rigid plane: the plane is 1000x stiffer than the sphere with the same nu (as Yade's scripts;
/// E* is 0.1 % from that of a rigid plane, and the analytic references use the same E*). No gravity.
SingleContactSpec on_plane(const TableMaterial& m, double radius, double restitution, double friction, Vec3 v, Vec3 w = {}) {
  SingleContactSpec s;
  s.material = material(m, restitution, friction);
  s.plane_material = s.material;
  s.plane_material.youngs_modulus_pa = 1000.0 * m.youngs_modulus_pa;
  s.radius_m = radius;
  s.sphere_1 = {v, w};
  return s;
}

/// Two equal spheres approaching each other at +-v_n/2 along the normal. No gravity.
SingleContactSpec head_on(const TableMaterial& m, double radius, double restitution, double friction, double approach_speed,
                          Vec3 w1 = {}, Vec3 w2 = {}) {
  SingleContactSpec s;
  s.two_spheres = true;
  s.material = material(m, restitution, friction);
  s.plane_material = s.material;
  s.radius_m = radius;
  s.sphere_1 = {{0.0, -0.5 * approach_speed, 0.0}, w1};
  s.sphere_2 = {{0.0, 0.5 * approach_speed, 0.0}, w2};
  return s;
}

/// Rigid-body impact of a solid sphere on a plane that slides throughout (Coulomb impulse mu J_n, J_n = m (1 + e)
/// v_n; Maw, Barber & Fawcett 1976's gross-slip limit): the contact point slows by 3.5 mu (1 + e) v_n, valid while
/// that does not stop it, v_ct >= 3.5 mu (1 + e) v_n.
struct Sliding {
  bool valid;
  double tangential_speed, spin_z, contact_tangential_speed, normal_speed;
};
Sliding rigid_sliding(const SingleContactResult& r, double radius, double restitution, double friction) {
  const double impulse = friction * (1.0 + restitution) * r.normal_speed_m_s;  // J_t / m
  Sliding s;
  s.valid = r.contact_tangential_speed_m_s >= 3.5 * impulse;
  s.tangential_speed = r.tangential_speed_m_s - impulse;
  s.spin_z = -2.5 * impulse / radius;  // the friction's torque about the centre spins the ball forwards (-z)
  s.contact_tangential_speed = r.contact_tangential_speed_m_s - 3.5 * impulse;
  s.normal_speed = restitution * r.normal_speed_m_s;
  return s;
}

class Suite {
 public:
  explicit Suite(const ValidationOptions& o) : options(o) {}
  ValidationOptions options;
  ValidationReport report;

  SingleContactResult run(SingleContactSpec spec) {
    spec.steps_per_contact = options.steps_per_contact;
    const SingleContactResult r = run_single_contact(spec);
    ++report.contacts;
    report.steps += r.steps;
    return r;
  }

  /// The same contact on the planar reference integrator (drum::run_single_contact_reference).
  SingleContactResult reference(SingleContactSpec spec, const drum::ReferenceContactOptions& o, double steps_per_contact = 0.0) {
    spec.steps_per_contact = steps_per_contact > 0.0 ? steps_per_contact : options.steps_per_contact;
    const SingleContactResult r = drum::run_single_contact_reference(spec, o);
    ++report.contacts;
    report.steps += r.steps;
    return r;
  }

  void check(int test, const std::string& material, const std::string& quantity, const std::string& x_name, double x,
             double measured, double reference, const char* kind, const std::string& source, const Tolerance& tol,
             const char* known_difference = nullptr) {
    ValidationCheck c;
    c.test = test;
    c.material = material;
    c.quantity = quantity;
    c.x_name = x_name;
    c.x = x;
    c.measured = measured;
    c.reference = reference;
    c.reference_kind = kind;
    c.source = source;
    c.tolerance = tol.value;
    c.relative = tol.relative;
    c.why = tol.why;
    c.gated = known_difference == nullptr;
    if (known_difference) c.note = known_difference;
    report.checks.push_back(c);
  }

  void curve(int test, const std::string& material, const std::string& figure, const std::string& series, double x, double y) {
    report.curves.push_back({test, material, figure, series, x, y});
  }
  void curve(int test, const std::string& material, const std::string& figure, const std::string& series, std::span<const Point> pts) {
    for (const Point& p : pts) curve(test, material, figure, series, p.x, p.y);
  }

  /// Checks the published points of one figure against the measured curve at the nearest run (within `near`,
  /// relative when `relative_x`): the digitised abscissae scatter around the paper's.
  /// known_difference(x) names the known difference at a published abscissa (nullptr: gated).
  template <class Known>
  void against_figure(int test, const std::string& material, const std::string& quantity, const std::string& x_name,
                      std::span<const Point> published, const std::vector<Point>& measured, double near, bool relative_x,
                      const std::string& source, const Tolerance& tol, Known known_difference) {
    for (const Point& p : published) {
      const Point* best = nullptr;
      double best_d = near;
      for (const Point& m : measured) {
        const double d = relative_x ? std::abs(m.x / p.x - 1.0) : std::abs(m.x - p.x);
        if (d <= best_d) best = &m, best_d = d;
      }
      if (best) check(test, material, quantity, x_name, best->x, best->y, p.y, kPublished, source, tol, known_difference(best->x));
    }
  }
};

const char* const kSeriesMeasured = "millsound";
const auto gated = [](double) -> const char* { return nullptr; };
const char* const kSeriesPublished = "Chung & Ooi 2011";
const char* const kSeriesTheory = "rigid-body sliding";
const char* const kSeriesExperiment = "experiment (Kharaz et al. 2001)";
const char* const kSeriesMindlinDeresiewicz = "Mindlin-Deresiewicz law (reference integrator)";
const drum::ReferenceContactOptions kMindlinDeresiewicz{drum::TangentialLaw::mindlin_deresiewicz, 1.0, false};
const char* const kMdSuffix = ", Mindlin-Deresiewicz law";

// Test 1: elastic normal impact of two identical spheres (R = 10 mm, +-10 m/s).
void test1(Suite& s) {
  for (const TableMaterial* m : {&published::kGlass, &published::kLimestone}) {
    const SingleContactResult r = s.run(head_on(*m, 0.010, 1.0, 0.35, 20.0));
    const std::string hertz = "Hertz: F, delta_max, t_c for E*, R* = R/2, m* = m/2 at 20 m/s";
    s.check(1, m->name, "peak_force_N", "", NAN, r.peak_normal_force_n, r.hertz_peak_force_n, kAnalytic, hertz, kHertz);
    s.check(1, m->name, "contact_duration_s", "", NAN, r.contact_duration_s, r.hertz_duration_s, kAnalytic, hertz, kHertz);
    s.check(1, m->name, "max_overlap_m", "", NAN, r.max_overlap_m, r.hertz_max_overlap_m, kAnalytic, hertz, kHertz);
    s.check(1, m->name, "normal_restitution", "", NAN, r.normal_restitution, 1.0, kAnalytic, "elastic: e = 1", kRestitution);
    if (m == &published::kGlass) {
      const std::string fig = "Chung & Ooi 2011 test 1 force-time figure, glass (digitised by Kratos, benchmark1_graph2.dat)";
      s.check(1, m->name, "peak_force_N", "", NAN, r.peak_normal_force_n, 1e3 * published::kTest1GlassPeakForce_kN, kPublished, fig, kDigitisedPeak);
      s.check(1, m->name, "contact_duration_s", "", NAN, r.contact_duration_s, 1e-6 * published::kTest1GlassDuration_us, kPublished, fig, kDigitisedPeak);
    }
  }
}

// Test 2: elastic normal impact of a sphere (R = 0.1 m) on a rigid plane at 0.2 m/s.
void test2(Suite& s) {
  for (const TableMaterial* m : {&published::kAlAlloyTest2, &published::kMgAlloy}) {
    const SingleContactResult r = s.run(on_plane(*m, 0.1, 1.0, 0.0, {0.0, -0.2, 0.0}));
    const std::string hertz = "Hertz: F, delta_max, t_c for E* (plane 1000x stiffer), R* = R, m* = m at 0.2 m/s";
    s.check(2, m->name, "peak_force_N", "", NAN, r.peak_normal_force_n, r.hertz_peak_force_n, kAnalytic, hertz, kHertz);
    s.check(2, m->name, "contact_duration_s", "", NAN, r.contact_duration_s, r.hertz_duration_s, kAnalytic, hertz, kHertz);
    s.check(2, m->name, "max_overlap_m", "", NAN, r.max_overlap_m, r.hertz_max_overlap_m, kAnalytic, hertz, kHertz);
  }
}

// Test 3: normal impact on a rigid plane (R = 2.5 mm, 3.9 m/s) at restitution e = 0.2 .. 1.
void test3(Suite& s) {
  for (const TableMaterial* m : {&published::kAlumina, &published::kCastIron})
    for (double e : {0.2, 0.4, 0.6, 0.8, 1.0}) {
      const SingleContactResult r = s.run(on_plane(*m, 0.0025, e, 0.0, {0.0, -3.9, 0.0}));
      s.check(3, m->name, "normal_restitution", "input restitution", e, r.normal_restitution, e, kAnalytic,
              "Chung & Ooi test 3: the rebound restitution is the input one", kRestitution);
    }
}

// Test 4: oblique impact on a rigid plane at 3.9 m/s, incident angle 5..85 deg (alumina and Al alloy, mu = 0.092,
// e = 0.98): tangential restitution, final spin, rebound angle of the contact point.
void test4(Suite& s) {
  const double v = 3.9, radius = 0.0025, e = 0.98, mu = 0.092;
  const std::string fig = "Chung & Ooi 2011 test 4 figures (digitised by Kratos, benchmark4_graph1/2/3.dat)";
  const std::string theory = "rigid-body sliding (Coulomb impulse throughout), valid from tan(theta) >= 3.5 mu (1 + e)";
  struct Series {
    const TableMaterial* m;
    std::span<const Point> restitution, spin;
  };
  for (const Series& ser : {Series{&published::kAlumina, published::kTest4TangentialRestitutionAlumina, published::kTest4SpinAlumina},
                            Series{&published::kAlAlloy, published::kTest4TangentialRestitutionAlAlloy, published::kTest4SpinAlAlloy}}) {
    const std::string name = ser.m->name;
    std::vector<Point> et, spin, angle;
    for (int deg = 5; deg <= 85; deg += 5) {
      const double th = radians(deg);
      const SingleContactResult r = s.run(on_plane(*ser.m, radius, e, mu, {v * std::sin(th), -v * std::cos(th), 0.0}));
      et.push_back({double(deg), r.tangential_restitution});
      spin.push_back({double(deg), r.final_1.angular_velocity_rad_s.z});
      angle.push_back({double(deg), r.rebound_angle_contact_deg});
      s.curve(4, name, "tangential_restitution", kSeriesMeasured, deg, r.tangential_restitution);
      s.curve(4, name, "final_spin_rad_s", kSeriesMeasured, deg, r.final_1.angular_velocity_rad_s.z);
      s.curve(4, name, "rebound_angle_deg", kSeriesMeasured, deg, r.rebound_angle_contact_deg);
      s.check(4, name, "normal_restitution", "incident angle (deg)", deg, r.normal_restitution, e, kAnalytic, "the input restitution", kRestitution);
      const Sliding t = rigid_sliding(r, radius, e, mu);
      if (!t.valid) continue;
      const double t_angle = std::atan2(t.contact_tangential_speed, t.normal_speed) * 180.0 / kPi;
      s.curve(4, name, "tangential_restitution", kSeriesTheory, deg, t.tangential_speed / r.tangential_speed_m_s);
      s.curve(4, name, "final_spin_rad_s", kSeriesTheory, deg, t.spin_z);
      s.curve(4, name, "rebound_angle_deg", kSeriesTheory, deg, t_angle);
      s.check(4, name, "tangential_restitution", "incident angle (deg)", deg, r.tangential_restitution,
              t.tangential_speed / r.tangential_speed_m_s, kAnalytic, theory, kSlidingRelative);
      s.check(4, name, "final_spin_rad_s", "incident angle (deg)", deg, r.final_1.angular_velocity_rad_s.z, t.spin_z, kAnalytic, theory,
              kSlidingRelative);
      s.check(4, name, "rebound_angle_deg", "incident angle (deg)", deg, r.rebound_angle_contact_deg, t_angle, kAnalytic, theory, kSlidingAngle);
    }
    s.curve(4, name, "tangential_restitution", kSeriesPublished, ser.restitution);
    s.curve(4, name, "final_spin_rad_s", kSeriesPublished, ser.spin);
    s.curve(4, name, "rebound_angle_deg", kSeriesPublished, published::kTest4ReboundAngle);
    s.against_figure(4, name, "tangential_restitution", "incident angle (deg)", ser.restitution, et, 1.0, false, fig, kFigureRestitution, gated);
    s.against_figure(4, name, "final_spin_rad_s", "incident angle (deg)", ser.spin, spin, 1.0, false, fig, kFigureSpin, gated);
    s.against_figure(4, name, "rebound_angle_deg", "incident angle (deg)", published::kTest4ReboundAngle, angle, 1.0, false, fig, kFigureAngle, gated);
  }
  s.curve(4, "", "tangential_restitution", kSeriesExperiment, published::kTest4TangentialRestitutionExperiment);
  s.curve(4, "", "final_spin_rad_s", kSeriesExperiment, published::kTest4SpinExperiment);
  s.curve(4, "", "rebound_angle_deg", kSeriesExperiment, published::kTest4ReboundAngleExperiment);
}

// Test 5: oblique impact on a rigid plane at v_n = 5 m/s and tangential speeds v_t (R = 10 um, mu = 0.3, e = 1),
// in Maw et al.'s normalised form: x = v_t / (mu v_n), y = v'_ct / (mu v'_n) and R w' / (mu v_n).
void test5(Suite& s) {
  const double vn = 5.0, radius = 1e-5, e = 1.0, mu = 0.3;
  const std::string fig = "Chung & Ooi 2011 test 5 figures (digitised by Kratos, benchmark5_graph1/2.dat)";
  const std::string theory = "rigid-body sliding, valid from v_t / (mu v_n) >= 3.5 (1 + e)";
  const std::string x_name = "v_t / (mu v_n)";
  struct Series {
    const TableMaterial* m;
    std::span<const Point> rebound, spin;
  };
  for (const Series& ser : {Series{&published::kSteel, published::kTest5ReboundSteel, published::kTest5SpinSteel},
                            Series{&published::kPolyethylene, published::kTest5ReboundPolyethylene, published::kTest5SpinPolyethylene}}) {
    const std::string name = ser.m->name;
    std::vector<double> xs;  // run at the published abscissae of both figures
    for (const Point& p : ser.rebound) xs.push_back(p.x);
    for (const Point& p : ser.spin) xs.push_back(p.x);
    std::sort(xs.begin(), xs.end());
    xs.erase(std::unique(xs.begin(), xs.end()), xs.end());
    std::vector<Point> rebound, spin, md_rebound, md_spin;
    for (double x : xs) {
      const SingleContactSpec spec = on_plane(*ser.m, radius, e, mu, {x * mu * vn, -vn, 0.0});
      const SingleContactResult r = s.run(spec);
      const double y1 = r.rebound_contact_tangential_speed_m_s / (mu * r.rebound_normal_speed_m_s);
      const double y2 = radius * r.final_1.angular_velocity_rad_s.z / (mu * r.normal_speed_m_s);
      rebound.push_back({x, y1});
      spin.push_back({x, y2});
      s.curve(5, name, "rebound_contact_normalised", kSeriesMeasured, x, y1);
      s.curve(5, name, "spin_normalised", kSeriesMeasured, x, y2);
      const SingleContactResult q = s.reference(spec, kMindlinDeresiewicz);
      md_rebound.push_back({x, q.rebound_contact_tangential_speed_m_s / (mu * q.rebound_normal_speed_m_s)});
      md_spin.push_back({x, radius * q.final_1.angular_velocity_rad_s.z / (mu * q.normal_speed_m_s)});
      s.curve(5, name, "rebound_contact_normalised", kSeriesMindlinDeresiewicz, x, md_rebound.back().y);
      s.curve(5, name, "spin_normalised", kSeriesMindlinDeresiewicz, x, md_spin.back().y);
      const Sliding t = rigid_sliding(r, radius, e, mu);
      if (!t.valid) continue;
      const double t1 = t.contact_tangential_speed / (mu * t.normal_speed), t2 = radius * t.spin_z / (mu * r.normal_speed_m_s);
      s.curve(5, name, "rebound_contact_normalised", kSeriesTheory, x, t1);
      s.curve(5, name, "spin_normalised", kSeriesTheory, x, t2);
      s.check(5, name, "rebound_contact_normalised", x_name, x, y1, t1, kAnalytic, theory, kSlidingRelative);
      s.check(5, name, "spin_normalised", x_name, x, y2, t2, kAnalytic, theory, kSlidingRelative);
    }
    s.curve(5, name, "rebound_contact_normalised", kSeriesPublished, ser.rebound);
    s.curve(5, name, "spin_normalised", kSeriesPublished, ser.spin);
    // rigid-body sliding holds from x = 3.5 (1 + e): there the published curves are checked, below they are reported
    const auto stick = [&](double x) { return x < 3.5 * (1.0 + e) ? kStickNote : nullptr; };
    s.against_figure(5, name, "rebound_contact_normalised", x_name, ser.rebound, rebound, 1e-12, true, fig, kFigureNormalised, stick);
    s.against_figure(5, name, "spin_normalised", x_name, ser.spin, spin, 1e-12, true, fig, kFigureNormalised, stick);
    // the Mindlin-Deresiewicz law: gated where the published contact slides throughout (kFigureBeta's comment),
    // reported in the stick regime
    const auto md_regime = [&](std::span<const Point> pub, auto gross_slip_y) {
      return [pub, gross_slip_y, e](double x) -> const char* {
        if (x >= 3.5 * (1.0 + e)) return nullptr;
        for (const Point& p : pub)
          if (p.x == x && std::abs(p.y - gross_slip_y(x)) <= kFigureNormalised.value) return nullptr;
        return kMdStickNote;
      };
    };
    s.against_figure(5, name, std::string("rebound_contact_normalised") + kMdSuffix, x_name, ser.rebound, md_rebound, 1e-12, true, fig,
                     kFigureNormalised, md_regime(ser.rebound, [e](double x) { return x - 3.5 * (1.0 + e); }));
    s.against_figure(5, name, std::string("spin_normalised") + kMdSuffix, x_name, ser.spin, md_spin, 1e-12, true, fig, kFigureNormalised,
                     md_regime(ser.spin, [e](double) { return -2.5 * (1.0 + e); }));
  }
}

/// Tests 6 and 8 (a spinning sphere whose centre has no tangential velocity): the two figures' points of one run
/// (beta = -v'_ct / v_ct against 3.5 mu (1 + e) v_n / v_ct; v'_ct / v'_n against v_ct / v_n), its restitution, and
/// rigid-body sliding beside them where it holds (valid from v_ct / v_n >= 3.5 mu (1 + e); reported).
struct SpinImpactFigures {
  int test;
  std::string name, theory;
  double e, mu;
  std::vector<Point> beta, rebound, md_beta, md_rebound;

  /// The Mindlin-Deresiewicz law's run of the same contact: its points of both figures.
  void add_md(Suite& s, const SingleContactResult& r) {
    const double x1 = 3.5 * mu * (1.0 + e) * r.normal_speed_m_s / r.contact_tangential_speed_m_s;
    const double x2 = r.contact_tangential_speed_m_s / r.normal_speed_m_s;
    md_beta.push_back({x1, -r.rebound_contact_tangential_speed_m_s / r.contact_tangential_speed_m_s});
    md_rebound.push_back({x2, r.rebound_contact_tangential_speed_m_s / r.rebound_normal_speed_m_s});
    s.curve(test, name, "beta", kSeriesMindlinDeresiewicz, x1, md_beta.back().y);
    s.curve(test, name, "rebound_contact_tangent", kSeriesMindlinDeresiewicz, x2, md_rebound.back().y);
  }

  void add(Suite& s, const SingleContactResult& r, double radius) {
    const double x1 = 3.5 * mu * (1.0 + e) * r.normal_speed_m_s / r.contact_tangential_speed_m_s;
    const double y1 = -r.rebound_contact_tangential_speed_m_s / r.contact_tangential_speed_m_s;
    const double x2 = r.contact_tangential_speed_m_s / r.normal_speed_m_s;
    const double y2 = r.rebound_contact_tangential_speed_m_s / r.rebound_normal_speed_m_s;
    beta.push_back({x1, y1});
    rebound.push_back({x2, y2});
    s.check(test, name, "normal_restitution", "v_ct / v_n", x2, r.normal_restitution, e, kAnalytic, "the input restitution", kRestitution);
    s.curve(test, name, "beta", kSeriesMeasured, x1, y1);
    s.curve(test, name, "rebound_contact_tangent", kSeriesMeasured, x2, y2);
    const Sliding t = rigid_sliding(r, radius, e, mu);
    if (!t.valid) return;
    const double t1 = -t.contact_tangential_speed / r.contact_tangential_speed_m_s, t2 = t.contact_tangential_speed / t.normal_speed;
    s.curve(test, name, "beta", kSeriesTheory, x1, t1);
    s.curve(test, name, "rebound_contact_tangent", kSeriesTheory, x2, t2);
    s.check(test, name, "beta", "3.5 mu (1 + e) v_n / v_ct", x1, y1, t1, kAnalytic, theory, kSlidingRelative, kDampedSlidingNote);
    s.check(test, name, "rebound_contact_tangent", "v_ct / v_n", x2, y2, t2, kAnalytic, theory, kSlidingRelative, kDampedSlidingNote);
  }

  /// The published curves of both figures, and their points checked against the runs (reported: sliding x1 <= 1
  /// has the damped friction impulse, sticking x1 > 1 the microslip regime; see the notes).
  void against(Suite& s, std::span<const Point> published_beta, std::span<const Point> published_rebound, const std::string& fig) {
    s.curve(test, name, "beta", kSeriesPublished, published_beta);
    s.curve(test, name, "rebound_contact_tangent", kSeriesPublished, published_rebound);
    const auto regime1 = [](double x1) { return x1 <= 1.0 ? kDampedSlidingNote : kStickNote; };
    const auto regime2 = [this](double x2) { return x2 >= 3.5 * mu * (1.0 + e) ? kDampedSlidingNote : kStickNote; };
    s.against_figure(test, name, "beta", "3.5 mu (1 + e) v_n / v_ct", published_beta, beta, 0.05, true, fig, kFigureBeta, regime1);
    s.against_figure(test, name, "rebound_contact_tangent", "v_ct / v_n", published_rebound, rebound, 0.05, true, fig, kFigureNormalised,
                     regime2);
    // gated where the contact slides throughout (kFigureBeta's comment), reported in the stick regime
    const auto md1 = [](double x1) { return x1 <= 1.0 ? nullptr : kMdStickNote; };
    const auto md2 = [this](double x2) { return x2 >= 3.5 * mu * (1.0 + e) ? nullptr : kMdStickNote; };
    s.against_figure(test, name, std::string("beta") + kMdSuffix, "3.5 mu (1 + e) v_n / v_ct", published_beta, md_beta, 0.05, true, fig,
                     kFigureBeta, md1);
    s.against_figure(test, name, std::string("rebound_contact_tangent") + kMdSuffix, "v_ct / v_n", published_rebound, md_rebound, 0.05,
                     true, fig, kFigureNormalised, md2);
  }
};

// Test 6: impact on a rigid plane at v_n = 0.2 m/s of a sphere spinning so that its contact point slips at v_ct,
// centre without tangential velocity (R = 0.1 m, Al alloy and nylon, mu = 0.4, e = 0.5), incident angle
// atan(v_ct / v_n) = 5..85 deg: beta = -v'_ct / v_ct against 3.5 mu (1 + e) v_n / v_ct, and v'_ct / v'_n against v_ct / v_n.
void test6(Suite& s) {
  const double vn = 0.2, radius = 0.1, e = 0.5, mu = 0.4;
  const std::string fig = "Chung & Ooi 2011 test 6 figures (digitised by Kratos, benchmark6_graph1/2.dat)";
  const std::string theory = "rigid-body sliding, valid from v_ct / v_n >= 3.5 mu (1 + e)";
  struct Series {
    const TableMaterial* m;
    std::span<const Point> beta, rebound;
  };
  for (const Series& ser : {Series{&published::kAlAlloy, published::kTest6BetaAlAlloy, published::kTest6ReboundAlAlloy},
                            Series{&published::kNylon, published::kTest6BetaNylon, published::kTest6ReboundNylon}}) {
    SpinImpactFigures f{6, ser.m->name, theory, e, mu, {}, {}, {}, {}};
    for (int deg = 5; deg <= 85; deg += 5) {
      const double vct = vn * std::tan(radians(deg));
      // spin w_z about +z moves the contact point (at -R n) along +x at w_z R
      const SingleContactSpec spec = on_plane(*ser.m, radius, e, mu, {0.0, -vn, 0.0}, {0.0, 0.0, vct / radius});
      f.add(s, s.run(spec), radius);
      f.add_md(s, s.reference(spec, kMindlinDeresiewicz));
    }
    f.against(s, ser.beta, ser.rebound, fig);
  }
}

// Test 7: two identical spheres (R = 0.1 m) at +-0.2 m/s spinning at +w and -w about the same axis (Al alloy,
// copper; mu = 0.4, e = 0.5): their contact points move together, so nothing slips and the spins stay.
void test7(Suite& s) {
  const double radius = 0.1, e = 0.5, mu = 0.4;
  const std::string theory = "no slip at the contact point: no tangential impulse";
  for (const TableMaterial* m : {&published::kAlAlloy, &published::kCopper}) {
    for (int deg = 5; deg <= 85; deg += 5) {
      const double w = 0.2 / radius * std::tan(radians(deg));
      const SingleContactResult r = s.run(head_on(*m, radius, e, mu, 0.4, {0.0, 0.0, w}, {0.0, 0.0, -w}));
      s.check(7, m->name, "final_spin_rad_s", "initial spin (rad/s)", w, r.final_1.angular_velocity_rad_s.z, w, kAnalytic, theory, kNoSlip);
      s.check(7, m->name, "final_tangential_speed_m_s", "initial spin (rad/s)", w, r.final_1.velocity_m_s.x, 0.0, kAnalytic, theory, kNoSlipVelocity);
      s.check(7, m->name, "normal_restitution", "initial spin (rad/s)", w, r.normal_restitution, e, kAnalytic, "the input restitution", kRestitution);
    }
  }
}

// Test 8: a sphere (R = 0.1 m; aluminium alloy, nylon) at v_n = 0.2 m/s, spinning so that its contact point slips
// at v_ct (centre without tangential velocity), on a sphere of R = 0.5 m at rest of the first one's material with E
// and rho 1000x (case A as the peer codes set it up: two materials, two sizes); e = 0.5, mu = 0.4 for the pair,
// incident angle atan(v_ct / v_n) = 5..85 deg. The test 6 axes, and the normal contact of the pair against the
// kernels' normal law for the two materials' E*, R*, m*.
void test8(Suite& s) {
  const double vn = 0.2, e = 0.5, mu = 0.4, r1 = published::kTest8Radius1_m, r2 = published::kTest8Radius2_m;
  const double k = published::kTest8StiffnessDensityFactor;
  const std::string fig = "Chung & Ooi 2011 test 8 figures, case A (digitised by Kratos, benchmark8_graph1-4.dat)";
  const std::string theory = "rigid-body sliding of two solid spheres (the contact point slows by 3.5 mu (1 + e) v_n, whatever "
                             "the masses), valid from v_ct / v_n >= 3.5 mu (1 + e)";
  struct Series {
    const TableMaterial* m;
    std::span<const Point> beta, rebound;
  };
  for (const Series& ser : {Series{&published::kAlAlloy, published::kTest8BetaAlAlloy, published::kTest8ReboundAlAlloy},
                            Series{&published::kNylon, published::kTest8BetaNylon, published::kTest8ReboundNylon}}) {
    const std::string name = ser.m->name;
    const kernels::Material small = material(*ser.m, e, mu);  // sphere 1, and the pair's e, mu
    kernels::Material large = small;                          // sphere 2
    large.youngs_modulus_pa *= k;
    large.density_kg_m3 *= k;
    // the pair's normal law from the two Table 1 materials and sizes (laws.hpp), integrated finely
    const double m1 = kernels::sphere_mass(r1, small.density_kg_m3), m2 = kernels::sphere_mass(r2, large.density_kg_m3);
    const kernels::NormalImpact law = kernels::normal_impact(kernels::make_contact_law(small, large, small),
                                                             kernels::effective_radius(r1, r2), kernels::effective_mass(m1, m2), vn);
    const std::string law_source = "kernels' normal law (Hertz + damping, RK4) for E*, R*, m* of " + name + " R = 0.1 m on " +
                                   std::to_string(static_cast<int>(k)) + "x E and rho, R = 0.5 m";
    SpinImpactFigures f{8, name, theory, e, mu, {}, {}, {}, {}};
    for (int deg = 5; deg <= 85; deg += 5) {
      SingleContactSpec spec;
      spec.two_spheres = true;
      spec.material = small;
      if (!s.options.one_material_pairs) spec.material_2 = large;
      spec.plane_material = small;
      spec.radius_m = r1;
      spec.radius_2_m = r2;
      spec.sphere_1 = {{0.0, -vn, 0.0}, {0.0, 0.0, vn * std::tan(radians(deg)) / r1}};  // the contact point slips along +x
      const SingleContactResult r = s.run(spec);
      const double x = r.contact_tangential_speed_m_s / r.normal_speed_m_s;
      s.check(8, name, "peak_force_N", "v_ct / v_n", x, r.peak_normal_force_n, law.peak_force_n, kAnalytic, law_source, kPairNormalLaw);
      s.check(8, name, "contact_duration_s", "v_ct / v_n", x, r.contact_duration_s, law.duration_s, kAnalytic, law_source, kPairNormalLaw);
      s.check(8, name, "max_overlap_m", "v_ct / v_n", x, r.max_overlap_m, law.max_overlap_m, kAnalytic, law_source, kPairNormalLaw);
      f.add(s, r, r1);
      if (!s.options.one_material_pairs) f.add_md(s, s.reference(spec, kMindlinDeresiewicz));
    }
    f.against(s, ser.beta, ser.rebound, fig);
  }
}

// The stick regime measured: v'_ct / v_ct of one stick-regime contact of test 5 (steel, v_t = 0.33 mu v_n) and of
// test 6 (aluminium alloy, 5 deg) under the engine, the reference integrator with the engine's no-slip law and
// its knobs (finer dt, no tangential damping, k_t scaled), and the Mindlin-Deresiewicz law.
void stick_regime(Suite& s) {
  const std::string no_slip = "no-slip Mindlin spring", md = "Mindlin-Deresiewicz";
  const auto row = [&](int test, const std::string& material, double x, const std::string& integrator, const std::string& law,
                       double scale, bool damping, double steps, const SingleContactResult& r, double published) {
    s.report.stick_regime.push_back({test, material, x, integrator, law, scale, damping, steps,
                                     r.rebound_contact_tangential_speed_m_s / r.contact_tangential_speed_m_s, published});
  };
  const double steps = s.options.steps_per_contact;
  {  // test 5, steel: published y = -0.28 at x = 0.3323 (e = 1: v'_ct / v_ct = y / x)
    const Point p = published::kTest5ReboundSteel[1];
    const double vn = 5.0, mu = 0.3, nu = published::kSteel.poisson_ratio;
    const SingleContactSpec spec = on_plane(published::kSteel, 1e-5, 1.0, mu, {p.x * mu * vn, -vn, 0.0});
    // k_t / k_n = 2 (1 - nu) / (2 - nu) for Mindlin's k_t = 8 G* a and k_n = 2 E* a (plane 1000x stiffer: the same);
    // this scale makes it 2/7, where the tangential oscillation of a solid sphere (mass m / 3.5) has the normal one's
    // frequency (Schaefer, Dippel & Wolf 1996)
    const double walton = (2.0 / 7.0) / (2.0 * (1.0 - nu) / (2.0 - nu));
    const double y = p.y / p.x;
    row(5, "steel", p.x, "engine", no_slip, 1.0, true, steps, s.run(spec), y);
    for (double scale : {1.0, 0.5, walton}) {
      const drum::ReferenceContactOptions o{drum::TangentialLaw::no_slip, scale, true};
      row(5, "steel", p.x, "reference", no_slip, scale, true, steps, s.reference(spec, o), y);
    }
    row(5, "steel", p.x, "reference", no_slip, 1.0, true, 10.0 * steps, s.reference(spec, {}, 10.0 * steps), y);
    for (double scale : {1.0, walton}) {
      const drum::ReferenceContactOptions o{drum::TangentialLaw::mindlin_deresiewicz, scale, false};
      row(5, "steel", p.x, "reference", md, scale, false, steps, s.reference(spec, o), y);
    }
  }
  {  // test 6, aluminium alloy at 5 deg: published beta = -0.3416 at x1 = 24.01 (v'_ct / v_ct = -beta)
    const double vn = 0.2, radius = 0.1, x = std::tan(radians(5.0));
    const double y = -published::kTest6BetaAlAlloy.back().y;
    const SingleContactSpec spec = on_plane(published::kAlAlloy, radius, 0.5, 0.4, {0.0, -vn, 0.0}, {0.0, 0.0, vn * x / radius});
    row(6, "aluminium alloy", x, "engine", no_slip, 1.0, true, steps, s.run(spec), y);
    for (bool damping : {true, false})
      row(6, "aluminium alloy", x, "reference", no_slip, 1.0, damping, steps,
          s.reference(spec, {drum::TangentialLaw::no_slip, 1.0, damping}), y);
    row(6, "aluminium alloy", x, "reference", md, 1.0, false, steps, s.reference(spec, kMindlinDeresiewicz), y);
    // test 5's fitting stiffness here (k_t / k_n = 2/7 for nu = 0.33: x (2/7) / (2 (1 - nu) / (2 - nu)))
    const double nu = published::kAlAlloy.poisson_ratio, walton = (2.0 / 7.0) / (2.0 * (1.0 - nu) / (2.0 - nu));
    row(6, "aluminium alloy", x, "reference", md, walton, false, steps,
        s.reference(spec, {drum::TangentialLaw::mindlin_deresiewicz, walton, false}), y);
  }
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string number(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.10g", v);
  return b;
}

}  // namespace

double ValidationCheck::deviation() const {
  const double d = std::abs(measured - reference);
  return relative ? d / std::abs(reference) : d;
}

std::size_t ValidationReport::failed() const {
  return static_cast<std::size_t>(std::count_if(checks.begin(), checks.end(), [](const ValidationCheck& c) { return !c.pass(); }));
}

std::size_t ValidationReport::differences() const {
  return static_cast<std::size_t>(
      std::count_if(checks.begin(), checks.end(), [](const ValidationCheck& c) { return !c.gated && !c.within(); }));
}

ValidationReport run_chung_ooi(const ValidationOptions& options) {
  if (!(options.steps_per_contact >= 10.0))
    throw std::invalid_argument("validation: steps_per_contact = " + std::to_string(options.steps_per_contact) +
                                " is below 10, the engine's minimum; use e.g. 400");
  const auto t0 = std::chrono::steady_clock::now();
  Suite s(options);
  test1(s);
  test2(s);
  test3(s);
  test4(s);
  test5(s);
  test6(s);
  test7(s);
  test8(s);
  stick_regime(s);
  s.report.not_covered.push_back(
      {8, "case B (its figures differ from case A in the aluminium alloy's stick regime only) is not run: the one peer setup of it we "
          "found, PySPH's Test8 example (case_b), differs from its case A only in the shear modulus it gives both spheres (E/(2(1+nu)) "
          "against 1000 E/(2(1+nu)), E and the 1000x density unchanged), which is not Kratos' case A (benchmark8DEM.mdpa: sphere 2 with "
          "E and rho 1000x, run here) and which PySPH's own driver does not run (its case-B loop passes case_a=True); and the digitised "
          "case B curves (Kratos' benchmark8_graph*.dat, index 1) are in no source we can read, so there would be nothing to check it "
          "against"});
  s.report.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return s.report;
}

std::string validation_markdown(const ValidationReport& report) {
  // one row per (test, material, quantity, reference, gated or the known difference), in the order first met
  struct Row {
    const ValidationCheck* first;
    std::size_t points = 0, outside = 0;
    double worst = 0.0;
    const ValidationCheck* worst_check = nullptr;
  };
  std::vector<Row> rows;
  std::map<std::tuple<int, std::string, std::string, std::string, std::string>, std::size_t> index;
  std::vector<std::string> notes;  // the known differences, numbered in order of appearance
  for (const ValidationCheck& c : report.checks) {
    const auto key = std::make_tuple(c.test, c.material, c.quantity, c.reference_kind + c.source, c.note);
    auto [it, fresh] = index.try_emplace(key, rows.size());
    if (fresh) rows.push_back({&c});
    Row& r = rows[it->second];
    ++r.points;
    if (!c.within()) ++r.outside;
    if (!r.worst_check || c.deviation() > r.worst) r.worst = c.deviation(), r.worst_check = &c;
    if (!c.gated && std::find(notes.begin(), notes.end(), c.note) == notes.end()) notes.push_back(c.note);
  }
  std::ostringstream md;
  md << "| test | material | quantity | reference | points | worst: measured vs reference | deviation | tolerance | pass |\n"
        "|---|---|---|---|---|---|---|---|---|\n";
  for (const Row& r : rows) {
    const ValidationCheck& w = *r.worst_check;
    const std::string at = std::isnan(w.x) ? "" : " (" + w.x_name + " = " + number(w.x) + ")";
    auto dev = [&](double v) { return w.relative ? number(100.0 * v) + " %" : number(v); };
    std::string verdict;
    if (w.gated) {
      verdict = r.outside ? "**FAIL** (" + std::to_string(r.outside) + ")" : "yes";
    } else {
      const auto n = std::find(notes.begin(), notes.end(), w.note) - notes.begin() + 1;
      verdict = "reported, " + (r.outside ? std::to_string(r.outside) + " outside" : std::string("all within")) + " (note " +
                std::to_string(n) + ")";
    }
    md << "| " << w.test << " | " << w.material << " | " << w.quantity << " | " << r.first->reference_kind << ": " << r.first->source
       << " | " << r.points << " | " << number(w.measured) << " vs " << number(w.reference) << at << " | " << dev(r.worst) << " | "
       << dev(w.tolerance) << " | " << verdict << " |\n";
  }
  for (const ValidationGap& g : report.not_covered) md << "| " << g.test << " | — | not covered | " << g.reason << " | | | | | |\n";
  if (!report.stick_regime.empty()) {
    md << "\nThe stick regime measured: v'_ct / v_ct of one stick-regime contact per test, by law and integrator:\n\n"
          "| test | material | x | integrator | tangential law | k_t scale | tangential damping | steps/contact | v'_ct / v_ct | published |\n"
          "|---|---|---|---|---|---|---|---|---|---|\n";
    for (const StickRegimeRow& r : report.stick_regime)
      md << "| " << r.test << " | " << r.material << " | " << number(r.x) << " | " << r.integrator << " | " << r.law << " | "
         << number(r.stiffness_scale) << " | " << (r.tangential_damping ? "yes" : "no") << " | " << number(r.steps_per_contact)
         << " | " << number(r.rebound_ratio) << " | " << number(r.published_ratio) << " |\n";
  }
  if (!notes.empty()) {
    md << "\nKnown differences of the contact model, reported and not counted as failures:\n\n";
    for (std::size_t i = 0; i < notes.size(); ++i) md << i + 1 << ". " << notes[i] << "\n";
  }
  return md.str();
}

std::vector<fs::path> write_validation(const ValidationReport& report, const ValidationOutput& out) {
  if (!out.script.empty()) {  // before anything is written
    if (!drum::program_runs(out.python))
      throw std::invalid_argument(out.python.string() + ": Python interpreter not found or not executable. The validation figures are drawn by " +
                               out.script.filename().string() + ", which needs Debian's /usr/bin/python3 with python3-numpy and "
                               "python3-matplotlib (`sudo apt-get install python3 python3-numpy python3-matplotlib`); pass "
                               "--python PATH for another Python 3 with matplotlib, or --no-plots for the tables without figures");
    if (!fs::is_regular_file(out.script))
      throw std::invalid_argument(out.script.string() + ": plotting script not found (pass --script PATH, or --no-plots)");
  }
  StagedDirectory dir(out.dir);
  std::vector<fs::path> files;
  std::ostringstream checks;
  checks << "test,material,quantity,x_name,x,measured,reference,reference_kind,source,deviation,tolerance,relative,within,gated,why,note\n";
  for (const ValidationCheck& c : report.checks)
    checks << c.test << "," << csv_field(c.material) << "," << c.quantity << "," << csv_field(c.x_name) << ","
           << (std::isnan(c.x) ? "" : number(c.x)) << "," << number(c.measured) << "," << number(c.reference) << ","
           << c.reference_kind << "," << csv_field(c.source) << "," << number(c.deviation()) << "," << number(c.tolerance) << ","
           << (c.relative ? 1 : 0) << "," << (c.within() ? 1 : 0) << "," << (c.gated ? 1 : 0) << "," << csv_field(c.why) << ","
           << csv_field(c.note) << "\n";
  write_text_file(dir.path() / "checks.csv", checks.str());
  std::ostringstream curves;
  curves << "test,material,figure,series,x,y\n";
  for (const ValidationCurvePoint& p : report.curves)
    curves << p.test << "," << csv_field(p.material) << "," << p.figure << "," << csv_field(p.series) << "," << number(p.x) << ","
           << number(p.y) << "\n";
  write_text_file(dir.path() / "curves.csv", curves.str());
  std::ostringstream md;
  md << "# Chung & Ooi (2011) benchmarks, millsound " << version() << "\n\n"
     << report.contacts << " contacts, " << report.steps << " engine steps, " << number(report.wall_s) << " s; "
     << (report.passed() ? "every gated check within its tolerance" : std::to_string(report.failed()) + " gated checks outside their tolerance")
     << ", " << report.differences() << " reported known differences. Tolerances and their reasons: checks.csv (column `why`).\n\n"
     << validation_markdown(report);
  write_text_file(dir.path() / "validation.md", md.str());
  nlohmann::json j;
  j["contacts"] = report.contacts;
  j["steps"] = report.steps;
  j["wall_s"] = report.wall_s;
  j["checks"] = report.checks.size();
  j["failed"] = report.failed();
  j["known_differences"] = report.differences();
  j["passed"] = report.passed();
  j["version"] = version();
  for (const StickRegimeRow& r : report.stick_regime)
    j["stick_regime"].push_back({{"test", r.test}, {"material", r.material}, {"x", r.x}, {"integrator", r.integrator}, {"law", r.law},
                                 {"stiffness_scale", r.stiffness_scale}, {"tangential_damping", r.tangential_damping},
                                 {"steps_per_contact", r.steps_per_contact}, {"rebound_ratio", r.rebound_ratio},
                                 {"published_ratio", r.published_ratio}});
  for (const ValidationGap& g : report.not_covered) j["not_covered"].push_back({{"test", g.test}, {"reason", g.reason}});
  for (const ValidationCheck& c : report.checks)
    if (!c.pass())
      j["failures"].push_back({{"test", c.test}, {"material", c.material}, {"quantity", c.quantity}, {"x", std::isnan(c.x) ? nlohmann::json() : nlohmann::json(c.x)},
                               {"measured", c.measured}, {"reference", c.reference}, {"tolerance", c.tolerance}});
  write_text_file(dir.path() / "summary.json", j.dump(2) + "\n");
  for (const char* f : {"checks.csv", "curves.csv", "validation.md", "summary.json"}) files.push_back(out.dir / f);
  if (!out.script.empty()) {
    const fs::path log = dir.path() / "plot.log";
    drum::run_python_script(out.python, out.script, {(dir.path() / "curves.csv").string(), dir.path().string()}, log);
    for (const char* f : {"test4.png", "test5.png", "test6.png", "test8.png"}) {
      if (!fs::is_regular_file(dir.path() / f))
        throw std::runtime_error(std::string(f) + ": the plotting script did not write this figure (its output: " + read_log(log) + ")");
      files.push_back(out.dir / f);
    }
  }
  dir.commit();
  return files;
}

}  // namespace millsound::validation
