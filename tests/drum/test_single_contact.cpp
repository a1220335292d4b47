// The single-contact driver (sphere on a plane, sphere pair) on the production engine: its summary quantities
// against analytic Hertz and rigid-body impact theory.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "../common/test_util.hpp"
#include "drum/src/impact_recorder.hpp"
#include "drum/src/single_contact_scene.hpp"
#include "millsound/drum/single_contact.hpp"
#include "millsound/kernels/laws.hpp"

using millsound::drum::run_single_contact;
using millsound::drum::SingleContactSpec;
using millsound::kernels::Vec3;

namespace {
millsound::kernels::Material steel(double restitution, double friction) {
  millsound::kernels::Material m;
  m.youngs_modulus_pa = 2.0e11;
  m.poisson_ratio = 0.3;
  m.density_kg_m3 = 7800.0;
  m.restitution = restitution;
  m.friction = friction;
  m.rolling_friction = 0.0;
  return m;
}
}  // namespace

TEST(SingleContact, ElasticSphereOnPlaneIsHertz) {
  // 400 steps per contact: velocity Verlet is O(dt^2), measured < 1e-5 off; 1e-4 fails a 0.03 % error in E*
  SingleContactSpec s;
  s.material = steel(1.0, 0.0);
  s.plane_material = s.material;
  s.plane_material.youngs_modulus_pa = 7.0e10;  // another plane: E* from both
  s.radius_m = 0.005;
  s.sphere_1.velocity_m_s = {0.0, -2.0, 0.0};
  const auto r = run_single_contact(s);
  const double e_star = millsound::kernels::effective_modulus(s.material, s.plane_material);
  const double m = millsound::kernels::sphere_mass(0.005, 7800.0);
  EXPECT_NEAR(r.peak_normal_force_n / millsound::kernels::hertz_peak_force(e_star, 0.005, m, 2.0), 1.0, 1e-4);
  EXPECT_NEAR(r.contact_duration_s / millsound::kernels::hertz_contact_duration(e_star, 0.005, m, 2.0), 1.0, 1e-4);
  EXPECT_NEAR(r.max_overlap_m / millsound::kernels::hertz_max_overlap(e_star, 0.005, m, 2.0), 1.0, 1e-4);
  EXPECT_NEAR(r.normal_speed_m_s, 2.0, 1e-9);  // no gravity: the speed at touch is the given one
  EXPECT_NEAR(r.normal_restitution, 1.0, 1e-6);
  EXPECT_NEAR(r.law_peak_force_n / r.hertz_peak_force_n, 1.0, 1e-6);  // the finely integrated law: elastic = Hertz
}

TEST(SingleContact, UnequalSpheresUseEffectiveRadiusAndMass) {
  // R1 = 4 mm onto a resting R2 = 12 mm: R* = 3 mm, m* = m1 m2 / (m1 + m2); Hertz at the approach speed
  SingleContactSpec s;
  s.two_spheres = true;
  s.material = steel(1.0, 0.0);
  s.plane_material = s.material;
  s.radius_m = 0.004;
  s.radius_2_m = 0.012;
  s.sphere_1.velocity_m_s = {0.0, -1.5, 0.0};
  const auto r = run_single_contact(s);
  const double m1 = millsound::kernels::sphere_mass(0.004, 7800.0), m2 = millsound::kernels::sphere_mass(0.012, 7800.0);
  EXPECT_NEAR(r.effective_radius_m, 0.003, 1e-15);
  EXPECT_NEAR(r.effective_mass_kg, m1 * m2 / (m1 + m2), 1e-15);
  const double e_star = millsound::kernels::effective_modulus(s.material, s.material);
  EXPECT_NEAR(r.peak_normal_force_n / millsound::kernels::hertz_peak_force(e_star, 0.003, m1 * m2 / (m1 + m2), 1.5), 1.0, 1e-4);
  EXPECT_NEAR(r.contact_duration_s / r.hertz_duration_s, 1.0, 1e-4);
  // momentum: m1 v1 = m1 v1' + m2 v2' along the normal, and e = 1
  EXPECT_NEAR(m1 * -1.5, m1 * r.final_1.velocity_m_s.y + m2 * r.final_2.velocity_m_s.y, 1e-9 * m1 * 1.5);
  EXPECT_NEAR(r.normal_restitution, 1.0, 1e-6);
}

