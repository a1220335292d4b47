#pragma once
// Published reference values of the Chung & Ooi (2011) benchmarks ("Benchmark tests for verifying discrete
// element modelling codes at particle impact level", Granular Matter 13:643-656), private to chung_ooi.cpp.
//
// We do not have the paper itself. Its Table 1 materials and test parameters are given as the peer codes ship
// them for these benchmarks (Yade examples/ChungOoiBenchmarks Test1-4.py; Kratos DEMApplication
// test_examples/basic_benchmarks benchmark*DEM.mdpa and tests/DEM3D_chung_ooi_tests Materials*.json; PySPH
// dem examples for tests 5, 7, 8; Kratos benchmark8DEM.mdpa for test 8's second sphere); where two codes give a
// value they agree. The curves of tests 4-6 are the
// paper's figures as digitised by Kratos (test_examples/basic_benchmarks/paper_data/benchmark{4,5,6}_graph*.dat,
// rounded here to 4 significant digits; the digitising scatters by about 1 % of each axis span: the incident
// angles read 4.9-5.2 for the 5 deg points), and test 1's force-time curve likewise (tests/DEM3D_chung_ooi_tests/
// test1_data/paper_data/benchmark1_graph2.dat). Experimental points in the test 4 figures are Kharaz et al.
// (2001, Powder Technol. 120:281) as reproduced by Chung & Ooi.
#include <array>
#include <span>

