// The summary's scene and acoustics records, typed (drum::RunSummary::scene, ::acoustics): what a run writes
// reads back to the same JSON, a summary from before the synthesis report keeps its peaks, and a damaged record is
// refused at load naming it.
#include <gtest/gtest.h>

#include <cstdlib>

#include "../common/test_util.hpp"
#include "millsound/drum/summary.hpp"

namespace {

using millsound::drum::RunSummary;

const char* kScene = "[drum]\ndiameter_m = 0.25\nfill_level = 0.35\nrpm = 50\n[scene]\nseed = 7\n";

/// A summary with the keys from_json requires, its scene and a synthesis report.
nlohmann::json summary_with_records() {
  millsound::acoustics::SynthesisSummary report;
  report.impacts = report.impacts_in_list = 3;
  report.samples = 2001;
  report.sample_rate_hz = 1e5;
  report.sensor_names = {"bottom"};
  report.peaks = {{"bottom", {{5810.0, 0.5}, {7180.0, 0.25}}, {{5810.0, 0.5}}}};
  return {{"rpm", 50.0}, {"fill_level", 0.35}, {"particles", 300}, {"impacts", 3}, {"e80_J", 1e-4}, {"power_W", 2.0}, {"froude", 0.35},
          {"scene", millsound::drum::scene_to_json(millsound::drum::parse_scene(kScene, "typed.toml"))}, {"acoustics", report}};
}

}  // namespace

TEST(Summary, SceneAndAcousticsReadBackTyped) {
  const nlohmann::json j = summary_with_records();
  const auto s = j.get<RunSummary>();
  ASSERT_TRUE(s.scene.has_value());
  EXPECT_EQ(s.scene->drum.diameter_m, 0.25);
  EXPECT_EQ(millsound::drum::scene_seed(s), 7);
  EXPECT_EQ(millsound::drum::scene_drum_diameter_m(s), 0.25);
  ASSERT_TRUE(s.acoustics.has_value());
  EXPECT_EQ(s.acoustics->samples, 2001u);
  EXPECT_TRUE(s.peaks_without_report.empty());
  const auto peaks = millsound::drum::sensor_peaks(s);
  ASSERT_EQ(peaks.size(), 1u);
  EXPECT_EQ(peaks[0].sensor, "bottom");
  EXPECT_EQ(peaks[0].modes[1].amplitude_pa, 0.25);
  // what was read writes the same records back
  const nlohmann::json again = s;
  EXPECT_EQ(again.at("scene"), j.at("scene"));
  EXPECT_EQ(again.at("acoustics"), j.at("acoustics"));
  // the replicate groups' identity: the record without the named keys
  const nlohmann::json without = millsound::drum::scene_record_without(s, {"scene.seed", "drum.rpm"});
  EXPECT_FALSE(without.at("scene").contains("seed"));
  EXPECT_FALSE(without.at("drum").contains("rpm"));
  EXPECT_TRUE(without.at("drum").contains("diameter_m"));
  // no scene, no report: unset, and the helpers say so
  nlohmann::json bare = j;
  bare.erase("scene");
  bare.erase("acoustics");
  const auto b = bare.get<RunSummary>();
  EXPECT_FALSE(b.scene.has_value());
  EXPECT_FALSE(b.acoustics.has_value());
  EXPECT_EQ(millsound::drum::scene_seed(b), -1);
  EXPECT_TRUE(millsound::drum::sensor_peaks(b).empty());
  EXPECT_EQ(millsound::drum::scene_record_without(b, {}), nlohmann::json::object());
}

// A scene record is what ran: read without what a run's start checks on this machine (here the memory limit,
// forced), which scene_from_json applies.
TEST(Summary, SceneRecordIsReadWithoutTheMachinesChecks) {
  const nlohmann::json summary = summary_with_records();  // parse_scene's checks pass here, before the limit
  ::setenv("MILLSOUND_MEMORY_BYTES", "1000", 1);
  const std::string refused = millsound::testutil::error_of([&] { (void)millsound::drum::scene_from_json(summary.at("scene"), "record"); });
  std::string read = "read";
  try {
    (void)summary.get<RunSummary>();
  } catch (const std::exception& e) {
    read = e.what();
  }
  ::unsetenv("MILLSOUND_MEMORY_BYTES");
  EXPECT_NE(refused.find("memory"), std::string::npos) << refused;
  EXPECT_EQ(read, "read");
}

// Peaks without a synthesis report (summaries written before it: top-level `peaks`, or an acoustics record of
// peaks alone) stay readable: sensor_peaks gives them, with s<i> for an unnamed sensor.
TEST(Summary, PeaksWithoutAReportAreKept) {
  nlohmann::json j = summary_with_records();
  const nlohmann::json peaks = {{{"modes", {{{"f_hz", 5810.0}, {"amplitude_pa", 0.5}}}}}};
  j.erase("acoustics");
  j["peaks"] = peaks;
  const auto top = j.get<RunSummary>();
  EXPECT_FALSE(top.acoustics.has_value());
  ASSERT_EQ(millsound::drum::sensor_peaks(top).size(), 1u);
  EXPECT_EQ(millsound::drum::sensor_peaks(top)[0].sensor, "s0");
  EXPECT_EQ(millsound::drum::sensor_peaks(top)[0].modes[0].amplitude_pa, 0.5);
  j.erase("peaks");
  j["acoustics"] = {{"peaks", peaks}};
  const auto block = j.get<RunSummary>();
  EXPECT_FALSE(block.acoustics.has_value());
  ASSERT_EQ(block.peaks_without_report.size(), 1u);
  EXPECT_EQ(nlohmann::json(block).at("acoustics").at("peaks")[0].at("modes"), peaks[0].at("modes"));
}

// A damaged record fails at load, naming it, instead of a missing peak or setting later.
TEST(Summary, DamagedSceneOrAcousticsIsRefusedByName) {
  nlohmann::json no_samples = summary_with_records();
  no_samples["acoustics"].erase("samples");
  const std::string a = millsound::testutil::error_of([&] { (void)no_samples.get<RunSummary>(); });
  EXPECT_NE(a.find("summary 'acoustics'"), std::string::npos) << a;
  EXPECT_NE(a.find("'samples'"), std::string::npos) << a;
  nlohmann::json bad_scene = summary_with_records();
  bad_scene["scene"]["drum"]["rpm"] = "fast";
  const std::string s = millsound::testutil::error_of([&] { (void)bad_scene.get<RunSummary>(); });
  EXPECT_NE(s.find("summary 'scene'"), std::string::npos) << s;
  EXPECT_NE(s.find("drum.rpm"), std::string::npos) << s;
  EXPECT_THROW((void)bad_scene.get<RunSummary>(), millsound::drum::SummaryError);
}