TEST(SingleContact, TwoMaterialsUseBothModuliAndDensities) {
  // R1 = 4 mm steel onto a resting R2 = 12 mm aluminium ball (E = 7e10, nu = 0.33, rho = 2700): E* from both
  // materials (laws.hpp), m* from both densities; Hertz at 1.5 m/s within 1e-4 (Verlet at 400 steps/contact is
  // < 1e-5 off). One material for both (material_2 left out: both steel) is ~34 % off in peak force, and fails.
  SingleContactSpec s;
  s.two_spheres = true;
  s.material = steel(1.0, 0.0);
  s.plane_material = s.material;
  millsound::kernels::Material al = s.material;
  al.youngs_modulus_pa = 7.0e10;
  al.poisson_ratio = 0.33;
  al.density_kg_m3 = 2700.0;
  s.material_2 = al;
  s.radius_m = 0.004;
  s.radius_2_m = 0.012;
  s.sphere_1.velocity_m_s = {0.0, -1.5, 0.0};
  const auto r = run_single_contact(s);
  const double m1 = millsound::kernels::sphere_mass(0.004, 7800.0), m2 = millsound::kernels::sphere_mass(0.012, 2700.0);
  const double e_star = 1.0 / ((1.0 - 0.09) / 2.0e11 + (1.0 - 0.33 * 0.33) / 7.0e10);  // written out: 1/E* = sum (1 - nu^2)/E
  const double m_star = m1 * m2 / (m1 + m2);
  EXPECT_NEAR(r.effective_modulus_pa / e_star, 1.0, 1e-14);
  EXPECT_NEAR(r.effective_mass_kg / m_star, 1.0, 1e-14);
  const double hertz = millsound::kernels::hertz_peak_force(e_star, 0.003, m_star, 1.5);
  EXPECT_NEAR(r.peak_normal_force_n / hertz, 1.0, 1e-4);
  EXPECT_NEAR(r.contact_duration_s / millsound::kernels::hertz_contact_duration(e_star, 0.003, m_star, 1.5), 1.0, 1e-4);
  EXPECT_NEAR(r.max_overlap_m / millsound::kernels::hertz_max_overlap(e_star, 0.003, m_star, 1.5), 1.0, 1e-4);
  EXPECT_NEAR(m1 * -1.5, m1 * r.final_1.velocity_m_s.y + m2 * r.final_2.velocity_m_s.y, 1e-9 * m1 * 1.5);  // momentum
  EXPECT_NEAR(r.normal_restitution, 1.0, 1e-6);
  s.material_2.reset();  // the old behaviour: one material for both spheres
  const auto one = run_single_contact(s);
  EXPECT_GT(std::fabs(one.peak_normal_force_n / hertz - 1.0), 0.05);
  // the pair's friction is the pair's own (sphere 1's record; the aluminium's is 0): a sliding impact, v_t = 1.5 v_n >
  // 3.5 mu (1 + e) v_n = 0.7 v_n. Rigid-body sliding of two solid spheres: the contact point slows by 3.5 mu (1 + e)
  // v_n whatever the masses; 1 % of v_t (the contact normal turns by ~v_t t_c / (R1 + R2) = 0.3 % rad meanwhile)
  s.material_2 = al;
  s.material = steel(1.0, 0.1);
  s.sphere_1.velocity_m_s = {1.5, -1.0, 0.0};
  const auto slide = run_single_contact(s);
  EXPECT_NEAR(slide.rebound_contact_tangential_speed_m_s, 1.5 - 3.5 * 0.1 * 2.0 * 1.0, 1e-2 * 1.5);
  EXPECT_GT(std::fabs(slide.rebound_contact_tangential_speed_m_s - 1.5), 0.5);  // friction acted (mu of the pair, not 0)
}

