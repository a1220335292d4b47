// How the conditions of a sweep start: one shared fill and settle per bed (bitwise the outputs of a condition
// run alone), and the chain protocol (each speed from the previous one's final state, reproducible by
// `millsound run` of the scene in its summary). Real tiny runs (tiny.toml, tiny_chain.toml: ~200-balls drum).
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <mutex>
#include <set>

#include "millsound/drum/api.hpp"
#include "millsound/drum/output_size.hpp"
#include "millsound/drum/summary.hpp"
#include "millsound/study/replicates.hpp"
#include "millsound/study/sweep.hpp"
#include "study_fixtures.hpp"

using namespace millsound;
using namespace study_test;

namespace {

study::Sweep load(const std::string& file) { return study::load_sweep(sweeps_dir() / file); }

/// Every file of two run directories byte for byte, summary.json without its wall times.
void expect_same_outputs(const fs::path& a, const fs::path& b) {
  std::set<std::string> names_a, names_b;
  for (const auto& e : fs::recursive_directory_iterator(a))
    if (e.is_regular_file()) names_a.insert(fs::relative(e.path(), a).string());
  for (const auto& e : fs::recursive_directory_iterator(b))
    if (e.is_regular_file()) names_b.insert(fs::relative(e.path(), b).string());
  EXPECT_EQ(names_a, names_b) << a << " vs " << b;
  EXPECT_TRUE(names_a.count("impacts.csv") && names_a.count("monitors.csv") && names_a.count("signal.csv")) << a;
  for (const std::string& n : names_a) {
    if (!names_b.count(n)) continue;
    if (n == "summary.json")
      EXPECT_EQ(study::strip_timing(read_json(a / n)), study::strip_timing(read_json(b / n))) << a / n;
    else
      EXPECT_TRUE(testutil::read_file(a / n) == testutil::read_file(b / n)) << n << " differs: " << a << " vs " << b;
  }
}

/// A runner that writes a synthetic finished condition (and the final.msbed a chain's next condition needs)
/// instead of running; records the conditions it was asked for.
struct SyntheticRunner {
  std::vector<std::string> ran;
  std::vector<std::string> fail;  ///< these throw a blow-up
  std::mutex mu;
  study::Runner runner() {
    return [this](const study::RunRequest& r) -> nlohmann::json {
      const std::string name = r.out_dir.filename().string();
      {
        std::lock_guard lock(mu);
        ran.push_back(name);
      }
      if (std::find(fail.begin(), fail.end(), name) != fail.end()) throw NumericalFailure("step 7: particle 2: |v| = inf (synthetic blow-up)");
      write_synthetic_condition(r.out_dir, r.scene->drum.fill_level, r.scene->drum.rpm, 1e-4, {1, 2, 3, 4, 5, 6}, drum::scene_to_json(*r.scene));
      write(r.out_dir / "final.msbed", "synthetic");
      return read_json(r.out_dir / "summary.json");
    };
  }
};

/// Sets an environment variable for the scope (MILLSOUND_FREE_BYTES, MILLSOUND_MEMORY_BYTES: README "Limits").
struct ScopedEnv {
  std::string name;
  ScopedEnv(std::string n, const std::string& value) : name(std::move(n)) { ::setenv(name.c_str(), value.c_str(), 1); }
  ~ScopedEnv() { ::unsetenv(name.c_str()); }
};

std::string text(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

}  // namespace

TEST(SharedFill, EachBedIsSettledOnceAndEveryConditionIsBitwiseItsOwnRun) {
  const study::Sweep sweep = load("tiny.toml");
  ASSERT_TRUE(sweep.share_fill);  // the default
  ScratchDir d("shared");
  std::atomic<int> settles{0};
  auto opt = sweep_opts(d.path(), {}, 1, 1, 2, 2);
  opt.settler = [&](const drum::Scene& s, const RunOptions& o) {
    ++settles;
    return millsound::settle(s, o);
  };
  const auto r = study::run_sweep(sweep, opt);
  ASSERT_TRUE(r.failed.empty()) << r.failed[0].message;
  EXPECT_EQ(r.ran, 4u);
  EXPECT_EQ(settles.load(), 2);  // FL 0.35 and FL 0.5, each shared by 45 and 60 rpm
  // the second condition of each bed, run on its own from its own fill
  for (const char* name : {"FL0.35_N60rpm", "FL0.5_N45rpm"}) {
    const auto conds = study::expand(sweep);
    const auto c = std::find_if(conds.begin(), conds.end(), [&](const study::Condition& x) { return x.name == name; });
    ASSERT_NE(c, conds.end());
    ScratchDir alone("alone");
    RunOptions ro;
    ro.out_dir = alone.path() / name;
    ro.threads = 1;
    millsound::run(study::condition_scene(sweep, *c), ro);
    expect_same_outputs(d.path() / name, alone.path() / name);
  }
}

TEST(SharedFill, ASettledBedRefusesASceneThatDiffersBeforeTheRotation) {
  const study::Sweep sweep = load("tiny.toml");
  const auto conds = study::expand(sweep);
  drum::Scene a = study::condition_scene(sweep, conds[0]);  // FL 0.35, 45 rpm
  a.time.settle_s = 0.0;                                      // nothing to step: the fill alone
  const SettledBed bed = millsound::settle(a, {});
  drum::Scene b = a;
  b.drum.rpm = 60.0;  // acts after the settle: same bed
  EXPECT_EQ(millsound::settle_key(a), millsound::settle_key(b));
  b.time.settle_s = 0.05;  // acts before the rotation
  ScratchDir d("refuse");
  RunOptions ro;
  ro.out_dir = d.path() / "x";
  try {
    millsound::run(b, ro, bed);
    ADD_FAILURE() << "a bed settled for another settle time was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("time.settle_s"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(d.path() / "x"));
}

TEST(Chain, EachSpeedStartsFromThePreviousFinalStateAndItsSummarySceneReproducesIt) {
  const study::Sweep sweep = load("tiny_chain.toml");
  ASSERT_EQ(sweep.protocol, study::Protocol::chain);
  const auto chains = study::sweep_chains(sweep);
  ASSERT_EQ(chains.size(), 2u);  // one per fill level
  EXPECT_EQ(chains[0], (std::vector<std::size_t>{0, 1}));
  EXPECT_EQ(chains[1], (std::vector<std::size_t>{2, 3}));
  ScratchDir d("chain");
  const auto r = study::run_sweep(sweep, sweep_opts(d.path(), {}, 1, 1, 2, 2));  // one chain per job
  ASSERT_TRUE(r.failed.empty()) << r.failed[0].message;
  EXPECT_EQ(r.ran, 4u);
  const auto conds = study::expand(sweep);
  for (const auto& chain : chains) {
    const auto& first = conds[chain[0]];
    const auto& second = conds[chain[1]];
    const auto s0 = read_json(d.path() / first.name / "summary.json").get<drum::RunSummary>();
    const auto s1 = read_json(d.path() / second.name / "summary.json").get<drum::RunSummary>();
    // the first fills and turns first_spin_up_s from rest; the second continues its final state and turns spin_up_s
    ASSERT_TRUE(s0.bed && s1.bed);
    EXPECT_EQ(s0.bed->fill, drum::FillMethod::compact);
    const double dt = s0.dt_s;
    EXPECT_NEAR(s0.steady_reached_after_s, sweep.chain.first_spin_up_s, dt);
    ASSERT_TRUE(s1.bed->imported);
    EXPECT_EQ(fs::path(s1.bed->imported->file), fs::absolute(d.path() / first.name / "final.msbed").lexically_normal());
    EXPECT_NEAR(s1.steady_reached_after_s, sweep.chain.spin_up_s, dt);
    EXPECT_DOUBLE_EQ(s1.rpm, 60.0);
    // the clock runs on: the second record starts spin_up_s after the first one's end
    EXPECT_NEAR(s1.record_start_s, s0.record_start_s + s0.record_s + sweep.chain.spin_up_s, 2.0 * dt);
    // `millsound run` of the scene the summary holds gives the condition bitwise
    ScratchDir alone("chain_alone");
    RunOptions ro;
    ro.out_dir = alone.path() / second.name;
    ro.threads = 1;
    ASSERT_TRUE(s1.scene.has_value());
    millsound::run(*s1.scene, ro);
    expect_same_outputs(d.path() / second.name, alone.path() / second.name);
  }
  // rerun: everything finished, nothing recomputed; the report groups and pairs the chained speeds
  const auto again = study::run_sweep(sweep, sweep_opts(d.path(), {}, 1, 1, 1, 1));
  EXPECT_EQ(again.ran, 0u);
  EXPECT_EQ(again.skipped, 4u);
  const auto loaded = study::load_conditions(d.path());
  ASSERT_EQ(loaded.size(), 4u);
  EXPECT_EQ(loaded[1].protocol_keys, study::chain_protocol_keys());
  EXPECT_EQ(study::group_replicates(loaded).size(), 4u);
  // 45 rpm (from rest) and 60 rpm (chained) differ in how they started, not in what they are: the speed trend
  // between them is stated at both fills
  const auto analysis = study::analyse_replicates(loaded, 0, {1, 3}, {});
  EXPECT_EQ(analysis.speed_steps.size(), 2u);
}

TEST(Chain, ShardsSplitWholeChainsAndGiveTheSameResults) {
  const study::Sweep sweep = load("tiny_chain.toml");
  ScratchDir whole("chain_whole"), sharded("chain_sharded");
  ASSERT_TRUE(study::run_sweep(sweep, sweep_opts(whole.path(), {}, 1, 1, 1, 1)).failed.empty());
  for (std::size_t i = 1; i <= 2; ++i) {
    const auto r = study::run_sweep(sweep, sweep_opts(sharded.path(), {}, i, 2, 1, 1));
    EXPECT_EQ(r.assigned, 2u);
    EXPECT_TRUE(r.failed.empty());
  }
  for (const auto& c : study::expand(sweep)) {
    nlohmann::json a = study::strip_timing(read_json(whole.path() / c.name / "summary.json"));
    nlohmann::json b = study::strip_timing(read_json(sharded.path() / c.name / "summary.json"));
    for (nlohmann::json* j : {&a, &b}) (*j)["scene"]["drum"].erase("initial_state"), (*j)["bed"].erase("file");  // the directories differ
    EXPECT_EQ(a, b) << c.name;
    EXPECT_TRUE(testutil::read_file(whole.path() / c.name / "impacts.csv") == testutil::read_file(sharded.path() / c.name / "impacts.csv"))
        << c.name;
  }
}

TEST(Chain, ProtocolKeysAreCheckedAndTheIndependentProtocolIsOneKeyAway) {
  ScratchDir d("proto");
  write(d.path() / "s.toml", "[drum]\ndiameter_m = 0.15\n");
  const auto msg = [&](const std::string& text) { return load_sweep_error(d.path() / "w.toml", text); };
  EXPECT_NE(msg("scene = \"s.toml\"\nprotocol = \"fast\"\n").find("independent"), std::string::npos);
  EXPECT_NE(msg("scene = \"s.toml\"\nprotocol = \"chain\"\n[chain]\naxis = \"drum.fill_level\"\n[grid]\n\"drum.rpm\" = [30.0]\n")
                .find("not a [grid] axis"),
            std::string::npos);
  EXPECT_NE(msg("scene = \"s.toml\"\n[chain]\nspin_up = 1.0\n").find("unknown key 'spin_up'"), std::string::npos);
  // the axis must act after the settle: along the fill level the previous final state is another bed
  EXPECT_NE(msg("scene = \"s.toml\"\nprotocol = \"chain\"\n[chain]\naxis = \"drum.fill_level\"\n[grid]\n"
                "\"drum.fill_level\" = [0.3, 0.35]\n\"drum.rpm\" = [30.0]\n")
                .find("acts before the rotation"),
            std::string::npos);
  EXPECT_NE(msg("scene = \"s.toml\"\nprotocol = \"chain\"\n[chain]\naxis = \"time.steady_s\"\n[grid]\n\"time.steady_s\" = [0.1, 0.2]\n")
                .find("a key the chain sets itself"),
            std::string::npos);
  EXPECT_NE(msg("scene = \"s.toml\"\n[chain]\nspin_up_s = -1.0\n").find(">= 0"), std::string::npos);
  // paper.toml runs the chain; protocol = "independent" is the paper's fixed 4 s from rest, the same conditions
  study::Sweep paper = study::load_sweep(sweeps_dir() / "paper.toml",
                                         [](const std::string& n) { return source_dir() / "drum" / "scenes" / (n + ".toml"); });
  EXPECT_EQ(paper.protocol, study::Protocol::chain);
  const auto conds = study::expand(paper);
  const drum::Scene fast = study::run_scene(paper, conds[1], d.path());  // FL 0.35, 35 rpm: from 30 rpm's final state
  EXPECT_EQ(fs::path(fast.drum.initial_state), fs::absolute(d.path() / "FL0.35_N30rpm" / "final.msbed").lexically_normal());
  EXPECT_DOUBLE_EQ(fast.time.steady_s, paper.chain.spin_up_s);
  EXPECT_DOUBLE_EQ(fast.time.settle_s, 0.0);
  paper.protocol = study::Protocol::independent;
  const drum::Scene fixed = study::run_scene(paper, conds[1], d.path());
  EXPECT_TRUE(fixed.drum.initial_state.empty());
  EXPECT_DOUBLE_EQ(fixed.time.steady_s, 4.0);
  EXPECT_EQ(fixed.time.steady, drum::SteadyMode::fixed);
}

TEST(Chain, AConditionThatFailsFailsTheRestOfItsChainOnly) {
  const study::Sweep sweep = load("tiny_chain.toml");
  ScratchDir d("chain_fail");
  SyntheticRunner fake;
  fake.fail = {"FL0.35_N45rpm"};
  const auto r = study::run_sweep(sweep, sweep_opts(d.path(), fake.runner(), 1, 1, 2, 2));
  EXPECT_EQ(r.ran, 2u);  // the FL 0.5 chain
  ASSERT_EQ(r.failed.size(), 2u);
  std::vector<std::string> ran = fake.ran;
  std::sort(ran.begin(), ran.end());
  EXPECT_EQ(ran, (std::vector<std::string>{"FL0.35_N45rpm", "FL0.5_N45rpm", "FL0.5_N60rpm"}));  // 60 rpm at FL 0.35 never starts
  const auto later = std::find_if(r.failed.begin(), r.failed.end(), [](const study::FailedCondition& f) { return f.name == "FL0.35_N60rpm"; });
  ASSERT_NE(later, r.failed.end());
  EXPECT_NE(later->message.find("FL0.35_N45rpm"), std::string::npos) << later->message;
  EXPECT_TRUE(fs::exists(d.path() / "FL0.35_N60rpm.error.txt"));
}

TEST(SharedFill, OnlyBedsThatTwoConditionsShareAreSettledApartAndEachIsChargedOnce) {
  const study::Sweep sweep = load("tiny.toml");  // 2 fill levels x 2 speeds: two beds of two conditions
  ScratchDir d("shared_synthetic");
  std::atomic<int> settles{0};
  std::mutex mu;
  std::map<std::string, std::pair<bool, bool>> got;  // condition -> (started from a shared bed, charged its settle)
  const study::Runner runner = [&](const study::RunRequest& r) -> nlohmann::json {
    {
      std::lock_guard lock(mu);
      got[r.out_dir.filename().string()] = {r.bed != nullptr, r.bed && r.charge_settle_wall};
    }
    write_synthetic_condition(r.out_dir, r.scene->drum.fill_level, r.scene->drum.rpm, 1e-4, {1, 2, 3, 4, 5, 6}, drum::scene_to_json(*r.scene));
    return read_json(r.out_dir / "summary.json");
  };
  auto opt = sweep_opts(d.path(), runner, 1, 1, 2, 2);
  opt.settler = [&](const drum::Scene& sc, const RunOptions&) {
    ++settles;
    return SettledBed{settle_key(sc), "", {}};
  };
  ASSERT_TRUE(study::run_sweep(sweep, opt).failed.empty());
  EXPECT_EQ(settles.load(), 2);
  ASSERT_EQ(got.size(), 4u);
  for (const char* fl : {"FL0.35", "FL0.5"}) {
    const auto a = got[std::string(fl) + "_N45rpm"], b = got[std::string(fl) + "_N60rpm"];
    EXPECT_TRUE(a.first && b.first) << fl;
    EXPECT_EQ(int(a.second) + int(b.second), 1) << fl << ": the fill and settle are charged to exactly one condition";
  }
  // one speed per fill level: no bed is shared, each condition fills its own (no settle apart)
  study::Sweep single = sweep;
  single.grid[1].values = {"45.0"};
  ScratchDir d2("shared_single");
  settles = 0;
  got.clear();
  auto opt2 = opt;
  opt2.out_dir = d2.path();
  ASSERT_TRUE(study::run_sweep(single, opt2).failed.empty());
  EXPECT_EQ(settles.load(), 0);
  for (const auto& [name, g] : got) EXPECT_FALSE(g.first) << name;
}

TEST(Chain, TheDiskEstimateIsOfTheConditionsAsTheChainRunsThem) {
  // a chained condition writes its final.msbed for the next one and turns its own spin-up: the sweep's refusal
  // adds up those outputs, not those of the plain conditions
  const study::Sweep sweep = load("tiny_chain.toml");
  study::Sweep independent = sweep;
  independent.protocol = study::Protocol::independent;
  ScratchDir d("chain_disk");
  drum::OutputEstimate chain_sum, plain_sum;
  for (const auto& c : study::expand(sweep)) {
    chain_sum += drum::estimate_output(study::run_scene(sweep, c, d.path() / "out"));
    plain_sum += drum::estimate_output(study::condition_scene(sweep, c));
  }
  ASSERT_GT(chain_sum.beds, plain_sum.beds);  // tiny_drum writes no beds of its own
  ASSERT_GT(chain_sum.total(), plain_sum.total());
  const double free = 0.5 * drum::kDiskMargin * (chain_sum.total() + plain_sum.total());  // enough for the plain ones only
  ScopedEnv env("MILLSOUND_FREE_BYTES", text(free));
  SyntheticRunner fake;
  try {
    study::run_sweep(sweep, sweep_opts(d.path() / "out", fake.runner()));
    ADD_FAILURE() << "the chain's outputs were not counted";
  } catch (const drum::SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("the 4 condition(s) to run would write about"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("beds"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(fake.ran.empty());
  EXPECT_FALSE(fs::exists(d.path() / "out"));
}

TEST(Chain, TheJobsMemoryCheckCountsOneChainPerJob) {
  // --jobs 2 on tiny_chain runs its two chains side by side, one condition of each at a time: the largest
  // condition of each chain (FL 0.5 and FL 0.35), not the two largest conditions (both FL 0.5, one chain)
  const study::Sweep sweep = load("tiny_chain.toml");
  const auto conds = study::expand(sweep);
  ScratchDir d("chain_memory");
  const double fl35 = drum::run_memory_bytes(study::run_scene(sweep, conds[0], d.path())),
               fl50 = drum::run_memory_bytes(study::run_scene(sweep, conds[2], d.path()));
  ASSERT_GT(fl50, fl35);
  {
    ScopedEnv env("MILLSOUND_MEMORY_BYTES", text(0.5 * (fl35 + fl50 + 2.0 * fl50)));  // fits the two chains, not 2 x FL 0.5
    SyntheticRunner fake;
    const auto r = study::run_sweep(sweep, sweep_opts(d.path() / "fits", fake.runner(), 1, 1, 2, 2));
    EXPECT_TRUE(r.failed.empty());
    EXPECT_EQ(r.ran, 4u);
  }
  ScopedEnv env("MILLSOUND_MEMORY_BYTES", text(0.99 * (fl35 + fl50)));
  SyntheticRunner fake;
  try {
    study::run_sweep(sweep, sweep_opts(d.path() / "refused", fake.runner(), 1, 1, 2, 2));
    ADD_FAILURE() << "two chains above the memory limit were run";
  } catch (const drum::SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("--jobs 2 runs 2 chains at once"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("the chain from FL0.5_N45rpm"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(fake.ran.empty());
}

TEST(Chain, APartlyDoneChainResumesFromItsLastFinishedConditionOrCheckpointAndALostBedIsRefused) {
  const study::Sweep sweep = load("tiny_chain.toml");
  ScratchDir d("chain_resume");
  const auto once = sweep_opts(d.path(), {}, 1, 2, 1, 1);  // shard 1/2: the FL 0.35 chain, 45 then 60 rpm
  ASSERT_TRUE(study::run_sweep(sweep, once).failed.empty());
  const fs::path first = d.path() / "FL0.35_N45rpm", second = d.path() / "FL0.35_N60rpm";
  const std::string impacts = testutil::read_file(second / "impacts.csv");
  const std::string monitors = testutil::read_file(second / "monitors.csv");
  // the second condition lost (a crash before its summary, or deleted): the rerun runs only it, from the
  // first one's final state, to the same result
  fs::remove_all(second);
  auto r = study::run_sweep(sweep, once);
  ASSERT_TRUE(r.failed.empty()) << r.failed[0].message;
  EXPECT_EQ(r.ran, 1u);
  EXPECT_EQ(r.skipped, 1u);
  EXPECT_TRUE(testutil::read_file(second / "impacts.csv") == impacts);
  EXPECT_TRUE(testutil::read_file(second / "monitors.csv") == monitors);
  // the first one's final.msbed lost too: refused before anything runs, naming the file and the fix
  fs::remove_all(second);
  fs::remove(first / "final.msbed");
  try {
    study::run_sweep(sweep, once);
    ADD_FAILURE() << "a chained condition was started without the bed it starts from";
  } catch (const study::SweepError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("FL0.35_N60rpm starts from"), std::string::npos) << m;
    EXPECT_NE(m.find((first / "final.msbed").filename().string()), std::string::npos) << m;
    EXPECT_NE(m.find("delete the finished condition's directory to recompute it"), std::string::npos) << m;
  }
  EXPECT_FALSE(fs::exists(second));
  // deleting the first condition, as the message says, recomputes the chain from its fill: the same results
  fs::remove_all(first);
  r = study::run_sweep(sweep, once);
  ASSERT_TRUE(r.failed.empty()) << r.failed[0].message;
  EXPECT_EQ(r.ran, 2u);
  EXPECT_TRUE(testutil::read_file(second / "impacts.csv") == impacts);
  // interrupted while the second one turns: it resumes from its checkpoint, which holds its whole state, so it
  // needs the first one's final.msbed no more, and ends as the uninterrupted run
  fs::remove_all(second);
  std::atomic<bool> stop{false};
  auto stopping = once;
  stopping.stop = &stop;
  stopping.on_progress = [&](const study::Condition& c, const Progress& p) {
    if (c.name == "FL0.35_N60rpm" && p.phase == RunPhase::rotate) stop = true;
  };
  r = study::run_sweep(sweep, stopping);
  EXPECT_EQ(r.interrupted, 1u);
  ASSERT_EQ(study::condition_state(second), study::ConditionState::interrupted);
  fs::remove(first / "final.msbed");
  r = study::run_sweep(sweep, once);
  ASSERT_TRUE(r.failed.empty()) << r.failed[0].message;
  EXPECT_EQ(r.ran, 1u);
  EXPECT_TRUE(testutil::read_file(second / "impacts.csv") == impacts);
  EXPECT_TRUE(testutil::read_file(second / "monitors.csv") == monitors);
}

TEST(Chain, AFailedConditionStopsOnlyTheConditionsThatStartFromIt) {
  // a chain of three speeds whose middle one finished in an earlier call: the first fails again now, and the
  // third still runs, from the finished middle one's final state
  study::Sweep sweep = load("tiny_chain.toml");
  sweep.grid[0].values = {"0.35"};
  sweep.grid[1].values = {"45.0", "60.0", "75.0"};
  ScratchDir d("chain_partial_fail");
  const auto conds = study::expand(sweep);
  const drum::Scene middle = study::run_scene(sweep, conds[1], d.path());
  write_synthetic_condition(d.path() / conds[1].name, 0.35, 60.0, 1e-4, {1, 2, 3, 4, 5, 6}, drum::scene_to_json(middle));
  write(d.path() / conds[1].name / "final.msbed", "synthetic");
  SyntheticRunner fake;
  fake.fail = {conds[0].name};
  const auto r = study::run_sweep(sweep, sweep_opts(d.path(), fake.runner()));
  EXPECT_EQ(fake.ran, (std::vector<std::string>{conds[0].name, conds[2].name}));
  EXPECT_EQ(r.skipped, 1u);
  EXPECT_EQ(r.ran, 1u);
  ASSERT_EQ(r.failed.size(), 1u);
  EXPECT_EQ(r.failed[0].name, conds[0].name);
}