namespace millsound::validation::published {

struct Point {
  double x, y;
};

/// A Table 1 material: E [Pa], nu, rho [kg/m^3], and where the value comes from.
struct TableMaterial {
  const char* name;
  double youngs_modulus_pa, poisson_ratio, density_kg_m3;
  const char* source;
};

// Table 1 as the peer codes ship it. Aluminium alloy appears twice: test 2 uses nu = 0.30, rho = 2699 and tests
// 4, 6-8 nu = 0.33, rho = 2700 (both in Yade and in Kratos).
inline constexpr TableMaterial kGlass{"glass", 4.8e10, 0.20, 2800.0, "Yade Test1.py, Kratos test1 Materials1.json"};
inline constexpr TableMaterial kLimestone{"limestone", 2.0e10, 0.25, 2500.0, "Yade Test1.py"};
inline constexpr TableMaterial kAlAlloyTest2{"aluminium alloy", 7.0e10, 0.30, 2699.0, "Yade Test2.py, Kratos test2 Materials2.json"};
inline constexpr TableMaterial kMgAlloy{"magnesium alloy", 4.0e10, 0.35, 1800.0, "Yade Test2.py"};
inline constexpr TableMaterial kAlumina{"alumina", 3.8e11, 0.23, 4000.0, "Yade Test3.py/Test4.py, Kratos benchmark4DEM.mdpa"};
inline constexpr TableMaterial kCastIron{"cast iron", 1.0e11, 0.25, 7000.0, "Yade Test3.py"};
inline constexpr TableMaterial kAlAlloy{"aluminium alloy", 7.0e10, 0.33, 2700.0, "Yade Test4.py, Kratos benchmark6/7/8DEM.mdpa"};
inline constexpr TableMaterial kSteel{"steel", 2.08e11, 0.30, 7850.0, "Kratos benchmark5DEM.mdpa, PySPH test 5"};
inline constexpr TableMaterial kPolyethylene{"polyethylene", 1.0e9, 0.40, 1400.0, "PySPH test 5"};
inline constexpr TableMaterial kNylon{"nylon", 2.5e9, 0.40, 1000.0, "PySPH test 8"};
inline constexpr TableMaterial kCopper{"copper", 1.2e11, 0.35, 8900.0, "PySPH test 7"};

// Test 1, glass: force-time curve (time in us, force in kN); its peak and the time it returns to zero.
inline constexpr double kTest1GlassPeakForce_kN = 10.70;   // max of the digitised curve (20.45 us)
inline constexpr double kTest1GlassDuration_us = 40.48;    // last digitised point, F = 0

// Test 4 (alumina and aluminium alloy at 3.9 m/s, incident angle in deg from the normal).
inline constexpr std::array<Point, 13> kTest4TangentialRestitutionAlumina{{
    {5.168, 0.9481}, {10.16, 0.687}, {14.99, 0.6244}, {20.06, 0.6161}, {25.05, 0.6343}, {30.12, 0.6837}, {35.03, 0.7372},
    {40.02, 0.7809}, {50, 0.8451}, {59.98, 0.8929}, {69.96, 0.9316}, {80.02, 0.9662}, {85.01, 0.9827}}};
inline constexpr std::array<Point, 13> kTest4TangentialRestitutionAlAlloy{{
    {5.089, 0.8987}, {10, 0.6713}, {15.07, 0.6129}, {20.06, 0.6087}, {24.97, 0.6334}, {30.04, 0.6829}, {35.03, 0.7364},
    {40.02, 0.7801}, {49.92, 0.8443}, {59.98, 0.8913}, {70.04, 0.9325}, {80.1, 0.9662}, {84.93, 0.9827}}};
inline constexpr std::array<Point, 10> kTest4TangentialRestitutionExperiment{{
    {2.238, 0.7965}, {4.218, 0.7463}, {9.842, 0.6755}, {20.22, 0.5988}, {30.36, 0.6903}, {39.54, 0.7743}, {49.6, 0.8476},
    {71.07, 0.9366}, {79.23, 0.9695}, {85.17, 0.9794}}};
// final angular velocity [rad/s], negative = the spin of a ball rolling forwards
inline constexpr std::array<Point, 13> kTest4SpinAlumina{{
    {4.951, -19.27}, {10.08, -213}, {14.97, -377.8}, {19.94, -510.6}, {24.91, -599.4}, {29.96, -616.5}, {34.93, -582.3},
    {39.98, -544.8}, {50, -457}, {60.02, -357.5}, {69.96, -246.2}, {80.06, -126.3}, {85.03, -63.15}}};
inline constexpr std::array<Point, 13> kTest4SpinAlAlloy{{
    {4.951, -35.32}, {9.921, -223.7}, {14.97, -389.6}, {20.02, -519.1}, {24.91, -599.4}, {30.04, -617.6}, {34.85, -582.3},
    {39.98, -544.8}, {50, -458.1}, {60.02, -358.6}, {69.96, -245.1}, {80.06, -125.2}, {85.03, -64.22}}};
inline constexpr std::array<Point, 10> kTest4SpinExperiment{{
    {5.897, -134.9}, {10.87, -261.2}, {21.12, -573.7}, {31.14, -612.2}, {38.95, -595.1}, {50.24, -449.5}, {60.1, -375.7},
    {69.96, -243}, {78.56, -142.4}, {84.32, -70.64}}};
// rebound angle of the contact point [deg]; Kratos lists the same points for both materials
inline constexpr std::array<Point, 13> kTest4ReboundAngle{{
    {4.901, 3.761}, {9.959, -1.556}, {14.93, -5.544}, {19.99, -7.538}, {24.96, -7.538}, {29.92, -3.55}, {34.96, 3.429},
    {39.92, 11.57}, {49.83, 29.35}, {59.99, 47.79}, {69.74, 64.58}, {79.82, 78.7}, {84.78, 84.52}}};
inline constexpr std::array<Point, 11> kTest4ReboundAngleExperiment{{
    {2.1, 0.7704}, {3.943, 0.7704}, {9.718, -1.057}, {20.31, -8.535}, {30.16, -2.553}, {39.12, 9.909}, {49.51, 30.02},
    {59.9, 49.95}, {70.46, 66.9}, {78.86, 78.87}, {84.78, 85.68}}};

// Test 5 (steel and polyethylene, v_n = 5 m/s, mu = 0.3, e = 1), x = v_t / (mu v_n):
// y = v'_ct / (mu v'_n) (contact point), and y = R w' / (mu v_n) (spin, negative = rolling forwards).
inline constexpr std::array<Point, 15> kTest5ReboundSteel{{
    {0.06647, -0.08}, {0.3323, -0.28}, {0.6707, -0.4933}, {1.009, -0.7467}, {1.335, -1}, {1.662, -1.267}, {2, -1.533},
    {2.35, -1.813}, {2.991, -2.44}, {3.341, -2.693}, {4.006, -2.787}, {4.997, -2}, {6, -1.013}, {9.988, 3.013}, {12.96, 6.013}}};
inline constexpr std::array<Point, 15> kTest5ReboundPolyethylene{{
    {0.07855, -0.08}, {0.3444, -0.2933}, {0.6707, -0.5733}, {0.997, -0.88}, {1.347, -1.12}, {1.674, -1.44}, {2.012, -1.76},
    {2.326, -2.053}, {2.991, -2.68}, {3.341, -2.947}, {3.994, -2.933}, {4.997, -2}, {5.988, -1}, {10, 3}, {12.96, 6.013}}};
inline constexpr std::array<Point, 15> kTest5SpinSteel{{
    {0.0578, -0.1055}, {0.3526, -0.4301}, {0.6821, -0.8197}, {0.9942, -1.25}, {1.341, -1.664}, {1.688, -2.094}, {2, -2.524},
    {2.329, -2.978}, {2.988, -3.904}, {3.318, -4.293}, {3.994, -4.837}, {5, -5.007}, {6.006, -5.006}, {10.01, -5.004}, {20, -4.991}}};
inline constexpr std::array<Point, 15> kTest5SpinPolyethylene{{
    {0.07514, -0.09739}, {0.3526, -0.4382}, {0.6821, -0.9009}, {0.9942, -1.331}, {1.341, -1.761}, {1.688, -2.216},
    {2.017, -2.67}, {2.347, -3.116}, {3.023, -4.05}, {3.335, -4.456}, {4.012, -4.934}, {5, -4.966}, {6.006, -4.958},
    {9.994, -4.963}, {20, -4.942}}};

// Test 6 (aluminium alloy and nylon, v_n = 0.2 m/s, e = 0.5, mu = 0.4; spin only, the contact point slips at v_ct):
// x = 3.5 mu (1 + e) v_n / v_ct, y = -v'_ct / v_ct; and x = v_ct / v_n, y = v'_ct / v'_n.
inline constexpr std::array<Point, 17> kTest6BetaAlAlloy{{
    {0.1762, -0.82}, {0.3524, -0.6335}, {0.5507, -0.4447}, {0.7709, -0.2428}, {0.9692, -0.02771}, {1.189, 0.09739},
    {1.454, 0.1193}, {1.74, 0.09959}, {2.093, 0.05789}, {2.489, 0.005213}, {2.996, -0.04966}, {3.634, -0.1001},
    {4.515, -0.1396}, {5.749, -0.1748}, {7.819, -0.2077}, {11.89, -0.2582}, {24.01, -0.3416}}};
inline constexpr std::array<Point, 17> kTest6BetaNylon{{
    {0.1762, -0.8244}, {0.3744, -0.6379}, {0.5727, -0.4425}, {0.7489, -0.2428}, {0.9692, -0.02551}, {1.189, 0.093},
    {1.454, 0.1193}, {1.74, 0.1171}, {2.093, 0.0952}, {2.511, 0.05569}, {2.996, 0.007407}, {3.612, -0.05624},
    {4.515, -0.1199}, {5.771, -0.1594}, {7.819, -0.1177}, {11.92, -0.1133}, {24.01, -0.1155}}};
inline constexpr std::array<Point, 17> kTest6ReboundAlAlloy{{
    {0.08477, 0.02159}, {0.1731, 0.06192}, {0.2681, 0.08888}, {0.3632, 0.1024}, {0.465, 0.08925}, {0.5737, 0.08946},
    {0.6958, 0.04953}, {0.8384, -0.03052}, {1.001, -0.1507}, {1.198, -0.2708}, {1.429, -0.3507}, {1.734, -0.3769},
    {2.149, 0.05231}, {2.747, 1.272}, {3.733, 3.241}, {5.677, 7.127}, {6.106, 7.985}}};
inline constexpr std::array<Point, 17> kTest6ReboundNylon{{
    {0.08477, 0.02159}, {0.1798, 0.04855}, {0.2613, 0.0487}, {0.3632, 0.08906}, {0.465, 0.06248}, {0.5736, 0.03591},
    {0.6958, -0.03079}, {0.8383, -0.1242}, {0.9944, -0.231}, {1.191, -0.3244}, {1.422, -0.3775}, {1.734, -0.3769},
    {2.142, 0.0523}, {2.747, 1.272}, {3.733, 3.255}, {5.671, 7.127}, {6.106, 7.998}}};

// Test 8 (a sphere of R = 0.1 m at v_n = 0.2 m/s, spinning so that its contact point slips at v_ct, on a sphere of
// R = 0.5 m at rest; e = 0.5, mu = 0.4), case A as the peer codes set it up: sphere 2 of sphere 1's material with
// E and rho 1000x (Kratos basic_benchmarks benchmark8DEM.mdpa, aluminium alloy; PySPH test 8 likewise for nylon),
// the same axes as test 6. Digitised by Kratos (test_examples/basic_benchmarks/paper_data/benchmark8_graph1-4.dat,
// index 0 "Two spheres impact (case A)"; graph1/2 aluminium alloy, graph3/4 nylon). The figures' case B differs
// from case A only in the stick regime of the aluminium alloy; it is not run (run_chung_ooi's not_covered says why).
inline constexpr double kTest8Radius1_m = 0.1, kTest8Radius2_m = 0.5;
inline constexpr double kTest8StiffnessDensityFactor = 1000.0;  // sphere 2: E and rho x this
inline constexpr std::array<Point, 17> kTest8BetaAlAlloy{{
    {0.1872, -0.8152}, {0.3583, -0.6262}, {0.5508, -0.4394}, {0.7647, -0.2378}, {0.9786, -0.01732}, {1.214, 0.09606},
    {1.492, 0.1108}, {1.770, 0.08976}, {2.091, 0.05827}, {2.519, 0.005774}, {2.989, -0.04882}, {3.631, -0.1034},
    {4.508, -0.1391}, {5.770, -0.1622}, {7.845, -0.2042}, {11.91, -0.2483}, {23.97, -0.3176}}};
inline constexpr std::array<Point, 17> kTest8ReboundAlAlloy{{
    {0.07677, 0.01364}, {0.1663, 0.04638}, {0.2628, 0.07913}, {0.3661, 0.1119}, {0.4557, 0.1119}, {0.5728, 0.1119},
    {0.6900, 0.06276}, {0.8415, -0.0191}, {1.0, -0.101}, {1.186, -0.2974}, {1.427, -0.3956}, {1.730, -0.412},
    {2.144, 0.0955}, {2.75, 1.307}, {3.721, 3.271}, {5.664, 7.151}, {7.104, 10.0}}};
inline constexpr std::array<Point, 17> kTest8BetaNylon{{
    {0.1696, -0.8152}, {0.3504, -0.6303}, {0.5536, -0.4345}, {0.7568, -0.2364}, {0.9602, -0.01854}, {1.207, 0.1025},
    {1.474, 0.1245}, {1.764, 0.1222}, {2.098, 0.1024}, {2.498, 0.06272}, {2.987, 0.009849}, {3.632, -0.05185},
    {4.500, -0.1158}, {5.769, -0.1511}, {7.841, -0.1117}, {11.89, -0.1078}, {24.01, -0.1091}}};
inline constexpr std::array<Point, 16> kTest8ReboundNylon{{
    {0.08197, 0.02841}, {0.1752, 0.04545}, {0.2684, 0.07955}, {0.3617, 0.1307}, {0.4621, 0.1136}, {0.5768, 0.04545},
    {0.6916, -0.005682}, {0.8350, -0.09091}, {1.0, -0.2102}, {1.186, -0.2955}, {1.423, -0.3466}, {1.732, -0.3466},
    {2.140, 0.09659}, {2.75, 1.290}, {5.669, 7.136}, {7.089, 10.0}}};

}  // namespace millsound::validation::published
