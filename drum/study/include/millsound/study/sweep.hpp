#pragma once
// The paper's study (sections 3.1-4): a sweep over operating conditions (filling level x rotation speed by
// default), each run end to end into its own sub-directory, resumable and shardable across machines.
//
// Layout of a sweep output directory DIR:
//   DIR/sweep.json                 the expanded sweep (base scene, overrides, conditions) - identical from
//                                  every shard, written atomically, read by `millsound report`
//   DIR/<condition>/summary.json   a finished condition (written last by millsound::run, atomically)
//   DIR/<condition>/checkpoint/    an interrupted condition (continued by the next `sweep`)
//   DIR/<condition>.error.txt      why a condition failed (removed when it later succeeds)
//
//   auto sweep = millsound::study::load_sweep("drum/scenes/sweeps/paper.toml", shipped_scene);
//   auto result = millsound::study::run_sweep(sweep, {.out_dir = "paper_sweep", .jobs = 2});
#include <atomic>
#include <cstddef>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "millsound/drum/api.hpp"
#include "millsound/drum/scene.hpp"
#include "millsound/drum/summary.hpp"

namespace millsound::study {

/// Bad sweep input (file, key, value and the fix are in the message).
class SweepError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One grid axis: a scene key and the values it takes, as TOML value text (e.g. "0.35", "45.0", "\"hann\"").
struct GridAxis {
  std::string key;
  std::vector<std::string> values;
};

/// Which spectral peaks feed the Eq. 6 fit in the report (from the sweep file's [report] table).
struct ReportSpec {
  std::size_t sensor = 0;             ///< index of the sensor whose peaks are used (0 = first)
  std::vector<std::size_t> peaks;     ///< 1-based mode peaks P_i used; empty = all modes
  std::string featured;               ///< condition shown in Figs. 2 and 4; "" = closest to FL 0.5, 45 rpm
};

/// How the conditions of a sweep start their rotation (sweep file key `protocol`).
enum class Protocol {
  independent,  ///< each condition from its own bed at rest, as the scene's time.* keys say (the paper's fixed 4 s)
  chain,        ///< along ChainSpec::axis, each condition from the previous one's final state (the fast study)
};
const char* to_string(Protocol p);

/// The chain protocol's parameters (sweep file table [chain]; read whatever `protocol` says, used by "chain").
struct ChainSpec {
  std::string axis = "drum.rpm";   ///< conditions equal but for this grid axis form one chain, in grid order
  double first_spin_up_s = 4.0;    ///< the chain's first condition: rotation from rest before its record (time.steady_s; the paper's 4 s)
  double spin_up_s = 0.5;          ///< every later one: rotation at its own value from the previous final state
};

/// Scene keys the chain protocol sets per condition (drum.initial_state, time.settle_s, time.steady,
/// time.steady_s, drum.ramp_s, output.beds): how a condition was started, not what it is (the report groups
/// replicates and pairs trends without them).
const std::vector<std::string>& chain_protocol_keys();

/// A parsed sweep file.
struct Sweep {
  std::string name;                              ///< resolved to the sweep file stem
  std::filesystem::path source;                  ///< the sweep file
  std::filesystem::path scene_file;              ///< base scene (resolved path)
  std::vector<drum::Override> base_overrides;    ///< applied to every condition (before the grid values)
  std::vector<GridAxis> grid;                    ///< outer axis first; conditions are its Cartesian product
  ReportSpec report;
  Protocol protocol = Protocol::independent;     ///< `protocol = "independent" | "chain"`
  ChainSpec chain;                               ///< [chain]
  bool share_fill = true;                        ///< independent: one fill and settle per bed (bitwise the same)
};

/// Throws SweepError (origin first) when a chain protocol's axis is not a grid axis, or is a key that acts before
/// the rotation (the fill level, the time step, the ball size: the previous condition's final state would not be
/// this condition's bed) or one the chain sets itself (chain_protocol_keys()). The axis must be one of
/// millsound::settle_independent_keys() (drum.rpm, time.record_s, impacts.*, acoustics.*, ...).
void check_protocol(const Sweep& sweep, const std::string& origin);

/// One operating condition of a sweep.
struct Condition {
  std::size_t index = 0;                    ///< position in the expanded grid (row-major, last axis fastest)
  std::string name;                         ///< directory name, e.g. "FL0.35_N45rpm"
  std::vector<drum::Override> overrides;    ///< the grid values of this condition (one per axis)
};

/// Maps a shipped scene name ("paper") to its file; the CLI passes its shipped-scene lookup.
using SceneResolver = std::function<std::filesystem::path(const std::string& name)>;

/// The paper's grid (section 3.1, Table 2): FL in {0.35, 0.5} x N in {30, 35, ..., 75} rpm.
std::vector<GridAxis> paper_grid();

/// Parses a sweep TOML file:
///   scene = "paper"                       # path relative to the sweep file, or a shipped scene name
///   name = "paper"                        # optional; default the file stem
///   [set]                                 # base overrides: any scene keys, nested tables or "a.b" keys
///   time.steady = "fixed"
///   [grid]                                # optional; default paper_grid()
///   "drum.fill_level" = [0.35, 0.5]
///   "drum.rpm" = { from = 30, to = 75, step = 5 }   # or a list
///   [report]
///   sensor = 0, peaks = [1, 2, 3], featured = "FL0.5_N45rpm"
///   protocol = "chain"                    # or "independent" (default); share_fill = true (independent)
///   [chain]
///   axis = "drum.rpm", first_spin_up_s = 4.0, spin_up_s = 0.5
/// Grid axes are ordered by key. The base scene with the base overrides is validated here (SceneError).
/// When the base scene has no sensors, a shell-mounted sensor at the drum bottom is added (paper Fig. 4).
/// `protocol`, when given, replaces the file's (`millsound sweep --protocol`) before the conditions are
/// checked (check_conditions), so they are checked as they will run.
Sweep load_sweep(const std::filesystem::path& file, const SceneResolver& shipped = {},
                 std::optional<Protocol> protocol = std::nullopt);

/// The pre-check load_sweep ends with: every condition's scene as it will run (run_scene) is loaded — which
/// also builds its engine and checks its AE settings (drum::load_scene) —, its bed is filled on trial
/// (drum::check_fill; a pour's random insertion) or its drum.initial_state read and checked against it. A
/// chained condition after the first of its chain starts from a file its predecessor writes: everything but
/// that file is checked. Throws SweepError naming up to five refused conditions and why.
void check_conditions(const Sweep& sweep);

/// The conditions of a sweep: the Cartesian product of its grid, in a fixed order.
std::vector<Condition> expand(const Sweep& sweep);

/// Directory name of a condition: FL<v> for drum.fill_level, N<v>rpm for drum.rpm, <last key part><v>
/// otherwise, joined by '_' (characters outside [A-Za-z0-9.+-] become '-').
std::string condition_name(const std::vector<drum::Override>& values);

/// The scene of one condition: base scene + base overrides + the condition's values.
drum::Scene condition_scene(const Sweep& sweep, const Condition& condition);

/// The chains of a chain-protocol sweep: condition indices (into expand()) grouped by every grid value but
/// ChainSpec::axis, each in that axis's grid order; chains ordered by their first condition. One chain per
/// condition for the independent protocol.
std::vector<std::vector<std::size_t>> sweep_chains(const Sweep& sweep);

/// The condition a chained condition starts from (its index into expand()): the one before it in its chain;
/// none for the first of a chain and under the independent protocol.
std::optional<std::size_t> chain_predecessor(const Sweep& sweep, const Condition& condition);

/// The scene a condition runs in a sweep writing to out_dir: condition_scene() for the independent protocol;
/// for the chain protocol also time.steady = "fixed" with time.steady_s = first_spin_up_s (the chain's first
/// condition, from its fill at rest) or, for the later ones, drum.initial_state = the previous condition's
/// out_dir/<name>/final.msbed, time.settle_s = 0, drum.ramp_s = 0, time.steady_s = spin_up_s; output.beds keeps
/// a native bed. `millsound run` of this scene reproduces the condition bitwise.
drum::Scene run_scene(const Sweep& sweep, const Condition& condition, const std::filesystem::path& out_dir);

/// A shard i/n (1-based i) of a sweep: it runs the conditions with index % n == i - 1 (chain protocol: the
/// chains with chain index % n == i - 1, whole).
struct Shard {
  std::size_t index = 1;
  std::size_t count = 1;
};
/// Parses "i/n" (1 <= i <= n); throws SweepError naming the text otherwise.
Shard parse_shard(const std::string& text);
/// True when condition index `index` belongs to `shard` (round-robin: deterministic on every machine).
bool in_shard(std::size_t index, const Shard& shard);

/// What `run_sweep` calls per condition; resume_dir non-empty = continue the checkpoint in that directory.
struct RunRequest {
  const drum::Scene* scene = nullptr;
  std::filesystem::path out_dir;
  bool resume = false;
  int threads = 1;
  const std::atomic<bool>* stop = nullptr;
  std::function<void(const Progress&)> on_progress;  ///< the run's progress (RunOptions::on_progress), may be empty
  const SettledBed* bed = nullptr;   ///< non-null: start from this shared settled bed (millsound::run(scene, opt, bed))
  bool charge_settle_wall = true;    ///< with bed: report the bed's fill and settle wall times as this run's (false: 0)
};
using Runner = std::function<nlohmann::json(const RunRequest&)>;

/// The production runner: millsound::run (or millsound::resume for an interrupted condition).
Runner default_runner();

/// State of a condition directory on disk.
enum class ConditionState { missing, finished, interrupted, stale };
/// finished = summary.json parses and holds e80_J; interrupted = checkpoint/state.json present; stale = the
/// directory exists with neither (removed and rerun).
ConditionState condition_state(const std::filesystem::path& dir);

/// Progress events of a sweep (the CLI prints them).
struct SweepEvent {
  enum class Kind { skipped, started, finished, failed, interrupted } kind;
  const Condition* condition = nullptr;
  std::size_t done = 0, total = 0;   ///< conditions of this shard settled so far / in this shard
  double wall_s = 0.0;               ///< wall time of this condition (finished/failed) or of the sweep so far
  std::string message;               ///< failed: the error
  const drum::RunSummary* summary = nullptr;  ///< finished: its summary, typed
};

struct SweepOptions {
  std::filesystem::path out_dir;
  Shard shard;
  int jobs = 1;                       ///< conditions run concurrently
  int threads = 0;                    ///< total TBB threads (0 = all cores), split evenly over the jobs
  Runner runner;                      ///< empty = default_runner()
  /// makes the shared settled beds (share_fill); empty = millsound::settle with the default runner, and no
  /// sharing with a custom runner (its conditions then start as the runner makes them)
  std::function<SettledBed(const drum::Scene&, const RunOptions&)> settler;
  const std::atomic<bool>* stop = nullptr;
  std::function<void(const SweepEvent&)> on_event;  ///< called under a lock, in event order
  /// progress of a running condition (phase, simulated time, speed), called under the same lock
  std::function<void(const Condition&, const Progress&)> on_progress;
};

struct FailedCondition {
  std::string name;
  std::string message;
  bool numerical = false;  ///< a NumericalFailure (blow-up, no steady state): the CLI's exit code 3, else 1
};

struct SweepResult {
  std::size_t total = 0;              ///< conditions in the sweep
  std::size_t assigned = 0;           ///< conditions in this shard
  std::size_t ran = 0;                ///< freshly computed (or resumed) by this call
  std::size_t skipped = 0;            ///< already finished before this call
  std::size_t interrupted = 0;        ///< stopped by options.stop (checkpointed)
  std::vector<FailedCondition> failed;
  double wall_s = 0.0;
};

/// Runs this shard's unfinished conditions (J at a time), writes DIR/sweep.json, records failures in
/// DIR/<name>.error.txt and keeps going after one fails. Deterministic: the same condition gives the same
/// summary (apart from wall times) whatever the shard, job or thread count. Independent protocol with
/// share_fill: the conditions whose scenes differ only in settle_independent_keys() (e.g. the speeds of one
/// fill level and seed) share one fill and settle (millsound::settle, in memory) — bitwise the outputs each
/// would have alone; a shared bed is freed when its last condition is done. Chain protocol: a job runs a whole
/// chain in order (longest chains first); a condition whose predecessor failed (or was not run) fails too, and a
/// chain continues after its finished conditions from the last one's final.msbed.
/// Before a byte is written (SceneError, or SweepError: the CLI's exit 2, nothing run): the outputs of every
/// condition still to run (as run_scene makes them) against the free space; the --jobs items that run at once —
/// conditions, or whole chains (each counted at its largest condition) — against the memory limit; a chained
/// condition to run whose finished predecessor has lost its final.msbed (restore the file, or delete the
/// predecessor's directory to recompute it: finished results are never recomputed).
SweepResult run_sweep(const Sweep& sweep, const SweepOptions& options);

/// The expanded sweep as JSON (what DIR/sweep.json holds).
nlohmann::json sweep_to_json(const Sweep& sweep);

/// How DIR/sweep.json says its conditions started (sweep_to_json's `protocol`; a sweep.json written before the
/// protocols existed reads as independent with no keys: every condition from its own fill).
struct ProtocolRecord {
  Protocol mode = Protocol::independent;
  ChainSpec chain;                  ///< the chain's axis and spin-up times (chain only)
  bool share_fill = true;           ///< independent only
  std::vector<std::string> keys;    ///< scene keys the protocol set per condition (chain_protocol_keys() for a chain)
};

/// The protocol record of a sweep (what sweep_to_json writes under `protocol`).
ProtocolRecord protocol_record(const Sweep& sweep);
/// {mode, axis, first_spin_up_s, spin_up_s, keys} (chain) or {mode, share_fill} (independent).
void to_json(nlohmann::json& j, const ProtocolRecord& p);
/// Reads to_json's record; throws (nlohmann::json::exception or std::runtime_error) on a missing key or unknown mode.
void from_json(const nlohmann::json& j, ProtocolRecord& p);

/// What DIR/sweep.json tells the analysis and the report: the sweep's name, its conditions in grid order, its
/// [report] table and its protocol (sweep_to_json's record, read back).
struct SweepRecord {
  std::string name;
  std::vector<std::string> conditions;
  ReportSpec report;
  ProtocolRecord protocol;
};
/// DIR/sweep.json read back; nullopt when DIR has none (a directory of runs made without `sweep`). Throws
/// std::runtime_error naming the file when it is not valid JSON, a condition has no name or the protocol
/// record is malformed.
std::optional<SweepRecord> read_sweep_record(const std::filesystem::path& dir);

/// A summary without the keys that measure the machine (drum::strip_timing, beside the summary's other keys).
using drum::strip_timing;

}  // namespace millsound::study
