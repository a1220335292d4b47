// Replicates in a sweep: conditions that differ only in scene.seed are one group (mean ± sd, n); trends are
// "supported" only beyond 2 standard errors of the difference; a one-replicate sweep says its spread is
// unmeasured; Eq. 6 is refitted per seed and bootstrapped. Constructed cases whose answers are known, the
// shipped tiny replicate sweep through a synthetic runner, and two real seeds of the tiny drum.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>

#include "millsound/study/replicates.hpp"
#include "millsound/study/report.hpp"
#include "millsound/study/sweep.hpp"
#include "study_fixtures.hpp"

using namespace millsound;
using namespace study_test;

namespace {

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// Known answers: E80 = 1e-4 (1 + FL)(1 + 0.001 N)(1 + 0.02 (seed - 1.5)) J, so two seeds scatter E80 by
/// ±1 % (sd = 1.414 % of the mean): the fill step (+11 % from FL 0.35 to 0.5) exceeds 2 SE (2.8 %), the speed
/// step (+1.4 % from 45 to 60 rpm) does not. Peaks follow the seed too, so Eq. 6 refits differ per seed.
study::Runner known_runner() {
  return [](const study::RunRequest& r) {
    const double fl = r.scene->drum.fill_level, rpm = r.scene->drum.rpm, seed = static_cast<double>(r.scene->seed);
    const double e80 = 1e-4 * (1.0 + fl) * (1.0 + 0.001 * rpm) * (1.0 + 0.02 * (seed - 1.5));
    const std::vector<double> p = {rpm / 10.0 * (1.0 + 0.05 * seed), 1.0 + fl, 0.02 * rpm * rpm * fl / seed, 4.0, 5.0, 6.0};
    write_synthetic_condition(r.out_dir, fl, rpm, e80, p, drum::scene_to_json(*r.scene));
    return read_json(r.out_dir / "summary.json");
  };
}

const study::Trend& find_trend(const std::vector<study::Trend>& ts, const std::string& quantity, const std::string& what) {
  for (const auto& t : ts)
    if (t.quantity == quantity && t.what == what) return t;
  throw std::runtime_error("no trend " + quantity + " " + what);
}

}  // namespace

TEST(Replicates, TinyReplicateSweepGroupsBySeedAndJudgesKnownTrends) {
  const study::Sweep sweep = study::load_sweep(sweeps_dir() / "tiny_replicates.toml");
  const auto conds = study::expand(sweep);
  ASSERT_EQ(conds.size(), 8u);
  EXPECT_EQ(conds[0].name, "FL0.35_N45rpm_seed1");
  EXPECT_EQ(conds[1].name, "FL0.35_N45rpm_seed2");
  ScratchDir d("replicates");
  study::run_sweep(sweep, sweep_opts(d.path(), known_runner()));
  const auto results = study::load_conditions(d.path());
  const study::ReplicateAnalysis ra = study::analyse_replicates(results, 0, {1, 3}, {});
  ASSERT_EQ(ra.groups.size(), 4u);
  EXPECT_TRUE(ra.spread_measured);
  EXPECT_EQ(ra.min_replicates, 2u);
  const auto& g = ra.groups[0];
  EXPECT_EQ(g.name, "FL0.35_N45rpm");
  EXPECT_EQ(g.seeds, (std::vector<std::int64_t>{1, 2}));
  const double x = 1e-4 * 1.35 * 1.045;  // the seeds give x (1 - 0.01) and x (1 + 0.01)
  EXPECT_NEAR(g.e80_J.mean, x, 1e-15);
  EXPECT_NEAR(g.e80_J.sd, 0.02 * x / std::sqrt(2.0), 1e-15);
  EXPECT_EQ(g.e80_J.n, 2u);
  EXPECT_EQ(g.power_W.sd, 0.0);  // the synthetic power does not depend on the seed: a measured zero
  ASSERT_EQ(g.peaks.size(), 1u);
  EXPECT_NEAR(g.peaks[0][0].mean, 4.5 * 1.075, 1e-12);  // P1 = 4.5 (1 + 0.05 seed)
  // the fill step is supported, the speed step is within the spread
  const auto& fill = find_trend(ra.fills, "e80_J", "45 rpm: FL 0.35 -> FL 0.5");
  EXPECT_EQ(fill.difference.verdict, study::Support::supported);
  EXPECT_NEAR(fill.difference.relative, 0.15 / 1.35, 1e-12);
  const auto& speed = find_trend(ra.speed_steps, "e80_J", "FL 0.35: 45 -> 60 rpm");
  EXPECT_EQ(speed.difference.verdict, study::Support::within_spread);
  EXPECT_NEAR(speed.difference.relative, 0.015 / 1.045, 1e-12);
  EXPECT_EQ(ra.speed_steps.size(), 2u);  // one step per fill
  // Eq. 6: one refit per seed (4 conditions, P1 and P3) and bootstrap resamples
  ASSERT_TRUE(ra.eq6.has_value());
  EXPECT_EQ(ra.eq6->seeds, (std::vector<std::int64_t>{1, 2}));
  EXPECT_EQ(ra.eq6->weight_spread.size(), 2u);
  EXPECT_EQ(ra.eq6->weight_spread[0].n, 2u);
  EXPECT_EQ(ra.eq6->bootstrap_samples, study::kEq6BootstrapSamples);
  EXPECT_TRUE(ra.eq6->bootstrap_weights[0].measured());

  // the report carries it: report.md, report.json, data/groups.csv and the figures with error bars
  const auto rr = study::write_report(d.path(), report_opts(plot_script()));
  EXPECT_EQ(rr.figures.size(), 8u);  // Figs. 2, 3a, 3b, power, 4a, 4b, 5 and the estimators' held-out errors
  const std::string md = read_text(d.path() / "report.md");
  EXPECT_NE(md.find("## Spread over replicates"), std::string::npos);
  EXPECT_NE(md.find("| FL0.35_N45rpm | 2 | "), std::string::npos) << md;
  EXPECT_NE(md.find("| 45 rpm: FL 0.35 -> FL 0.5 | e80_J |"), std::string::npos) << md;
  EXPECT_NE(md.find("supported"), std::string::npos);
  EXPECT_NE(md.find("within the spread"), std::string::npos);
  EXPECT_EQ(md.find("The spread is unmeasured"), std::string::npos);
  const auto rep = read_json(d.path() / "report.json");
  EXPECT_EQ(rep["replicates"]["groups"].size(), 4u);
  EXPECT_EQ(rep["replicates"]["groups"][0]["e80_J"]["n"], 2);
  EXPECT_NEAR(rep["replicates"]["groups"][0]["e80_J"]["sd"].get<double>(), 0.02 * x / std::sqrt(2.0), 1e-15);
  const std::string csv = read_text(d.path() / "report" / "data" / "groups.csv");
  EXPECT_EQ(csv.rfind("name,fill_level_requested,rpm,n,regime,e80_J_mean,e80_J_sd,", 0), 0u) << csv;
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 5);
}

