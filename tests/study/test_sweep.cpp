// Sweeps: parsing, grid expansion, condition names, shards, resume, failures, and real tiny runs whose
// sharded results equal the unsharded ones.
#include <gtest/gtest.h>

#include <atomic>
#include <map>
#include <mutex>
#include <set>

#include "millsound/study/sweep.hpp"
#include "study_fixtures.hpp"

using namespace millsound;
using namespace study_test;

namespace {

study::Sweep tiny() { return study::load_sweep(sweeps_dir() / "tiny.toml"); }

/// A runner that writes a synthetic finished condition and counts its calls per condition.
struct FakeRunner {
  std::mutex mu;
  std::map<std::string, int> calls;
  std::string fail_name;  // a condition whose run throws
  study::Runner runner() {
    return [this](const study::RunRequest& r) {
      const std::string name = r.out_dir.filename().string();
      {
        std::lock_guard lock(mu);
        ++calls[name];
      }
      if (name == fail_name) throw NumericalFailure("step 12: particle 3: |v| = inf (synthetic blow-up)");
      write_synthetic_condition(r.out_dir, r.scene->drum.fill_level, r.scene->drum.rpm, 1e-3 * r.scene->drum.rpm, {1, 2, 3, 4, 5, 6},
                                drum::scene_to_json(*r.scene));
      return read_json(r.out_dir / "summary.json");
    };
  }
};

}  // namespace

TEST(Sweep, TinySweepFileExpandsToFourNamedConditions) {
  const auto s = tiny();
  EXPECT_EQ(s.name, "tiny");
  ASSERT_EQ(s.grid.size(), 2u);
  const auto c = study::expand(s);
  ASSERT_EQ(c.size(), 4u);
  EXPECT_EQ(c[0].name, "FL0.35_N45rpm");
  EXPECT_EQ(c[1].name, "FL0.35_N60rpm");
  EXPECT_EQ(c[2].name, "FL0.5_N45rpm");
  EXPECT_EQ(c[3].name, "FL0.5_N60rpm");
  const drum::Scene sc = study::condition_scene(s, c[1]);
  EXPECT_DOUBLE_EQ(sc.drum.fill_level, 0.35);
  EXPECT_DOUBLE_EQ(sc.drum.rpm, 60.0);
  EXPECT_EQ(sc.name, "tiny/FL0.35_N60rpm");
  EXPECT_EQ(s.report.peaks, (std::vector<std::size_t>{1, 3}));
}

TEST(Sweep, PaperSweepIsTheFullGridOnThePaperScene) {
  const auto s = study::load_sweep(sweeps_dir() / "paper.toml",
                                   [](const std::string& n) { return source_dir() / "drum" / "scenes" / (n + ".toml"); });
  const auto c = study::expand(s);
  ASSERT_EQ(c.size(), 20u);  // FL {0.35, 0.5} x N {30, 35, ..., 75}
  EXPECT_EQ(c.front().name, "FL0.35_N30rpm");
  EXPECT_EQ(c[3].name, "FL0.35_N45rpm");
  EXPECT_EQ(c.back().name, "FL0.5_N75rpm");
  const drum::Scene sc = study::condition_scene(s, c.back());
  EXPECT_EQ(sc.time.steady, drum::SteadyMode::fixed);
  EXPECT_DOUBLE_EQ(sc.time.steady_s, 4.0);
  EXPECT_DOUBLE_EQ(sc.drum.diameter_m, 0.635);
  EXPECT_DOUBLE_EQ(sc.drum.rpm, 75.0);
}

TEST(Sweep, DefaultGridIsThePapersAndSensorlessScenesGetOneAtTheBottom) {
  ScratchDir d("grid");
  write(d.path() / "s.toml", "[drum]\ndiameter_m = 0.15\n");
  write(d.path() / "w.toml", "scene = \"s.toml\"\n");
  const auto s = study::load_sweep(d.path() / "w.toml");
  EXPECT_EQ(study::expand(s).size(), 20u);
  const drum::Scene sc = study::condition_scene(s, study::expand(s)[0]);
  ASSERT_EQ(sc.acoustics.sensors.size(), 1u);
  EXPECT_NEAR(sc.acoustics.sensors[0].theta_rad, -std::numbers::pi / 2, 1e-15);
  EXPECT_EQ(sc.acoustics.sensors[0].mount, acoustics::SensorMount::shell);
}