TEST(SingleContact, ObliqueSlidingImpactIsRigidBodyTheory) {
  // 60 deg from the normal, mu = 0.1, e = 1: tan 60 = 1.73 > 3.5 mu (1 + e) = 0.7, so the contact slides
  // throughout and the Coulomb impulse mu m (1 + e) v_n gives v'_t, the spin and the rebound angles exactly
  // (what is left: the first steps before the spring reaches mu F_n, < 1e-4 measured)
  SingleContactSpec s;
  s.material = steel(1.0, 0.1);
  s.plane_material = s.material;
  s.radius_m = 0.005;
  const double th = 60.0 * std::numbers::pi / 180.0, v = 2.0;
  s.sphere_1.velocity_m_s = {v * std::sin(th), -v * std::cos(th), 0.0};
  const auto r = run_single_contact(s);
  const double vn = v * std::cos(th), vt = v * std::sin(th), jt = 0.1 * 2.0 * vn;
  EXPECT_NEAR(r.tangential_restitution, (vt - jt) / vt, 1e-4);
  EXPECT_NEAR(r.final_1.angular_velocity_rad_s.z / (-2.5 * jt / 0.005), 1.0, 1e-4);  // forward spin: -z
  EXPECT_NEAR(r.rebound_angle_centre_deg, std::atan2(vt - jt, vn) * 180.0 / std::numbers::pi, 1e-3);
  EXPECT_NEAR(r.rebound_angle_contact_deg, std::atan2(vt - 3.5 * jt, vn) * 180.0 / std::numbers::pi, 1e-3);
  EXPECT_NEAR(r.contact_tangential_speed_m_s, vt, 1e-9);
}

TEST(SingleContact, CounterRotatingSpheresDoNotSlip) {
  // equal spheres spinning +w and -w about z: their contact points move together, so the pair exerts no
  // tangential force and the spins are unchanged (a sign error in R_i w_i + R_j w_j would spin them down)
  SingleContactSpec s;
  s.two_spheres = true;
  s.material = steel(0.5, 0.4);
  s.plane_material = s.material;
  s.radius_m = 0.01;
  s.sphere_1 = {{0.0, -0.2, 0.0}, {0.0, 0.0, 30.0}};
  s.sphere_2 = {{0.0, 0.2, 0.0}, {0.0, 0.0, -30.0}};
  const auto r = run_single_contact(s);
  EXPECT_EQ(r.final_1.angular_velocity_rad_s.z, 30.0);
  EXPECT_EQ(r.final_2.angular_velocity_rad_s.z, -30.0);
  EXPECT_EQ(r.final_1.velocity_m_s.x, 0.0);
  EXPECT_NEAR(r.normal_restitution, 0.5, 5e-3);  // the damping's half-step velocity: O(dt)
}

TEST(SingleContact, GravityActsDuringTheContact) {
  // a heavy slow ball (Chung & Ooi test 2 setup, 7.5 kg magnesium alloy at 0.2 m/s) with gravity on: the weight
  // adds to the contact force, so the peak exceeds Hertz (1.5 % here, issue 14); without gravity it is Hertz
  SingleContactSpec s;
  s.material = steel(1.0, 0.0);
  s.material.youngs_modulus_pa = 4.0e10;
  s.material.poisson_ratio = 0.35;
  s.material.density_kg_m3 = 1800.0;
  s.plane_material = s.material;
  s.plane_material.youngs_modulus_pa = 4.0e13;
  s.radius_m = 0.1;
  s.sphere_1.velocity_m_s = {0.0, -0.2, 0.0};
  const auto flat = run_single_contact(s);
  s.gravity_m_s2 = {0.0, -9.81, 0.0};
  const auto heavy = run_single_contact(s);
  EXPECT_NEAR(flat.peak_normal_force_n / flat.hertz_peak_force_n, 1.0, 1e-4);
  EXPECT_GT(heavy.peak_normal_force_n / heavy.hertz_peak_force_n, 1.01);
}