TEST(Replicates, OneReplicateSweepSaysTheSpreadIsUnmeasured) {
  ScratchDir d("single");
  study::run_sweep(study::load_sweep(sweeps_dir() / "tiny.toml"), sweep_opts(d.path(), known_runner()));
  const auto results = study::load_conditions(d.path());
  const study::ReplicateAnalysis ra = study::analyse_replicates(results, 0, {1, 3}, {});
  ASSERT_EQ(ra.groups.size(), 4u);
  EXPECT_FALSE(ra.spread_measured);
  for (const auto& g : ra.groups) EXPECT_TRUE(std::isnan(g.e80_J.sd)) << g.name;  // no fake zero
  for (const auto& t : ra.fills) EXPECT_EQ(t.difference.verdict, study::Support::unmeasured) << t.what;
  EXPECT_TRUE(ra.eq6->seeds.empty());
  study::write_report(d.path(), report_opts());
  const std::string md = read_text(d.path() / "report.md");
  EXPECT_NE(md.find("**The spread is unmeasured**"), std::string::npos);
  EXPECT_NE(md.find("(n = 1)"), std::string::npos);
  EXPECT_EQ(md.find("| supported |"), std::string::npos) << md;
  const auto rep = read_json(d.path() / "report.json");
  EXPECT_TRUE(rep["replicates"]["groups"][0]["e80_J"]["sd"].is_null());
}