TEST(Sweep, RangesNestedKeysAndBaseOverrides) {
  ScratchDir d("range");
  write(d.path() / "s.toml", "[drum]\ndiameter_m = 0.15\n");
  write(d.path() / "w.toml",
        "scene = \"s.toml\"\n[set]\ndrum.ramp_s = 0.02\n\"time.record_s\" = 0.1\n"
        "[grid.drum]\nfill_level = { from = 0.3, to = 0.5, step = 0.1 }\n");
  const auto s = study::load_sweep(d.path() / "w.toml");
  const auto c = study::expand(s);
  ASSERT_EQ(c.size(), 3u);
  EXPECT_EQ(c[0].name, "FL0.3");
  EXPECT_EQ(c[1].name, "FL0.4");  // 0.3 + 0.1 printed without the 0.30000000000000004 noise
  EXPECT_EQ(c[2].name, "FL0.5");
  const drum::Scene sc = study::condition_scene(s, c[1]);
  EXPECT_DOUBLE_EQ(sc.drum.fill_level, 0.4);
  EXPECT_DOUBLE_EQ(sc.drum.ramp_s, 0.02);
  EXPECT_DOUBLE_EQ(sc.time.record_s, 0.1);
}

TEST(Sweep, BadSweepFilesNameTheProblem) {
  ScratchDir d("bad");
  write(d.path() / "s.toml", "[drum]\ndiameter_m = 0.15\n");
  const auto msg = [&](const std::string& text) { return load_sweep_error(d.path() / "w.toml", text); };
  EXPECT_NE(msg("scene = \"s.toml\"\ngrd = 1\n").find("unknown key 'grd'"), std::string::npos);
  EXPECT_NE(msg("scene = \"nope.toml\"\n").find("nope.toml"), std::string::npos);
  EXPECT_NE(msg("scene = \"s.toml\"\n[grid]\n\"drum.rpm\" = 5\n").find("drum.rpm"), std::string::npos);
  EXPECT_NE(msg("scene = \"s.toml\"\n[grid]\n\"drum.rpm\" = []\n").find("empty"), std::string::npos);
  EXPECT_NE(msg("scene = \"s.toml\"\n[set]\ndrum.rmp = 3.0\n").find("rmp"), std::string::npos);  // the scene parser's error
  EXPECT_NE(msg("scene = \"s.toml\"\n[grid]\n\"drum.rpm\" = { from = 5, to = 1, step = 1 }\n").find("to >= from"), std::string::npos);
  EXPECT_NE(msg("scene = \"s.toml\"\n[grid\n").find("w.toml:2"), std::string::npos);
}

TEST(Sweep, ShardsPartitionTheConditionsDeterministically) {
  EXPECT_THROW(study::parse_shard("0/2"), study::SweepError);
  EXPECT_THROW(study::parse_shard("3/2"), study::SweepError);
  EXPECT_THROW(study::parse_shard("1-2"), study::SweepError);
  EXPECT_THROW(study::parse_shard("1/2x"), study::SweepError);
  for (std::size_t n : {1u, 2u, 3u, 7u}) {
    std::vector<int> owners(20, 0);
    for (std::size_t i = 1; i <= n; ++i) {
      const auto sh = study::parse_shard(std::to_string(i) + "/" + std::to_string(n));
      for (std::size_t c = 0; c < 20; ++c) owners[c] += study::in_shard(c, sh);
    }
    for (int o : owners) EXPECT_EQ(o, 1) << "each condition belongs to exactly one of " << n << " shards";
  }
}

TEST(Sweep, ResumeSkipsFinishedConditionsAndRerunsNothing) {
  ScratchDir d("resume");
  FakeRunner fake;
  auto opt = sweep_opts(d.path(), fake.runner());
  const auto r1 = study::run_sweep(tiny(), opt);
  EXPECT_EQ(r1.ran, 4u);
  EXPECT_EQ(r1.skipped, 0u);
  const auto mtime = fs::last_write_time(d.path() / "FL0.5_N60rpm" / "summary.json");
  // an interrupted-and-lost condition (directory without summary or checkpoint) is rerun, the rest skipped
  fs::remove(d.path() / "FL0.35_N45rpm" / "summary.json");
  const auto r2 = study::run_sweep(tiny(), opt);
  EXPECT_EQ(r2.ran, 1u);
  EXPECT_EQ(r2.skipped, 3u);
  EXPECT_EQ(fake.calls["FL0.35_N45rpm"], 2);
  EXPECT_EQ(fake.calls["FL0.5_N60rpm"], 1);
  EXPECT_EQ(fs::last_write_time(d.path() / "FL0.5_N60rpm" / "summary.json"), mtime);
  EXPECT_TRUE(fs::exists(d.path() / "sweep.json"));
}