TEST(SingleContact, FliesTheGapUnderGravityToTheGivenTouchVelocity) {
  // the plate scene's setup: 1e-4 m above the plate under gravity; the start state is flown back so the ball
  // touches at the given velocity (the last step before touch is < dt earlier: g dt ~ 1e-5 m/s, 1e-5 relative)
  SingleContactSpec s;
  s.material = steel(0.9, 0.3);
  s.plane_material = s.material;
  s.radius_m = 0.00635;
  s.gravity_m_s2 = {0.0, -9.81, 0.0};
  s.gap_m = 1e-4;
  s.sphere_1.velocity_m_s = {0.3, -1.2, 0.0};
  millsound::drum::ImpactRecorder recorder(0.1, 0.0);
  const auto r = run_single_contact(s, [&](const millsound::kernels::Engine& e) { recorder.observe(e); });
  EXPECT_NEAR(r.normal_speed_m_s, 1.2, 1.2e-5);
  EXPECT_NEAR(r.tangential_speed_m_s, 0.3, 1e-12);  // gravity is normal: the tangential speed is the given one
  EXPECT_NEAR(r.touch_time_s, (1.2 - std::sqrt(1.2 * 1.2 - 2.0 * 9.81 * 1e-4)) / 9.81, 1e-3 * r.touch_time_s);
  ASSERT_EQ(recorder.impacts().size(), 1u);  // the engine's own onset event sees the same impact
  EXPECT_NEAR(recorder.impacts().vn_mps[0], 1.2, 1e-3);
  EXPECT_NEAR(recorder.impacts().peak_force_N[0] / r.peak_normal_force_n, 1.0, 1e-6);  // float-stored peak
  // a gap the ball could only close by falling from rest and more
  s.gap_m = 1.0;
  const std::string msg = millsound::testutil::error_of([&] { run_single_contact(s); });
  EXPECT_TRUE(millsound::testutil::contains(msg, "gap_m")) << msg;
}

TEST(SingleContact, RefusesASphereThatDoesNotApproach) {
  SingleContactSpec s;
  s.material = steel(0.9, 0.3);
  s.plane_material = s.material;
  s.sphere_1.velocity_m_s = {1.0, 0.5, 0.0};  // moving away from the plane
  const std::string msg = millsound::testutil::error_of([&] { run_single_contact(s); });
  EXPECT_TRUE(millsound::testutil::contains(msg, "incident normal speed")) << msg;
  s.sphere_1.velocity_m_s = {0.0, -1.0, 0.0};
  s.steps_per_contact = 5.0;
  EXPECT_THROW(run_single_contact(s), std::invalid_argument);
}

// ---- the planar reference integrator (run_single_contact_reference) and its two tangential laws ----------------

namespace {
using millsound::drum::ReferenceContactOptions;
using millsound::drum::run_single_contact_reference;
using millsound::drum::TangentialLaw;

/// Chung & Ooi test 5's steel sphere (R = 10 um, v_n = 5 m/s, mu = 0.3, e = 1) on a plane 1000x stiffer, at
/// v_t = x mu v_n.
SingleContactSpec test5_steel(double x) {
  SingleContactSpec s;
  s.material = steel(1.0, 0.3);
  s.material.youngs_modulus_pa = 2.08e11;
  s.material.density_kg_m3 = 7850.0;
  s.plane_material = s.material;
  s.plane_material.youngs_modulus_pa *= 1000.0;
  s.radius_m = 1e-5;
  s.sphere_1.velocity_m_s = {x * 0.3 * 5.0, -5.0, 0.0};
  return s;
}
/// Test 6's aluminium alloy sphere (R = 0.1 m, v_n = 0.2 m/s, mu = 0.4, e = 0.5) spinning so that its contact
/// point slips at v_ct = v_n tan(deg).
SingleContactSpec test6_aluminium(double deg) {
  SingleContactSpec s;
  s.material = steel(0.5, 0.4);
  s.material.youngs_modulus_pa = 7.0e10;
  s.material.poisson_ratio = 0.33;
  s.material.density_kg_m3 = 2700.0;
  s.plane_material = s.material;
  s.plane_material.youngs_modulus_pa *= 1000.0;
  s.radius_m = 0.1;
  s.sphere_1 = {{0.0, -0.2, 0.0}, {0.0, 0.0, 0.2 * std::tan(deg * std::numbers::pi / 180.0) / 0.1}};
  return s;
}
double contact_rebound_ratio(const millsound::drum::SingleContactResult& r) {
  return r.rebound_contact_tangential_speed_m_s / r.contact_tangential_speed_m_s;
}
const ReferenceContactOptions kMd{TangentialLaw::mindlin_deresiewicz, 1.0, false};
}  // namespace