// Regime changes: unanimous replicates on both sides are a supported change, a mixed group is not.
TEST(Replicates, RegimeChangeNeedsUnanimousReplicates) {
  std::vector<study::ConditionResult> conds;
  const auto add = [&](double rpm, int seed, double airborne) {
    const double omega = 2.0 * std::numbers::pi * rpm / 60.0;
    const nlohmann::json s = {{"rpm", rpm}, {"fill_level", 0.5}, {"particles", 250}, {"impacts", 100}, {"e80_J", 1e-4 * seed},
                              {"power_W", 10.0}, {"froude", omega * omega * 0.075 / 9.81}, {"shell_layer_rotation_ratio", 0.6},
                              {"corotating_fraction", 0.4}, {"airborne_fraction", airborne},
                              {"scene", {{"scene", {{"seed", seed}}}, {"drum", {{"fill_level", 0.5}, {"rpm", rpm}}}}}};
    std::string name = "N";  // appended, not "N" + ...: g++ 12 flags that with a false -Wrestrict at -O3
    name += std::to_string(static_cast<int>(rpm)) + "_seed" + std::to_string(seed);
    conds.push_back(study::condition_from_summary(s, name, "", "test"));
  };
  for (int seed : {1, 2}) add(50, seed, 0.002), add(55, seed, 0.004), add(60, seed, 0.02), add(65, seed, seed == 1 ? 0.02 : 0.005);
  const study::ReplicateAnalysis ra = study::analyse_replicates(conds, 0, {}, {});
  ASSERT_EQ(ra.groups.size(), 4u);
  EXPECT_EQ(ra.groups[0].name, "N50");
  EXPECT_EQ(ra.groups[0].regime, "cascading");
  EXPECT_EQ(ra.groups[2].regime, "cataracting");
  EXPECT_EQ(ra.groups[3].regime, "mixed");
  ASSERT_EQ(ra.regime_changes.size(), 2u);
  EXPECT_EQ(ra.regime_changes[0].what, "FL 0.5: 55 -> 60 rpm");
  EXPECT_EQ(ra.regime_changes[0].verdict, study::Support::supported);
  EXPECT_EQ(ra.regime_changes[1].verdict, study::Support::within_spread);
  EXPECT_FALSE(ra.eq6.has_value());  // no peaks: no fit
}

// Two real seeds of the tiny drum: the seed changes the bed, so the group's spread is a measured, non-zero one.
TEST(Replicates, RealSeedsOfTheTinyDrumScatter) {
  ScratchDir d("realseeds");
  write(d.path() / "s.toml", "scene = \"" + (sweeps_dir() / "tiny_drum.toml").string() +
                               "\"\n[grid]\n\"drum.fill_level\" = [0.5]\n\"drum.rpm\" = [45.0]\n\"scene.seed\" = [1, 2]\n");
  const auto r = study::run_sweep(study::load_sweep(d.path() / "s.toml"), sweep_opts(d.path() / "out", {}, 1, 1, 1, 1));
  ASSERT_TRUE(r.failed.empty()) << r.failed[0].message;
  const auto results = study::load_conditions(d.path() / "out");
  ASSERT_EQ(results.size(), 2u);
  const study::ReplicateAnalysis ra = study::analyse_replicates(results, 0, {}, {});
  ASSERT_EQ(ra.groups.size(), 1u);
  EXPECT_EQ(ra.groups[0].name, "FL0.5_N45rpm");
  EXPECT_TRUE(ra.groups[0].e80_J.measured());
  EXPECT_GT(ra.groups[0].e80_J.sd, 0.0);
  EXPECT_GT(ra.groups[0].power_W.sd, 0.0);
}

// The shipped replicate sweep is the paper's grid times seeds 1-3, each condition the paper sweep's own scene
// but for the seed.
TEST(Replicates, PaperReplicateSweepIsThePaperGridTimesThreeSeeds) {
  const auto shipped = [](const std::string& n) { return source_dir() / "drum" / "scenes" / (n + ".toml"); };
  const auto rep = study::load_sweep(sweeps_dir() / "paper_replicates.toml", shipped);
  const auto paper = study::load_sweep(sweeps_dir() / "paper.toml", shipped);
  const auto c = study::expand(rep), p = study::expand(paper);
  ASSERT_EQ(c.size(), 3 * p.size());  // 60
  EXPECT_EQ(c[0].name, "FL0.35_N30rpm_seed1");
  EXPECT_EQ(c[2].name, "FL0.35_N30rpm_seed3");
  EXPECT_EQ(c.back().name, "FL0.5_N75rpm_seed3");
  EXPECT_EQ(rep.report.featured, "FL0.5_N45rpm_seed1");
  for (std::size_t k = 0; k < p.size(); ++k)
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      const drum::Scene a = study::condition_scene(rep, c[3 * k + seed - 1]);
      drum::Scene b = study::condition_scene(paper, p[k]);
      EXPECT_EQ(a.seed, seed);
      b.seed = seed, b.name = a.name;
      EXPECT_EQ(drum::scene_to_json(a), drum::scene_to_json(b)) << c[3 * k + seed - 1].name;
    }
}