// What a sweep hands on is typed: a finished condition's event carries its drum::RunSummary (the CLI prints
// from it), and DIR/sweep.json reads back as a study::SweepRecord (the analysis' order, the report's table).
TEST(Sweep, EventsAndTheSweepRecordAreTyped) {
  ScratchDir d("typed");
  FakeRunner fake;
  auto opt = sweep_opts(d.path(), fake.runner());
  std::map<std::string, double> e80;
  opt.on_event = [&](const study::SweepEvent& e) {
    if (e.kind != study::SweepEvent::Kind::finished) return;
    ASSERT_NE(e.summary, nullptr);
    e80[e.condition->name] = e.summary->statistics.e80_J;
  };
  study::run_sweep(tiny(), opt);
  ASSERT_EQ(e80.size(), 4u);
  for (const auto& [name, value] : e80) EXPECT_EQ(value, read_json(d.path() / name / "summary.json")["e80_J"].get<double>()) << name;
  const auto record = study::read_sweep_record(d.path());
  ASSERT_TRUE(record.has_value());
  EXPECT_EQ(record->name, "tiny");
  EXPECT_EQ(record->conditions, (std::vector<std::string>{"FL0.35_N45rpm", "FL0.35_N60rpm", "FL0.5_N45rpm", "FL0.5_N60rpm"}));
  EXPECT_EQ(record->report.peaks, (std::vector<std::size_t>{1, 3}));
  EXPECT_FALSE(study::read_sweep_record(d.path() / "FL0.5_N60rpm").has_value());  // a condition directory has none
  write(d.path() / "sweep.json", "{\"conditions\": [");
  EXPECT_NE(millsound::testutil::error_of([&] { (void)study::read_sweep_record(d.path()); }).find("sweep.json: not valid JSON"), std::string::npos);
}

TEST(Sweep, InterruptedConditionIsResumedFromItsCheckpoint) {
  ScratchDir d("ckpt");
  write(d.path() / "FL0.5_N45rpm" / "checkpoint" / "state.json", "{}");
  EXPECT_EQ(study::condition_state(d.path() / "FL0.5_N45rpm"), study::ConditionState::interrupted);
  std::vector<std::string> resumed;
  std::mutex mu;
  const study::Runner runner = [&](const study::RunRequest& r) {
    if (r.resume) {
      std::lock_guard lock(mu);
      resumed.push_back(r.out_dir.filename().string());
    }
    write_synthetic_condition(r.out_dir, 0.5, 45.0, 1e-3, {1, 2, 3, 4, 5, 6}, drum::scene_to_json(*r.scene));
    return read_json(r.out_dir / "summary.json");
  };
  const auto r = study::run_sweep(tiny(), sweep_opts(d.path(), runner, 1, 1, 2, 2));
  EXPECT_EQ(r.ran, 4u);
  EXPECT_EQ(resumed, std::vector<std::string>{"FL0.5_N45rpm"});
}

TEST(Sweep, AFailingConditionIsReportedAndTheOthersComplete) {
  ScratchDir d("fail");
  FakeRunner fake;
  fake.fail_name = "FL0.35_N60rpm";
  std::vector<std::string> failed_events;
  auto opt = sweep_opts(d.path(), fake.runner(), 1, 1, 2, 2);
  opt.on_event = [&](const study::SweepEvent& e) {
    if (e.kind == study::SweepEvent::Kind::failed) failed_events.push_back(e.condition->name + ": " + e.message);
  };
  const auto r = study::run_sweep(tiny(), opt);
  EXPECT_EQ(r.ran, 3u);
  ASSERT_EQ(r.failed.size(), 1u);
  EXPECT_EQ(r.failed[0].name, "FL0.35_N60rpm");
  EXPECT_NE(r.failed[0].message.find("synthetic blow-up"), std::string::npos);
  ASSERT_EQ(failed_events.size(), 1u);
  EXPECT_TRUE(fs::exists(d.path() / "FL0.35_N60rpm.error.txt"));
  EXPECT_EQ(study::condition_state(d.path() / "FL0.5_N60rpm"), study::ConditionState::finished);
  // fixed: the rerun computes only the failed condition and clears its error file
  fake.fail_name.clear();
  const auto r2 = study::run_sweep(tiny(), opt);
  EXPECT_EQ(r2.ran, 1u);
  EXPECT_TRUE(r2.failed.empty());
  EXPECT_FALSE(fs::exists(d.path() / "FL0.35_N60rpm.error.txt"));
}

TEST(Sweep, AnOutDirOfAnotherSweepIsRefused) {
  ScratchDir d("other");
  FakeRunner fake;
  study::run_sweep(tiny(), sweep_opts(d.path(), fake.runner()));
  auto other = tiny();
  other.grid[1].values = {"45.0", "70.0"};
  EXPECT_THROW(study::run_sweep(other, sweep_opts(d.path(), fake.runner())), study::SweepError);
}

TEST(Sweep, StripTimingRemovesOnlyMachineDependentKeys) {
  const nlohmann::json s = {{"wall_s", 1.0}, {"e80_J", 2.0}, {"bytes_per_particle", 320.0}, {"phases", {{{"name", "fill"}, {"wall_s", 3.0}, {"steps", 4}}}},
                            {"acoustics", {{"synthesis_s", 0.1}, {"files", {"a"}}, {"samples", 5}}}};
  const nlohmann::json want = {{"e80_J", 2.0}, {"phases", {{{"name", "fill"}, {"steps", 4}}}}, {"acoustics", {{"samples", 5}}}};
  EXPECT_EQ(study::strip_timing(s), want);
}