TEST(SingleContactReference, NoSlipLawIsTheEngines) {
  // the same law (kernels::hertz_mindlin_contact) at the same dt in the engine's Verlet order: on the plane the
  // two agree to rounding (measured <= 3.2e-16 in v'_ct / v_ct, e, F_max, spin); a sphere pair's normal turns in the
  // engine as the centres pass, not in the planar integrator: measured 3.1e-5 (v'_ct / v_ct), 2.9e-5 (e), 7.2e-7
  // (F_max), 3.4e-5 (spin) in test 8's pair at 5, 45 and 85 deg
  const auto pair = [](double deg) {
    SingleContactSpec s = test6_aluminium(deg);
    s.two_spheres = true;
    s.material_2 = s.material;
    s.material_2->youngs_modulus_pa *= 1000.0;
    s.material_2->density_kg_m3 *= 1000.0;
    s.radius_2_m = 0.5;
    return s;
  };
  struct Case {
    SingleContactSpec spec;
    double tol;
  };
  for (const Case& c : {Case{test5_steel(0.3323), 1e-12}, Case{test5_steel(2.0), 1e-12}, Case{test6_aluminium(5.0), 1e-12},
                        Case{test6_aluminium(45.0), 1e-12}, Case{pair(5.0), 1e-4}, Case{pair(45.0), 1e-4}, Case{pair(85.0), 1e-4}}) {
    const auto e = run_single_contact(c.spec);
    const auto r = run_single_contact_reference(c.spec, {});
    EXPECT_EQ(r.dt_s, e.dt_s);
    EXPECT_NEAR(contact_rebound_ratio(r), contact_rebound_ratio(e), c.tol);
    EXPECT_NEAR(r.normal_restitution, e.normal_restitution, c.tol);
    EXPECT_NEAR(r.peak_normal_force_n / e.peak_normal_force_n, 1.0, c.tol);
    EXPECT_NEAR(r.final_1.angular_velocity_rad_s.z / e.final_1.angular_velocity_rad_s.z, 1.0, c.tol);
  }
}

TEST(SingleContactReference, NoSlipSpringDoesNotReverseTheContactPointAtMindlinsStiffness) {
  // the stick-regime cause (chung_ooi.cpp kStickNote): k_t / k_n = 2 (1 - nu) / (2 - nu) = 0.82 leaves the contact
  // point at +0.957 v_ct whatever the step (measured 0.9566 at 400 steps per contact, 0.9539 at 4000); k_t x 0.35
  // (k_t / k_n = 2/7: the tangential and normal frequencies of a solid sphere equal) reverses it (measured -1.006)
  const SingleContactSpec s = test5_steel(0.3323);
  const double coarse = contact_rebound_ratio(run_single_contact_reference(s, {}));
  SingleContactSpec fine = s;
  fine.steps_per_contact = 4000.0;
  EXPECT_GT(coarse, 0.9);
  EXPECT_NEAR(contact_rebound_ratio(run_single_contact_reference(fine, {})), coarse, 5e-3);
  EXPECT_LT(contact_rebound_ratio(run_single_contact_reference(s, {TangentialLaw::no_slip, 0.347, true})), -0.9);
  // Mindlin-Deresiewicz at Mindlin's k_t: microslip lowers it, not below 0 (measured +0.417)
  const double md = contact_rebound_ratio(run_single_contact_reference(s, kMd));
  EXPECT_GT(md, 0.3);
  EXPECT_LT(md, 0.55);
}