// Issue 17 pt 3: the other reading of Table 2's damping is the paper sweep with one change, c_n = 1e-6 N·s/m on
// ball-ball and ball-wall contacts (which then replaces the restitution's damping), every other key the same.
TEST(Replicates, Table2DampingSweepIsThePaperSweepWithTheRawDampingCoefficient) {
  const auto shipped = [](const std::string& n) { return source_dir() / "drum" / "scenes" / (n + ".toml"); };
  const auto t2 = study::load_sweep(sweeps_dir() / "paper_table2_damping.toml", shipped);
  const auto paper = study::load_sweep(sweeps_dir() / "paper.toml", shipped);
  const auto c = study::expand(t2), p = study::expand(paper);
  ASSERT_EQ(c.size(), p.size());  // 20
  EXPECT_EQ(t2.protocol, paper.protocol);
  for (std::size_t k = 0; k < p.size(); ++k) {
    const drum::Scene a = study::condition_scene(t2, c[k]);
    drum::Scene b = study::condition_scene(paper, p[k]);
    EXPECT_EQ(c[k].name, p[k].name);
    ASSERT_TRUE(a.particles.material.normal_damping_coefficient.has_value());
    EXPECT_EQ(*a.particles.material.normal_damping_coefficient, 1e-6);
    ASSERT_TRUE(a.wall.normal_damping_coefficient.has_value());
    EXPECT_EQ(*a.wall.normal_damping_coefficient, 1e-6);  // the wall inherits the balls' reading
    b.particles.material.normal_damping_coefficient = 1e-6, b.wall.normal_damping_coefficient = 1e-6;
    b.name = a.name;  // the sweep's name prefixes it
    EXPECT_EQ(drum::scene_to_json(a), drum::scene_to_json(b)) << c[k].name;
  }
}

// drum/study/report/compare_sweeps.py (issue 17 pts 3, 4: a sweep under another reading against the replicated one):
// known answers, A = the tiny replicate sweep (E80 seed sd 1.414 % of the mean, n = 2), B = one seed whose E80 is
// 10 % higher at FL 0.5 and 1 % higher at FL 0.35. With B's sd taken from A, 2 SE = 2 √(sd²/2 + sd²) = 3.5 % of the
// mean: the 10 % differences are supported, the 1 % ones are not; a sweep without replicates and no --spread is
// refused (exit 2), and so is a directory without report.json.
TEST(Replicates, CompareSweepsCallsEachDifferenceAgainstTheSeedSpread) {
  ScratchDir d("compare");
  study::run_sweep(study::load_sweep(sweeps_dir() / "tiny_replicates.toml"), sweep_opts(d.path() / "a", known_runner()));
  const study::Runner shifted = [](const study::RunRequest& r) {
    const double fl = r.scene->drum.fill_level, rpm = r.scene->drum.rpm;
    const double e80 = 1e-4 * (1.0 + fl) * (1.0 + 0.001 * rpm) * (fl > 0.4 ? 1.10 : 1.01);
    write_synthetic_condition(r.out_dir, fl, rpm, e80, {rpm / 10.0, 1.0 + fl, 0.02 * rpm * rpm * fl, 4.0, 5.0, 6.0},
                              drum::scene_to_json(*r.scene));
    return read_json(r.out_dir / "summary.json");
  };
  study::run_sweep(study::load_sweep(sweeps_dir() / "tiny.toml"), sweep_opts(d.path() / "b", shifted));
  const std::string script = "/usr/bin/python3 " + (source_dir() / "drum" / "study" / "report" / "compare_sweeps.py").string() + " ";
  const auto [rc_missing, missing] = shell(script + (d.path() / "a").string() + " " + (d.path() / "b").string());
  EXPECT_EQ(rc_missing, 2) << missing;
  EXPECT_NE(missing.find("millsound report"), std::string::npos) << missing;
  study::write_report(d.path() / "a", report_opts());
  study::write_report(d.path() / "b", report_opts());
  const fs::path md = d.path() / "cmp.md";
  const auto [rc, text] = shell(script + (d.path() / "a").string() + " " + (d.path() / "b").string() + " --md " + md.string());
  ASSERT_EQ(rc, 0) << text;
  const std::string out = read_text(md);
  for (const char* rpm : {"45", "60"}) {
    const std::string fl05 = "| FL 0.5, " + std::string(rpm) + " rpm | ", fl035 = "| FL 0.35, " + std::string(rpm) + " rpm | ";
    const auto a = out.find(fl05), b = out.find(fl035);
    ASSERT_NE(a, std::string::npos) << out;
    ASSERT_NE(b, std::string::npos) << out;
    const std::string row05 = out.substr(a, out.find('\n', a) - a), row035 = out.substr(b, out.find('\n', b) - b);
    const std::string e80_05 = row05.substr(0, row05.find(" | ", fl05.size())), e80_035 = row035.substr(0, row035.find(" | ", fl035.size()));
    EXPECT_NE(e80_05.find("+10.0 % **supported**"), std::string::npos) << row05;
    EXPECT_NE(e80_035.find("+1.0 % within"), std::string::npos) << row035;
  }
  EXPECT_NE(out.find("| E80 (J) | 2 | 2 |"), std::string::npos) << out;
  const auto [rc_b, text_b] = shell(script + (d.path() / "b").string() + " " + (d.path() / "b").string());
  EXPECT_EQ(rc_b, 2) << text_b;
  EXPECT_NE(text_b.find("--spread"), std::string::npos) << text_b;
}