TEST(SingleContactReference, MindlinDeresiewiczSlidesThroughoutWhereThePublishedCurveDoes) {
  // test 5, steel, x = v_t / (mu v_n) = 5 < 3.5 (1 + e) = 7: the published contact point leaves on the gross-slip
  // line y = v'_ct / (mu v'_n) = x - 7 = -2.0 (Chung & Ooi test 5 figure, digitised -2.0 at x = 4.997). The
  // Mindlin-Deresiewicz law does (measured -1.999); the no-slip spring does not (measured -1.436): the check fails
  // on the engine's law.
  const SingleContactSpec s = test5_steel(4.997);
  const auto y = [](const millsound::drum::SingleContactResult& r) { return r.rebound_contact_tangential_speed_m_s / (0.3 * r.rebound_normal_speed_m_s); };
  EXPECT_NEAR(y(run_single_contact_reference(s, kMd)), -2.0, 0.05);
  EXPECT_GT(std::abs(y(run_single_contact_reference(s, {})) + 2.0), 0.4);
  // beyond 3.5 (1 + e) both slide throughout: rigid-body theory, v'_ct = v_ct - 3.5 mu (1 + e) v_n
  const auto r = run_single_contact_reference(test5_steel(10.0), kMd);
  EXPECT_NEAR(r.rebound_contact_tangential_speed_m_s, r.contact_tangential_speed_m_s - 3.5 * 0.3 * 2.0 * 5.0,
              5e-3 * r.contact_tangential_speed_m_s);
}

TEST(SingleContactReference, MindlinDeresiewiczFrictionImpulseIsMuJnWhereItSlides) {
  // test 6, aluminium alloy at 85 deg: no tangential damping in the law, so the friction impulse is mu J_n and beta
  // = -v'_ct / v_ct is rigid-body sliding's -(1 - 3.5 mu (1 + e) v_n / v_ct) (measured -0.8107 against -0.8163);
  // the engine's damped no-slip spring gives 0.975 mu J_n there (chung_ooi.cpp note 2)
  const SingleContactSpec s = test6_aluminium(85.0);
  const auto r = run_single_contact_reference(s, kMd);
  const double x1 = 3.5 * 0.4 * 1.5 * r.normal_speed_m_s / r.contact_tangential_speed_m_s;
  EXPECT_NEAR(-contact_rebound_ratio(r), -(1.0 - x1), 0.01);
  EXPECT_NEAR(r.normal_restitution, 0.5, 2.5e-3);  // the engine's normal law
}

TEST(SingleContactReference, RefusesWhatItCannotIntegrate) {
  SingleContactSpec s = test5_steel(1.0);
  s.gravity_m_s2 = {0.0, -9.81, 0.0};
  std::string msg = millsound::testutil::error_of([&] { run_single_contact_reference(s, {}); });
  EXPECT_TRUE(millsound::testutil::contains(msg, "gravity_m_s2")) << msg;
  s = test5_steel(1.0);
  s.sphere_1.angular_velocity_rad_s = {1.0, 0.0, 0.0};
  msg = millsound::testutil::error_of([&] { run_single_contact_reference(s, {}); });
  EXPECT_TRUE(millsound::testutil::contains(msg, "planar")) << msg;
  s = test5_steel(1.0);
  msg = millsound::testutil::error_of([&] { run_single_contact_reference(s, {TangentialLaw::no_slip, 0.0, true}); });
  EXPECT_TRUE(millsound::testutil::contains(msg, "tangential_stiffness_scale")) << msg;
  s.sphere_1.velocity_m_s = {0.0, 1.0, 0.0};
  EXPECT_THROW(run_single_contact_reference(s, {}), std::invalid_argument);
}
